"""Compiled (numba) passes of the pelvis offset's smoothing bound
(:func:`freewalk.walking.plan._pelvis_smoothed`): the two tail-less rounded minimums
``cap = -ramp_max(-(allowed - margin), -(dz + lag), r)`` and ``smoothed = -ramp_max(-lagged,
-cap, r)`` (:func:`freewalk.walking.smooth.ramp_max`, its :func:`~freewalk.walking.smooth.
smooth_ramp`), then the ease-in (``plan_kernel.smooth_ease_rows``), in three passes about the
two ramps' fourth powers, which stay NumPy's (``u ** 4``, as ``smooth_ramp`` takes them).

The operations of the NumPy expressions, in their order (the same bits): a ramp's
``b + smooth_ramp(a - b, r)``, its clipped argument by :func:`freewalk.walking.ramp_kernel.
ramp_u`, its value by ``ramp_out``. Array layouts: float64, C-contiguous, (N,) flat rows of
the offset (F, W), but ``dz`` and ``out`` of the ease (F, W) and ``times`` (F,).
"""

from __future__ import annotations

from freewalk.checks import FloatArray
from freewalk.compiled import jit
from freewalk.walking.plan_kernel import smooth_ease_rows
from freewalk.walking.ramp_kernel import ramp_out, ramp_u


@jit
def cap_args(allowed: FloatArray, dz: FloatArray, margin: float, lag: float, width: float,
             b: FloatArray, x: FloatArray, u: FloatArray) -> None:
    """The first ramp's operands: ``b = -(dz + lag)``, ``x = -(allowed - margin) - b`` and
    ``u``, its clipped argument over ``width``."""
    for i in range(x.shape[0]):
        bi = -(dz[i] + lag)
        b[i] = bi
        x[i] = -(allowed[i] - margin) - bi
    ramp_u(x, width, u)


@jit
def smoothed_args(x: FloatArray, u: FloatArray, power: FloatArray, b: FloatArray,
                  lagged: FloatArray, width: float, b2: FloatArray, x2: FloatArray,
                  u2: FloatArray) -> None:
    """The first ramp finished (``cap = -(b + ramp)``, ``power`` its ``u ** 4``), and the
    second's operands: ``b2 = -cap``, ``x2 = -lagged - b2``, ``u2``."""
    ramp_out(x, width, u, power, b2)  # (the ramp, into b2 until the cap replaces it)
    for i in range(x.shape[0]):
        cap = -(b[i] + b2[i])
        bi = -cap
        b2[i] = bi
        x2[i] = -lagged[i] - bi
    ramp_u(x2, width, u2)


@jit
def smoothed_eased(x2: FloatArray, u2: FloatArray, power: FloatArray, b2: FloatArray,
                   width: float, dz: FloatArray, times: FloatArray, since: FloatArray,
                   ease_time: float, smoothed: FloatArray, out: FloatArray) -> None:
    """The second ramp finished, ``smoothed = -(b2 + ramp)`` (flat), then the ease-in from
    ``dz`` (F, W) into ``out`` (F, W) (``smooth_ease_rows``: ``since`` in place)."""
    ramp_out(x2, width, u2, power, smoothed)
    for i in range(x2.shape[0]):
        smoothed[i] = -(b2[i] + smoothed[i])
    smooth_ease_rows(dz, smoothed.reshape(dz.shape), times, since, ease_time, out)
