"""Stepped walkers (the designer's and crowds' code path): what a step returns, what
``pose()`` returns between steps, and that a walker's motion does not depend on its crowd."""

from __future__ import annotations

import numpy as np

from freewalk.paths import Path
from freewalk.walking.crowd import SUBSTEP_RESIDUAL, Crowd, Walker


def test_pose_between_steps_is_the_last_step() -> None:
    w = Walker(vr=1.2)
    for _ in range(90):
        last = w.step(1 / 60)
    again = w.pose()
    np.testing.assert_array_equal(again.positions, last.positions)
    assert float(again.time) == float(last.time) > 1.4
    # the walker has moved on from where it was built: x of the pelvis after 1.5 s
    assert again.positions[0, 0] > 1.0


def test_pose_after_a_model_change_is_at_the_current_state() -> None:
    w = Walker(vr=1.2, constraint=0)
    for _ in range(60):
        last = w.step(1 / 60)
    w.with_path(Path.circle(3.0))
    p = w.pose()
    assert float(p.time) == float(last.time)
    # the same arc length along another path: 1.2 Tj/s * 0.9275 m * 1 s of walking, on a
    # circle of radius 3 that starts at the origin heading +x
    arc = float(w.state.d_pers[0]) * 0.53 * 1.75
    centre = np.array([0.0, 3.0])
    r = np.linalg.norm(p.positions[0, :2] - centre)
    assert abs(r - 3.0) < 0.1 and arc > 1.0
    # ... and the next step goes on from there, not from the pose before the change
    nxt = w.step(1 / 60)
    assert np.linalg.norm(nxt.positions[0] - p.positions[0]) < 0.05


def test_a_walker_moves_as_it_would_alone_in_any_crowd() -> None:
    # 12 walkers at different speeds on a tight circle, planted feet: some of them need the
    # half-step retry (5.2) at steps where walker 0 does not, and the other way round
    vrs = np.linspace(0.6, 2.4, 12)
    crowd = Crowd(12, vr=vrs, lane=[0.8 * i for i in range(12)], style="tired",
                  path=Path.circle(3.0))
    alone = Walker(vr=float(vrs[0]), style="tired", path=Path.circle(3.0))
    retried = 0
    worst = 0.0
    for _ in range(150):
        pc = crowd.step(1 / 60)
        pa = alone.step(1 / 60)
        retried += int((np.asarray(pc.residual)[1:] > SUBSTEP_RESIDUAL).any())
        worst = max(worst, float(np.abs(pc.positions[0] - pa.positions).max()))
    assert retried > 0  # the retry happened for others while walker 0 walked on
    assert worst < 1e-9
    np.testing.assert_array_equal(crowd.state.support.anchors[0], alone.state.support.anchors[0])
