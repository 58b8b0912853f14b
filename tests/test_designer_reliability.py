"""The designer under hostile or careless use (issue 9; docs/reliability.md).

Each test first reproduces what the issue reports (the exact message, header or request),
then checks that the server answers it and keeps serving everyone."""

from __future__ import annotations

import asyncio
import base64
import contextlib
import http.client as httpclient
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")
from test_designer_protocol import frame, http, recv, reset, wait_for  # noqa: E402
from websockets.exceptions import InvalidStatus  # noqa: E402
from websockets.sync.client import ClientConnection, connect  # noqa: E402
from websockets.typing import Origin  # noqa: E402

from freewalk.designer import server as server_module  # noqa: E402
from freewalk.designer.server import ExportBusyError, Exports, ThreadedServer  # noqa: E402

Msg = dict[str, Any]


@pytest.fixture(scope="module")
def server() -> Iterator[ThreadedServer]:
    with ThreadedServer(allow_origins=["http://studio.example:9000"]) as srv:
        yield srv


@pytest.fixture
def ws(server: ThreadedServer) -> Iterator[ClientConnection]:
    reset(server)
    with connect(server.ws_url, max_size=None, max_queue=None, close_timeout=2) as conn:
        assert recv(conn)["type"] == "hello"
        yield conn


def answer(conn: ClientConnection, msg: Msg, timeout: float = 10.0) -> Msg:
    """Send ``msg`` with a fresh id; its reply, ack or error (superseded acks included)."""
    msg_id = f"q{time.monotonic_ns()}"
    conn.send(json.dumps({**msg, "id": msg_id}))
    return wait_for(conn, lambda m: m.get("id") == msg_id, timeout=timeout)


def still_serving(server: ThreadedServer, conn: ClientConnection) -> None:
    """Frames go on for this client, a new client connects, HTTP answers."""
    a = frame(conn)
    b = frame(conn)
    assert b["seq"] > a["seq"]
    with connect(server.ws_url, close_timeout=2) as other:
        assert recv(other)["type"] == "hello"
    assert http(server, "/api/state")[0] == 200


# -- item 1: one documented message must not kill the designer ---------------------------------

@pytest.mark.parametrize("params", [{"lcr": 1.2, "fc": 0.9}, {"lcr": 1.2, "dc": 1.1}])
def test_lcr_with_fc_or_dc_is_answered_and_the_designer_keeps_running(
        ws: ClientConnection, server: ThreadedServer, params: Msg) -> None:
    m = answer(ws, {"type": "set", "params": params})
    assert m["type"] in ("ack", "error"), m
    frames = [frame(ws) for _ in range(30)]
    assert [f["seq"] for f in frames] == sorted({f["seq"] for f in frames})
    assert frames[-1]["t"] > frames[0]["t"] and not frames[-1]["paused"]
    still_serving(server, ws)


def test_an_exception_in_a_handler_is_an_error_reply(
        ws: ClientConnection, server: ThreadedServer, monkeypatch: pytest.MonkeyPatch) -> None:
    from freewalk.walking.crowd import Walker

    def broken(*args: Any) -> None:
        raise IndexError("invalid index to scalar variable.")

    # (on the class: a height or table change still on its way from the reset may replace
    # the session's walker after this line)
    monkeypatch.setattr(Walker, "set_lcr_fc", broken)
    before = answer(ws, {"type": "state"})["gait"]["target"]
    m = answer(ws, {"type": "set", "params": {"lcr": 1.2, "fc": 0.9}})
    assert m["type"] == "error" and "IndexError" in m["message"], m
    assert answer(ws, {"type": "state"})["gait"]["target"] == before  # restored
    still_serving(server, ws)


def test_a_step_that_fails_after_a_change_undoes_it(
        ws: ClientConnection, server: ThreadedServer, monkeypatch: pytest.MonkeyPatch) -> None:
    session = server.hub.session
    walker = session.walker
    real_step = walker.step
    target_vr = 2.5

    def step(dt: float, gait: Any = None) -> Any:
        if float(walker.state.target.vr.reshape(-1)[0]) == target_vr:
            raise IndexError("too many indices for array: array is 0-dimensional")
        return real_step(dt, gait)

    monkeypatch.setattr(walker, "step", step)
    assert answer(ws, {"type": "set", "params": {"vr": target_vr}})["type"] == "ack"
    err = wait_for(ws, lambda m: m["type"] == "error")
    assert "undone" in err["message"] and "IndexError" in err["message"]
    st = wait_for(ws, lambda m: m["type"] == "state")
    assert st["gait"]["target"]["vr"] == 1.0 and not st["paused"]
    a, b = frame(ws), frame(ws)
    assert b["t"] > a["t"]  # the walker keeps walking


