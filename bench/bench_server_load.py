"""Load test of the designer server (loopback only, bounded in time; docs/reliability.md).

The server runs in a subprocess (``freewalk design --port 0``) so that its RSS is its own.
Clients: ``--clients`` (20) reading clients sending random valid and invalid messages at 50/s
each, ``--silent`` (5) that never read, one that floods 1000 height changes per second
(reading its answers), and one observer that only counts frames. Printed: observer frames/s
and largest gap, reading clients dropped, messages unanswered, silent clients closed, the
server's CPU use with no page connected (before and after the load; the walk pauses then)
and its RSS before and after.

    python bench/bench_server_load.py --seconds 60
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import websockets

SERVER_LOG = "/tmp/freewalk-bench-server.log"
IDLE_SECONDS = 5.0
"""How long the server's CPU use is measured with no page connected, before and after."""

VALID: list[dict[str, Any]] = [
    {"type": "set", "params": {"vr": 1.2}}, {"type": "set", "params": {"lcr": 1.2, "fc": 0.9}},
    {"type": "set", "params": {"fc": 0.1}}, {"type": "set", "params": {"lcr": 2.33}},
    {"type": "set", "params": {"fc": 5.0}}, {"type": "set", "params": {"vr": 1.0}},
    {"type": "set", "params": {"trajectories": {"knee_flexion": {"alpha": 1.2}}}},
    {"type": "style", "name": "tired"}, {"type": "style", "name": "neutral"},
    {"type": "ping"}, {"type": "state"}, {"type": "resume"},
]
INVALID: list[dict[str, Any]] = [
    {"type": "dance"}, {"type": "set", "params": {"vr": 99}}, {"type": "set", "params": {}},
    {"type": "path", "points": [[0, 0]]}, {"type": "set", "params": {"warp": 1}},
]


@dataclass
class Stats:
    sent: int = 0
    answered: int = 0
    dropped: int = 0
    frames: list[float] = field(default_factory=list)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (/proc/PID/stat), seconds."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def idle_cpu_percent(pid: int, seconds: float = IDLE_SECONDS) -> float:
    """The server's CPU use while no page is connected, % of one core."""
    start = cpu_seconds(pid)
    time.sleep(seconds)
    return 100.0 * (cpu_seconds(pid) - start) / seconds


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


async def talker(url: str, stats: Stats, rate: float, stop: float, flood: bool = False,
                 tag: str = "c") -> None:
    pending: set[str] = set()
    async with websockets.connect(url, max_size=None, max_queue=None) as ws:
        async def reader() -> None:
            async for raw in ws:
                m = json.loads(raw)
                if m.get("id") in pending:
                    pending.discard(m["id"])
                    stats.answered += 1

        task = asyncio.create_task(reader())
        k = 0
        period = 1.0 / rate
        next_t = time.monotonic()
        try:
            while time.monotonic() < stop:
                if flood:
                    msg: dict[str, Any] = {"type": "set",
                                           "params": {"height": random.uniform(1.5, 1.9)}}
                else:
                    msg = random.choice(VALID if random.random() < 0.7 else INVALID)
                msg_id = f"{tag}{k}"
                k += 1
                pending.add(msg_id)
                stats.sent += 1
                await ws.send(json.dumps({**msg, "id": msg_id}))
                next_t += period
                await asyncio.sleep(max(0.0, next_t - time.monotonic()))
            end = time.monotonic() + 10.0
            while pending and time.monotonic() < end:
                await asyncio.sleep(0.05)
        except websockets.ConnectionClosed:
            stats.dropped += 1
        task.cancel()


async def observer(url: str, stats: Stats, stop: float) -> None:
    async with websockets.connect(url, max_size=None, max_queue=None) as ws:
        while time.monotonic() < stop:
            m = json.loads(await ws.recv())
            if m["type"] == "frame":
                stats.frames.append(time.monotonic())


