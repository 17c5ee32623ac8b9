"""stylekit animate --format lottie (issue 25): the Lottie file passes the published
schema (the lottie-specs package), plays in an independent player (rlottie) whose every
frame matches the per-frame SVG rasterised by CairoSVG, keeps a continuing chain as one
shape keyed per frame, writes nothing twice, and is deterministic."""
from __future__ import annotations

import io
import json

import numpy as np
import pytest
import trimesh
from helpers import DATA, run_cli

from stylekit.animation import Turntable, animate
from stylekit.animation.tracks import continued_shares, result_items

SIZE = (200, 150)


def schema_errors(doc) -> list:
    """Messages of every violation of the Lottie schema (lottie-spec, lottie-specs)."""
    import jsonschema
    import lottie_specs
    validator = jsonschema.Draft202012Validator(lottie_specs.load_specs())
    return [f"{list(e.path)}: {e.message[:200]}" for e in validator.iter_errors(doc)]


def on_white(image) -> np.ndarray:
    """(H, W, 3) int RGB of a Pillow image composited over white."""
    from PIL import Image
    bg = Image.new("RGBA", image.size, (255, 255, 255, 255))
    bg.alpha_composite(image.convert("RGBA"))
    return np.asarray(bg.convert("RGB")).astype(int)


def svg_pixels(path, size) -> np.ndarray:
    """A frame SVG rasterised by CairoSVG at ``size``, over white."""
    import cairosvg
    from PIL import Image
    png = cairosvg.svg2png(url=str(path), output_width=size[0], output_height=size[1])
    return on_white(Image.open(io.BytesIO(png)))


def player_pixels(image) -> np.ndarray:
    """(H, W, 3) int RGB of an rlottie frame over white.  rlottie draws premultiplied
    alpha (a half-covered black pixel is 0, 0, 0, 128) and rlottie-python hands it to
    Pillow as it is, so it is composited as premultiplied: colour + (255 - alpha)."""
    rgba = np.asarray(image.convert("RGBA")).astype(int)
    return np.clip(rgba[..., :3] + (255 - rgba[..., 3:4]), 0, 255)


def close_share(a, b) -> float:
    """Share of pixels whose channels all differ by at most 32/255."""
    return float((np.abs(a - b).max(axis=2) <= 32).mean())


def player_matches(result, size) -> list:
    """Per frame: the share of pixels where rlottie's frame k matches frame k's SVG."""
    from rlottie_python import LottieAnimation
    anim = LottieAnimation.from_file(str(result.lottie))
    assert tuple(anim.lottie_animation_get_size()) == tuple(size)
    assert anim.lottie_animation_get_framerate() == result.fps
    return [close_share(player_pixels(anim.render_pillow_frame(frame_num=k)),
                        svg_pixels(path, size)) for k, path in enumerate(result.frames)]


def _animate(tmp_path, name, model=None, **kw):
    frames = []
    kw.setdefault("size", SIZE)
    res = animate(model, tmp_path / name, lottie=True, svg_anim=True, demo=model is None,
                  on_frame=lambda i, s, r: frames.append(result_items(r)[0]), **kw)
    return res, frames


@pytest.mark.parametrize("style", [None, "inside-outside", "clipart-toon", "camera-glow",
                                   pytest.param("vague-shading", marks=pytest.mark.slow)])
def test_the_demo_lottie_is_valid_and_rlottie_draws_every_frame_as_the_svg(tmp_path, style):
    pytest.importorskip("rlottie_python")
    res, _ = _animate(tmp_path, "demo", style=style, frames=5, fps=12)
    doc = json.loads(res.lottie.read_text())
    assert schema_errors(doc) == []
    assert doc["fr"] == 12 and (doc["ip"], doc["op"]) == (0, 5)
    assert (doc["w"], doc["h"]) == SIZE
    matches = player_matches(res, SIZE)
    assert min(matches) >= 0.99, matches
    # the frames really differ (a player stuck on one frame would not pass)
    first, later = (svg_pixels(res.frames[k], SIZE) for k in (0, 4))
    assert close_share(first, later) < 0.99


