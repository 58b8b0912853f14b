"""The designer under load, 10 s (the short version of bench/bench_server_load.py; figures
of the 60 s run in docs/reliability.md).

A designer server in its own process; 20 clients sending random valid and invalid messages
at 50 per second each, 5 that never read, one that floods 1,000 height changes per second,
and an observer. Asserted here is what does not depend on how loaded the machine is: no
reading client is dropped, every message is answered, the clients that never read are closed
and the server's memory stays bounded. (The observer's frame rate depends on the machine and
its other load: the bench prints it.)"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")

BENCH = Path(__file__).resolve().parents[1] / "bench" / "bench_server_load.py"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_server_load", BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # the client groups run in subprocesses by name
    spec.loader.exec_module(module)
    return module


def test_ten_seconds_of_load() -> None:
    out = _bench().measure(10.0)
    print("\n" + ", ".join(f"{k} {v:.1f}" if isinstance(v, float) else f"{k} {v}"
                           for k, v in out.items()))
    assert out["server_alive"]
    assert out["readers_dropped"] == 0
    # every message sent was answered, however many a loaded machine let the clients send
    # (their rates, like the observer's frame rate, are the bench's figures)
    assert out["messages_sent"] > 0 and out["answered"] == out["messages_sent"]
    assert out["flood_sent"] > 0 and out["flood_answered"] == out["flood_sent"]
    assert out["silent_closed"] == out["silent"] == 5
    assert out["observer_fps"] > 0.0  # frames kept coming to the reading observer
    assert out["rss_after_mib"] - out["rss_before_mib"] < 20.0
