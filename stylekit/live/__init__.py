"""``stylekit watch``: a live style editor in the browser.  A local page (127.0.0.1 only)
shows the model rendered with the style, and renders again when the ``.style`` file, a
file it includes or the model file changes; style errors show with file, line, column and
a caret while the last good picture stays; per-stage times, a small orbit control and the
current camera as ``stylekit render`` options (:mod:`stylekit.live.session` renders,
:mod:`stylekit.live.server` serves, :mod:`stylekit.live.page` is the page).
"""
from __future__ import annotations

from stylekit.live.server import LiveServer
from stylekit.live.session import LiveSession, camera_flags, orbit_camera

__all__ = ["Watch", "watch", "camera_flags", "orbit_camera"]


class Watch:
    """A running live editor: :attr:`url` to open, :meth:`state` to read, :meth:`stop` to
    end it (also as a context manager: ``with stylekit.watch(...) as w:``)."""

    def __init__(self, session, server):
        self.session = session  #: the :class:`~stylekit.live.session.LiveSession`
        self.server = server  #: the :class:`~stylekit.live.server.LiveServer`
        self.url = server.url  #: ``http://127.0.0.1:PORT/``
        self.port = server.port  #: the TCP port

    def state(self) -> dict:
        """What the page shows now (see :meth:`~stylekit.live.session.LiveSession.state`)."""
        return self.session.state()

    def wait(self, version: int = 0, timeout: float = 10.0) -> dict:
        """The state once a render newer than ``version`` finished (at most ``timeout``
        seconds)."""
        return self.session.wait(version, timeout)

    def stop(self) -> None:
        """Stop the server and the watching and rendering threads."""
        self.server.stop()
        self.session.stop()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def watch(model, style, *, eye=None, target=None, up=None, fov=None, size=None,
          lights=None, overrides=None, plugins=(), weld: bool = True, repair: bool = True,
          port: int = 0, open_browser: bool = False, on_render=None, subdivide: int = 0,
          file_camera: str | None = None) -> Watch:
    """Start a live style editor: ``stylekit watch`` as a function.  Returns at once; the
    first render runs in the background.

    :param model: a mesh file path (watched: edits re-render).
    :param style: a ``.style`` path or a built-in style name (the file and its
        ``extends``/``use`` files are watched).
    :param eye: (3,) world, as ``--eye``; ``target``, ``up`` (3,) world, ``fov`` degrees,
        ``size`` (width, height) px: the default camera's options, as for ``render``.
    :param lights: directional lights, (3,) directions towards the light.
    :param overrides: style parameter name -> value text, like ``--set``.
    :param plugins: local plugin modules or ``.py`` paths, like ``--plugin``.
    :param port: TCP port on 127.0.0.1; 0 picks a free one.
    :param open_browser: open the page in the system's web browser, where there is one.
    :param on_render: called with the state (a dict) after every render, from the render
        thread.
    :param subdivide: subdivision levels, as ``--subdivide``; ``file_camera``: a camera of
        a USD or glTF model to start from, as ``--camera``.
    :returns: a :class:`Watch` (``.url``, ``.state()``, ``.stop()``).
    :raises MeshError: the model cannot be loaded.
    :raises StyleError: no such style file or built-in style (errors inside it show on
        the page instead).
    :raises OSError: the port is taken.
    """
    session = LiveSession(model, style, overrides, plugins, on_render, eye=eye, target=target,
                          up=up, fov=fov, size=size, lights=lights, weld=weld, repair=repair,
                          subdivide=subdivide, file_camera=file_camera)
    server = LiveServer(session, port)
    server.start()
    session.start()
    if open_browser:
        import webbrowser
        try:
            webbrowser.get().open(server.url)
        except webbrowser.Error:
            pass  # no browser on this machine: the URL is there to open elsewhere
    return Watch(session, server)
