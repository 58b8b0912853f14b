"""The designer's server: WebSocket protocol and HTTP endpoints (docs/designer.md).

One server (uvicorn in a thread, on a free loopback port) serves the whole module; each test
puts the walker back to a known state first."""

from __future__ import annotations

import json
import math
import statistics
import struct
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")
from websockets.sync.client import ClientConnection, connect  # noqa: E402

from freewalk.designer.server import ThreadedServer  # noqa: E402
from freewalk.model.personify import load_style  # noqa: E402
from freewalk.model.skeleton import JOINTS  # noqa: E402

Msg = dict[str, Any]


@pytest.fixture(scope="module")
def server() -> Iterator[ThreadedServer]:
    with ThreadedServer() as srv:
        yield srv


@pytest.fixture
def ws(server: ThreadedServer) -> Iterator[ClientConnection]:
    reset(server)
    with client(server) as conn:
        hello = recv(conn)
        assert hello["type"] == "hello"
        yield conn


def reset(server: ThreadedServer) -> None:
    with client(server) as c:
        for m in ({"type": "resume"}, {"type": "path", "preset": "line"},
                  {"type": "style", "name": "neutral"},
                  {"type": "set", "params": {"vr": 1.0, "time_scale": 1.0, "response": 0.3,
                                             "height": 1.75, "model": "calibrated",
                                             "supports": "requests"}}):
            c.send(json.dumps(m))
        c.send(json.dumps({"type": "ping", "id": "reset"}))
        wait_for(c, lambda m: m["type"] == "pong")


def recv(conn: ClientConnection, timeout: float = 5.0) -> Msg:
    msg: Msg = json.loads(conn.recv(timeout=timeout))
    return msg


def wait_for(conn: ClientConnection, pred: Callable[[Msg], bool], timeout: float = 5.0,
             seen: list[Msg] | None = None) -> Msg:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        m = recv(conn, timeout=max(0.01, end - time.monotonic()))
        if seen is not None:
            seen.append(m)
        if pred(m):
            return m
    raise AssertionError("no matching message in time")


def frame(conn: ClientConnection) -> Msg:
    return wait_for(conn, lambda m: m["type"] == "frame")


def client(server: ThreadedServer) -> ClientConnection:
    """A connection that reads everything the server sends as it comes (no flow control), so
    that it never holds the server up, and closes quickly."""
    return connect(server.ws_url, max_size=None, max_queue=None, close_timeout=2)


def frames_for(conn: ClientConnection, seconds: float) -> list[Msg]:
    out: list[Msg] = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = recv(conn)
        if m["type"] == "frame":
            out.append(m)
    return out


def error_for(conn: ClientConnection, text: str | bytes) -> str:
    conn.send(text)
    m = wait_for(conn, lambda m: m["type"] == "error")
    message: str = m["message"]
    return message


def http(server: ThreadedServer, path: str, data: bytes | None = None,
         headers: dict[str, str] | None = None) -> tuple[int, bytes]:
    """GET, or POST ``data`` as application/json (unless ``headers`` say otherwise)."""
    sent = {"Content-Type": "application/json"} if data is not None else {}
    sent.update(headers or {})
    req = urllib.request.Request(server.url + path.lstrip("/"), data=data, headers=sent,
                                 method="POST" if data is not None else "GET")
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return int(r.status), bytes(r.read())
    except urllib.error.HTTPError as exc:
        return int(exc.code), bytes(exc.read())


# -- frames -----------------------------------------------------------------------------------

