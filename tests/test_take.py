"""Takes (issue 13): a walk keyed over time, written by hand or recorded by the designer,
rendered by a headless designer session; checked against the Walker's response law, the
styles' values and the designer's own recording."""

from __future__ import annotations

import json
import math
import time
import urllib.request
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from websockets.sync.client import connect

from freewalk.cli import main
from freewalk.designer.server import ThreadedServer
from freewalk.errors import TakeError
from freewalk.walking.take import SCHEMA, load_take, parse_take, render_take, take_from_dict

TAKE: dict[str, Any] = {"schema": SCHEMA, "duration": 5.0,
        "start": {"vr": 1.0, "response": 0.3, "constraint": 0},
        "keys": [{"t": 2.0, "message": {"type": "set", "params": {"vr": 2.0}}},
                 {"t": 3.0, "message": {"type": "style", "name": "tired"}}]}


def test_a_key_moves_the_walk_as_the_walkers_response_does() -> None:
    m = render_take(take_from_dict(TAKE), fps=60)
    assert m.frames == 300
    t, vr = m.times, np.asarray(m.pose.gait.vr).reshape(m.frames)
    assert np.allclose(vr[t < 1.98], 1.0)
    # VR follows its first-order response to the key (free walking, 4.1): 2 - exp(-dt / 0.3)
    for at in (2.3, 2.6, 3.5):
        k = int(np.argmin(np.abs(t - at)))
        assert vr[k] == pytest.approx(2.0 - math.exp(-(t[k] - 2.0) / 0.3), abs=0.03), at
    # the style key: the personification reaches tired's values (the style's speed is not
    # applied: a style changes how the figure walks, not how fast)
    assert vr[-1] == pytest.approx(2.0, abs=1e-3)
    plain = render_take(take_from_dict({**TAKE, "keys": TAKE["keys"][:1]}), fps=60)
    before, after = t < 3.0, t > 3.5
    np.testing.assert_array_equal(m.positions[before], plain.positions[before])
    assert np.abs(m.positions[after] - plain.positions[after]).max() > 0.02  # tired's posture
    assert parse_take(json.dumps(TAKE)) == take_from_dict(TAKE)


@pytest.mark.parametrize("change, words", [
    ({"keys": [{"t": 1.0, "message": {"type": "set", "params": {"warp": 1}}}]},
     r"key 0 \(line \d+\).*warp"),
    ({"keys": [{"t": 3.0, "message": {"type": "set", "params": {"vr": 1.2}}},
               {"t": 1.0, "message": {"type": "set", "params": {"vr": 1.3}}}]},
     "key 1 .*comes before the previous key's 3"),
    ({"keys": [{"t": 9.0, "message": {"type": "set", "params": {"vr": 1.2}}}]},
     r"key 0 .*t=9.0 must be a time in \[0, 5\] s"),
    ({"schema": "freewalk.take/9"}, "schema='freewalk.take/9' is not known"),
    ({"keys": [{"t": 1.0, "message": {"type": "pause"}}]}, "message must be an object of type"),
])
def test_a_bad_take_names_the_key_and_its_line(tmp_path: Path, change: dict[str, object],
                                               words: str) -> None:
    f = tmp_path / "bad.json"
    f.write_text(json.dumps({**TAKE, **change}, indent=1))
    with pytest.raises(TakeError, match=words):
        load_take(f)


def test_the_designer_records_a_take_that_renders_as_it_walked(tmp_path: Path) -> None:
    with ThreadedServer() as srv, connect(srv.ws_url, max_size=None) as ws:
        time.sleep(0.3)
        ws.send(json.dumps({"type": "set", "params": {"vr": 1.6}}))
        time.sleep(0.4)
        ws.send(json.dumps({"type": "set", "params": {"trajectories": {
            "knee_flexion": {"alpha": 1.2}}}}))
        time.sleep(0.4)
        with urllib.request.urlopen(srv.url + "api/take") as r:
            text = r.read().decode()
        live_vr = float(srv.hub.session.walker.state.gait.vr[0])
    take = parse_take(text)
    assert [k.message["type"] for k in take.keys] == ["set", "set"]
    assert take.keys[0].message["params"] == {"vr": 1.6}
    assert 0.0 < take.keys[0].t < take.keys[1].t <= take.duration
    m = render_take(take, fps=60)
    # the rendered walk reaches what the designer's walker had at the end of the recording
    assert float(np.asarray(m.pose.gait.vr).reshape(-1)[-1]) == pytest.approx(live_vr, abs=0.02)
    out = tmp_path / "take.json"
    out.write_text(text)
    bvh = tmp_path / "take.bvh"
    assert main(["walk", "--take", str(out), "-o", str(bvh)]) == 0
    assert f"Frames: {m.frames}" in bvh.read_text()
    assert main(["walk", "--take", str(out), "--vr", "1", "-o", str(bvh)]) == 2


def test_a_session_started_with_a_style_object_keeps_it_in_its_take() -> None:
    """A session given a Style (not a name) starts its take with that style itself, so the
    take renders the walk the session walked."""
    from dataclasses import replace

    from freewalk.designer.session import Session
    from freewalk.model.personify import load_style

    tired = load_style("tired")
    custom = replace(tired, name="my tired", motor={},
                     beta={**tired.beta, "knee_flexion": np.array([9.0, 9.0])})
    session = Session(style=custom)
    poses = [session.tick(1 / 60) for _ in range(30)]
    take = take_from_dict(session.take().to_dict())
    assert take.start["style"]["name"] == "my tired"
    m = render_take(take, fps=60)
    np.testing.assert_allclose(m.positions[:30], [p.positions for p in poses], atol=1e-9)
    # (a name would have been "neutral": the walk would differ)
    neutral = render_take(take_from_dict({**take.to_dict(),
                                          "start": {**take.start, "style": "neutral"}}), fps=60)
    assert np.abs(neutral.positions[:30] - m.positions[:30]).max() > 0.005
    bad = {**take.to_dict(), "start": {**take.start, "style": {"trajectories": {"x": {}}}}}
    with pytest.raises(TakeError, match="start.style"):
        take_from_dict(bad)
