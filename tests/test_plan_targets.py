"""The targets' terms compiled in :mod:`freewalk.walking.targets_kernel` against the NumPy
expressions of plan._targets they replaced, to the bit (NaN at the same places, the other
values' int64 views): the swing's clearance, the feet swinging and the targets' headings
(plan._swing_clear: released or never, in contact or not, level floors and a height field),
the toes' turn about the heel (plan._toes_tilt: lifts within, below and beyond the clip, arms
below the millimetre), a foot about to take off (plan._leaving, with the legs' t% per second
that plan._phase_rate computed) on random inputs (NaN among them, both sides of every
branch: in contact or not, before the support state's end or after, frames of no time, t%
standing still and wrapping round a cycle, the toes' lift and a foot laid flat without it),
with and without a batch axis, and on the chunks of real walks (constraint 3 and the flat
feet of constraint 4; a height field, constraint 5, does not lift a leaving foot)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import BoolArray, FloatArray
from freewalk.model.floor import FlatFloor, LevelFloor, ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker


def smootherstep_np(u: FloatArray) -> FloatArray:
    """6 u^5 - 15 u^4 + 10 u^3 in Horner's order, in NumPy."""
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))


def numpy_phase_rate(ch: Any) -> FloatArray:
    """``plan._phase_rate`` before it was compiled, one array operation at a time."""
    phase = ch.pred.cycle.phase
    prev = np.concatenate([np.broadcast_to(ch.state.last_phase, phase.shape[1:])[None],
                           phase[:-1]], 0)
    dt = ch.steps.reshape((-1,) + (1,) * (phase.ndim - 1))
    rate = np.mod(phase - prev, 1.0) / np.where(dt > 0.0, dt, 1.0)
    return np.asarray(np.where((dt > 0.0) & (rate > 0.0), rate, 1.0))


