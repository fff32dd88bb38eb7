"""The labelling app's local HTTP server: its own page and the session's frames, nothing else.

Security (docs/labelling.md, "Security"): it binds 127.0.0.1 unless told otherwise; it serves only
the files of cad_train/label/assets and the session's frames by index (no path from the client
reaches the file system); it writes only label files, through LabelSession; it refuses a request
whose Host is not this server (DNS rebinding), one whose Origin is not this server or an origin
allowed by name, and a write without an Origin. A refused request is answered and its connection
closed, so a body it did not read can never be taken for the next request (request desync); every
read has a timeout, and a body must be strict JSON: finite numbers, bounded nesting.
"""

from __future__ import annotations

import errno
import ipaddress
import json
import logging
import math
import re
import socket
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import urlsplit

from cad_train.label.frames import Conflict, LabelSession

log = logging.getLogger(__name__)

ASSETS = Path(__file__).with_name("assets")
TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".css": "text/css",
         ".svg": "image/svg+xml"}  # fmt: skip
MAX_BODY = 2 * 1024 * 1024  # a label of 10,000 directions is about 200 kB of JSON
MAX_DEPTH = 8  # JSON nesting: a label body is an object of flat lists
MAX_NUMBER_CHARS = 32  # digits of one JSON number; 10**400 is not a depth
READ_TIMEOUT_S = 10.0  # a client that stops sending mid-request is dropped after this
ROUTE = re.compile(r"^/api/frames/(\d+)/(cloud|label|carry)$")
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def is_wildcard(host: str) -> bool:
    return host in ("0.0.0.0", "::", "")


def _authority(host: str) -> str:
    """A host as it appears in a URL or a Host header: IPv6 literals in brackets."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def machine_names() -> set[str]:
    """What other machines may call this one: its host name, full name and addresses."""
    names = {socket.gethostname(), socket.getfqdn()}
    for name in list(names):
        try:
            names |= {_authority(info[4][0]) for info in socket.getaddrinfo(name, None)}
        except OSError:
            pass
    return {n for n in names if n}


class LabelServer(ThreadingHTTPServer):
    """`allow_origins`: origins beyond this server's own that may read and write (a team's reverse
    proxy, say). Beyond loopback, the Host check takes this machine's names and addresses."""

    daemon_threads = True

    def __init__(
        self, session: LabelSession, host: str = "127.0.0.1", port: int = 8765, allow_origins: tuple[str, ...] = ()
    ):
        self.session = session
        self.assets = {p.name: p for p in ASSETS.iterdir() if p.suffix in TYPES}
        self.address_family = socket.AF_INET6 if ":" in host else socket.AF_INET
        for origin in allow_origins:
            parts = urlsplit(origin)
            if parts.scheme not in ("http", "https") or not parts.netloc or parts.path not in ("", "/"):
                raise ValueError(f"--allow-origin {origin!r}: give scheme://host[:port], as a browser sends it")
        self.allow_origins = {o.rstrip("/") for o in allow_origins}
        super().__init__((host, port), _Handler)
        self.bound_host, bound = host, self.server_address[1]
        names = set(LOOPBACK_NAMES) | {_authority(host)} if not is_wildcard(host) else set(LOOPBACK_NAMES)
        if not is_loopback(host.strip("[]")):
            names |= machine_names()
        names |= {urlsplit(o).hostname and _authority(urlsplit(o).hostname) for o in self.allow_origins} - {None}
        self.allowed_hosts = {f"{n}:{bound}" for n in names} | {urlsplit(o).netloc for o in self.allow_origins}

    @property
    def exposed(self) -> bool:
        """True when other machines can reach the server."""
        return not is_loopback(self.bound_host.strip("[]"))

    @property
    def url(self) -> str:
        port = self.server_address[1]
        if is_wildcard(self.bound_host):
            return f"http://{socket.getfqdn() or socket.gethostname()}:{port}/"
        return f"http://{_authority(self.bound_host)}:{port}/"


