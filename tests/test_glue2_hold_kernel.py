"""freewalk.walking.hold_kernel.stretch_hold_rows: the NumPy lines it replaced in
plan._stretch_held, bit for bit (NaN, -0.0 and the edges of the hold included)."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking.hold_kernel import stretch_hold_rows
from freewalk.walking.plan import HEEL_HOLD, STRETCH_HOLD_FROM, STRETCH_HOLD_SPAN
from freewalk.walking.smooth import clip, smootherstep


def _numpy(need: FloatArray, held: FloatArray, since: FloatArray) -> tuple[FloatArray, bool]:
    """The expression of session 13's _stretch_held, as it was."""
    share = (smootherstep(clip(since / HEEL_HOLD, 0.0, 1.0))
             * (1.0 - smootherstep(clip((since - STRETCH_HOLD_FROM) / STRETCH_HOLD_SPAN,
                                        0.0, 1.0))))
    lift = share * (np.maximum(need, -held) - need)
    held_on = lift > 0.0
    return np.where(held_on, need + lift, -1.0), bool(held_on.any())


def _kernel(need: FloatArray, held: FloatArray, since: FloatArray) -> tuple[FloatArray, bool]:
    out = np.empty(need.shape)
    lifted = stretch_hold_rows(need.ravel(), held.ravel(), since.ravel(),
                               np.array([HEEL_HOLD, STRETCH_HOLD_FROM, STRETCH_HOLD_SPAN]),
                               out.reshape(-1))
    return out, bool(lifted)


def test_stretch_hold_rows_is_the_numpy_expression_to_the_bit() -> None:
    rng = np.random.default_rng(13)
    n = 4000
    need = rng.normal(0.0, 0.2, n)
    held = rng.normal(0.0, 0.2, n)
    since = rng.uniform(-0.05, 0.4, n)
    # the edges: the hold's start and end, zeros of both signs, NaN in each input
    since[:8] = [0.0, -0.0, HEEL_HOLD, STRETCH_HOLD_FROM, STRETCH_HOLD_FROM + STRETCH_HOLD_SPAN,
                 np.nan, 0.5 * HEEL_HOLD, np.inf]
    need[8:12] = [0.0, -0.0, np.nan, 0.1]
    held[8:12] = [-0.0, 0.0, 0.1, np.nan]
    since[8:12] = 0.05
    need[12:14], held[12:14], since[12:14] = -0.1, 0.1, 0.05  # (max(need, -held) = need)
    want, want_any = _numpy(need, held, since)
    got, got_any = _kernel(need, held, since)
    assert want_any and got_any
    assert want.tobytes() == got.tobytes()
    assert np.count_nonzero(got != -1.0) > n // 10  # (the hold lifts a good share of them)


def test_stretch_hold_rows_says_when_no_foot_is_lifted() -> None:
    need = np.array([0.1, 0.2, np.nan])
    held = -need  # (the filter on the need itself: no lift)
    since = np.array([0.05, 0.05, 0.05])
    got, lifted = _kernel(need, held, since)
    assert not lifted and (got == -1.0).all()
    assert not _numpy(need, held, since)[1]
