"""The live editor's page: one self-contained HTML document (inline CSS and JS, no
network but its own server).  Every 200 ms it asks ``/state?since=VERSION``; on a new
version it shows the SVG inline (the last good one stays while the style has an error),
the error text with its caret, the per-stage times and the camera as CLI options.  The
orbit buttons, the arrow keys, +/- and dragging over the picture post to
``/orbit``; ``0`` or "reset" posts to ``/reset``.
"""

PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>stylekit watch</title>
<style>
 body { font: 14px system-ui, sans-serif; margin: 0; display: flex; height: 100vh; }
 #main { flex: 1; display: flex; flex-direction: column; min-width: 0; }
 #picture { flex: 1; overflow: auto; background: #fff; cursor: grab; user-select: none; }
 #picture svg { max-width: 100%; height: auto; display: block; margin: auto; }
 #picture.stale { opacity: 0.45; }
 #error { display: none; margin: 0; padding: 8px 12px; background: #fff0f0; color: #a00;
          border-bottom: 1px solid #e99; white-space: pre; overflow-x: auto;
          font: 13px ui-monospace, monospace; }
 #side { width: 300px; padding: 10px 12px; background: #f4f4f4; border-left: 1px solid #ddd;
         overflow-y: auto; }
 #status.error { color: #a00; } #status.ok { color: #070; }
 table { border-collapse: collapse; width: 100%; font-size: 12px; }
 td { padding: 1px 4px; } td.s { text-align: right; font-variant-numeric: tabular-nums; }
 tr.total td { border-top: 1px solid #bbb; font-weight: bold; }
 #flags { display: block; word-break: break-all; background: #fff; padding: 6px;
          border: 1px solid #ccc; font: 12px ui-monospace, monospace; }
 .orbit button { width: 40px; height: 30px; margin: 2px; }
 h2 { font-size: 13px; margin: 14px 0 4px; text-transform: uppercase; color: #555; }
</style></head>
<body>
<div id="main">
 <pre id="error"></pre>
 <div id="picture"><p>rendering&hellip;</p></div>
</div>
<div id="side">
 <div><b>stylekit watch</b> <span id="status">starting</span></div>
 <div id="render-count" data-version="0"></div>
 <h2>Camera</h2>
 <div class="orbit">
  <button data-yaw="-10" title="rotate left (&larr;)">&larr;</button>
  <button data-pitch="10" title="up (&uarr;)">&uarr;</button>
  <button data-pitch="-10" title="down (&darr;)">&darr;</button>
  <button data-yaw="10" title="rotate right (&rarr;)">&rarr;</button><br>
  <button data-zoom="0.85" title="closer (+)">+</button>
  <button data-zoom="1.176" title="farther (-)">&minus;</button>
  <button id="reset" title="back to the start (0)">reset</button>
 </div>
 <code id="flags"></code>
 <button id="copy">copy</button>
 <h2>Times</h2>
 <table id="timings"></table>
 <div id="latency"></div>
 <h2>Warnings</h2>
 <div id="warnings">none</div>
 <h2>Watching</h2>
 <div id="files"></div>
</div>
<script>
"use strict";
let version = 0;
const seen = [];  // every version shown, for tests: the page followed the edits
const $ = (id) => document.getElementById(id);

function show(st) {
  if (st.svg !== undefined && st.svg !== null) {
    const at = st.svg.indexOf("<svg");
    $("picture").innerHTML = at >= 0 ? st.svg.slice(at) : st.svg;
  }
  const err = $("error");
  if (st.error) { err.textContent = st.error; err.style.display = "block"; }
  else { err.textContent = ""; err.style.display = "none"; }
  $("status").textContent = st.error ? "error" : "ok";
  $("status").className = st.error ? "error" : "ok";
  seen.push(st.version);
  $("render-count").dataset.version = st.version;
  $("render-count").dataset.seen = seen.join(",");
  $("render-count").textContent = "render " + st.version + ", " + st.faces + " faces";
  $("flags").textContent = st.flags;
  const rows = (st.timings || []).map(([name, s]) =>
    "<tr" + (name === "total" ? " class=total" : "") + "><td>" + name +
    "</td><td class=s>" + (s * 1000).toFixed(1) + " ms</td></tr>");
  $("timings").innerHTML = rows.join("");
  $("latency").textContent = st.latency === null ? "" :
    "change to picture: " + (st.latency * 1000).toFixed(0) + " ms";
  $("warnings").textContent = (st.warnings || []).join("\\n") || "none";
  $("files").textContent = (st.files || []).join("\\n");
  $("files").style.whiteSpace = "pre-wrap";
}

async function poll() {
  try {
    const r = await fetch("/state?since=" + version, {cache: "no-store"});
    const st = await r.json();
    $("picture").classList.toggle("stale", !!st.rendering && version > 0);
    if (st.version !== version && st.flags !== undefined) { version = st.version; show(st); }
  } catch (e) {
    $("status").textContent = "server gone";
    $("status").className = "error";
  }
  setTimeout(poll, 200);
}

async function post(path) {
  const r = await fetch(path, {method: "POST", cache: "no-store"});
  const st = await r.json();
  if (st.flags) { $("flags").textContent = st.flags; }
}
function orbit(yaw, pitch, zoom) {
  post("/orbit?yaw=" + yaw + "&pitch=" + pitch + "&zoom=" + zoom);
}

document.querySelectorAll(".orbit button[data-yaw], .orbit button[data-pitch], " +
                          ".orbit button[data-zoom]").forEach((b) => {
  b.onclick = () => orbit(b.dataset.yaw || 0, b.dataset.pitch || 0, b.dataset.zoom || 1);
});
$("reset").onclick = () => post("/reset");
$("copy").onclick = () => navigator.clipboard && navigator.clipboard.writeText(
  $("flags").textContent);
document.addEventListener("keydown", (e) => {
  const k = e.key;
  if (k === "ArrowLeft") orbit(-10, 0, 1);
  else if (k === "ArrowRight") orbit(10, 0, 1);
  else if (k === "ArrowUp") orbit(0, 10, 1);
  else if (k === "ArrowDown") orbit(0, -10, 1);
  else if (k === "+" || k === "=") orbit(0, 0, 0.85);
  else if (k === "-") orbit(0, 0, 1.176);
  else if (k === "0") post("/reset");
});
let drag = null;
$("picture").addEventListener("pointerdown", (e) => { drag = [e.clientX, e.clientY]; });
window.addEventListener("pointerup", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag[0], dy = e.clientY - drag[1];
  drag = null;
  if (Math.abs(dx) + Math.abs(dy) > 3) orbit(-dx * 0.4, dy * 0.4, 1);
});
$("picture").addEventListener("wheel", (e) => {
  e.preventDefault();
  orbit(0, 0, e.deltaY > 0 ? 1.1 : 0.91);
}, {passive: false});
poll();
</script>
</body></html>
"""
