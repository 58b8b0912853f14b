"""The NumPy expressions of the pelvis offset's smoothing bound and ease-in that
pelvis_kernel replaced (the plan's ``_pelvis_smoothed`` before session 18): the two rounded
minimums (``ramp_max`` of ``smooth_ramp``'s NumPy expression, one operation at a time) and
the ease's smootherstep. Session 18 folded the smoothing into ``plan._pelvis``'s second
compiled pass: tests/test_pelvis_rows.py compares the whole offset against these."""

from __future__ import annotations

from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking import plan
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
