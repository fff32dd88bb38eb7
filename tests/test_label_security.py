"""cad-label's server against an attacker on this machine: request desync through a refused request,
Host and Origin beyond loopback, strict JSON, slow bodies, and any request at all (hypothesis)."""

import json
import os
import socket
import threading
import time
import urllib.request

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cad_train.cli.label import Prefill, SessionOptions, open_session
from cad_train.data.labels import OTHER, UMASK
from cad_train.label import server as server_module
from cad_train.label.frames import NO_REVISION, Conflict
from cad_train.label.server import LabelServer, parse_body
from tests.test_label_app import _request
from tests.tiny import tiny_dataset

N, R = 16, 15.0


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    folder = tiny_dataset(tmp_path_factory.mktemp("security") / "data", frames=4)
    for f in list((folder / "cad").glob("*.data")) + list((folder / "cad").glob("*.category")):
        f.unlink()
    return folder


@pytest.fixture
def session(sequence):
    for f in list((sequence / "cad").glob("*.data")) + list((sequence / "cad").glob("*.category")):
        f.unlink()
    return open_session(sequence, SessionOptions(Prefill.none, directions=N, radius=R))


def serving(session, **kwargs) -> LabelServer:
    srv = LabelServer(session, port=0, **kwargs)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    return srv


@pytest.fixture
def server(session):
    srv = serving(session)
    yield srv
    srv.shutdown()
    srv.server_close()


def label_body(depth=0.5, category=2, base=NO_REVISION) -> bytes:
    return json.dumps({"base": base, "depths": [depth] * N, "categories": [category] * N}).encode()


def raw_exchange(srv, data: bytes, family=socket.AF_INET, read_s: float = 3.0) -> bytes:
    """Sends `data` on one connection and returns everything the server answers until it closes."""
    host, port = srv.server_address[:2]
    with socket.socket(family, socket.SOCK_STREAM) as sock:
        sock.settimeout(read_s)
        sock.connect((host, port))
        sock.sendall(data)
        answer = b""
        try:
            while chunk := sock.recv(65536):
                answer += chunk
        except TimeoutError:
            answer += b"<still open>"
    return answer


def status_of(answer: bytes) -> int | None:
    """The status code of the first answer on a connection."""
    parts = answer.split(b" ", 2)
    return int(parts[1]) if answer.startswith(b"HTTP/1.") and len(parts) > 1 else None


def smuggling(srv, outer: str, frame: int) -> bytes:
    """A refused outer request whose body is a complete, well-formed write of `frame`'s label."""
    own = f"127.0.0.1:{srv.server_address[1]}"
    body = label_body()
    inner = (
        f"PUT /api/frames/{frame}/label HTTP/1.1\r\nHost: {own}\r\nOrigin: http://{own}\r\n"
        f"Content-Type: application/json\r\nContent-Length: {len(body)}\r\n\r\n"
    ).encode() + body
    return (outer.format(own=own, length=len(inner))).encode() + inner


OUTER = {
    "foreign origin": "POST /api/frames/3/label HTTP/1.1\r\nHost: {own}\r\nOrigin: http://evil.example\r\n"
    "Content-Type: text/plain\r\nContent-Length: {length}\r\n\r\n",
    "no origin": "PUT /api/frames/3/label HTTP/1.1\r\nHost: {own}\r\nContent-Length: {length}\r\n\r\n",
    "foreign host": "POST /api/frames/3/label HTTP/1.1\r\nHost: evil.example\r\nContent-Length: {length}\r\n\r\n",
    "no such route": "POST /api/frames/3/cloud HTTP/1.1\r\nHost: {own}\r\nOrigin: http://{own}\r\n"
    "Content-Length: {length}\r\n\r\n",
}


@pytest.mark.parametrize("outer", OUTER, ids=list(OUTER))
def test_a_refused_request_cannot_smuggle_a_write_in_its_body(server, session, outer):
    answer = raw_exchange(server, smuggling(server, OUTER[outer], 3))
    assert status_of(answer) in (403, 404), answer[:80]
    assert answer.count(b"HTTP/1.") == 1 and b"Connection: close" in answer and not answer.endswith(b"<still open>")
    assert not session.labelled()[3]


def test_a_conflict_closes_the_connection_too(server, session):
    own = f"127.0.0.1:{server.server_address[1]}"
    session.save(2, [1.0] * N, [OTHER] * N, NO_REVISION)
    stale = label_body(base=NO_REVISION)
    request = (
        f"PUT /api/frames/2/label HTTP/1.1\r\nHost: {own}\r\nOrigin: http://{own}\r\n"
        f"Content-Length: {len(stale)}\r\n\r\n"
    ).encode() + stale
    answer = raw_exchange(server, request)
    assert status_of(answer) == 409 and b"Connection: close" in answer


