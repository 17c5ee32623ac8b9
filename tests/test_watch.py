"""stylekit watch: the live style editor.  Without a browser: edits of the style, of a file
it extends and of the model show in /state; errors carry the CLI's text (line, column,
caret) and keep the last picture; orbit moves the camera and the printed flags render the
same picture.  In headless chromium: the page follows edits, shows the error with its
caret and recovers."""
from __future__ import annotations

import json
import re
import shlex
import shutil
import signal
import statistics
import subprocess
import time
import urllib.error
import urllib.request

import numpy as np
import pytest
from helpers import DATA, interruptible

import stylekit
from stylekit.live import orbit_camera
from stylekit.model.camera import Camera

#: fandisk.off: 12,946 faces, the test data's model nearest to 10K faces
MODEL = "fandisk.off"
BASE = 'style "mine"\nextends "ink"\n'


def style_text(ink="#000000", width="1px") -> str:
    return f"{BASE}param ink = {ink}\nparam width = {width}\n"


@pytest.fixture
def live(tmp_path):
    shutil.copy(DATA / MODEL, tmp_path / MODEL)
    (tmp_path / "mine.style").write_text(style_text())
    w = stylekit.watch(tmp_path / MODEL, tmp_path / "mine.style")
    try:
        st = w.wait(0, timeout=60)
        assert st["version"] == 1 and st["error"] is None, st["error"]
        yield w, tmp_path
    finally:
        w.stop()


def get(w, path="state") -> dict:
    with urllib.request.urlopen(w.url + path, timeout=10) as r:
        return json.load(r)


def post(w, path) -> dict:
    req = urllib.request.Request(w.url + path, method="POST")
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.load(r)


def until(w, test, timeout=10.0) -> dict:
    """Poll /state every 10 ms until ``test(state)``; fail after ``timeout`` s."""
    end = time.perf_counter() + timeout
    while time.perf_counter() < end:
        st = get(w)
        if test(st):
            return st
        time.sleep(0.01)
    raise AssertionError(f"state never matched; last: {st['version']} {st['error']}")


def test_an_edit_shows_in_state_within_a_second_on_a_13k_face_model(live):
    w, tmp = live
    assert w.url.startswith("http://127.0.0.1:") and get(w)["faces"] == 12946
    latencies = []
    for ink in ("#ff0000", "#00aa00", "#0000ff", "#aa00aa", "#00aaaa"):
        t0 = time.perf_counter()
        (tmp / "mine.style").write_text(style_text(ink))
        st = until(w, lambda s, ink=ink: s.get("svg") and f'stroke="{ink}"' in s["svg"])
        latencies.append(time.perf_counter() - t0)
        assert st["error"] is None and 'stroke="#000000"' not in st["svg"]
        assert [name for name, _ in st["timings"]][-1] == "total"
        assert {"contours", "visibility", "emit"} <= {name for name, _ in st["timings"]}
    print(f"edit to picture, {MODEL}: median {statistics.median(latencies):.3f} s, "
          f"max {max(latencies):.3f} s")
    assert max(latencies) <= 1.0, latencies


def test_a_style_error_shows_the_cli_text_and_keeps_the_picture(live, capsys):
    w, tmp = live
    before = get(w)
    (tmp / "mine.style").write_text(f"{BASE}param ink = #ff0000\nparam width = 2pz\n")
    st = until(w, lambda s: s["version"] > before["version"])
    assert st["error"] is not None and st["svg"] == before["svg"]
    lines = st["error"].splitlines()
    assert re.match(r"stylekit: .*mine\.style:4:16: error: ", lines[0]), lines[0]
    assert lines[1].strip() == "param width = 2pz" and lines[2].strip() == "^^"
    assert lines[2].index("^") == lines[1].index("pz")
    # exactly what `stylekit render` prints for the same file
    from stylekit.cli import main
    assert main(["render", str(tmp / MODEL), "--style", str(tmp / "mine.style"),
                 "-o", str(tmp / "x.svg")]) == 4
    assert capsys.readouterr().err == st["error"] + "\n"
    # fixed: the picture follows again and the error is gone
    (tmp / "mine.style").write_text(style_text("#ff0000", "2px"))
    st = until(w, lambda s: s.get("svg") and 'stroke="#ff0000"' in s["svg"])
    assert st["error"] is None and 'stroke-width="2' in st["svg"]


