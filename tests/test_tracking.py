"""Chain identity across frames (issue 21, temporal): the ``chain`` curve attribute, the
SVG's ``data-chain``, and lengths held through frame-to-frame jitter."""
from __future__ import annotations

import re
from types import SimpleNamespace

import numpy as np
import trimesh

from stylekit.animation import Turntable, animate
from stylekit.dsl.env import layer_env
from stylekit.dsl.load import load_style
from stylekit.manager import load_manager
from stylekit.model.curves import KIND_CODE, Curves, kind_bit
from stylekit.plugins.chaining.tracking import HOLD_PX, held_lengths


def _outline_chains(result):
    c = result.stages["chaining"]
    length = c.screen_lengths()
    on = c.curve_attrs["outline"] & (length > 40)
    return dict(zip(c.curve_attrs["chain"][on].tolist(), length[on].tolist()))


def test_turntable_keeps_the_outline_chain_ids(tmp_path):
    knot = trimesh.creation.torus(1.0, 0.35, major_sections=48, minor_sections=16)
    knot.apply_transform(trimesh.transformations.rotation_matrix(1.1, (1, 0, 0)))
    frames = []
    res = animate([knot], out_dir=tmp_path, style="inside-outside", motion=Turntable(24),
                  frames=5, size=(256, 256),
                  on_frame=lambda i, scene, r: frames.append(_outline_chains(r)))
    first = frames[0]
    assert first  # the torus's outline
    for later in frames[1:]:
        assert set(later) == set(first)  # every outline loop keeps its id
    # the SVG tags strokes and ribbon pieces with their chain
    text = res.frames[2].read_text()
    tagged = re.findall(r'data-chain="(\d+)"', text)
    assert tagged and set(map(int, first)) <= set(map(int, tagged))


def test_single_render_has_no_chain_tag():
    import stylekit
    knot = trimesh.creation.torus(1.0, 0.35, major_sections=24, minor_sections=8)
    text = stylekit.render(knot, style="ink", size=(96, 96)).svg
    assert "data-kind" in text and "data-chain" not in text


def test_held_length_stays_through_jitter_and_follows_a_real_change():
    prev = np.array([12.4, 30.0, 12.4])
    of = np.array([0, 1, -1, 2])  # the third current chain is new
    now = held_lengths(np.array([11.7, 40.0, 11.7, 12.4 + 1.05 * max(HOLD_PX, 0.15 * 12.4)]),
                       of, prev)
    assert now[0] == 12.4       # jitter: held
    assert now[1] == 40.0       # grew by a third: follows
    assert now[2] == 11.7       # new chain: its own length
    assert now[3] > 12.4 + 1.5  # moved past the band: follows


def _ribbon_selection(length_px: float, held_px: float | None):
    """Whether inside-outside's ribbon layer selects a straight inner silhouette of
    ``length_px`` in an animation frame whose chaining held its length at ``held_px``."""
    mgr = load_manager()
    style = load_style("inside-outside", mgr.registry)
    layer = next(la for la in style.layers if la.name == "ribbons")
    n = 9
    x = np.linspace(100.0, 100.0 + length_px, n)
    screen = np.column_stack([x, np.full(n, 50.0)])
    curve_attrs = {"kind": np.array([KIND_CODE["silhouette"]], np.int8),
                   "nature": np.array([kind_bit("silhouette")], np.int32),
                   "closed": np.array([False]), "outline": np.array([False]),
                   "chain": np.array([7], np.int64)}
    if held_px is not None:
        curve_attrs["held_length"] = np.array([held_px])
    curves = Curves(np.column_stack([screen, np.ones(n)]), np.array([0, n]),
                    {"screen": screen, "depth": np.ones(n)}, curve_attrs)
    scene = SimpleNamespace(camera=SimpleNamespace(width=256, height=256), frame=0)
    ctx = SimpleNamespace(style=style, fps=24.0, scene=scene, previous=None,
                          registry=mgr.registry, warn=lambda m: None)
    _, keep = layer_env(ctx, curves, layer.program)
    return bool(keep.all())


def test_threshold_flicker_does_not_toggle_a_ribbon():
    # frame t: 12.4 px (over min_ribbon = 12 px); frame t+1, nearly the same: 11.7 px
    assert _ribbon_selection(12.4, 12.4)
    held = held_lengths(np.array([11.7]), np.array([0]), np.array([12.4]))[0]
    assert _ribbon_selection(11.7, held)        # held: still drawn
    assert not _ribbon_selection(11.7, None)    # without the hold it would toggle off
