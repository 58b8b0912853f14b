"""The NumPy expressions of the pelvis offset's need and preference that
plan_kernel.pelvis_need_rows replaced (random points with NaN among them, both branches of the
rise's maximum: tests/test_pelvis_rows.py compares the whole offset of session 18's
pelvis_kernel against them), and the smoothing's ease (plan_kernel.smooth_ease_rows) against
its NumPy expression."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.motor import LEG_FRACTION
from freewalk.walking import plan
from freewalk.walking.ik import DZ_LIMIT
from freewalk.walking.smooth import smooth_max


def numpy_need(ch: Any, tg: Any) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The expressions of ``plan._pelvis`` before they were compiled, one array operation at
    a time."""
    hip, ankle = ch.hip, ch.ankle
    d = ankle - hip
    reach = smooth_max(plan.REACH * ch.full, np.sqrt(np.add.reduce(d * d, axis=-1)),
                       plan.REACH_ROUNDING)
    f = (tg.ankles - hip)[..., :2]
    flat = np.sqrt(np.add.reduce(f * f, axis=-1))
    rise = np.sqrt(np.maximum(reach * reach - flat * flat, (plan.MIN_RISE * reach) ** 2))
    need = hip[..., 2] - (tg.ankles[..., 2] + rise)
    move = tg.ankles[..., 2] - ankle[..., 2]
    if plan.PREFER_UNCLEARED and ch.variant.uneven:
        move = move - tg.raised
    moves = (smooth_max(move[..., 0], move[..., 1], plan.PREFER_HIGH_SOFTNESS)
             if ch.variant.uneven else np.add.reduce(move, axis=-1) / 2)
    return need, -plan.PREFER * moves, DZ_LIMIT * LEG_FRACTION * ch.pred.heights


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...], uneven: bool
                 ) -> tuple[Any, Any]:
    """A chunk's and targets' stand-ins of per-foot ``shape`` (F, ..., 2), with NaN in a
    few coordinates of each input."""
    def pts(scale: float) -> FloatArray:
        x = rng.normal(scale=scale, size=(*shape, 3))
        x.reshape(-1)[rng.integers(0, x.size, 3)] = np.nan
        return x

    full = rng.uniform(0.5, 1.2, size=shape)
    full.reshape(-1)[rng.integers(0, full.size)] = np.nan
    heights = rng.uniform(1.5, 2.0, size=shape[:-1])
    raised = np.where(rng.random(shape) < 0.5, 0.0, rng.uniform(0.0, 0.05, size=shape))
    ch = SimpleNamespace(hip=pts(0.6), ankle=pts(0.6), full=full,
                         contact=np.zeros(shape, dtype=bool),
                         pred=SimpleNamespace(heights=heights),
                         variant=SimpleNamespace(uneven=uneven, flat=False))
    tg = SimpleNamespace(ankles=pts(0.6), raised=raised)
    return ch, tg


def test_both_branches_of_the_rise_are_met() -> None:
    """The random points reach beyond the leg (the rise at MIN_RISE of the reach) and within
    it: the maximum's two sides are both checked above."""
    rng = np.random.default_rng(12)
    ch, tg = random_chunk(rng, (5, 7, 2), False)
    d = ch.ankle - ch.hip
    reach = smooth_max(plan.REACH * ch.full, np.sqrt(np.add.reduce(d * d, axis=-1)),
                       plan.REACH_ROUNDING)
    f = (tg.ankles - ch.hip)[..., :2]
    short = reach * reach - np.add.reduce(f * f, axis=-1) < (plan.MIN_RISE * reach) ** 2
    assert short.any() and (~short & ~np.isnan(reach)).any()


@pytest.mark.parametrize("walkers, starts", [(1, 1), (9, 9), (9, 1)])
def test_smooth_ease_is_the_numpy_expression_to_the_bit(walkers: int, starts: int) -> None:
    """The pelvis offset's smoothing eased in (plan_kernel.smooth_ease_rows, in
    plan._pelvis_smoothed) against its NumPy expression: a NaN start replaced by the chunk's
    first time, one start for every walker or one each, frames before and after the ease."""
    import freewalk.walking.plan_kernel as plan_kernel

    rng = np.random.default_rng(5)
    frames = 30
    times = np.cumsum(rng.uniform(0.005, 0.02, size=frames)) + 1.0
    dz, smoothed = rng.normal(scale=0.02, size=(2, frames, walkers))
    dz[3, 0] = np.nan
    carried = rng.uniform(0.8, 1.2, size=starts)
    carried[0] = np.nan
    since = np.where(np.isnan(carried), times[0], carried)
    ease = smootherstep_np(np.clip((times[:, None] - since) / plan.DZ_SMOOTH_EASE, 0.0, 1.0))
    want = dz + ease * (smoothed - dz)
    got = np.empty((frames, walkers))
    start = carried.copy()
    plan_kernel.smooth_ease_rows(dz, smoothed, times, start, plan.DZ_SMOOTH_EASE, got)
    assert_same_bits(got, want)
    assert_same_bits(start, since)
    assert ((ease > 0.0) & (ease < 1.0)).any() and (ease == 1.0).any()


def smootherstep_np(u: FloatArray) -> FloatArray:
    """6 u^5 - 15 u^4 + 10 u^3 in Horner's order, in NumPy."""
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))
