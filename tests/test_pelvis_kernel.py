"""The NumPy expressions of the pelvis offset's smoothing bound and ease-in that
pelvis_kernel replaced (the plan's ``_pelvis_smoothed`` before session 18): the two rounded
minimums (``ramp_max`` of ``smooth_ramp``'s NumPy expression, one operation at a time) and
the ease's smootherstep. Session 18 folded the smoothing into ``plan._pelvis``'s second
compiled pass: tests/test_pelvis_rows.py compares the whole offset against these."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking import plan


def numpy_ramp_max(a: FloatArray, b: FloatArray, w: float) -> FloatArray:
    """``smooth.ramp_max`` by ``smooth_ramp``'s NumPy expression."""
    x = a - b
    u = np.clip((x / w + 1.0) * 0.5, 0.0, 1.0)
    inside = 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))
    return np.asarray(b + np.where(x >= w, x, inside))


def numpy_timed_lowpass(x: FloatArray, tau: FloatArray, carried: FloatArray,
                        steps: FloatArray, below: float | None = None
                        ) -> tuple[FloatArray, FloatArray]:
    """``smooth.lowpass`` with a time constant per frame and walker ``tau`` (x's shape): the
    exact step of its docstring, frame after frame in Python floats; with ``below`` its smooth
    minimum with the input fed back. Returns the filtered values and the new carry."""
    frames = x.shape[0]
    rows = np.asarray(x, dtype=np.float64).reshape(frames, -1)
    taus = np.broadcast_to(tau, x.shape).reshape(frames, -1)
    carry = np.array(np.broadcast_to(carried, (*x.shape[1:], 2)), dtype=np.float64)
    carry = carry.reshape(-1, 2)
    out = np.empty(rows.shape)
    for m in range(rows.shape[1]):
        y, v = float(carry[m, 0]), float(carry[m, 1])
        y = y if math.isfinite(y) else (float(rows[0, m]) if frames else 0.0)
        v = v if math.isfinite(v) else 0.0
        for k in range(frames):
            xk, step = float(rows[k, m]), float(steps[k])
            w = 1.0 / float(taus[k, m])
            e = y - xk
            free = xk + (e + (v + w * e) * step) * math.exp(-w * step)
            v_free = (v - (v + w * e) * w * step) * math.exp(-w * step)
            if below is None:
                y, v = free, v_free
            else:
                d = -free + xk
                y = -(0.5 * (-free - xk + math.sqrt(d * d + below * below)))
                v = v_free + (y - free) / max(step, 1e-9) if step > 0.0 else v_free
            out[k, m] = y
        carry[m] = y, v
    return out.reshape(x.shape), carry.reshape(*x.shape[1:], 2)


def numpy_smoothed(ch: Any, dz: FloatArray, allowed: FloatArray
                   ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``plan._pelvis_smoothed`` before it was compiled, one array operation at a time (its
    time constant and margin per frame and walker since session 25, ``plan._smooth_rows``)."""
    st, times = ch.state, np.asarray(ch.pred.time)
    tau, margin = plan._smooth_rows(ch)
    lagged, carry = numpy_timed_lowpass(dz, tau, st.dz_smooth, ch.steps)
    r = plan.DZ_SMOOTH_ROUNDING
    cap = -numpy_ramp_max(-(allowed - margin), -(dz + plan.DZ_SMOOTH_LAG), r)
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
