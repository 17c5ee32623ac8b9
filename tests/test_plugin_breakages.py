"""The plugin author's seven breakages, as one contract table: each is a one-line error on
the CLI naming the plugin, with its exit code, no traceback and no half-written output."""
from __future__ import annotations

import pytest
from helpers import run_cli

from stylekit.errors import ExitCode

GOOD_RUN = '''
import numpy as np
from stylekit.plugin import Algorithm, Curves, hookimpl

def run(ctx, curves):
    attrs = dict(curves.attrs)
    n = curves.n_points
    attrs["visibility"] = {value}
    {extra}
    return {returned}

@hookimpl
def stylekit_register_algorithms():
    {register}
    return [Algorithm("visibility", "{name}", run, (), "a visibility plugin under test",
                      ("visibility",))]
'''


def _source(value="np.ones(n)", returned=None, extra="pass", register="pass",
            name="brittle"):
    returned = returned or "Curves(curves.points, curves.offsets, attrs, " \
                           "dict(curves.curve_attrs))"
    return GOOD_RUN.format(value=value, returned=returned, extra=extra, register=register,
                           name=name)


#: case -> (plugin source, what the one line says besides the plugin's name)
BREAKAGES = {
    "wrong type": (_source(returned="[curves]"), "returned list, not stylekit Curves"),
    "short attribute": (_source(value="np.ones(n - 1)"), "first dimension"),
    "bad trailing shape": (_source(value="np.ones((n, 1))"), "attrs['visibility'] is"),
    "raises": (_source(extra="raise RuntimeError('lost the BVH')"), "lost the BVH"),
    "misspelled hook": ("from stylekit import hookimpl\n@hookimpl\n"
                        "def stylekit_run_contuors(ctx):\n    pass\n",
                        "unknown hook 'stylekit_run_contuors'"),
    "duplicate name": (_source(name="ray"), "registered twice"),
    "registration raises": (_source(register="raise KeyError('no config')"), "no config"),
}


@pytest.mark.parametrize("case", list(BREAKAGES))
def test_each_breakage_is_one_line_naming_the_plugin(case, tmp_path):
    source, says = BREAKAGES[case]
    plugin = tmp_path / "brittle_plugin.py"
    plugin.write_text(source)
    style = tmp_path / "b.style"
    style.write_text('style "b"\npipeline {\n  visibility: brittle\n}\n'
                     'layer ink { stroke width 1px }\n')
    out = tmp_path / "o.svg"
    r = run_cli("render", "--demo", "--plugin", str(plugin), "--style", str(style),
                "-o", str(out))
    assert r.returncode == ExitCode.PLUGIN_ERROR, (case, r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "brittle_plugin" in lines[0] and says in lines[0], lines[0]
    assert not out.exists()


def test_a_raising_plugin_says_where_its_traceback_is_on_each_front_end(tmp_path):
    """The CLI points at --debug; the API, which has no flags, keeps the plugin's own
    exception as the error's cause instead of naming a flag it does not have."""
    import trimesh

    import stylekit
    from stylekit.errors import PluginFailed
    plugin = tmp_path / "brittle_api.py"
    plugin.write_text(_source(extra="raise RuntimeError('lost the BVH')"))
    style = tmp_path / "b.style"
    style.write_text('style "b"\npipeline {\n  visibility: brittle\n}\n'
                     'layer ink { stroke width 1px }\n')
    with pytest.raises(PluginFailed) as e:
        stylekit.render([trimesh.creation.icosphere(2)], style=str(style),
                        plugins=[str(plugin)])
    assert "--debug" not in str(e.value) and isinstance(e.value.__cause__, RuntimeError)
    r = run_cli("render", "--demo", "--plugin", str(plugin), "--style", str(style),
                "-o", str(tmp_path / "o.svg"))
    assert r.stderr.strip().endswith("(run with --debug for the traceback)"), r.stderr
    r = run_cli("render", "--demo", "--plugin", str(plugin), "--style", str(style),
                "-o", str(tmp_path / "o.svg"), "--debug")
    assert "Traceback" in r.stderr and "lost the BVH" in r.stderr