class Refused(Exception):
    """A request the server answers with a 4xx and closes the connection on."""

    def __init__(self, status: int, message: str):
        super().__init__(message)
        self.status = status


def _strict_number(text: str, kind):
    if len(text) > MAX_NUMBER_CHARS:
        raise Refused(HTTPStatus.BAD_REQUEST, f"a number of {len(text)} characters is refused")
    value = kind(text)
    if not math.isfinite(value):
        raise Refused(HTTPStatus.BAD_REQUEST, f"{text} is not a finite number")
    return value


def _refuse_constant(name: str):
    raise Refused(HTTPStatus.BAD_REQUEST, f"{name} is not a JSON number")


def _nesting(raw: bytes) -> int:
    """The deepest [ / { nesting of a JSON text, strings skipped."""
    depth = deepest = 0
    in_string = escaped = False
    for byte in raw:
        if in_string:
            escaped, in_string = (False, True) if escaped else (byte == 0x5C, byte != 0x22)
        elif byte == 0x22:
            in_string = True
        elif byte in (0x5B, 0x7B):
            depth += 1
            deepest = max(deepest, depth)
        elif byte in (0x5D, 0x7D):
            depth -= 1
    return deepest


def parse_body(raw: bytes) -> dict:
    """A request body as strict JSON: an object, finite numbers of at most 32 characters, nesting <= 8."""
    if _nesting(raw) > MAX_DEPTH:
        raise Refused(HTTPStatus.BAD_REQUEST, f"the body nests deeper than {MAX_DEPTH}")
    try:
        body = json.loads(
            raw,
            parse_int=lambda t: _strict_number(t, int),
            parse_float=lambda t: _strict_number(t, float),
            parse_constant=_refuse_constant,
        )
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise Refused(HTTPStatus.BAD_REQUEST, f"the body is not JSON: {error}") from None
    if not isinstance(body, dict):
        raise Refused(HTTPStatus.BAD_REQUEST, "the body must be a JSON object")
    return body


