"""Issue 10: a correction that is continuous in time (the planned correction of
freewalk.walking.correct), measured against the coach (the same walk with constraint 0), for clips
and for stepped walkers, on a few representative cases (bench/bench_contact.py runs the grid).

Each test compares the corrected walk with its coach: the measures are ratios to, or
differences from, what the uncorrected model does on the same frames. The figures quoted
"before" are those of the planned correction before its smoothing round (docs/correction.md);
each bound below fails on it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pytest

from freewalk.checks import BoolArray, FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.model.personify import load_style
from freewalk.paths import Path
from freewalk.walking.clip import Motion, record, walk_clip
from freewalk.walking.crowd import Walker
from freewalk.walking.metrics import (
    ContactMeasures,
    SmoothnessMeasures,
    _leg_angles,
    contact_measures,
    smoothness_measures,
)
from freewalk.walking.schedule import parse_schedule

CASES = [(None, 0.6), (None, 1.4), ("tired", 1.4), (None, 2.5)]


def _clips(style: str | None, vr: float, seconds: float = 5.0) -> tuple[Motion, Motion]:
    kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": style}
    return (walk_clip(seconds, 60, constraint=3, **kw),
            walk_clip(seconds, 60, constraint=0, **kw))


def _stepped(style: str | None, vr: float, seconds: float = 4.0) -> tuple[Motion, Motion]:
    sty = None if style is None else replace(load_style(style), motor={})
    return (record(Walker(vr=vr, style=sty, constraint=3), seconds),
            record(Walker(vr=vr, style=sty, constraint=0), seconds))


_CACHE: dict[tuple[str | None, float], tuple[Motion, Motion]] = {}


def _case(style: str | None, vr: float) -> tuple[Motion, Motion]:
    if (style, vr) not in _CACHE:
        _CACHE[(style, vr)] = _clips(style, vr)
    return _CACHE[(style, vr)]


@pytest.fixture(params=CASES, ids=lambda c: f"{c[0] or 'default'}-{c[1]}")
def clip(request: pytest.FixtureRequest) -> tuple[Motion, Motion]:
    return _case(*request.param)


def test_a_landing_foot_moves_no_more_than_its_coach(clip: tuple[Motion, Motion]) -> None:
    # issue 10's landing target (0 mm): in the frame a foot lands, it moves no further than
    # the coach's own foot (before: up to 0.28 mm more for tired at VR 1.4; the per-frame
    # correction before it snapped a foot held clear of the floor onto its anchor: 2-36 mm)
    m, coach = clip
    s = smoothness_measures(m, coach)
    assert m.pose.contact[1:].sum() > 100
    assert s.landing_excess_mm <= 0.05, s


def test_no_pop(clip: tuple[Motion, Motion]) -> None:
    # issue 10's pop target: the largest second difference of any joint at most 1.5 x the
    # coach's (now 1.0-1.25 x on these cases; before 1.0-1.6 x, the knee of a leg landing
    # or taking off)
    m, coach = clip
    assert smoothness_measures(m, coach).pop_ratio <= 1.5


def test_the_planted_walk_shakes_less_than_before(clip: tuple[Motion, Motion]) -> None:
    # issue 10's jitter target (1.25 x the coach's) is not met (see the xfail below): the
    # corrected walk has 1.34-1.63 x the coach's jitter on these cases (session 13), where it
    # had 1.67-1.80 x after session 8, 1.80-1.94 x after session 7, 2.4-2.7 x before the
    # smoothing round and the per-frame correction 10-22 x
    m, coach = clip
    assert smoothness_measures(m, coach).jitter_ratio < 1.7


@pytest.mark.xfail(strict=True, reason="issue 10: the corrected walk has 1.27 x the coach's "
                   "jitter (target 1.25); see docs/correction.md")
def test_the_planted_walk_shakes_no_more_than_its_coach() -> None:
    m, coach = _case(None, 1.4)
    assert smoothness_measures(m, coach).jitter_ratio <= 1.25


@pytest.mark.parametrize("style, vr, bound", [(None, 0.6, 3.0), (None, 1.4, 4.5),
                                              ("tired", 1.4, 3.5)])
def test_the_correction_changes_the_legs_little_between_frames(style: str | None, vr: float,
                                                               bound: float) -> None:
    # issue 10's target: the correction (corrected - coach) of no leg angle changes by more
    # than 3 deg between frames after the first 0.5 s. Met for the slow walk (2.6 deg; 2.9
    # before); 4.2 and 3.1 deg for the default gait and tired at VR 1.4 (5.9 and 4.7 before)
    m, _ = _case(style, vr)
    assert contact_measures(m).correction_jump_deg <= bound


@pytest.mark.parametrize("vr", [1.4, 2.5])
def test_the_knee_does_not_snap_when_a_foot_lands_or_leaves(vr: float) -> None:
    # the knee's angular rate, which spiked to 1.5-1.7 x its coach's largest when a foot
    # landed and took off (500 deg/s against 295 at VR 1.4), stays within 1.3 x of it
    m, coach = _case(None, vr)
    knee = np.degrees(_leg_angles(m)[60:, :, 3])
    knee0 = np.degrees(coach.pose.coach[60:, :, 3])
    assert np.abs(np.diff(knee, axis=0)).max() <= 1.3 * np.abs(np.diff(knee0, axis=0)).max()


def test_issue_4_targets_hold_with_the_planned_correction(clip: tuple[Motion, Motion]) -> None:
    m, _ = clip
    r = contact_measures(m)
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0, r
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= 5.0, r


@pytest.mark.parametrize("style", [None, "sneaking"])
def test_a_stepped_walker_is_corrected_as_smoothly_as_a_clip(style: str | None) -> None:
    # the same code for clips and stepped walkers: a walker stepped frame by frame (the
    # designer, crowds) has the clip's smoothness (its plan is carried from step to step)
    m, coach = _stepped(style, 1.4)
    c, c_coach = _clips(style, 1.4, 4.0)
    s, sc = smoothness_measures(m, coach), smoothness_measures(c, c_coach)
    assert s.jitter_ratio == pytest.approx(sc.jitter_ratio, rel=0.05)
    assert s.pop_ratio == pytest.approx(sc.pop_ratio, rel=0.05)
    assert s.landing_excess_mm <= 0.05
    r = contact_measures(m)
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0 and r.penetration_mm <= 1.0


@pytest.mark.parametrize("path", [Path.line(), Path.circle(2.0)], ids=["line", "circle:2"])
def test_a_flat_foot_lets_its_heel_rise_without_a_pop_at_the_fastest_speed(path: Path) -> None:
    # issue 10's pop target under constraint 4 (the foot held flat on its base) at VR 2.5:
    # the dead zone's heel-rising edge was crossed within two frames there while the stance
    # leg was at its reach, and its nearly straight knee popped (1.63 x the coach's on a
    # line, 1.74 on circle:2; now 1.28 and 1.36)
    kw: dict[str, Any] = {"vr": parse_schedule(2.5), "path": path}
    m = walk_clip(5.0, 60, constraint=4, **kw)
    coach = walk_clip(5.0, 60, constraint=0, **kw)
    assert smoothness_measures(m, coach).pop_ratio <= 1.5


@pytest.mark.parametrize("vr", [1.4, 2.5])
def test_the_pelvis_offset_is_smooth(vr: float) -> None:
    # the pelvis offset is planned (from the reach each leg needs and the feet's vertical
    # moves, and it rises through a filter), not solved per frame: the hips' jitter stays
    # within 1.6 x the coach's at VR 1.4 (3.5 x before) and 3.5 x at VR 2.5 (5.6 x before)
    m, coach = _case(None, vr)
    hips = m.pose.positions[60:, 0]
    hips0 = coach.pose.positions[60:, 0]

    def jerk(p: FloatArray) -> float:
        return float(np.linalg.norm(np.diff(p, n=3, axis=0), axis=-1).mean()) * 60.0 ** 3

    assert jerk(hips) < (1.6 if vr < 2.0 else 3.5) * jerk(hips0)


# --- Constraint 5: the 10 % ramp with 3 cm bumps (freewalk.model.floor.ramp_and_bumps) ----------

_RAMP: dict[float, tuple[Motion, Motion]] = {}


def _ramp(vr: float) -> tuple[Motion, Motion]:
    """A 6 s walk up the bumpy ramp (it starts 2 m ahead: the feet reach 3.8-8 m)
    under constraint 5, and its coach (the same walk, constraint 0)."""
    if vr not in _RAMP:
        kw: dict[str, Any] = {"vr": parse_schedule(vr), "floor": ramp_and_bumps()}
        _RAMP[vr] = (walk_clip(6.0, 60, constraint=5, **kw),
                     walk_clip(6.0, 60, constraint=0, **kw))
    return _RAMP[vr]


@pytest.mark.parametrize("vr", [0.6, 1.4])
def test_constraint_5_keeps_issue_4s_targets_on_the_bumpy_ramp(vr: float) -> None:
    # the planned correction on a height field: the rigid foot is turned about its pivot
    # until no point is under the ground (before that, its points were held above it one
    # by one and the legs could not follow: a foot rolling over a crest had its base 1.5-1.9
    # mm under it); its coach's feet sink 30-60 mm into the ramp and its bumps
    m, coach = _ramp(vr)
    floor = ramp_and_bumps()
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
    assert sites[..., 0].max() > 3.5  # up the ramp, over its bumps
    r = contact_measures(m, floor)
    assert r.contact_frames > 200
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0, r
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= 5.0, r
    assert contact_measures(coach, floor).penetration_mm > 25.0


@pytest.mark.parametrize("vr", [0.6, 1.4])
def test_constraint_5_walks_up_the_bumpy_ramp_smoothly(vr: float) -> None:
    # the per-frame correction constraint 5 used before shook: jitter 17-27 x its coach's,
    # pops 9-12 x, landing feet moving 91-119 mm further than their coach's (VR 0.6 and
    # 1.4). The planned one: jitter 2.6-2.7 x, pops 1.3-1.6 x, landings as the coach's
    m, coach = _ramp(vr)
    s = smoothness_measures(m, coach)
    assert s.jitter_ratio < 3.0, s
    assert s.pop_ratio < 1.8, s
    assert s.landing_excess_mm <= 0.5, s


def test_a_stepped_walker_walks_up_the_bumpy_ramp_as_a_clip_does() -> None:
    # the designer's and crowds' code path (frame by frame, the plan carried from step to
    # step) on a height field: issue 4's targets and the clip's smoothness
    floor = ramp_and_bumps()
    m = record(Walker(vr=1.4, floor=floor, constraint=5), 4.0)
    coach = record(Walker(vr=1.4, floor=floor, constraint=0), 4.0)
    assert m.pose.sites.reshape(m.frames, 2, 4, 3)[..., 0].max() > 3.5  # up the ramp
    r = contact_measures(m, floor)
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0, r
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= 5.0, r
    s = smoothness_measures(m, coach)
    assert s.jitter_ratio < 3.0 and s.pop_ratio < 1.8 and s.landing_excess_mm <= 0.5, s


@pytest.mark.xfail(strict=True, reason="issue 4 on the bumpy ramp at VR 2.5: RMSE to the coach "
                   "5.8 deg (its coach's stance foot slides 14-18 cm over its anchor); see "
                   "docs/correction.md")
def test_constraint_5_keeps_its_coach_at_the_fastest_speed() -> None:
    m, _ = _ramp(2.5)
    assert contact_measures(m, ramp_and_bumps()).coach_rmse_deg <= 5.0


# --- The rounded maximum of the pelvis's plan (session 8) -----------------------------------


def test_the_rounded_maximum_is_exact_beyond_its_width_and_smooth_within() -> None:
    # freewalk.walking.smooth.ramp_max: max(a, b) where they differ by the width or more (the
    # square-root smooth maximum it replaced in the pelvis's plan lifted two equal needs by
    # half its width, 4 mm, at every landing), rounded between with a continuous slope and
    # curvature, by 5/32 of the width where a = b
    from freewalk.walking.smooth import ramp_max, smooth_max, smooth_ramp

    w = 0.016
    b = np.full(4001, -0.003)
    a = b + np.linspace(-2.0 * w, 2.0 * w, 4001)
    m = ramp_max(a, b, w)
    out = np.abs(a - b) >= w
    assert np.array_equal(m[out], np.maximum(a, b)[out])
    assert np.all(m >= np.maximum(a, b) - 1e-15)
    assert ramp_max(b[:1], b[:1], w)[0] == pytest.approx(b[0] + 5.0 / 32.0 * w, rel=1e-12)
    assert smooth_max(b[:1], b[:1], w)[0] == pytest.approx(b[0] + 0.5 * w, rel=1e-12)
    assert np.allclose(ramp_max(a, b, w), ramp_max(b, a, w), atol=1e-15)  # symmetric
    h = a[1] - a[0]
    slope = np.diff(m) / h
    curv = np.diff(m, n=2) / h ** 2
    assert slope.min() >= -1e-9 and slope.max() <= 1.0 + 1e-9
    assert np.abs(np.diff(slope)).max() < 1e-2  # no kink
    assert np.abs(np.diff(curv)).max() * w < 0.2  # the curvature has no step either
    assert smooth_ramp(np.array(-w), w) == 0.0 and smooth_ramp(np.array(w), w) == w


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)])
def test_the_pelvis_planned_ahead_shakes_a_fast_walk_less(monkeypatch: pytest.MonkeyPatch,
                                                          style: str | None,
                                                          stepped: bool) -> None:
    # session 9: at VR 2.5 the stance leg runs out of reach every step and the pelvis, planned
    # from the legs' need at the frame, came down after it; read a cycle ahead
    # (plan.DZ_AHEAD, the cycle before's need), it comes down before. The same walk without
    # the look-ahead has 1.66 / 1.52 / 1.7 x the coach's jitter (default, tired, stepped
    # default), with it 1.50 / 1.43 / 1.5: at least 5 % less, in a clip and stepped alike
    from freewalk.walking import plan

    run = _stepped if stepped else _clips
    with_it = smoothness_measures(*run(style, 2.5)).jitter_ratio
    monkeypatch.setattr(plan, "DZ_AHEAD", 0.0)
    without = smoothness_measures(*run(style, 2.5)).jitter_ratio
    assert with_it < 0.95 * without, (with_it, without)


def _knee_jerk_where_the_toes_clear(m: Motion, coach: Motion) -> float:
    """The largest ratio, over the frames of the swing where the coach's toes' extremity rises
    past the swing clearance (where the toes' lift ends), of the corrected knee's third
    difference to its coach's, over the four third differences that end there or after."""
    from freewalk.model.skeleton import JOINT_INDEX
    from freewalk.walking.plan import SWING_LIFT

    sites = coach.pose.sites.reshape(coach.frames, 2, 4, 3)
    worst = 0.0
    for i, side in enumerate(("Left", "Right")):
        swing = ~np.asarray(m.pose.contact, dtype=bool)[:, i]
        ext = sites[:, i, 3, 2]
        clears = np.nonzero((ext[1:] >= SWING_LIFT) & (ext[:-1] < SWING_LIFT)
                            & swing[1:] & swing[:-1])[0] + 1
        jerks = [np.linalg.norm(np.diff(c.pose.positions[:, JOINT_INDEX[side + "Leg"]], n=3,
                                        axis=0), axis=-1) for c in (m, coach)]
        for f in clears[clears > 60]:
            w = slice(f - 4, f)  # (the differences ending at frames f - 1 .. f + 2)
            worst = max(worst, float(jerks[0][w].max() / jerks[1][w].max()))
    return worst


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_the_toes_let_go_of_their_lift_smoothly(monkeypatch: pytest.MonkeyPatch,
                                                style: str | None, stepped: bool) -> None:
    # session 12: a swinging foot's toes turned up to clear the floor let go of the turn
    # through a filter (plan.TOES_UP_TIME) instead of within the frame where the coach's toes
    # rise past the clearance (7 mm a frame). Let go at once (TOES_UP_TIME = 0), the knee's
    # third difference there is up to 13.8 x its coach's at VR 2.5 (with the filter 3.2 x),
    # and the walk's jitter 1.49 / 1.42 / 1.47 x the coach's (default, tired, stepped
    # default) against 1.40 / 1.32 / 1.38: at least 4 % less, in a clip and stepped alike
    from freewalk.walking import plan

    run = _stepped if stepped else _clips
    m, coach = run(style, 2.5)
    with_it = smoothness_measures(m, coach).jitter_ratio
    if not stepped and style is None:
        assert _knee_jerk_where_the_toes_clear(m, coach) <= 4.0
    monkeypatch.setattr(plan, "TOES_UP_TIME", 0.0)
    m0, coach0 = run(style, 2.5)
    without = smoothness_measures(m0, coach0).jitter_ratio
    if not stepped and style is None:
        assert _knee_jerk_where_the_toes_clear(m0, coach0) > 5.0  # (the measure sees it)
    assert with_it < 0.96 * without, (with_it, without)


def _knee_jerk_coming_in_to_land(m: Motion, coach: Motion) -> float:
    """The corrected knee's third differences over the late swing (the seven that end by
    each heel strike after the first second), summed, over its coach's: the mean over the
    strikes of both legs."""
    from freewalk.model.skeleton import JOINT_INDEX

    contact = np.asarray(m.pose.contact, dtype=bool)
    ratios = []
    for i, side in enumerate(("Left", "Right")):
        jerks = [np.linalg.norm(np.diff(c.pose.positions[:, JOINT_INDEX[side + "Leg"]], n=3,
                                        axis=0), axis=-1) for c in (m, coach)]
        strikes = np.nonzero(contact[1:, i] & ~contact[:-1, i])[0] + 1
        for s in strikes[strikes > 60]:
            w = slice(s - 9, s - 2)  # (the differences over frames s - 9 .. s)
            ratios.append(float(jerks[0][w].sum() / jerks[1][w].sum()))
    return float(np.mean(ratios))


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_a_landing_heel_slows_down_to_its_clearance_ahead(monkeypatch: pytest.MonkeyPatch,
                                                          style: str | None,
                                                          stepped: bool) -> None:
    # session 12: a swinging foot's lift to its clearance is read a swing ahead
    # (plan.LIFT_AHEAD, the swing before's need by t%), so the heel coming in to land slows
    # down to its 6 mm over more frames than the two in which the clearance stopped it (its
    # coach's heel comes down at 0.4-0.8 m/s). Without it (LIFT_AHEAD = 0) the knee's third
    # differences over the last frames of the swing are 20.3 / 29.8 / 21.1 x its coach's at
    # VR 1.4 (default, tired, stepped default), with it 15.5 / 17.0 / 15.9 (with the table's
    # 40 bins a cycle, supports.LIFT_BINS; 13.2 / 16.0 / 13.4 with 100); the walk's jitter
    # 1.539 / 1.480 / 1.515 x the coach's against 1.522 / 1.435 / 1.495
    _, _, with_it, without = _with_and_without(monkeypatch, style, stepped, 1.4,
                                               {"LIFT_AHEAD": 0.0}, _knee_jerk_coming_in_to_land)
    assert with_it[1] < 0.8 * without[1], (with_it, without)
    assert with_it[0] < 0.99 * without[0], (with_it, without)


Pair = tuple[float, float]


def _with_and_without(monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool,
                      vr: float, off: dict[str, Any],
                      measure: Callable[[Motion, Motion], float]
                      ) -> tuple[Motion, Motion, Pair, Pair]:
    """The corrected walk (a clip, or a walker stepped: ``stepped``) with a feature of the plan
    and with it switched off (its constants ``off`` patched in ``plan``): the two walks, and
    for each its jitter over its coach's and ``measure`` of it and its coach."""
    from freewalk.walking import plan

    run = _stepped if stepped else _clips
    m, coach = run(style, vr)
    with_it = smoothness_measures(m, coach).jitter_ratio, measure(m, coach)
    for name, value in off.items():
        monkeypatch.setattr(plan, name, value)
    m0, coach0 = run(style, vr)
    return m, m0, with_it, (smoothness_measures(m0, coach0).jitter_ratio, measure(m0, coach0))


def _jerk_around(m: Motion, coach: Motion, joint: str, landing: bool, lo: int, hi: int
                 ) -> float:
    """The corrected ``joint``'s (the knee's "Leg", the toes' "ToeBase") third differences
    ``lo`` to ``hi`` (exclusive) about each of a foot's strikes (``landing``: its first frame
    in contact) or take-offs (its first frame in the swing) after the first second, summed,
    over its coach's: the mean over the events of both legs (difference k spans frames k to
    k + 3; an event whose window runs past the clip is left out)."""
    from freewalk.model.skeleton import JOINT_INDEX

    contact = np.asarray(m.pose.contact, dtype=bool)
    ratios = []
    for i, side in enumerate(("Left", "Right")):
        jerks = [np.linalg.norm(np.diff(c.pose.positions[:, JOINT_INDEX[side + joint]], n=3,
                                        axis=0), axis=-1) for c in (m, coach)]
        now, before = (contact[1:, i], contact[:-1, i]) if landing else (
            ~contact[1:, i], ~contact[:-1, i])
        events = np.nonzero(now & ~before)[0] + 1
        for e in events[(events > 60) & (events + hi <= jerks[0].shape[0])]:
            w = slice(e + lo, e + hi)
            ratios.append(float(jerks[0][w].sum() / jerks[1][w].sum()))
    return float(np.mean(ratios))


def _jerk_at_take_off(m: Motion, coach: Motion, joint: str = "Leg") -> float:
    """:func:`_jerk_around` each take-off: the four differences over the three frames either
    side of the foot's first frame in the swing."""
    return _jerk_around(m, coach, joint, False, -3, 1)


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_a_foot_taking_off_is_lifted_by_no_more_than_the_floor_band_needs_at_once(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 12: a foot leaving the floor is lifted by plan.LIFT_START (0.6) of its 6 mm
    # clearance in its first frame of swing (enough to leave the metric's 5 mm band, so
    # that it does not count as sliding) and by the rest over plan.LIFT_SPAN (0.2) of its
    # release; before, by all of it within the first frame (LIFT_SPAN 0.06, less than a
    # frame's progress). Before, the toes' third differences at the take-off at VR 0.6 were
    # 45.6 / 60.3 / 45.8 x their coach's (default, tired, stepped default), now 32.7 / 42.9 /
    # 32.9; the walk's jitter 1.812 / 1.835 / 1.843 x the coach's, now 1.728 / 1.732 / 1.753;
    # the largest slide the same (0.28 / 0.06 / 0.28 mm). (The knee's there: 19.0 / 26.5 /
    # 18.6 -> 9.9 / 14.9 / 9.6 with the toes' lift filter as it was before TOES_UP_AT_REST;
    # resting, 6.2 / 10.0 / 6.0 -> 8.3 / 12.6 / 8.1: the knee pays a little of the toes' gain)
    from freewalk.walking import plan

    run = _stepped if stepped else _clips
    m, coach = run(style, 0.6)
    with_it = (smoothness_measures(m, coach).jitter_ratio,
               _jerk_at_take_off(m, coach, "ToeBase"), contact_measures(m).sliding_max_mm)
    monkeypatch.setattr(plan, "LIFT_START", 0.0)
    monkeypatch.setattr(plan, "LIFT_SPAN", 0.06)
    m0, coach0 = run(style, 0.6)
    without = (smoothness_measures(m0, coach0).jitter_ratio,
               _jerk_at_take_off(m0, coach0, "ToeBase"), contact_measures(m0).sliding_max_mm)
    assert with_it[1] < 0.8 * without[1], (with_it, without)
    # (0.96 until session 19, whose slow walks' toes' lift at take-off, LEAVE_TOES_SLOW, takes
    # part of the same step: at VR 0.6 the walk's gain is 1.493 -> 1.438, 0.963, and the
    # toes' third differences there 18.1 -> 8.7 for the default gait; 0.97 until session 20,
    # whose slow walks' longer release smooths the same take-off: the walk's gain 1.423 ->
    # 1.400, 0.984, the default gait's toes' 9.6 -> 6.8 as before)
    assert with_it[0] < 0.99 * without[0], (with_it, without)
    assert with_it[2] <= without[2] + 0.05, (with_it, without)


def test_a_filter_rests_where_told_and_starts_again_from_rest() -> None:
    # smooth.lowpass's restart (session 12, for the toes' lift): at a frame told to rest the
    # filter's value is its input exactly, and the frame after starts from rest on its own
    # input, as a filter with no carried state does (the same in one chunk and frame by frame)
    from freewalk.walking.smooth import lowpass

    times = np.arange(12) / 60.0
    x = np.array([0.0, 0.0, 0.0, -5.0, -4.0, -1.0, 0.0, 0.0, -3.0, -3.5, 0.0, 0.0])
    rest = np.array([1, 1, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0], dtype=bool)
    at_rest = np.zeros(2)
    y, _ = lowpass(x, times, at_rest, np.asarray(-1.0 / 60.0), 0.04, below=0.002, restart=rest)
    assert np.array_equal(y[rest], x[rest])
    # (after each rest, as a filter with no carried state on the frames from there)
    for start, stop in ((3, 7), (8, 12)):
        fresh, _ = lowpass(x[start:stop], times[start:stop], np.full(2, np.nan),
                           np.asarray(times[start - 1]), 0.04, below=0.002)
        assert np.allclose(y[start:stop], fresh, rtol=0.0, atol=1e-15)
    # without it the filter meets the fall at frame 3 with the rate it had, 0, and carries the
    # fall's rate on: below its input by more than the rounding two frames later
    y0, _ = lowpass(x, times, at_rest, np.asarray(-1.0 / 60.0), 0.04, below=0.002)
    assert y0[5] < x[5] - 0.5 and y[5] > y0[5]
    # frame by frame, carrying the state, as in one chunk
    carry, last, steps = at_rest, np.asarray(-1.0 / 60.0), []
    for k in range(12):
        yk, carry = lowpass(x[k:k + 1], times[k:k + 1], carry, last, 0.04, below=0.002,
                            restart=rest[k:k + 1])
        last = np.asarray(times[k])
        steps.append(yk[0])
    assert np.allclose(steps, y, rtol=0.0, atol=1e-15)


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_the_toes_lift_starts_from_rest_at_take_off(monkeypatch: pytest.MonkeyPatch,
                                                    style: str | None, stepped: bool) -> None:
    # session 12: the toes' lift filter rests on the need through the stance and starts from
    # rest on it in the first frame of the swing (plan.TOES_UP_AT_REST). Run through the stance
    # on a need of 0 (TOES_UP_AT_REST False), it met the take-off's need as a fall followed at
    # once and carried that frame's rate on (the lift rose 1-2 mm more after the need had
    # gone): at VR 2.5 the knee's third differences at the take-off were 2.50 / 3.17 / 2.32 x
    # its coach's (default, tired, stepped default), now 1.60 / 2.97 / 1.44; the walk's jitter
    # 1.375 / 1.288 / 1.359 x the coach's, now 1.347 / 1.273 / 1.331. (Measured with session
    # 14's take-off: with session 15's toes turned up ahead of it, LEAVE_TOES, the lift
    # filter run through the stance measures 0.002-0.009 lower.)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "LEAVE_TOES", 0.0)
    monkeypatch.setattr(plan, "LEAVE_LIFT", 0.0015)
    _, _, with_it, without = _with_and_without(monkeypatch, style, stepped, 2.5,
                                               {"TOES_UP_AT_REST": False}, _jerk_at_take_off)
    assert with_it[1] < 0.95 * without[1], (with_it, without)
    assert with_it[0] < without[0] - 0.01, (with_it, without)



def _heel_drop_after_the_strike(m: Motion) -> float:
    """The largest drop (mm) of a landed heel from the frame its foot lands to the next, over
    the landings after the first second (both feet): a heel coming down from its swing's
    clearance comes down smoothly, it does not fall and rise again."""
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
    contact = np.asarray(m.pose.contact, dtype=bool)
    worst = 0.0
    for i in range(2):
        lands = np.nonzero(contact[1:, i] & ~contact[:-1, i])[0] + 1
        for k in lands[(lands > 60) & (lands < m.frames - 1)]:
            worst = max(worst, float(sites[k, i, 0, 2] - sites[k + 1, i, 0, 2]) * 1000.0)
    return worst


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_a_landed_heel_keeps_its_lift_as_the_pivot_hands_over(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 12: a landed foot coming down from its swing's clearance is held by its pivot,
    # whose lift is its shares' mean of its points' lifts; as the pivot hands over from the
    # heel to the ball (HEEL_HOLD) while the coach's heel is sunk under the floor and its toes
    # are still up, the mean let the heel's lift go (the heel 6.2 -> 5.5 mm in the frame after
    # the strike, then up again to 13 mm as the foot rolls). With half the heel's own lift kept
    # beyond the mean (plan.LAND_HEEL) the heel does not fall, and at VR 1.4 the walk's largest
    # second difference is 1.03 / 0.92 / 1.0 x the coach's (default, tired, stepped default)
    # against 1.15 / 0.97 / 1.1 without, its jitter 1.583 / 1.562 against 1.621 / 1.596
    from freewalk.walking import plan

    run = _stepped if stepped else _clips
    m, coach = run(style, 1.4)
    with_it = smoothness_measures(m, coach)
    monkeypatch.setattr(plan, "_HELD_CONSTS", np.array([0.0, plan.LAND_HEEL_ROUNDING]))
    m0, coach0 = run(style, 1.4)
    without = smoothness_measures(m0, coach0)
    if style is None:
        assert _heel_drop_after_the_strike(m) <= 0.25
        assert _heel_drop_after_the_strike(m0) > 0.4  # (the measure sees it)
    assert with_it.pop_ratio < 0.96 * without.pop_ratio, (with_it.pop_ratio, without.pop_ratio)
    assert with_it.jitter_ratio < 0.99 * without.jitter_ratio, (with_it.jitter_ratio,
                                                                without.jitter_ratio)


@pytest.mark.parametrize("vr", [1.0, 1.8])
def test_a_foot_landing_late_has_let_go_of_its_toes_lift(vr: float) -> None:
    # limp_left's feet land late in their support state, after the cycle's t% has wrapped to
    # 0: a toes' lift still held by its filter (plan.TOES_UP_TIME) fades out by the planned
    # landing over the part of the swing done (plan._swung_part), not over the t%, which
    # brought the held lift back after the wrap and dropped it in the frame the foot landed
    # (0.44 and 0.21 mm more than its coach's foot at VR 1.0 and 1.8; now 0)
    kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": "limp_left"}
    m = walk_clip(8.0, 60, constraint=3, **kw)
    coach = walk_clip(8.0, 60, constraint=0, **kw)
    assert smoothness_measures(m, coach).landing_excess_mm <= 0.02


def _knee_jerk_at_the_strike(m: Motion, coach: Motion) -> float:
    """:func:`_jerk_around` each strike, the knee: the two differences that span the frame a
    foot lands and the one after."""
    return _jerk_around(m, coach, "Leg", True, -2, 0)


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_a_landed_heel_keeps_its_lift_from_the_frame_after_the_strike(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 13: the share of a landed heel's own lift that the foot keeps (plan.LAND_HEEL)
    # set in over HEEL_HOLD (0.03 s), 0.57 of it in the frame after the strike at 60 fps,
    # where the heel's hold has begun to hand over and the coach's heel still sinks: the heel
    # fell back 0.1 mm there (6.24 -> 6.15 mm, then up to 8.35), the landing leg's shortening
    # stopped dead and the knee's third difference was 3,000 m/s^3 against its coach's 43.
    # Set in over plan.LAND_HEEL_TIME (0.015 s) it is whole by that frame: at VR 1.4 the
    # knee's third differences over the strike's two frames are 22.4 / 15.4 / 21.5 x its
    # coach's (default, tired, stepped default) against 26.1 / 17.3 / 25.8, the walk's jitter
    # 1.504 / 1.405 / 1.473 x the coach's against 1.522 / 1.435 / 1.495. (Measured without
    # the slap's lag, plan._slap, kept after it in the same session: both turn the landing
    # leg over the strike's frames, and with it the share's gain in jitter is 0.8 %, not 1 %)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "SLAP_TIME", 0.0)
    # (session 24: measured on the clearance's 1.2 mm maximum; widened by the pelvis follow's
    # push, CLEAR_PUSH_SOFTNESS, the default clip's jitter 1.298 against 1.310 without the
    # share, 0.990 of it, and the knee's 13.4 against 16.2)
    monkeypatch.setattr(plan, "CLEAR_PUSH_SOFTNESS", 0.0)
    # (the onset as the compiled ease takes it: plan._EASE_CONSTS, made at import)
    m, m0, with_it, without = _with_and_without(
        monkeypatch, style, stepped, 1.4, {"_EASE_CONSTS": plan._EASE_CONSTS_FLAT},
        _knee_jerk_at_the_strike)
    if style is None:
        assert _heel_drop_after_the_strike(m) <= 0.02
        assert _heel_drop_after_the_strike(m0) > 0.1  # (the measure sees it)
    assert with_it[1] < 0.92 * without[1], (with_it, without)
    assert with_it[0] < 0.99 * without[0], (with_it, without)


def _knee_jerk_in_the_loading_response(m: Motion, coach: Motion) -> float:
    """:func:`_jerk_around` each strike, the knee: the four differences over the foot's frames
    1 to 7 of its contact."""
    return _jerk_around(m, coach, "Leg", True, 1, 5)


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_the_stretch_roll_lets_go_smoothly_in_the_loading_response(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 13: after the strike the stretched leg's roll onto its toes (plan._stretch)
    # rises over 3-4 frames as the pivot leaves the heel and fell back by half within two
    # more; it now lets go through a filter (plan.STRETCH_HOLD_TIME, plan._stretch_held)
    # and still rises at once (tired's forefoot, which slaps 23 mm through its floor, is
    # stopped: no penetration). At VR 1.4 the knee's third differences over frames 1-7 of a
    # contact were 53 / 19 / 55 times its coach's (default, tired, stepped default), now
    # 19 / 12 / 18; the walk's jitter 1.522 / 1.435 / 1.495 times the coach's, now 1.448 /
    # 1.409 / 1.418. (Measured without the slap's lag, plan._slap, kept after it: with it
    # tired's knee over these frames is 15.9 times its coach's with the hold, 13.4 without)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "SLAP_TIME", 0.0)
    # (session 23: measured on the 0.03 s rise; the slower rise at the middle speeds,
    # DZ_RISE_TIME_MID, takes part of the hold's price first: tired's knee 12.7 against 15.6
    # without the hold, 0.815 of it)
    monkeypatch.setattr(plan, "DZ_RISE_TIME_MID", plan.DZ_RISE_TIME)
    m, _, with_it, without = _with_and_without(monkeypatch, style, stepped, 1.4,
                                               {"STRETCH_HOLD_TIME": 0.0},
                                               _knee_jerk_in_the_loading_response)
    # (with the strike's heel share of the same session, merged after: 54.6 / 17.5 / 55.6
    # -> 20.1 / 13.5 / 18.8, the jitter 1.504 / 1.405 / 1.473 -> 1.430 / 1.387 / 1.397)
    assert with_it[1] < 0.8 * without[1], (with_it, without)
    # (session 21: the landing glide takes part of the hold's price first: tired 1.290
    # against 1.300 without the hold; was 0.015 apart)
    assert with_it[0] < without[0] - 0.008, (with_it, without)
    r = contact_measures(m)
    assert r.penetration_mm <= 0.05 and r.sliding_max_mm <= 0.5, r


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_a_landed_foot_lags_its_coachs_slap_about_the_heel(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 13: in the frame after the strike the coach's foot slaps down about the heel
    # the plan holds (its pitch turns 4.6 deg in that frame after 1.3), and the landing
    # knee carried the kink. The foot's pitch now lags its coach's by a filter's answer to
    # a share of the coach's pitch acceleration (plan._slap: SLAP_TIME, SLAP_SHARE; carried
    # in SupportState.slap), so the pitch's rate turns over the filter's time. At VR 1.4 the
    # knee's third differences over the strike's two frames were 22.4 / 14.4 / 21.4 times
    # its coach's (default, tired, stepped default), now 19.2 / 11.7 / 17.0; the walk's
    # jitter 1.430 / 1.387 / 1.397 times the coach's, now 1.392 / 1.351 / 1.361; tired's
    # forefoot (its coach's slaps 23 mm through the floor) is still stopped
    m, _, with_it, without = _with_and_without(monkeypatch, style, stepped, 1.4,
                                               {"SLAP_TIME": 0.0}, _knee_jerk_at_the_strike)
    assert with_it[1] < 0.9 * without[1], (with_it, without)
    assert with_it[0] < without[0] - 0.02, (with_it, without)
    r = contact_measures(m)
    assert r.penetration_mm <= 0.05 and r.sliding_max_mm <= 0.5, r


def test_a_landing_foot_keeps_of_its_coach_pitch_a_share_that_comes_to_rest() -> None:
    # constraint 4's dead zone, landing side (plan._landing_pitch), by hand: p^2 / (p + c),
    # p the pitch's positive part, c = FLAT_LAND (0.05) once the zone is open
    from freewalk.walking import plan

    pitch = np.array([0.2, 0.1, 0.05, 0.02, -0.05])
    p = np.array([0.2, 0.1, 0.05, 0.005 * np.log(1.0 + np.exp(4.0))])  # (0.02 rounded)
    at_strike = plan._landing_pitch(pitch, np.zeros(5))
    # (the zone shut: the coach's pitch, its negative side rounded to 0)
    np.testing.assert_allclose(at_strike[:4], p, atol=1e-6)
    assert 0.0 < at_strike[4] < 1e-6
    open_ = plan._landing_pitch(pitch, np.full(5, plan.FLAT_EASE_STEEP))
    np.testing.assert_allclose(open_[:4], p * p / (p + 0.05), rtol=1e-4)
    np.testing.assert_allclose(open_[:3], [0.04 / 0.25, 0.01 / 0.15, 0.0025 / 0.1],
                               rtol=1e-4)
    # its slope in the pitch, p (p + 2c) / (p + c)^2, falls gradually towards 0 as the toes
    # come down (a softplus of p - c: 1 down to the edge, 0 within FLAT_SOFTNESS below it)
    fine = np.linspace(0.0, 0.2, 2001)
    slope = np.gradient(plan._landing_pitch(fine, np.full(fine.shape, 1.0)), fine)
    assert np.all(slope >= 0.0) and np.all(np.diff(slope) > 0.0) and slope[0] < 0.1
    np.testing.assert_allclose(slope[[250, 2000]], [0.025 * 0.125 / 0.075 ** 2,
                                                    0.2 * 0.3 / 0.25 ** 2], atol=5e-3)
    # the zone opens over FLAT_EASE (0.05 s) under toes barely up, FLAT_EASE_STEEP (0.1 s)
    # under toes FLAT_EASE_PITCH (0.2 rad) up: at 0.05 s half open (smootherstep(0.5) = 0.5)
    # under 0.2 rad, all but open (smootherstep(0.99) = 0.99998) under 0.02
    at_ease = plan._landing_pitch(pitch, np.full(5, plan.FLAT_EASE))
    np.testing.assert_allclose(at_ease[0], 0.04 / 0.225, rtol=1e-4)
    np.testing.assert_allclose(at_ease[3], open_[3], rtol=1e-3)
    # (toes 0.1 rad up: over 0.05 + 0.05 smootherstep(0.5) = 0.075 s, at 0.05 s
    # smootherstep(2/3) = 0.790 open)
    np.testing.assert_allclose(at_ease[1], 0.01 / (0.1 + 0.05 * 0.790123), rtol=1e-4)


def _flat_pitch_jerk(m: Motion) -> float:
    """Mean over a clip's contacts after the first second of the largest |3rd difference|
    of the foot's pitch (heel to toe tip, from the pose's sites) over frames -2..7 of the
    contact, radians."""
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
    d = sites[:, :, 3] - sites[:, :, 0]
    pitch = np.arctan2(d[..., 2], np.linalg.norm(d[..., :2], axis=-1))
    contact = np.asarray(m.pose.contact, dtype=bool)
    jerks = [float(np.abs(np.diff(pitch[f - 2:f + 8, leg], n=3)).max())
             for leg in range(2)
             for f in np.nonzero(contact[1:, leg] & ~contact[:-1, leg])[0] + 1
             if f >= m.fps and f + 8 <= m.frames]
    return float(np.mean(jerks))


def test_constraint_4_lays_a_landing_foot_flat_smoothly(monkeypatch: pytest.MonkeyPatch
                                                        ) -> None:
    # session 13: under constraint 4 the landing side of the lay-flat's dead zone was a
    # softplus of the coach's pitch less FLAT_LAND eased in over 0.05 s, constraint 3's
    # pitches back over FLAT_BAND (0.05 rad) above it: the foot's pitch fell 0.114 rad in
    # the frame before flat and stopped within the next. Now the foot keeps p^2 / (p + c) of
    # its coach's pitch (plan._landing_pitch: c opened over 0.05-0.1 s, the longer the
    # higher the toes; FLAT_LAND_BAND 0.1): the foot's pitch's largest third difference in
    # a landing, default / tired VR 1.4, 108.5 / 108.6 -> 91.9 / 91.9 mrad; jitter at VR 2.5
    # 1.650 -> 1.522 times the coach's; tired's pops 1.207 -> 1.152 times (FLAT_EASE 0.08
    # alone: 1.35)
    from freewalk.walking import plan
    from freewalk.walking.smooth import smootherstep, softplus

    def walk(style: str | None, vr: float) -> tuple[Motion, Motion]:
        kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": style}
        return (walk_clip(5.0, 60, constraint=4, **kw), walk_clip(5.0, 60, constraint=0, **kw))

    def measures() -> list[tuple[float, float, float]]:
        out = []
        for style, vr in [(None, 1.4), ("tired", 1.4), (None, 2.5)]:
            m, coach = walk(style, vr)
            s = smoothness_measures(m, coach)
            out.append((_flat_pitch_jerk(m), s.jitter_ratio, s.pop_ratio))
        return out

    def edge(pitch: FloatArray, since: FloatArray) -> FloatArray:
        land = plan.FLAT_LAND * smootherstep(np.clip(since / 0.05, 0.0, 1.0))
        return softplus(pitch - land, plan.FLAT_SOFTNESS)

    # (session 14's eased hand-over off in both: this measures session 13's form alone; so
    # is session 21's swing under a lowered pelvis, which takes tired's jitter at VR 1.4 down
    # by 0.08 in both arms and the gap between them from 0.0125 to 0.0175)
    monkeypatch.setattr(plan, "FLAT_HAND", 0.0)
    monkeypatch.setattr(plan, "FLAT_SWING_LOW", 0.0)
    with_it = measures()
    monkeypatch.setattr(plan, "_landing_pitch", edge)
    monkeypatch.setattr(plan, "FLAT_LAND_BAND", plan.FLAT_BAND)
    without = measures()
    for k in (0, 1):
        assert with_it[k][0] < 0.9 * without[k][0], (with_it, without)
    assert with_it[2][1] < without[2][1] - 0.05, (with_it, without)
    assert all(w[2] <= o[2] for w, o in zip(with_it, without, strict=True)), (with_it, without)
    assert all(w[1] < o[1] + 0.015 for w, o in zip(with_it, without, strict=True)), (
        with_it, without)


def _knee_jerk_before_take_off(m: Motion, coach: Motion) -> float:
    """:func:`_jerk_around` each take-off, the knee: the four differences over frames 8 to 2
    before the foot's first frame in the swing (late in the support, where its coach's leg
    comes back within STRETCH of its length)."""
    return _jerk_around(m, coach, "Leg", False, -8, -4)


@pytest.mark.parametrize("style, stepped", [(None, False), ("tired", False), (None, True)],
                         ids=["default", "tired", "stepped"])
def test_the_stretch_limit_hands_over_to_the_coachs_reach_smoothly(
        monkeypatch: pytest.MonkeyPatch, style: str | None, stepped: bool) -> None:
    # session 14: the stretched leg's limit (plan._stretch) is the larger of STRETCH of the
    # leg and its coach's own reach, rounded over plan.STRETCH_ROUNDING. The coach's reach
    # crosses STRETCH at 2-4 mm a frame twice a support (frames 4-5 after the strike, where
    # the roll onto the toes turns from its rise to its fall, and 4-5 frames before the
    # take-off): rounded over 2 mm (before) the limit turned within a frame. Over 3 mm, at
    # VR 1.4, the knee's third differences over frames 8-2 before a take-off are 2.07 / 1.85 /
    # 2.13 times its coach's (default, tired, stepped default) against 2.28 / 2.33 / 2.49,
    # over frames 1-7 of a contact 20.7 / 16.1 / 19.8 against 21.9 / 15.9 / 21.0; the walk's
    # jitter 1.385 / 1.348 / 1.356 times the coach's against 1.392 / 1.360 / 1.363. (1 mm more
    # slack everywhere instead, STRETCH 0.991, gains nothing: 1.403 on default at VR 1.4)
    from freewalk.walking import plan

    rounded = plan._STRETCH_CONSTS.copy()
    rounded[1] = 0.002
    m, _, with_it, without = _with_and_without(monkeypatch, style, stepped, 1.4,
                                               {"_STRETCH_CONSTS": rounded},
                                               _knee_jerk_before_take_off)
    assert with_it[1] < 0.93 * without[1], (with_it, without)
    assert with_it[0] < without[0] - 0.004, (with_it, without)
    r = contact_measures(m)
    assert r.penetration_mm <= 0.05 and r.sliding_max_mm <= 0.5, r


def test_constraint_4_hands_a_heel_strike_over_to_the_flat_foot_smoothly(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 14: constraint 4's lay-flat weight on the landing side was a smootherstep of
    # the pitch the foot keeps over FLAT_LAND_BAND; after a heel strike its coach's toes come
    # down 0.05 rad a frame and crossed it within two frames (0, 0.47, 0.86), and the knee
    # popped 1.56 times its coach's (default gait on circle:2 at VR 1.0, 8 s). Now, under a
    # coach that struck with its toes up, the weight is eased in over FLAT_HAND (0.1 s) of
    # the contact: 1.23 times; a foot landing nearly flat is laid flat at once as before.
    from freewalk.walking import plan
    from freewalk.walking.smooth import smootherstep

    # the form by hand: by the pitch alone under a flat strike or after FLAT_HAND; under a
    # strike with the toes FLAT_EASE_PITCH up, 0 at the strike and half at FLAT_HAND / 2
    # (smootherstep(0.5) = 0.5)
    landing = np.array([0.0, 0.05, 0.0, 0.0, 0.2])
    since = np.array([0.0, 0.0, 0.0, plan.FLAT_HAND / 2, plan.FLAT_HAND])
    strike = np.array([0.0, 0.0, 0.3, plan.FLAT_EASE_PITCH, 0.3])
    by_pitch = 1.0 - smootherstep(np.clip(landing / plan.FLAT_LAND_BAND, 0.0, 1.0))
    np.testing.assert_allclose(plan._flat_hand_over(landing, since, strike,
                                                   plan.FLAT_LAND_BAND),
                               [1.0, 0.5, 0.0, 0.5, by_pitch[4]], atol=1e-12)

    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "path": Path.circle(2.0)}
    coach = walk_clip(8.0, 60, constraint=0, **kw)

    def pops() -> float:
        return smoothness_measures(walk_clip(8.0, 60, constraint=4, **kw), coach).pop_ratio

    with_it = pops()
    monkeypatch.setattr(plan, "FLAT_HAND", 0.0)
    without = pops()
    # (since session 20's slow stretch onset, 8.3 mm at VR 1.0, 1.12 against 1.22 without the
    # ease: the narrower onset spares that pop in part; before it, 1.22 against over 1.5)
    assert with_it <= 1.5, (with_it, without)
    assert with_it < without - 0.05, (with_it, without)


def test_a_foot_about_to_take_off_rises_before_it_leaves(monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    # session 14: a foot's toes were held on the floor to the last frame of its contact,
    # then stepped through the metric's 5 mm band (0.65 -> 6.1 mm in one frame, default gait
    # at VR 1.4). Now the foot rises straight up by LEAVE_LIFT (1.5 mm) over the last
    # LEAVE_SPAN (0.05) of its support state: jitter at VR 0.6 1.622 -> 1.580 times the
    # coach's; the toes stay on their anchors (issue 4's slides within their targets).
    # (Measured without session 15's toes' lift, LEAVE_TOES, which does most of it since.)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "LEAVE_TOES", 0.0)
    monkeypatch.setattr(plan, "LEAVE_LIFT", 0.0015)
    kw: dict[str, Any] = {"vr": parse_schedule(0.6)}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def measures() -> tuple[float, float, float]:
        m = walk_clip(5.0, 60, constraint=3, **kw)
        r = contact_measures(m)
        return smoothness_measures(m, coach).jitter_ratio, r.sliding_mean_mm, r.sliding_max_mm

    with_it = measures()
    monkeypatch.setattr(plan, "LEAVE_LIFT", 0.0)
    without = measures()
    assert with_it[0] < without[0] - 0.02, (with_it, without)
    assert with_it[1] <= 0.5 and with_it[2] <= max(2.0 * without[2], 0.5), (with_it, without)


def test_constraint_4_lets_a_flat_foot_go_through_a_filter(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    # session 15: constraint 4's lay-flat let a foot go by its heel rising (FLAT_BAND) and
    # its leg's reach (FLAT_REACH_BAND) at once, the share crossing its band within two to
    # three frames. Past the loading response (FLAT_TIME_FROM) it now goes through a
    # critically damped filter (FLAT_TIME): tired at VR 2.5, jitter 1.56 -> 1.41 times
    # its coach's (five seconds)
    from freewalk.walking import plan

    dt, tau = 1.0 / 60.0, plan.FLAT_TIME
    # (session 24: measured against the heel-rising edge the filter was built for; the fastest
    # walks' narrower edge, FLAT_LEAVE_FAST, lets the foot go with its coach's heel, and there
    # the unfiltered share falls by 0.19 a frame at the most, the filter's gain 1.274 -> 1.238)
    monkeypatch.setattr(plan, "FLAT_LEAVE_FAST", plan.FLAT_LEAVE)
    kw: dict[str, Any] = {"vr": parse_schedule(2.5), "style": "tired"}
    coach = walk_clip(5.0, 60, constraint=0, **kw)
    inner = plan._flat_let_go

    def measures() -> tuple[float, float, float]:
        shares: list[FloatArray] = []
        late: list[BoolArray] = []

        def recorded(ch: Any, share: FloatArray) -> tuple[FloatArray, FloatArray]:
            out = inner(ch, share)
            shares.append(np.asarray(out[0]).reshape(share.shape[0], -1))
            late.append((ch.contact & (ch.sup.since >= plan.FLAT_TIME_FROM + dt))
                        .reshape(share.shape[0], -1))
            return out

        monkeypatch.setattr(plan, "_flat_let_go", recorded)
        m = walk_clip(5.0, 60, constraint=4, **kw)
        monkeypatch.setattr(plan, "_flat_let_go", inner)
        w, on = np.concatenate(shares), np.concatenate(late)
        assert w.shape[0] == m.frames
        step = np.abs(np.diff(w, axis=0))[on[1:] & on[:-1]]
        s = smoothness_measures(m, coach)
        return s.jitter_ratio, s.pop_ratio, float(step.max())

    with_it = measures()
    monkeypatch.setattr(plan, "FLAT_TIME", 0.0)
    without = measures()
    # a critically damped filter's impulse response w^2 t exp(-w t) peaks at w / e: driven by
    # a share within [0, 1], its value moves by at most dt w / e a frame
    peak = dt / (tau * float(np.exp(1.0)))
    assert with_it[2] <= peak + 1e-9 < 0.5 < without[2], (with_it, without)
    assert with_it[0] < without[0] - 0.08, (with_it, without)
    assert with_it[1] <= without[1] + 0.02, (with_it, without)


def _riders_excess(m: Motion, coach: Motion) -> float:
    """The 13 joints above the hips (the pelvis and what rides on it: spine, neck, head,
    arms): their mean |third difference| x fps^3 after the first second, less the coach's."""
    from freewalk.model.skeleton import JOINTS

    up = [k for k, name in enumerate(JOINTS)
          if not any(part in name for part in ("UpLeg", "Leg", "Foot", "Toe"))]
    assert len(up) == 13

    def jerk(x: Motion) -> float:
        p = x.pose.positions[int(x.fps):, up]
        return float(np.linalg.norm(np.diff(p, n=3, axis=0), axis=-1).mean()) * x.fps ** 3

    return jerk(m) - jerk(coach)


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_the_pelvis_offset_is_smoothed_within_what_the_legs_allow(
        monkeypatch: pytest.MonkeyPatch, stepped: bool) -> None:
    # session 15: at VR 0.6 (the default gait, the worst of the six clips) the pelvis offset
    # rides the legs' reach all through the cycle, and the rise filter and the look-ahead
    # each follow one direction at once: the offset's third differences (8.2 m/s^3) rode on
    # the 13 joints above the hips, 19 % of the walk's excess over its coach's. Now the offset
    # goes last through a 0.008 s low-pass, kept within DZ_SMOOTH_LAG above it and below what
    # the legs allow: the riders' excess 5.2 -> 4.5 m/s^3 (4.2 at 0.01 s, which cost issue 4
    # a case at constraint 4), jitter 1.574 -> 1.558 x the coach's. (Session 23: measured on
    # the 0.03 s rise; through the slower rise at the middle speeds, DZ_RISE_TIME_MID, the
    # offset the low-pass smooths is smoother already: jitter 1.223 against 1.229 without
    # the low-pass, the riders' excess 1.65 against 1.85 m/s^3)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "DZ_RISE_TIME_MID", plan.DZ_RISE_TIME)
    m, m0, with_it, without = _with_and_without(
        monkeypatch, None, stepped, 0.6, {"DZ_SMOOTH_TIME": 0.0}, _riders_excess)
    assert with_it[1] < 0.9 * without[1], (with_it, without)
    assert with_it[0] < without[0] - 0.01, (with_it, without)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05 and r.sliding_mean_mm <= 0.5, (r, r0)
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= r0.coach_rmse_deg + 0.1, (r, r0)


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_the_smoothed_pelvis_comes_in_without_sliding_the_first_steps(
        monkeypatch: pytest.MonkeyPatch, stepped: bool) -> None:
    # session 15: the pelvis offset's last low-pass starts at rest, and in a fast walk's
    # first frames the offset rises a millimetre a frame: lagging it, the planted foot slid
    # 0.98 mm (sneaking on a line at VR 2.5) against 0.32 with no low-pass. Eased in over
    # DZ_SMOOTH_EASE from the offset itself, the first steps slide as without the low-pass
    from freewalk.walking import plan

    sty = load_style("sneaking")
    sty = replace(sty, motor={}) if stepped else sty

    def largest_slide() -> float:
        m = record(Walker(vr=2.5, style=sty, constraint=3), 2.0) if stepped else \
            walk_clip(2.0, 60, constraint=3, vr=parse_schedule(2.5), style="sneaking")
        return contact_measures(m).sliding_max_mm

    # (session 20: with two warm iterations a frame the start without the ease slides no
    # more than with it, 0.35 mm each on the clip; the slide it is for shows with three, the
    # count before session 20 and still at frame steps above 1/45 s or with the mandatory
    # support ranges: the ease's with / without is measured there)
    from freewalk.walking import correct

    assert largest_slide() <= 0.5
    monkeypatch.setattr(correct, "WARM_ITERATIONS", 3)
    with_it = largest_slide()
    monkeypatch.setattr(plan, "DZ_SMOOTH_EASE", 0.0)
    at_once = largest_slide()
    monkeypatch.setattr(plan, "DZ_SMOOTH_TIME", 0.0)
    unsmoothed = largest_slide()
    assert with_it <= unsmoothed + 0.05, (with_it, at_once, unsmoothed)
    assert at_once > unsmoothed + 0.3, (with_it, at_once, unsmoothed)


def test_the_ride_depth_is_each_points_depth_rounded_without_a_tail() -> None:
    # session 15: the depth the pelvis is expected to rise by on a height field is the mean,
    # over the two coach feet's eight points, of each point's depth under the floor rounded
    # tail-less over RIDE_ROUNDING: exactly the depth beyond it, exactly 0 above it, and
    # 5/32 of the rounding where a point is on the floor (smooth_ramp's value at 0)
    from freewalk.walking import plan

    floor = ramp_and_bumps()
    w = plan.RIDE_ROUNDING
    xy = np.array([[2.1, 0.0], [2.4, 0.1], [2.9, -0.1], [3.3, 0.0]])
    ground = floor.height(xy)
    sites = np.zeros((2, 4, 3))
    sites[..., :2] = xy
    sites[0, :, 2] = ground - np.array([0.05, 0.03, 2 * w, 0.0])  # three deep, one on it
    sites[1, :, 2] = ground + np.array([0.03, 0.08, 0.0, 1.5 * w])  # one on it, three above
    depth = plan._ride_depth(sites[None], floor)
    on_it = 5.0 / 32.0 * w
    expected = (0.05 + 0.03 + 2 * w + on_it + on_it) / 8.0
    assert depth.shape == (1,)
    assert abs(float(depth[0]) - expected) < 1e-9, (depth, expected)


def test_the_body_rides_over_the_bumps_on_each_points_depth(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 15: a stretched leg's foot rolls onto its toes as though the pelvis were raised
    # by RIDE of the coach feet's mean depth under the floor. That depth was the mean of each
    # foot's deepest point (a maximum 1.2 mm wide, handed over from heel to toes, that crossed
    # the floor within a frame or two) and its knees shook: 39 % of each leg's excess jitter
    # came from the late stance and the landing. Now each point counts, rounded tail-less over
    # 2 cm, RIDE 0.7 -> 1.0: on the bumpy ramp at VR 1.4 (6 s) jitter 2.33 -> 1.98 x the
    # coach's, the same slides, RMSE 4.46 -> 4.57 deg
    from freewalk.walking import plan

    floor = ramp_and_bumps()
    m, coach = _ramp(1.4)

    def deepest_points(sites: FloatArray, fl: Any) -> FloatArray:
        sunk = plan._clearance(sites, fl.height(sites), np.zeros(sites.shape[:-2]))
        return np.asarray(np.add.reduce(sunk, axis=-1) / 2)

    monkeypatch.setattr(plan, "_ride_depth", deepest_points)
    monkeypatch.setattr(plan, "RIDE", 0.7)
    m0 = walk_clip(6.0, 60, constraint=5, vr=parse_schedule(1.4), floor=floor)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.25, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    r, r0 = contact_measures(m, floor), contact_measures(m0, floor)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05 and r.sliding_mean_mm <= 0.5, (r, r0)
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= 5.0, (r, r0)


def _toe_jerk_at_take_off(m: Motion) -> float:
    """Mean over the take-offs after the first second of the largest |third difference| of
    the toes' extremity's height (m/s^3) in the four frames either side of the first swing
    frame."""
    toes = m.pose.sites.reshape(m.frames, 2, 4, 3)[:, :, 3, 2]
    jerk = np.abs(np.diff(toes, n=3, axis=0)) * m.fps ** 3  # (k spans frames k..k+3)
    con = np.asarray(m.pose.contact, dtype=bool)
    offs = [(k + 1, s) for k, s in zip(*np.nonzero(con[:-1] & ~con[1:]), strict=True)
            if int(m.fps) <= k and k + 6 < m.frames]
    return float(np.mean([jerk[f - 4:f + 2, s].max() for f, s in offs]))


def test_the_toes_rise_ahead_of_the_take_off(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 15: at VR 0.6 the other leg's take-off was the largest single feature of the
    # jitter (its knee, ankle and ball, frames -1..+1 of the take-off: 24 % of the clip's
    # excess): the toes, lifted 1.5 mm straight up (LEAVE_LIFT) and held, stepped up 3.8 mm
    # in the first swing frame, where the swing's clearance lifts them by turning the foot
    # about its heel. Now they are turned up so (LEAVE_TOES 3 mm) from 0.1 s before the
    # take-off, and leave rising: jitter 1.558 -> 1.457 times the coach's, slides as before
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.6)}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def measures() -> tuple[float, float, ContactMeasures]:
        m = walk_clip(5.0, 60, constraint=3, **kw)
        return smoothness_measures(m, coach).jitter_ratio, _toe_jerk_at_take_off(m), \
            contact_measures(m)

    with_it = measures()
    monkeypatch.setattr(plan, "LEAVE_TOES", 0.0)
    monkeypatch.setattr(plan, "LEAVE_LIFT", 0.0015)
    without = measures()
    assert with_it[0] < without[0] - 0.05, (with_it, without)
    assert with_it[1] < 0.6 * without[1], (with_it, without)
    r, r0 = with_it[2], without[2]
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.02, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)


def test_a_foot_already_off_the_floor_is_not_lifted_at_its_take_off(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: brisk's coach (VR 1.0-1.8) lifts its foot off the floor before its support
    # state ends (its lowest point 19 mm up in the last contact frame at VR 1.4); session 15's
    # toes' lift and the leave lift still turned and raised it by 3.1 mm there, and were cut at
    # the take-off, where the swing's clearance (a height above the floor) has nothing to add:
    # a step down of the toes. Faded out above LEAVE_HIGH, brisk at VR 1.4 goes 1.413 -> 1.307
    # times its coach's jitter and its toes' jerk at the take-off comes back near its coach's;
    # the default gait, whose coach's feet are under the floor there, is as it was.
    from freewalk.walking import plan

    def measures(style: str | None) -> tuple[float, float, ContactMeasures]:
        kw: dict[str, Any] = {"vr": parse_schedule(1.4), "style": style}
        coach = walk_clip(5.0, 60, constraint=0, **kw)
        m = walk_clip(5.0, 60, constraint=3, **kw)
        return (smoothness_measures(m, coach).jitter_ratio,
                _toe_jerk_at_take_off(m) / _toe_jerk_at_take_off(coach), contact_measures(m))

    brisk, default = measures("brisk"), measures(None)
    monkeypatch.setattr(plan, "LEAVE_HIGH_SPAN", 0.0)
    brisk0, default0 = measures("brisk"), measures(None)
    assert brisk[0] < brisk0[0] - 0.08, (brisk, brisk0)
    assert brisk[1] < 2.0 < 4.0 < brisk0[1], (brisk, brisk0)
    r, r0 = brisk[2], brisk0[2]
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert abs(default[0] - default0[0]) < 1e-4 and abs(default[1] - default0[1]) < 1e-3, \
        (default, default0)


def _pitch_gap_before_landing(m: Motion, coach: Motion) -> float:
    """Largest difference (mm) between the corrected foot's heel-over-toes height (its heel
    site's height less its toes' extremity's) and its coach's, in the last swing frame
    before each landing after the first second."""
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
    c_sites = coach.pose.sites.reshape(coach.frames, 2, 4, 3)
    con = np.asarray(m.pose.contact, dtype=bool)
    gaps = [abs((sites[k, s, 0, 2] - sites[k, s, 3, 2])
                - (c_sites[k, s, 0, 2] - c_sites[k, s, 3, 2]))
            for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True) if k >= m.fps]
    return 1000.0 * float(max(gaps))


def test_the_slowest_walk_comes_in_to_land_on_its_coachs_pitch(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: tired at VR 0.3, whose coach's toes are 6-8 mm under the floor in the
    # swing's last frames: the toes' lift (turned up about the heel) held their need to the
    # last swing frame, and the foot turned down onto its coach's pitch in the frame it
    # landed (its lowest point 12.5 mm down there against the coach's 1.9; 63 % of the clip's
    # jitter excess in the three third differences about the strike). Faded out by the
    # planned landing need and all (TOES_UP_NEED_FADE), the whole foot's clearance lift
    # takes the need over: the foot lands on its coach's pitch
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.3), "style": "tired"}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def measures() -> tuple[SmoothnessMeasures, float, ContactMeasures]:
        m = walk_clip(5.0, 60, constraint=3, **kw)
        return smoothness_measures(m, coach), _pitch_gap_before_landing(m, coach), \
            contact_measures(m)

    s, gap, r = measures()
    monkeypatch.setattr(plan, "TOES_UP_NEED_FADE", False)
    s0, gap0, r0 = measures()
    assert gap < 1.0 < 10.0 < gap0, (gap, gap0)
    assert s.landing_excess_mm < 0.5 * s0.landing_excess_mm, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.3, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.02, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def test_the_slowest_flat_footed_walk_comes_in_to_land_level(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: constraint 4 lays a landed foot flat; tired at VR 0.3 came in with its toes
    # turned up for their need (the foot's heel 8-9 mm under its toes in its last swing
    # frame) and was laid flat in the frame it landed (its toes 8.3 mm down, 7.6 mm more than
    # its coach's). Its toes' need now fades to what levels the coach foot, which comes in
    # toes down (TOES_UP_LEVEL_BAND): the foot is level as it lands
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.3), "style": "tired"}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def measures() -> tuple[SmoothnessMeasures, float, ContactMeasures]:
        m = walk_clip(5.0, 60, constraint=4, **kw)
        sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
        con = np.asarray(m.pose.contact, dtype=bool)
        tilt = [abs(sites[k, s, 0, 2] - sites[k, s, 3, 2])
                for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True) if k >= m.fps]
        return smoothness_measures(m, coach), 1000.0 * float(max(tilt)), contact_measures(m)

    s, tilt, r = measures()
    monkeypatch.setattr(plan, "TOES_UP_LEVEL_BAND", 0.0)
    s0, tilt0, r0 = measures()
    assert tilt < 0.5 < 5.0 < tilt0, (tilt, tilt0)
    assert s.landing_excess_mm < 0.5 < 5.0 < s0.landing_excess_mm, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.3, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.02, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def _swing_jerk(motion: Motion, coach: Motion, settle: float = 1.0) -> tuple[float, float]:
    """(the toes' site's mean |third difference| in its own swing, the root joint's over the
    clip) after ``settle`` seconds, each as a multiple of the coach's in the same frames."""
    start = int(round(settle * motion.fps))

    def jerk(x: FloatArray, mask: BoolArray | None = None) -> float:
        d = np.linalg.norm(np.diff(x[start:], 3, axis=0), axis=-1)
        return float(d.mean() if mask is None else d[mask[start:][1:-2]].mean())

    free = ~np.asarray(motion.pose.contact, dtype=bool)
    sites = motion.pose.sites.reshape(motion.frames, 2, 4, 3)
    csites = coach.pose.sites.reshape(coach.frames, 2, 4, 3)
    toes = np.mean([jerk(sites[:, k, 3], free[:, k]) / jerk(csites[:, k, 3], free[:, k])
                    for k in range(2)])
    return float(toes), jerk(motion.pose.positions[:, 0]) / jerk(coach.pose.positions[:, 0])


def test_the_bumpy_ramp_swings_its_toes_and_keeps_its_pelvis_off_the_clearance(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: on the bumpy ramp (constraint 5) the toes' need is the ground passing under
    # them, and turning the foot up by all of it traced the bumps in the ankle; the pelvis
    # followed the swinging foot's lift over the field as if it stepped up. Now a share of
    # the toes' need is turned up (TOES_UP_FIELD_SHARE), the rest lifted whole, and the
    # pelvis's preference leaves the clearance's lift out (PREFER_UNCLEARED)
    from freewalk.walking import plan

    # (session 24's swing raised to the mean ground, SWING_GROUND, takes over part of what
    # these two did: with it the jitter 2.092 against 2.157 without them, 0.099 apart without
    # it; off in both, this measures them)
    monkeypatch.setattr(plan, "SWING_GROUND", 0.0)
    floor = ramp_and_bumps()
    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "floor": floor}
    coach = walk_clip(6.0, 60, constraint=0, **kw)

    def measures(share: float, uncleared: bool
                 ) -> tuple[SmoothnessMeasures, tuple[float, float], ContactMeasures]:
        monkeypatch.setattr(plan, "TOES_UP_FIELD_SHARE", share)
        monkeypatch.setattr(plan, "PREFER_UNCLEARED", uncleared)
        m = walk_clip(6.0, 60, constraint=5, **kw)
        return smoothness_measures(m, coach), _swing_jerk(m, coach), contact_measures(m, floor)

    s, (toes, pelvis), r = measures(plan.TOES_UP_FIELD_SHARE, True)
    _, (toes_all, _), _ = measures(1.0, True)
    _, (_, pelvis_cleared), _ = measures(plan.TOES_UP_FIELD_SHARE, False)
    s0, _, r0 = measures(1.0, False)
    assert toes < toes_all - 0.1, (toes, toes_all)
    assert pelvis < pelvis_cleared - 0.05, (pelvis, pelvis_cleared)
    assert s.jitter_ratio < s0.jitter_ratio - 0.07, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.1, (s, s0)
    assert r.penetration_mm <= 1.0 and r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.1, (r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.02, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)


def _largest_second_difference(m: Motion, after: int = 60) -> float:
    """The largest |second difference| of any joint's position after ``after`` frames, m."""
    p = m.pose.positions
    return float(np.linalg.norm(p[2:] - 2.0 * p[1:-1] + p[:-2], axis=-1)[after:].max())


def test_a_straight_swinging_knee_is_held_at_its_limit(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: brisk on circle:2 at VR 1.8 (C4) swings its right leg to a straight knee
    # around the other foot's strike after a flight phase; the solve clipped the knee at its
    # limit after a step solved for its free motion, and fell short of that foot's targets
    # by 12-33 mm in alternate frames (more iterations converged no better): a zigzag of the
    # toe, foot and knee, the clip's largest second difference 4.8 times its coach's. With
    # the knee held at its limit and the rest of the step solved given it, 2.7 times and the
    # jitter 2.27 -> 1.54 times; the default gait (no straight swinging knee) is the same to
    # the bit.
    from freewalk.walking import correct, plan

    # (session 21's swing under a lowered pelvis, FLAT_SWING_LOW, a third of it at VR 1.8,
    # keeps this foot off its straight knee: without the hold 1.38 times its coach's pop
    # instead of over 4; off in both, this measures the hold)
    monkeypatch.setattr(plan, "FLAT_SWING_LOW", 0.0)
    # (session 23: measured on the 0.03 s rise; with the slower rise, a third of it at VR 1.8,
    # DZ_RISE_TIME_MID, the jitter 1.52 against 2.00 without the hold)
    monkeypatch.setattr(plan, "DZ_RISE_TIME_MID", plan.DZ_RISE_TIME)
    # (session 24: and on the clearance's 1.2 mm maximum; widened by the pelvis follow's push,
    # CLEAR_PUSH_SOFTNESS, the jitter 1.44 against 1.89 without the hold)
    monkeypatch.setattr(plan, "CLEAR_PUSH_SOFTNESS", 0.0)

    # (session 24: the fastest walks' narrower heel-rising edge, FLAT_LEAVE_FAST, most of it at
    # VR 1.8, keeps this foot off its straight knee too: without the hold 1.37 times its coach's
    # pop; off in both, as the two above)
    monkeypatch.setattr(plan, "FLAT_LEAVE_FAST", plan.FLAT_LEAVE)
    # (session 25: and on a foot held where it struck; with constraint 4's landing glide,
    # FLAT_GLIDE_FC, the jitter 1.46 against 1.85 without the hold)
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)

    def clips() -> tuple[Motion, Motion]:
        brisk = walk_clip(5.0, 60, constraint=4, vr=parse_schedule(1.8), style="brisk",
                          path=Path.circle(2.0))
        default = walk_clip(5.0, 60, constraint=3, vr=parse_schedule(1.4))
        return brisk, default

    coach = walk_clip(5.0, 60, constraint=0, vr=parse_schedule(1.8), style="brisk",
                      path=Path.circle(2.0))
    brisk, default = clips()
    monkeypatch.setattr(correct, "HOLD_SWING_KNEE", False)
    brisk0, default0 = clips()
    pop_coach = _largest_second_difference(coach)
    assert _largest_second_difference(brisk) < 3.2 * pop_coach < 4.0 * pop_coach \
        < _largest_second_difference(brisk0)
    jitter, jitter0 = (smoothness_measures(m, coach).jitter_ratio for m in (brisk, brisk0))
    assert jitter < jitter0 - 0.5, (jitter, jitter0)
    r, r0 = contact_measures(brisk), contact_measures(brisk0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert np.array_equal(default.pose.positions, default0.pose.positions)


def test_a_foot_landing_on_its_ball_takes_its_stretched_legs_roll_over_frames(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: limp_left's right foot lands on its ball with its leg near straight (0.997
    # of its length at VR 0.6), and the stretched leg's roll onto the toes (2.3 deg) came in
    # its first frame on the floor: the knee bent 7 deg more than its coach's within that
    # frame (a pop 2.4 times its coach's). The roll it has at the strike is now eased in over
    # LANDING_TURN, about the pivot the whole move holds: issue 10's bounds on the largest
    # change of the correction (3 deg) and on the pops (1.5 x the coach's) are met, and the
    # foot does not slide more
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.6), "style": "limp_left"}
    coach = walk_clip(6.0, 60, constraint=0, **kw)

    def measures() -> tuple[SmoothnessMeasures, ContactMeasures]:
        m = walk_clip(6.0, 60, constraint=3, **kw)
        return smoothness_measures(m, coach), contact_measures(m)

    s, r = measures()
    monkeypatch.setattr(plan, "LANDING_TURN", 0.0)
    s0, r0 = measures()
    assert r.correction_jump_deg <= 3.0 < 5.0 < r0.correction_jump_deg, (r, r0)
    assert s.pop_ratio <= 1.5 < 2.0 < s0.pop_ratio, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.2, (s, s0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.005, (r, r0)
    # (session 21: with the landing glide, which lets the right foot land on the move, its
    # largest slide is 0.16 mm against 0.13 without the turn; was within 0.01. Session 22:
    # the walk begins with the right foot in its swing, and its first landing, at frame 4, is
    # now a landing as its later ones are, gliding: 0.170 mm there (the later ones' 0.16)
    # against 0.129 without the turn, so +0.045)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.045, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def _line_walks(vr: float, constraint: int = 3) -> tuple[Motion, Motion]:
    """A 5 s clip at 60 fps on a line at VR ``vr``, corrected under ``constraint``, and its
    coach (constraint 0): the with/without tests' walks."""
    kw: dict[str, Any] = {"vr": parse_schedule(vr)}
    return (walk_clip(5.0, 60, constraint=constraint, **kw),
            walk_clip(5.0, 60, constraint=0, **kw))


def _gated_change(monkeypatch: pytest.MonkeyPatch, vr: float, others: tuple[float, ...],
                  off: dict[str, Any]
                  ) -> tuple[SmoothnessMeasures, SmoothnessMeasures, ContactMeasures,
                             ContactMeasures]:
    """A plan change gated by cycle frequency, with and without (its constants ``off``
    patched in ``plan``), on :func:`_line_walks` at ``vr``: the smoothness and contact
    measures of both, after checking what every such change keeps: the walks at ``others``
    (outside the gate) the same to the bit, and pops, the landing, the largest slide and the
    penetration within their margins of the walk without it."""
    from freewalk.walking import plan

    m, coach = _line_walks(vr)
    outside = [_line_walks(v)[0] for v in others]
    for name, value in off.items():
        monkeypatch.setattr(plan, name, value)
    m0 = _line_walks(vr)[0]
    for v, w in zip(others, outside, strict=True):
        assert np.array_equal(w.pose.positions, _line_walks(v)[0].pose.positions), v
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    return s, s0, r, r0


def test_the_slowest_walks_stretch_roll_has_a_narrow_onset(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 16: at VR 0.3 the coach's leg is straight through the support and the landed
    # foot's ankle within its reach, yet the stretch roll's 10 mm softplus reported 4-7 mm of
    # "excess" there: a roll onto the toes that lifted the heel 7 -> 15 mm as the pivot left
    # it. Below a cycle frequency of 0.5 Hz the onset is 6 mm wide (STRETCH_SLOW_SOFTNESS,
    # blended back to 10 mm by 0.57 Hz, from the frame after the strike): the heel rises
    # 10.0 mm over its coach's in frames 2-6 after a strike, 16.6 without, and the walk's
    # jitter is 1.730 times its coach's, 2.066 without (5 s, line, C3); at VR 1.4 (fc
    # 0.88 Hz) the walk is the same to the bit. (Measured without session 21's slow heel
    # hand-over, STRETCH_HEEL_PITCH and LAND_HEEL_SLOW: its gate holds the roll back through
    # the loading response first, and with it the wide onset's heel rises 8.8 mm, not 16.6.)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "STRETCH_HEEL_PITCH", 0.0)
    monkeypatch.setattr(plan, "LAND_HEEL_SLOW", plan.LAND_HEEL)
    monkeypatch.setattr(plan, "LAND_HEEL_ROUNDING_SLOW", plan.LAND_HEEL_ROUNDING)
    walks = _line_walks

    def heel_rise(m: Motion, coach: Motion) -> float:
        # (the landed heel's largest height over its coach's in frames 2-6 after each strike
        # after the first second, mm, the mean over the strikes)
        con = np.asarray(m.pose.contact, dtype=bool)
        heel = [c.pose.sites.reshape(m.frames, 2, 4, 3)[..., 0, 2] for c in (m, coach)]
        rises = [float(np.max(heel[0][k + 3:k + 8, s] - heel[1][k + 3:k + 8, s]))
                 for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                 if m.fps <= k < m.frames - 8]
        return 1000.0 * float(np.mean(rises))

    m, coach = walks(0.3)
    fast, _ = walks(1.4)
    s, rise, r = smoothness_measures(m, coach), heel_rise(m, coach), contact_measures(m)
    monkeypatch.setattr(plan, "STRETCH_SLOW_SOFTNESS", plan.STRETCH_SOFTNESS)
    m0, _ = walks(0.3)
    fast0, _ = walks(1.4)
    s0, rise0, r0 = smoothness_measures(m0, coach), heel_rise(m0, coach), contact_measures(m0)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)
    assert rise < rise0 - 4.0, (rise, rise0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.25, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= 5.0, r


def test_constraint_4_levels_a_landing_foot_s_roll_smoothly(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 17: a forefoot landing nearly flat (tired) has constraint 4's lay-flat weight
    # at once, and its roll went from its coach's to level across the floor in its first
    # frame on the floor (3-5 deg of foot inversion in a frame: on circle:2 at VR 0.6 the
    # correction's largest jump, 4.85 deg over 5 s). Eased in over FLAT_ROLL_TIME of the
    # contact, the foot's largest turn a frame in the first four frames of a landing (the
    # mean over the landings after the first second) is 1.63 deg against its coach's 1.20,
    # 3.09 without; the walk's jitter 1.511 against 1.555 times its coach's
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.6), "style": "tired",
                          "path": Path.circle(2.0)}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def landing_turn(m: Motion) -> float:
        # (the angle of the feet's world rotation from frame to frame, deg: its largest in
        # the first four frames of each contact after the first second, the mean)
        r = m.pose.rotations[:, [15, 19]]  # LeftFoot, RightFoot
        rel = np.einsum("fkji,fkjl->fkil", r[:-1], r[1:])
        cos = (np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0
        turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        con = np.asarray(m.pose.contact, dtype=bool)
        firsts = [float(turn[k:k + 4, s].max())
                  for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                  if m.fps <= k < m.frames - 5]
        assert len(firsts) >= 3
        return float(np.mean(firsts))

    m = walk_clip(5.0, 60, constraint=4, **kw)
    monkeypatch.setattr(plan, "FLAT_ROLL_TIME", 0.0)
    m0 = walk_clip(5.0, 60, constraint=4, **kw)
    turn, turn0, own = landing_turn(m), landing_turn(m0), landing_turn(coach)
    assert turn < own + 0.6 < turn0 - 1.0, (turn, own, turn0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.correction_jump_deg <= 3.0 < 4.0 < r0.correction_jump_deg, (r, r0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.01, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)


def test_the_fastest_walks_turn_less_towards_flat_at_the_take_off(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 17: at VR 1.8 the turn towards flat (the coach's toes sinking as the foot
    # leaves) grew to 0.13 rad in a contact's last four frames, and the knee's correction
    # changed by up to 3.9 deg in a frame at the take-off. From fc 1.08 Hz the turn is held
    # to FLATTEN_FAST_MAX (0.1 rad by fc 1.2): the knee's largest change between frames
    # within three frames of a take-off falls below 3 deg, the walk's jitter does not rise;
    # at VR 1.4 (fc 1.055) the walk is the same to the bit. Session 23's roll over the held
    # toes (TOES_ROLL) is set aside here, as it changes the same take-off: with it the knee's
    # largest change there is 1.86 deg, and 3.02 without the hold of the turn (over 3, but
    # not over 3.5), so this measures session 17's change alone
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "TOES_ROLL", 0.0)
    walks = _line_walks

    def take_off_knee(m: Motion) -> float:
        # (the knee's correction, corrected less coach, deg: its largest change between
        # frames k-1 and k for k within 3 frames of a take-off after the first half second)
        knee = np.degrees(_leg_angles(m)[..., 3] - m.pose.coach[..., 3])
        step = np.abs(np.diff(knee, axis=0))  # step[k - 1]: frame k-1 -> k
        con = np.asarray(m.pose.contact, dtype=bool)
        offs = [(k + 1, s) for k, s in zip(*np.nonzero(con[:-1] & ~con[1:]), strict=True)]
        return max(float(step[k - 4:k + 2, s].max()) for k, s in offs if k >= 0.5 * m.fps)

    m, coach = walks(1.8)
    slow, _ = walks(1.4)
    s, r = smoothness_measures(m, coach), contact_measures(m)
    monkeypatch.setattr(plan, "FLATTEN_FAST_MAX", plan.FLATTEN_MAX)
    m0, _ = walks(1.8)
    slow0, _ = walks(1.4)
    s0, r0 = smoothness_measures(m0, coach), contact_measures(m0)
    assert np.array_equal(slow.pose.positions, slow0.pose.positions)
    assert take_off_knee(m) < 3.0 < 3.5 < take_off_knee(m0), (take_off_knee(m), take_off_knee(m0))
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.5, (r, r0)
    assert s.jitter_ratio < s0.jitter_ratio, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def test_the_swing_reads_ahead_of_the_landed_heel(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 18: at VR 2.5 the coach's heel comes down 7-8 mm a frame into the floor while
    # the landed target holds it near its 6 mm clearance; the read-ahead lift saw one frame of
    # that (the swing's last: a contact's need was 0), so the landing leg's knee correction
    # changed by 4-6 deg a frame in the two frames before the strike. With the landed heel's
    # hold in the read-ahead's table (LAND_AHEAD) the lift rises over the swing's last tenth
    # of a second: the landing leg's largest change in the six frames before a strike falls
    # below 3 deg (after the first second: the first swing reads what the walk's first frames
    # wrote), the walk shakes less and no landing foot moves more than its coach's
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(2.5)}
    coach = walk_clip(5.0, 60, constraint=0, **kw)

    def before_strikes(m: Motion) -> float:
        # (the landing leg's correction, corrected less coach, deg: its largest change between
        # frames k-1 and k over frames S-6..S-1 of every strike S after the first second)
        step = np.abs(np.diff(np.degrees(_leg_angles(m) - m.pose.coach), axis=0))
        con = np.asarray(m.pose.contact, dtype=bool)
        strikes = [(k + 1, s) for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                   if k + 1 >= m.fps]
        assert len(strikes) >= 6
        return max(float(step[k - 7:k - 1, s].max()) for k, s in strikes)

    m = walk_clip(5.0, 60, constraint=3, **kw)
    monkeypatch.setattr(plan, "LAND_AHEAD", 0.0)
    m0 = walk_clip(5.0, 60, constraint=3, **kw)
    jump, jump0 = before_strikes(m), before_strikes(m0)
    assert jump < 3.0 < 4.0 < jump0, (jump, jump0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.5, (r, r0)
    assert s.jitter_ratio < s0.jitter_ratio, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= 0.01, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.1, (r, r0)


def test_a_landed_foot_s_slap_lags_about_its_coach_s_heel(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 18: two frames after a strike at VR 1.4 the coach's foot slaps down about its
    # heel (its pitch turns 5.3 deg in that frame) and the knee's correction changed by 3.19
    # deg. The lag (SLAP_TIME 0.015 s, SLAP_SHARE 0.7 before) turned the foot about the
    # pivot's blend, which by then lies near the ankle, so the ankle dropped as before
    # (4.9 mm in that frame). Turned in half about the coach's heel, with a slower, smaller
    # lag (0.05 s, 0.4), the correction's largest change between frames within a strike's
    # frames -1..+5 comes under 3 deg for default and tired; neither part alone does it for
    # default (the slower lag about the blend: 3.11); the jitter does not rise. (Session 23:
    # measured on the 0.03 s rise; with the slower rise at the middle speeds,
    # DZ_RISE_TIME_MID, the slower lag about the blend alone comes under 3 deg too: 2.85,
    # and the kept form 2.81)
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "DZ_RISE_TIME_MID", plan.DZ_RISE_TIME)

    def walks(style: str) -> tuple[Motion, Motion]:
        kw: dict[str, Any] = {"vr": parse_schedule(1.4), "style": style}
        return walk_clip(5.0, 60, constraint=3, **kw), walk_clip(5.0, 60, constraint=0, **kw)

    def strike_step(m: Motion) -> float:
        # (the correction of every leg angle, corrected less coach, deg: its largest change
        # between frames k-1 and k for k from a strike's frame -1 to +5, after 0.5 s)
        step = np.abs(np.diff(np.degrees(_leg_angles(m) - m.pose.coach), axis=0))
        con = np.asarray(m.pose.contact, dtype=bool)
        ons = [(k + 1, s) for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)]
        return max(float(step[k - 2:k + 5, s].max()) for k, s in ons if k >= 0.5 * m.fps)

    now = {style: walks(style) for style in ("neutral", "tired")}
    monkeypatch.setattr(plan, "SLAP_PIVOT_HEEL", 0.0)
    blend = walks("neutral")[0]
    monkeypatch.setattr(plan, "SLAP_TIME", 0.015)
    monkeypatch.setattr(plan, "SLAP_SHARE", 0.7)
    before = {style: walks(style)[0] for style in ("neutral", "tired")}
    assert strike_step(now["neutral"][0]) < 3.0 < 3.05 < strike_step(blend), (
        strike_step(now["neutral"][0]), strike_step(blend))
    assert strike_step(before["neutral"]) > 3.1
    assert strike_step(now["tired"][0]) < strike_step(before["tired"]) - 0.5
    for style, (m, coach) in now.items():
        s, s0 = smoothness_measures(m, coach), smoothness_measures(before[style], coach)
        r, r0 = contact_measures(m), contact_measures(before[style])
        assert s.jitter_ratio < s0.jitter_ratio, (style, s, s0)
        assert s.pop_ratio <= s0.pop_ratio + 0.01, (style, s, s0)
        assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (style, s, s0)
        assert r.penetration_mm <= r0.penetration_mm + 0.01, (style, r, r0)
        assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (style, r, r0)
        assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (style, r, r0)


def test_the_slowest_walks_toes_leave_the_floor_without_a_step(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 19: at VR 0.3 the coach's toes are 30-40 mm under the floor as the foot leaves,
    # and the swing's clearance lifts the toes' extremity 2.9 mm in its first swing frame
    # after they rose 0.75 mm a frame before it (the take-off's toes' lift, LEAVE_TOES 3 mm):
    # a second difference of 2.0 mm at every take-off, a quarter of the walk's excess
    # (the other leg's ankle and ball). Below a cycle frequency of 0.5 Hz the toes are lifted
    # by 5 mm (LEAVE_TOES_SLOW): they rise 1.1-1.3 mm a frame into the swing (second
    # differences 0.3 mm) and the jitter is 1.667 times the coach's, 1.734 without (default,
    # 5 s, line, C3); at VR 1.4 the walk is the same to the bit
    from freewalk.walking import plan

    walks = _line_walks

    def toes_step(m: Motion) -> float:
        # (the largest |second difference| of the toes' extremity's height over the three
        # frames about each take-off after the first second, mm, the mean over the take-offs)
        con = np.asarray(m.pose.contact, dtype=bool)
        ext = m.pose.sites.reshape(m.frames, 2, 4, 3)[..., 3, 2]
        steps = [float(np.abs(np.diff(ext[k - 2:k + 3, s], 2)).max())
                 for k, s in zip(*np.nonzero(con[:-1] & ~con[1:]), strict=True)
                 if m.fps <= k < m.frames - 3]
        return 1000.0 * float(np.mean(steps))

    m, coach = walks(0.3)
    fast, _ = walks(1.4)
    s, step, r = smoothness_measures(m, coach), toes_step(m), contact_measures(m)
    monkeypatch.setattr(plan, "LEAVE_TOES_SLOW", plan.LEAVE_TOES)
    m0, _ = walks(0.3)
    fast0, _ = walks(1.4)
    s0, step0, r0 = smoothness_measures(m0, coach), toes_step(m0), contact_measures(m0)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)
    assert step < 0.6 < 1.5 < step0, (step, step0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.04, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.05, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= 5.0, r


def _toes_lift_step_at_take_off(m: Motion) -> float:
    """Mean over the take-offs after the first second of the |second difference| of the toes'
    extremity's height (mm a frame^2) at the first swing frame: how much faster the toes rise
    in that frame than in the one before."""
    toes = m.pose.sites.reshape(m.frames, 2, 4, 3)[:, :, 3, 2] * 1e3
    con = np.asarray(m.pose.contact, dtype=bool)
    offs = [(k + 1, s) for k, s in zip(*np.nonzero(con[:-1] & ~con[1:]), strict=True)
            if int(m.fps) <= k and k + 3 < m.frames]
    return float(np.mean([abs(toes[f, s] - 2.0 * toes[f - 1, s] + toes[f - 2, s])
                          for f, s in offs]))


def test_the_slow_walks_toes_leave_nearer_the_swing_s_first_lift(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 19: at VR 0.6 the other leg's take-off still held 17 % of the jitter's excess
    # (its ankle and ball at the first swing frame): the toes, turned up by 2.6 mm when the
    # foot leaves, are lifted to the swing's first clearance (LIFT_START of SWING_LIFT,
    # 3.6 mm) in that frame. The slow walks' toes' lift (LEAVE_TOES_SLOW, 5 mm below fc
    # 0.55 Hz, blended to LEAVE_TOES by 0.72: 4.2 mm at VR 0.6) lifts them nearer it first;
    # measured by its helper with 1 mm more below 0.6 Hz: the step in their rise 1.70 ->
    # 0.70 mm a frame^2, jitter 1.454 -> 1.440 times the coach's (5 s); at VR 1.4 the walk is
    # as it was, to the bit
    from freewalk.walking import plan

    walks = _line_walks

    (m, coach), fast = walks(0.6), walks(1.4)[0]
    monkeypatch.setattr(plan, "LEAVE_TOES_SLOW", plan.LEAVE_TOES)
    m0, fast0 = walks(0.6)[0], walks(1.4)[0]
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.01, (s, s0)
    assert _toes_lift_step_at_take_off(m) < 0.6 * _toes_lift_step_at_take_off(m0), (
        _toes_lift_step_at_take_off(m), _toes_lift_step_at_take_off(m0))
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)


def test_the_slow_walks_flat_foot_lets_its_heel_rise_over_a_wider_reach_band() -> None:
    # session 19: the band's width by the walk's cycle frequency, read from the support's
    # share as the paper's law Ds% = 0.752 - 0.143 fc (3.3) gives it: 0.02 of the leg below
    # 0.6 Hz, 0.01 from 0.72 Hz, half-way (smootherstep(0.5) = 0.5) at 0.66 Hz
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.407, 0.575, 0.6, 0.66, 0.72, 0.743, 1.2])
    ch = SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                         contact=np.ones((fc.size, 2), dtype=bool))
    band = plan._flat_reach_band(cast(plan.Chunk, ch))
    assert band.shape == (fc.size, 2)
    np.testing.assert_allclose(band[:, 1], [0.02, 0.02, 0.02, 0.015, 0.01, 0.01, 0.01],
                               rtol=0.0, atol=1e-12)
    assert np.all(band[5:] == plan.FLAT_REACH_BAND)  # (exactly, beyond 0.72 Hz)


def test_constraint_4_s_slow_walks_landing_knee_follows_its_coach_closer(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 19: at VR 0.6 the landing leg comes to its full length in the loading response;
    # over 0.01 of the leg (FLAT_REACH_BAND) the reach's share of the lay-flat fell 0.76 ->
    # 0.21 in four frames while the hand-over's weight rose 0.19 -> 0.96, and the landing knee
    # followed the weight's pulse. Over 0.02 below 0.6 Hz (FLAT_REACH_BAND_SLOW) the landing
    # knee's third differences over its coach's in frames +2..+8 of a landing fall 5,666 ->
    # 4,068 m/s^3 and the jitter 1.620 -> 1.502 times the coach's (default, 5 s, line, C4);
    # at VR 1.0 the walk is as it was, to the bit
    from freewalk.model.skeleton import JOINTS
    from freewalk.walking import plan

    def walks(vr: float) -> tuple[Motion, Motion]:
        return _line_walks(vr, 4)

    def knee_in_loading(m: Motion, coach: Motion) -> float:
        # (the landing knee's |third difference| less its coach's, m/s^3, summed over the
        # differences whose third frame is 2-8 frames after a strike, the mean over strikes)
        def d3(p: FloatArray) -> FloatArray:
            return np.asarray(np.linalg.norm(np.diff(p, n=3, axis=0), axis=-1) * m.fps ** 3)
        ex = d3(m.pose.positions) - d3(coach.pose.positions)
        con = np.asarray(m.pose.contact, dtype=bool)
        sums = [float(ex[k + 1:k + 8, JOINTS.index(("Left", "Right")[s] + "Leg")].sum())
                for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                if m.fps <= k + 1 and k + 10 < m.frames]
        return float(np.mean(sums))

    # (since session 20's slow stretch onset at VR 0.6, the knee's 2,242 -> 2,069 m/s^3 and
    # the jitter 1.424 -> 1.400: the narrower onset takes most of the pulse's price first)
    (m, coach), fast = walks(0.6), walks(1.0)[0]
    monkeypatch.setattr(plan, "FLAT_REACH_BAND_SLOW", plan.FLAT_REACH_BAND)
    m0, fast0 = walks(0.6)[0], walks(1.0)[0]
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert knee_in_loading(m, coach) < 0.95 * knee_in_loading(m0, coach), (
        knee_in_loading(m, coach), knee_in_loading(m0, coach))
    assert s.jitter_ratio < s0.jitter_ratio - 0.015, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.05, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    # (session 24: with the take-off's lift over LEAVE_SPAN_FLAT the band's price in RMSE is
    # 4.224 -> 4.244 deg, +0.0205: the bound was 0.02)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.025, (r, r0)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)


def test_the_slow_walks_landing_band_is_gated_by_cycle_frequency() -> None:
    # session 19: the lay-flat's landing band (radians of the pitch a landing foot keeps) by
    # the walk's cycle frequency, read from the support's share as the paper's law Ds% =
    # 0.752 - 0.143 fc (3.3) gives it: 0.2 rad below 0.6 Hz, 0.1 from 0.72 Hz, half-way
    # (smootherstep(0.5) = 0.5) at 0.66 Hz
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.384, 0.6, 0.66, 0.72, 0.862, 1.2])
    ch = SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                         contact=np.ones((fc.size, 2), dtype=bool))
    band = plan._flat_land_band(cast(plan.Chunk, ch))
    assert band.shape == (fc.size, 2)
    np.testing.assert_allclose(band[:, 0], [0.2, 0.2, 0.15, 0.1, 0.1, 0.1], rtol=0.0,
                               atol=1e-12)
    assert np.all(band[4:] == plan.FLAT_LAND_BAND)  # (exactly, beyond 0.72 Hz)


def test_constraint_4_s_slow_walks_land_over_a_wider_band(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 19: below 0.6 Hz the lay-flat's weight comes in over 0.2 rad of the landing
    # foot's pitch (FLAT_LAND_BAND_SLOW) instead of 0.1 (FLAT_LAND_BAND): the default gait at
    # VR 0.3 (5 s, line, C4) 2.079 -> 1.881 times its coach's jitter, its pops, slides and
    # landing the same; at VR 1.0 (fc 0.86 Hz read back from Ds%) the walk is as it was, to
    # the bit
    from freewalk.walking import plan

    def walk(vr: float) -> Motion:
        return walk_clip(5.0, 60, constraint=4, vr=parse_schedule(vr))

    # (since session 20's slow onset brought in over 0.03 s under constraint 4,
    # STRETCH_SLOW_RAMP_FLAT, 1.877 against 1.936: that ramp takes part of the price first)
    coach = walk_clip(5.0, 60, constraint=0, vr=parse_schedule(0.3))
    m, fast = walk(0.3), walk(1.0)
    monkeypatch.setattr(plan, "FLAT_LAND_BAND_SLOW", plan.FLAT_LAND_BAND)
    m0, fast0 = walk(0.3), walk(1.0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.04, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)


def test_the_slow_walks_stretch_onset_is_gated_by_cycle_frequency() -> None:
    # session 20: the stretch roll's onset is STRETCH_SLOW_SOFTNESS (6 mm) below 0.7 Hz
    # (STRETCH_SLOW_FC, fc read from the support's share as the paper's law Ds% = 0.752 -
    # 0.143 fc, 3.3, gives it), blended by a smootherstep of fc to STRETCH_SOFTNESS (10 mm)
    # by 1.0 Hz: half-way (smootherstep(0.5) = 0.5, 8 mm) at 0.85 Hz; VR 0.3 / 0.6 / 1.0 /
    # 1.4 read 0.384 / 0.624 / 0.862 / 1.055 Hz
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.384, 0.624, 0.7, 0.85, 1.0, 1.055])
    ch = SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                         sup=SimpleNamespace(since=np.full((fc.size, 2), 0.5)),
                         contact=np.ones((fc.size, 2), dtype=bool),
                         variant=SimpleNamespace(flat=False))
    width = plan._stretch_softness(cast(plan.Chunk, ch))
    assert width.shape == (fc.size, 2)
    np.testing.assert_allclose(width[:, 1], [0.006, 0.006, 0.006, 0.008, 0.01, 0.01],
                               rtol=0.0, atol=1e-12)
    assert np.all(width[4:] == plan.STRETCH_SOFTNESS)  # (exactly, from 1.0 Hz)


def test_the_slow_walks_landing_knee_follows_a_narrower_stretch_onset(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 20: at VR 0.6 (fc 0.62 Hz) the stretch roll's 10 mm onset lifted the landed
    # foot 8-10 mm over the loading response (its softplus's tail, the leg within reach),
    # and the landing knee followed the target ankle's height there (its third differences
    # those of the target's, frame for frame). With the slow 6 mm onset up to 0.7 Hz
    # (STRETCH_SLOW_FC, was 0.5-0.57 Hz) the landed ankle's largest height over its coach's
    # in frames 3-9 after a strike falls 16.9 -> 12.6 mm, the landing knee's third
    # differences over its coach's in frames +2..+8 1,907 -> 1,426 m/s^3 and the jitter
    # 1.438 -> 1.339 times the coach's (default, 5 s, line, C3); at VR 1.4 the walk is the
    # same to the bit. (Session 23: measured on the 0.03 s rise; with the slower rise at the
    # middle speeds, DZ_RISE_TIME_MID, the jitter 1.223 against 1.276 with the wide onset)
    from freewalk.model.skeleton import JOINTS
    from freewalk.walking import plan

    monkeypatch.setattr(plan, "DZ_RISE_TIME_MID", plan.DZ_RISE_TIME)
    walks = _line_walks

    def d3(m: Motion) -> FloatArray:
        return np.asarray(np.linalg.norm(np.diff(m.pose.positions, n=3, axis=0), axis=-1)
                          * m.fps ** 3)

    def strikes(m: Motion) -> list[tuple[int, int]]:
        # (the last frame in the swing and the side of each strike after the first second
        # with ten frames after it)
        con = np.asarray(m.pose.contact, dtype=bool)
        return [(int(k), int(s)) for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                if m.fps <= k + 1 and k + 11 < m.frames]

    def knee_in_loading(m: Motion, coach: Motion) -> float:
        # (the landing knee's |third difference| less its coach's, m/s^3, summed over the
        # differences whose third frame is 2-8 frames after a strike, the mean over strikes)
        ex = d3(m) - d3(coach)
        return float(np.mean([ex[k + 1:k + 8, JOINTS.index(("Left", "Right")[s] + "Leg")].sum()
                              for k, s in strikes(m)]))

    def ankle_rise(m: Motion, coach: Motion) -> float:
        # (the landed ankle's largest height over its coach's in frames 3-9 after a strike,
        # mm, the mean over strikes)
        z = [x.pose.positions[:, [JOINTS.index("LeftFoot"), JOINTS.index("RightFoot")], 2]
             for x in (m, coach)]
        return 1000.0 * float(np.mean([np.max(z[0][k + 4:k + 11, s] - z[1][k + 4:k + 11, s])
                                       for k, s in strikes(m)]))

    (m, coach), fast = walks(0.6), walks(1.4)[0]
    monkeypatch.setattr(plan, "STRETCH_SLOW_FC", (0.5, 0.57))
    m0, fast0 = walks(0.6)[0], walks(1.4)[0]
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)
    assert ankle_rise(m, coach) < ankle_rise(m0, coach) - 3.0, (
        ankle_rise(m, coach), ankle_rise(m0, coach))
    # (session 21: with the landing glide the heel's first frames glide with the coach's
    # drift, 0.12-0.18 m/s here, and the knee over frames +2..+8 is 1,538 against 1,787 m/s^3
    # without the narrow onset; was 1,426 against 1,907)
    assert knee_in_loading(m, coach) < 0.9 * knee_in_loading(m0, coach), (
        knee_in_loading(m, coach), knee_in_loading(m0, coach))
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.07, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


def test_constraint_4_s_slow_walks_bring_the_narrow_stretch_onset_in_after_the_strike(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 20: with the slow stretch onset up to 0.7 Hz, a foot laid flat that lands flat
    # (limp_left at VR 0.6) let the wide onset's roll go within the frame after its strike
    # (STRETCH_SLOW_RAMP, 1 ms) and its landing knee jerked: brought in over 0.03 s
    # (STRETCH_SLOW_RAMP_FLAT) the landing knee's third differences over its coach's in
    # frames 0..+2 of a landing fall 6,383 -> 3,418 m/s^3, the jitter 1.853 -> 1.742 times the
    # coach's and the pops 1.14 -> 0.99 (limp_left, 5 s, line, C4); constraint 3 and VR 1.4
    # are the same to the bit
    from freewalk.model.skeleton import JOINTS
    from freewalk.walking import plan

    def walks(vr: float, constraint: int = 4) -> tuple[Motion, Motion]:
        kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": "limp_left"}
        return (walk_clip(5.0, 60, constraint=constraint, **kw),
                walk_clip(5.0, 60, constraint=0, **kw))

    def knee_at_strike(m: Motion, coach: Motion) -> float:
        # (the landing knee's |third difference| less its coach's, m/s^3, summed over the
        # differences whose third frame is 0-2 frames after a strike, the mean over strikes)
        def d3(x: Motion) -> FloatArray:
            return np.asarray(np.linalg.norm(np.diff(x.pose.positions, n=3, axis=0), axis=-1)
                              * x.fps ** 3)
        ex = d3(m) - d3(coach)
        con = np.asarray(m.pose.contact, dtype=bool)
        return float(np.mean([ex[k - 1:k + 2, JOINTS.index(("Left", "Right")[s] + "Leg")].sum()
                              for k, s in zip(*np.nonzero(~con[:-1] & con[1:]), strict=True)
                              if m.fps <= k + 1 and k + 10 < m.frames]))

    (m, coach), c3, fast = walks(0.6), walks(0.6, 3)[0], walks(1.4)[0]
    monkeypatch.setattr(plan, "STRETCH_SLOW_RAMP_FLAT", plan.STRETCH_SLOW_RAMP)
    m0, c30, fast0 = walks(0.6)[0], walks(0.6, 3)[0], walks(1.4)[0]
    assert np.array_equal(c3.pose.positions, c30.pose.positions)
    assert np.array_equal(fast.pose.positions, fast0.pose.positions)
    assert knee_at_strike(m, coach) < 0.7 * knee_at_strike(m0, coach), (
        knee_at_strike(m, coach), knee_at_strike(m0, coach))
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.06, (s, s0)
    assert s.pop_ratio < s0.pop_ratio - 0.1, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


def test_the_slow_walks_release_returns_over_a_longer_span(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 20: between cycle frequencies of 0.55 and 0.8 Hz a released foot returns to its
    # coach over RELEASE_SPAN_SLOW (0.9) of its swing, not RELEASE_SPAN (0.6), its take-off
    # rate fading over RATE_SPAN_SLOW (0.18) of a cycle, not RATE_SPAN (0.1), blended out by
    # 1.0 Hz above and by 0.4 Hz below: the default gait at VR 1.0 (fc 0.86 Hz, 5 s, line, C3)
    # 1.418 -> 1.354 times its coach's jitter, pops 1.046 -> 0.960, its RMSE to the coach
    # 3.28 -> 3.47 deg (the price: the foot is off its coach longer); at VR 0.3 (0.38 Hz) and
    # 1.4 (1.06 Hz) the walk is as it was, to the bit
    from freewalk.walking import plan, plan_kernel

    # (the gate, hand-worked: 0 at and below 0.4 Hz, 1 from 0.55 to 0.8 Hz, 0 from 1.0 Hz,
    # a half at each band's middle, where a smootherstep is 1/2)
    consts = np.zeros(12)
    consts[4:10] = plan._release_spans(False)[:6]
    gate = [plan_kernel.release_share(plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc, consts)
            for fc in (0.3, 0.4, 0.475, 0.55, 0.7, 0.8, 0.9, 1.0, 1.3)]
    np.testing.assert_allclose(gate, [0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0], atol=1e-9)
    assert gate[0] == gate[-1] == 0.0

    s, s0, r, r0 = _gated_change(monkeypatch, 1.0, (0.3, 1.4), {
        "RELEASE_SPAN_SLOW": plan.RELEASE_SPAN, "RATE_SPAN_SLOW": plan.RATE_SPAN})
    assert s.jitter_ratio < s0.jitter_ratio - 0.04, (s, s0)
    # (the price: the foot is off its coach longer; within a margin under issue 4's 5 deg)
    assert r0.coach_rmse_deg < r.coach_rmse_deg <= 4.97, (r, r0)


def _descent_eases(flat: bool) -> list[float]:
    """The landed pivot's descent time (s) at cycle frequencies 0.3, 0.45, 0.5, 0.55, 0.62 and
    1.06 Hz, from the plan's pivot constants (constraint 4's where ``flat``)."""
    from freewalk.walking import plan, plan_kernel

    c = plan._pivot_values(flat)
    return [c[5] + c[12] * plan_kernel.slow_share(
        plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc, c[8], c[9], c[10], c[11])
        for fc in (0.3, 0.45, 0.5, 0.55, 0.62, 1.06)]


def test_the_slowest_walks_landed_pivot_comes_down_over_a_longer_ease(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 20: below a cycle frequency of 0.45 Hz the landed pivot comes down from the
    # swing's clearance over LAND_EASE_SLOW (0.3 s), not LAND_EASE (0.15 s), blended back by
    # 0.55 Hz: at VR 0.3 (fc 0.38 Hz) the 0.15 s descent stepped the target ankle's height
    # through the loading response and the landing knee followed it; default VR 0.3 (5 s,
    # line, C3) 1.668 -> 1.578 times its coach's jitter, largest jump 1.29 -> 1.08 deg, RMSE
    # 4.29 -> 4.30 deg; at VR 0.6 (0.62 Hz) and 1.4 the walk is as it was, to the bit
    from freewalk.walking import plan

    # (the descent's length, hand-worked from the paper's Ds% law: 0.3 s at and below
    # 0.45 Hz, 0.15 s from 0.55 Hz, their mean at 0.5 Hz, where a smootherstep is 1/2)
    ease = _descent_eases(False)
    np.testing.assert_allclose(ease, [0.3, 0.3, 0.225, 0.15, 0.15, 0.15], atol=1e-12)
    assert ease[-2] == ease[-1] == plan.LAND_EASE

    s, s0, r, r0 = _gated_change(monkeypatch, 0.3, (0.6, 1.4),
                                 {"LAND_EASE_SLOW": plan.LAND_EASE})
    assert s.jitter_ratio < s0.jitter_ratio - 0.05, (s, s0)
    assert r.coach_rmse_deg <= 4.97, (r, r0)


def test_the_middle_speeds_read_the_swing_s_lift_further_ahead(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: between cycle frequencies of 1.0 and 1.3 Hz the swing's clearance lift is
    # read ahead through a filter of LIFT_AHEAD_TIME_MID (0.05 s), not LIFT_AHEAD_TIME
    # (0.03 s), blended in from 0.8 Hz and out by 1.45 Hz: the longer read-ahead fills the
    # lift's dip at the swing's end as the coach's heel comes down onto its clearance; the
    # default gait at VR 1.4 (fc 1.06 Hz, 5 s, line, C3) 1.335 -> 1.323 times its coach's
    # jitter, pops 0.878 as before, RMSE 2.99 deg as before; at VR 0.6 (0.62 Hz) and 2.5
    # (1.48 Hz) the walk is as it was, to the bit
    from freewalk.walking import plan, targets_kernel

    # (the time constant, hand-worked: 0.03 s at and below 0.8 Hz and from 1.45 Hz,
    # LIFT_AHEAD_TIME_MID (0.05 s; 0.07 since session 22) from 1.0 to 1.3 Hz, their mean at
    # each band's middle, where a smootherstep is 1/2; the two feet of a walker alike)
    lo, mid = plan.LIFT_AHEAD_TIME, plan.LIFT_AHEAD_TIME_MID
    assert (lo, mid) == (0.03, 0.07)
    fcs = np.array([0.6, 0.9, 1.0, 1.15, 1.3, 1.375, 1.6])
    stance = (plan._STANCE_AT_REST - plan._STANCE_PER_FC * fcs)[None, :]
    rates = np.empty((1, 2 * fcs.size))
    targets_kernel.ahead_rates_rows(stance, plan.LIFT_AHEAD_TIME,
                                    np.array(plan._lift_ahead_gate()), rates)
    half = 0.5 * (lo + mid)
    np.testing.assert_allclose(1.0 / rates[0], np.repeat(
        [lo, half, mid, mid, mid, half, lo], 2), atol=1e-12)
    assert rates[0, 0] == rates[0, -1] == 1.0 / plan.LIFT_AHEAD_TIME

    s, s0, r, r0 = _gated_change(monkeypatch, 1.4, (0.6, 2.5),
                                 {"LIFT_AHEAD_TIME_MID": plan.LIFT_AHEAD_TIME})
    assert s.jitter_ratio < s0.jitter_ratio - 0.008, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)


def test_constraint_4_s_lowered_pelvis_is_followed_little_by_the_swing_gated_by_cycle_frequency(
        ) -> None:
    # session 21: under constraint 4 a swinging foot follows FLAT_SWING_LOW (0.9) less of a
    # lowered pelvis offset, in full from 0.8 to 1.1 Hz (fc read from the support's share as
    # the paper's law Ds% = 0.752 - 0.143 fc, 3.3, gives it), brought in by a smootherstep
    # from 0.65 Hz and out by 1.3 Hz: half-way (smootherstep(0.5) = 0.5) at 0.725 and 1.2 Hz;
    # a raised pelvis is followed as before, exactly
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.6, 0.64, 0.725, 0.8, 0.95, 1.1, 1.2, 1.31, 1.48])
    ch = cast(plan.Chunk, SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                                          contact=np.ones((fc.size, 2), dtype=bool)))
    gate = np.array([0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0])
    low = plan._flat_swing_follow(ch, np.full(fc.size, -0.004))
    np.testing.assert_allclose(low, -0.004 * (1.0 - 0.9 * gate), rtol=0.0, atol=1e-12)
    assert np.all(low[[0, 1, -2, -1]] == -0.004)  # (exactly, outside the gate)
    high = np.full(fc.size, 0.003)
    assert np.array_equal(plan._flat_swing_follow(ch, high), high)


def test_constraint_4_s_swinging_foot_stays_on_its_target_under_a_lowered_pelvis(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: constraint 4's flat trailing foot holds the pelvis 4-6 mm lower than
    # constraint 3's over the other leg's swing; the swinging foot followed it down, met its
    # clearance as its heel came down onto the floor and was lifted back within two to three
    # frames, and the landing knee jerked 6-12 frames before the strike. Default gait, VR 1.4,
    # 5 s, line, C4: the knees' third differences there 33,000 -> 13,500 m/s^3 (summed over
    # the strikes after 1.2 s), jitter 1.490 -> 1.391 times its coach's, RMSE 3.44 -> 3.54
    # deg; constraint 3, and constraint 4 at VR 0.6 and 2.5 (fc 0.62 / 1.48 Hz) to the bit
    from freewalk.walking import plan

    # (session 24: measured on the clearance's 1.2 mm maximum; widened by the pelvis follow's
    # push, CLEAR_PUSH_SOFTNESS, which takes part of the same clamp, the jitter 1.326 against
    # 1.381 without the lowered pelvis's share)
    monkeypatch.setattr(plan, "CLEAR_PUSH_SOFTNESS", 0.0)

    def knees_before_strikes(m: Motion) -> float:
        # (third differences whose third frame is 12..6 before each strike after 1.2 s)
        return _strike_thirds(m, ("Leg",), (-14, -7), (72, 0))

    def walks() -> tuple[Motion, Motion, Motion, Motion]:
        return (_line_walks(1.4, 4)[0], _line_walks(1.4, 3)[0], _line_walks(0.6, 4)[0],
                _line_walks(2.5, 4)[0])

    coach = _line_walks(1.4, 0)[1]
    m, m3, slow, fast = walks()
    monkeypatch.setattr(plan, "FLAT_SWING_LOW", 0.0)
    m0, m30, slow0, fast0 = walks()
    for a, b in ((m3, m30), (slow, slow0), (fast, fast0)):
        assert np.array_equal(a.pose.positions, b.pose.positions)
    assert knees_before_strikes(m) < 0.6 * knees_before_strikes(m0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.07, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.01, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    # (the price: the swinging knee bends from its coach's earlier; well within issue 4's 5)
    assert r0.coach_rmse_deg < r.coach_rmse_deg <= r0.coach_rmse_deg + 0.2, (r, r0)


def _tired_walks(vr: float, constraint: int, style: str | None = "tired"
                 ) -> tuple[Motion, Motion]:
    """:func:`_line_walks` of ``style`` (5 s, 60 fps, a line)."""
    kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": style}
    return (walk_clip(5.0, 60, constraint=constraint, **kw),
            walk_clip(5.0, 60, constraint=0, **kw))


def test_a_foot_landing_toes_down_comes_down_from_its_clearance_by_its_lowest_point(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: the swing clears a foot by its lowest point (SWING_LIFT) and the landing's
    # descent held its pivot there: tired at VR 0.3 lands toes down (its toes 2.4-4.4 mm
    # below its pivot, the shares' mean of its heel, ball and extremity), and the landing
    # foot stepped down by that much in the frame it landed, more than its coach's own. Held
    # up further by LAND_LOW (C4: LAND_LOW_FLAT) of that depth at the strike, eased out with
    # the descent, gated to the slowest walks (as LAND_EASE_SLOW): tired VR 0.3 (5 s, line)
    # C3 2.486 -> 2.098 times its coach's jitter, landing excess 1.33 -> 0.00 mm, pops 1.18
    # -> 1.02; C4 2.440 -> 2.063, 0.34 -> 0.00 mm. A foot landing on its heel (the default
    # gait) has none of it, and limp_left at VR 0.6 (outside the gate) is as it was, to the bit
    from freewalk.walking import plan, plan_kernel

    # (the depth, hand-worked: heel / base / ball / extremity at 10 / 8 / 4 / 2 mm over a
    # floor at 1 mm, the pivot half heel, half ball: its mean 6 mm over the floor, the
    # extremity 1 mm, 5 mm below it; the heel lowest and the pivot on it: 0)
    sites = np.zeros((4, 3))
    sites[:, 2] = [0.010, 0.008, 0.004, 0.002]
    ground = np.full(4, 0.001)
    assert plan_kernel._below_pivot(sites, ground, 0.5, 0.5, 0.0) == pytest.approx(0.005)
    sites[:, 2] = [0.002, 0.004, 0.008, 0.010]
    assert plan_kernel._below_pivot(sites, ground, 1.0, 0.0, 0.0) == 0.0

    keep = {(None, 0.3): _tired_walks(0.3, 3, None)[0],
            ("limp_left", 0.6): _tired_walks(0.6, 3, "limp_left")[0]}
    walks = {c: _tired_walks(0.3, c) for c in (3, 4)}
    monkeypatch.setattr(plan, "LAND_LOW", 0.0)
    monkeypatch.setattr(plan, "LAND_LOW_FLAT", 0.0)
    for (style, vr), w in keep.items():
        assert np.array_equal(w.pose.positions, _tired_walks(vr, 3, style)[0].pose.positions)
    for c, (m, coach) in walks.items():
        m0 = _tired_walks(0.3, c)[0]
        s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
        r, r0 = contact_measures(m), contact_measures(m0)
        assert s.landing_excess_mm <= min(0.05, s0.landing_excess_mm), (c, s, s0)
        assert s.jitter_ratio < s0.jitter_ratio - 0.3, (c, s, s0)
        assert s.pop_ratio <= s0.pop_ratio + 0.02, (c, s, s0)
        assert r.sliding_max_mm <= r0.sliding_max_mm + 0.02, (c, r, r0)
        assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (c, r, r0)


def test_a_foot_landing_toes_down_takes_its_stretched_roll_in_after_the_strike(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: the landing turn eases a landed foot's stretched-leg roll in over
    # LANDING_TURN (0.12 s) by a share that fades with the heel's share of the pivot at the
    # strike, over LANDING_TURN_HEEL: 0.25 before, and tired at VR 0.3, landing toes down
    # with 0.33-0.44 of its pivot on its heel, took the roll at once (its toes 3.5 mm further
    # down than its coach's in the frame it landed). Over 2.0: tired VR 0.3 (5 s, line, C3)
    # 2.225 -> 2.098 times its coach's jitter, landing excess 0.71 -> 0.00 mm; the default
    # gait, landing on its heel, as it was, to the bit
    from freewalk.walking import plan

    default = _tired_walks(0.3, 3, None)[0]
    m, coach = _tired_walks(0.3, 3)
    monkeypatch.setattr(plan, "LANDING_TURN_HEEL", 0.25)
    assert np.array_equal(default.pose.positions, _tired_walks(0.3, 3, None)[0].pose.positions)
    m0 = _tired_walks(0.3, 3)[0]
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.08, (s, s0)
    assert s.landing_excess_mm <= min(0.05, s0.landing_excess_mm), (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.02, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)


def _landing_speeds(m: Motion, side: int) -> tuple[float, float]:
    """The mean horizontal speed (m/s) of a foot's lowest support point over the frame
    before its strikes after the first second and over the frame after them: a foot that
    lands moving and stops in a frame has the first but not the second."""
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)[:, side]
    con = np.asarray(m.pose.contact, dtype=bool)[:, side]
    strikes = [f for f in np.nonzero(con[1:] & ~con[:-1])[0] + 1 if 60 <= f < m.frames - 1]
    low = [int(np.argmin(sites[f, :, 2])) for f in strikes]
    speed = [[float(np.linalg.norm(sites[f + a, k, :2] - sites[f + a - 1, k, :2])) * 60.0
              for f, k in zip(strikes, low, strict=True)] for a in (0, 1)]
    return float(np.mean(speed[0])), float(np.mean(speed[1]))


def test_a_foot_landing_on_the_move_glides_to_rest(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: limp_left's right foot (the leg it does not spare) touches down late in its
    # support, on its ball or toes, its coach foot still drifting back, and the held
    # pivot stopped it in a frame (the step in its velocity: a third of limp_left's excess at
    # VR 1.0, frames 0..+1 of those strikes). The pivot now glides on at the drift its coach
    # had over the first frame and comes to rest over LANDING_GLIDE (0.05 s): limp_left, VR
    # 1.0, 5 s, line, C3, its jitter and pops against the held pivot's, the foot's speed over
    # the strike's next frame that of the frame before, slides within their margins; C4 to
    # the bit (the lay-flat lands on its own)
    from freewalk.walking import plan

    # (the glide's span, hand-worked: LANDING_GLIDE_SLOW up to 0.7 Hz, LANDING_GLIDE from
    # 0.8 Hz, their mean at 0.75 Hz, where a smootherstep is 1/2)
    fcs = np.array([0.38, 0.7, 0.75, 0.8, 0.86])
    fast = plan._fast_share(plan._STANCE_AT_REST - plan._STANCE_PER_FC * fcs,
                            plan.LANDING_GLIDE_SLOW_FC)
    span = plan.LANDING_GLIDE_SLOW + (plan.LANDING_GLIDE - plan.LANDING_GLIDE_SLOW) * fast
    np.testing.assert_allclose(span, [0.065, 0.065, 0.0575, 0.05, 0.05], atol=1e-12)

    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "style": "limp_left"}
    coach = walk_clip(5.0, 60, constraint=0, **kw)
    # (constraint 4 without session 25's own glides, FLAT_GLIDE_FC and FLAT_GLIDE_TOE: their
    # test is test_constraint_4_s_forefoot_strike_glides_to_rest_as_constraint_3_s and the
    # one after it)
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)
    monkeypatch.setattr(plan, "FLAT_GLIDE_TOE", False)
    m, m4 = (walk_clip(5.0, 60, constraint=c, **kw) for c in (3, 4))
    monkeypatch.setattr(plan, "LANDING_GLIDE", 0.0)
    m0, m40 = (walk_clip(5.0, 60, constraint=c, **kw) for c in (3, 4))
    assert np.array_equal(m4.pose.positions, m40.pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.12, (s, s0)
    assert s.pop_ratio < s0.pop_ratio - 0.5, (s, s0)
    # (the right foot's lowest point moves 0.90 m/s in the strike's frame; held, 0.002 m/s
    # in the next; gliding, 0.73)
    before, after = _landing_speeds(m, 1)
    before0, after0 = _landing_speeds(m0, 1)
    assert before > 0.5 and before0 > 0.5, (before, before0)
    assert after0 < 0.2 * before0 and after > 0.6 * before, (before0, after0, before, after)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


def _landed_ankle_jerk(m: Motion, after: int = 60) -> float:
    """The landing ankle's height: its mean |third difference| (m/s^3, at 60 fps) over
    frames +1..+5 after each strike past frame ``after``, each third difference labelled by
    its third frame (the heel's hand-over to the ball)."""
    from freewalk.model.skeleton import JOINTS

    ankles = [JOINTS.index("LeftFoot"), JOINTS.index("RightFoot")]
    z = np.asarray(m.pose.positions)[:, ankles, 2]
    d3 = np.abs(np.diff(z, n=3, axis=0)) * 60.0 ** 3
    con = np.asarray(m.pose.contact, dtype=bool)
    k, side = np.nonzero(con[1:] & ~con[:-1])
    values = [d3[f + o - 2, s] for f, s in zip(k + 1, side, strict=True)
              if after < f < len(z) - 8 for o in range(1, 6)]
    return float(np.mean(values))


def test_the_slowest_walks_heel_hands_over_to_the_ball_smoothly(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: below 0.45 Hz (LAND_EASE_SLOW_FC) a foot that struck the floor toes up
    # opens the stretch's gate on its heel's share no faster than its pivot comes down
    # (STRETCH_HEEL_PITCH), and the heel keeps more of its own lift as the pivot hands over
    # to the ball (LAND_HEEL_SLOW 0.9, LAND_HEEL_ROUNDING_SLOW 2 mm, over LAND_EASE_SLOW):
    # at VR 0.3 the heel's two-frame hold handed the pivot over to a ball held at its coach's
    # height while the stretch's softplus-tail roll came in, and the target ankle rose 1.2 mm
    # and fell back over five frames. Default VR 0.3, 5 s, line, C3: the landing ankle's
    # third differences over frames +1..+5 after a strike 88 -> 19 m/s^3 (its coach's 2.5),
    # jitter 1.563 -> 1.449 times its coach's, RMSE 4.30 -> 4.31 deg; VR 0.6 and 1.4 the
    # same to the bit
    import math

    from freewalk.walking import plan, plan_kernel

    # (the gate hand-worked: half-way through the descent a smootherstep is 1/2, so the
    # heel's share the stretch reads is 1 - (1 - heel) sqrt(1/2); a strike at half the pitch
    # takes smootherstep(1/2) = 1/2 of the hold-back; a flat strike or a fast walk, none)
    heel, ease = 0.6, 0.3
    assert plan_kernel._stretch_heel(heel, 1.0, 0.1, 0.05, 0.15, ease) == pytest.approx(
        1.0 - 0.4 * math.sqrt(0.5), abs=1e-12)
    assert plan_kernel._stretch_heel(heel, 1.0, 0.025, 0.05, 0.0, ease) == pytest.approx(
        1.0 - 0.4 * 0.5, abs=1e-12)
    assert plan_kernel._stretch_heel(heel, 1.0, 0.1, 0.05, ease, ease) == heel
    assert plan_kernel._stretch_heel(heel, 1.0, -0.01, 0.05, 0.0, ease) == heel
    assert plan_kernel._stretch_heel(heel, 0.0, 0.1, 0.05, 0.0, ease) == heel

    m, coach = _line_walks(0.3)
    outside = [_line_walks(v)[0] for v in (0.6, 1.4)]
    monkeypatch.setattr(plan, "STRETCH_HEEL_PITCH", 0.0)
    monkeypatch.setattr(plan, "LAND_HEEL_SLOW", plan.LAND_HEEL)
    monkeypatch.setattr(plan, "LAND_HEEL_ROUNDING_SLOW", plan.LAND_HEEL_ROUNDING)
    m0 = _line_walks(0.3)[0]
    for v, w in zip((0.6, 1.4), outside, strict=True):
        assert np.array_equal(w.pose.positions, _line_walks(v)[0].pose.positions), v
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    jerk, jerk0, jerk_c = _landed_ankle_jerk(m), _landed_ankle_jerk(m0), _landed_ankle_jerk(coach)
    assert jerk < 0.4 * jerk0, (jerk, jerk0, jerk_c)
    assert s.jitter_ratio < s0.jitter_ratio - 0.05, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.02, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.05, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)
    # (the heel's larger share of its lift holds it up a little longer: the largest slide
    # 0.03 -> 0.14 mm, far within issue 4's 2 mm)
    assert r.sliding_max_mm <= 0.2 and r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def _strike_step_mm(m: Motion, after: int = 60) -> float:
    """The mean |second difference| (mm) of each landing foot's lowest support point's height
    at its strike frame (the frames -1, 0, +1 about it; strikes after ``after`` frames): how
    much the foot's vertical speed changes as it lands."""
    sites = np.asarray(m.pose.sites).reshape(m.frames, 2, 4, 3)
    z = np.min(sites[..., 2], axis=-1)
    con = np.asarray(m.pose.contact, dtype=bool)
    k, side = np.nonzero(con[1:] & ~con[:-1])
    steps = [abs(z[f + 1, s] - 2.0 * z[f, s] + z[f - 1, s]) * 1e3
             for f, s in zip(k + 1, side, strict=True) if after < f < m.frames - 2]
    return float(np.mean(steps))


def test_the_slow_walks_landing_starts_where_the_swing_left_the_foot(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 21: the swing's last frames hold the foot's lowest point at the clearance's
    # softplus of a lowered pelvis's follow, 0.55 mm above SWING_LIFT at VR 0.3, while the
    # landing's descent started at its own smooth maximum, 0.28 mm above it: the foot stepped
    # down 0.28 mm in its strike frame after coming in level. LAND_MATCH starts the descent
    # at the swing's last height (gated below LAND_MATCH_FC, and by the strike's pitch).
    # Default VR 0.3, 5 s, line, C3: the lowest point's second difference at the strike
    # 0.22 -> 0.07 mm (the 0.28 mm step less the softplus's own bend); jitter 1.45 -> 1.41
    # times its coach's; VR 1.0 and 2.5 the same to the bit
    from freewalk.walking import plan

    m = _line_walks(0.3)[0]
    s, s0, r, r0 = _gated_change(monkeypatch, 0.3, (1.0, 2.5), {"LAND_MATCH": False})
    assert not plan.LAND_MATCH
    step, step0 = _strike_step_mm(m), _strike_step_mm(_line_walks(0.3)[0])
    assert step0 > 0.15 and step < 0.4 * step0, (step, step0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.02, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.01, (r, r0)


def _first_landing(m: Motion, side: int) -> int:
    """The first frame in which foot ``side`` (0 left, 1 right) is in contact after a frame
    out of it."""
    c = np.asarray(m.pose.contact, dtype=bool)[:, side]
    return int(np.nonzero(c[1:] & ~c[:-1])[0][0]) + 1


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_a_foot_that_begins_the_walk_in_its_swing_lands_from_its_clearance(stepped: bool) -> None:
    # session 22: brisk at VR 1.0-1.8 (and limp_left at 0.6-1.8) begins its walk with the
    # right foot in its swing. The pivot's `swung` counted only a contact left, so that foot's
    # first contact was taken for a standing foot's: the landing's descent did not hold its
    # pivot at SWING_LIFT and the heel dropped from its clearance (6.8 mm) to 0.7 mm over the
    # floor in its strike's frame, 6.3 mm against its coach's 2.9 (landing excess 3.4 mm, the
    # knee's correction 4.7 deg in that frame). Brisk VR 1.0, line, C3, 8 s: landing excess
    # 3.43 -> 0.00 mm, largest jump 4.74 -> 2.31 deg, jitter 1.371 -> 1.373, RMSE 3.28 ->
    # 3.29; the later landings, and the walks that begin on both feet, to the bit
    from freewalk.walking import plan

    m, coach = _stepped("brisk", 1.0, 1.2) if stepped else _clips("brisk", 1.0, 1.2)
    contact = np.asarray(m.pose.contact, dtype=bool)
    assert contact[0, 0] and not contact[0, 1]  # the case: the right foot in the air
    k = _first_landing(m, 1)
    sites = m.pose.sites.reshape(m.frames, 2, 4, 3)
    low = sites[:, 1, :, 2].min(axis=-1)
    # it comes down from the swing's clearance, as every later landing does (6.2 mm)
    assert low[k] > plan.SWING_LIFT - 0.0005, (k, low[k - 2:k + 3])
    assert smoothness_measures(m, coach).landing_excess_mm <= 0.05
    dq = _leg_angles(m) - m.pose.coach
    assert np.degrees(np.abs(np.diff(dq[k - 2:k + 3], axis=0)).max()) < 3.0
    # the left foot stood when the walk began: its first contact is no landing, it stays
    # on the floor (not held up at the clearance)
    assert sites[0, 0, :, 2].min() < 0.002


def _landing_knee_rate(m: Motion, after: int = 30) -> float:
    """The largest change between two frames (deg) of a leg's knee correction (corrected -
    coach) within the three frames before each heel strike and the strike frame (after
    ``after`` frames): how fast the correction comes in as a swinging heel meets its
    clearance."""
    q = np.degrees(_leg_angles(m) - np.asarray(m.pose.coach))[..., 3]
    rate = np.abs(np.diff(q, axis=0))  # rate[k]: frame k -> k + 1
    con = np.asarray(m.pose.contact, dtype=bool)
    k, side = np.nonzero(con[1:] & ~con[:-1])
    return max(float(rate[f - 3:f + 1, s].max()) for f, s in zip(k, side, strict=True)
               if f > after)


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_a_landing_heel_reads_ahead_of_the_landings_hold(monkeypatch: pytest.MonkeyPatch,
                                                         stepped: bool) -> None:
    # session 22 (issue 10, the correction's jumps): the swing's read-ahead (plan._ahead)
    # sees the landed foot's hold of its heel above its sinking coach's over the contact's
    # first LAND_AHEAD_SPAN (0.1 s; 0.05 before), so the swinging heel's lift to its
    # clearance comes in over more frames before the strike. limp_left on a line at VR 1.4,
    # 5 s, C3, clip and stepped walker alike (with LIFT_AHEAD_TIME_MID 0.07, the next test):
    # the landing knee's correction changed by 0.96 / 5.12 / 4.20 / 2.53 deg a frame at
    # S-4..S-1, with it 1.61 / 2.93 / 3.71 / 2.60 (the walk's largest change of any leg angle's
    # correction 5.12 -> 3.71), jitter 1.347 -> 1.330 times its coach's, pops 1.15 -> 1.05,
    # RMSE 2.81 -> 2.80 deg (with both session 22 constants at their old values: 5.25 deg,
    # 1.347, 1.22)
    from freewalk.walking import plan

    def walks() -> tuple[Motion, Motion]:
        if stepped:
            sty = replace(load_style("limp_left"), motor={})
            return (record(Walker(vr=1.4, style=sty, constraint=3), 5.0),
                    record(Walker(vr=1.4, style=sty, constraint=0), 5.0))
        kw: dict[str, Any] = {"vr": parse_schedule(1.4), "style": "limp_left"}
        return walk_clip(5.0, 60, constraint=3, **kw), walk_clip(5.0, 60, constraint=0, **kw)

    m, coach = walks()
    monkeypatch.setattr(plan, "LAND_AHEAD_SPAN", 0.05)
    m0 = walks()[0]
    rate, rate0 = _landing_knee_rate(m), _landing_knee_rate(m0)
    assert rate0 > 5.0 and rate < 4.2, (rate, rate0)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 1.0, (r, r0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio <= s0.jitter_ratio, (s, s0)
    _others_held(s, s0, r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


def test_the_middle_speeds_read_the_landing_further_ahead(monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    # session 22: the middle speeds' read-ahead filter (LIFT_AHEAD_TIME_MID) 0.07 s, 0.05
    # before: with the landing's hold read over LAND_AHEAD_SPAN (the test above) the longer
    # filter spreads the swinging heel's slowing further. limp_left on a line at VR 1.4, 5 s,
    # C3: the landing knee's correction's largest rate 3.97 -> 3.71 deg a frame, jitter 1.332
    # -> 1.330 times its coach's, pops, slides and RMSE as before; VR 2.5 (outside the band)
    # the same to the bit
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(1.4), "style": "limp_left"}
    fast: dict[str, Any] = {"vr": parse_schedule(2.5), "style": "limp_left"}
    m, coach = walk_clip(5.0, 60, constraint=3, **kw), walk_clip(5.0, 60, constraint=0, **kw)
    outside = walk_clip(3.0, 60, constraint=3, **fast)
    monkeypatch.setattr(plan, "LIFT_AHEAD_TIME_MID", 0.05)
    m0 = walk_clip(5.0, 60, constraint=3, **kw)
    assert np.array_equal(outside.pose.positions,
                          walk_clip(3.0, 60, constraint=3, **fast).pose.positions)
    rate, rate0 = _landing_knee_rate(m), _landing_knee_rate(m0)
    assert rate < rate0 - 0.15, (rate, rate0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio <= s0.jitter_ratio + 0.002, (s, s0)
    _others_held(s, s0, r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_a_foot_riding_a_raised_pelvis_lands_where_its_swing_left_it(
        monkeypatch: pytest.MonkeyPatch, stepped: bool) -> None:
    # session 22: LAND_MATCH (the landing starts where the swing left the foot) also where the
    # foot rides a raised pelvis, its follow's lift over LAND_MATCH_RAISED (20-30 mm), at any
    # speed: sneaking on circle:2 at VR 1.8 lands its foot 30 mm over its coach's, and the
    # swing's read-ahead of the landing (LAND_AHEAD_SPAN 0.1 s) lifted it more in its last
    # frames than the follow the landing carries: it stepped down in its landing frame. 4 s,
    # C3, clip and stepped walker: landing excess 0.74 -> 0.02 mm, jitter 1.400 -> 1.351 times
    # its coach's (stepped 1.408 -> 1.358), RMSE +0.003 deg; the neutral style at VR 1.4, whose
    # follow stays under 20 mm, the same to the bit
    from freewalk.walking import plan

    def walks(style: str, vr: float, path: Path, c: int) -> Motion:
        if stepped:
            return record(Walker(vr=vr, path=path, style=replace(load_style(style), motor={}),
                                 constraint=c), 4.0)
        return walk_clip(4.0, 60, constraint=c, vr=parse_schedule(vr), style=style, path=path)

    circle = Path.circle(2.0)
    m, coach = walks("sneaking", 1.8, circle, 3), walks("sneaking", 1.8, circle, 0)
    outside = walks("neutral", 1.4, Path.line(), 3)
    monkeypatch.setattr(plan, "LAND_MATCH_RAISED", None)
    m0 = walks("sneaking", 1.8, circle, 3)
    assert np.array_equal(outside.pose.positions,
                          walks("neutral", 1.4, Path.line(), 3).pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s0.landing_excess_mm > 0.5 and s.landing_excess_mm < 0.1, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.02, (s, s0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)


def _standing_pitch_step_deg(m: Motion, after: int = 60) -> float:
    """The mean |second difference| (degrees) of the standing foot's sole pitch (heel over
    toes' extremity) in each frame the other foot strikes the floor (strikes after ``after``
    frames, while the standing foot is on the floor)."""
    sites = np.asarray(m.pose.sites).reshape(m.frames, 2, 4, 3)
    sole = sites[..., 0, :] - sites[..., 3, :]
    pitch = np.degrees(np.arctan2(sole[..., 2], np.linalg.norm(sole[..., :2], axis=-1)))
    con = np.asarray(m.pose.contact, dtype=bool)
    k, side = np.nonzero(con[1:] & ~con[:-1])
    steps = [abs(pitch[f, 1 - s] - 2.0 * pitch[f - 1, 1 - s] + pitch[f - 2, 1 - s])
             for f, s in zip(k + 1, side, strict=True)
             if after < f < m.frames - 2 and con[f, 1 - s]]
    return float(np.mean(steps))


def test_the_slow_walks_standing_foot_keeps_its_turn_as_the_other_foot_lands(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 22: the pelvis's expected rise (FLATTEN_PELVIS of the feet's mean lift, which
    # bounds the standing foot's turn towards flat and raises the hip of its shank's share)
    # read each foot's lift at its pivot; a swinging foot's pivot shares are the let-go's
    # (its toes' extremity), and at its strike they change in one frame (to the heel, or the
    # landing's blend), so its lift, the rise and the standing foot's pitch stepped in the
    # frame the other foot landed. RISE_LOW reads the lowest point's lift in the swing and
    # eases it to the pivot's over the landing (below RISE_LOW_FC). Default VR 0.3, 5 s,
    # line, C3: that step 0.065 -> 0.012 deg (its coach's 0.019); jitter 1.393 -> 1.347
    # times its coach's; VR 1.0 and 2.5 the same to the bit
    m = _line_walks(0.3)[0]
    s, s0, r, r0 = _gated_change(monkeypatch, 0.3, (1.0, 2.5), {"RISE_LOW": 0.0})
    step, step0 = _standing_pitch_step_deg(m), _standing_pitch_step_deg(_line_walks(0.3)[0])
    assert step0 > 0.04 and step < 0.3 * step0, (step, step0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.01, (r, r0)


def test_constraint_4_s_heel_strike_hand_over_by_time_comes_to_a_level_by_cycle_frequency(
        ) -> None:
    # session 22: the share of a heel strike's landing-side weight taken by the contact's time
    # alone is FLAT_HAND_TIMED (0.8) times a smootherstep of the coach's pitch at the strike over
    # FLAT_EASE_PITCH (0.2 rad): half at 0.1 rad, none for a foot landing toes down; that weight
    # comes to 1 below 1.25 Hz, to FLAT_HAND_FAST_LEVEL (0.5) from 1.45 Hz, by a smootherstep of
    # fc between (fc read from the support's share as the paper's law Ds% = 0.752 - 0.143 fc,
    # 3.3, gives it): 0.75 at 1.35 Hz
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    strike = np.array([[0.25, 0.1], [0.3, -0.05], [0.2, 0.0], [0.05, 0.15]])
    u = np.array([[1.0, 0.5], [1.0, 0.0], [1.0, 0.0], [0.25, 0.75]])
    np.testing.assert_allclose(plan._flat_hand_timed(strike),
                               0.8 * u * u * u * (10 - 15 * u + 6 * u * u), rtol=0.0, atol=1e-12)
    fc = np.array([0.4, 0.86, 1.06, 1.24, 1.35, 1.46, 1.48])
    ch = cast(plan.Chunk, SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc)))
    level = plan._flat_hand_level(ch)[:, 0]
    assert np.all(level[:4] == 1.0)  # (exactly: the weight's bits as by the time alone)
    np.testing.assert_allclose(level[4:], [0.75, 0.5, 0.5], rtol=0.0, atol=1e-9)


def test_constraint_4_hands_a_heel_strike_to_the_flat_foot_over_the_whole_ease(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 22: after a heel strike constraint 4's landing-side weight stayed near 0 for two
    # frames (the pitch the foot keeps above its band) and then rose within three (0.01, 0.39,
    # 0.79 at frames +2..+4, default gait at VR 1.4), so the hand-over from constraint 3's
    # placement to the flat one was packed into the FLAT_HAND ease's last frames. Taken by the
    # ease alone (FLAT_HAND_TIMED) it spreads over all six. Proud, VR 1.0, 5 s, line: the
    # landing leg's third differences over frames 0..+7 after each strike fall, and the jitter;
    # its roll keeps the weight by the pitch (with the time's weight sneaking on circle:2 at VR
    # 1.0 was levelled 7 deg within 0.1 s: the correction's largest change a frame 2.87 -> 4.28
    # deg; with the kept change 2.27). Constraint 3 to the bit. At VR 2.5 (default, 5 s, line)
    # the weight by time comes to 0.5 without the dip of the weight by the pitch: jitter 1.550
    # -> 1.491 times its coach's, RMSE 4.65 deg, within issue 4's 5
    from freewalk.walking import plan

    # (session 25: measured on a foot held where it struck; with constraint 4's landing glide,
    # FLAT_GLIDE_FC, the ease by time changes the correction's largest change a frame by
    # 0.001 deg (3.036 -> 3.034) instead of lowering it)
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)

    def landing_legs(m: Motion) -> float:
        return _strike_thirds(m, ("Leg", "Foot", "ToeBase"), (-2, 6), (60, 10))

    def walks() -> tuple[Motion, Motion, Motion, Motion]:
        kw: dict[str, Any] = {"vr": parse_schedule(1.0), "style": "proud"}
        sneak: dict[str, Any] = {"vr": parse_schedule(1.0), "style": "sneaking",
                                 "path": Path.circle(2.0)}
        return (walk_clip(5.0, 60, constraint=4, **kw), walk_clip(5.0, 60, constraint=3, **kw),
                walk_clip(5.0, 60, constraint=4, **sneak), _line_walks(2.5, 4)[0])

    kw0: dict[str, Any] = {"vr": parse_schedule(1.0), "style": "proud"}
    coach = walk_clip(5.0, 60, constraint=0, **kw0)
    m, m3, sneak, fast = walks()
    monkeypatch.setattr(plan, "FLAT_HAND_TIMED", 0.0)
    m0, m30, sneak0, fast0 = walks()
    assert np.array_equal(m3.pose.positions, m30.pose.positions)
    fast_coach = _line_walks(2.5, 0)[0]
    f, f0 = smoothness_measures(fast, fast_coach), smoothness_measures(fast0, fast_coach)
    assert f.jitter_ratio < f0.jitter_ratio - 0.03, (f, f0)
    assert contact_measures(fast).coach_rmse_deg < 5.0
    legs, legs0 = landing_legs(m), landing_legs(m0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    # (86,300 against 100,600 m/s^3; jitter 1.404 against 1.464 times its coach's; the
    # correction's largest change a frame 3.13 against 3.37 deg; with session 23's turn point
    # handed from heel to ball over FLAT_TURN_SOFTNESS both arms' largest changes are lower and
    # closer, 3.16 against 3.22 deg, so that bound is no longer 0.2 deg)
    assert legs < 0.9 * legs0, (legs, legs0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.04, (s, s0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.05, (r, r0)
    assert s.pop_ratio <= s0.pop_ratio + 0.01, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.01, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.01, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)
    q, q0 = contact_measures(sneak), contact_measures(sneak0)
    assert q.correction_jump_deg < min(3.0, q0.correction_jump_deg), (q, q0)


def _strike_thirds(m: Motion, names: tuple[str, ...], window: tuple[int, int],
                   within: tuple[int, int]) -> float:
    """The summed |third difference| (m/s^3 at 60 fps) of each leg's joints ``names`` (e.g.
    "Leg" for the knee) over the frames ``window`` about each of its strikes k (third
    differences k + window[0] to k + window[1] - 1), for the strikes from frame within[0] to
    within[1] frames before the walk's end."""
    from freewalk.model.skeleton import JOINTS

    p, contact = m.pose.positions, np.asarray(m.pose.contact, dtype=bool)
    total = 0.0
    for side, leg in enumerate(("Left", "Right")):
        joints = [JOINTS.index(leg + n) for n in names]
        third = np.linalg.norm(np.diff(p[:, joints], n=3, axis=0), axis=-1).sum(axis=-1)
        for k in np.nonzero(contact[1:, side] & ~contact[:-1, side])[0] + 1:
            if within[0] <= k < m.frames - within[1]:
                total += float(third[k + window[0]:k + window[1]].sum()) * 60.0 ** 3
    return total


def _others_held(s: Any, s0: Any, r: Any, r0: Any) -> None:
    """A change's with (s, r) and without (s0, r0) measures: its pops, landing excess, largest
    slide and penetration no worse than without it, within what the bench prints."""
    assert s.pop_ratio <= s0.pop_ratio + 0.02, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.05, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)


def test_constraint_4_s_turn_point_goes_from_heel_to_ball_over_a_band_once_landed() -> None:
    # session 23: the heel's share of the point a foot on the floor turns about is the logistic
    # function of its coach's pitch over a softness that comes in from FLAT_SOFTNESS (0.005 rad)
    # at the strike to FLAT_TURN_SOFTNESS (0.05 rad) from FLAT_TURN_TIME (0.07 s) of the contact
    # on, by a smootherstep of the contact's time (halfway at 0.035 s: 0.0275 rad)
    from freewalk.walking import plan

    pitch = np.array([[0.2, 0.02], [0.0, -0.01], [-0.05, 0.1]])
    since = np.array([[0.0, 0.0], [0.035, 0.035], [0.5, 0.07]])
    soft = np.array([[0.005, 0.005], [0.0275, 0.0275], [0.05, 0.05]])
    np.testing.assert_allclose(plan._flat_turn_heel(pitch, since),
                               1.0 / (1.0 + np.exp(-pitch / soft)), rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(plan._flat_turn_heel(np.array([0.0, 0.05]), np.array([1.0, 1.0])),
                               [0.5, 1.0 / (1.0 + np.exp(-1.0))], rtol=0.0, atol=1e-12)


def test_constraint_4_s_let_go_turns_the_foot_from_heel_to_ball_over_several_frames(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 23: at the heel's rise the coach's pitch crosses 0 as the lay-flat lets the foot go
    # to constraint 3's pitches; over FLAT_SOFTNESS the point the foot turns about went from heel
    # to ball within a frame or two, and the stance knee followed. Default gait, VR 2.5, 5 s,
    # line, constraint 4, against the sharp switch (FLAT_TURN_SOFTNESS = FLAT_SOFTNESS): the
    # knee's third differences over frames +8..+23 after each strike (the let-go) 179,800 ->
    # 130,900 m/s^3, jitter 1.491 -> 1.372 times its coach's, the correction's largest change a
    # frame 5.52 -> 4.79 deg, RMSE 4.66 -> 4.59 deg. The softness comes in after the strike: tired
    # at VR 0.6 (its toes land 0.03-0.09 rad up) turned part way about its ball in the air when
    # soft from the strike (FLAT_TURN_TIME = 0: landing excess 1.06 mm, jitter 1.711), not with it
    # (0.00 mm, 1.426; 1.484 with the sharp switch). Constraint 3 to the bit
    from freewalk.walking import plan

    # (session 24: measured against the heel-rising edge it was built on; with the fastest
    # walks' narrower edge, FLAT_LEAVE_FAST, the foot is let go nearer its coach's heel and the
    # soft turn gains less: 1.359 -> 1.306)
    monkeypatch.setattr(plan, "FLAT_LEAVE_FAST", plan.FLAT_LEAVE)

    def walks() -> tuple[Motion, Motion, Motion]:
        kw: dict[str, Any] = {"vr": parse_schedule(0.6), "style": "tired"}
        return (_line_walks(2.5, 4)[0], walk_clip(5.0, 60, constraint=4, **kw),
                _line_walks(2.5, 3)[0])

    fast, tired, m3 = walks()
    coach = _line_walks(2.5, 0)[0]
    tired_coach = walk_clip(5.0, 60, constraint=0, vr=parse_schedule(0.6), style="tired")
    with monkeypatch.context() as mp:
        mp.setattr(plan, "FLAT_TURN_TIME", 0.0)
        tired_soon = walk_clip(5.0, 60, constraint=4, vr=parse_schedule(0.6), style="tired")
    monkeypatch.setattr(plan, "FLAT_TURN_SOFTNESS", plan.FLAT_SOFTNESS)
    fast0, tired0, m30 = walks()
    assert np.array_equal(m3.pose.positions, m30.pose.positions)
    knee, knee0 = (_strike_thirds(m, ("Leg",), (8, 24), (60, 30)) for m in (fast, fast0))
    assert knee < 0.85 * knee0, (knee, knee0)
    s, s0 = smoothness_measures(fast, coach), smoothness_measures(fast0, coach)
    r, r0 = contact_measures(fast), contact_measures(fast0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.08, (s, s0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.4, (r, r0)
    assert r.coach_rmse_deg < min(5.0, r0.coach_rmse_deg), (r, r0)
    _others_held(s, s0, r, r0)
    t, t0, t_soon = (smoothness_measures(m, tired_coach) for m in (tired, tired0, tired_soon))
    assert t.landing_excess_mm <= t0.landing_excess_mm + 0.01, (t, t0)
    assert t.landing_excess_mm < t_soon.landing_excess_mm - 0.5, (t, t_soon)
    assert t.jitter_ratio < min(t0.jitter_ratio, t_soon.jitter_ratio), (t, t0, t_soon)

def test_the_pelvis_rises_through_a_slower_filter_at_the_middle_speeds(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 23: at VR 0.6-1.4 the knees are 62-89 % of the corrected walk's jitter over its
    # coach's and the 13 joints on the pelvis 8-25 %; the pelvis offset's third differences
    # are largest in the loading response and the push-off, where a leg's need for the
    # pelvis down falls and the offset rises after it through DZ_RISE_TIME's 0.03 s. Between
    # about 0.55 and 1.1 Hz it rises through 0.05 s (DZ_RISE_TIME_MID). Default gait, 5 s,
    # line, C3: VR 0.6's jitter 1.223 against 1.277 times its coach's, the Hips' third
    # differences over their coach's 1.60 against 3.19 m/s^3; RMSE to the coach 3.93 against
    # 3.62 deg (the pelvis lower a little longer); VR 0.3 and 2.5 (outside the band) and the
    # bumpy ramp (constraint 5: its RMSE at VR 1.8 went 4.94 -> 5.03 deg) the same to the bit
    from freewalk.model.skeleton import JOINTS
    from freewalk.walking import plan

    def pelvis_thirds(m: Motion) -> float:
        hips = m.pose.positions[60:, JOINTS.index("Hips")]
        return float(np.linalg.norm(np.diff(hips, n=3, axis=0), axis=-1).mean()) * 60.0 ** 3

    def bumpy() -> FloatArray:
        kw: dict[str, Any] = {"vr": parse_schedule(1.4), "floor": ramp_and_bumps()}
        return walk_clip(2.0, 60, constraint=5, **kw).pose.positions

    m, coach = _line_walks(0.6)
    field = bumpy()
    off = {"DZ_RISE_TIME_MID": plan.DZ_RISE_TIME}
    s, s0, r, r0 = _gated_change(monkeypatch, 0.6, (0.3, 2.5), off)
    assert np.array_equal(field, bumpy())  # (not on a height field)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    assert r.coach_rmse_deg < min(5.0, r0.coach_rmse_deg + 0.4), (r, r0)
    assert r.correction_jump_deg < 3.0, r
    m0 = _line_walks(0.6)[0]  # (without: _gated_change left the constant patched)
    excess, excess0 = (pelvis_thirds(x) - pelvis_thirds(coach) for x in (m, m0))
    assert excess < 0.8 * excess0, (excess, excess0)

def _take_off_knee_rate(m: Motion, after: int = 30) -> float:
    """The largest change between two frames (deg) of a leg's knee correction (corrected -
    coach) over the last four frames of each contact and into the first swing frame (contacts
    ending after ``after`` frames): how fast the correction moves as the held toes leave."""
    q = np.degrees(_leg_angles(m) - np.asarray(m.pose.coach))[..., 3]
    rate = np.abs(np.diff(q, axis=0))  # rate[k]: frame k -> k + 1
    con = np.asarray(m.pose.contact, dtype=bool)
    k, side = np.nonzero(con[:-1] & ~con[1:])  # k: the contact's last frame
    return max(float(rate[f - 3:f + 1, s].max()) for f, s in zip(k, side, strict=True)
               if f > after)


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_a_held_foot_rolls_over_its_toes_ahead_of_the_take_off(monkeypatch: pytest.MonkeyPatch,
                                                               stepped: bool) -> None:
    # session 23 (issue 10, the take-off's jump): in the contact's last frames the coach's toes'
    # extremity, sunk under the floor, starts forward while the held one stays 7-9 cm behind
    # it; the leg lengthened against its coach's and the knee's correction changed by 4 deg in
    # the last contact frame. Rolled further over its held toes (plan.TOES_ROLL, 0.15 rad at
    # the top of a smootherstep over 0.15 s either side of the support state's end, cut at
    # the take-off) the ankle comes forward and up about them. proud on circle:2 at VR 1.8,
    # 5 s, C3, clip and stepped walker alike: the knee correction's largest rate about the
    # take-offs 3.99 -> 3.42 deg a frame (the walk's largest jump the same), jitter 1.181 ->
    # 1.168 times its coach's, pops 1.079 -> 1.055, RMSE 3.38 -> 3.31 deg, slides as before;
    # the neutral style on a line, 2.61 -> 1.86, jump 2.99 -> 2.66 deg
    from freewalk.walking import plan

    # (session 24: the jitter measured on the clearance's 1.2 mm maximum; widened by the pelvis
    # follow's push, CLEAR_PUSH_SOFTNESS, proud's 1.149 against 1.153 without the roll, 1.151
    # against 1.153 stepped: the widened clearance takes most of the roll's gain in jitter
    # first, not its rates)
    monkeypatch.setattr(plan, "CLEAR_PUSH_SOFTNESS", 0.0)

    def walks(style: str, path: Path, c: int) -> Motion:
        if stepped:
            return record(Walker(vr=1.8, path=path, style=replace(load_style(style), motor={}),
                                 constraint=c), 5.0)
        return walk_clip(5.0, 60, constraint=c, vr=parse_schedule(1.8), style=style, path=path)

    circle, line = Path.circle(2.0), Path.line()
    m, coach = walks("proud", circle, 3), walks("proud", circle, 0)
    neutral = walks("neutral", line, 3)
    monkeypatch.setattr(plan, "TOES_ROLL", 0.0)
    m0, neutral0 = walks("proud", circle, 3), walks("neutral", line, 3)
    rate, rate0 = _take_off_knee_rate(m), _take_off_knee_rate(m0)
    # (session 25: 3.8 -> 3.7 and 2.95 -> 2.9 below, the fast walks' lower toes' lift at
    # take-off, LEAVE_TOES_FAST, takes proud's rate without the roll 3.99 -> 3.74 itself (with
    # it 3.42 -> 3.23) and the neutral line's jump without the roll 2.99 -> 2.93, clip and
    # stepped alike)
    assert rate0 > 3.7 and rate < rate0 - 0.4, (rate, rate0)
    assert _take_off_knee_rate(neutral) < _take_off_knee_rate(neutral0) - 0.5
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.4, (r, r0)
    n, n0 = contact_measures(neutral), contact_measures(neutral0)
    assert n0.correction_jump_deg > 2.9 and n.correction_jump_deg < 2.8, (n, n0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    assert s.jitter_ratio < s0.jitter_ratio - 0.008, (s, s0)
    _others_held(s, s0, r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.002, (r, r0)
    assert r.coach_rmse_deg < r0.coach_rmse_deg - 0.03, (r, r0)


def test_the_roll_over_the_toes_is_gated_by_cycle_frequency(monkeypatch: pytest.MonkeyPatch
                                                            ) -> None:
    # session 23: TOES_ROLL_FC keeps the roll to 1.06-1.45 Hz (about VR 1.8 of the default
    # gait): at VR 0.6-1.0 it cost jitter (+0.02 to +0.04 of the coach's), at VR 1.4 it raised
    # the other leg's landing knee (the neutral gait's strike 2.90 -> 3.04 deg) and at VR 2.5
    # brisk's inversion in its first swing frames; there the walks are the same to the bit,
    # and constraint 4 (a foot laid flat) at VR 1.8 too
    from freewalk.walking import plan

    def walks() -> list[Motion]:
        return [walk_clip(3.0, 60, constraint=c, vr=parse_schedule(vr), style="brisk")
                for vr, c in ((1.0, 3), (1.4, 3), (2.5, 3), (1.8, 4))]

    with_roll = walks()
    monkeypatch.setattr(plan, "TOES_ROLL", 0.0)
    for a, b in zip(with_roll, walks(), strict=True):
        assert np.array_equal(a.pose.positions, b.pose.positions)


def test_the_roll_over_the_toes_turns_the_foot_about_its_held_extremity() -> None:
    # session 23: the compiled roll (toes_roll_kernel.toes_roll_rows) against scipy's
    # rotations: a foot moved by a random stance move, then turned by the roll's angle about
    # the horizontal axis across its moved heading through its moved extremity, heel up. With
    # TOES_ROLL_BEFORE + TOES_ROLL_AFTER all before the support's end (the consts' lead equal
    # to their span) the share in a contact's last instant is 1 to 1e-9; out of contact, or
    # from the support's end, the move is left as it is
    from scipy.spatial.transform import Rotation

    from freewalk.walking import plan
    from freewalk.walking.toes_roll_kernel import toes_roll_rows

    rng = np.random.default_rng(23)
    n, angle = 6, 0.15
    sites = np.zeros((1, n, 4, 3))
    sites[..., 0, :] = [-0.05, 0.0, 0.09]  # heel, base, ball, extremity of a pitched foot
    sites[..., 1, :] = [0.05, 0.0, 0.04]
    sites[..., 2, :] = [0.12, 0.0, 0.01]
    sites[..., 3, :] = [0.17, 0.0, 0.0]
    sites = sites + rng.normal(0.0, 0.01, (1, n, 1, 3))
    ahead = np.broadcast_to([0.8, 0.0, -0.6], (1, n, 3)).copy()
    off = np.zeros((1, n, 7))
    off[..., :3] = rng.normal(0.0, 0.02, (1, n, 3))
    off[..., 3:6] = rng.normal(0.0, 0.2, (1, n, 3))
    off[..., 6] = 0.3
    stance = np.full((1, n // 2), plan._STANCE_AT_REST - plan._STANCE_PER_FC * 1.2)  # 1.2 Hz
    phase = np.broadcast_to(stance.repeat(2, axis=1) - 1e-12, (1, n)).copy()
    phase[0, 4:] += 2e-12  # (the last walker's feet: from the support's end)
    contact = np.ones((1, n), dtype=bool)
    contact[0, 3] = False
    consts = np.array([0.1, 10.0, 10.0, angle, plan._STANCE_AT_REST, plan._STANCE_PER_FC,
                       1.06, 0.1, 1.3, 0.15])
    out = np.empty_like(off)
    toes_roll_rows(phase, stance, phase[0] - 0.01, np.array([1 / 60]), contact,
                   np.ones((1, n)), off, sites, ahead, consts, out)

    def moved(move: FloatArray, j: int) -> FloatArray:
        ball = sites[0, j, 2]
        turned = np.asarray(Rotation.from_rotvec(move[3:6]).apply(sites[0, j] - ball))
        return np.asarray(turned + ball + move[:3], dtype=np.float64)

    for j in range(n):
        if j >= 3:
            assert np.array_equal(out[0, j], off[0, j])
            continue
        before, after = moved(off[0, j], j), moved(out[0, j], j)
        forward = Rotation.from_rotvec(off[0, j, 3:6]).apply(ahead[0, j])
        across = np.array([-forward[1], forward[0], 0.0]) / np.hypot(forward[0], forward[1])
        expected = Rotation.from_rotvec(angle * across).apply(before - before[3]) + before[3]
        np.testing.assert_allclose(after, expected, atol=1e-9)
        np.testing.assert_allclose(after[3], before[3], atol=1e-12)  # the extremity held
        assert after[0, 2] > before[0, 2] + 0.02  # the heel up
        assert out[0, j, 6] == off[0, j, 6]


def _strike_knee_thirds(m: Motion, before: int = 4, after: int = 2, start: int = 60) -> float:
    """The mean size (m/s^3) of the third differences of the knee joints' positions over the
    frames from ``before`` frames before each of its leg's strikes to ``after`` frames after
    it (strikes after ``start`` frames): how smoothly the leg comes down onto its landing."""
    from freewalk.model.skeleton import JOINTS

    con = np.asarray(m.pose.contact, dtype=bool)
    sizes: list[float] = []
    for side, name in enumerate(("LeftLeg", "RightLeg")):
        p = m.pose.positions[:, JOINTS.index(name)]
        third = np.linalg.norm(np.diff(p, n=3, axis=0), axis=-1) * 60.0 ** 3  # [k]: k .. k+3
        strikes = np.nonzero(~con[:-1, side] & con[1:, side])[0] + 1
        for f in strikes[strikes > start]:
            sizes.extend(third[f - before - 2:f + after - 2].tolist())
    return float(np.mean(sizes))


def test_the_swinging_foot_comes_to_its_clearance_through_one_smooth_maximum(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24 (issue 10): in a swing's last frames the coach's heel comes down through the
    # clearance at 6-13 mm a frame while the pelvis is lowered by 2-4 mm; the swinging foot
    # followed the pelvis down and a smooth maximum 1.2 mm wide (CLEAR_SOFTNESS) lifted it back
    # to its clearance, its height stopping within a frame or two. The maximum is widened by
    # CLEAR_PUSH_SOFTNESS times the push (a foot last struck on its heel or toes). Default
    # gait, line, VR 1.4, 5 s, C3, with against without (CLEAR_PUSH_SOFTNESS 0): jitter 1.267
    # against 1.294 times its coach's, the knees' third differences about the strikes 439
    # against 599 m/s^3 (the coach's 54), RMSE 3.22 against 3.19 deg, pops 1.066 and the
    # largest jump 2.81 deg both, slides, penetration and landing as before; tired, which
    # strikes flat (3-4 deg at VR 1.0), the same to the bit (its first swing too: the contact
    # it stood in as the walk began, its foot in the push-off at -15.6 deg, is no landing)
    from freewalk.walking import plan

    m, coach = _line_walks(1.4)
    tired = walk_clip(3.0, 60, vr=parse_schedule(1.0), style="tired", constraint=3)
    monkeypatch.setattr(plan, "CLEAR_PUSH_SOFTNESS", 0.0)
    m0 = _line_walks(1.4)[0]
    assert np.array_equal(tired.pose.positions, walk_clip(
        3.0, 60, vr=parse_schedule(1.0), style="tired", constraint=3).pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.02, (s, s0)
    assert r.coach_rmse_deg < r0.coach_rmse_deg + 0.1, (r, r0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)
    own = _strike_knee_thirds(coach)
    assert _strike_knee_thirds(m) - own < 0.8 * (_strike_knee_thirds(m0) - own)

def _limp_fast(stepped: bool, seconds: float = 4.0) -> tuple[Motion, Motion]:
    """limp_left on a line at VR 2.5, constraint 3 and its coach (constraint 0), a clip or a
    stepped walker (the style without its own VR, as the bench makes it)."""
    if stepped:
        style = replace(load_style("limp_left"), motor={})
        return (record(Walker(vr=2.5, style=style, constraint=3), seconds),
                record(Walker(vr=2.5, style=style, constraint=0), seconds))
    kw: dict[str, Any] = {"vr": parse_schedule(2.5), "style": "limp_left"}
    return (walk_clip(seconds, 60, constraint=3, **kw),
            walk_clip(seconds, 60, constraint=0, **kw))


@pytest.mark.parametrize("stepped", [False, True], ids=["clip", "stepped"])
def test_a_foot_struck_toes_first_reads_its_landing_ahead_and_lands_where_its_swing_left_it(
        monkeypatch: pytest.MonkeyPatch, stepped: bool) -> None:
    # session 24: limp_left's right foot at VR 2.5 strikes on its toes' extremity, 0.57 rad
    # steep (its coach's heel 0.1 m up), for three frames, while its coach's extremity sinks 13
    # mm a frame; the read-ahead saw only the heel's hold (0 there), so the knee's correction
    # rose 9 deg in the strike's frame. LAND_AHEAD_LOWEST reads the lowest point's hold ahead
    # and LAND_MATCH_STEEP starts that landing where the swing left it (the fast walks only).
    # 4 s, line, C3, clip: jump 9.26 -> 5.15 deg, pops 1.79 -> 1.16 x coach, landing 0.0 mm;
    # jitter +0.03, RMSE +0.26 deg (the knee flexes ahead of the strike). Without the match the
    # lifted swing steps down 2.4 mm beyond its coach in its landing frame (pops 2.5x)
    from freewalk.walking import plan

    m, coach = _limp_fast(stepped)
    lowest = plan.LAND_AHEAD_LOWEST
    monkeypatch.setattr(plan, "LAND_AHEAD_LOWEST", None)
    monkeypatch.setattr(plan, "LAND_MATCH_STEEP", None)
    m0 = _limp_fast(stepped)[0]
    monkeypatch.setattr(plan, "LAND_AHEAD_LOWEST", lowest)
    lowest_only = _limp_fast(stepped)[0]
    s, s0, s1 = (smoothness_measures(w, coach) for w in (m, m0, lowest_only))
    r, r0 = contact_measures(m), contact_measures(m0)
    assert r0.correction_jump_deg > 8.0 and r.correction_jump_deg < 6.0, (r, r0)
    # (merged with the widened clearance, CLEAR_PUSH_SOFTNESS, which alone takes this walk's
    # pops to 1.05x and its jump to 8.5 deg: the change now keeps the pops within 1.3x, 1.19,
    # and halves the jump at a price in jitter, 4 s clip 1.180 -> 1.240 x coach, the grid's
    # 8 s line 1.196 -> 1.269)
    assert s.pop_ratio < 1.3, (s, s0)
    assert s.landing_excess_mm < 0.1 and s1.landing_excess_mm > 1.0, (s, s1)
    assert s.jitter_ratio <= s0.jitter_ratio + 0.08, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.4, (r, r0)


def test_the_toes_first_landing_is_gated_by_the_strike_s_pitch_and_cycle_frequency(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # LAND_MATCH_STEEP moves only a walk faster than LAND_MATCH_STEEP_FC[0]: limp_left at VR
    # 1.8 (where the match shook more: jitter 1.196 -> 1.288 on circle:2) the same to the bit
    # without it; LAND_AHEAD_LOWEST only a foot struck steeply toes first: the neutral and the
    # tired gaits at VR 2.5 (heel strikes; for every foot, tired's stepped walker stepped down
    # 1 mm beyond its coach's) the same to the bit without either; tired's stepped walker,
    # which starts on its toes, the same without LAND_MATCH_STEEP
    from freewalk.walking import plan

    def walk(vr: float, style: str | None) -> FloatArray:
        return walk_clip(3.0, 60, constraint=3, vr=parse_schedule(vr), style=style,
                         path=Path.line()).pose.positions

    def tired_stepped() -> FloatArray:
        # (it starts on its right toes, 0.61 rad: LAND_MATCH_STEEP_FROM keeps its first swing
        # out of the match, which stepped its heel strike down 1.0 mm)
        style = replace(load_style("tired"), motor={})
        return record(Walker(vr=2.5, style=style, constraint=3), 1.0).pose.positions

    limp, fast = walk(1.8, "limp_left"), walk(2.5, "limp_left")
    heels = [walk(2.5, None), walk(2.5, "tired")]
    tired = tired_stepped()
    monkeypatch.setattr(plan, "LAND_MATCH_STEEP", None)
    assert np.array_equal(tired, tired_stepped())
    assert np.array_equal(limp, walk(1.8, "limp_left"))
    assert not np.array_equal(fast, walk(2.5, "limp_left"))
    monkeypatch.setattr(plan, "LAND_AHEAD_LOWEST", None)
    assert not np.array_equal(limp, walk(1.8, "limp_left"))
    assert np.array_equal(heels[0], walk(2.5, None))
    assert np.array_equal(heels[1], walk(2.5, "tired"))

def _landing_knee_jerk(m: Motion, after: int = 60) -> float:
    """The landing knees' third differences of position (m/s^3, 60 fps) over frames 0..+9
    after each strike from frame ``after`` on, summed: the loading response's knee."""
    from freewalk.model.skeleton import JOINTS

    jerk = np.linalg.norm(np.diff(m.pose.positions, n=3, axis=0), axis=-1) * 60.0 ** 3
    contact = np.asarray(m.pose.contact, dtype=bool)
    total = 0.0
    for side, name in enumerate(("LeftLeg", "RightLeg")):
        j = JOINTS.index(name)
        for k in np.nonzero(contact[1:, side] & ~contact[:-1, side])[0] + 1:
            if after <= k <= len(contact) - 12:
                total += float(jerk[k - 2:k + 8, j].sum())
    return total


def test_constraint_4_s_slowest_walks_landed_pivot_comes_down_as_constraint_3_s(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: below a cycle frequency of 0.45 Hz a foot laid flat (constraint 4) comes
    # down from the swing's clearance over LAND_EASE_SLOW_FLAT 0.3 s, as constraint 3's
    # LAND_EASE_SLOW, not 0.16 s (session 20's, held short for limp_left's RMSE then): the
    # short descent held the landing ankle for two frames after the strike and then brought
    # it down 2.3 mm a frame. Default VR 0.3 (5 s, line, C4): jitter 1.745 -> 1.645 times its
    # coach's, the landing knee's third differences over frames 0..+9 of the strikes 10,000
    # -> 7,100 m/s^3, jump 1.59 -> 1.37 deg, RMSE 4.52 -> 4.53 deg; constraint 3 at VR 0.3
    # and constraint 4 at VR 0.6 (0.62 Hz, outside the gate) to the bit
    from freewalk.walking import plan

    # (the flat foot's descent, hand-worked from the paper's Ds% law as constraint 3's:
    # 0.3 s at and below 0.45 Hz, 0.15 s from 0.55 Hz, their mean at 0.5 Hz)
    ease = _descent_eases(True)
    np.testing.assert_allclose(ease, [0.3, 0.3, 0.225, 0.15, 0.15, 0.15], atol=1e-12)

    m, coach = _line_walks(0.3, 4)
    outside = [_line_walks(0.3, 3)[0], _line_walks(0.6, 4)[0]]
    monkeypatch.setattr(plan, "LAND_EASE_SLOW_FLAT", 0.16)
    m0 = _line_walks(0.3, 4)[0]
    for w, (vr, con) in zip(outside, ((0.3, 3), (0.6, 4)), strict=True):
        assert np.array_equal(w.pose.positions, _line_walks(vr, con)[0].pose.positions), vr
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.07, (s, s0)
    assert _landing_knee_jerk(m) < 0.8 * _landing_knee_jerk(m0)
    assert r.correction_jump_deg < r0.correction_jump_deg, (r, r0)
    _others_held(s, s0, r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.03, (r, r0)


def test_constraint_4_s_slowest_walks_lay_the_foot_flat_over_their_longer_descent(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: below 0.45 Hz the flat foot's hand-over (FLAT_HAND) and its roll's ease
    # (FLAT_ROLL_TIME) last as many times longer as the landed pivot's descent (0.3 s over
    # LAND_EASE's 0.15: twice), blended back by a smootherstep of fc to exactly as long by
    # 0.55 Hz (FLAT_HAND_SLOW). Default VR 0.3 (5 s, line, C4): jitter 1.645 -> 1.567 times its
    # coach's, the landing knee's third differences over frames 0..+9 of the strikes 7,100 ->
    # 4,000 m/s^3, RMSE 4.53 as before; constraint 3 at VR 0.3 and constraint 4 at VR 0.6 (0.62
    # Hz) to the bit
    from freewalk.walking import plan

    # (the scale, hand-worked from the paper's Ds% law: the descent's 0.3 s over 0.15 s at and
    # below 0.45 Hz, 1.5 at 0.5 Hz, where a smootherstep is 1/2, 1 from 0.55 Hz exactly)
    scales = []
    for fc in (0.3, 0.45, 0.5, 0.55, 0.62, 1.06):
        stance = np.array([plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc])
        ch = type("Ch", (), {"pred": type("Pr", (), {"stance": stance})(),
                             "contact": np.ones((1, 1, 2), dtype=bool)})()
        scales.append(float(np.asarray(plan._flat_slow_scale(ch)).reshape(-1)[0]))
    np.testing.assert_allclose(scales, [2.0, 2.0, 1.5, 1.0, 1.0, 1.0], atol=1e-12)
    assert scales[3] == scales[4] == scales[5] == 1.0

    m, coach = _line_walks(0.3, 4)
    outside = [_line_walks(0.3, 3)[0], _line_walks(0.6, 4)[0]]
    monkeypatch.setattr(plan, "FLAT_HAND_SLOW", False)
    m0 = _line_walks(0.3, 4)[0]
    for w, (vr, con) in zip(outside, ((0.3, 3), (0.6, 4)), strict=True):
        assert np.array_equal(w.pose.positions, _line_walks(vr, con)[0].pose.positions), vr
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.05, (s, s0)
    assert _landing_knee_jerk(m) < 0.7 * _landing_knee_jerk(m0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)
    _others_held(s, s0, r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.03, (r, r0)


def _jerk_before_take_off(m: Motion, lo: int = -8, hi: int = 4) -> float:
    """The whole body's third differences of joint positions (m/s^3, 60 fps) over frames
    ``lo``..``hi`` about each take-off (a foot's first frame in the swing) after the first
    second, summed over the joints and the take-offs."""
    jerk = np.linalg.norm(np.diff(m.pose.positions, n=3, axis=0), axis=-1).sum(axis=1)
    contact = np.asarray(m.pose.contact, dtype=bool)
    total = 0.0
    for side in range(2):
        for k in np.nonzero(~contact[1:, side] & contact[:-1, side])[0] + 1:
            if k + lo >= 60 and k + hi <= jerk.shape[0]:
                total += float(jerk[k + lo:k + hi].sum())
    return total * 60.0 ** 3


def test_constraint_4_lifts_a_foot_about_to_take_off_over_a_longer_span(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: a foot laid flat (constraint 4, no toes' lift) is lifted by LEAVE_LIFT_FLAT
    # over the last LEAVE_SPAN_FLAT (0.2) of the cycle before its support state's end, not
    # LEAVE_SPAN's 0.05: default VR 0.6 (5 s, line, C4) jitter 1.321 -> 1.312 times its
    # coach's, the body's third differences over frames -8..+3 about the take-offs 23,300 ->
    # 22,900 m/s^3; VR 2.5 1.372 -> 1.355, 802,900 -> 784,700; constraint 3 to the bit
    from freewalk.walking import plan

    # (session 25: measured on a foot held where it struck; with constraint 4's landing glide,
    # FLAT_GLIDE_FC, the longer span's largest change a frame 1.68 -> 1.73 deg at VR 0.6)
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)
    m, coach = _line_walks(0.6, 4)
    fast, fast_coach = _line_walks(2.5, 4)
    c3 = _line_walks(0.6, 3)[0]
    monkeypatch.setattr(plan, "LEAVE_SPAN_FLAT", plan.LEAVE_SPAN)
    m0, fast0 = _line_walks(0.6, 4)[0], _line_walks(2.5, 4)[0]
    assert np.array_equal(c3.pose.positions, _line_walks(0.6, 3)[0].pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.005, (s, s0)
    assert _jerk_before_take_off(m) < _jerk_before_take_off(m0)
    _others_held(s, s0, r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.03, (r, r0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)
    f, f0 = smoothness_measures(fast, fast_coach), smoothness_measures(fast0, fast_coach)
    assert f.jitter_ratio < f0.jitter_ratio - 0.005, (f, f0)
    assert _jerk_before_take_off(fast) < 0.985 * _jerk_before_take_off(fast0)


def test_constraint_4_s_fastest_walks_let_the_rising_heel_go_nearer_its_coach(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: from 1.25 Hz (blended in from 1.1 Hz by a smootherstep of fc) the dead
    # zone's heel-rising edge is FLAT_LEAVE_FAST (0.015 rad), not FLAT_LEAVE (0.04): the foot
    # is let go as its coach's heel rises, not 0.04 rad into it. Default VR 2.5 (5 s, line,
    # C4): jitter 1.355 -> 1.306 times its coach's, RMSE 4.56 -> 4.40 deg, the largest slide
    # 0.61 -> 0.38 mm; constraint 4 at VR 1.4 (1.06 Hz) and constraint 3 at VR 2.5 to the bit
    from freewalk.walking import plan

    # (the edge, hand-worked: FLAT_LEAVE to 1.1 Hz, their mean at 1.175 Hz, where a
    # smootherstep is 1/2, FLAT_LEAVE_FAST from 1.25 Hz)
    edges = []
    for fc in (0.86, 1.1, 1.175, 1.25, 1.48):
        stance = np.array([plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc])
        ch = type("Ch", (), {"pred": type("Pr", (), {"stance": stance})(),
                             "contact": np.ones((1, 1, 2), dtype=bool)})()
        edges.append(float(np.asarray(plan._flat_leave(ch)).reshape(-1)[0]))
    np.testing.assert_allclose(edges, [0.04, 0.04, 0.0275, 0.015, 0.015], atol=1e-12)
    assert edges[0] == edges[1] == plan.FLAT_LEAVE

    m, coach = _line_walks(2.5, 4)
    outside = [_line_walks(1.4, 4)[0], _line_walks(2.5, 3)[0]]
    monkeypatch.setattr(plan, "FLAT_LEAVE_FAST", plan.FLAT_LEAVE)
    m0 = _line_walks(2.5, 4)[0]
    for w, (vr, con) in zip(outside, ((1.4, 4), (2.5, 3)), strict=True):
        assert np.array_equal(w.pose.positions, _line_walks(vr, con)[0].pose.positions), vr
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    # (merged with session 24's other changes the gain is 1.305 -> 1.277; on its own branch it
    # was 1.355 -> 1.306)
    assert s.jitter_ratio < s0.jitter_ratio - 0.02, (s, s0)
    assert r.coach_rmse_deg < r0.coach_rmse_deg - 0.1, (r, r0)
    assert r.sliding_max_mm < r0.sliding_max_mm - 0.1, (r, r0)
    _others_held(s, s0, r, r0)
    # (the price: the largest change of correction a frame, 4.80 -> 4.95 deg)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.2, (r, r0)

def _bumpy_ramp_case(monkeypatch: pytest.MonkeyPatch, vr: float, **consts: object
                     ) -> tuple[SmoothnessMeasures, ContactMeasures]:
    """The bumpy ramp (constraint 5) at ``vr`` for 6 s with the plan's ``consts`` set."""
    from freewalk.walking import plan

    for name, value in consts.items():
        monkeypatch.setattr(plan, name, value)
    floor = ramp_and_bumps()
    kw: dict[str, Any] = {"vr": parse_schedule(vr), "floor": floor}
    coach = walk_clip(6.0, 60, constraint=0, **kw)
    m = walk_clip(6.0, 60, constraint=5, **kw)
    return smoothness_measures(m, coach), contact_measures(m, floor)


def _field_rest_held(s: Any, s0: Any, r: Any, r0: Any) -> None:
    """A bumpy-ramp change's with (s, r) and without (s0, r0) measures: its pops, landing
    excess, RMSE and slides no worse than without it, within what the bench prints, and no
    penetration over issue 4's 1 mm."""
    assert s.pop_ratio <= s0.pop_ratio + 0.02, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.1, (s, s0)
    assert r.penetration_mm <= 1.0, r
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.01, (r, r0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.01, (r, r0)


def test_the_bumpy_ramp_lays_its_swing_on_the_mean_ground(monkeypatch: pytest.MonkeyPatch
                                                          ) -> None:
    # session 24: on the 10 % ramp the coach's swinging foot rides with the body and sinks
    # 4 cm below the floor ahead of it by its landing; the clearance caught it in its last
    # dozen frames, tracing the ground under its points (the swing knee's correction 6.2 deg
    # in a frame at VR 1.4). Raised by half the mean ground's rise between the body and the
    # foot over its swing (SWING_GROUND), the foot comes down onto the slope: VR 0.6 / 1.4
    # jumps 3.80 / 6.15 -> 2.84 / 5.01 deg, jitter 1.776 / 1.884 -> 1.738 / 1.853 x, VR 0.6's
    # pop 1.19 -> 1.01 x; landings, slides, penetration and RMSE as before
    from freewalk.walking import plan

    share = plan.SWING_GROUND
    for vr in (0.6, 1.4):
        s, r = _bumpy_ramp_case(monkeypatch, vr, SWING_GROUND=share)
        s0, r0 = _bumpy_ramp_case(monkeypatch, vr, SWING_GROUND=0.0)
        assert r.correction_jump_deg < r0.correction_jump_deg - 0.5, (vr, r, r0)
        assert s.jitter_ratio < s0.jitter_ratio - 0.02, (vr, s, s0)
        _field_rest_held(s, s0, r, r0)


def test_a_foot_leaving_the_bumpy_ramp_rises_first(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: a foot leaving a height field now rises first, as on a level floor
    # (LEAVE_FIELD: the leave lift and the toes' lift over the ground under its targets);
    # before, its toes stepped from the field into the swing's clearance. VR 0.6: jitter
    # 1.857 -> 1.738 x, the rest as before
    s, r = _bumpy_ramp_case(monkeypatch, 0.6, LEAVE_FIELD=True)
    s0, r0 = _bumpy_ramp_case(monkeypatch, 0.6, LEAVE_FIELD=False)
    assert s.jitter_ratio < s0.jitter_ratio - 0.05, (s, s0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.1, (r, r0)
    _field_rest_held(s, s0, r, r0)


def test_a_foot_on_the_bumpy_ramp_rolls_over_its_held_toes_at_vr_1_8(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 24: session 23's roll over the held toes ahead of the take-off (TOES_ROLL, in
    # its band of cycle frequencies: on the grid's bumpy ramp VR 1.8 only) on a height field
    # too (TOES_ROLL_FIELD): the leg no longer lengthens against its coach's in the contact's
    # last frames, and the walk keeps nearer its coach (6 s: RMSE 4.98 -> 4.90 deg, jitter
    # 1.883 -> 1.878 x; 8 s, the grid's: 4.95 -> 4.84 deg, under issue 4's 5), no rougher
    s, r = _bumpy_ramp_case(monkeypatch, 1.8, TOES_ROLL_FIELD=True)
    s0, r0 = _bumpy_ramp_case(monkeypatch, 1.8, TOES_ROLL_FIELD=False)
    assert r.coach_rmse_deg < r0.coach_rmse_deg - 0.05, (r, r0)
    assert s.jitter_ratio <= s0.jitter_ratio + 0.005, (s, s0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.1, (r, r0)
    _field_rest_held(s, s0, r, r0)


def test_the_slowest_walks_pelvis_offset_is_smoothed_over_a_longer_time(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: at VR 0.3 a cycle lasts 2.6 s, but the pelvis offset's rise filter and
    # look-ahead turn within a few frames as at any speed, and the 0.008 s low-pass after them
    # (DZ_SMOOTH_TIME) smooths little of that: the 13 joints riding on the pelvis carried a
    # fifth of the default gait's excess jitter over its coach's. Below 0.45 Hz the low-pass
    # takes DZ_SMOOTH_TIME_SLOW (0.03 s) and, but at constraint 4, no margin under what the
    # legs allow (DZ_SMOOTH_MARGIN_SLOW 0, against 1 mm), blended by a smootherstep of fc to
    # DZ_SMOOTH_TIME and DZ_SMOOTH_MARGIN by 0.55 Hz (fc read from the support's share as the
    # paper's law Ds% = 0.752 - 0.143 fc, 3.3, gives it). Default gait, 5 s, line, C3, with and
    # without both (the slowest landing glide on in both): the riders' excess 1.45 -> 0.75
    # m/s^3, jitter 1.340 -> 1.302 times its coach's, RMSE 4.306 -> 4.290 deg, the largest
    # jump 1.077 -> 1.082 deg; VR 0.6 and 1.4 (outside the gate) the same to the bit
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.3, 0.45, 0.5, 0.55, 0.62, 1.4])
    ch = cast(plan.Chunk, SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                                          variant=SimpleNamespace(flat=False)))
    tau = plan._smooth_rows(ch)[0]
    slow, fast = plan.DZ_SMOOTH_TIME_SLOW, plan.DZ_SMOOTH_TIME
    np.testing.assert_allclose(tau[:3], [slow, slow, 0.5 * (slow + fast)], rtol=0.0, atol=1e-9)
    assert np.all(tau[3:] == fast)  # (exactly: the fast walks' bits)
    margin = plan._smooth_rows(ch)[1]
    low, high = plan.DZ_SMOOTH_MARGIN_SLOW, plan.DZ_SMOOTH_MARGIN
    np.testing.assert_allclose(margin[:3], [low, low, 0.5 * (low + high)], rtol=0.0, atol=1e-12)
    assert np.all(margin[3:] == high)
    flat = cast(plan.Chunk, SimpleNamespace(pred=ch.pred, variant=SimpleNamespace(flat=True)))
    assert np.all(plan._smooth_rows(flat)[1] == high)  # (constraint 4 keeps the margin)
    m, coach = _line_walks(0.3)
    off = {"DZ_SMOOTH_TIME_SLOW": plan.DZ_SMOOTH_TIME,
           "DZ_SMOOTH_MARGIN_SLOW": plan.DZ_SMOOTH_MARGIN}
    s, s0, r, r0 = _gated_change(monkeypatch, 0.3, (0.6, 1.4), off)
    m0 = _line_walks(0.3)[0]  # (without: _gated_change left the constant patched)
    riders, riders0 = _riders_excess(m, coach), _riders_excess(m0, coach)
    assert riders < 0.75 * riders0, (riders, riders0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.02, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)


def test_the_slowest_walks_smoothed_pelvis_keeps_no_margin_under_the_legs_reach(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: smoothed over DZ_SMOOTH_TIME_SLOW, the pelvis offset lags into its bound, what
    # the legs allow less DZ_SMOOTH_MARGIN (1 mm), in the frames before each strike, and the
    # bound's rounded minimum turns it there. Below 0.45 Hz, but at constraint 4, the margin is
    # DZ_SMOOTH_MARGIN_SLOW (0). Tired, VR 0.3, 5 s, line, C3, with and without the margin:
    # jitter 1.926 -> 1.879 times its coach's, RMSE 4.341 -> 4.330 deg; constraint 4 the same
    # to the bit
    from freewalk.walking import plan

    kw: dict[str, Any] = {"vr": parse_schedule(0.3), "style": "tired"}

    def walk(constraint: int) -> Motion:
        return walk_clip(5.0, 60, constraint=constraint, **kw)

    coach = walk(0)
    m, flat = walk(3), walk(4)
    monkeypatch.setattr(plan, "DZ_SMOOTH_MARGIN_SLOW", plan.DZ_SMOOTH_MARGIN)
    m0 = walk(3)
    assert np.array_equal(flat.pose.positions, walk(4).pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    # (0.03 before TOES_UP_TIME_SLOW, session 25's second round: with the slowest walks'
    # shorter toes' filter the same walk reads 1.843 -> 1.814, part of the margin's excess
    # taken first by the toes coming down sooner)
    assert s.jitter_ratio < s0.jitter_ratio - 0.02, (s, s0)
    assert _riders_excess(m, coach) < 0.8 * _riders_excess(m0, coach)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.01, (r, r0)


def test_the_slowest_walks_landed_pivot_glides_to_rest_over_a_longer_time(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: below 0.45 Hz the landing glide (a landed foot's held pivot going on at its
    # coach's drift and coming to rest) lasts LANDING_GLIDE_SLOWEST (0.1 s) against the slow
    # walks' LANDING_GLIDE_SLOW (0.065 s), blended by a smootherstep of fc to it by 0.55 Hz.
    # limp_left, VR 0.3, 5 s, line, C3, with and without: jitter 1.567 -> 1.542 times its
    # coach's, RMSE 4.79 -> 4.77 deg, the largest slide 0.05 mm either way; VR 0.6 to the bit
    from freewalk.walking import plan

    fcs = np.array([0.38, 0.45, 0.5, 0.55, 0.62])
    stance = plan._STANCE_AT_REST - plan._STANCE_PER_FC * fcs
    span = plan._glide_span(plan._fast_share(stance, plan.LANDING_GLIDE_SLOW_FC), stance)
    slowest, slow = plan.LANDING_GLIDE_SLOWEST, plan.LANDING_GLIDE_SLOW
    np.testing.assert_allclose(span[:3], [slowest, slowest, 0.5 * (slowest + slow)], atol=1e-12)
    assert np.all(span[3:] == slow)  # (exactly: the slow walks' bits)

    def walk(vr: float, constraint: int = 3) -> Motion:
        kw: dict[str, Any] = {"vr": parse_schedule(vr), "style": "limp_left"}
        return walk_clip(5.0, 60, constraint=constraint, **kw)

    coach, m, outside = walk(0.3, 0), walk(0.3), walk(0.6)
    monkeypatch.setattr(plan, "LANDING_GLIDE_SLOWEST", plan.LANDING_GLIDE_SLOW)
    m0 = walk(0.3)
    assert np.array_equal(outside.pose.positions, walk(0.6).pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.015, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.01, (r, r0)

def _knee_change_after(m: Motion, settle: int = 60) -> float:
    """The largest change between frames of either knee's correction (deg) from frame
    ``settle`` on (the bench's ``jump``, the knees alone, after the first second)."""
    change = np.abs(np.diff(np.degrees(_leg_angles(m) - m.pose.coach), axis=0))
    return float(change[settle:, :, 3].max())


def test_a_fast_walk_s_pelvis_rises_faster_in_a_foot_s_push_off(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: above 1.3 Hz (whole by 1.45) and while a foot is in its push-off (0.30-0.40
    # of its own cycle, in and out by smootherstep), the pelvis offset rises through a filter
    # of DZ_RISE_TIME_FAST (0.0175 s), not DZ_RISE_TIME (0.03): as the pivot hands over to the
    # ball the stance leg's need for the pelvis down falls 7 -> 0.5 mm in three frames, and the
    # pelvis that stayed low left the leg short, the knee flexing while its coach's
    # straightened. Default VR 2.5 (5 s, line, C3): the knees' largest change of the
    # correction after 1 s 4.30 -> 3.60 deg, the clip's 4.58 -> 4.14, RMSE 4.26 -> 4.19 deg,
    # jitter 1.252 -> 1.250 times its coach's; the stepped walker (4 s) 4.29 -> 3.60; VR 1.8
    # (1.22 Hz) to the bit
    from freewalk.walking import plan

    # (the time constant, hand-worked: at 1.3 Hz 0.03 s at any phase, and at 1.22 Hz
    # (DZ_RISE_MID_FC's falling edge) the same at any phase; from 1.45 Hz 0.0175
    # within the band, 0.03 outside it, their mean where a smootherstep is 1/2: the band's
    # edges' midpoints 0.315 and 0.375, or 1.375 Hz)
    def rise(fc: float, phase: float) -> float:
        stance = np.array([[plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc]])
        ch = type("Ch", (), {
            "pred": type("Pr", (), {"stance": stance, "cycle": type(
                "Cy", (), {"phase": np.array([[[phase, (phase + 0.5) % 1.0]]])})()})(),
            "variant": type("V", (), {"uneven": False})()})()
        return float(np.asarray(plan._rise_time(ch)).reshape(-1)[0])

    mid = (plan.DZ_RISE_TIME + plan.DZ_RISE_TIME_FAST) / 2.0
    np.testing.assert_allclose([rise(1.3, p) for p in (0.2, 0.34, 0.84)], 0.03, atol=1e-12)
    for fc in (1.22, 1.29):  # (the middle band's blend, whatever the phase)
        assert len({rise(fc, p) for p in (0.2, 0.34, 0.84)}) == 1, fc
    np.testing.assert_allclose(
        [rise(1.5, 0.2), rise(1.5, 0.34), rise(1.5, 0.84), rise(1.5, 0.315), rise(1.5, 0.375),
         rise(1.375, 0.34), rise(1.5, 0.5)],
        [0.03, 0.0175, 0.0175, mid, mid, mid, 0.03], atol=1e-12)

    m, coach = _line_walks(2.5)
    walker = record(Walker(vr=2.5, constraint=3), 4.0)
    outside = _line_walks(1.8)[0]
    monkeypatch.setattr(plan, "DZ_RISE_TIME_FAST", plan.DZ_RISE_TIME)
    m0 = _line_walks(2.5)[0]
    walker0 = record(Walker(vr=2.5, constraint=3), 4.0)
    assert np.array_equal(outside.pose.positions, _line_walks(1.8)[0].pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    assert _knee_change_after(m) < _knee_change_after(m0) - 0.5
    assert _knee_change_after(walker) < _knee_change_after(walker0) - 0.5
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.3, (r, r0)
    assert r.coach_rmse_deg < r0.coach_rmse_deg, (r, r0)
    assert s.jitter_ratio <= s0.jitter_ratio, (s, s0)

def _limp_walks(constraint: int, stepped: bool = False) -> tuple[Motion, Motion]:
    """limp_left at VR 1.0 on a line for 5 s at 60 fps under ``constraint``, and its coach:
    as a clip, or (``stepped``) as a stepped Walker of the style without its motor
    schedule."""
    if stepped:
        sty = replace(load_style("limp_left"), motor={})
        return (record(Walker(vr=1.0, style=sty, constraint=constraint), 5.0),
                record(Walker(vr=1.0, style=sty, constraint=0), 5.0))
    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "style": "limp_left"}
    return (walk_clip(5.0, 60, constraint=constraint, **kw),
            walk_clip(5.0, 60, constraint=0, **kw))


def test_constraint_4_s_forefoot_strike_glides_to_rest_as_constraint_3_s(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: limp_left's short leg strikes the floor on its toes (its coach's pitch 0.63-
    # 0.71 rad below the floor) on the move and leaves within 4-6 frames. Constraint 4 held it
    # where it struck (constraint 3's landing glide is not at constraint 4) while its coach's
    # foot went on 7-13 mm a frame: its ankle's third differences 3,700 m/s^3 in the frames
    # after the strike against constraint 3's 250-800, and 2.6 times its coach's largest
    # second difference (8 s, line). A foot that struck on its forefoot (FOREFOOT_PITCH) now
    # glides to rest as constraint 3's; heel strikes are held at once as before, to the bit
    from freewalk.walking import plan

    # (the share, by hand: none for a heel strike, a level one or tired's 0.03 rad toes-down
    # landing, half at 0.15 rad below (a smootherstep's middle), whole from 0.2; none where the
    # foot began the walk on the floor)
    strike = np.array([0.2, 0.0, -0.03, -0.1, -0.15, -0.2, -0.66])
    np.testing.assert_allclose(plan._forefoot_share(strike, np.ones(7, dtype=bool)),
                               [0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0], atol=1e-12)
    assert not np.any(plan._forefoot_share(strike, np.zeros(7, dtype=bool)))

    # (on its own: below FLAT_GLIDE_FC every constraint 4 foot glides, tested after this)
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)
    m, coach = _limp_walks(4)
    w, w_coach = _limp_walks(4, stepped=True)
    heel = _line_walks(1.0, 4)[0]
    limp_3 = _limp_walks(3)[0]
    monkeypatch.setattr(plan, "FLAT_GLIDE_TOE", False)
    m0 = _limp_walks(4)[0]
    w0 = _limp_walks(4, stepped=True)[0]
    # (a stepped walker's the same: 1.762 -> 1.553 times its coach's jitter, pops 2.60 ->
    # 1.02; the clip's 1.782 -> 1.573, 2.60 -> 1.04)
    p, p0 = smoothness_measures(w, w_coach), smoothness_measures(w0, w_coach)
    assert p0.pop_ratio > 1.5 and p.pop_ratio < p0.pop_ratio - 0.5, (p, p0)
    assert p.jitter_ratio < p0.jitter_ratio - 0.1, (p, p0)
    assert np.array_equal(heel.pose.positions, _line_walks(1.0, 4)[0].pose.positions)
    assert np.array_equal(limp_3.pose.positions, _limp_walks(3)[0].pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    # (without it 1.5 times its coach's largest second difference or more: a pop)
    assert s0.pop_ratio > 1.5 and s.pop_ratio < s0.pop_ratio - 0.5, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.1, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.05, (s, s0)
    assert r.sliding_max_mm <= r0.sliding_max_mm + 0.05, (r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.01, (r, r0)
    assert r.penetration_mm <= r0.penetration_mm + 0.01, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.02, (r, r0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)


def test_constraint_4_s_landed_feet_glide_to_rest_below_the_fastest_walks(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: constraint 4 held a landed foot where it struck (constraint 3's landing
    # glide was not at constraint 4: with the lay-flat it slid the foot 2-5 mm, session 24) while
    # its coach's foot drifted on. Below FLAT_GLIDE_FC (1.3 Hz; none from 1.6) every landed
    # foot glides to rest as constraint 3's and is laid flat on its anchors moved as far as
    # the glide moved its pivot: default VR 1.0 (5 s, line, C4) 1.391 -> 1.346 times its
    # coach's jitter, the largest slide as before (0.31 mm); at VR 2.5 (1.48 Hz, 0.36 of the
    # drift) the largest slide within issue 4's 2 mm; constraint 3 to the bit
    from freewalk.walking import plan

    # (the share of the drift, hand-worked: whole to 1.3 Hz, half at 1.45 Hz (a
    # smootherstep's middle), none from 1.6 Hz; a forefoot strike's whole at any speed)
    fcs = np.array([1.06, 1.3, 1.45, 1.6, 1.7])
    stance = plan._STANCE_AT_REST - plan._STANCE_PER_FC * fcs
    pitch = np.full((5, 2), 0.2)  # (heel strikes, the coach's foot level: its pitch 0.2)
    foot_x = np.zeros((5, 2, 3))
    foot_x[..., 0], foot_x[..., 2] = np.cos(0.2), np.sin(0.2)
    ch = type("Ch", (), {"pred": type("Pr", (), {"stance": stance})(),
                         "contact": np.ones((5, 2), dtype=bool),
                         "st": type("St", (), {"foot_x": foot_x})(),
                         "state": type("S", (), {"strike_pitch": pitch[0]})()})()
    pv = type("Pv", (), {"untilted": np.zeros((5, 2)), "swung": np.ones((5, 2), dtype=bool)})()
    monkeypatch.setattr(plan, "_at_strike", lambda ch, values, carried: values)
    np.testing.assert_allclose(np.asarray(plan._flat_glide_share(ch, pv))[:, 0],
                               [1.0, 1.0, 0.5, 0.0, 0.0], atol=1e-12)
    foot_x[..., 0], foot_x[..., 2] = np.cos(-0.5), np.sin(-0.5)  # (struck on its toes)
    np.testing.assert_allclose(plan._flat_glide_share(ch, pv), 1.0,
                               atol=1e-12)
    monkeypatch.undo()

    m, coach = _line_walks(1.0, 4)
    c3 = _line_walks(1.0, 3)[0]
    assert contact_measures(_line_walks(2.5, 4)[0]).sliding_max_mm <= 2.0
    monkeypatch.setattr(plan, "FLAT_GLIDE_FC", None)
    m0 = _line_walks(1.0, 4)[0]
    assert np.array_equal(c3.pose.positions, _line_walks(1.0, 3)[0].pose.positions)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    _others_held(s, s0, r, r0)
    assert r.sliding_mean_mm <= r0.sliding_mean_mm + 0.005, (r, r0)
    # (its price: RMSE to the coach 4.12 -> 4.19 deg)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.1, (r, r0)
    assert r.correction_jump_deg <= r0.correction_jump_deg + 0.05, (r, r0)

def test_the_bumpy_ramp_reads_its_swing_ground_at_the_foreseen_landing(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: the ground a swinging foot is raised to (SWING_GROUND's half) is read under
    # its landing foreseen from its held heel and the cycle length (SWING_GROUND_LANDING),
    # over the mean ground about the body by then, blended into the body's ground now over
    # the swing's last 0.3: fixed over the swing but for that blend. Before, it was the floor
    # around the coach's ball blended into the floor under its heel, which the heel sweeping
    # over the bumps moved by up to 4 mm a frame. 6 s: VR 1.0 pops 1.90 -> 1.27 x, jitter
    # 2.079 -> 2.018 x, jump 3.96 -> 3.73 deg; VR 1.4 jump 5.01 -> 4.55 deg, jitter 1.852 ->
    # 1.859 x (RMSE 4.55 -> 4.60 deg, under issue 4's 5)
    s, r = _bumpy_ramp_case(monkeypatch, 1.0, SWING_GROUND_LANDING=True)
    s0, r0 = _bumpy_ramp_case(monkeypatch, 1.0, SWING_GROUND_LANDING=False)
    assert s.pop_ratio < s0.pop_ratio - 0.4, (s, s0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.03, (s, s0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.1, (r, r0)
    _field_rest_held(s, s0, r, r0)
    s, r = _bumpy_ramp_case(monkeypatch, 1.4, SWING_GROUND_LANDING=True)
    s0, r0 = _bumpy_ramp_case(monkeypatch, 1.4, SWING_GROUND_LANDING=False)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.3, (r, r0)
    assert s.jitter_ratio < s0.jitter_ratio + 0.015, (s, s0)
    assert s.pop_ratio <= s0.pop_ratio + 0.02 and s.landing_excess_mm <= s0.landing_excess_mm + 0.1
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg < 5.0, r


def test_a_tired_walk_up_the_bumpy_ramp_lands_from_its_foreseen_ground_smoothly(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: the tired gait's body is not midway between its feet at the strike, so the
    # body's ground read there (SWING_GROUND_LANDING) is not the one it has when the foot
    # lands; blended into the body's ground at the frame over the swing's last 0.3, the foot
    # comes into its landing as before (8 s, VR 1.0: pops 2.17 x without the landing's read,
    # 2.71 with it unblended, 2.20 blended; jitter 2.063 -> 2.044 x)
    from freewalk.walking import plan

    floor = ramp_and_bumps()
    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "floor": floor, "style": "tired"}
    coach = walk_clip(8.0, 60, constraint=0, **kw)
    got = []
    for on in (True, False):
        monkeypatch.setattr(plan, "SWING_GROUND_LANDING", on)
        m = walk_clip(8.0, 60, constraint=5, **kw)
        got.append((smoothness_measures(m, coach), contact_measures(m, floor)))
    (s, r), (s0, r0) = got
    assert s.pop_ratio <= s0.pop_ratio + 0.05, (s, s0)
    assert s.jitter_ratio <= s0.jitter_ratio, (s, s0)
    assert s.landing_excess_mm <= s0.landing_excess_mm + 0.1, (s, s0)
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= r0.coach_rmse_deg + 0.05, (r, r0)


def test_the_slowest_walks_toes_come_down_through_a_shorter_filter(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: a swinging foot's toes, turned up about its heel while its coach's toes are
    # under the clearance, come down again through a filter (TOES_UP_TIME, 0.04 s) once the
    # need is gone. Below 0.45 Hz the filter takes TOES_UP_TIME_SLOW (0.01 s), blended by a
    # smootherstep of fc to TOES_UP_TIME by 0.55 Hz (fc read from the support's share as the
    # paper's law Ds% = 0.752 - 0.143 fc, 3.3, gives it): at VR 0.3 the held lift outlasted its
    # coach's need by many frames. Default gait, VR 0.3, 5 s, line, C3, with and without:
    # jitter 1.302 -> 1.283 times its coach's, pops 1.025 -> 0.999, RMSE 4.29 -> 4.25 deg, the
    # largest jump 1.08 -> 1.36 deg, the largest slide 0.14 mm either way; VR 0.6 and 1.4
    # (outside the gate) the same to the bit
    from types import SimpleNamespace
    from typing import cast

    from freewalk.walking import plan

    fc = np.array([0.3, 0.45, 0.5, 0.55, 0.62, 1.4])
    ch = cast(plan.Chunk, SimpleNamespace(pred=SimpleNamespace(stance=0.752 - 0.143 * fc),
                                          contact=np.zeros((6, 2), dtype=bool)))
    tau = np.asarray(plan._toes_up_time(ch))[:, 0]  # (per foot: both the same)
    slow, fast = plan.TOES_UP_TIME_SLOW, plan.TOES_UP_TIME
    np.testing.assert_allclose(tau[:3], [slow, slow, 0.5 * (slow + fast)], rtol=0.0, atol=1e-9)
    assert np.all(tau[3:] == fast)  # (exactly: the fast walks' bits)
    s, s0, r, r0 = _gated_change(monkeypatch, 0.3, (0.6, 1.4), {"TOES_UP_TIME_SLOW": fast})
    assert s.jitter_ratio < s0.jitter_ratio - 0.01, (s, s0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg, (r, r0)
    # (issue 10's target for the correction's largest jump is 3 deg)
    assert r.correction_jump_deg <= min(r0.correction_jump_deg + 0.35, 2.0), (r, r0)

def test_a_fast_walk_lifts_its_toes_less_at_take_off(monkeypatch: pytest.MonkeyPatch) -> None:
    # session 25: above 1.1 Hz (whole by 1.22, VR 1.8) the toes' lift at take-off goes by a
    # smootherstep of the cycle frequency from LEAVE_TOES (3 mm) to LEAVE_TOES_FAST (1 mm).
    # Default line, 5 s, C3: VR 2.5 jitter 1.250 -> 1.233 times its coach's, largest jump
    # 4.14 -> 4.01 deg (the take-off's ankle), RMSE 4.191 -> 4.185 deg, pops 0.934 -> 0.950;
    # VR 1.8 jitter 1.159 -> 1.137; the stepped walker at VR 2.5 (4 s) 1.232 -> 1.216; VR 1.4
    # (1.06 Hz) to the bit
    from freewalk.walking import plan
    from freewalk.walking.targets_kernel import leaving_rows

    # (the lift at a cycle frequency fc, over the lift at 1.0 Hz, below every band: the
    # kernel's other factors, the same for both, cancel; hand-worked, a smootherstep of the
    # band's middle (1.16 Hz) is 1/2, of its top and above 1)
    def lift(fc: float) -> float:
        stance = np.array([[plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc]])
        phase = stance - 0.01
        up, tilt = np.empty((1, 1)), np.empty((1, 1))
        leaving_rows(phase, stance, phase[0] - 0.01, np.array([1.0 / 60.0]),
                     np.ones((1, 1), dtype=np.bool_), np.ones((1, 1)), np.zeros((1, 1)),
                     plan._LEAVE_CONSTS.at(False), up, tilt)
        return float(tilt[0, 0])

    toes, fast = plan.LEAVE_TOES, plan.LEAVE_TOES_FAST
    assert lift(1.0) > 0.0
    assert lift(1.06) == lift(1.0)
    np.testing.assert_allclose(
        [lift(1.16) / lift(1.0), lift(1.22) / lift(1.0), lift(1.48) / lift(1.0)],
        [(toes + fast) / 2.0 / toes, fast / toes, fast / toes], rtol=1e-9)

    m, coach = _line_walks(2.5)
    fast_18, coach_18 = _line_walks(1.8)
    walker, walker_coach = (record(Walker(vr=2.5, constraint=k), 4.0) for k in (3, 0))
    monkeypatch.setattr(plan, "LEAVE_TOES_FAST", plan.LEAVE_TOES)
    m0 = _line_walks(2.5)[0]
    walker0 = record(Walker(vr=2.5, constraint=3), 4.0)
    s, s0 = smoothness_measures(m, coach), smoothness_measures(m0, coach)
    r, r0 = contact_measures(m), contact_measures(m0)
    _others_held(s, s0, r, r0)
    assert s.jitter_ratio < s0.jitter_ratio - 0.01, (s, s0)
    assert r.correction_jump_deg < r0.correction_jump_deg - 0.08, (r, r0)
    assert r.coach_rmse_deg <= r0.coach_rmse_deg + 0.005, (r, r0)
    assert (smoothness_measures(fast_18, coach_18).jitter_ratio
            < smoothness_measures(_line_walks(1.8)[0], coach_18).jitter_ratio - 0.01)
    assert (smoothness_measures(walker, walker_coach).jitter_ratio
            < smoothness_measures(walker0, walker_coach).jitter_ratio - 0.01)
    slow = _line_walks(1.4)[0]
    monkeypatch.setattr(plan, "LEAVE_TOES_FAST", fast)
    assert np.array_equal(slow.pose.positions, _line_walks(1.4)[0].pose.positions)
