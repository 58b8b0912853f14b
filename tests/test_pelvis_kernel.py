"""The pelvis offset's smoothing bound and ease-in (plan._pelvis_smoothed, compiled in
pelvis_kernel's three passes) against the NumPy expressions it replaced, to the bit (NaN at
the same places, the other values' int64 views): the two rounded minimums (``ramp_max`` of
``smooth_ramp``'s NumPy expression, one operation at a time) and the ease's smootherstep.
Random offsets with NaN on all sides of the ramps' rounding, a NaN start or a carried one,
one start for every walker or one each; and every chunk of real walks at constraints 3 and 4
(a Walker, and a Crowd: with and without a batch axis of more than one)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.smooth import lowpass


def numpy_ramp_max(a: FloatArray, b: FloatArray, w: float) -> FloatArray:
    """``smooth.ramp_max`` by ``smooth_ramp``'s NumPy expression."""
    x = a - b
    u = np.clip((x / w + 1.0) * 0.5, 0.0, 1.0)
    inside = 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))
    return np.asarray(b + np.where(x >= w, x, inside))


def numpy_smoothed(ch: Any, dz: FloatArray, allowed: FloatArray
                   ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``plan._pelvis_smoothed`` before it was compiled, one array operation at a time."""
    st, times = ch.state, np.asarray(ch.pred.time)
    lagged, carry = lowpass(dz, times, st.dz_smooth, st.last_time, plan.DZ_SMOOTH_TIME,
                            steps=ch.steps)
    r = plan.DZ_SMOOTH_ROUNDING
    cap = -numpy_ramp_max(-(allowed - plan.DZ_SMOOTH_MARGIN), -(dz + plan.DZ_SMOOTH_LAG), r)
    smoothed = -numpy_ramp_max(-lagged, -cap, r)
    since = np.asarray(st.dz_smooth_since, dtype=np.float64)
    since = np.where(np.isnan(since), times.reshape(-1)[0], since)
    frames = dz.shape[0]
    t = times.reshape(frames, -1)[:, :1]
    u = np.clip((t - since.reshape(1, -1)) / plan.DZ_SMOOTH_EASE, 0.0, 1.0)
    ease = u * u * u * (10.0 + u * (6.0 * u - 15.0))
    d, s = dz.reshape(frames, -1), smoothed.reshape(frames, -1)
    out = d + ease * (s - d)
    return out.reshape(dz.shape), carry, since


def assert_smoothed_is_numpy(ch: Any, dz: FloatArray, allowed: FloatArray) -> None:
    want = numpy_smoothed(ch, dz, allowed)
    got = plan._pelvis_smoothed(cast(plan.Chunk, ch), dz, allowed)
    for g, w in zip(got, want, strict=True):
        assert_same_bits(g, w)


@pytest.mark.parametrize("walkers, starts", [(None, 1), (1, 1), (7, 7), (7, 1)])
def test_smoothed_is_the_numpy_expressions_to_the_bit(walkers: int | None, starts: int
                                                      ) -> None:
    rng = np.random.default_rng(17)
    frames = 25
    batch = () if walkers is None else (walkers,)
    for scale in (0.001, 0.004, 0.03):
        times = np.cumsum(rng.uniform(0.005, 0.02, size=frames)) + rng.uniform(0.0, 0.3)
        dz, allowed = rng.normal(scale=scale, size=(2, frames, *batch))
        dz.reshape(-1)[3] = np.nan
        allowed.reshape(-1)[-2] = np.nan
        allowed.reshape(-1)[0] = -0.0
        since = rng.uniform(0.0, 0.2, size=starts)
        since[0] = np.nan
        ch = SimpleNamespace(
            pred=SimpleNamespace(time=times), steps=None,
            state=SimpleNamespace(dz_smooth=rng.normal(scale=0.01, size=(*batch, 2)),
                                  last_time=np.asarray(times[0] - 0.01),
                                  dz_smooth_since=since))
        assert_smoothed_is_numpy(ch, dz, allowed)


def test_random_offsets_meet_every_side_of_the_ramps() -> None:
    """The first ramp's argument below, within and beyond its rounding (the cases above)."""
    rng = np.random.default_rng(17)
    r = plan.DZ_SMOOTH_ROUNDING
    for scale in (0.001, 0.004, 0.03):
        dz, allowed = rng.normal(scale=scale, size=(2, 25))
        x = -(allowed - plan.DZ_SMOOTH_MARGIN) + (dz + plan.DZ_SMOOTH_LAG)
        assert (x < -r).any() or (x > r).any()
        if scale == 0.004:
            assert (np.abs(x) < r).any() and (x < -r).any() and (x > r).any()


@pytest.mark.parametrize("constraint", [3, 4])
def test_smoothed_of_real_walks_to_the_bit(constraint: int, monkeypatch: pytest.MonkeyPatch
                                           ) -> None:
    seen: list[tuple[plan.Chunk, FloatArray, FloatArray]] = []
    real = plan._pelvis_smoothed

    def spy(ch: plan.Chunk, dz: FloatArray, allowed: FloatArray) -> Any:
        seen.append((ch, dz, allowed))
        return real(ch, dz, allowed)

    monkeypatch.setattr(plan, "_pelvis_smoothed", spy)
    w = Walker(1.3, constraint=constraint, seed=2)
    crowd = Crowd(4, vr=np.linspace(0.5, 2.0, 4), constraint=constraint, seed=3)
    for k in range(80):
        if k == 40:
            w.set_vr(2.2)
        w.step(1 / 60)
        crowd.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 160
    for ch, dz, allowed in seen:
        assert_smoothed_is_numpy(ch, dz, allowed)
