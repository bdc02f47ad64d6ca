"""``petrikit play task.pn --view``: the page of ``petrikit view``, served on
``127.0.0.1`` while the task plays, with the controller's state streamed to it.

The server is the standard library's ``http.server`` (``ThreadingHTTPServer``), which
ships with Python and is enough for one page and one stream; the stream is
Server-Sent Events (``GET /events``, ``text/event-stream``), which browsers read with
``EventSource`` and which needs no protocol library.  It binds to 127.0.0.1 only:
nothing off the machine can reach it.  On the machine, every request must name the
server as ``127.0.0.1:PORT`` or ``localhost:PORT`` in its Host header (a web page that
rebinds its own DNS name to 127.0.0.1 cannot) and carry the random token of the URL
that ``play --view`` prints and opens.  Each frame is JSON: the controller's time, the
marking (as the page shows markings) and the execution symbols dispatched so far.
"""

from __future__ import annotations

import json
import secrets
import threading
import urllib.parse
from collections.abc import Mapping, Sequence
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

__all__ = ["LiveView"]

HOST = "127.0.0.1"


class LiveView:
    """Serve ``page`` (the HTML of a live page) and a stream of frames."""

    def __init__(self, page: str, *, port: int = 0) -> None:
        self._page = page.encode("utf-8")
        self._frames: list[str] = []
        self._done = False
        self._changed = threading.Condition()
        view = self

        class Handler(BaseHTTPRequestHandler):
            def log_message(self, format: str, *args: Any) -> None:
                return                          # quiet: the command prints its own lines

            def do_GET(self) -> None:          # the name http.server calls
                path, _, query = self.path.partition("?")
                if path == "/favicon.ico":              # asked by the browser, no token
                    self.send_response(204)             # none: not an error in the page
                    self.end_headers()
                elif not view._allowed(self.headers.get("Host", ""), query):
                    # a page elsewhere that rebinds its DNS name to 127.0.0.1 sends its
                    # own Host, and cannot know the token of the URL petrikit printed
                    self.send_error(403, "petrikit's live view answers its own URL only")
                elif path in ("/", "/index.html"):
                    self.send_response(200)
                    self.send_header("Content-Type", "text/html; charset=utf-8")
                    self.send_header("Content-Length", str(len(view._page)))
                    self.end_headers()
                    self.wfile.write(view._page)
                elif path == "/events":
                    self.send_response(200)
                    self.send_header("Content-Type", "text/event-stream")
                    self.send_header("Cache-Control", "no-cache")
                    self.end_headers()
                    view._stream(self)
                else:
                    self.send_error(404, "petrikit's live view has / and /events")

        self.token = secrets.token_urlsafe(18)
        self._server = ThreadingHTTPServer((HOST, port), Handler)
        self._server.daemon_threads = True
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return int(self._server.server_address[1])

    @property
    def url(self) -> str:
        """The page's address, with the token every request must carry."""
        return f"http://{HOST}:{self.port}/?token={self.token}"

    def _allowed(self, host: str, query: str) -> bool:
        if host.lower() not in (f"{HOST}:{self.port}", f"localhost:{self.port}"):
            return False
        given = urllib.parse.parse_qs(query).get("token", [""])[0]
        return secrets.compare_digest(given.encode(), self.token.encode())

    def publish(self, frame: Mapping[str, Any]) -> None:
        with self._changed:
            self._frames.append(json.dumps(frame, separators=(",", ":")))
            self._changed.notify_all()

    def publish_state(self, time: float, marking: Any, dispatched: Sequence[Any], *,
                      end: bool = False) -> None:
        """A frame of the controller's state, as the page reads it: its time, the marking
        (as the page shows markings), every execution symbol so far, and ``end`` once
        the task is over."""
        from petrikit.view.page import marking_text

        frame: dict[str, Any] = {"time": time, "marking": marking_text(marking),
                                 "symbols": [d.to_dict() for d in dispatched]}
        if end:
            frame["end"] = True
        self.publish(frame)

    def finish(self) -> None:
        with self._changed:
            self._done = True
            self._changed.notify_all()

    def _stream(self, handler: BaseHTTPRequestHandler) -> None:
        sent = 0
        while True:
            with self._changed:
                while sent >= len(self._frames) and not self._done:
                    self._changed.wait(timeout=1.0)
                frames, done = self._frames[sent:], self._done
            try:
                for frame in frames:
                    handler.wfile.write(f"data: {frame}\n\n".encode())
                sent += len(frames)
                if done:
                    handler.wfile.write(b"event: end\ndata: {}\n\n")
                    handler.wfile.flush()
                    return
                handler.wfile.flush()
            except (BrokenPipeError, ConnectionResetError):
                return                          # the page was closed

    def close(self) -> None:
        self.finish()
        self._server.shutdown()
        self._server.server_close()
