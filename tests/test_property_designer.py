"""Property over the WebSocket (issue 9): random sequences of valid and invalid messages from
several clients never drop a client that reads, and every message with an id is answered (a
reply, an ``ack`` or an ``error``); text that is not a message with an id gets an ``error``.

One server and three connections serve every example (a few messages each), so an example
costs a few milliseconds; the costly-change worker does not rest between changes here.

It runs 500 examples in the ci profile. Deliberate bugs (monkeypatched in a throwaway script,
session 14), each caught at the same example by 2,000, 1,000 and 500 examples: a costly change
replaced in the queue not answered (its superseded ack never sent: example 56), the errors of
ids ending in 3 sent without their id (12), the acks of ids ending in 7 not sent (27)."""

from __future__ import annotations

import itertools
import json
import time
from collections.abc import Iterator
from contextlib import ExitStack
from typing import Any

import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")
from conftest import ci_examples  # noqa: E402
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from test_designer_protocol import recv  # noqa: E402
from websockets.sync.client import ClientConnection, connect  # noqa: E402

from freewalk.designer.server import ThreadedServer  # noqa: E402

CLIENTS = 3
TIMEOUT = 30.0

number = st.one_of(st.floats(allow_nan=False, allow_infinity=False, width=32),
                   st.integers(-10, 10), st.sampled_from([0, 0.1, 1, 2.33, 5, 1e6]))
param = st.sampled_from(["vr", "speed", "lcr", "fc", "dc", "time_scale", "response",
                         "constraint", "supports", "loop", "warp"])
params = st.dictionaries(param, st.one_of(number, st.booleans(), st.just("phases")),
                         min_size=1, max_size=3)
valid = st.sampled_from([
    {"type": "set", "params": {"vr": 1.2}}, {"type": "set", "params": {"lcr": 1.2, "fc": 0.9}},
    {"type": "set", "params": {"lcr": 1.2, "dc": 1.1}}, {"type": "set", "params": {"fc": 0.1}},
    {"type": "set", "params": {"lcr": 2.33}}, {"type": "set", "params": {"lcr": 0.1}},
    {"type": "set", "params": {"fc": 5.0}}, {"type": "set", "params": {"fc": 0.0}},
    {"type": "set", "params": {"speed": 1.4, "response": 0.0}},
    {"type": "set", "params": {"response": 0.3}}, {"type": "set", "params": {"time_scale": 2}},
    {"type": "set", "params": {"constraint": 0}}, {"type": "set", "params": {"constraint": 3}},
    {"type": "set", "params": {"supports": "phases"}},
    {"type": "set", "params": {"trajectories": {"knee_flexion": {"alpha": 1.3}}}},
    {"type": "set", "params": {"height": 1.6}}, {"type": "path", "preset": "circle:3"},
    {"type": "path", "points": [[0, 0], [2, 1], [4, 0]]}, {"type": "path", "preset": "line"},
    {"type": "style", "name": "tired"}, {"type": "style", "name": "neutral"},
    {"type": "pause"}, {"type": "resume"}, {"type": "restart"}, {"type": "state"},
    {"type": "ping"}, {"type": "export", "format": "glb", "seconds": 2},
])
invalid = st.one_of(
    st.builds(lambda p: {"type": "set", "params": p}, params),
    st.sampled_from([{"type": "dance"}, {"type": "set"}, {"type": "set", "params": {}},
                     {"type": "path", "points": [[0, 0]]}, {"type": "style", "name": "x"},
                     {"type": "pause", "now": True}, {"type": "export", "format": "fbx"}])
)
message = st.one_of(valid, invalid)
garbage = st.sampled_from(["{not json", "[1, 2]", "[" * 100 + "]" * 100, '{"vr": NaN}', "",
                           '{"type": "set", "params": {"vr": ' + "9" * 41 + '}, "id": 1}'])
"""Text refused before its fields are read (so without the id): answered by an error."""
step = st.tuples(st.integers(0, CLIENTS - 1), st.one_of(message, message, message, garbage))


@pytest.fixture(scope="module")
def clients() -> Iterator[list[ClientConnection]]:
    with ThreadedServer() as srv, ExitStack() as stack:  # (the connections closed first)
        srv.hub.costly_rest = 0.0
        conns = [stack.enter_context(connect(srv.ws_url, max_size=None, max_queue=None,
                                             close_timeout=2))
                 for _ in range(CLIENTS)]
        for c in conns:
            assert recv(c)["type"] == "hello"
        yield conns


_ids = itertools.count()


def _drain_until(conn: ClientConnection, ids: set[str], errors: int) -> None:
    """Read until every id in ``ids`` and ``errors`` errors without an id have come."""
    end = time.monotonic() + TIMEOUT
    while ids or errors > 0:
        assert time.monotonic() < end, f"not answered: {sorted(ids)}, {errors} errors"
        m: dict[str, Any] = recv(conn, timeout=TIMEOUT)
        if m.get("id") in ids:
            assert m["type"] in ("ack", "error", "pong", "state", "export"), m
            ids.discard(m["id"])
        elif m["type"] == "error" and "id" not in m and "walker" not in m["message"]:
            errors -= 1


# (websockets' keepalive pings, the clients' and the server's, draw their payload from the
# `random` module in their own threads; one that falls while Hypothesis draws an example
# makes it warn that a strategy used `random`, which none of these does)
@pytest.mark.filterwarnings("ignore:Do not use the `random` module inside strategies")
@ci_examples(500)
@given(st.lists(step, min_size=1, max_size=5))
def test_every_message_is_answered_and_no_reader_is_dropped(
        clients: list[ClientConnection], steps: list[tuple[int, Any]]) -> None:
    expect: list[set[str]] = [set() for _ in clients]
    garbage_sent = [0] * len(clients)
    for k, msg in steps:
        if isinstance(msg, dict):
            msg_id = f"p{next(_ids)}"
            expect[k].add(msg_id)
            clients[k].send(json.dumps({**msg, "id": msg_id}))
        else:
            garbage_sent[k] += 1
            clients[k].send(msg)
    for conn, ids, errors in zip(clients, expect, garbage_sent, strict=True):
        _drain_until(conn, ids, errors)
