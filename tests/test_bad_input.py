"""Bad input, nothing lost (issue 14): hostile outputs, extreme scales, unbounded reads,
honest messages.

Every failing case asserts what docs/cli.md promises: the documented exit code, one line
on stderr (``stylekit: error: FILE: problem``) naming the file or option, no traceback, a
pre-existing output file untouched and no temporary file left behind.  Special files are
made in ``tmp_path`` only (a FIFO, symlinks); nothing here writes outside it.
"""
from __future__ import annotations

import errno
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest
from helpers import DATA, densify, interruptible, run_cli, svg_paths

from stylekit.cli import main
from stylekit.errors import ExitCode

OLD = "old contents\n"


# -- helpers --------------------------------------------------------------------------------

def _tetra_obj() -> str:
    return ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
            "f 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n")


@pytest.fixture
def mesh(tmp_path):
    """A small closed mesh (a tetrahedron) as an OBJ file in tmp_path."""
    p = tmp_path / "tetra.obj"
    p.write_text(_tetra_obj())
    return p


@pytest.fixture
def old(tmp_path):
    """A pre-existing output file that no failing run may touch."""
    p = tmp_path / "old.svg"
    p.write_text(OLD)
    return p


def _no_temporaries(*folders):
    for folder in folders:
        left = [p.name for p in folder.iterdir() if p.name.endswith(".tmp")]
        assert not left, left


def _fails(capsys, argv, code, name, message, keep=()):
    """Run ``stylekit ARGV`` in process and check the one-line error promise."""
    got = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert got == code, err
    assert len(lines) == 1, err
    assert lines[0].startswith("stylekit: error: "), err
    assert str(name) in lines[0], err
    assert message in lines[0], err
    assert "Traceback" not in err
    for p in keep:
        assert p.read_text() == OLD
        _no_temporaries(p.parent)
    return lines[0]


def _f1(a, b, tol=1.0) -> float:
    """F1 of two drawings' path points (densified every 0.25 px) at ``tol`` px."""
    from scipy.spatial import cKDTree

    def pts(svg):
        ps = [densify(p, 0.25) for _, p, _ in svg_paths(svg)]
        return np.concatenate(ps) if ps else np.zeros((0, 2))
    pa, pb = pts(a), pts(b)
    if len(pa) == 0 or len(pb) == 0:
        return float(len(pa) == len(pb))
    precision = float(np.mean(cKDTree(pb).query(pa)[0] <= tol))
    recall = float(np.mean(cKDTree(pa).query(pb)[0] <= tol))
    return 0.0 if precision + recall == 0 else 2 * precision * recall / (precision + recall)


