"""Walking through time (5.1 A-D): the clock, the cycle states, paths, and the equivalence of
stepping a Walker and computing a clip over frames."""

import numpy as np
import pytest

from freewalk.clock import cumulative, cycle_state
from freewalk.errors import FreewalkError, ScheduleError
from freewalk.motion import walk_clip
from freewalk.motor import free_gait
from freewalk.path import Path
from freewalk.schedule import parse_schedule
from freewalk.walker import Crowd, Walker


def test_free_walking_unit_acceleration_matches_paper() -> None:
    # 5.1 B: VR(t) = t gives t% = 0.495 VR^(3/2) (integral of sqrt(t)/1.346)
    dt = 1e-3
    t = np.arange(0, 2.5 + dt / 2, dt)
    g = free_gait(t)
    t_pct = cumulative(g.fc, dt)
    np.testing.assert_allclose(t_pct[100:], 0.495 * t[100:] ** 1.5, rtol=2e-3)


def test_cycle_state_from_phase_and_stance() -> None:
    st = cycle_state(np.array([0.1, 0.55, 0.7, 0.95]), np.full(4, 0.62))
    np.testing.assert_allclose(st.phase[:, 1], [0.6, 0.05, 0.2, 0.45])
    assert st.support.tolist() == [[True, True], [True, True], [False, True], [False, True]]
    assert st.double_support.tolist() == [True, True, False, False]
    assert st.single_support.tolist() == [False, False, True, True]


def test_stepping_equals_clip_over_frames() -> None:
    sched = parse_schedule("0:0.4,2:2.2,3:1.0")
    fps = 60.0
    clip = walk_clip(3.0, fps, vr=sched, path=Path.circle(4.0), constraint=0)
    w = Walker(vr=float(sched(0.0)), path=Path.circle(4.0), response=0.0, constraint=0)
    first = w.pose()
    np.testing.assert_allclose(first.positions, clip.positions[0], atol=1e-9)
    for k in range(1, clip.frames):
        w.set_vr(float(sched(k / fps)))
        p = w.step(1 / fps)
        np.testing.assert_allclose(p.positions, clip.positions[k], atol=1e-9)
        assert p.support.tolist() == clip.pose.support[k].tolist()


def test_crowd_is_the_same_code_as_walkers() -> None:
    vr = np.array([0.3, 1.0, 2.4])
    crowd = Crowd(3, height=[1.5, 1.75, 1.9], vr=vr, response=0.0, constraint=0)
    solo = [Walker(height=h, vr=v, response=0.0, constraint=0)
            for h, v in zip([1.5, 1.75, 1.9], vr, strict=True)]
    for _ in range(20):
        pc = crowd.step(0.02)
        for i, w in enumerate(solo):
            np.testing.assert_allclose(pc.positions[i], w.step(0.02).positions, atol=1e-12)
    assert pc.positions.shape == (3, 21, 3)


def test_mean_speed_on_line_and_circle() -> None:
    for path in (Path.line(), Path.circle(3.0)):
        m = walk_clip(20.0, 60, vr=parse_schedule(1.3), path=path)
        tj = 0.53 * 1.75
        if path.closed:
            angle = np.unwrap(np.arctan2(m.root[:, 1] - 3.0, m.root[:, 0]))
            dist = 3.0 * abs(angle[-1] - angle[0])
        else:
            dist = m.root[-1, 0] - m.root[0, 0]
        speed = dist / (m.times[-1] - m.times[0])
        assert speed == pytest.approx(1.3 * tj, rel=0.01 if not path.closed else 0.02)


def test_changing_vr_mid_stride_makes_no_jump() -> None:
    w = Walker(vr=1.0)  # default response: settings are followed smoothly
    prev = w.step(1 / 60)
    steady = []
    for _ in range(30):
        p = w.step(1 / 60)
        steady.append(np.abs(p.positions - prev.positions).max())
        prev = p
    w.set_vr(2.5)  # an abrupt slider move mid-stride
    jumps = []
    for _ in range(60):
        p = w.step(1 / 60)
        jumps.append(np.abs(p.positions - prev.positions).max())
        prev = p
    # frame-to-frame motion right after the change stays that of walking, no snap
    assert jumps[0] < 1.5 * max(steady)
    for _ in range(60):
        w.step(1 / 60)
    assert w.state.gait.vr == pytest.approx(2.5, rel=0.01)  # the setting is reached


def test_freeze_holds_the_pose_and_resume_continues() -> None:
    w = Walker(vr=1.2, response=0.0, constraint=0)
    for _ in range(10):
        w.step(1 / 60)
    w.set_fc(0.0)
    held = w.step(1 / 60)
    for _ in range(5):
        p = w.step(1 / 60)
        np.testing.assert_allclose(p.positions, held.positions, atol=1e-12)
    w.set_fc(float(free_gait(1.2).fc))
    moved = w.step(1 / 60)
    assert 0 < np.abs(moved.positions - held.positions).max() < 0.05


def test_public_and_private_paths() -> None:
    pub = Walker(path=Path.line(), public_path=True).pose()
    priv = Walker(path=Path.line(), public_path=False).pose()
    # public: the virtual floor is on the path (z = 0): at t% = 0 the left heel, the support
    # that starts, touches it (TcP, 4.3), and Oc is about Tc above it
    assert pub.sites[0, 2] == pytest.approx(0.0, abs=1e-4)
    assert pub.positions[0, 2] == pytest.approx(0.58 * 1.75, abs=0.05)
    # private: the path carries the average body position
    assert priv.positions[0, 2] == pytest.approx(0.0, abs=0.03)


def test_support_states_alternate() -> None:
    from freewalk.trajectories import load_table

    temporal = load_table("calibrated").temporal
    gait = free_gait(1.4, temporal)
    m = walk_clip(5 * float(gait.dc), 600, vr=parse_schedule(1.4))  # five whole cycles
    sup = m.pose.support
    assert sup.any(axis=1).all()  # walking: always a foot in support
    np.testing.assert_allclose(sup.mean(axis=0), gait.stance_fraction, atol=0.005)
    both = m.pose.double_support.mean()
    assert both == pytest.approx(2 * float(gait.stance_fraction) - 1, abs=0.005)


@pytest.mark.parametrize("text", ["0:1,0:2", "1:1,0.5:2", "0:nan", "a:b", "1:2:3", ""])
def test_bad_schedules(text: str) -> None:
    with pytest.raises(ScheduleError):
        parse_schedule(text, "--vr")


def test_bad_walker_inputs() -> None:
    with pytest.raises(FreewalkError, match="VR"):
        Walker(vr=4.0)
    with pytest.raises(FreewalkError, match="height"):
        Walker(height=0.2)
    w = Walker()
    with pytest.raises(FreewalkError, match="LcR"):
        w.set_lcr(np.nan)
    with pytest.raises(FreewalkError, match="dt"):
        w.step(-1)