def test_an_edit_of_an_included_file_in_another_folder_re_renders(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "base.style").write_text('extends "ink"\nparam ink = #111111\n')
    (tmp_path / "top.style").write_text('extends "lib/base"\nparam width = 2px\n')
    with stylekit.watch(DATA / "cow.obj", tmp_path / "top.style") as w:
        st = w.wait(0, 60)
        assert 'stroke="#111111"' in st["svg"]
        assert str((tmp_path / "lib" / "base.style").resolve()) in st["files"]
        (tmp_path / "lib" / "base.style").write_text('extends "ink"\nparam ink = #ff0000\n')
        until(w, lambda s: 'stroke="#ff0000"' in s["svg"])
        # an include that does not exist yet is an error until it is written
        (tmp_path / "top.style").write_text('extends "later"\n')
        st = until(w, lambda s: s["error"] is not None)
        assert "cannot find style 'later'" in st["error"] and "top.style:1:9" in st["error"]
        (tmp_path / "later.style").write_text('extends "ink"\nparam ink = #0000ff\n')
        until(w, lambda s: s["error"] is None and 'stroke="#0000ff"' in s["svg"])


def test_a_changed_model_file_is_loaded_again(tmp_path):
    shutil.copy(DATA / "cow.obj", tmp_path / "model.obj")
    with stylekit.watch(tmp_path / "model.obj", "ink") as w:
        assert w.wait(0, 60)["faces"] == 5804
        (tmp_path / "model.obj").write_text("junk\n")  # half-written: an error, picture kept
        st = until(w, lambda s: s["error"] is not None)
        assert "model.obj" in st["error"] and st["svg"] and st["faces"] == 5804
        (tmp_path / "model.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                            "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
        st = until(w, lambda s: s["error"] is None and s["faces"] == 4)
        assert "load" in dict(st["timings"])


def test_orbit_moves_the_camera_and_its_flags_render_the_same_svg(live):
    w, tmp = live
    start = get(w)
    cam = post(w, "orbit?yaw=30&pitch=10&zoom=0.8")
    assert cam["flags"] != start["flags"] and cam["flags"].startswith("--eye ")
    eye = cam["flags"].split()[1].split(",")  # an orbited eye: 6 significant digits
    assert all(len(x.lstrip("-").replace(".", "").lstrip("0")) <= 6 for x in eye), eye
    st = until(w, lambda s: s["version"] > start["version"] and s["flags"] == cam["flags"])
    assert st["svg"] != start["svg"]
    # copy the flags to `stylekit render`: the same picture
    from stylekit.cli import main
    out = tmp / "copied.svg"
    assert main(["render", str(tmp / MODEL), "--style", str(tmp / "mine.style"), "-o",
                 str(out), *shlex.split(st["flags"])]) == 0
    assert out.read_text() == st["svg"]
    assert post(w, "reset")["flags"] == start["flags"]
    until(w, lambda s: s.get("svg") == start["svg"])
    with pytest.raises(urllib.error.HTTPError) as bad:
        post(w, "orbit?zoom=-1")
    assert bad.value.code == 400


def test_orbit_camera_keeps_the_target_and_distance():
    cam = Camera((0, 0, 5), (0, 0, 0), (0, 1, 0), 35, 640, 480)
    c = orbit_camera(cam, yaw=90)
    assert np.allclose(c.eye, (5, 0, 0)) and c.target == cam.target
    c = orbit_camera(cam, pitch=89.5)  # stops 1 degree short of straight above
    assert np.isclose(np.linalg.norm(c.eye), 5, rtol=1e-5)
    assert np.isclose(np.degrees(np.arccos(c.eye[1] / 5)), 1.0, atol=0.01)
    assert np.allclose(orbit_camera(cam, zoom=0.5).eye, (0, 0, 2.5))
    with pytest.raises(stylekit.errors.UsageError):
        orbit_camera(cam, zoom=0)


def test_a_burst_of_edits_renders_the_last_one_without_queueing_them_all(live):
    w, tmp = live
    v0 = get(w)["version"]
    for i in range(20):
        (tmp / "mine.style").write_text(style_text(f"#0000{i:02x}"))
        time.sleep(0.005)
    until(w, lambda s: s.get("svg") and 'stroke="#000013"' in s["svg"])
    time.sleep(0.3)
    assert get(w)["version"] - v0 < 20 and not get(w)["rendering"]


def test_the_server_is_loopback_only_and_refuses_other_hosts(live):
    w, _ = live
    with urllib.request.urlopen(w.url, timeout=10) as r:
        page = r.read().decode()
    assert "<title>stylekit watch</title>" in page and "http" not in page.split("<script>")[1]
    req = urllib.request.Request(w.url + "state", headers={"Host": "evil.example:80"})
    with pytest.raises(urllib.error.HTTPError) as refused:
        urllib.request.urlopen(req, timeout=10)
    assert refused.value.code == 403
    assert w.server.httpd.server_address[0] == "127.0.0.1"
    assert get(w, f"state?since={get(w)['version']}").keys() == {"version", "rendering"}


def test_the_command_prints_the_url_and_stops_on_ctrl_c(tmp_path):
    (tmp_path / "mine.style").write_text(style_text())
    p = subprocess.Popen(interruptible("stylekit", "watch", DATA / "cow.obj", "--style",
                                       tmp_path / "mine.style", "--eye", "-3,1,2"),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = p.stdout.readline()
        url = re.search(r"http://127\.0\.0\.1:\d+/", line).group(0)
        end = time.time() + 60
        while time.time() < end:
            with urllib.request.urlopen(url + "state", timeout=10) as r:
                st = json.load(r)
            if st["version"]:
                break
            time.sleep(0.05)
        assert st["svg"] and st["flags"].startswith("--eye -3,1,2 ")
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0, err
    assert "stylekit: render 1:" in err and err.rstrip().endswith("stylekit: stopped")
    assert "Traceback" not in err


def test_the_command_refuses_a_missing_style_or_model_in_one_line(tmp_path, capsys):
    from stylekit.cli import main
    assert main(["watch", str(DATA / "cow.obj"), "--style", "nosuch"]) == 4
    err = capsys.readouterr().err
    assert err.startswith("stylekit: error: nosuch: no such style") and err.count("\n") == 1
    assert main(["watch", str(tmp_path / "none.obj"), "--style", "ink"]) == 3
    assert capsys.readouterr().err.count("\n") == 1


# -- in a real headless browser ---------------------------------------------------------

def chromium(exe, tmp_path, url, *args, budget=3000, wait=False):
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu",
           f"--user-data-dir={tmp_path / 'profile'}", f"--virtual-time-budget={budget}",
           *args, url]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         cwd=tmp_path)
    return p if wait else finish(p)