class _Handler(BaseHTTPRequestHandler):
    server: LabelServer
    protocol_version = "HTTP/1.1"
    timeout = READ_TIMEOUT_S  # socket timeout of every read: headers and body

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
        if status >= 400:  # the body of a refused request may be unread: never parse it as a request
            self.send_header("Connection", "close")
            self.close_connection = True
        self.end_headers()
        try:
            self.wfile.write(body)
        except OSError as error:  # the client left; what was done is done (a save stays saved)
            log.debug("%s left before the answer: %s", self.address_string(), error)
            self.close_connection = True

    def _json(self, status: int, payload: dict) -> None:
        self._send(status, json.dumps(payload).encode(), "application/json")

    def _error(self, status: int, message: str, **extra) -> None:
        self._json(status, {"error": message, **extra})

    def _check_origin(self, writing: bool) -> None:
        host = self.headers.get("Host", "")
        if host not in self.server.allowed_hosts:
            raise Refused(HTTPStatus.FORBIDDEN, f"unknown Host {host!r}: open the address cad-label printed")
        origin = self.headers.get("Origin")
        if origin is not None and origin != f"http://{host}" and origin not in self.server.allow_origins:
            raise Refused(HTTPStatus.FORBIDDEN, f"requests from {origin} are refused")
        if writing and origin is None:
            raise Refused(HTTPStatus.FORBIDDEN, "a write needs the Origin header a browser sends")

    def _body(self) -> dict:
        if "chunked" in self.headers.get("Transfer-Encoding", "").lower():
            raise Refused(HTTPStatus.LENGTH_REQUIRED, "send the body with a Content-Length, not chunked")
        try:
            length = int(self.headers.get("Content-Length", "0"))
        except ValueError:
            length = -1
        if not 0 < length <= MAX_BODY:
            raise Refused(HTTPStatus.BAD_REQUEST, f"a body of 1..{MAX_BODY} bytes is needed")
        try:
            raw = self.rfile.read(length)
        except TimeoutError:
            raise Refused(HTTPStatus.REQUEST_TIMEOUT, f"the body did not arrive within {READ_TIMEOUT_S:g} s") from None
        if len(raw) < length:
            raise Refused(HTTPStatus.BAD_REQUEST, f"the body ended after {len(raw)} of {length} bytes")
        return parse_body(raw)

    def _answering(self, route, writing: bool) -> None:
        """Runs a route; a refusal becomes its 4xx, an unexpected error a 500, and the server stays up."""
        try:
            self._check_origin(writing)
            route()
        except Refused as refusal:
            self._error(refusal.status, str(refusal))
        except Exception:  # noqa: BLE001 (one request's bug must not take a thread's answer away)
            log.exception("%s %s failed", self.command, self.path)
            self._error(HTTPStatus.INTERNAL_SERVER_ERROR, "the server failed on this request; see its log")

    # --- routes ------------------------------------------------------------------------------
    def do_GET(self):  # noqa: N802 (http.server's name)
        self._answering(self._get, writing=False)

    def do_PUT(self):  # noqa: N802
        self._answering(self._write, writing=True)

    def do_POST(self):  # noqa: N802 (sendBeacon posts)
        self._answering(self._write, writing=True)

    def _get(self) -> None:
        path = self.path.split("?", 1)[0]
        if path in ("/", "/index.html"):
            return self._asset("index.html")
        if path.startswith("/assets/"):
            return self._asset(path[len("/assets/") :])
        if path == "/favicon.ico":  # browsers ask for it; the page names its icon itself
            return self._asset("favicon.svg")
        if path == "/api/session":
            return self._json(HTTPStatus.OK, self.server.session.summary())
        match = ROUTE.match(path)
        if match is None or match[2] == "carry":
            raise Refused(HTTPStatus.NOT_FOUND, f"no such page: {path}")
        self._frame(int(match[1]), match[2])

    def _asset(self, name: str) -> None:
        path = self.server.assets.get(name)
        if path is None:
            raise Refused(HTTPStatus.NOT_FOUND, f"no such asset: {name}")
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
        except IndexError as error:
            raise Refused(HTTPStatus.NOT_FOUND, str(error)) from None
        except (ValueError, OSError) as error:  # a label file this session cannot read, a bad scan
            log.warning("frame %d: %s", index, error)
            raise Refused(HTTPStatus.UNPROCESSABLE_ENTITY, str(error)) from None
        self._json(HTTPStatus.OK, {"index": index, "name": session.name(index), **label})

    def _write(self) -> None:
        match = ROUTE.match(self.path.split("?", 1)[0])
        if match is None or match[2] == "cloud":
            raise Refused(HTTPStatus.NOT_FOUND, f"nothing to write at {self.path}")
        body = self._body()
        index, session = int(match[1]), self.server.session
        try:
            if match[2] == "carry":
                answer = session.carry(index, body.get("depths"), body.get("categories"))
            else:
                unlabel = body.get("unlabel") is True
                if unlabel:
                    revision = session.unlabel(index, str(body.get("base")))
                else:
                    revision = session.save(index, body.get("depths"), body.get("categories"), str(body.get("base")))
                answer = {"revision": revision, "labelled": sum(session.labelled())}
        except Conflict as error:
            return self._error(HTTPStatus.CONFLICT, str(error), revision=error.current)
        except IndexError as error:
            raise Refused(HTTPStatus.NOT_FOUND, str(error)) from None
        except ValueError as error:
            raise Refused(HTTPStatus.BAD_REQUEST, str(error)) from None
        except OSError as error:  # a full disk, a read-only folder: the old file stays whole
            log.error("frame %d not saved: %s", index, error)
            full = error.errno == errno.ENOSPC
            status = HTTPStatus.INSUFFICIENT_STORAGE if full else HTTPStatus.INTERNAL_SERVER_ERROR
            return self._error(status, f"not saved: {error.strerror or error}")
        self._json(HTTPStatus.OK, answer)