def test_a_shared_sequence_plays_in_rlottie_as_its_frames(tmp_path, shared):
    pytest.importorskip("rlottie_python")
    seq = shared / "models" / "sequences" / "faerie_run"
    res, _ = _animate(tmp_path, "faerie", sorted(seq.glob("*.obj")), style="inside-outside",
                      weld=False, up=(0, 0, 1), size=(240, 240), fps=6)
    assert len(res.frames) == 6
    assert schema_errors(json.loads(res.lottie.read_text())) == []
    matches = player_matches(res, (240, 240))
    assert min(matches) >= 0.99, matches


def test_one_layer_per_style_layer_and_a_continuing_chain_is_one_keyed_shape(tmp_path):
    res, frames = _animate(tmp_path, "ele", DATA / "elephant.off", style="inside-outside",
                           motion=Turntable(20), frames=5, up=(0, 0, 1))
    doc = json.loads(res.lottie.read_text())
    # one precomposition per style layer, stacked as the SVG's layers (Lottie: top first)
    import re
    svg_layers = re.findall(r'inkscape:label="([^"]+)"', res.frames[0].read_text())
    assert [layer["nm"] for layer in doc["layers"]] == svg_layers[::-1]
    assert [layer["ty"] for layer in doc["layers"]] == [0] * len(svg_layers)
    ribbons = [a for a in doc["assets"] if a["nm"] == "ribbons"][0]
    shapes = ribbons["layers"]
    keyed = [s for s in shapes if s["nm"].startswith("chain ")]
    assert keyed and all(s["ty"] == 4 for s in shapes)
    # the outline's outside ribbon lasts all frames: one shape, its path keyed per frame
    longest = max(keyed, key=lambda s: s["op"] - s["ip"])
    assert (longest["ip"], longest["op"]) == (0, 5)
    path = longest["shapes"][0]["ks"]
    assert path["a"] == 1 and [k["t"] for k in path["k"]] == [0, 1, 2, 3, 4]
    assert all(k["h"] == 1 for k in path["k"])  # each frame exactly as rendered
    # constant paint is static, not keyed
    fill = [s for s in longest["shapes"] if s["ty"] == "fl"][0]
    assert fill["c"]["a"] == 0 and fill["o"]["a"] == 0
    # every frame's chain ids are the SVG's data-chain values
    text = res.frames[2].read_text()
    svg_chains = set(map(int, re.findall(r'data-chain="(\d+)"', text)))
    assert {it.key[0] for _, items in frames[2] for it in items} == svg_chains
    # a shape born later or gone earlier has those in and out points
    for s in keyed:
        assert 0 <= s["ip"] < s["op"] <= 5
        if s["op"] < 5:  # and is transparent from its out point (rlottie draws op too)
            assert s["ks"]["o"]["k"][-1] == {"t": s["op"], "s": [0], "h": 1}


def test_a_still_animation_writes_each_shape_once(tmp_path):
    box = trimesh.creation.box()
    res, _ = _animate(tmp_path, "still", [box, box, box, box], style="clipart-toon",
                      lights=[(1, 2, 3)], camera=None, eye=(2.6, -3.4, 2.2),
                      target=(0, 0, 0), up=(0, 0, 1))
    doc = json.loads(res.lottie.read_text())
    for asset in doc["assets"]:
        for layer in asset["layers"]:
            assert (layer["ip"], layer["op"]) == (0, 4)  # one run over every frame
            for shape in layer["shapes"]:
                if shape["ty"] == "sh":
                    assert shape["ks"]["a"] == 0  # not keyed: never changes
    one_frame = res.frames[0].stat().st_size
    assert res.lottie.stat().st_size < 2 * one_frame  # not four frames' worth