def test_frames_carry_the_documented_fields(ws: ClientConnection) -> None:
    # 20 frames however long a loaded machine takes to send them (each within recv's bound)
    frames = [frame(ws) for _ in range(20)]
    f = frames[-1]
    for key in ("t", "seq", "rev", "phase", "support", "joints", "sites", "gait", "paused"):
        assert key in f
    assert list(f["joints"]) == list(JOINTS) and len(f["joints"]) == 21
    for p in f["joints"].values():
        assert len(p) == 3 and all(math.isfinite(x) for x in p)
    assert set(f["phase"]) == {"left", "right"}
    assert all(0.0 <= f["phase"][s] < 1.0 for s in ("left", "right"))
    assert all(isinstance(f["support"][s], bool) for s in ("left", "right"))
    g = f["gait"]
    for key in ("vr", "lcr", "dc", "fc", "stance_fraction", "speed_m_s", "stride_m",
                "cadence_steps_min", "driven", "roles", "target"):
        assert key in g
    assert g["driven"] == "vr" and g["roles"] == {"vr": "driven", "lcr": "adjusted",
                                                  "fc": "adjusted"}
    seqs = [x["seq"] for x in frames]
    assert seqs == sorted(seqs) and len(set(seqs)) == len(seqs)
    # each tick (seq) advances the model clock by its wall time, at most 0.1 s (a stalled
    # server does not jump): counted per tick, whatever the rate of the ticks (that rate is
    # bench/bench_server_load.py's figure)
    times = [x["t"] for x in frames]
    per_tick = np.diff(times) / np.diff(seqs)
    assert (per_tick > 0.0).all() and (per_tick <= 0.1 + 1e-9).all(), per_tick
    print(f"\nmodel clock: {1.0 / float(np.mean(per_tick)):.1f} ticks per model second")


def test_set_vr_changes_gait_and_motion_in_the_next_frame(ws: ClientConnection) -> None:
    def motion(frames: list[Msg]) -> tuple[float, float]:
        """Root speed (m/s) and the left ankle's forward speed in swing (m/s): the 90th
        percentile over the frames, robust to a late or repeated frame on a loaded machine."""
        x = [f["joints"]["Hips"][0] for f in frames]
        t = [f["t"] for f in frames]
        ankle = [f["joints"]["LeftFoot"][0] for f in frames]
        speeds = [(ankle[k + 1] - ankle[k]) / (t[k + 1] - t[k])
                  for k in range(len(t) - 1) if t[k + 1] - t[k] > 1e-3]
        return (x[-1] - x[0]) / (t[-1] - t[0]), float(np.percentile(speeds, 90))

    ws.send(json.dumps({"type": "set", "params": {"vr": 0.6, "response": 0.0}}))
    time.sleep(0.3)
    slow = frames_for(ws, 1.7)
    latencies, waits = [], []
    for k, vr in enumerate((2.2, 2.0, 2.4, 2.1, 2.2, 1.9, 2.3, 2.2)):
        ack: dict[str, int] = {}
        t0 = time.perf_counter()
        ws.send(json.dumps({"type": "set", "params": {"vr": vr}, "id": k}))

        def reflects(m: Msg, vr: float = vr, k: int = k, ack: dict[str, int] = ack) -> bool:
            if m["type"] == "ack" and m["id"] == k:
                ack["rev"], ack["seq"] = m["rev"], m["seq"]
            return (m["type"] == "frame" and "rev" in ack and m["rev"] >= ack["rev"]
                    and m["gait"]["target"]["vr"] == vr and m["gait"]["vr"] == vr)

        shown = wait_for(ws, reflects)
        latencies.append(1000.0 * (time.perf_counter() - t0))
        waits.append(shown["seq"] - ack["seq"])
        time.sleep(0.05)
    med, worst = statistics.median(latencies), max(latencies)
    print(f"\nset -> frame latency: median {med:.1f} ms, max {worst:.1f} ms "
          f"({len(latencies)} changes; loopback)")
    # the change shows in the next frame computed after it: counted in frames, not in
    # milliseconds, so that a loaded machine does not fail it
    assert max(waits) == 1, waits
    time.sleep(0.3)
    fast = frames_for(ws, 1.7)
    g0, g1 = slow[-1]["gait"], fast[-1]["gait"]
    assert g0["vr"] == pytest.approx(0.6) and g1["vr"] == pytest.approx(2.2)
    assert g1["stride_m"] > g0["stride_m"] * 1.5
    assert g1["cadence_steps_min"] > g0["cadence_steps_min"] * 1.5
    assert g1["speed_m_s"] == pytest.approx(2.2 * g1["leg_length_m"], rel=1e-4)
    (v0, r0), (v1, r1) = motion(slow), motion(fast)
    assert v0 == pytest.approx(g0["speed_m_s"], rel=0.2)
    assert v1 == pytest.approx(g1["speed_m_s"], rel=0.2)
    assert r1 > 1.5 * r0, "the swinging foot should move faster in a faster gait"


