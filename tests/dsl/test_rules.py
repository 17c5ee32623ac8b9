"""Shared rules: a named expression (a selection, a width) several layers use by name."""
from __future__ import annotations

import pytest
import trimesh
from helpers import make_scene

from stylekit.dsl.load import load_style, load_style_text
from stylekit.errors import StyleError
from stylekit.pipeline import render_frame

WITH_RULES = '''style "r"
rule rim = kind in {silhouette, border}
rule weight = 1px + 1px * (1 - depth01)
layer a {
  select rim and length > 5px
  stroke width weight
}
layer b {
  select not rim
  stroke width weight / 2 color #888888
}
'''
INLINE = '''style "r"
layer a {
  select kind in {silhouette, border} and length > 5px
  stroke width 1px + 1px * (1 - depth01)
}
layer b {
  select not kind in {silhouette, border}
  stroke width (1px + 1px * (1 - depth01)) / 2 color #888888
}
'''


def _svg(manager, style):
    scene = make_scene([("b", trimesh.creation.box())], (2.6, -3.4, 2.2), (0, 0, 0))
    return render_frame(scene, style, manager).text


def test_a_rule_draws_exactly_what_its_expression_written_out_draws(manager):
    a = _svg(manager, load_style_text(WITH_RULES, manager.registry, "r.style"))
    b = _svg(manager, load_style_text(INLINE, manager.registry, "r.style"))
    assert a == b and a.count("<path") >= 3  # the outline, the inner edges (2 strokes)


def test_rules_come_with_a_mixin(manager, tmp_path):
    (tmp_path / "shared.style").write_text('style "shared"\nrule rim = kind in '
                                           '{silhouette}\n')
    st = tmp_path / "user.style"
    st.write_text('style "user"\nuse "shared.style"\nlayer a { select rim '
                  'stroke width 2px }\n')
    assert _svg(manager, load_style(str(st), manager.registry)).count("<path") > 0


@pytest.mark.parametrize("text,message,line", [
    ('style "x"\nrule a = b + 1px\nrule b = a\nlayer l { stroke width a }\n',
     "rule 'b' uses itself", 2),
    ('style "x"\nparam w = 1px\nrule w = 2px\nlayer l { stroke width w }\n',
     "rule 'w' has the name of a parameter", 3),
    ('style "x"\nrule depth = 2px\nlayer l { stroke width depth }\n',
     "rule 'depth' has the name of a curve attribute", 2),
    ('style "x"\nrule w = 2deg\nlayer l { stroke width w }\n',
     "width takes a number in px, got a number in deg", 2),
])
def test_bad_rules_are_reported_where_they_are(manager, text, message, line):
    with pytest.raises(StyleError) as e:
        load_style_text(text, manager.registry, "x.style")
    assert e.value.message.startswith(message), e.value.message
    assert e.value.loc.line == line