def test_single_parameter_changes_never_stop_the_walker(ws: ClientConnection) -> None:
    answer(ws, {"type": "set", "params": {"response": 0.3}})
    seen: list[Msg] = []
    for params in ({"fc": 0.1}, {"lcr": 2.33}, {"lcr": 0.1}, {"fc": 5.0}):
        reply = answer(ws, {"type": "set", "params": params})
        assert reply["type"] in ("ack", "error")
        # a second of the model's clock after each change (however long the machine takes
        # to compute it; 2,000 frames bound a walker whose clock stopped)
        frames: list[Msg] = [frame(ws)]
        while frames[-1]["t"] < frames[0]["t"] + 1.0 and len(frames) < 2000:
            m = recv(ws)
            seen.append(m)
            if m["type"] == "frame":
                frames.append(m)
        ts = [f["t"] for f in frames]
        assert ts[-1] >= ts[0] + 1.0, (params, len(frames))
        assert all(b > a for a, b in zip(ts, ts[1:], strict=False)), (params, ts)
        assert not any(f["paused"] for f in frames), params
    stopped = [m["message"] for m in seen if m["type"] == "error"]
    assert not any("stopped" in s for s in stopped), stopped


def test_websocket_from_the_page_itself_and_allowed_origins(server: ThreadedServer) -> None:
    port = server.url.rsplit(":", 1)[1].strip("/")
    for origin in (f"http://127.0.0.1:{port}", f"http://localhost:{port}",
                   "http://studio.example:9000"):
        with connect(server.ws_url, origin=Origin(origin), close_timeout=2) as c:
            assert recv(c)["type"] == "hello"


def test_dns_rebinding_host_is_refused(server: ThreadedServer) -> None:
    for path in ("/", "/api/state", "/api/style", "/static/app.js"):
        assert http(server, path, headers={"Host": "attacker.example"})[0] == 403, path
    with pytest.raises(InvalidStatus) as info:
        connect(server.ws_url, additional_headers={"Host": "attacker.example"},
                close_timeout=1)
    assert info.value.response.status_code == 403
    port = server.url.rsplit(":", 1)[1].strip("/")
    assert http(server, "/", headers={"Host": f"localhost:{port}"})[0] == 200


def test_cross_site_style_post_and_export_are_refused(server: ThreadedServer) -> None:
    style = json.dumps({"name": "evil"}).encode()
    status, body = http(server, "/api/style", style, headers={"Content-Type": "text/plain"})
    assert status == 415 and b"application/json" in body
    status, _ = http(server, "/api/style", style, headers={"Origin": "https://evil.example"})
    assert status == 403
    status, _ = http(server, "/api/style", style, headers={"Origin": "null"})
    assert status == 403
    assert http(server, "/api/export?format=bvh&seconds=0.1",
                headers={"Origin": "https://evil.example"})[0] == 403
    assert http(server, "/api/export?format=bvh&seconds=0.1",
                headers={"Sec-Fetch-Site": "cross-site"})[0] == 403
    assert json.loads(http(server, "/api/style")[1])["name"] != "evil"
    assert http(server, "/api/style", style)[0] == 200  # no Origin (curl): allowed


# -- item 8: payloads that dropped the connection -------------------------------------------------

HOSTILE = [
    ('{"type": "set", "params": {"vr": ' + "1" * 4000 + "}}", "digits"),
    ('{"type": "set", "params": {"vr": ' + "1" * 5000 + "}}", "digits"),
    ("[" * 30_000 + "]" * 30_000, "nested"),
    ('{"type": "set", "params": {"vr": 1e999}}', "too large"),
]


@pytest.mark.parametrize(("text", "expect"), HOSTILE)
def test_hostile_json_gets_an_error_and_the_connection_stays(
        ws: ClientConnection, text: str, expect: str) -> None:
    ws.send(text)
    m = wait_for(ws, lambda m: m["type"] == "error")
    assert expect in m["message"], m["message"]
    a, b = frame(ws), frame(ws)
    assert b["seq"] > a["seq"]
    assert answer(ws, {"type": "ping"})["type"] == "pong"


