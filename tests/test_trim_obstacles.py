"""Which curves trim which ribbons (issue 21): the trimming stage's obstacles are the
curves some layer of the style gives a ribbon (``obstacles = ribboned``, the default:
ribbons are trimmed against ribbons only), the curves some layer draws at all
(``obstacles = drawn``), or every curve found (``obstacles = all``, the old behaviour).

The scene is the unit cube from ``CUBE_EYE``: its silhouette is a hexagon, its three
front edges are creases meeting at the near corner, inside the hexagon.  A wide inside
ribbon on the silhouette reaches towards those creases (about 24,800 px^2 of it when they
do not trim it, 13,200 px^2 when they do).
"""
from __future__ import annotations

import numpy as np
import pytest
from helpers import render_cube

#: contours found: silhouettes and creases; the ribbon layer draws silhouettes only
STYLE = """style "t"
pipeline {{
  contours: silhouette, crease
  visibility: ray
  chaining: chain
  cleanup: pixar
  orientation: projected
  trimming: medial_axis{args}, depth{args}, tjunction{args}
}}
layer ribbon {{
  select kind in {{silhouette}}
  ribbon inside width 60px color #222222
}}
{extra}"""
#: a second layer that strokes the creases: drawn (they trim with obstacles = drawn), but
#: with no ribbon (the default lets the silhouette's ribbon pass under them)
CREASE_STROKE = """layer creases {
  select kind in {crease}
  stroke color #000000 width 1px
}
"""
#: a second layer that gives the creases a ribbon: then they trim by default too
CREASE_RIBBON = """layer creases {
  select kind in {crease}
  ribbon outside width 2px color #000000
}
"""


def _ribbon_area(manager, obstacles=None, extra="") -> float:
    """Area (px^2) of the style's inside ribbons on the cube."""
    import shapely
    args = "" if obstacles is None else f"(obstacles = {obstacles})"
    frame = render_cube(manager, STYLE.format(args=args, extra=extra))
    polys = [shapely.Polygon(it.points, it.holes or None) for layer in frame.drawing.layers
             for it in layer.items if it.kind == "ribbon-inside"]
    return float(shapely.union_all(shapely.make_valid(np.array(polys))).area)


@pytest.fixture(scope="module")
def areas(manager) -> dict:
    return {"default": _ribbon_area(manager),
            "drawn": _ribbon_area(manager, "drawn"),
            "all": _ribbon_area(manager, "all"),
            "stroked": _ribbon_area(manager, extra=CREASE_STROKE),
            "stroked-drawn": _ribbon_area(manager, "drawn", extra=CREASE_STROKE),
            "stroked-all": _ribbon_area(manager, "all", extra=CREASE_STROKE),
            "ribboned": _ribbon_area(manager, extra=CREASE_RIBBON)}


def test_a_crease_no_layer_draws_does_not_cut_the_silhouette_ribbon(areas):
    """The creases are found but not drawn: the silhouette's inside ribbon reaches past
    them (its own medial axis trims it), by default and with ``obstacles = drawn``."""
    assert areas["default"] == pytest.approx(areas["drawn"])
    assert areas["drawn"] > 1.2 * areas["all"], areas


def test_a_stroked_crease_is_drawn_over_the_ribbon_not_cut_into_it(areas):
    """A 1 px stroke crossing a ribbon does not cut it by default (ribbons trim against
    ribbons); with ``obstacles = drawn`` it does."""
    assert areas["stroked"] == pytest.approx(areas["default"])
    assert areas["stroked-drawn"] < areas["default"] / 1.2, areas


def test_obstacles_all_keeps_the_old_trim(areas):
    """``obstacles = all``: every curve found cuts, drawn or not, as a drawn crease does."""
    assert areas["all"] == pytest.approx(areas["stroked-drawn"], rel=1e-6)
    assert areas["stroked-all"] == pytest.approx(areas["stroked-drawn"], rel=1e-6)


def test_a_ribboned_crease_trims(areas):
    """A layer giving the creases a ribbon makes them obstacles: the ribbon stops at
    them."""
    assert areas["ribboned"] < areas["default"] / 1.2, areas


def test_obstacles_is_a_typed_choice(manager):
    """Each trimming algorithm declares ``obstacles`` (ribboned | drawn | all, default
    ribboned), and a value outside the choice is refused with the choices named."""
    from stylekit.errors import StyleError
    for name in ("medial_axis", "depth", "tjunction"):
        p = {q.name: q for q in manager.registry.get("trimming", name).params}["obstacles"]
        assert (p.type, p.default, tuple(p.choices)) == ("choice", "ribboned",
                                                         ("ribboned", "drawn", "all"))
    with pytest.raises(StyleError, match="drawn"):
        render_cube(manager, STYLE.format(args="(obstacles = some)", extra=""))


def test_drawn_runs_split_curves_where_no_layer_draws():
    """A curve drawn in part becomes its drawn runs (two points at least), open; a whole
    closed curve stays closed; each point keeps its index."""
    from stylekit.model.curves import Curves
    from stylekit.plugins.trimming import drawn_runs
    pts = np.zeros((9, 3))
    pts[:, 0] = np.arange(9)
    curves = Curves(pts, np.array([0, 6, 9]), {"screen": pts[:, :2].copy()},
                    {"closed": np.array([True, True])})
    drawn = np.array([1, 1, 0, 1, 0, 1, 1, 1, 1], bool)
    sub, idx = drawn_runs(curves, drawn)
    assert idx.tolist() == [0, 1, 6, 7, 8]
    assert sub.offsets.tolist() == [0, 2, 5]
    assert sub.curve_attrs["closed"].tolist() == [False, True]
    assert np.array_equal(sub.attrs["screen"], pts[idx, :2])