def test_motor_priorities_are_streamed(ws: ClientConnection) -> None:
    ws.send(json.dumps({"type": "set", "params": {"lcr": 1.6, "response": 0.0}}))
    g = wait_for(ws, lambda m: m["type"] == "frame" and m["gait"]["driven"] == "lcr")["gait"]
    assert g["roles"] == {"lcr": "driven", "fc": "held", "vr": "adjusted"}
    assert g["lcr"] == pytest.approx(1.6)
    assert g["vr"] == pytest.approx(1.6 * g["fc"], rel=1e-4)
    ws.send(json.dumps({"type": "set", "params": {"fc": 0.0}}))
    g = wait_for(ws, lambda m: m["type"] == "frame" and m["gait"]["driven"] == "fc")["gait"]
    assert g["roles"] == {"fc": "driven", "lcr": "held", "vr": "adjusted"}
    assert g["vr"] == 0.0 and g["dc"] is None  # frozen: Dc is infinite, sent as null


# -- errors -----------------------------------------------------------------------------------

BAD_MESSAGES: list[tuple[str | bytes, str]] = [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "JSON object"),
    (json.dumps({"type": "dance"}), "unknown message type"),
    (json.dumps({"params": {"vr": 1}}), "type"),
    (json.dumps({"type": "set", "params": {"vr": 1}, "x": "y"}), "unknown field"),
    ('{"type": "set", "params": {"vr": NaN}}', "NaN"),
    ('{"type": "set", "params": {"vr": Infinity}}', "Infinity"),
    (json.dumps({"type": "set", "params": {"vr": 7.5}}), "vr=7.5"),
    (json.dumps({"type": "set", "params": {"vr": "fast"}}), "expected a number"),
    (json.dumps({"type": "set", "params": {"height": 0.1}}), "height"),
    (json.dumps({"type": "set", "params": {"warp": 2}}), "unknown parameter"),
    (json.dumps({"type": "set", "params": {"vr": 1, "lcr": 1}}), "not both"),
    (json.dumps({"type": "set", "params": {"model": "/etc/passwd"}}), "model"),
    (json.dumps({"type": "set", "params": {"trajectories": {"tail_wag": {"alpha": 2}}}}),
     "unknown trajectory"),
    (json.dumps({"type": "set", "params": {"trajectories": {"knee_flexion": {"alpha": 9}}}}),
     "knee_flexion.alpha"),
    (json.dumps({"type": "set", "params": {"constraint": 9}}), "constraint"),
    (json.dumps({"type": "set", "params": {"supports": "always"}}), "supports"),
    (json.dumps({"type": "path", "points": [[0, 0]]}), "points"),
    (json.dumps({"type": "path", "preset": "spiral"}), "preset"),
    (json.dumps({"type": "style", "name": "/etc/hosts"}), "not a shipped style"),
    (json.dumps({"type": "style", "style": {"trajectories": {"hip_flexion": {"beta": 400}}}}),
     "hip_flexion.beta"),
    (json.dumps({"type": "export", "format": "fbx"}), "format"),
    (b"\x00\x01binary", "binary"),
    (json.dumps({"type": "ping", "pad": "x" * (70 * 1024)}), "too large"),
]