def test_the_same_animation_gives_the_same_bytes(tmp_path):
    a, _ = _animate(tmp_path, "a", frames=4)
    b, _ = _animate(tmp_path, "b", frames=4)
    assert a.lottie.read_bytes() == b.lottie.read_bytes()
    assert a.svg_anim.read_bytes() == b.svg_anim.read_bytes()


def test_coordinates_are_written_at_a_hundredth_of_a_pixel(tmp_path):
    res, _ = _animate(tmp_path, "d", frames=3)
    text = res.lottie.read_text()
    import re
    decimals = {len(m) for m in re.findall(r"\d\.(\d+)", text.split('"assets"')[1])}
    assert decimals and max(decimals) <= 4 and 2 in decimals  # colours 4, coordinates 2
    doc = json.loads(text)
    vs = [v for a in doc["assets"] for layer in a["layers"] for s in layer["shapes"]
          if s["ty"] == "sh" for k in ([s["ks"]["k"]] if s["ks"]["a"] == 0 else
                                       [key["s"][0] for key in s["ks"]["k"]])
          for v in k["v"]]
    assert np.allclose(np.round(np.array(vs, float), 2), np.array(vs, float))


def test_turntable_outline_length_mostly_continues_as_the_same_shapes(tmp_path):
    # identity: the share of each frame's outline length drawn by shapes of the frame
    # before (issue 25: >= 90 %), on the default style's strokes and on ribbons
    for style in (None, "inside-outside"):
        _, frames = _animate(tmp_path, f"tt-{style}", DATA / "elephant.off", style=style,
                             motion=Turntable(90), frames=13, up=(0, 0, 1), size=(320, 240))
        shares = continued_shares(frames)
        assert len(shares) == 12
        assert shares.min() >= 0.9, (style, np.round(shares, 3))
    # and it can fail: frames that share nothing continue nothing
    assert continued_shares([frames[0], frames[6]]).max() < 0.9


def test_the_demo_turntable_continues_every_frame_as_the_same_shapes(tmp_path):
    # the demo's camera orbits 7.5 degrees a frame: each silhouette slides over its
    # surface, and carried into the next frame most of a cylinder's lies just behind
    # the surface beside it (hidden); it is still the same curve (frames dipped to 82 %)
    frames = []
    animate(None, tmp_path / "d", demo=True, frames=48,
            on_frame=lambda i, s, r: frames.append(result_items(r)[0]))
    shares = continued_shares(frames)
    assert len(shares) == 47 and shares.min() >= 0.9, np.round(shares, 3)


def test_cli_lottie_to_one_file_and_a_file_output_with_the_wrong_format(tmp_path):
    r = run_cli("animate", "--demo", "--frames", "3", "--size", "80x60", "--format",
                "lottie", "-o", tmp_path / "shot.json", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.json"]  # that file only
    assert schema_errors(json.loads((tmp_path / "shot.json").read_text())) == []
    r = run_cli("animate", "--demo", "--frames", "3", "--format", "svg", "-o",
                tmp_path / "x.json", cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "x.json" in r.stderr and "--format lottie" in r.stderr
    r = run_cli("animate", "--demo", "--frames", "3", "--size", "80x60", "--format",
                "lottie", "--format", "svg-anim", "-o", tmp_path / "both", "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names = {p.name for p in (tmp_path / "both").iterdir()}
    assert {"animation.json", "animation.svg", "index.html", "frame_0002.svg"} <= names


def test_a_one_file_path_with_the_wrong_suffix_fails_before_any_frame(tmp_path):
    from stylekit.errors import UsageError
    with pytest.raises(UsageError, match=r"shot\.txt: a lottie file must end in \.json"):
        animate(demo=True, out_dir=None, lottie=tmp_path / "shot.txt", frames=2)
    assert list(tmp_path.iterdir()) == []
