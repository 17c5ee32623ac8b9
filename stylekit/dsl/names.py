"""What style expressions may name: per-point attributes and functions, with units.

Types are ``("num", UNIT)`` with UNIT one of "", "px", "deg", "wu", or "color", "bool",
"tags".  The README's language reference lists the same tables.
"""
from __future__ import annotations

# the kinds' docs live with the kinds; the language's name tables re-export them
from stylekit.model.kinds import KIND_DOCS  # noqa: F401

NUM = "num"

#: attribute -> (type, description with unit)
ATTRIBUTES = {
    "u": ((NUM, ""), "arc-length parameter along the curve, 0 at its start, 1 at its end"),
    "s": ((NUM, "px"), "arc length from the curve's start, px"),
    "v": ((NUM, ""), "across a ribbon: 0 at the curve, 1 at the ribbon's outer edge as "
                     "its width sets it (where trimming cuts the ribbon short, the fade is "
                     "cut off, not squeezed; a ribbon's color and opacity only: `opacity "
                     "0.6 * (1 - v)` fades it out away from the curve)"),
    "length": ((NUM, "px"), "the curve's projected length, px (in an animation held "
                            "through frame-to-frame jitter: `held_length`)"),
    "normal": ((NUM, "deg"), "direction of the curve's 2D normal, deg (0 = right, 90 = up "
                             "in the picture), on the side the surface leans to: a "
                             "silhouette's normal points away from the object; "
                             "`cos(normal - 45deg)` is 1 where it faces the upper right"),
    "area": ((NUM, ""), "area enclosed by the curve (closed curves; 0 when open) as a "
                        "fraction of the image: `area < 0.4%` picks small loops"),
    "depth": ((NUM, "wu"), "camera depth of the point, world units"),
    "depth01": ((NUM, ""), "camera depth normalised over the visible drawing: 0 at the "
                           "nearest visible point, 1 at the farthest (`width 1px + 2px * "
                           "(1 - depth01)`: thicker where nearer, no numbers from the model)"),
    "distance": ((NUM, "wu"), "distance from the eye to the point, world units"),
    "distance01": ((NUM, ""), "distance from the eye normalised over the visible drawing: "
                              "0 at the nearest visible point, 1 at the farthest"),
    "screen_size": ((NUM, "px"), "the size on screen of the object the curve lies on: the "
                                 "diagonal of its projected bounding box, px (`width "
                                 "screen_size / 400`: line weight that scales with the "
                                 "drawing)"),
    "curvature": ((NUM, ""), "screen-space turning per pixel at the point, radians per px"),
    "visibility": ((NUM, ""), "probability that the point is visible, 0..1"),
    "qi": ((NUM, ""), "quantitative invisibility: surfaces in front of the point (0 = "
                      "visible; hidden lines need `visibility: ray(hidden = on)`)"),
    "mask": ((NUM, ""), "painted line mask, 0..1: 1 on faces of an OBJ group named mask..., "
                        "else the vertex colours' red channel (select mask < 0.5)"),
    "ndotl": ((NUM, ""), "Lambertian shading n . l at the point, -1..1 (1 faces the light, "
                         "0 or less is self-shaded): the regions' light (the scene's, or "
                         "else from the viewer's upper left) and creased normals, on the "
                         "side the eye sees (`width 0.5px + 2.5px * (1 - "
                         "max(ndotl, 0))`: thicker where darker)"),
    "object": (("str", ""), "the name of the object (mesh) the point lies on: an OBJ "
                            "object or group, a glTF node, a USD prim's path; compare it "
                            "with a string (`select object == \"/World/Arm\"`); SVG items "
                            "of a scene of several objects carry it as `data-object`"),
    "frame": ((NUM, ""), "frame number (0 for a still)"),
    "pass": ((NUM, ""), "which pass of a layer's `repeat N` is drawn: 0, 1, ... N-1 (each "
                        "pass has its own noise; 0 without repeat)"),
    "time": ((NUM, ""), "time in seconds (frame / the run's fps; 0 for a still)"),
    "motion": ((NUM, "deg"), "direction of the point's screen velocity, deg (0 = right, "
                             "90 = up; 0 for a still)"),
    "speed": ((NUM, "px"), "screen speed of the point, px per frame (0 for a still)"),
    "kind": (("kind", ""), "the point's kinds (its curve's; on an outline chain, which "
                           "crosses kinds, the point's own); test with "
                           "`kind in {silhouette, crease}`"),
    "outline": (("bool", ""), "the point lies on the image's outline (the boundary of "
                              "what the object covers, one closed chain per loop): "
                              "`select outline`"),
}

