"""The swing's lift compiled in :mod:`freewalk.walking.swing_lift_kernel` against the NumPy
expressions of plan._swing_lift it replaced, to the bit (NaN at the same places, the other
values' int64 views, the sign of zero too): the follow of the pelvis offset, the lift carried
into a contact (from the chunk's last swing frame or from the chunk before), the targets'
heights after the landed lift, the clearance and the floor's softplus; on random inputs (NaN
among them, both sides of every branch: in contact or not, released or never, a swing frame
in the chunk before a contact or none, the level and uneven variants and the phases' one,
no foot swinging, lifts of -0.0 and 0.0 tied in the maximum), with and without a batch axis,
and on the chunks of real walks (Walkers at constraint 3, 4 and 5 on the bumpy ramp, a crowd
of 6 at constraint 3)."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker


def smootherstep_np(u: FloatArray) -> FloatArray:
    """6 u^5 - 15 u^4 + 10 u^3 in Horner's order, in NumPy."""
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))


def numpy_swing_lift(ch: Any, tg: Any, rel: Any, dz: FloatArray,
                     pitch: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """``plan._swing_lift`` before it was compiled, one array operation at a time (the
    clearance by ``plan._swing_clearance``, as it called it; ``Chunk.landed`` and
    ``supports.last_index`` written out); with a strike ``pitch``, the clearance's softplus
    widened by session 24's push (:func:`numpy_widened_clearance`)."""
    contact = ch.contact
    follow = np.where(contact | (rel.phase < 0.0), 0.0,
                      smootherstep_np(np.clip(rel.part / plan.FOLLOW_SPAN, 0.0, 1.0)))
    swing_lift = follow * dz[..., None]
    pushed = np.asarray(swing_lift)
    if ch.variant.uneven:
        swing_lift = swing_lift - tg.raised
    idx = np.arange(contact.shape[0]).reshape((-1,) + (1,) * (contact.ndim - 1))
    marks = np.where(~contact, idx, -1)
    k_swing = marks if contact.shape[0] == 1 else np.maximum.accumulate(marks, axis=0)
    landed_lift = np.where(k_swing >= 0,
                           swing_lift if swing_lift.shape[0] == 1
                           else np.take_along_axis(swing_lift, np.maximum(k_swing, 0), axis=0),
                           ch.state.swing_lift[None])
    landed = smootherstep_np(np.clip(ch.sup.since / plan.LAND_EASE, 0.0, 1.0))
    ease = np.zeros(contact.shape) if ch.variant.phases else 1.0 - landed
    pts, ground = tg.points, tg.ground
    pts[..., 2] += np.where(contact, np.maximum(landed_lift, 0.0) * ease, swing_lift)[..., None]
    if pitch is None:
        pts[..., 2] += plan._swing_clearance(tg.free, pts, ground, tg.clear)[..., None]
    else:
        pts[..., 2] += numpy_widened_clearance(tg, pts, pushed, pitch)[..., None]
    width = np.where(contact, plan.HOVER_SOFTNESS, plan.FLOOR_SOFTNESS)[..., None]
    pts[..., 2] = ground + width * np.logaddexp(0.0, (pts[..., 2] - ground) / width)
    return np.asarray(swing_lift), np.asarray(landed_lift)


def numpy_widened_clearance(tg: Any, pts: FloatArray, pushed: FloatArray, pitch: FloatArray
                            ) -> FloatArray:
    """Session 24's clearance of the free feet, 0 for the others: the smooth maximum
    (CLEAR_SOFTNESS) of the points' shortfalls under ``tg.clear``, through a softplus of
    CLEAR_SOFTNESS + k d, d the follow's push down (``-pushed`` where positive), k
    CLEAR_PUSH_SOFTNESS times a smootherstep of the strike's ``pitch`` in size over
    CLEAR_PUSH_PITCH (written out: NumPy's exp, sum and log of the shortfalls)."""
    w = plan.CLEAR_SOFTNESS
    lo, hi = plan.CLEAR_PUSH_PITCH
    k = plan.CLEAR_PUSH_SOFTNESS * smootherstep_np(np.clip((np.abs(pitch) - lo) / (hi - lo),
                                                           0.0, 1.0))
    wide = np.where((k > 0.0) & (pushed < 0.0), w + k * -pushed, w)
    short = tg.ground + tg.clear[..., None] - pts[..., 2]
    top = np.max(short, axis=-1)
    smooth = top + w * np.log(np.add.reduce(np.exp((short - top[..., None]) / w), axis=-1))
    return np.asarray(np.where(tg.free, wide * np.logaddexp(0.0, smooth / wide), 0.0))


def random_swing(rng: np.random.Generator, shape: tuple[int, ...], uneven: bool,
                 phases: bool, swinging: bool = True) -> tuple[Any, Any, Any, FloatArray]:
    """A chunk's, targets', release's stand-ins of per-foot ``shape`` (F, ..., 2) and the
    pelvis offset (F, ...), NaN in a few values of each input; never released feet, parts of
    the swing below 0 and beyond its end, lifts carried of 0.0, -0.0 and NaN, heights of
    -0.0. No foot swings unless ``swinging``."""
    def nan_in(x: FloatArray, k: int = 2) -> FloatArray:
        x.reshape(-1)[rng.integers(0, x.size, k)] = np.nan
        return x

    def signed_zeros(x: FloatArray) -> FloatArray:
        z = rng.random(x.shape) < 0.2
        x[z] = np.where(rng.random(int(z.sum())) < 0.5, 0.0, -0.0)
        return x

    contact = rng.random(shape) < 0.5
    phase = np.where(rng.random(shape) < 0.3, -1.0, rng.uniform(0.0, 1.0, size=shape))
    part = nan_in(rng.uniform(-0.2, 1.4, size=shape))
    dz = nan_in(signed_zeros(rng.uniform(-0.03, 0.01, size=shape[:-1])), 1)
    carried = nan_in(signed_zeros(rng.uniform(-0.01, 0.02, size=shape[1:])), 1)
    since = nan_in(rng.uniform(-0.02, 0.3, size=shape))
    ground = nan_in(rng.uniform(-0.01, 0.01, size=(*shape, 4)), 1)
    pts = rng.uniform(-0.02, 0.05, size=(*shape, 4, 3))
    pts[..., 2] = signed_zeros(nan_in(pts[..., 2].copy(), 1))
    free = ~contact & (rng.random(shape) < 0.8) if swinging else np.zeros(shape, bool)
    ch = SimpleNamespace(contact=contact, sup=SimpleNamespace(since=since),
                         variant=SimpleNamespace(uneven=uneven, phases=phases),
                         state=SimpleNamespace(swing_lift=carried))
    tg = SimpleNamespace(points=pts, ground=ground, free=free,
                         clear=nan_in(rng.uniform(0.0, 0.03, size=shape), 1),
                         raised=signed_zeros(nan_in(rng.uniform(0.0, 0.02, size=shape), 1)))
    rel = SimpleNamespace(phase=phase, part=part)
    return ch, tg, rel, dz


def check(ch: Any, tg: Any, rel: Any, dz: FloatArray, copy: Any,
          pitch: FloatArray | None = None) -> None:
    """``plan._swing_lift`` and the NumPy expressions on copies of the targets' points: the
    same lifts and the same points, to the bit."""
    p0 = tg.points.copy()
    mine, theirs = copy(tg, p0.copy()), copy(tg, p0.copy())
    got = plan._swing_lift(cast(plan.Chunk, ch), mine, rel, dz, pitch)
    want = numpy_swing_lift(ch, theirs, rel, dz, pitch)
    for g, x in zip(got, want, strict=True):
        assert_same_bits(g, x)
    assert_same_bits(mine.points, theirs.points)


def _namespace_copy(tg: Any, points: FloatArray) -> Any:
    """The stand-in targets with their own points."""
    return SimpleNamespace(**{**vars(tg), "points": points})


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("uneven, phases", [(False, False), (True, False), (False, True)])
def test_swing_lift_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...],
                                                        uneven: bool, phases: bool) -> None:
    rng = np.random.default_rng(17)
    for k in range(30):
        ch, tg, rel, dz = random_swing(rng, shape, uneven, phases, swinging=k % 5 != 0)
        check(ch, tg, rel, dz, _namespace_copy)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("uneven, phases", [(False, False), (True, False), (False, True)])