def finish(p) -> str:
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err[-2000:]
    return out


@pytest.mark.browser
def test_the_page_follows_edits_shows_the_caret_and_recovers(browser, live):
    w, tmp = live
    # the page is open (it has polled) when the file changes: it shows the new picture
    p = chromium(browser, tmp, w.url, "--dump-dom", budget=30000, wait=True)
    end = time.time() + 20
    while w.server.polls == 0 and time.time() < end and p.poll() is None:
        time.sleep(0.02)
    (tmp / "mine.style").write_text(style_text("#ff0000", "3px"))
    dom = finish(p)
    seen = re.search(r'data-seen="([\d,]+)"', dom).group(1).split(",")
    assert seen[0] == "1" and len(seen) >= 2, seen  # the first picture, then the edit's
    assert 'stroke="#ff0000"' in dom and 'stroke="#000000"' not in dom
    # a malformed style: the error with its caret, the last picture still there
    (tmp / "mine.style").write_text(f"{BASE}param ink = #00ff00\nparam width = 3pz\n")
    until(w, lambda s: s["error"] is not None)
    dom = chromium(browser, tmp, w.url, "--dump-dom")
    error = re.search(r'<pre id="error"[^>]*>(.*?)</pre>', dom, re.S).group(1)
    assert "mine.style:4:16: error:" in error and "    param width = 3pz\n" in error
    assert error.rstrip().endswith("^^") and 'stroke="#ff0000"' in dom
    # fixed: the picture in the new colour, drawn (pixels), and no error
    (tmp / "mine.style").write_text(style_text("#00ff00", "4px"))
    until(w, lambda s: s["error"] is None and 'stroke="#00ff00"' in (s["svg"] or ""))
    from PIL import Image
    # a busy machine can take the screenshot before the page's first fetch has drawn the
    # picture (a blank page: no green, no red); longer budgets then, three tries
    for budget in (3000, 10000, 30000):
        chromium(browser, tmp, w.url, f"--screenshot={tmp / 'page.png'}",
                 "--window-size=1400,900", budget=budget)
        rgb = np.asarray(Image.open(tmp / "page.png").convert("RGB")).astype(int)
        green = (rgb[..., 1] > 180) & (rgb[..., 0] < 100) & (rgb[..., 2] < 100)
        red = (rgb[..., 0] > 180) & (rgb[..., 1] < 100) & (rgb[..., 2] < 100)
        if green.any() or red.any():
            break
    assert green.sum() > 500 and red.sum() < 50, (green.sum(), red.sum())
    dom = chromium(browser, tmp, w.url, "--dump-dom")
    assert re.search(r'<pre id="error"[^>]*></pre>', dom) and 'stroke="#00ff00"' in dom