def numpy_leaving(ch: Any, height: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``plan._leaving`` before it was compiled, one array operation at a time."""
    phase = ch.pred.cycle.phase
    before = phase - np.asarray(ch.pred.stance)[..., None]
    low: FloatArray | float = 1.0
    if plan.LEAVE_HIGH_SPAN > 0.0:
        low = 1.0 - smootherstep_np(np.clip((height - plan.LEAVE_HIGH)
                                            / plan.LEAVE_HIGH_SPAN, 0.0, 1.0))
    share = np.where(ch.contact & (before < 0.0),
                     smootherstep_np(np.clip(ch.sup.since / plan.LEAVE_AGE, 0.0, 1.0)) * low,
                     0.0)
    toes = 0.0 if ch.variant.flat else plan.LEAVE_TOES
    lift = plan.LEAVE_LIFT_FLAT if ch.variant.flat else plan.LEAVE_LIFT
    span = plan.LEAVE_SPAN_FLAT if ch.variant.flat else plan.LEAVE_SPAN
    up = lift * smootherstep_np(np.clip(before / span + 1.0, 0.0, 1.0))
    if toes <= 0.0:
        return np.asarray(up * share), np.zeros(share.shape)
    u = ((before / numpy_phase_rate(ch) + plan.LEAVE_TOES_BEFORE)
         / (plan.LEAVE_TOES_BEFORE + plan.LEAVE_TOES_AFTER))
    # (session 19: the slowest walks' toes' lift, LEAVE_TOES_SLOW below LEAVE_TOES_SLOW_FC)
    fc = (plan._STANCE_AT_REST - np.asarray(ch.pred.stance)[..., None]) / plan._STANCE_PER_FC
    lo, hi = plan.LEAVE_TOES_SLOW_FC
    slow = 1.0 - smootherstep_np(np.clip((fc - lo) / (hi - lo), 0.0, 1.0))
    # (session 25: the fast walks', LEAVE_TOES_FAST above LEAVE_TOES_FAST_FC, their share
    # taken as one less the slow share over that band, as the kernel takes it)
    lo, hi = plan.LEAVE_TOES_FAST_FC
    fast = 1.0 - (1.0 - smootherstep_np(np.clip((fc - lo) / (hi - lo), 0.0, 1.0)))
    toes_rows = (toes + (plan.LEAVE_TOES_SLOW - plan.LEAVE_TOES) * slow
                 + (plan.LEAVE_TOES_FAST - plan.LEAVE_TOES) * fast)
    return (np.asarray(up * share),
            np.asarray(toes_rows * smootherstep_np(np.clip(u, 0.0, 1.0)) * share))


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...], flat: bool
                 ) -> tuple[Any, FloatArray]:
    """A chunk's stand-in of per-foot ``shape`` (F, ..., 2) and the feet's lowest points'
    heights, NaN in a few values of each input; frames of no time (0 and -0.0 seconds) and
    t% standing still or going back across a cycle's end among them."""
    def nan_in(x: FloatArray) -> FloatArray:
        x.reshape(-1)[rng.integers(0, x.size, 2)] = np.nan
        return x

    frames = shape[0]
    phase = rng.uniform(0.3, 0.8, size=shape)
    last = rng.uniform(0.3, 0.8, size=shape[1:])
    phase.reshape(frames, -1)[:, 0] = last.reshape(-1)[0]  # (t% standing still)
    wrap = rng.random(shape) < 0.2
    phase[wrap] = rng.uniform(0.0, 0.05, size=int(wrap.sum()))  # (past a cycle's end)
    steps = rng.uniform(0.005, 0.03, size=frames)
    steps[rng.random(frames) < 0.3] = 0.0
    if frames > 2:
        steps[1] = -0.0
    ch = SimpleNamespace(
        pred=SimpleNamespace(cycle=SimpleNamespace(phase=nan_in(phase)),
                             stance=nan_in(rng.uniform(0.55, 0.7, size=shape[:-1]))),
        contact=rng.random(shape) < 0.7, sup=SimpleNamespace(
            since=nan_in(rng.uniform(-0.02, 0.2, size=shape))),
        state=SimpleNamespace(last_phase=nan_in(last)), steps=steps,
        variant=SimpleNamespace(flat=flat))
    height = nan_in(rng.uniform(0.0, 0.01, size=shape))
    return ch, height


@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("flat", [False, True])
def test_leaving_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], flat: bool
                                                     ) -> None:
    rng = np.random.default_rng(17)
    for _ in range(30):
        ch, height = random_chunk(rng, shape, flat)
        got = plan._leaving(cast(plan.Chunk, ch), height)
        for g, want in zip(got, numpy_leaving(ch, height), strict=True):
            assert_same_bits(g, want)


def test_the_random_chunks_meet_both_sides_of_every_branch() -> None:
    """In contact before the support state's end and not, frames of time and of none, t%
    rising, standing still and wrapping, the band of heights inside and beyond: the branches
    checked above."""
    rng = np.random.default_rng(17)
    ch, height = random_chunk(rng, (5, 7, 2), False)
    before = ch.pred.cycle.phase - ch.pred.stance[..., None]
    on = ch.contact & (before < 0.0)
    assert on.any() and (~on).any()
    assert (ch.steps == 0.0).any() and (ch.steps > 0.0).any()
    prev = np.concatenate([ch.state.last_phase[None], ch.pred.cycle.phase[:-1]], 0)
    rise = ch.pred.cycle.phase - prev
    assert (rise > 0.0).any() and (rise == 0.0).any() and (rise < 0.0).any()
    band = (height - plan.LEAVE_HIGH) / plan.LEAVE_HIGH_SPAN
    assert (band < 0.0).any() and ((band > 0.0) & (band < 1.0)).any() and (band > 1.0).any()
    u = ((before / numpy_phase_rate(ch) + plan.LEAVE_TOES_BEFORE)
         / (plan.LEAVE_TOES_BEFORE + plan.LEAVE_TOES_AFTER))
    assert ((u > 0.0) & (u < 1.0)).any()
    fc = (plan._STANCE_AT_REST - ch.pred.stance) / plan._STANCE_PER_FC
    for lo, hi in (plan.LEAVE_TOES_SLOW_FC, plan.LEAVE_TOES_FAST_FC):
        assert (fc < lo).any() and ((fc > lo) & (fc < hi)).any() and (fc > hi).any()