#: function -> (minimum args, maximum args, description)
FUNCTIONS = {
    "taper": (2, 3, "taper(u, a[, b]): 0 at both ends rising linearly to 1 over the first "
                    "a and the last b (default a) of u"),
    "sin": (1, 1, "sin(x): x in deg, or radians when unitless"),
    "cos": (1, 1, "cos(x): x in deg, or radians when unitless"),
    "abs": (1, 1, "abs(x): keeps the unit"),
    "min": (2, 8, "min(a, b, ...): same units"),
    "max": (2, 8, "max(a, b, ...): same units"),
    "clamp": (3, 3, "clamp(x, lo, hi): same units"),
    "mix": (3, 3, "mix(a, b, t): a + (b - a) t for numbers of one unit or colours; t unitless"),
    "smoothstep": (3, 3, "smoothstep(e0, e1, x): 0 below e0, 1 above e1, smooth between"),
    "pow": (2, 2, "pow(x, y): unitless"),
    "sqrt": (1, 1, "sqrt(x): unitless; negative x gives 0 with a warning"),
    "rgb": (3, 4, "rgb(r, g, b[, a]): a colour from 0..255 channels (alpha 0..1)"),
    "hsl": (3, 4, "hsl(h, s, l[, a]): a colour from hue (deg), saturation and lightness "
                  "(0..1 or %), alpha 0..1"),
    "noise": (1, 2, "noise(x[, seed]): smooth value noise in -1..1, seeded by the style "
                    "seed and the curve's identity, so it is stable across frames"),
}

#: stroke / ribbon property -> expected type
PROPS = {"color": ("color", ""), "width": (NUM, "px"), "opacity": (NUM, ""),
         "cap": ("enum", ("butt", "round", "square")),
         "join": ("enum", ("miter", "round", "bevel")), "dash": (NUM, "px"),
         "dashoffset": (NUM, "px"), "shape": ("str", ""), "period": (NUM, "px")}
#: stroke properties a ribbon-less stroke reads only with ``shape`` (a skeletal stroke)
SHAPE_PROPS = frozenset({"period"})

#: ribbon property -> expected type (a ribbon's ends: ``taper`` narrows the width to 0
#: over the last min(2 x its width, a quarter of its length) px of an open end, ``round``
#: adds a quarter disc of the end's width, ``butt`` ends square; closed loops have none)
RIBBON_PROPS = {"color": ("color", ""), "width": (NUM, "px"), "opacity": (NUM, ""),
                "cap": ("enum", ("taper", "round", "butt"))}
#: one example per ribbon property (the language reference's ribbon table)
RIBBON_EXAMPLES = {"color": "ribbon inside width 3px color #6b6b6b",
                   "width": "ribbon outside width 12px * (1 - 0.75 * depth01)",
                   "opacity": "ribbon outside width 10px opacity 0.6 * (1 - v)",
                   "cap": "ribbon outside width 6px cap round"}
#: a ribbon's cap when its statement gives none
DEFAULT_RIBBON_CAP = "taper"
#: attributes only a ribbon's color and opacity may read
RIBBON_ONLY = frozenset({"v"})

#: colour names accepted where a colour is expected
COLOR_NAMES = {
    "black": "#000000", "white": "#ffffff", "red": "#ff0000", "green": "#008000",
    "blue": "#0000ff", "gray": "#808080", "grey": "#808080", "orange": "#ffa500",
    "yellow": "#ffff00", "purple": "#800080", "brown": "#a52a2a", "transparent": "#00000000",
}

#: what a fill's width and opacity may read per region: name -> (type, meaning)
REGION_ATTRS = {"area": ((NUM, ""), "the region's area, px^2 (a plain number)"),
                "radius": ((NUM, "px"), "the region's inscribed radius (its thickness / 2)")}
REGION_NAMES = frozenset(REGION_ATTRS)

#: style-language unit -> registry Param unit
PARAM_UNITS = {"px": "px", "deg": "deg", "wu": "world", "": ""}