def test_the_widened_clearance_is_the_numpy_expressions_to_the_bit(
        shape: tuple[int, ...], uneven: bool, phases: bool) -> None:
    """Session 24: with strike pitches below, within and beyond CLEAR_PUSH_PITCH, of both
    signs, and NaN."""
    rng = np.random.default_rng(24)
    lo, hi = plan.CLEAR_PUSH_PITCH
    sizes = []
    for k in range(30):
        ch, tg, rel, dz = random_swing(rng, shape, uneven, phases, swinging=k % 5 != 0)
        pitch = rng.choice([-1.0, 1.0], size=shape) * rng.uniform(0.0, 2.0 * hi, size=shape)
        pitch.reshape(-1)[rng.integers(0, pitch.size, 1)] = np.nan
        check(ch, tg, rel, dz, _namespace_copy, pitch)
        sizes.append(np.abs(pitch).reshape(-1))
    met = np.concatenate(sizes)
    assert (met < lo).any() and ((met > lo) & (met < hi)).any() and (met > hi).any()


def test_the_random_inputs_meet_both_sides_of_every_branch() -> None:
    """In contact and not, released and never, a swing frame before a contact in the chunk
    and none (the carried lift), the follow's part below, within and beyond [0, 1], the
    maximum's tie of -0.0 with 0.0, heights of -0.0: the branches checked above."""
    rng = np.random.default_rng(17)
    ch, tg, rel, dz = random_swing(rng, (5, 7, 2), False, False)
    c = ch.contact
    assert c.any() and (~c).any() and (rel.phase < 0.0).any() and (rel.phase >= 0.0).any()
    swung_before = np.maximum.accumulate(np.where(~c, 1, 0), axis=0) > 0
    assert (c & swung_before).any() and (c & ~swung_before).any()
    u = rel.part / plan.FOLLOW_SPAN
    assert (u < 0.0).any() and ((u > 0.0) & (u < 1.0)).any() and (u > 1.0).any()
    _, landed = numpy_swing_lift(ch, _namespace_copy(tg, tg.points.copy()), rel, dz)
    neg_zero = (landed == 0.0) & np.signbit(landed)
    assert (c & neg_zero).any()
    assert (np.signbit(tg.points[..., 2]) & (tg.points[..., 2] == 0.0)).any()


