"""The designer's session without a server: what the figure shows when the walk is paused
and when an open path starts a new lap (issue 10's stepping defects, as the page sees them)."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the designer extra is not installed")

from freewalk.designer.protocol import parse_message  # noqa: E402
from freewalk.designer.session import Session  # noqa: E402


def send(session: Session, msg: dict[str, object]) -> None:
    session.apply(parse_message(json.dumps(msg)))


def test_pause_keeps_the_figure_where_it_is() -> None:
    s = Session(vr=1.2)
    for _ in range(120):
        walking = s.tick(1 / 60)
    assert walking.positions[0, 0] > 1.5  # two seconds along +x
    send(s, {"type": "pause"})
    for _ in range(10):
        paused = s.tick(1 / 60)
    np.testing.assert_allclose(paused.positions, walking.positions, atol=1e-9)


def test_a_new_lap_starts_afresh_at_the_path_start() -> None:
    s = Session(vr=2.0)
    send(s, {"type": "path", "points": [[0, 0], [1.5, 0], [3, 0]]})
    laps = s.lap
    worst_residual = worst_jump = 0.0
    prev = None
    for _ in range(60 * 5):
        lap = s.lap
        pose = s.tick(1 / 60)
        # the feet planted at the end of the last lap are not pulled to the new start: the
        # correction has nothing it cannot meet (before, 2.2 m) ...
        worst_residual = max(worst_residual, float(np.max(pose.residual)))
        body = pose.positions - pose.positions[0]
        if prev is not None:
            # ... and the limbs move relative to the pelvis as in any frame (before, 0.65 m)
            worst_jump = max(worst_jump, float(np.abs(body - prev).max()))
        prev = body
        assert s.lap >= lap
    assert s.lap > laps + 1
    assert worst_residual < 0.01
    assert worst_jump < 0.3


def test_undo_and_redo_step_through_the_changes() -> None:
    # issue 13: there was no undo; now every change of the settings can be undone and redone,
    # the walker moving back with its usual response (no jump of its time or place)
    from freewalk.errors import FreewalkError

    s = Session(vr=1.0, constraint=0)

    def send(msg: dict[str, object]) -> None:
        s.apply(parse_message(json.dumps(msg)))
        for _ in range(3):
            s.tick(1 / 60)

    send({"type": "set", "params": {"vr": 1.8}})
    send({"type": "set", "params": {"trajectories": {"knee_flexion": {"alpha": 1.3}}}})
    send({"type": "path", "preset": "circle:3"})
    knee = s.walker.state.person_target.values["alpha"]["knee_flexion"]
    assert np.allclose(knee, 1.3) and s.path_request.kind == "circle"
    t = s.walker.state.time
    send({"type": "undo"})
    assert s.path_request.kind == "line"
    assert s.walker.state.time >= t  # time goes on: undo is a change, not a rewind
    send({"type": "undo"})
    assert np.allclose(s.walker.state.person_target.values["alpha"]["knee_flexion"], 1.0)
    send({"type": "undo"})
    assert float(s.walker.state.target.vr[0]) == pytest.approx(1.0)
    with pytest.raises(FreewalkError, match="undo: nothing to undo"):
        s.apply(parse_message(json.dumps({"type": "undo"})))
    send({"type": "redo"})
    assert float(s.walker.state.target.vr[0]) == pytest.approx(1.8)
    send({"type": "redo"})
    assert np.allclose(s.walker.state.person_target.values["alpha"]["knee_flexion"], 1.3)
    send({"type": "set", "params": {"vr": 1.2}})  # a new change drops what was undone
    with pytest.raises(FreewalkError, match="redo: nothing to redo"):
        s.apply(parse_message(json.dumps({"type": "redo"})))