def type_name(t) -> str:
    if t[0] == NUM:
        return f"a number in {t[1]}" if t[1] else "a plain number"
    return {"color": "a colour", "bool": "a boolean", "tags": "a set of names",
            "kind": "kind", "str": "a string"}.get(t[0], t[0])


#: one example per attribute, function, property and kind: a whole layer statement, so the
#: README's language reference shows each in use (a test loads every one in a style)
EXAMPLES = {
    # attributes
    "u": "stroke width 2px * taper(u, 0.2)",
    "s": "select s > 10px and s < length - 10px",
    "v": "ribbon outside width 8px color #ffb347 opacity 0.6 * (1 - v)",
    "length": "select length > 20px",
    "normal": "stroke color mix(#222222, #aaaaaa, 0.5 + 0.5 * cos(normal - 45deg))",
    "area": "select area < 0.4%",
    "depth": "stroke opacity clamp(4wu / depth, 0.2, 1)",
    "depth01": "stroke width 1px + 2px * (1 - depth01)",
    "distance": "stroke width clamp(10wu / distance * 1px, 0.5px, 3px)",
    "screen_size": "stroke width screen_size / 400",
    "distance01": "stroke opacity 1 - 0.6 * distance01",
    "curvature": "stroke width 1px + 20px * clamp(curvature, 0, 0.1)",
    "visibility": "select visibility > 0.8",
    "qi": "select qi == 0",
    "mask": "select mask < 0.5",
    "ndotl": "stroke width 0.5px + 2.5px * (1 - max(ndotl, 0))",
    "object": 'select object != "ground"',
    "outline": "select outline or kind in {silhouette, intersection}",
    "frame": "stroke width 1px + 0.5px * sin(frame * 15deg)",
    "pass": "stroke opacity 1 - 0.3 * pass",
    "time": "stroke width 1px + 0.5px * sin(time * 360deg)",
    "motion": "stroke color if cos(motion) > 0 then #aa2222 else #2222aa",
    "speed": "stroke width 1px + 0.1 * speed",
    "kind": "select kind in {silhouette, crease}",
    # functions
    "taper": "stroke width 3px * taper(u, 0.25)",
    "sin": "stroke width 1.5px + 0.5px * sin(u * 720deg)",
    "cos": "stroke width 1.5px + 0.5px * cos(u * 720deg)",
    "abs": "stroke width 0.5px + 2px * abs(u - 0.5)",
    "min": "stroke width min(3px, length / 20)",
    "max": "stroke width max(0.5px, 2px * (1 - depth01))",
    "clamp": "stroke width clamp(length / 50, 0.5px, 2px)",
    "mix": "stroke color mix(#000000, #ff8800, u)",
    "smoothstep": "stroke opacity smoothstep(0, 0.2, u)",
    "pow": "stroke width 2px * pow(1 - depth01, 2)",
    "sqrt": "stroke width 1px * sqrt(1 + u)",
    "rgb": "stroke color rgb(200, 80, 20)",
    "hsl": "stroke color hsl(200deg, 0.6, 0.4)",
    "noise": "stroke width 1px + 0.5px * noise(s / 10px)",
    # stroke and ribbon properties
    "color": "stroke color #1b1b1b",
    "width": "stroke width 1.5px",
    "opacity": "stroke opacity 60%",
    "cap": "stroke width 2px cap square",
    "join": "stroke width 2px join miter",
    "dash": "stroke width 1px dash 6px, 2px, 1px, 2px",
    "dashoffset": "stroke width 1px dash 4px dashoffset 2px",
    "shape": 'stroke shape "shapes/brush.svg" width 5px',
    "period": 'stroke shape "shapes/brush.svg" width 3px period 40px',
    # curve kinds
    "silhouette": "select kind in {silhouette}",
    "border": "select kind in {border}",
    "crease": "select kind in {crease}",
    "intersection": "select kind in {intersection}",
    "material": "select kind in {material}",
    "isophote": "select kind in {isophote}",
    "shadow-boundary": "select kind in {shadow-boundary}",
    "cast-shadow": "select kind in {cast-shadow}",
    "suggestive": "select kind in {suggestive}",
    "ribbon-inside": "ribbon inside width 3px color #555555",
    "ribbon-outside": "ribbon outside width 3px color #222222",
}


