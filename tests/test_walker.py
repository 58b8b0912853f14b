"""Walking through time (5.1 A-D): the clock, the cycle states, paths, and the equivalence of
stepping a Walker and computing a clip over frames."""

from collections.abc import Callable

import numpy as np
import pytest

from freewalk.errors import FreewalkError, ScheduleError
from freewalk.model.motor import free_gait
from freewalk.model.trajectories import load_table
from freewalk.paths import Path
from freewalk.walking.clip import walk_clip
from freewalk.walking.clock import cumulative, cycle_state
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.schedule import parse_schedule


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
    # that starts, touches it (TcP, 4.3; the correction holds a landed point at most 1 mm
    # over the floor, never under it: the contact tests' bound), and Oc is about Tc above it
    assert 0.0 <= pub.sites[0, 2] <= 1e-3
    assert pub.positions[0, 2] == pytest.approx(0.58 * 1.75, abs=0.05)
    # private: the path carries the average body position
    assert priv.positions[0, 2] == pytest.approx(0.0, abs=0.03)


def test_support_states_alternate() -> None:
    from freewalk.model.trajectories import load_table

    temporal = load_table("calibrated").laws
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


# -- issue 9: setters that left the walker unable to step ------------------------------------


def test_set_lcr_fc_with_scalars_then_step_at_once() -> None:
    # item 1: response 0 took the 0-d target as the gait; the step raised a bare ValueError
    w = Walker(response=0, constraint=0)
    w.set_lcr_fc(1.0, 1.0)
    pose = w.step(1 / 60)
    assert w.state.target.lcr.shape == (1,) and w.state.gait.vr.shape == (1,)
    assert np.isfinite(pose.positions).all()
    assert float(w.state.gait.vr[0]) == pytest.approx(1.0)


def test_every_setter_gives_per_walker_targets() -> None:
    c = Crowd(3, constraint=0)
    setters: tuple[Callable[[], None], ...] = (
        lambda: c.set_vr(1.2), lambda: c.set_speed([1.0, 1.1, 1.2]),
        lambda: c.set_lcr(1.1), lambda: c.set_fc([0.8, 0.9, 1.0]),
        lambda: c.set_dc(1.25), lambda: c.set_lcr_fc(1.0, [0.9, 1.0, 1.1]))
    for call in setters:
        call()
        for name in ("vr", "lcr", "fc", "stance_fraction"):
            assert np.shape(getattr(c.state.target, name)) == (3,)
    c.set_style("proud")
    c.set_personification("hip_flexion", alpha=[1.1, 1.2])
    assert c.state.person_target.values["alpha"]["hip_flexion"].shape == (3, 2)
    assert c.step(1 / 60).positions.shape == (3, 21, 3)


LCR_TOP = load_table("calibrated").laws.lcr_max
"""The default table's longest free cycle (2.33 for the paper's law, 2.10 calibrated)."""


def _lcr_fc_transition(dt: float) -> list[float]:
    w = Walker(constraint=0, response=0.1)
    w.set_lcr_fc(LCR_TOP, 0.1)
    for _ in range(int(round(0.5 / dt))):
        w.step(dt)
    w.set_lcr_fc(0.1, 5.0)
    vr = [float(w.state.gait.vr[0])]
    for _ in range(int(round(1.5 / dt))):
        w.step(dt)
        vr.append(float(w.state.gait.vr[0]))
    assert float(w.state.gait.lcr[0]) == pytest.approx(0.1, abs=1e-4)
    assert float(w.state.gait.fc[0]) == pytest.approx(5.0, abs=1e-3)
    return vr


def test_lcr_and_fc_changed_together_never_overshoot_vr_3() -> None:
    # item 4: from the longest LcR, fc 0.1 to LcR 0.1, fc 5 (VR 0.21-0.23 -> 0.5) the product
    # of two separate first-order moves reached VR = 3.019 and every step raised ParameterError
    vr = _lcr_fc_transition(1 / 60)
    # VR moves between its two ends, never towards the limit 3
    assert min(vr) >= 0.1 * LCR_TOP - 1e-3 and max(vr) <= 0.5 + 1e-3
    assert all(b >= a - 1e-9 for a, b in zip(vr, vr[1:], strict=False))
    # continuous: a step four times shorter moves VR about four times less
    fine = _lcr_fc_transition(1 / 240)
    jump = max(abs(b - a) for a, b in zip(vr, vr[1:], strict=False))
    fine_jump = max(abs(b - a) for a, b in zip(fine, fine[1:], strict=False))
    assert fine_jump < 0.4 * jump


def test_single_parameter_changes_never_strand_the_walker() -> None:
    # item 4, the designer's single-parameter route: fc 0.1 -> lcr 2.33 -> lcr 0.1 -> fc 5
    w = Walker(constraint=0, response=0.1)
    for setter, value in (("set_fc", 0.1), ("set_lcr", LCR_TOP), ("set_lcr", 0.1),
                          ("set_fc", 5.0)):
        getattr(w, setter)(value)
        for _ in range(15):
            w.step(1 / 60)
    for _ in range(90):
        w.step(1 / 60)
    assert float(w.state.gait.vr[0]) == pytest.approx(0.5, abs=1e-3)


def test_a_setter_asking_for_vr_over_3_is_refused_at_the_call() -> None:
    w = Walker(constraint=0)
    w.set_fc(2.0)
    before = w.state.target
    with pytest.raises(FreewalkError, match="LcR=2.*VR = LcR \\* fc <= 3"):
        w.set_lcr(2.0)
    assert w.state.target is before
    w.step(1 / 60)


def test_speed_over_the_vr_limit_names_the_limit_in_m_s() -> None:
    w = Walker(height=1.75, constraint=0)
    with pytest.raises(FreewalkError, match=r"speed=3 .*\[0, 2.78\] m/s"):
        w.set_speed(3.0)


def test_switching_back_to_vr_from_a_non_free_gait_is_continuous() -> None:
    w = Walker(constraint=0, response=0.1)
    w.set_lcr_fc(0.5, 2.0)
    for _ in range(60):
        w.step(1 / 60)
    w.set_vr(1.0)
    lcr = [float(w.state.gait.lcr[0])]
    for _ in range(120):
        w.step(1 / 60)
        lcr.append(float(w.state.gait.lcr[0]))
    # the first-order response moves LcR by the factor a of the way left at each step (it
    # jumped to the free gait's LcR at once before: 1.346 by the paper's law, 1.311 by the
    # calibrated table's)
    free = float(load_table("calibrated").laws.lcr(1.0))
    a = 1.0 - np.exp(-(1 / 60) / 0.1)
    steps = [abs(y - x) for x, y in zip(lcr, lcr[1:], strict=False)]
    assert max(steps) <= a * (free - 0.5) * 1.01
    assert lcr[-1] == pytest.approx(free, abs=1e-3)


@pytest.mark.parametrize("value", [True, None, 10**400, [1.0]])
def test_schedule_of_a_wrong_type(value: object) -> None:
    with pytest.raises(ScheduleError, match="--vr"):
        parse_schedule(value, "--vr")  # type: ignore[arg-type]