@pytest.mark.parametrize(("text", "expect"), HOSTILE)
def test_hostile_json_style_post_is_400(server: ThreadedServer, text: str, expect: str) -> None:
    status, body = http(server, "/api/style", text.encode())
    assert status == 400 and expect in json.loads(body)["message"]


def _post_claiming(server: ThreadedServer, headers: dict[str, str], body: bytes) -> int:
    host, port = server.url.split("//")[1].strip("/").split(":")
    conn = httpclient.HTTPConnection(host, int(port), timeout=10)
    conn.putrequest("POST", "/api/style")
    for k, v in headers.items():
        conn.putheader(k, v)
    conn.endheaders()
    with_error = False
    try:
        conn.send(body)
    except OSError:
        with_error = True
    status = conn.getresponse().status
    conn.close()
    return status if not with_error or status else 0


def test_huge_bodies_are_refused_while_reading(server: ThreadedServer) -> None:
    # 200 MB announced, 1 MB sent: answered at once from Content-Length.
    assert _post_claiming(server, {"Content-Type": "application/json",
                                   "Content-Length": str(200 * 1024 * 1024)},
                          b" " * (1024 * 1024)) == 413
    # Chunked, no length: refused once 64 KiB have streamed in.
    chunk = b" " * 8192
    chunked = b"".join(b"%x\r\n%s\r\n" % (len(chunk), chunk) for _ in range(64)) + b"0\r\n\r\n"
    assert _post_claiming(server, {"Content-Type": "application/json",
                                   "Transfer-Encoding": "chunked"}, chunked) == 413


# -- item 3: backpressure ------------------------------------------------------------------------

