"""Compiled (numba) kernel of the plan's low-pass filter (:func:`freewalk.walking.smooth.lowpass`):
a critically damped second-order filter run serially over the frames of a chunk, for every
row of its batch at once.

:mod:`freewalk.walking.smooth` holds the typed entry point (it checks and flattens the arrays,
and computes each frame's time step and decay); this module holds only the recursion, which
depends on the frame before and so cannot be a NumPy expression over the frames.

Array layouts (float64, C-contiguous): ``x`` and ``out`` (F, M), F frames of M rows;
``dt`` and ``decay`` (F); ``carry`` (M, 2) the (value, rate) before the first frame on entry
(NaN: none) and after the last one on return.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit

F = TypeVar("F", bound=Callable[..., Any])


@_jit
def lowpass_rows(x: FloatArray, dt: FloatArray, decay: FloatArray, w: float,
                 below: float, soft: bool, restart: BoolArray, carry: FloatArray,
                 out: FloatArray) -> None:
    """The filter of time constant 1 / ``w`` over the F frames of ``x``, each frame's step
    ``dt`` (seconds) and ``decay`` = exp(-w dt) given, from and back into ``carry``.

    Over a step with the input held at x_k the filter's exact solution from (y, v) is, with
    e = y - x_k,

        y' = x_k + (e + (v + w e) dt) exp(-w dt),   v' = (v - (v + w e) w dt) exp(-w dt),

    stable for any dt. With ``soft`` the new value is the smooth minimum of y' and x_k,
    rounded over ``below`` (-smooth_max(-y', -x_k), :func:`freewalk.walking.smooth.smooth_max`),
    and the rate takes the difference over the step: the value never exceeds the input.
    A carried value that is not finite (NaN: no frame before) starts at rest on the first
    frame's input (0 with no frame), a carried rate that is not finite at 0. ``restart``
    (F, M), or (0, 0) for none: at a frame where it is set the filter rests on the input (its
    value exactly the input), and the frame after starts from rest on its own input as from a
    NaN carry (a last frame so set leaves NaN in ``carry``)."""
    frames, rows = x.shape
    again = restart.shape[0] > 0
    for m in range(rows):
        y = carry[m, 0]
        v = carry[m, 1]
        if not math.isfinite(y):
            y = x[0, m] if frames else 0.0
        if not math.isfinite(v):
            v = 0.0
        for k in range(frames):
            xk = x[k, m]
            if again:
                if restart[k, m]:
                    # (at rest on the input; the next frame starts from rest on its own)
                    out[k, m] = xk
                    y = math.nan
                    v = math.nan
                    continue
                if not math.isfinite(y):
                    y = xk
                    v = 0.0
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


@_jit
def _ramp(x: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.smooth_ramp` of one value."""
    if x >= width:
        return x
    u = min(max((x / width + 1.0) * 0.5, 0.0), 1.0)
    return 2.0 * width * u ** 4 * (2.5 + u * (u - 3.0))


@_jit
def _ramp_slope(x: float, width: float) -> float:
    """The slope of :func:`_ramp` at ``x`` (a smootherstep from 0 to 1 over [-width, width])."""
    u = min(max((x / width + 1.0) * 0.5, 0.0), 1.0)
    return u * u * u * (10.0 + u * (6.0 * u - 15.0))



@_jit
def lookahead_rows(need: FloatArray, prefer: FloatArray, phase: FloatArray, dt: FloatArray,
                   w: float, below: float, prefer_width: float, horizon: float,
                   carried: FloatArray, table: FloatArray, last: FloatArray,
                   out: FloatArray) -> None:
    """The pelvis's coming need, read from the cycle before (the walk motor's cycle repeats):
    for each frame k of each row m, the legs' need ``need`` (F, M) is written into ``table``
    (M, B) at the bin centres of the cycle (t% of ``phase``, (F, M)) that the frame passed
    (linearly between the frame before, ``last`` (M, 2): its t% and need, NaN for none, and
    this one), then the needs of the coming ``horizon`` seconds are read from the table
    ahead of the frame's t% (at the frame's rate of t%, in steps of its ``dt``; linearly
    between bin centres; a bin never written reads as the frame's own need), each joined
    with the frame's ``prefer`` by a rounded maximum (:func:`freewalk.walking.smooth.ramp_max`,
    ``prefer_width``), and the negated joins are run backwards in time, from the last one at
    rest, through :func:`lowpass_rows`'s filter with its smooth minimum (``w``, ``below``):
    ``out`` is the filter's value at the frame, never above the frame's own negated join,
    lowered ahead of a coming need by as much as the filter would have fallen to it.
    ``table`` starts as the ``carried`` table (M, B), copied row by row as each row begins
    (one pass over the table, not a copy then the rows; ``carried`` is never written)."""
    frames, rows = need.shape
    bins = table.shape[1]
    for m in range(rows):
        for j in range(bins):
            table[m, j] = carried[m, j]
        ph0 = last[m, 0]
        n0 = last[m, 1]
        for k in range(frames):
            ph = phase[k, m]
            nk = need[k, m]
            step = dt[k]
            rate = 0.0
            if step > 0.0 and math.isfinite(ph0) and math.isfinite(n0):
                adv = ph - ph0
                adv -= math.floor(adv)
                if adv < 0.5:
                    rate = adv / step
                    start = ph0 * bins - 0.5
                    end = (ph0 + adv) * bins - 0.5
                    j = int(math.floor(start)) + 1
                    while j <= end:
                        frac = (j - start) / (end - start) if end > start else 1.0
                        table[m, j % bins] = n0 + (nk - n0) * frac
                        j += 1
            # the frame's own join, and the coming ones backwards in time
            d = nk - prefer[k, m]
            x0 = -(prefer[k, m] + _ramp(d, prefer_width))
            y = x0
            if rate > 0.0:
                # (rounded, not ceiled: the same count for a step of the same length
                # within rounding, in a clip and stepped frame by frame)
                count = max(min(int(horizon / step + 0.5), 256), 1)
                y = 0.0
                v = 0.0
                decay = math.exp(-w * step)
                for i in range(count, -1, -1):
                    if i == 0:
                        xi = x0
                    else:
                        u = (ph + i * step * rate) * bins - 0.5
                        lo = int(math.floor(u))
                        f = u - lo
                        a = table[m, lo % bins]
                        b = table[m, (lo + 1) % bins]
                        ni = a + (b - a) * f
                        if not math.isfinite(ni):
                            ni = nk
                        xi = -(prefer[k, m] + _ramp(ni - prefer[k, m], prefer_width))
                    if i == count:
                        y = xi
                        continue
                    e = y - xi
                    free = xi + (e + (v + w * e) * step) * decay
                    v_free = (v - (v + w * e) * w * step) * decay
                    # (rounded towards the input from 2 below under it; where it holds
                    # the value at the input, the input's rate over the step, 0)
                    d = xi - free - below
                    y = xi - _ramp(d, below)
                    v = v_free * _ramp_slope(d, below)
            out[k, m] = y
            ph0 = ph
            n0 = nk
        last[m, 0] = ph0
        last[m, 1] = n0


@_jit
def smootherstep_rows(u: FloatArray, out: FloatArray) -> None:
    """``out`` = u u u (10 + u (6 u - 15)) of each value of the flat ``u`` (N,): the
    operations of :func:`freewalk.walking.smooth.smootherstep`'s NumPy expression in its
    order, one pass instead of its six ufunc calls (a step of one walker takes eight)."""
    for i in range(u.shape[0]):
        v = u[i]
        out[i] = v * v * v * (10.0 + v * (6.0 * v - 15.0))


@_jit
def hermite_rows(u: FloatArray, h0: FloatArray, h1: FloatArray) -> None:
    """``h0`` = 1 - 10 u^3 + 15 u^3 u - 6 u^3 u^2 and ``h1`` = u - 6 u^3 + 8 u^3 u - 3 u^3 u^2
    of each value of the flat ``u`` (N,), u^2 = u u and u^3 = u^2 u: the operations of
    :func:`freewalk.walking.smooth.hermite_basis`'s NumPy expressions in their order."""
    for i in range(u.shape[0]):
        v = u[i]
        v2 = v * v
        v3 = v2 * v
        h0[i] = 1.0 - 10.0 * v3 + 15.0 * v3 * v - 6.0 * v3 * v2
        h1[i] = v - 6.0 * v3 + 8.0 * v3 * v - 3.0 * v3 * v2