def test_bad_messages_get_errors_and_streaming_goes_on(ws: ClientConnection) -> None:
    before = frame(ws)
    for text, expect in BAD_MESSAGES:
        message = error_for(ws, text)
        assert expect in message, (text[:80], message)
        after = frame(ws)
        assert after["seq"] > before["seq"] and after["t"] > before["t"]
        before = after
    # Nothing half-applied: a set with one bad value changes nothing.
    error_for(ws, json.dumps({"type": "set", "params": {
        "vr": 2.5, "trajectories": {"knee_flexion": {"alpha": 1.5}, "elbow_flexion": {
            "alpha": 99}}}}))
    ws.send(json.dumps({"type": "state", "id": "s"}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m.get("id") == "s")
    assert st["gait"]["target"]["vr"] == 1.0
    assert st["personification"]["knee_flexion"]["alpha"] == [1.0, 1.0]


def test_constraint_control(ws: ClientConnection, server: ThreadedServer) -> None:
    ws.send(json.dumps({"type": "set", "params": {"constraint": 3}, "id": "c"}))
    m = wait_for(ws, lambda m: m.get("id") == "c" and m["type"] in ("ack", "error"))
    assert m["type"] == "ack"
    st = wait_for(ws, lambda m: m["type"] == "state")
    assert st["constraint"] == 3 and st["constraint_supported"]
    frame(ws)
    ws.send(json.dumps({"type": "set", "params": {"constraint": 0}}))
    assert wait_for(ws, lambda m: m["type"] == "state")["constraint"] == 0
    assert server.hub.session.walker.options.constraint == 0


def test_mandatory_support_ranges(ws: ClientConnection) -> None:
    # limp_left's coach lands its feet late: with support requests a foot in the walk
    # motor's support state may still be in the air; with the mandatory ranges (5.1 E) it
    # is on the floor (the line's floor is z = 0) whenever its support state says so.
    def highest_support_foot(frames: list[Msg]) -> float:
        worst = 0.0
        for f in frames:
            for side, prefix in (("left", "Left"), ("right", "Right")):
                if f["support"][side]:
                    low = min(p[2] for n, p in f["sites"].items() if n.startswith(prefix))
                    worst = max(worst, low)
        return worst

    ws.send(json.dumps({"type": "set", "params": {"constraint": 3}}))
    ws.send(json.dumps({"type": "style", "name": "limp_left"}))
    wait_for(ws, lambda m: m["type"] == "state" and m["style"]["name"] == "limp_left")
    frames_for(ws, 0.3)
    assert highest_support_foot(frames_for(ws, 1.5)) > 0.01
    ws.send(json.dumps({"type": "set", "params": {"supports": "phases"}}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["supports"] == "phases")
    assert st["constraint"] == 3
    frames_for(ws, 0.3)  # the feet come down
    assert highest_support_foot(frames_for(ws, 1.5)) < 0.002


# -- several clients, pause, paths, styles, body --------------------------------------------------

def test_two_clients_share_the_walker(ws: ClientConnection, server: ThreadedServer) -> None:
    with client(server) as other:
        assert recv(other)["type"] == "hello"
        # one walker: a frame of the same tick (seq) is the same for both clients. ``ws`` may
        # hold frames it received before ``other`` connected: read it up to other's frames
        # (a client may skip a tick when it reads late, so 30 of them to find common ones)
        theirs = {f["seq"]: f for f in (frame(other) for _ in range(30))}
        mine: dict[int, Msg] = {}
        while (not mine or max(mine) < max(theirs)) and len(mine) < 2000:
            f = frame(ws)
            mine[f["seq"]] = f
        common = sorted(set(mine) & set(theirs))
        assert common, (sorted(mine), sorted(theirs))
        for s in common:
            assert mine[s]["t"] == theirs[s]["t"] and mine[s]["joints"] == theirs[s]["joints"]
        other.send(json.dumps({"type": "set", "params": {"vr": 1.7}}))
        st = wait_for(ws, lambda m: m["type"] == "state")
        assert st["gait"]["target"]["vr"] == 1.7
        wait_for(ws, lambda m: m["type"] == "frame" and m["gait"]["target"]["vr"] == 1.7)
        ws.send(json.dumps({"type": "set", "params": {"trajectories": {
            "elbow_flexion": {"alpha": [1.4, 0.8]}}}}))
        st = wait_for(other, lambda m: m["type"] == "state"
                      and m["personification"]["elbow_flexion"]["alpha"] == [1.4, 0.8])
        assert len(server.hub.clients) >= 2
        # both keep receiving frames (counted, not timed)
        for conn in (other, ws):
            seqs = [frame(conn)["seq"] for _ in range(10)]
            assert seqs == sorted(set(seqs))


def test_pause_and_resume(ws: ClientConnection) -> None:
    ws.send(json.dumps({"type": "pause"}))
    wait_for(ws, lambda m: m["type"] == "frame" and m["paused"])
    held = [frame(ws) for _ in range(5)]  # counted, not timed
    assert len({f["t"] for f in held}) == 1 and all(f["paused"] for f in held)
    assert len({json.dumps(f["joints"]) for f in held}) == 1
    ws.send(json.dumps({"type": "resume"}))
    wait_for(ws, lambda m: m["type"] == "frame" and not m["paused"])
    moving = [frame(ws) for _ in range(10)]
    # the clock runs again: every frame later than the one before on the model's clock (its
    # rate against the wall clock is test_time_speed_scales_the_model_clock's business)
    ts = [f["t"] for f in moving]
    assert all(b > a for a, b in zip(ts, ts[1:], strict=False)) and ts[0] > held[0]["t"]
    assert len({json.dumps(f["joints"]) for f in moving}) == len(moving)


def test_time_speed_scales_the_model_clock(ws: ClientConnection) -> None:
    """The model clock runs at the time speed times the wall clock: each tick advances it by
    the tick's wall time times the speed. Measured per tick (seq) from the frames, as the
    ratio of the median advance at speed 0.5 to that at speed 1 in windows alternated on the
    same machine under the same load, not against the wall clock (a loaded machine stretches
    the ticks, and a stalled one is capped at 0.1 s)."""

    def per_tick(scale: float) -> float:
        ws.send(json.dumps({"type": "set", "params": {"time_scale": scale}}))
        wait_for(ws, lambda m: m["type"] == "state" and m["time_scale"] == scale)
        frame(ws)  # a tick that may have straddled the change
        frames = [frame(ws) for _ in range(30)]
        t, seq = np.array([f["t"] for f in frames]), np.array([f["seq"] for f in frames])
        return float(np.median(np.diff(t) / np.diff(seq)))

    advance: dict[float, list[float]] = {1.0: [], 0.5: []}
    for scale in (1.0, 0.5, 1.0, 0.5, 1.0):
        advance[scale].append(per_tick(scale))
    print(f"\nmodel seconds per tick: {advance[1.0]} at speed 1, {advance[0.5]} at 0.5")
    ratio = float(np.median(advance[0.5]) / np.median(advance[1.0]))
    assert ratio == pytest.approx(0.5, abs=0.1)


def test_path_messages(ws: ClientConnection) -> None:
    pts = [[0.0, 0.0], [2.0, 1.0], [4.0, -1.0], [6.0, 0.5]]
    ws.send(json.dumps({"type": "path", "points": pts}))
    path = wait_for(ws, lambda m: m["type"] == "path")  # to draw: with the polyline
    assert path["kind"] == "spline" and path["points"] == pts
    assert len(path["polyline"]) > len(pts) and path["polyline"][0] == [0.0, 0.0, 0.0]
    assert not path["closed"] and 6.0 < path["length"] < 9.0
    st = wait_for(ws, lambda m: m["type"] == "state")
    assert st["path"]["kind"] == "spline" and "polyline" not in st["path"]
    f = frame(ws)
    assert f["s"] < 0.2  # the walker starts the new path at its beginning
    assert math.hypot(*f["joints"]["Hips"][:2]) < 0.3
    frames = [f]  # a second of the model's clock (2,000 frames bound a stopped clock)
    while frames[-1]["t"] < f["t"] + 1.0 and len(frames) < 2000:
        frames.append(frame(ws))
    ys = [x["joints"]["Hips"][1] for x in frames]
    assert max(ys) > 0.1, "the walker should turn left along the spline"
    ws.send(json.dumps({"type": "path", "preset": "circle:3"}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["path"]["kind"] == "circle")
    assert st["path"]["closed"] and st["path"]["length"] == pytest.approx(2 * math.pi * 3)
    ws.send(json.dumps({"type": "path", "preset": "line"}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["path"]["kind"] == "line")
    assert st["path"]["length"] is None  # infinite


def test_style_by_name_and_by_json(ws: ClientConnection, server: ThreadedServer) -> None:
    ws.send(json.dumps({"type": "style", "name": "tired"}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["style"]["name"] == "tired")
    tired = load_style("tired")
    for name, alpha in tired.alpha.items():
        got = st["personification"][name]["alpha"]
        assert got == pytest.approx(alpha.tolist() if len(alpha) == 2 else float(alpha[0]))
    custom = {"name": "mine", "seed": 4, "motor": {"vr": 1.2},
              "trajectories": {"knee_flexion": {"alpha": 1.25, "beta": [2.0, 0.0]},
                               "vertical": {"noise": {"amplitude": 0.01, "smoothing": 0.5}}}}
    vr_before = st["gait"]["target"]["vr"]
    ws.send(json.dumps({"type": "style", "style": {**custom, "name": "mine, its speed aside"}}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["style"]["name"].endswith("aside"))
    assert st["gait"]["target"]["vr"] == pytest.approx(vr_before)  # speed only if asked
    ws.send(json.dumps({"type": "style", "style": custom, "motor": True}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["style"]["name"] == "mine")
    assert st["personification"]["knee_flexion"]["alpha"] == [1.25, 1.25]
    assert st["gait"]["target"]["vr"] == pytest.approx(1.2)
    status, body = http(server, "/api/style")
    saved = json.loads(body)
    assert status == 200 and saved["name"] == "mine" and saved["motor"] == {"vr": 1.2}
    assert saved["trajectories"]["knee_flexion"] == {"alpha": [1.25, 1.25], "beta": [2.0, 0.0]}
    assert saved["trajectories"]["vertical"]["noise"] == {"amplitude": 0.01, "smoothing": 0.5}
    saved["name"] = "posted"
    status, body = http(server, "/api/style", json.dumps(saved).encode())
    assert status == 200 and json.loads(body)["name"] == "posted"
    wait_for(ws, lambda m: m["type"] == "state" and m["style"]["name"] == "posted")
    status, body = http(server, "/api/style", b'{"trajectories": {"nose": {}}}')
    assert status == 400 and b"unknown trajectory" in body
    status, _ = http(server, "/api/style", b"x" * (65 * 1024))
    assert status == 413


def test_height_and_table_changes_keep_the_walk_going(ws: ClientConnection) -> None:
    before = frame(ws)
    ws.send(json.dumps({"type": "set", "params": {"height": 1.5, "model": "boulic1990"}}))
    st = wait_for(ws, lambda m: m["type"] == "state" and m["model"] == "boulic1990")
    assert st["height"] == 1.5
    after = frame(ws)
    assert after["t"] >= before["t"]
    # The walker goes on from where it was: no jump along the path, t% continues.
    assert abs(after["s"] - before["s"]) < 0.3
    dphase = (after["phase"]["left"] - before["phase"]["left"]) % 1.0
    assert dphase < 0.3
    assert after["gait"]["leg_length_m"] == pytest.approx(0.53 * 1.5)


# -- HTTP -------------------------------------------------------------------------------------

def test_http_state_cycle_and_page(server: ThreadedServer) -> None:
    status, body = http(server, "/")
    assert status == 200 and b'type="importmap"' in body and b"/static/app.js" in body
    for path in ("/static/app.js", "/static/scene.js", "/static/plots.js", "/static/style.css",
                 "/vendor/three/build/three.module.js",
                 "/vendor/three/examples/jsm/controls/OrbitControls.js"):
        assert http(server, path)[0] == 200, path
    status, body = http(server, "/api/state")
    st = json.loads(body)
    assert status == 200 and st["frame"]["type"] == "frame" and st["three_available"]
    assert st["meta"]["joints"] == list(JOINTS)
    status, body = http(server, "/api/cycle")
    cyc = json.loads(body)
    assert status == 200 and len(cyc["cycle"]) == 101
    for name in ("hip_flexion", "knee_flexion", "ankle_dorsiflexion"):
        assert len(cyc["model_curves"][name]) == 101
        assert len(cyc["measured"]["angles"][name]["mean"]) == len(cyc["measured"]["cycle"])
    assert cyc["measured"]["group"] in ("very_slow", "slow", "free", "fast", "very_fast")


def test_export_files(server: ThreadedServer) -> None:
    status, body = http(server, "/api/export?format=bvh&seconds=2")
    assert status == 200
    text = body.decode()
    assert text.startswith("HIERARCHY\nROOT Hips")
    motion = text[text.index("MOTION"):].splitlines()
    assert motion[1] == "Frames: 120"
    assert float(motion[2].split(":")[1]) == pytest.approx(1 / 60)
    assert len([ln for ln in motion[3:] if ln.strip()]) == 120

    status, body = http(server, "/api/export?format=glb&seconds=1")
    assert status == 200 and body[:4] == b"glTF"
    version, length = struct.unpack("<II", body[4:12])
    assert version == 2 and length == len(body)
    chunk_len, chunk_type = struct.unpack("<II", body[12:20])
    assert chunk_type == 0x4E4F534A  # "JSON"
    doc = json.loads(body[20:20 + chunk_len])
    assert doc["animations"] and doc["skins"]

    status, body = http(server, "/api/export?format=csv&seconds=1")
    rows = body.decode().strip().splitlines()
    assert status == 200 and rows[0].startswith("frame,time,joint,x,y,z")
    assert len(rows) == 1 + 60 * 21

    assert http(server, "/api/export?format=fbx")[0] == 400
    assert http(server, "/api/export?format=bvh&seconds=-1")[0] == 400
    assert http(server, "/api/export?format=bvh&seconds=nan")[0] == 400


def test_export_request_over_the_socket(ws: ClientConnection) -> None:
    ws.send(json.dumps({"type": "export", "format": "glb", "seconds": 3, "id": 9}))
    m = wait_for(ws, lambda m: m["type"] == "export")
    assert m["id"] == 9 and m["url"] == "/api/export?format=glb&seconds=3"


def test_command_prints_the_url_and_stops_cleanly_on_ctrl_c() -> None:
    import signal
    import subprocess
    import sys

    proc = subprocess.Popen(
        [sys.executable, "-m", "freewalk", "design", "--no-browser", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert "http://127.0.0.1:" in line, line
        url = line.split()[2]
        with connect(url.replace("http://", "ws://") + "ws", max_queue=None,
                     close_timeout=2) as conn:
            assert recv(conn)["type"] == "hello"
            assert frame(conn)["type"] == "frame"
            proc.send_signal(signal.SIGINT)
            code = proc.wait(timeout=10)
        rest = proc.stdout.read()
        assert code == 0, rest
        assert "stopped" in rest
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_the_walk_pauses_while_no_page_is_connected(server: ThreadedServer) -> None:
    # issue 13: the server walked (and burnt half a core) while no page was open; now it
    # sleeps until a page connects, and the walk resumes where it stood
    hub = server.hub
    deadline = time.monotonic() + 5.0
    while hub.clients and time.monotonic() < deadline:
        time.sleep(0.02)
    assert not hub.clients
    time.sleep(0.1)
    ticks, pauses = hub.ticks, hub.idle_pauses
    time.sleep(0.5)
    assert hub.ticks == ticks, "the walker stepped with no page connected"
    assert hub.idle_pauses >= 1 and pauses >= 1
    paused_t, paused_seq = hub.session.walker.state.time, hub.session.seq
    with client(server) as conn:
        got = [frame(conn) for _ in range(10)]  # it walks again (counted, not timed)
    ts, seqs = np.array([f["t"] for f in got]), np.array([f["seq"] for f in got])
    assert (np.diff(ts) > 0.0).all() and ts[0] >= paused_t
    # the model's clock resumed from where it paused, without the idle time's jump: no tick
    # since the pause advanced it by more than a tick's cap (0.1 s), idle time included
    assert (np.diff(np.concatenate([[paused_t], ts])) / np.diff(
        np.concatenate([[paused_seq], seqs])) <= 0.1 + 1e-9).all()