@pytest.mark.parametrize("constraint, walkers, bumpy", [(3, 0, False), (4, 0, False),
                                                        (5, 0, True), (3, 6, False)])
def test_swing_lift_of_real_walks_to_the_bit(constraint: int, walkers: int, bumpy: bool,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[Any, ...]] = []
    real = plan._swing_lift

    def spy(ch: plan.Chunk, tg: plan.Targets, rel: plan.Release, dz: FloatArray,
            pitch: FloatArray | None = None) -> Any:
        seen.append((ch, replace(tg, points=tg.points.copy()), rel, dz, pitch))
        return real(ch, tg, rel, dz, pitch)

    monkeypatch.setattr(plan, "_swing_lift", spy)
    floor = ramp_and_bumps() if bumpy else None
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2, floor=floor))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90 and seen[0][0].variant.uneven == bumpy
    assert any(p is not None and (np.abs(p) > plan.CLEAR_PUSH_PITCH[1]).any()
               for *_, p in seen)  # (the widened clearance met)
    for ch, tg, rel, dz, pitch in seen:
        check(ch, tg, rel, dz, lambda t, p: replace(t, points=p), pitch)


def numpy_raised(contact: Any, pts: FloatArray, ankles: FloatArray, ground: FloatArray,
                 raise_by: FloatArray, leave_up: FloatArray | None) -> FloatArray:
    """The end of ``plan._targets`` before it was compiled (``plan._raised``), one array
    operation at a time."""
    if leave_up is not None:
        raise_by = raise_by + leave_up
    pts[..., 2] += raise_by[..., None]
    width = np.where(contact, plan.HOVER_SOFTNESS, plan.FLOOR_SOFTNESS)[..., None]
    pts[..., 2] = ground + width * np.logaddexp(0.0, (pts[..., 2] - ground) / width)
    ankles[..., 2] += raise_by
    return np.asarray(raise_by)