@pytest.mark.parametrize("constraint, walkers", [(3, 0), (4, 0), (3, 6)])
def test_leaving_of_real_walks_to_the_bit(constraint: int, walkers: int,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[plan.Chunk, FloatArray]] = []
    real = plan._leaving

    def spy(ch: plan.Chunk, height: FloatArray) -> Any:
        seen.append((ch, height))
        return real(ch, height)

    monkeypatch.setattr(plan, "_leaving", spy)
    # (the stage-by-stage form, whose stages these spies see: on a level floor the step
    # takes the one compiled call, checked against it in test_targets_glue.py)
    monkeypatch.setattr(plan, "_targets_level", plan._targets_staged)
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90 and seen[0][0].variant.flat == (constraint == 4)
    lifted = False
    for ch, height in seen:
        got = plan._leaving(ch, height)
        want = numpy_leaving(ch, height)
        for g, x in zip(got, want, strict=True):
            assert_same_bits(g, x)
        lifted |= bool((want[0] > 0.0).any())
    assert lifted


def numpy_swing_clear(ch: Any, off: FloatArray, rel: Any
                      ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The lines of ``plan._targets`` that ``plan._swing_clear`` replaced, one array
    operation at a time."""
    level = isinstance(ch.pred.floor, (FlatFloor, LevelFloor))
    start, span = (plan.LIFT_START, plan.LIFT_SPAN) if level else (0.0, plan.LIFT_SPAN_FIELD)
    lam_z = start + (1.0 - start) * smootherstep_np(np.clip(rel.progress / span, 0.0, 1.0))
    never = ~rel.seen & (ch.state.release_phase[None] < 0.0) & ch.pred.cycle.support
    heading_c = ch.coach_heading + off[..., 5]
    clear = np.where(ch.contact | never, 0.0, plan.SWING_LIFT * lam_z)
    swinging = ~(ch.contact | never)
    return clear, swinging, heading_c


def horizontal_arm(pts: FloatArray, heel: FloatArray) -> FloatArray:
    """The toes' horizontal distance from the heel as the plan's distance computed it: the
    square root of the squared differences added left to right (``np.add.reduce``)."""
    d = (pts[..., 3, :] - heel)[..., :2]
    return np.asarray(np.sqrt(np.add.reduce(d * d, axis=-1)))


def numpy_toes_tilt(pts: FloatArray, heel: FloatArray, toes_up: FloatArray,
                    heading: FloatArray) -> FloatArray:
    """The lines of ``plan._targets`` that ``plan._toes_tilt`` replaced (the horizontal
    distance as plan._distance computed it, the square root of the squares added left to right,
    and the lateral axis as plan._lateral computes it)."""
    arm_t = np.maximum(horizontal_arm(pts, heel), 1e-3)
    return np.asarray(-np.clip(toes_up / arm_t, 0.0, plan.TOES_UP_MAX)[..., None]
                      * plan._lateral(heading))


def random_release(rng: np.random.Generator, shape: tuple[int, ...], level: bool
                   ) -> tuple[Any, FloatArray, Any]:
    """A chunk's, offset's and release's stand-ins of per-foot ``shape`` (F, ..., 2): NaN in
    a few progresses and headings, progress before, within and past the lift's span."""
    progress = rng.uniform(-0.1, 1.2, size=shape)
    progress.reshape(-1)[rng.integers(0, progress.size, 2)] = np.nan
    heading = rng.uniform(-4.0, 4.0, size=shape)
    heading.reshape(-1)[rng.integers(0, heading.size)] = np.nan
    off = rng.normal(scale=0.3, size=(*shape, 7))
    off.reshape(-1)[rng.integers(0, off.size, 3)] = np.nan
    ch = SimpleNamespace(
        pred=SimpleNamespace(floor=FlatFloor() if level else ramp_and_bumps(),
                             cycle=SimpleNamespace(support=rng.random(shape) < 0.5)),
        state=SimpleNamespace(release_phase=np.where(rng.random(shape[1:]) < 0.5, -1.0,
                                                     rng.uniform(0.0, 1.0, size=shape[1:]))),
        contact=rng.random(shape) < 0.4, coach_heading=heading)
    rel = SimpleNamespace(progress=progress, seen=rng.random(shape) < 0.5)
    return ch, off, rel


@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("level", [True, False])
def test_swing_clear_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], level: bool
                                                         ) -> None:
    rng = np.random.default_rng(18)
    never_seen = False
    for _ in range(30):
        ch, off, rel = random_release(rng, shape, level)
        clear, swinging, heading = plan._swing_clear(cast(plan.Chunk, ch), off,
                                                     cast(plan.Release, rel))
        want = numpy_swing_clear(ch, off, rel)
        assert_same_bits(clear, want[0])
        np.testing.assert_array_equal(swinging, want[1])
        assert swinging.dtype == bool
        assert_same_bits(heading, want[2])
        never_seen |= bool((~ch.contact & ~swinging).any() and swinging.any())
    assert never_seen