def test_a_good_write_keeps_the_connection_for_the_next_request(server, session):
    own = f"127.0.0.1:{server.server_address[1]}"
    body = label_body()
    write = (
        f"PUT /api/frames/1/label HTTP/1.1\r\nHost: {own}\r\nOrigin: http://{own}\r\n"
        f"Content-Length: {len(body)}\r\n\r\n"
    ).encode() + body
    read = f"GET /api/session HTTP/1.1\r\nHost: {own}\r\nConnection: close\r\n\r\n".encode()
    answer = raw_exchange(server, write + read)
    assert answer.count(b"HTTP/1.1 200") == 2 and session.labelled()[1]


@pytest.mark.parametrize(
    ("raw", "reason"),
    [
        (b'{"depths": [1e400]}', "finite"),
        (b'{"depths": [NaN]}', "not a JSON number"),
        (b'{"depths": [Infinity]}', "not a JSON number"),
        (b'{"depths": [' + b"1" * 401 + b"]}", "characters"),
        (b"[" * 100_000, "nests deeper"),
        (b'{"a": ' + b"[" * 9 + b"]" * 9 + b"}", "nests deeper"),
        (b"[1, 2]", "JSON object"),
        (b'{"depths": "[1"', "not JSON"),
        (b"\xff\xfe", "not JSON"),
    ],
)
def test_bodies_that_are_not_strict_json_are_refused_with_the_reason(raw, reason):
    with pytest.raises(server_module.Refused, match=reason):
        parse_body(raw)


def test_brackets_inside_strings_do_not_count_as_nesting():
    assert parse_body(b'{"base": "[[[[[[[[[[[[", "depths": [1, 2.5]}') == {"base": "[" * 12, "depths": [1, 2.5]}


@pytest.mark.parametrize(
    ("depths", "categories"),
    [(["3.5"] * N, [OTHER] * N), ([True] * N, [OTHER] * N), ([3.0] * N, [1.9] * N), ([3.0] * N, [False] * N)],
    ids=["string depths", "boolean depths", "fractional categories", "boolean categories"],
)
def test_values_of_the_wrong_json_type_are_refused_and_nothing_written(server, session, depths, categories):
    own = server.url.split("/")[2]
    body = json.dumps({"base": NO_REVISION, "depths": depths, "categories": categories}).encode()
    status, reply = put(server, "/api/frames/0/label", body, {"Origin": f"http://{own}"})
    assert status == 400 and b"lists of numbers" in reply
    assert not session.labelled()[0]


def put(srv, path, body, headers):
    return _request(srv, path, body, "PUT", headers)


def test_a_body_shorter_than_its_length_is_dropped_after_the_read_timeout(session, monkeypatch):
    monkeypatch.setattr(server_module._Handler, "timeout", 0.5)
    srv = serving(session)
    own = f"127.0.0.1:{srv.server_address[1]}"
    request = f"PUT /api/frames/0/label HTTP/1.1\r\nHost: {own}\r\nOrigin: http://{own}\r\nContent-Length: 100\r\n\r\n"
    started = time.monotonic()
    answer = raw_exchange(srv, request.encode() + b'{"depths"', read_s=5.0)
    assert status_of(answer) == 408 and time.monotonic() - started < 4.0
    assert put(srv, "/api/frames/0/label", b"{}", {"Origin": f"http://{own}"})[0] == 400  # still serving
    srv.shutdown()
    srv.server_close()


