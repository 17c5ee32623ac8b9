"""Fill patterns a regions block may name (``fill shadow pattern sketchy(angle = 30deg)``).

Each pattern declares its parameters like an algorithm does (type, default, unit,
range), so a style's arguments are checked where it is loaded; the stylize stage
(:mod:`stylekit.plugins.stylize.regionfill`) draws them.  For the stroke patterns
(hatch, sketchy, skeletal) the fill's ``color`` is the strokes' colour; the fill colour
(``fill shadow #d8c4a0 pattern ...``) still paints the region under them.
"""
from __future__ import annotations

from stylekit.registry import Param

#: pattern name -> (parameters, one-line description)
PATTERNS = {
    "hatch": ((
        Param("angle", "float", 45.0, "deg", -360.0, 360.0, "direction of the hatch lines"),
        Param("spacing", "float", 4.0, "px", 0.5, 200.0, "distance between hatch lines"),
        Param("width", "float", 0.8, "px", 0.05, 50.0, "hatch line width"),
    ), "straight parallel hatch lines clipped by the region"),
    "sketchy": ((
        Param("angle", "float", 45.0, "deg", -360.0, 360.0, "mean direction of the strokes"),
        Param("spacing", "float", 4.0, "px", 0.5, 200.0, "mean distance between strokes"),
        Param("width", "float", 0.8, "px", 0.05, 50.0, "stroke width"),
        Param("jitter", "float", 0.8, "px", 0.0, 50.0, "random offset of stroke ends"),
        Param("wobble", "float", 6.0, "deg", 0.0, 45.0, "random turn of each stroke"),
        Param("blur", "float", 0.5, "px", 0.0, 20.0, "softening (SVG Gaussian blur)"),
    ), "seeded scribbled hatching: strokes at an angle with jitter, clipped by the region "
       "and softened with a blur"),
    "blur": ((
        Param("radius", "float", 4.0, "px", 0.0, 100.0, "Gaussian blur standard deviation"),
        Param("feather", "int", 0, "count", 0, 32, "0: an SVG filter; N > 0: N nested "
              "translucent offsets of the region instead, which every SVG renderer draws "
              "alike (CairoSVG ignores blur filters)"),
    ), "the region's fill blurred (SVG feGaussianBlur, or feathered outlines): soft "
       "shading"),
    "turbulence": ((
        Param("scale", "float", 2.0, "px", 0.0, 50.0, "how far the outline is displaced"),
        Param("frequency", "float", 0.05, "", 0.001, 2.0, "noise frequency, per px"),
    ), "the region's outline displaced by seeded noise (feTurbulence + "
       "feDisplacementMap): a hand-cut look"),
    "gradient": ((
        Param("angle", "float", 90.0, "deg", -360.0, 360.0,
              "direction from the fill colour to the lighter end (90 = upwards)"),
        Param("amount", "float", 0.35, "", 0.0, 1.0, "how much lighter the far end is"),
    ), "a linear gradient across the region's box, from its colour to a lighter one"),
    "radial": ((
        Param("amount", "float", 0.35, "", 0.0, 1.0, "how much lighter the centre is"),
    ), "a radial gradient, lighter at the region's pole of inaccessibility"),
    "skeletal": ((
        Param("path", "str", "", "", doc="SVG file whose first <path> is the stroke shape "
              "(relative to the style file)"),
        Param("width", "float", 4.0, "px", 0.1, 100.0, "stroke width across the outline"),
        Param("length", "float", 40.0, "px", 1.0, 2000.0, "length of one copy of the shape"),
    ), "a user stroke shape mapped along the region's outline (skeletal strokes), "
       "repeated along its length"),
}