async def silent(url: str, stop: float) -> bool:
    """Connects and never reads; True if the server closed it before ``stop``."""
    reader, writer = await asyncio.open_connection(*url.split("//")[1].split("/")[0]
                                                   .split(":"))
    host = url.split("//")[1].split("/")[0]
    writer.write((f"GET /ws HTTP/1.1\r\nHost: {host}\r\nUpgrade: websocket\r\n"
                  "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                  "Sec-WebSocket-Version: 13\r\n\r\n").encode())
    await writer.drain()
    await asyncio.sleep(max(0.0, stop - time.monotonic()))
    closed = False
    end = time.monotonic() + 3.0  # what is buffered, then EOF if the server closed it
    while time.monotonic() < end:
        try:
            data = await asyncio.wait_for(reader.read(1 << 20), 0.5)
        except TimeoutError:
            break
        if not data:
            closed = True
            break
    writer.close()
    return closed


def _role(role: str, url: str, seconds: float, count: int) -> dict[str, Any]:
    """One group of clients in its own process (its own interpreter and event loop)."""
    async def go() -> dict[str, Any]:
        stop = time.monotonic() + seconds
        stats = Stats()
        if role == "talkers":
            await asyncio.gather(*(talker(url, stats, 50.0, stop, tag=f"c{i}_")
                                   for i in range(count)))
        elif role == "flood":
            await talker(url, stats, 1000.0, stop, flood=True, tag="f")
        elif role == "observer":
            await observer(url, stats, stop)
        else:
            closed = await asyncio.gather(*(silent(url, stop) for _ in range(count)))
            return {"closed": sum(closed)}
        return {"sent": stats.sent, "answered": stats.answered, "dropped": stats.dropped,
                "frames": stats.frames}
    return asyncio.run(go())


def run(url: str, seconds: float, clients: int, silents: int) -> dict[str, Any]:
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(4) as pool:
        jobs = {role: pool.submit(_role, role, url, seconds, n) for role, n in (
            ("talkers", clients), ("flood", 1), ("observer", 1), ("silent", silents))}
        res = {k: v.result() for k, v in jobs.items()}
    talk, flood, frames = res["talkers"], res["flood"], res["observer"]["frames"]
    gaps = [b - a for a, b in zip(frames, frames[1:], strict=False)]
    span = frames[-1] - frames[0] if len(frames) > 1 else 1.0
    return {"seconds": seconds, "messages_sent": talk["sent"], "answered": talk["answered"],
            "flood_sent": flood["sent"], "flood_answered": flood["answered"],
            "readers_dropped": talk["dropped"] + flood["dropped"],
            "observer_fps": (len(frames) - 1) / span,
            "observer_max_gap_ms": 1000.0 * max(gaps, default=0.0),
            "gaps_over_100ms": sum(1 for g in gaps if g > 0.1),
            "silent_closed": res["silent"]["closed"], "silent": silents}


def measure(seconds: float, clients: int = 20, silents: int = 5,
            constraint: int = 3) -> dict[str, Any]:
    """Start a designer subprocess (walking with support ``constraint``), load it for
    ``seconds``, return the figures."""
    log = open(SERVER_LOG, "w")  # noqa: SIM115 - the server writes its log here
    proc = subprocess.Popen([sys.executable, "-m", "freewalk", "design", "--no-browser",
                             "--port", "0", "--constraint", str(constraint)],
                            stdout=subprocess.PIPE, stderr=log,
                            text=True)
    try:
        assert proc.stdout is not None
        url = proc.stdout.readline().split()[2].replace("http://", "ws://") + "ws"
        time.sleep(1.0)
        before = rss_kib(proc.pid)
        idle_before = idle_cpu_percent(proc.pid)
        out = run(url, seconds, clients, silents)
        time.sleep(1.0)
        out["idle_cpu_before_pct"] = idle_before
        out["idle_cpu_after_pct"] = idle_cpu_percent(proc.pid)
        out["rss_before_mib"] = before / 1024
        out["rss_after_mib"] = rss_kib(proc.pid) / 1024
        out["server_alive"] = proc.poll() is None
        return out
    finally:
        proc.terminate()
        proc.wait(timeout=20)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--clients", type=int, default=20)
    ap.add_argument("--silent", type=int, default=5)
    ap.add_argument("--constraint", type=int, default=3,
                    help="the designer's support constraint (0: no correction, a cheaper step)")
    args = ap.parse_args()
    out = measure(args.seconds, args.clients, args.silent, args.constraint)
    for k, v in out.items():
        print(f"{k:24s} {v:.1f}" if isinstance(v, float) else f"{k:24s} {v}")


if __name__ == "__main__":
    main()