def _reader(path, got: list, stop: threading.Event):
    """Read a FIFO until its writer closes it (opened non-blocking, so a test that never
    writes does not hang)."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    chunks, seen_writer = [], False
    try:
        while not stop.is_set():
            try:
                b = os.read(fd, 65536)
            except BlockingIOError:  # a writer is connected, nothing to read yet
                seen_writer = True
                time.sleep(0.005)
                continue
            if b:
                chunks.append(b)
                seen_writer = True
            elif seen_writer:
                break
            else:
                time.sleep(0.005)  # no writer yet
    finally:
        os.close(fd)
        got.append(b"".join(chunks))


# -- 1. special files and symlinks as outputs ----------------------------------------------

def _render_into_fifo(mesh, fifo, output) -> list:
    """Render to ``output`` (the FIFO or a link to it) while a thread reads the FIFO;
    the chunks read."""
    got, stop = [], threading.Event()
    t = threading.Thread(target=_reader, args=(fifo, got, stop))
    t.start()
    try:
        assert main(["render", str(mesh), "-o", str(output), "--size", "200x150"]) == 0
    finally:
        time.sleep(0.05)
        stop.set()
        t.join(10)
    return got


def test_fifo_output_is_streamed_into_not_replaced(tmp_path, mesh):
    fifo = tmp_path / "pipe.svg"
    os.mkfifo(fifo)
    got = _render_into_fifo(mesh, fifo, fifo)
    assert got and got[0].startswith(b"<?xml")
    import stat
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # still a pipe, not a plain file
    _no_temporaries(tmp_path)


def test_symlink_output_writes_its_target_and_keeps_the_link(tmp_path, mesh):
    target = tmp_path / "real.svg"
    target.write_text(OLD)
    link = tmp_path / "link.svg"
    link.symlink_to(target.name)
    assert main(["render", str(mesh), "-o", str(link), "--size", "200x150"]) == 0
    assert link.is_symlink() and os.readlink(link) == target.name
    assert target.read_text().startswith("<?xml")
    # a dangling link is written at its target too
    dangling = tmp_path / "dangling.svg"
    dangling.symlink_to("made.svg")
    assert main(["render", str(mesh), "-o", str(dangling), "--size", "200x150"]) == 0
    assert dangling.is_symlink() and (tmp_path / "made.svg").read_text().startswith("<?xml")
    _no_temporaries(tmp_path)


def test_symlink_to_a_fifo_streams_into_the_fifo(tmp_path, mesh):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    link = tmp_path / "lnk.svg"
    link.symlink_to(fifo)
    got = _render_into_fifo(mesh, fifo, link)
    assert got and got[0].startswith(b"<?xml")
    assert link.is_symlink()
    _no_temporaries(tmp_path)


# -- 2. a failed run leaves every existing output as it was -----------------------------------

def test_failed_dump_does_not_replace_the_existing_svg(tmp_path, capsys, mesh, old):
    # the case: the SVG used to be replaced before the dump failed
    _fails(capsys, ["render", mesh, "-o", old, "--dump", tmp_path / "nodir" / "d.json"],
           ExitCode.OUTPUT_ERROR, "nodir/d.json", "does not exist", keep=[old])


def test_failed_render_keeps_svg_and_dump(tmp_path, capsys, old):
    dump = tmp_path / "d.json"
    dump.write_text(OLD)
    bad = tmp_path / "bad.off"
    bad.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 9\n")
    _fails(capsys, ["render", bad, "-o", old, "--dump", dump], ExitCode.INPUT_ERROR, bad,
           "refers to vertex", keep=[old, dump])


def test_a_write_failure_of_one_output_commits_none(tmp_path, capsys, mesh, old,
                                                    monkeypatch):
    dump = tmp_path / "d.json"
    dump.write_text(OLD)
    chmod = os.chmod

    def disk_full_on_the_dump(path, *a, **k):  # the last step of filling a temporary
        if ".d.json." in os.fspath(path):
            raise OSError(errno.ENOSPC, "No space left on device")
        chmod(path, *a, **k)
    monkeypatch.setattr(os, "chmod", disk_full_on_the_dump)
    _fails(capsys, ["render", mesh, "-o", old, "--dump", dump], ExitCode.OUTPUT_ERROR, dump,
           "No space left", keep=[old, dump])


# -- 3. write failures are exit 7, naming the file ------------------------------------------

def test_read_only_folder_is_an_output_error(tmp_path, capsys, mesh, monkeypatch):
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:  # root writes anywhere: make the folder refuse the temporary
        import tempfile

        def refuse(*a, **k):
            raise OSError(errno.EROFS, "Read-only file system")
        monkeypatch.setattr(tempfile, "mkstemp", refuse)
    else:
        ro.chmod(0o555)
    try:
        _fails(capsys, ["render", mesh, "-o", ro / "x.svg"], ExitCode.OUTPUT_ERROR,
               ro / "x.svg", "cannot write")
    finally:
        ro.chmod(0o755)
    assert list(ro.iterdir()) == []


def test_long_legal_name_is_written_and_an_illegal_one_is_an_error(tmp_path, capsys, mesh):
    long = tmp_path / ("n" * 236 + ".svg")  # 240 characters: legal, its old temp name not
    assert main(["render", str(mesh), "-o", str(long), "--size", "200x150"]) == 0
    assert long.read_text().startswith("<?xml")
    capsys.readouterr()
    too_long = tmp_path / ("n" * 300 + ".svg")
    _fails(capsys, ["render", mesh, "-o", too_long], ExitCode.OUTPUT_ERROR, too_long.name[:50],
           "too long")
    _no_temporaries(tmp_path)


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_proc_target_is_an_output_error(capsys, mesh):
    # nothing can be created in /proc: the temporary file fails, before any rendering
    _fails(capsys, ["render", mesh, "-o", "/proc/self/stylekit-test.svg"],
           ExitCode.OUTPUT_ERROR, "/proc/self/stylekit-test.svg", "cannot write")


def test_folder_names_as_outputs_are_errors(tmp_path, capsys, mesh):
    (tmp_path / "out").mkdir()
    _fails(capsys, ["render", mesh, "-o", f"{tmp_path}/out/newdir/"], ExitCode.OUTPUT_ERROR,
           "out/newdir/", "folder name")
    assert not (tmp_path / "out" / "newdir").exists() and not list((tmp_path / "out").iterdir())
    _fails(capsys, ["render", mesh, "-o", tmp_path / "out"], ExitCode.OUTPUT_ERROR,
           tmp_path / "out", "is a directory")


def test_empty_output_names_are_usage_errors(capsys, mesh, old):
    _fails(capsys, ["render", mesh, "-o", ""], ExitCode.USAGE_ERROR, "-o", "needs a file name")
    _fails(capsys, ["render", mesh, "-o", old, "--dump", ""], ExitCode.USAGE_ERROR, "--dump",
           "needs a file name", keep=[old])


# -- 4. extreme scales and offsets ----------------------------------------------------------

#: Every contour kind but suggestive (being rewritten elsewhere; it was checked by hand).
ALL_KINDS = ("silhouette, crease, border, material, intersection, smooth_silhouette, "
             "isophote(value = 0.5), shadow_boundary, cast_shadow")
SWEEP = [(1e-12, 0.0), (1e-6, 0.0), (1e6, 0.0), (1e12, 0.0), (1e15, 0.0), (1.0, 1e6),
         (1.0, 1e12), (1e6, 1e12), (1e12, 1e12), (1e-12, 1.0)]
OTHER_VISIBILITY = [("voting", s) for s in ((1e-12, 0.0), (1e15, 0.0), (1.0, 1e12))] + \
    [("exact", s) for s in ((1e-12, 0.0), (1e15, 0.0), (1.0, 1e12))] + \
    [("ray(hidden = on)", s) for s in ((1e-12, 0.0), (1e15, 0.0), (1.0, 1e12))]
_REFS: dict = {}


def _demo_svg(tmp_path_factory, visibility, scale, offset):
    """The demo scene (sphere, ring through it, box, open tube, ground; a light) scaled
    and moved, framed by the default camera, with every contour kind."""
    import stylekit
    from stylekit.demo import demo_lights, demo_meshes
    from stylekit.model.scene import Mesh
    key = visibility
    style = tmp_path_factory.getbasetemp() / f"all-{abs(hash(visibility))}.style"
    if not style.exists():
        style.write_text(f'style "all"\npipeline {{\n  contours: {ALL_KINDS}\n'
                         f'  visibility: {visibility}\n}}\nlayer ink {{ stroke width 1px }}\n')
    meshes = [Mesh(m.name, m.vertices * scale + offset, m.faces) for m in demo_meshes()]
    svg = stylekit.render(meshes, style=str(style), lights=demo_lights(), up=(0, 0, 1),
                          size=(640, 480)).svg
    if (scale, offset) == (1.0, 0.0):
        _REFS[key] = svg
    return svg


def _ref(tmp_path_factory, visibility):
    if visibility not in _REFS:
        _demo_svg(tmp_path_factory, visibility, 1.0, 0.0)
    return _REFS[visibility]


@pytest.mark.parametrize("visibility,scale_offset", [("ray", s) for s in SWEEP] +
                         OTHER_VISIBILITY, ids=lambda v: str(v))
def test_scale_sweep_draws_the_unit_picture(tmp_path_factory, visibility, scale_offset):
    scale, offset = scale_offset
    ref = _ref(tmp_path_factory, visibility)
    svg = _demo_svg(tmp_path_factory, visibility, scale, offset)
    f1 = _f1(svg, ref)
    assert f1 >= 0.99, (visibility, scale, offset, f1)
    kinds = {k for k, _, _ in svg_paths(svg)}
    assert kinds == {k for k, _, _ in svg_paths(ref)}, kinds


@pytest.mark.parametrize("scale", [1e-12, 1e15])
def test_scaled_mesh_file_draws_the_unit_picture(tmp_path, capsys, scale):
    # through the loader (weld, degenerate faces, winding) and the CLI
    from stylekit.io.meshes import load_mesh
    m = load_mesh(DATA / "cow.obj").meshes[0]
    for name, s in (("unit.off", 1.0), ("scaled.off", scale)):
        lines = [f"{x!r} {y!r} {z!r}" for x, y, z in (m.vertices * s).tolist()]
        faces = [f"3 {a} {b} {c}" for a, b, c in m.faces.tolist()]
        (tmp_path / name).write_text(f"OFF\n{len(lines)} {len(faces)} 0\n" +
                                     "\n".join(lines + faces) + "\n")
        assert main(["render", str(tmp_path / name), "-o", str(tmp_path / f"{name}.svg"),
                     "--size", "640x480"]) == 0
    assert capsys.readouterr().err == ""
    assert _f1((tmp_path / "scaled.off.svg").read_text(),
               (tmp_path / "unit.off.svg").read_text()) >= 0.99


@pytest.mark.parametrize("coord,message", [
    ("1e300", "too large to draw"), ("1e308", "too large to draw"),
    ("1e-300", "too small to draw"),
])
def test_undrawable_coordinates_are_one_line_errors(tmp_path, capsys, old, coord, message):
    p = tmp_path / "huge.off"
    p.write_text(f"OFF\n4 4 0\n0 0 0\n{coord} 0 0\n0 {coord} 0\n0 0 {coord}\n"
                 "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n")
    _fails(capsys, ["render", p, "-o", old], ExitCode.INPUT_ERROR, p, message, keep=[old])


# -- 5. numpy warnings and honest camera / light messages -----------------------------------

def test_far_eye_is_called_far_not_parallel(capsys, mesh, old):
    line = _fails(capsys, ["render", mesh, "-o", old, "--eye", "1e300,0,0"],
                  ExitCode.USAGE_ERROR, "camera eye 1e+300,0,0", "scene radii", keep=[old])
    assert "parallel" not in line


def test_tiny_up_is_a_direction_like_any_other(tmp_path, mesh):
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    assert main(["render", str(mesh), "-o", str(a), "--up", "1e-300,0,0"]) == 0
    assert main(["render", str(mesh), "-o", str(b), "--up", "1,0,0"]) == 0
    assert a.read_text() == b.read_text()


def test_up_really_parallel_says_so(capsys, mesh, old):
    _fails(capsys, ["render", mesh, "-o", old, "--eye", "0,0,5", "--target", "0,0,0", "--up",
                    "0,0,-3"], ExitCode.USAGE_ERROR, "camera up 0,0,-3", "parallel",
           keep=[old])


def test_zero_light_is_a_usage_error_and_a_tiny_one_is_fine(tmp_path, capsys, mesh, old):
    _fails(capsys, ["render", mesh, "-o", old, "--light", "0,0,0"], ExitCode.USAGE_ERROR,
           "light direction", "0,0,0", keep=[old])
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    for out, light in ((a, "1e-300,2e-300,3e-300"), (b, "1,2,3")):
        assert main(["render", str(mesh), "-o", str(out), "--style", "shadow-edges",
                     "--light", light]) == 0
    assert a.read_text() == b.read_text()


WARNS = '''
import numpy as np
from stylekit import hookimpl
from stylekit.registry import Algorithm
from stylekit.plugins.contours.edges import border

def overflowing(ctx, data):
    np.float64(1e308) * np.float64(10.0)  # a numpy RuntimeWarning, as a bug would raise
    return border(ctx, data)

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "overflowing", overflowing, (), "Warns.")]
'''


def test_a_stray_numpy_warning_is_one_stylekit_line(tmp_path, mesh):
    # in a subprocess: pytest itself turns the warning into an error (pyproject.toml)
    plug = tmp_path / "warnplug.py"
    plug.write_text(WARNS)
    style = tmp_path / "w.style"
    style.write_text('style "w"\npipeline {\n  contours: silhouette, overflowing\n}\n'
                     'layer ink { stroke width 1px }\n')
    r = run_cli("render", mesh, "-o", tmp_path / "w.svg", "--plugin", plug, "--style", style)
    assert r.returncode == 0, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("stylekit: warning: RuntimeWarning: "
                                                   "overflow"), r.stderr


# -- 6. unbounded reads -------------------------------------------------------------------

def test_fifo_as_mesh_is_refused_without_opening_it(tmp_path, capsys, old):
    fifo = tmp_path / "x.obj"
    os.mkfifo(fifo)
    stop = threading.Event()

    def feed():
        # if the loader ever opens the FIFO (the old code), give it a byte and EOF so the
        # test fails on the message instead of hanging
        while not stop.is_set():
            try:
                fd = os.open(fifo, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:  # ENXIO: nobody is reading
                time.sleep(0.01)
                continue
            os.write(fd, b"#\n")
            os.close(fd)
            return
    t = threading.Thread(target=feed)
    t.start()
    try:
        _fails(capsys, ["render", fifo, "-o", old], ExitCode.INPUT_ERROR, fifo, "FIFO",
               keep=[old])
    finally:
        stop.set()
        t.join(10)


def test_character_device_as_mesh_is_refused(tmp_path, capsys, old):
    # a link in tmp_path to /dev/null: the loader only looks at it (stat), never writes
    link = tmp_path / "dev.obj"
    link.symlink_to(os.devnull)
    _fails(capsys, ["render", link, "-o", old], ExitCode.INPUT_ERROR, link,
           "character device", keep=[old])


@pytest.mark.parametrize("name,content,message", [
    ("big.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
     b"property float x\nproperty float y\nproperty float z\nend_header\n" + b"\0" * 60,
     "promises 1000000000000 vertex"),
    ("big_ascii.ply", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
     b"property float y\nproperty float z\nelement face 1000000000000\n"
     b"property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
     "promises 1000000000000 face"),
    ("big.off", b"OFF\n1000000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
     "promises 1000000000000 vertices"),
    ("neglist.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
     b"property float x\nproperty float y\nproperty float z\nelement face 1\n"
     b"property list char int vertex_indices\nend_header\n" + b"\0" * 36 + b"\xff" +
     b"\0" * 12, "list of -1 entries"),
])
def test_headers_cannot_promise_more_than_the_file_holds(tmp_path, capsys, old, name,
                                                         content, message):
    p = tmp_path / name
    p.write_bytes(content)
    _fails(capsys, ["render", p, "-o", old], ExitCode.INPUT_ERROR, p, message, keep=[old])


# -- 7. index and encoding errors in the readers --------------------------------------------

@pytest.mark.parametrize("name,text", [
    ("bom.obj", _tetra_obj()),
    ("bom.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n"
                "3 0 3 2\n"),
    ("bom.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float "
                "y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices"
                "\nend_header\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n"
                "3 0 3 2\n"),
])
def test_a_utf8_bom_is_skipped(tmp_path, name, text):
    plain, bom = tmp_path / f"plain{name[3:]}", tmp_path / name
    plain.write_text(text, encoding="utf-8")
    bom.write_text(text, encoding="utf-8-sig")
    assert bom.read_bytes().startswith(b"\xef\xbb\xbf")
    for p in (plain, bom):
        assert main(["render", str(p), "-o", str(tmp_path / f"{p.name}.svg")]) == 0
    assert (tmp_path / f"{bom.name}.svg").read_text() == \
        (tmp_path / f"{plain.name}.svg").read_text()


@pytest.mark.parametrize("name,text,message", [
    ("neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf -1 -2 -5\n",
     "line 5: face refers to vertex -5 (relative), but only 3 vertices come before it"),
    ("negcount.ply", "ply\nformat ascii 1.0\nelement vertex -3\nproperty float x\nproperty "
     "float y\nproperty float z\nend_header\n", "element vertex has a negative count (-3)"),
    ("short.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n5 0 1 2\n",
     "face 0 declares 5 vertices but lists 3"),
    ("short.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty "
     "float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
     "end_header\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "face 0 declares 4 list entries but has 3"),
])
def test_reader_index_errors_name_the_real_problem(tmp_path, capsys, old, name, text, message):
    p = tmp_path / name
    p.write_text(text)
    _fails(capsys, ["render", p, "-o", old], ExitCode.INPUT_ERROR, p, message, keep=[old])


# -- 8. argument errors, Ctrl-C, styles, plugins --------------------------------------------

@pytest.mark.parametrize("argv,name,message", [
    (["render", "{mesh}", "--size", "big"], "argument --size", "WIDTHxHEIGHT"),
    (["render", "{mesh}", "--frob"], "unrecognized arguments: --frob", "--help"),
    (["render", "{mesh}", "--eye", "1,2"], "argument --eye", "x,y,z"),
    (["nosuchcommand"], "argument COMMAND", "invalid choice"),
    ([], "missing COMMAND", "--help"),
])
def test_argument_errors_are_one_line_with_a_help_hint(capsys, mesh, old, argv, name, message):
    argv = [a.format(mesh=mesh) for a in argv] + (["-o", str(old)] if argv[:1] == ["render"]
                                                  else [])
    line = _fails(capsys, argv, ExitCode.USAGE_ERROR, name, message, keep=[old])
    assert "--help" in line


SLOW = '''
import os
import time
from pathlib import Path
from stylekit import hookimpl
from stylekit.registry import Algorithm
from stylekit.plugins.contours.edges import border

def sleepy(ctx, data):
    Path(os.environ["STYLEKIT_TEST_MARK"]).write_text("rendering")
    time.sleep(60)
    return border(ctx, data)

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "sleepy", sleepy, (), "Sleeps mid-render.")]
'''


def test_ctrl_c_exits_130_and_writes_nothing(tmp_path, mesh, old):
    plug, style, mark = tmp_path / "slowplug.py", tmp_path / "slow.style", tmp_path / "mark"
    plug.write_text(SLOW)
    style.write_text('style "slow"\npipeline {\n  contours: silhouette, sleepy\n}\n'
                     'layer ink { stroke width 1px }\n')
    dump = tmp_path / "d.json"
    env = dict(os.environ, STYLEKIT_TEST_MARK=str(mark))
    p = subprocess.Popen(interruptible("stylekit.cli", "render", mesh, "-o", old, "--dump",
                                       dump, "--plugin", plug, "--style", style), env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 30
        while not mark.exists() and p.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert mark.exists(), p.communicate(timeout=5)
        # the temporaries exist while rendering: the outputs were checked up front
        assert [q for q in tmp_path.iterdir() if q.name.endswith(".tmp")]
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == 130, err
    assert err.strip() == "stylekit: interrupted" and "Traceback" not in err
    assert old.read_text() == OLD and not dump.exists()
    _no_temporaries(tmp_path)


def test_empty_style_is_a_usage_error(capsys, mesh, old):
    _fails(capsys, ["render", mesh, "-o", old, "--style", ""], ExitCode.USAGE_ERROR, "--style",
           "needs a built-in style name", keep=[old])


def test_style_directory_says_it_is_a_directory(tmp_path, capsys, mesh, old):
    d = tmp_path / "styles"
    d.mkdir()
    _fails(capsys, ["render", mesh, "-o", old, "--style", d], ExitCode.STYLE_ERROR, d,
           "is a directory, not a style file", keep=[old])


BOOM = '''
from stylekit import hookimpl
from stylekit.registry import Algorithm

def boom(ctx, data):
    return 1 / 0

def boom_chain(ctx, curves):
    raise KeyError("no such curve")

@hookimpl
def stylekit_register_algorithms():
    return [Algorithm("contours", "boom", boom, (), "Fails.", concurrent=CONCURRENT),
            Algorithm("chaining", "boom_chain", boom_chain, (), "Fails too.")]
'''


@pytest.mark.parametrize("stage,concurrent", [("contours", False), ("contours", True),
                                              ("chaining", False)])
def test_plugin_exception_names_plugin_algorithm_and_stage(tmp_path, capsys, mesh, old, stage,
                                                           concurrent):
    plug = tmp_path / f"boomplug_{stage}_{concurrent}.py"
    plug.write_text(BOOM.replace("CONCURRENT", str(concurrent)))
    style = tmp_path / "boom.style"
    pipeline = ("contours: silhouette, intersection, boom" if stage == "contours"
                else "chaining: boom_chain")
    style.write_text(f'style "boom"\npipeline {{\n  {pipeline}\n}}\n'
                     'layer ink { stroke width 1px }\n')
    algo, exc = ("boom", "ZeroDivisionError") if stage == "contours" else \
        ("boom_chain", "KeyError")
    line = _fails(capsys, ["render", mesh, "-o", old, "--plugin", plug, "--style", style],
                  ExitCode.PLUGIN_ERROR, plug, f"{stage} algorithm '{algo}' failed: {exc}",
                  keep=[old])
    assert "internal error" not in line


def test_builtin_algorithm_bug_stays_an_internal_error(capsys, mesh, old, monkeypatch):
    import stylekit.plugins.contours.edges as edges

    def broken(*a, **k):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(edges, "edge_curves", broken)
    code = main(["render", str(mesh), "-o", str(old)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == ExitCode.RENDER_FAILED and len(err) == 1
    assert err[0].startswith("stylekit: internal error: ZeroDivisionError: a bug")
    assert old.read_text() == OLD
