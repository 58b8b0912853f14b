"""The release compiled in :mod:`freewalk.walking.release_kernel` against what it replaced, to
the bit (NaN at the same places, the other values' int64 views, the sign of zero too): the
take-off's five arrays against :func:`freewalk.walking.plan_kernel.release_rows` called as
``plan._release`` called it before, how much of the swing is done against ``plan._swung_part``'s
NumPy expression, and the swinging foot's move against ``plan._swing_offset``'s NumPy
expressions (one operation at a time); on random inputs (NaN among them, both sides of every
branch: in contact or not, released or never, the spans' maxima and the clips on either side,
offsets and rates of -0.0), with and without a batch axis, and on the chunks of real walks
(Walkers at constraint 3 and 5 on the bumpy ramp, a crowd of 6 at constraint 3)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.model.rows import contiguous
from freewalk.walking import plan, plan_kernel
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.release_kernel import swing_rows

SHAPES = [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)]


def take_off_before(ch: Any, off_s: FloatArray) -> list[Any]:
    """The take-off's offset, rate, phase, progress and seen as ``plan._release`` computed
    them before session 17: ``plan_kernel.release_rows`` on the arrays broadcast and copied."""
    state, shape = ch.state, ch.contact.shape
    feet = shape[1:]
    rows = (shape[0], int(np.prod(feet[:-1])), 2)

    def r(x: Any, full: tuple[int, ...], dtype: Any = np.float64) -> Any:
        return contiguous(x, full, dtype).reshape(_rows_of(full, rows, feet))

    def carried(x: Any, tail: tuple[int, ...] = ()) -> Any:
        return contiguous(x, (*feet, *tail), np.float64).reshape(rows[1], 2, *tail)

    r_off, r_rate = np.empty((*shape, 7)), np.empty((*shape, 7))
    r_phase, progress = np.empty(shape), np.empty(shape)
    seen = np.empty(shape, dtype=np.bool_)
    stance = contiguous(ch.pred.stance, shape[:-1], np.float64).reshape(rows[:2])
    plan_kernel.release_rows(
        r(off_s, (*shape, 7)), r(ch.pred.cycle.phase, shape), stance,
        r(ch.contact, shape, np.bool_),
        carried(state.last_offset, (7,)), carried(state.last_phase),
        contiguous(state.contact, feet, np.bool_).reshape(-1, 2),
        carried(state.release_offset, (7,)), carried(state.release_rate, (7,)),
        carried(state.release_phase),
        plan._RELEASE_CONSTS.at(ch.variant.uneven)[:9],
        r_off.reshape(*rows, 7), r_rate.reshape(*rows, 7), r_phase.reshape(rows),
        progress.reshape(rows), seen.reshape(rows))
    return [r_off, r_rate, r_phase, progress, seen]


def _rows_of(full: tuple[int, ...], rows: tuple[int, ...], feet: tuple[int, ...]
             ) -> tuple[int, ...]:
    """The kernel's rows shape of a chunk's array ``full``: (F, B, 2) and its tail."""
    return (*rows, *full[1 + len(feet):])


def numpy_part(phase: FloatArray, r_phase: FloatArray) -> FloatArray:
    """``plan._swung_part`` before it was compiled: NumPy's expression."""
    return np.asarray(np.clip(np.mod(phase - r_phase, 1.0)
                              / np.maximum(plan.LAND_PHASE - r_phase, plan.MIN_SWING_LEFT),
                              0.0, 1.0))


def numpy_spans(ch: Any) -> tuple[FloatArray, FloatArray]:
    """The release's span (a share of the swing) and its rate's, per frame and foot: the slow
    walks' longer, by ``plan._release_gate`` of the walk's cycle frequency (not on a height
    field)."""
    if ch.variant.uneven:
        slow = np.zeros(ch.contact.shape)
        return slow + plan.RELEASE_SPAN, slow + plan.RATE_SPAN
    gate = plan._release_gate(ch)
    return (plan.RELEASE_SPAN + (plan.RELEASE_SPAN_SLOW - plan.RELEASE_SPAN) * gate,
            plan.RATE_SPAN + (plan.RATE_SPAN_SLOW - plan.RATE_SPAN) * gate)