def test_beyond_loopback_the_host_and_origin_checks_stay(session):
    srv = LabelServer(session, host="0.0.0.0", port=0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    port = srv.server_address[1]
    try:
        assert srv.exposed and "0.0.0.0" not in srv.url
        rebinding = f"evil.example:{port}"
        answer = raw_exchange(
            srv,
            (
                f"PUT /api/frames/0/label HTTP/1.1\r\nHost: {rebinding}\r\nOrigin: http://{rebinding}\r\n"
                f"Content-Length: {len(label_body())}\r\n\r\n"
            ).encode()
            + label_body(),
        )
        assert status_of(answer) == 403 and not session.labelled()[0]
        assert f"127.0.0.1:{port}" in srv.allowed_hosts and f"{socket.gethostname()}:{port}" in srv.allowed_hosts
    finally:
        srv.shutdown()
        srv.server_close()


def test_an_allowed_origin_may_write_and_a_malformed_one_is_refused(session):
    with pytest.raises(ValueError, match="scheme://host"):
        LabelServer(session, port=0, allow_origins=("labels.team.lan",))
    srv = serving(session, allow_origins=("https://labels.team.lan",))
    try:
        status, _ = put(srv, "/api/frames/0/label", label_body(), {"Origin": "https://labels.team.lan"})
        assert status == 200 and session.labelled()[0]
        status, _ = put(srv, "/api/frames/1/label", label_body(), {"Origin": "https://other.team.lan"})
        assert status == 403 and not session.labelled()[1]
    finally:
        srv.shutdown()
        srv.server_close()


def test_ipv6_loopback_serves_and_checks_hosts(session):
    srv = LabelServer(session, host="::1", port=0)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    try:
        assert srv.url == f"http://[::1]:{srv.server_address[1]}/" and not srv.exposed
        with urllib.request.urlopen(srv.url + "api/session", timeout=10) as reply:
            assert reply.status == 200
        answer = raw_exchange(srv, b"GET /api/session HTTP/1.1\r\nHost: evil.example\r\n\r\n", socket.AF_INET6)
        assert status_of(answer) == 403
    finally:
        srv.shutdown()
        srv.server_close()


def test_unlabel_removes_the_files_and_refuses_a_stale_base(session):
    revision = session.save(1, [2.0] * N, [OTHER] * N, NO_REVISION)
    with pytest.raises(Conflict):
        session.unlabel(1, NO_REVISION)
    assert session.unlabel(1, revision) == NO_REVISION
    assert not session.labelled()[1]
    assert not any((session.cad_dir / f"{session.name(1)}.{s}").exists() for s in ("data", "category"))


def test_label_files_take_the_umask_not_0600(session):
    session.save(0, [2.0] * N, [OTHER] * N, NO_REVISION)
    for suffix in ("data", "category"):
        mode = os.stat(session.cad_dir / f"{session.name(0)}.{suffix}").st_mode & 0o777
        assert mode == 0o666 & ~UMASK


# -- any request at all ------------------------------------------------------------------------
token = st.text(st.characters(min_codepoint=33, max_codepoint=126, exclude_characters=":"), min_size=1, max_size=12)
header_values = st.one_of(st.just("http://127.0.0.1:{port}"), st.just("127.0.0.1:{port}"), token, st.just(""))
requests = st.fixed_dictionaries(
    {
        "method": st.sampled_from(["GET", "PUT", "POST", "DELETE", "PATCH", "OPTIONS", "HEAD", "G\x00T", "PUT PUT"]),
        "path": st.one_of(
            st.sampled_from(
                [
                    "/",
                    "/api/session",
                    "/api/frames/0/label",
                    "/api/frames/1/carry",
                    "/api/frames/9/label",
                    "/assets/../frames.py",
                    "/favicon.ico",
                    "//etc/passwd",
                    "/api/frames/-1/label",
                ]
            ),
            token.map(lambda t: "/" + t),
        ),  # fmt: skip
        "headers": st.dictionaries(
            st.sampled_from(["Host", "Origin", "Content-Length", "Transfer-Encoding", "Content-Type", "Connection"]),
            header_values | st.integers(-5, 10**7).map(str),
            max_size=6,
        ),
        "body": st.one_of(
            st.binary(max_size=300),
            st.builds(lambda d, c: label_body(d, c), st.floats(-1, 20, allow_nan=False), st.integers(-2, 6)),
            st.recursive(
                st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=5),
                lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=5), kids, max_size=4),
                max_leaves=30,
            ).map(lambda v: json.dumps(v).encode()),
        ),  # fmt: skip
    }
)


@pytest.fixture(scope="module")
def fuzz_target(tmp_path_factory):
    folder = tiny_dataset(tmp_path_factory.mktemp("fuzz") / "data", frames=3)
    session = open_session(folder, SessionOptions(Prefill.none, directions=N, radius=R))
    server_module._Handler.timeout, saved = 0.3, server_module._Handler.timeout
    srv = serving(session)
    before = {p for p in folder.rglob("*")}
    yield srv, session, folder, before
    server_module._Handler.timeout = saved
    srv.shutdown()
    srv.server_close()


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(request=requests)
def test_no_request_crashes_the_server_or_writes_what_it_was_not_asked_to(fuzz_target, request):
    srv, session, folder, before = fuzz_target
    port = srv.server_address[1]
    headers = "".join(f"{k}: {v.replace('{port}', str(port))}\r\n" for k, v in request["headers"].items())
    data = f"{request['method']} {request['path']} HTTP/1.1\r\n{headers}\r\n".encode() + request["body"]
    answer = raw_exchange(srv, data, read_s=2.0)
    assert answer == b"" or answer.startswith(b"HTTP/1."), answer[:60]
    if answer.startswith(b"HTTP/1."):
        assert int(answer.split(b" ", 2)[1]) in range(200, 600)
    written = {p for p in folder.rglob("*")} - before
    allowed = {session.cad_dir / f"{session.name(i)}.{s}" for i in range(len(session)) for s in ("data", "category")}
    assert written <= allowed | {session.cad_dir / "meta.json"}, written - allowed
    with urllib.request.urlopen(srv.url + "api/session", timeout=5) as reply:  # still serving
        assert reply.status == 200


def test_the_cli_warns_beyond_loopback_and_prints_the_machines_address(sequence, monkeypatch):
    from typer.testing import CliRunner

    from cad_train.cli.label import app

    def interrupted(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(LabelServer, "serve_forever", interrupted)
    result = CliRunner().invoke(app, [str(sequence), "--no-browser", "--prefill", "none", "--host", "0.0.0.0",
                                      "--port", "0"])  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "WARNING: bound to 0.0.0.0" in result.output and "open http://0.0.0.0" not in result.output
    quiet = CliRunner().invoke(app, [str(sequence), "--no-browser", "--prefill", "none", "--port", "0"])
    assert "WARNING" not in quiet.output and "open http://127.0.0.1:" in quiet.output
