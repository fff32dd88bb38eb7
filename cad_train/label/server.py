"""The labelling app's local HTTP server: its own page and the session's frames, nothing else.

Security (design.md): it binds 127.0.0.1 unless told otherwise; it serves only the files of
cad_train/label/assets and the session's frames by index (no path from the client reaches the
file system); it writes only label files, through LabelSession; it refuses a request whose Host is
not this server (DNS rebinding) and one whose Origin is another site, and a write without an Origin.
"""

from __future__ import annotations

import errno
import json
import logging
import re
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from cad_train.label.frames import Conflict, LabelSession

log = logging.getLogger(__name__)

ASSETS = Path(__file__).with_name("assets")
TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".css": "text/css"}
MAX_BODY = 2 * 1024 * 1024  # a label of 10,000 directions is about 200 kB of JSON
ROUTE = re.compile(r"^/api/frames/(\d+)/(cloud|label|carry)$")


class LabelServer(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, session: LabelSession, host: str = "127.0.0.1", port: int = 8765):
        self.session = session
        self.assets = {p.name: p for p in ASSETS.iterdir() if p.suffix in TYPES}
        super().__init__((host, port), _Handler)
        bound = self.server_address[1]
        names = {host, "127.0.0.1", "localhost"} if host not in ("0.0.0.0", "::") else None
        self.allowed_hosts = None if names is None else {f"{n}:{bound}" for n in names}

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '::') else host}:{port}/"


class _Handler(BaseHTTPRequestHandler):
    server: LabelServer
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args):  # noqa: A002 (the base class's name)
        log.debug("%s %s", self.address_string(), format % args)

    # --- plumbing ----------------------------------------------------------------------------
    def _send(self, status: int, body: bytes, content_type: str, headers: dict | None = None) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        for key, value in (headers or {}).items():
            self.send_header(key, value)
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, payload: dict) -> None:
        self._send(status, json.dumps(payload).encode(), "application/json")

    def _error(self, status: int, message: str, **extra) -> None:
        self._json(status, {"error": message, **extra})

    def _allowed(self, writing: bool) -> bool:
        host = self.headers.get("Host", "")
        allowed = self.server.allowed_hosts
        if allowed is not None and host not in allowed:
            self._error(HTTPStatus.FORBIDDEN, f"unknown Host {host!r}: open the address cad-label printed")
            return False
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{host}":
            self._error(HTTPStatus.FORBIDDEN, f"requests from {origin} are refused")
            return False
        if writing and origin is None:
            self._error(HTTPStatus.FORBIDDEN, "a write needs the Origin header a browser sends")
            return False
        return True

    def _body(self) -> dict | None:
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if not 0 < length <= MAX_BODY:
            self._error(HTTPStatus.BAD_REQUEST, f"a body of 1..{MAX_BODY} bytes is needed")
            return None
        try:
            body = json.loads(self.rfile.read(length))
        except (json.JSONDecodeError, UnicodeDecodeError) as error:
            self._error(HTTPStatus.BAD_REQUEST, f"the body is not JSON: {error}")
            return None
        if not isinstance(body, dict):
            self._error(HTTPStatus.BAD_REQUEST, "the body must be a JSON object")
            return None
        return body

    # --- routes ------------------------------------------------------------------------------
    def do_GET(self):  # noqa: N802 (http.server's name)
        if not self._allowed(writing=False):
            return
        path = self.path.split("?", 1)[0]
        if path in ("/", "/index.html"):
            return self._asset("index.html")
        if path.startswith("/assets/"):
            return self._asset(path[len("/assets/") :])
        if path == "/api/session":
            return self._json(HTTPStatus.OK, self.server.session.summary())
        match = ROUTE.match(path)
        if match is None or match[2] == "carry":
            return self._error(HTTPStatus.NOT_FOUND, f"no such page: {path}")
        self._frame(int(match[1]), match[2])

    def do_PUT(self):  # noqa: N802
        self._write()

    def do_POST(self):  # noqa: N802 (sendBeacon posts)
        self._write()

    def _asset(self, name: str) -> None:
        path = self.server.assets.get(name)
        if path is None:
            return self._error(HTTPStatus.NOT_FOUND, f"no such asset: {name}")
        self._send(HTTPStatus.OK, path.read_bytes(), TYPES[path.suffix])

    def _frame(self, index: int, what: str) -> None:
        session = self.server.session
        try:
            session.check_index(index)
            if what == "cloud":
                cloud = session.cloud(index)
                points = {"X-Points": str(len(cloud))}
                return self._send(HTTPStatus.OK, cloud.tobytes(), "application/octet-stream", points)
            label = session.label(index).as_dict()
            return self._json(HTTPStatus.OK, {"index": index, "name": session.name(index), **label})
        except IndexError as error:
            self._error(HTTPStatus.NOT_FOUND, str(error))
        except (ValueError, OSError) as error:  # a label file this session cannot read, a bad scan
            log.warning("frame %d: %s", index, error)
            self._error(HTTPStatus.UNPROCESSABLE_ENTITY, str(error))

    def _write(self) -> None:
        if not self._allowed(writing=True):
            return
        match = ROUTE.match(self.path.split("?", 1)[0])
        if match is None or match[2] == "cloud":
            return self._error(HTTPStatus.NOT_FOUND, f"nothing to write at {self.path}")
        body = self._body()
        if body is None:
            return
        index, session = int(match[1]), self.server.session
        try:
            if match[2] == "carry":
                return self._json(HTTPStatus.OK, session.carry(index, body.get("depths"), body.get("categories")))
            revision = session.save(index, body.get("depths"), body.get("categories"), str(body.get("base")))
            self._json(HTTPStatus.OK, {"revision": revision, "labelled": sum(session.labelled())})
        except Conflict as error:
            self._error(HTTPStatus.CONFLICT, str(error), revision=error.current)
        except IndexError as error:
            self._error(HTTPStatus.NOT_FOUND, str(error))
        except ValueError as error:
            self._error(HTTPStatus.BAD_REQUEST, str(error))
        except OSError as error:  # a full disk, a read-only folder: the old file stays whole
            log.error("frame %d not saved: %s", index, error)
            full = error.errno == errno.ENOSPC
            status = HTTPStatus.INSUFFICIENT_STORAGE if full else HTTPStatus.INTERNAL_SERVER_ERROR
            self._error(status, f"not saved: {error.strerror or error}")