def numpy_swing(ch: Any, rel: Any) -> FloatArray:
    """``plan._swing_offset``'s move on the floor before it was compiled, one array operation
    at a time (``smooth.hermite_basis`` written out), with the slow walks' spans."""
    u = rel.progress
    share, rate_span = numpy_spans(ch)
    span = np.maximum(share * (plan.LAND_PHASE - rel.phase), plan.MIN_RELEASE)
    u2 = u * u
    u3 = u2 * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    ur = np.clip(u * span / rate_span, 0.0, 1.0)
    gone = rate_span * (ur - ur ** 4 * (2.5 + ur * (ur - 3.0)))
    return np.asarray(h0[..., None] * (rel.offset + gone[..., None] * rel.rate))


def check_release(ch: Any, off_s: FloatArray) -> plan.Release:
    """``plan._release`` of a chunk against the take-off before and the part's NumPy."""
    rel = plan._release(cast(plan.Chunk, ch), off_s)
    want = take_off_before(ch, off_s)
    for name, w in zip(("offset", "rate", "phase", "progress", "seen"), want, strict=True):
        assert_same_bits(getattr(rel, name), w)
    assert_same_bits(rel.part, numpy_part(ch.pred.cycle.phase, rel.phase))
    return rel


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...]) -> tuple[Any, FloatArray]:
    """A chunk's stand-in of per-foot ``shape`` (F, ..., 2) and a stance move: NaN in a few
    phases and moves, feet in contact or not, released or never (release phase -1), phases
    near the landing (the spans' maxima on their least side) and past it, zeros of both
    signs in the moves."""
    feet = shape[1:]

    def nan_in(x: FloatArray, k: int = 2) -> FloatArray:
        x.reshape(-1)[rng.integers(0, x.size, k)] = np.nan
        return x

    def zeros_in(x: FloatArray) -> FloatArray:
        z = rng.random(x.shape) < 0.15
        x[z] = np.where(rng.random(x.shape) < 0.5, 0.0, -0.0)[z]
        return x

    phase = nan_in(np.mod(np.cumsum(rng.uniform(0.0, 0.12, size=shape), axis=0)
                          + rng.random(shape[1:]), 1.0))
    phase.reshape(-1)[rng.integers(0, phase.size, 2)] = plan.LAND_PHASE - 0.01
    released = rng.uniform(-0.2, 1.1, size=feet)
    released[rng.random(feet) < 0.3] = -1.0
    state = SimpleNamespace(
        last_offset=zeros_in(nan_in(rng.normal(scale=0.1, size=(*feet, 7)), 1)),
        last_phase=rng.random(feet), contact=rng.random(feet) < 0.5,
        release_offset=zeros_in(rng.normal(scale=0.1, size=(*feet, 7))),
        release_rate=zeros_in(nan_in(rng.normal(size=(*feet, 7)), 1)),
        release_phase=released)
    # (cycle frequencies 0.3-1.5 Hz: below the slow release's band, in it and above it)
    stance = plan._STANCE_AT_REST - plan._STANCE_PER_FC * rng.uniform(0.3, 1.5, size=shape[:-1])
    ch = SimpleNamespace(state=state, contact=rng.random(shape) < 0.45,
                         pred=SimpleNamespace(cycle=SimpleNamespace(phase=phase), stance=stance),
                         variant=SimpleNamespace(uneven=False))
    off_s = zeros_in(nan_in(rng.normal(scale=0.1, size=(*shape, 7)), 3))
    return ch, off_s


@pytest.mark.parametrize("shape", SHAPES)
def test_release_and_swing_are_the_numpy_expressions_to_the_bit(shape: tuple[int, ...]
                                                                ) -> None:
    rng = np.random.default_rng(21)
    for _ in range(30):
        ch, off_s = random_chunk(rng, shape)
        rel = check_release(ch, off_s)
        assert_same_bits(plan._swing_offset(cast(plan.Chunk, ch), rel), numpy_swing(ch, rel))