def raw_websocket(server: ThreadedServer) -> socket.socket:
    """A WebSocket that completes the handshake and then never reads (small buffers)."""
    host, port = server.url.split("//")[1].strip("/").split(":")
    sock = socket.socket()
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    sock.connect((host, int(port)))
    key = base64.b64encode(os.urandom(16)).decode()
    sock.sendall((f"GET /ws HTTP/1.1\r\nHost: {host}:{port}\r\nUpgrade: websocket\r\n"
                  f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                  "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    head = b""
    while b"\r\n\r\n" not in head:
        head += sock.recv(1)
    assert head.startswith(b"HTTP/1.1 101"), head
    return sock


def test_clients_that_never_read_are_closed_and_readers_are_not(
        ws: ClientConnection, server: ThreadedServer) -> None:
    hub = server.hub
    silent = [raw_websocket(server) for _ in range(3)]
    try:
        deadline = time.monotonic() + 30.0
        while len(hub.clients) > 1 and time.monotonic() < deadline:
            frame(ws)
        assert len(hub.clients) == 1, "the clients that never read are still connected"
        assert answer(ws, {"type": "ping"})["type"] == "pong"
    finally:
        for s in silent:
            s.close()


def test_a_flood_of_height_changes_is_coalesced_and_rate_limited(
        ws: ClientConnection, server: ThreadedServer) -> None:
    with connect(server.ws_url, max_size=None, max_queue=None, close_timeout=2) as flood:
        recv(flood)
        ids = {f"h{k}" for k in range(1000)}
        for k in range(1000):
            flood.send(json.dumps({"type": "set", "params": {"height": 1.5 + (k % 50) / 100},
                                   "id": f"h{k}"}))
        answers: dict[str, Msg] = {}
        end = time.monotonic() + 60.0
        while ids - set(answers) and time.monotonic() < end:
            m = recv(flood, timeout=30.0)
            if m.get("id") in ids:
                answers[m["id"]] = m
        assert set(answers) == ids, f"{len(ids - set(answers))} messages not answered"
        limited = [m for m in answers.values() if "rate limit" in m.get("message", "")]
        superseded = [m for m in answers.values() if m.get("superseded")]
        applied = [m for m in answers.values() if m["type"] == "ack" and not m.get("superseded")]
        assert limited and applied and len(applied) < 100, (len(limited), len(applied))
        assert len(limited) + len(superseded) + len(applied) == 1000
    # the well-behaved client was never dropped, and the last accepted height holds
    assert answer(ws, {"type": "ping"})["type"] == "pong"


# -- item 9: exports ------------------------------------------------------------------------------

def test_exports_are_bounded_and_their_folders_removed(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    release = asyncio.Event()
    running: list[int] = []
    peak = [0]

    async def fake(settings: Any, fmt: str, seconds: float, folder: Path) -> Path:
        running.append(1)
        peak[0] = max(peak[0], len(running))
        (folder / "freewalk.bvh.part").write_text("partial")
        try:
            await release.wait()
        finally:
            running.pop()
        out = folder / "freewalk.bvh"
        out.write_text("done")
        return out

    monkeypatch.setattr(server_module, "_export_subprocess", fake)

    async def scenario() -> tuple[list[Any], int]:
        exports = Exports()
        n = server_module.MAX_EXPORTS + server_module.MAX_EXPORTS_WAITING
        tasks = [asyncio.create_task(exports.make({}, "bvh", 1.0)) for _ in range(n)]
        await asyncio.sleep(0.05)
        with pytest.raises(ExportBusyError, match="busy"):
            await exports.make({}, "bvh", 1.0)
        cancelled = tasks.pop(0)
        cancelled.cancel()  # Ctrl-C or a closed tab during an export
        await asyncio.sleep(0.05)
        left = len(list(tmp_path.iterdir()))
        release.set()
        outs = await asyncio.gather(*tasks)
        for out in outs:
            exports.release(out.parent)
        return outs, left

    outs, left_after_cancel = asyncio.run(scenario())
    assert peak[0] == server_module.MAX_EXPORTS
    # the cancelled export's folder is gone; a waiting one took its place
    assert left_after_cancel == server_module.MAX_EXPORTS
    assert len(outs) == server_module.MAX_EXPORTS + server_module.MAX_EXPORTS_WAITING - 1
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_during_exports_leaves_nothing_and_prints_no_traceback(tmp_path: Path) -> None:
    env = {**os.environ, "TMPDIR": str(tmp_path)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "freewalk", "design", "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().split()[2]

        def export() -> None:
            with contextlib.suppress(Exception):  # the server goes away mid-export
                urllib.request.urlopen(url + "api/export?format=glb&seconds=120", timeout=60)

        threads = [threading.Thread(target=export, daemon=True) for _ in range(2)]
        for t in threads:
            t.start()
        deadline = time.monotonic() + 20.0
        while len(list(tmp_path.glob("freewalk-export-*"))) < 2:
            assert time.monotonic() < deadline, "the exports did not start"
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        code = proc.wait(timeout=20)
        out = proc.stdout.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert code == 0, out
    assert "Traceback" not in out and "CancelledError" not in out, out
    assert "cannot listen" not in out and "stopped" in out, out
    assert list(tmp_path.glob("freewalk-export-*")) == []


def test_a_port_in_use_says_cannot_listen() -> None:
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        r = subprocess.run([sys.executable, "-m", "freewalk", "design", "--no-browser",
                            "--port", str(port)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "cannot listen" in r.stderr and "Traceback" not in r.stderr



def test_an_export_whose_file_is_gone_ends_without_a_traceback(tmp_path: Path
                                                                          ) -> None:
    # a stopping server removes the exports' folders (Exports.cleanup): a clean-clone CI run
    # saw the file go between its stat and its opening, and uvicorn printed the
    # FileNotFoundError as a traceback
    from freewalk.designer.responses import ExportFile

    out = tmp_path / "walk.glb"
    out.write_bytes(b"glTF")
    answer = ExportFile(out, media_type="model/gltf-binary", filename="walk.glb",
                        stat_result=os.stat(out))
    out.unlink()
    sent: list[dict[str, object]] = []

    async def receive() -> dict[str, object]:  # (the client waits for its answer)
        await asyncio.sleep(3600.0)
        return {"type": "http.disconnect"}

    async def send(message: dict[str, object]) -> None:
        sent.append(message)

    scope = {"type": "http", "method": "GET", "path": "/api/export", "headers": []}
    asyncio.run(answer(scope, receive, send))  # type: ignore[arg-type]
    # no FileNotFoundError: ended quietly, a 503 if its answer had not started, else no
    # byte of the file sent
    assert sent and sent[0]["type"] == "http.response.start", sent
    assert sent[0]["status"] == 503 or all(b"glTF" not in m.get("body", b"")  # type: ignore[operator]
                                           for m in sent), sent
