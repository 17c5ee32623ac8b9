"""The README stays true: generated tables in sync, the plugin example runs."""
from __future__ import annotations

import re
from pathlib import Path

from conftest import make_scene, render

from stylekit.docs import algorithm_table, replace_block

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_algorithm_table_is_in_sync(manager):
    assert replace_block(README, "algorithms", algorithm_table(manager.registry)) == README, \
        "run: python -m stylekit.docs --write README.md"


def test_statement_table_is_in_sync():
    from stylekit.docs import statement_table
    assert replace_block(README, "statements", statement_table()) == README, \
        "run: python -m stylekit.docs --write README.md"


def test_language_tables_are_in_sync():
    from stylekit.docs import language_tables
    assert replace_block(README, "language", language_tables()) == README, \
        "run: python -m stylekit.docs --write README.md"


def test_quick_start_has_exactly_two_commands():
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```\n(.*?)```", section, re.S)
    assert len(blocks) == 2 and all(len(b.strip().splitlines()) == 1 for b in blocks)
    assert "stylekit render --demo" in blocks[0] and "pytest" in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert blocks[1].strip() in ci


def test_plugin_example_in_readme_works(tmp_path):
    from stylekit.manager import load_manager
    code = re.search(r"```python\n# myplugin.py\n(.*?)```", README, re.S).group(1)
    # plugin authors import only the public module
    imports = re.findall(r"^(?:from|import) (stylekit\S*)", code, re.M)
    assert imports and set(imports) == {"stylekit.plugin"}, imports
    import stylekit.plugin
    assert all(hasattr(stylekit.plugin, n) for n in stylekit.plugin.__all__)
    (tmp_path / "myplugin.py").write_text(code)
    mgr = load_manager(plugins=[str(tmp_path / "myplugin.py")])
    import dataclasses

    import numpy as np
    import trimesh

    from stylekit.style import Choice, default_style
    tube = trimesh.creation.cylinder(radius=0.5, height=1, sections=16)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.99)
    st = default_style()
    st = dataclasses.replace(st, pipeline=dict(st.pipeline, contours=(
        Choice("long_borders", {"min_length": 0.05}),)))
    text = render(make_scene([("t", tube)], (2, -3, 2), (0, 0, 0)), mgr, st)
    assert 'data-kind="border"' in text


def test_every_attribute_written_is_in_the_readme(manager):
    from stylekit.curves import Curves
    from stylekit.pipeline import render_frame
    from stylekit.style import check_style, default_style
    import trimesh
    scene = make_scene([("b", trimesh.creation.box())], (3, -4, 2), (0, 0, 0))
    res = render_frame(scene, check_style(default_style(), manager.registry), manager)
    assert isinstance(res.curves, Curves)
    for name in list(res.curves.attrs) + list(res.curves.curve_attrs):
        assert f"| `{name}` |" in README, name