def test_the_random_inputs_meet_both_sides_of_every_branch() -> None:
    rng = np.random.default_rng(21)
    sides: dict[str, bool] = {}

    def met(name: str, x: Any) -> None:
        sides[name + "+"] = sides.get(name + "+", False) or bool(np.any(x))
        sides[name + "-"] = sides.get(name + "-", False) or bool(np.any(~np.asarray(x)))

    for _ in range(30):
        ch, off_s = random_chunk(rng, (5, 7, 2))
        rel = plan._release(cast(plan.Chunk, ch), off_s)
        met("contact", ch.contact)
        met("never released", rel.phase < 0.0)
        met("part's least span", plan.LAND_PHASE - rel.phase < plan.MIN_SWING_LEFT)
        share, rate_span = numpy_spans(ch)
        met("release's least span", share * (plan.LAND_PHASE - rel.phase) < plan.MIN_RELEASE)
        u = rel.progress * np.maximum(share * (plan.LAND_PHASE - rel.phase),
                                      plan.MIN_RELEASE) / rate_span
        met("slow release", share > plan.RELEASE_SPAN)
        met("fast release", share == plan.RELEASE_SPAN)
        met("rate's clip below 1", u < 1.0)
        met("part clipped at 1", rel.part == 1.0)
        met("NaN part", np.isnan(rel.part))
        met("rated", rel.rate != 0.0)
    assert all(sides.values()), [k for k, v in sides.items() if not v]


def test_the_power_is_numpys_to_the_bit() -> None:
    # (``ur ** 4`` of the kernel, numba's ``** 4.0``, against NumPy's, over [0, 1] densely:
    # swing_rows with u = ur, a span making u span / RATE_SPAN = u, and a unit rate)
    rng = np.random.default_rng(22)
    ur = np.concatenate([rng.random(200_000), rng.random(20_000) * 1e-3, [0.0, 1.0, 0.5]])
    n = ur.size
    span = plan.RATE_SPAN  # (RELEASE_SPAN (LAND_PHASE - phase) = RATE_SPAN)
    phase = np.full(n, plan.LAND_PHASE - span / plan.RELEASE_SPAN)
    rel = SimpleNamespace(progress=ur, phase=phase, offset=np.zeros((n, 7)),
                          rate=np.ones((n, 7)))
    # (a walk above the slow release's band: RELEASE_SPAN and RATE_SPAN themselves)
    stance = plan._STANCE_AT_REST - plan._STANCE_PER_FC * 2.0
    ch = SimpleNamespace(pred=SimpleNamespace(stance=stance), contact=np.zeros(n, bool),
                         variant=SimpleNamespace(uneven=False))
    out = np.empty((1, n, 1, 7))
    swing_rows(ur.reshape(1, n, 1), phase.reshape(1, n, 1), np.full((1, n), stance),
               rel.offset.reshape(1, n, 1, 7), rel.rate.reshape(1, n, 1, 7),
               plan._SWING_CONSTS.at(False), out)
    assert_same_bits(out.reshape(n, 7), numpy_swing(ch, rel))


@pytest.mark.parametrize("constraint, walkers, bumpy", [(3, 0, False), (5, 0, True),
                                                        (3, 6, False)])
def test_release_of_real_walks_to_the_bit(constraint: int, walkers: int, bumpy: bool,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[tuple[Any, ...]] = []
    real, real_swing = plan._release, plan._swing_offset

    def spy(ch: plan.Chunk, off_s: FloatArray) -> plan.Release:
        rel = real(ch, off_s)
        seen.append((ch, off_s.copy(), rel, real_swing(ch, rel)))
        return rel

    monkeypatch.setattr(plan, "_release", spy)
    floor = ramp_and_bumps() if bumpy else None
    w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
         if walkers else Walker(1.3, constraint=constraint, seed=2, floor=floor))
    for _ in range(90):
        w.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90 and seen[0][0].variant.uneven == bumpy
    swinging = 0
    for ch, off_s, rel, swing in seen:
        check_release(ch, off_s)
        want = numpy_swing(ch, rel)
        if ch.variant.uneven:
            want = want + plan._approach(ch.sites, ch.ball, ch.st.foot_x, ch.pred.cycle.phase,
                                         rel.phase, ch.pred.heights, ch.pred.floor)
            # (session 24: raised to the mean ground, NumPy's own stage)
            want[..., 2] += plan._swing_ground(ch, rel)
        assert_same_bits(swing, np.asarray(want))
        swinging += int(np.count_nonzero(~ch.contact & (rel.progress < 1.0)))
    # (the walks' feet swing, fading: not only feet on the floor or at rest)
    assert swinging > 20
