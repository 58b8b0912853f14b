"""Smooth functions of the planned correction: every switch of the plan is one of these, so
the targets vary continuously (C1 or better) in time.
"""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray

LOWPASS_MAX_STEP = 0.1
"""Longest time step a low-pass filter integrates at once, seconds (a stalled stepper does
not make the filtered value jump)."""


def softplus(x: FloatArray, width: float | FloatArray) -> FloatArray:
    """max(x, 0) rounded over ``width`` (width * log(1 + exp(x / width)))."""
    return np.asarray(width * np.logaddexp(0.0, x / width))


def sigmoid(x: FloatArray) -> FloatArray:
    """The logistic function, 0 to 1."""
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * x)))


def saturate(x: FloatArray, limit: FloatArray) -> FloatArray:
    """x, bent smoothly (C2) beyond 60 % of +-limit so that it never exceeds it."""
    knee = 0.9 * limit
    over = np.abs(x) - knee
    bent = knee + (limit - knee) * np.tanh(np.maximum(over, 0.0) / (limit - knee))
    return np.asarray(np.where(over > 0.0, np.sign(x) * bent, x))


def smooth_max(a: FloatArray, b: FloatArray, width: float) -> FloatArray:
    """max(a, b), rounded over ``width`` where they are close (by width / 2 where equal)."""
    d = a - b
    return np.asarray(0.5 * (a + b + np.sqrt(d * d + width * width)))


def unit_clamp(x: FloatArray, width: float) -> FloatArray:
    """x clamped to [0, 1], the corners rounded over ``width`` (a difference of softplus)."""
    return np.asarray(softplus(x, width) - softplus(x - 1.0, width))


def smootherstep(u: FloatArray) -> FloatArray:
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))


def soft_clamp(x: FloatArray, lo: FloatArray, hi: FloatArray, width: float) -> FloatArray:
    """x clamped to [lo, hi], the corners rounded over ``width`` (exactly 0 where lo = hi = 0)."""
    return np.asarray(x + softplus(lo - x, width) - softplus(x - hi, width))


def hermite_basis(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The quintic Hermite bases from (value 1, slope 0) and (0, 1) at u = 0 to rest (value,
    slope and curvature 0) at u = 1; zero curvature at u = 0 too."""
    u2 = u * u
    u3 = u2 * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    h1 = u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2
    return h0, h1


def lowpass(x: FloatArray, times: FloatArray, carried: FloatArray, last_time: FloatArray,
             tau: float, below: float | None = None) -> tuple[FloatArray, FloatArray]:
    """x (F, ...) through a critically damped second-order low-pass filter of time constant
    ``tau`` over the frames, from the carried (value, rate) (..., 2) at ``last_time`` (NaN:
    start at rest on the first value). With ``below`` (a softness) the filtered value never
    exceeds x (a smooth minimum of the two, rounded over ``below``, fed back): x falling is
    followed at once, x rising with the filter's lag. Returns the filtered values and the new
    carry."""
    if below is not None and tau <= 0.0:
        return x, carried
    w = 1.0 / tau
    y = np.where(np.isfinite(carried[..., 0]), carried[..., 0], x[0])
    v = np.where(np.isfinite(carried[..., 1]), carried[..., 1], 0.0)
    t_last = float(np.asarray(last_time).reshape(-1)[0])
    t_prev = t_last if np.isfinite(t_last) else float(np.asarray(times).reshape(-1)[0])
    out = np.empty_like(x)
    for k in range(x.shape[0]):
        t_k = float(np.asarray(times[k]).reshape(-1)[0])
        dt = min(max(t_k - t_prev, 0.0), LOWPASS_MAX_STEP)
        t_prev = t_k
        # exact for a constant input over the step (stable for any dt)
        e = y - x[k]
        decay = np.exp(-w * dt)
        free = x[k] + (e + (v + w * e) * dt) * decay
        v_free = (v - (v + w * e) * w * dt) * decay
        if below is not None:
            new = -smooth_max(-free, -x[k], below)
            v = np.where(dt > 0.0, v_free + (new - free) / max(dt, 1e-9), v_free)
            y = new
        else:
            y, v = free, v_free
        out[k] = y
    return out, np.stack([y, v], axis=-1)
