"""The model's clock (5.1 B): relative time t% as the integral of fc(t), the covered relative
distance dR as the integral of VR(t), and each leg's cycle state.

Integration is trapezoidal, so a parameter that changes between two steps changes the rates
smoothly and never the integrated values: no jump in t% or dR, hence none in any trajectory.
For free walking at unit acceleration VR(t) = t this gives t% = 0.495 VR^(3/2)
(the paper's analytic case; tests check it).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import BoolArray, FloatArray


def trapezoid_step(value: ArrayLike, rate_before: ArrayLike, rate_after: ArrayLike,
                   dt: ArrayLike) -> FloatArray:
    """One integration step: value + dt (rate_before + rate_after) / 2."""
    return np.asarray(value + 0.5 * np.asarray(dt) * (np.asarray(rate_before) + rate_after))


def cumulative(rates: ArrayLike, dt: float, start: ArrayLike = 0.0) -> FloatArray:
    """Trapezoidal running integral over the last axis (frames): out[..., 0] = start,
    out[..., k] = start + sum of the trapezoids up to frame k. The same rule as
    :func:`trapezoid_step`, applied to a whole clip at once."""
    r = np.asarray(rates, dtype=np.float64)
    steps = 0.5 * dt * (r[..., 1:] + r[..., :-1])
    out = np.empty_like(r)
    out[..., 0] = 0.0
    np.cumsum(steps, axis=-1, out=out[..., 1:])
    return np.asarray(out + np.asarray(start)[..., None])


class CycleState(NamedTuple):
    """Per-leg state from t%l, t%r and Ds% (5.1 B); arrays of the batch shape (..., 2) for
    (left, right) or (...) for the whole body."""

    phase: FloatArray
    """t%l, t%r in [0, 1)."""
    support: BoolArray
    """True while the leg is in its support state (t%leg < Ds%), False in balance."""
    double_support: BoolArray
    """(...) True while both legs support."""
    single_support: BoolArray
    """(...) True while exactly one leg supports."""


def cycle_state(t_left: ArrayLike, stance: ArrayLike) -> CycleState:
    """Cycle state of both legs: t%l = t% mod 1, t%r = (t% + 0.5) mod 1; a leg supports
    while its t% < Ds%, and balances (swings) after."""
    t = np.asarray(t_left, dtype=np.float64)
    phase = np.mod(np.stack([t, t + 0.5], axis=-1), 1.0)
    support = phase < np.asarray(stance)[..., None]
    both = support.all(axis=-1)
    return CycleState(
        phase=phase,
        support=support,
        double_support=both,
        single_support=support.any(axis=-1) & ~both,
    )
