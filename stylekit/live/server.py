"""The live editor's web server: standard library ``http.server`` on the loopback
interface only (127.0.0.1, a free port by default), nothing fetched from the network.

Routes: ``GET /`` the page; ``GET /state`` the session's state as JSON
(``?since=VERSION`` leaves out the SVG when nothing new was rendered since that version);
``POST /orbit?yaw=DEG&pitch=DEG&zoom=FACTOR`` and ``POST /reset`` move the camera and
answer with the new ``camera`` and ``flags``.  Requests whose ``Host`` is not this
server's loopback address are refused (a web page elsewhere cannot reach it by DNS
rebinding).
"""
from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import parse_qs, urlsplit

from stylekit.errors import StylekitError, report_text
from stylekit.live.page import PAGE

#: the only interface the server listens on
HOST = "127.0.0.1"


class _Handler(BaseHTTPRequestHandler):
    session = None  # set on the subclass made per server
    server_version = "stylekit-watch"

    def log_message(self, format, *args):  # noqa: A002 - quiet: the terminal is the user's
        pass

    def _send(self, code: int, body: bytes, kind: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, data, code: int = 200) -> None:
        self._send(code, json.dumps(data).encode("utf-8"), "application/json")

    def _host_ok(self) -> bool:
        port = self.server.server_address[1]
        ok = self.headers.get("Host") in (f"{HOST}:{port}", f"localhost:{port}")
        if not ok:
            self._send(403, b"forbidden: not a loopback host\n", "text/plain")
        return ok

    def do_GET(self):  # noqa: N802 - http.server's name
        if not self._host_ok():
            return
        url = urlsplit(self.path)
        if url.path in ("/", "/index.html"):
            self._send(200, PAGE.encode("utf-8"), "text/html; charset=utf-8")
        elif url.path == "/state":
            self.server.polls += 1
            st = self.session.state()
            since = parse_qs(url.query).get("since", [""])[0]
            if since.isdigit() and int(since) == st["version"]:
                st = {k: st[k] for k in ("version", "rendering")}
            self._json(st)
        else:
            self._send(404, b"not found\n", "text/plain")

    def do_POST(self):  # noqa: N802 - http.server's name
        if not self._host_ok():
            return
        url = urlsplit(self.path)
        length = int(self.headers.get("Content-Length") or 0)
        if length:
            self.rfile.read(length)
        query = {k: v[0] for k, v in parse_qs(url.query).items()}
        try:
            if url.path == "/orbit":
                moves = {k: float(query.get(k, d)) for k, d in
                         (("yaw", 0.0), ("pitch", 0.0), ("zoom", 1.0))}
                self._json(self.session.orbit(**moves))
            elif url.path == "/reset":
                self._json(self.session.reset_camera())
            else:
                self._send(404, b"not found\n", "text/plain")
        except ValueError:
            self._json({"error": "orbit takes numbers: yaw, pitch (degrees), zoom"}, 400)
        except StylekitError as exc:
            self._json({"error": report_text(exc)}, 400)


class LiveServer:
    """The session's page served on ``127.0.0.1:port`` (0: a free port) from a thread.

    :param session: a :class:`stylekit.live.session.LiveSession`.
    """

    def __init__(self, session, port: int = 0):
        handler = type("Handler", (_Handler,), {"session": session})
        self.httpd = ThreadingHTTPServer((HOST, port), handler)
        self.httpd.daemon_threads = True
        self.httpd.polls = 0  # /state requests served: a page is following
        self.port = self.httpd.server_address[1]
        self.url = f"http://{HOST}:{self.port}/"  #: the page's address
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={
            "poll_interval": 0.1}, name="stylekit-http", daemon=True)

    @property
    def polls(self) -> int:
        """How many ``/state`` requests were served (a page is following when it grows)."""
        return self.httpd.polls

    def start(self) -> None:
        """Serve requests from now on."""
        self._thread.start()

    def stop(self) -> None:
        """Stop serving and close the socket."""
        if self._thread.is_alive():
            self.httpd.shutdown()
            self._thread.join()
        self.httpd.server_close()