def check_raised(contact: Any, pts: FloatArray, ankles: FloatArray, ground: FloatArray,
                 raise_by: FloatArray, leave_up: FloatArray | None) -> None:
    """``plan._raised`` and the NumPy expressions on copies of the points and ankles: the
    same lift, points and ankles, to the bit."""
    p1, a1, p2, a2 = pts.copy(), ankles.copy(), pts.copy(), ankles.copy()
    got = plan._raised(contact, p1, a1, ground, raise_by, leave_up)
    want = numpy_raised(contact, p2, a2, ground, raise_by, leave_up)
    for g, x in ((got, want), (p1, p2), (a1, a2)):
        assert_same_bits(g, x)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("leaving", [False, True])
def test_raised_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], leaving: bool
                                                    ) -> None:
    rng = np.random.default_rng(17)
    for _ in range(30):
        ch, tg, _, _ = random_swing(rng, shape, False, False)
        ankles = rng.uniform(0.0, 0.1, size=(*shape, 3))
        ankles[..., 2] = tg.raised[::-1].copy()  # (-0.0 heights among them)
        up = -tg.clear if leaving else None  # (NaN, -0.0 and 0.0 among them)
        check_raised(ch.contact, tg.points, ankles, tg.ground, tg.raised, up)


@pytest.mark.parametrize("constraint, walkers, bumpy", [(3, 0, False), (4, 0, False),
                                                        (5, 0, True), (3, 6, False)])
def test_raised_of_real_walks_to_the_bit(constraint: int, walkers: int, bumpy: bool,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[Any, ...]] = []
    real = plan._raised

    def spy(contact: Any, pts: FloatArray, ankles: FloatArray, ground: FloatArray,
            raise_by: FloatArray, leave_up: FloatArray | None) -> FloatArray:
        seen.append((contact, pts.copy(), ankles.copy(), ground, raise_by, leave_up))
        return real(contact, pts, ankles, ground, raise_by, leave_up)

    monkeypatch.setattr(plan, "_raised", spy)
    # (the stage-by-stage form, whose stages these spies see: on a level floor the step
    # takes the one compiled call, checked against it in test_targets_glue.py)
    monkeypatch.setattr(plan, "_targets_level", plan._targets_staged)
    floor = ramp_and_bumps() if bumpy else None
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2, floor=floor))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90
    # (leaving: level floors, and a height field with LEAVE_FIELD, session 24)
    assert any(s[5] is not None for s in seen) == (not bumpy or plan.LEAVE_FIELD)
    for args in seen:
        check_raised(*args)


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
def test_swing_lift_writes_back_points_not_contiguous() -> None:
    """Targets' points in a strided view (not C-contiguous) are moved in place all the
    same."""
    rng = np.random.default_rng(5)
    ch, tg, rel, dz = random_swing(rng, (6, 3, 2), False, False)

    def strided(t: Any, points: FloatArray) -> Any:
        wide = np.zeros((*points.shape[:-1], 6))
        wide[..., ::2] = points
        view = wide[..., ::2]
        assert not view.flags.c_contiguous
        return _namespace_copy(t, view)

    check(ch, tg, rel, dz, strided)
