"""stylekit-example's tests: stylekit's contract suite, then what elevation lines are.

Run from this folder with the package installed: ``python -m pytest``.  The fixtures
(``sphere_scene``, ``lit_scene``, ...) come from ``-p stylekit.testing`` in pyproject.toml.
"""
from pathlib import Path

import numpy as np

import stylekit_example
from stylekit.testing import contract_tests, render, run_algorithm

STYLE = Path(stylekit_example.__file__).parent / "styles" / "elevation.style"

# Every contract (output shapes and the schema's dtypes, declared attributes only, the
# back-reference invariant, degenerate scenes, determinism, pickling, a render job in a
# spawned worker), for every algorithm the plugin registers, on every contract scene.
test_contract = contract_tests(stylekit_example, spawn=True)


def test_lines_lie_at_their_levels(sphere_scene):
    curves = run_algorithm(stylekit_example.ELEVATION, sphere_scene, {"lines": 4, "axis": "z"})
    z = curves.points[:, 2]
    level = np.repeat(curves.curve_attrs["elevation_level"], curves.sizes())
    lo, hi = sphere_scene.vertices[:, 2].min(), sphere_scene.vertices[:, 2].max()
    # the sphere's height in 4 equal bands, a level in the middle of each
    assert np.allclose(z, lo + (hi - lo) * (level + 0.5) / 4, atol=1e-9)
    assert sorted(set(level.tolist())) == [0, 1, 2, 3]


def test_lines_cross_faces_between_their_edges(lit_scene):
    curves = run_algorithm(stylekit_example.ELEVATION, lit_scene, {"lines": 6})
    assert curves.n_curves > 0 and set(curves.kinds()) == {"isophote"}
    assert np.all(curves.attrs["edge"] >= 0) and np.all(curves.attrs["face"] >= 0)


def test_the_style_draws_elevation_lines_under_the_outline(lit_scene):
    svg = render(lit_scene, STYLE, plugins=[stylekit_example], overrides={"lines": "8"})
    assert 'id="layer-elevation"' in svg and 'data-kind="isophote"' in svg
    assert 'data-kind="silhouette"' in svg