#: every statement of the language: (syntax, meaning, example) — the README's statement
#: table is generated from it and a test parses every example (top-level examples as a
#: style, layer statements inside a layer)
STATEMENTS = (
    ('style "NAME"', "the style's name (default: the file name)", 'style "my-ink"'),
    ('description "TEXT"', "one line shown by `stylekit styles`",
     'description "thin ink lines"'),
    ('extends "OTHER"', "inherit everything from OTHER; what this file declares replaces it: "
     "params, rules and layers by name, pipeline stages one by one, the regions block, the "
     "lights", 'extends "ink"'),
    ('use "OTHER"', "bring in only OTHER's params, rules and layers (a mixin)",
     'use "ink"'),
    ("seed N", "the seed of every random look (`noise`, `repeat`), so results are "
     "reproducible", "seed 7"),
    ("param NAME = VALUE [range LO to HI]", "a named value the rest of the file uses; "
     "`--set NAME=VALUE` overrides it (same type and unit, inside the range)",
     "param weight = 1.5px range 0.1px to 10px"),
    ("rule NAME = EXPRESSION", "a shared rule: a named selection or value any layer uses by "
     "name; it may read curve attributes, travels with `use`/`extends` like params, and may "
     "use other rules (not itself)", "rule rim = kind in {silhouette, border}"),
    ("drop layer NAME", "leave out a layer the style inherits (through `extends` or `use`); "
     "the other inherited layers keep their order",
     'extends "hidden-lines"  drop layer hidden'),
    ("light from WORDS / light world X, Y, Z", "a directional light when the scene has none "
     "(`--light` wins): camera-relative words joined by `-` (`upper-left`, `right`, "
     "`upper-left-behind`; without `front`/`behind` it also comes from the viewer's side), "
     "or a world direction towards the light; several lines, several lights",
     "light from upper-left"),
    ("pipeline { STAGE: ALGO(ARG = VALUE, ...), ... }", "algorithms per stage (`stylekit "
     "plugins` lists them with their parameters); `contours` and `trimming` take several; "
     "stages left out keep the defaults", "pipeline { visibility: ray(hidden = on) }"),
    ("layer NAME { ... }", "one SVG layer (`<g id=\"layer-NAME\">`, an Inkscape layer)",
     "layer ink { stroke width 1px }"),
    ("  select CONDITION", "which curves, or which parts of curves, the layer draws "
     "(default: all)", "select kind in {silhouette} and length > 10px"),
    ("  stroke PROPERTY VALUE ...", "draw them: `color`, `width`, `opacity`, `cap`, `join`, "
     "`dash`, `dashoffset`", "stroke color #222222 width 1.5px cap round"),
    ("  ribbon inside|outside|both PROPERTY VALUE ...", "a one-sided strip beside the curve "
     "(`color`, `width`, `opacity`, `cap` taper, round or butt; color and opacity may read "
     "`v`, across the ribbon; needs the orientation and trimming stages, see *Ribbons*)",
     "ribbon outside width 4px color #1b1b1b cap round"),
    ("  offset along normal by LENGTH", "shift the stroke sideways along the orientation "
     "stage's normal (in its place among the geometry statements)",
     "offset along normal by 1px * noise(s / 20px)"),
    ("  repeat N", "draw the layer's stroke N times (1-16), each pass with its own noise "
     "seed; `pass` is 0, 1, ...", "repeat 3"),
    ("  smooth TOL / polygonize TOL / stretch LEN / chord", "stroke geometry, applied in the "
     "layer's order: Bezier-smoothed within TOL px, simplified to straight segments within "
     "TOL px, both ends extended (negative: shortened) by LEN px, replaced by its straight "
     "chord (a guiding line); per-point paint follows the arc length", "smooth 0.8px"),
    ("regions { ... }", "filled regions (see *Filled regions*): `bands T, ...`, `specular "
     "K`, `fit TOL`, `elide AREA`, `grow D`, `sloppy D`, `fill CLASS [COLOUR] [color "
     "OUTLINE] [width W] [opacity O] [pattern NAME(ARG = VALUE, ...)]`; classes: lit, "
     "lit-N, shaded, shadow, specular, background",
     "regions { bands 0.5  fill lit-1 #fff6e2  fill lit-0 #e2c99a  fill shaded #a07850 }"),
)
