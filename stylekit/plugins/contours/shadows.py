"""Cast-shadow contours (stage 1): the outline of shadows cast on other surfaces by the
scene's first light (:mod:`stylekit.geometry.castshadows`: the light's silhouette edges
sampled on screen, each sample's ray away from the light landing on another surface).
"""
from __future__ import annotations

from stylekit import hookimpl
from stylekit.geometry.castshadows import JOIN_PX, SPACING_PX, cast_shadow_segments
from stylekit.geometry.edgecurves import EDGE_ATTRS
from stylekit.plugins.contours.levelsets import light_direction
from stylekit.registry import Algorithm, Param


def cast_shadow(ctx, _data, spacing: float, join: float):
    """Cast-shadow contours from the first light: samples every ``spacing`` px, landings
    joined within ``join`` px (see :mod:`stylekit.geometry.castshadows`)."""
    return cast_shadow_segments(ctx.scene, light_direction(ctx, "cast_shadow"), spacing,
                                join)


@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "cast_shadow", cast_shadow, (
        Param("spacing", "float", SPACING_PX, "px", 0.1, 32.0,
              "screen spacing of the samples along the light's silhouette edges"),
        Param("join", "float", JOIN_PX, "px", 0.1, 100.0,
              "consecutive landing points further apart than this are not joined"),
    ), "Outline of the shadows cast on other surfaces by a directional light (needs "
       "--light): the light's silhouette edges projected along the light.",
        EDGE_ATTRS, concurrent=True, needs_light=True,
        emits=("cast-shadow",))]
