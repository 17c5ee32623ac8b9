"""The README and the docs pages stay true: generated pages in sync, the README a small
front page with working links, the plugin example runs."""
from __future__ import annotations

import re
from pathlib import Path

from helpers import make_scene, render


ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
DOCS = ROOT / "docs"


def test_generated_pages_are_current():
    # Each generated block (CLI reference, tables, gallery, hook reference) is what the
    # code says today.
    from stylekit.docs import generated_pages
    stale = [path.name for path, text in generated_pages(DOCS).items()
             if path.read_text() != text]
    assert not stale, f"{stale} out of date: run python -m stylekit.docs --write docs"


def test_cli_reference_lists_every_command_and_option():
    import argparse

    from stylekit.cli import build_parser
    page = (DOCS / "cli.md").read_text()
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        assert f"### `stylekit {name}`" in page, name
        for act in p._actions:
            for flag in act.option_strings:
                if flag not in ("-h", "--help"):
                    assert f"`{flag}`" in page, (name, flag)


def test_gallery_shows_every_built_in_style_with_its_picture():
    from stylekit.dsl.load import builtin_styles
    page = (DOCS / "gallery.md").read_text()
    for name in builtin_styles():
        assert f"### `{name}`" in page and f"../stylekit/styles/{name}.style" in page, name
        assert (DOCS / "styles" / f"{name}.png").is_file(), \
            f"python docs/make_images.py --styles {name}"


def test_readme_is_a_front_page_under_10_kb_whose_links_resolve():
    assert len(README.encode()) < 10 * 1024
    for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README):
        if "://" not in target:
            assert (ROOT / target).exists(), target


def test_quick_start_has_exactly_two_commands():
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```\n(.*?)```", section, re.S)
    assert len(blocks) == 2 and all(len(b.strip().splitlines()) == 1 for b in blocks)
    assert "stylekit render --demo" in blocks[0] and "pytest" in blocks[1]
    ci = (ROOT / ".ci" / "run").read_text()
    assert blocks[1].strip() in ci


def test_plugin_example_on_the_plugins_page_works(tmp_path):
    from stylekit.manager import load_manager
    page = (DOCS / "plugins.md").read_text()
    code = re.search(r"```python\n# myplugin.py\n(.*?)```", page, re.S).group(1)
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

    from stylekit.model.style import Choice, default_style
    tube = trimesh.creation.cylinder(radius=0.5, height=1, sections=16)
    tube.update_faces(np.abs(tube.face_normals[:, 2]) < 0.99)
    st = default_style()
    st = dataclasses.replace(st, pipeline=dict(st.pipeline, contours=(
        Choice("long_borders", {"min_length": 0.05}),)))
    text = render(make_scene([("t", tube)], (2, -3, 2), (0, 0, 0)), mgr, st)
    assert 'data-kind="border"' in text


def test_every_attribute_written_is_documented(manager):
    from stylekit.model.curves import Curves
    from stylekit.pipeline import render_frame
    from stylekit.model.style import default_style
    from stylekit.dsl.check import check_style
    import trimesh
    scene = make_scene([("b", trimesh.creation.box())], (3, -4, 2), (0, 0, 0))
    res = render_frame(scene, check_style(default_style(), manager.registry), manager)
    assert isinstance(res.curves, Curves)
    for name in list(res.curves.attrs) + list(res.curves.curve_attrs):
        assert f"| `{name}` |" in (DOCS / "attributes.md").read_text(), name


def test_language_reference_lists_every_fill_pattern_parameter():
    from stylekit.patterns import PATTERNS
    text = (DOCS / "language.md").read_text()
    section = text[text.index("### Fill patterns"):]
    for name, (params, _) in PATTERNS.items():
        assert f"| `{name}` |" in section, name
        for p in params:
            assert f"| | `{p.name}` |" in section, (name, p.name)