@pytest.mark.parametrize("shape", [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
def test_toes_tilt_is_the_numpy_expression_to_the_bit(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(19)
    for _ in range(30):
        pts = rng.normal(scale=0.1, size=(*shape, 4, 3))
        heel = rng.normal(scale=0.1, size=(*shape, 3))
        near = rng.random(shape) < 0.2  # (arms below the millimetre)
        heel[near] = pts[near][:, 3] + rng.normal(scale=3e-4, size=(int(near.sum()), 3))
        toes_up = rng.normal(scale=0.03, size=shape)
        toes_up.reshape(-1)[0] = -0.0
        for x in (pts, heel, toes_up):
            x.reshape(-1)[rng.integers(0, x.size)] = np.nan
        heading = rng.uniform(-4.0, 4.0, size=shape)
        got = plan._toes_tilt(pts, heel, toes_up, heading)
        assert_same_bits(got, numpy_toes_tilt(pts, heel, toes_up, heading))
    ratio = toes_up / np.maximum(horizontal_arm(pts, heel), 1e-3)
    if ratio.size > 20:
        assert (ratio < 0.0).any() and (ratio > plan.TOES_UP_MAX).any()
        assert ((ratio > 0.0) & (ratio < plan.TOES_UP_MAX)).any() and near.any()


@pytest.mark.parametrize("constraint, walkers", [(3, 0), (4, 0), (5, 0), (3, 6)])
def test_swing_clear_and_toes_tilt_of_real_walks_to_the_bit(
        constraint: int, walkers: int, monkeypatch: pytest.MonkeyPatch) -> None:
    clears: list[tuple[Any, ...]] = []
    tilts: list[tuple[Any, ...]] = []
    real_clear, real_tilt = plan._swing_clear, plan._toes_tilt

    def spy_clear(*args: Any) -> Any:
        clears.append(args)
        return real_clear(*args)

    def spy_tilt(*args: Any) -> Any:
        tilts.append(args)
        return real_tilt(*args)

    monkeypatch.setattr(plan, "_swing_clear", spy_clear)
    monkeypatch.setattr(plan, "_toes_tilt", spy_tilt)
    # (the stage-by-stage form, whose stages these spies see: on a level floor the step
    # takes the one compiled call, checked against it in test_targets_glue.py)
    monkeypatch.setattr(plan, "_targets_level", plan._targets_staged)
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2,
                                floor=ramp_and_bumps() if constraint == 5 else None))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(clears) >= 90 and len(tilts) == len(clears)
    turned = False
    for (ch, off, rel), (pts, heel, toes_up, heading) in zip(clears, tilts, strict=True):
        got = plan._swing_clear(ch, off, rel)
        want = numpy_swing_clear(ch, off, rel)
        assert_same_bits(got[0], want[0])
        np.testing.assert_array_equal(got[1], want[1])
        assert_same_bits(got[2], want[2])
        tilt = numpy_toes_tilt(pts, heel, toes_up, heading)
        assert_same_bits(plan._toes_tilt(pts, heel, toes_up, heading), tilt)
        turned |= bool((tilt != 0.0).any())
    assert turned


def numpy_toes_lift(need: FloatArray, held: FloatArray, part: FloatArray,
                    level: FloatArray, swinging: BoolArray, flat: bool) -> FloatArray:
    """The lines of ``plan._toes_up`` after its filter that ``toes_lift_rows`` replaced, one
    array operation at a time."""
    fade = 1.0 - smootherstep_np(np.clip((part - plan.TOES_UP_FADE)
                                         / (1.0 - plan.TOES_UP_FADE), 0.0, 1.0))
    if plan.TOES_UP_NEED_FADE and not flat:
        lift = np.maximum(need, -held) * fade
    elif plan.TOES_UP_LEVEL_BAND > 0.0 and flat:
        share = smootherstep_np(np.clip(level / plan.TOES_UP_LEVEL_BAND, 0.0, 1.0))
        kept = need - (1.0 - fade) * share * np.maximum(need - np.maximum(level, 0.0), 0.0)
        lift = np.maximum(kept, -held * fade)
    else:
        lift = np.maximum(need, -held * fade)
    return np.asarray(np.where(swinging, lift, 0.0))


@pytest.mark.parametrize("mode", [0, 1, 2])
def test_toes_lift_rows_is_the_numpy_expressions_to_the_bit(mode: int) -> None:
    """The kernel on random rows (NaN and -0.0 among them; parts before, within and past
    the fade; levels below, within and beyond the band) in each of its three modes (the
    third is the constants' other branch: a need not faded, on a foot not laid flat)."""
    import freewalk.walking.targets_kernel as targets_kernel

    rng = np.random.default_rng(20)
    for _ in range(30):
        need, held = rng.normal(scale=0.01, size=(2, 64))
        part = rng.uniform(-0.2, 1.2, size=64)
        level = rng.normal(scale=0.005, size=64)
        swinging = rng.random(64) < 0.7
        for x in (need, held, part, level):
            x[rng.integers(0, 64, 2)] = np.nan
            x[rng.integers(0, 64)] = -0.0
        need[:4] = 0.0
        level[:2] = -0.0
        got = np.empty(64)
        targets_kernel.toes_lift_rows(need, held, part, level, swinging, mode,
                                      plan._TOES_LIFT_CONSTS(), got)
        if mode == 2:
            fade = 1.0 - smootherstep_np(np.clip((part - plan.TOES_UP_FADE)
                                                 / (1.0 - plan.TOES_UP_FADE), 0.0, 1.0))
            want = np.asarray(np.where(swinging, np.maximum(need, -held * fade), 0.0))
        else:
            want = numpy_toes_lift(need, held, part, level, swinging, mode == 1)
        assert_same_bits(got, want)


@pytest.mark.parametrize("constraint, walkers", [(3, 0), (4, 0), (3, 6)])
def test_toes_up_of_real_walks_to_the_bit(constraint: int, walkers: int,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """plan._toes_up on every chunk of real walks against its lines before: the same
    filter (``lowpass``), then the NumPy expressions."""
    from freewalk.walking.smooth import lowpass

    seen: list[tuple[Any, ...]] = []
    real = plan._toes_up

    def spy(*args: Any) -> Any:
        seen.append(args)
        return real(*args)

    monkeypatch.setattr(plan, "_toes_up", spy)
    # (the stage-by-stage form, whose stages these spies see: on a level floor the step
    # takes the one compiled call, checked against it in test_targets_glue.py)
    monkeypatch.setattr(plan, "_targets_level", plan._targets_staged)
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90
    lifted = False
    for ch, need, swinging, rel, level in seen:
        held, carry = lowpass(-need, ch.pred.time, ch.state.toes_up, ch.state.last_time,
                              plan.TOES_UP_TIME, below=plan.TOES_UP_SOFTNESS, steps=ch.steps,
                              restart=~swinging if plan.TOES_UP_AT_REST else None)
        want = numpy_toes_lift(need, held, rel.part, level, swinging, ch.variant.flat)
        got, got_carry = plan._toes_up(ch, need, swinging, rel, level)
        assert_same_bits(got, want)
        assert_same_bits(np.asarray(got_carry), np.asarray(carry))
        lifted |= bool((want > 0.0).any())
    assert lifted
