"""Compiled (numba) kernel of the plan's low-pass filter (:func:`freewalk.walking.smooth.lowpass`):
a critically damped second-order filter run serially over the frames of a chunk, for every
row of its batch at once.

:mod:`freewalk.walking.smooth` holds the typed entry point (it checks and flattens the arrays,
and computes each frame's time step and decay); this module holds only the recursion, which
depends on the frame before and so cannot be a NumPy expression over the frames.

Array layouts (float64, C-contiguous): ``x`` and ``out`` (F, M), F frames of M rows;
``dt`` and ``decay`` (F); ``carry`` (M, 2) the (value, rate) before the first frame on entry
and after the last one on return.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from freewalk.checks import FloatArray
from freewalk.compiled import jit as _jit

F = TypeVar("F", bound=Callable[..., Any])


@_jit
def lowpass_rows(x: FloatArray, dt: FloatArray, decay: FloatArray, w: float,
                 below: float, soft: bool, carry: FloatArray, out: FloatArray) -> None:
    """The filter of time constant 1 / ``w`` over the F frames of ``x``, each frame's step
    ``dt`` (seconds) and ``decay`` = exp(-w dt) given, from and back into ``carry``.

    Over a step with the input held at x_k the filter's exact solution from (y, v) is, with
    e = y - x_k,

        y' = x_k + (e + (v + w e) dt) exp(-w dt),   v' = (v - (v + w e) w dt) exp(-w dt),

    stable for any dt. With ``soft`` the new value is the smooth minimum of y' and x_k,
    rounded over ``below`` (-smooth_max(-y', -x_k), :func:`freewalk.walking.smooth.smooth_max`),
    and the rate takes the difference over the step: the value never exceeds the input."""
    frames, rows = x.shape
    for m in range(rows):
        y = carry[m, 0]
        v = carry[m, 1]
        for k in range(frames):
            xk = x[k, m]
            step = dt[k]
            e = y - xk
            free = xk + (e + (v + w * e) * step) * decay[k]
            v_free = (v - (v + w * e) * w * step) * decay[k]
            if soft:
                a = -free
                b = -xk
                d = a - b
                new = -(0.5 * (a + b + math.sqrt(d * d + below * below)))
                v = v_free + (new - free) / max(step, 1e-9) if step > 0.0 else v_free
                y = new
            else:
                y = free
                v = v_free
            out[k, m] = y
        carry[m, 0] = y
        carry[m, 1] = v
