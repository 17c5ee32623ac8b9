"""``OUT/index.html``: a self-contained flip-book of the frames (inline CSS and JS, no
network).  It shows ``frame_0000.svg`` ... by relative links (the page says it loads the
frame files beside it: moved alone it shows nothing), preloads them, and plays them at
the animation's frame rate: play/pause (also the space bar), a frame slider (also the
arrow keys), an fps field and the frame number, counted from 1 to N (the file of frame
``k`` is ``frame_{k-1:04d}.svg``).  It starts playing when opened.  The one-file outputs
(Lottie JSON, animated SVG) written beside it are linked.
"""
from __future__ import annotations

import html
import json
from pathlib import Path
from urllib.parse import quote

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body{{font-family:sans-serif;margin:1em;background:#fafafa}}
#view{{display:block;border:1px solid #ccc;background:#fff;max-width:100%;height:auto}}
#bar{{margin-top:.5em;display:flex;gap:.8em;align-items:center}}
#slider{{flex:1}} #fps{{width:4em}}
</style>
</head>
<body>
<h1>{title}</h1>
<p id="note">This page loads the frame files beside it (frame_0000.svg &hellip;); keep them in
its folder.{links}</p>
<img id="view" src="{first}" width="{width}" height="{height}" alt="frame 1">
<div id="bar">
<button id="play" type="button">pause</button>
<input id="slider" type="range" min="0" max="{last}" value="0" step="1" aria-label="frame">
<span id="label">frame 1 / {count}</span>
<label>fps <input id="fps" type="number" min="0.1" max="240" step="any" value="{fps}"></label>
</div>
<script>
"use strict";
const frames = {frames};
const view = document.getElementById("view"), slider = document.getElementById("slider");
const label = document.getElementById("label"), fpsField = document.getElementById("fps");
const button = document.getElementById("play");
// data-loaded: the frame the browser has decoded and shows (what tests check)
// (the index from 0, as data-frame; the label and alt count from 1)
view.addEventListener("load", () => view.setAttribute("data-loaded",
  String(parseInt(view.alt.slice(6), 10) - 1)));
const cache = frames.map(src => {{ const im = new Image(); im.src = src; return im; }});
let current = 0, playing = frames.length > 1, timer = null;
function show(i) {{
  current = ((i % frames.length) + frames.length) % frames.length;
  view.src = frames[current];
  view.alt = "frame " + (current + 1);
  view.setAttribute("data-frame", String(current));
  slider.value = String(current);
  label.textContent = "frame " + (current + 1) + " / " + frames.length;
}}
function fps() {{
  const v = parseFloat(fpsField.value);
  return v > 0 && isFinite(v) ? Math.min(v, 240) : {fps};
}}
function tick() {{
  if (!playing) return;
  show(current + 1);
  timer = setTimeout(tick, 1000 / fps());
}}
function setPlaying(on) {{
  playing = on && frames.length > 1;
  button.textContent = playing ? "pause" : "play";
  clearTimeout(timer);
  if (playing) timer = setTimeout(tick, 1000 / fps());
}}
button.addEventListener("click", () => setPlaying(!playing));
slider.addEventListener("input", () => {{ setPlaying(false); show(parseInt(slider.value, 10)); }});
fpsField.addEventListener("change", () => setPlaying(playing));
document.addEventListener("keydown", e => {{
  if (e.target === fpsField) return;
  if (e.key === " ") {{ e.preventDefault(); setPlaying(!playing); }}
  else if (e.key === "ArrowRight") {{ setPlaying(false); show(current + 1); }}
  else if (e.key === "ArrowLeft") {{ setPlaying(false); show(current - 1); }}
}});
show(0);
setPlaying(playing);
</script>
</body>
</html>
"""


#: how the page names each one-file output it links
LINK_NAMES = {"lottie": "Lottie JSON", "svg-anim": "animated SVG"}


def flipbook_html(frame_names: list, fps: float, size: tuple, title: str = "stylekit "
                  "animation", links=()) -> str:
    """The flip-book page.

    :param frame_names: the frames' file names relative to the page, in order.
    :param fps: initial playback rate, frames per second.
    :param size: (width, height) of the frames, px (the image's intrinsic size).
    :param links: ``(format, path relative to the page)`` of the one-file outputs
        (``"lottie"``, ``"svg-anim"``) to link.
    """
    urls = [quote(n) for n in frame_names]
    anchors = ", ".join(f'<a href="{html.escape(quote(Path(p).as_posix()))}" '
                        f'id="link-{html.escape(fmt)}">{LINK_NAMES.get(fmt, fmt)}</a>'
                        for fmt, p in links)
    more = f" The whole animation in one file: {anchors}." if anchors else ""
    # json.dumps of plain ASCII names; "</" cannot occur in a quoted file name
    return _PAGE.format(title=html.escape(title), first=html.escape(urls[0]),
                        width=int(size[0]), height=int(size[1]), last=len(urls) - 1,
                        count=len(urls), links=more,
                        fps=f"{float(fps):g}", frames=json.dumps(urls))
