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

import numpy as np
from numba.extending import register_jitable

from freewalk.checks import BoolArray, FloatArray, IntArray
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
        y, v = _lowpass_start(x, carry, m)
        for k in range(frames):
            xk = x[k, m]
            if again:
                rests, y, v = _lowpass_restart(bool(restart[k, m]), xk, y, v)
                if rests:
                    out[k, m] = xk
                    continue
            y, v = _lowpass_step(y, v, xk, dt[k], decay[k], w, below, soft)
            out[k, m] = y
        carry[m, 0] = y
        carry[m, 1] = v


@_jit
def lowpass_timed_rows(x: FloatArray, dt: FloatArray, tau: FloatArray, below: float,
                       soft: bool, restart: BoolArray, carry: FloatArray, out: FloatArray
                       ) -> None:
    """:func:`lowpass_rows`'s filter with a time constant of its own at each frame and row,
    ``tau`` (F, M) seconds: w = 1 / tau and the decay exp(-w dt) taken per frame and row, as a
    caller of :func:`lowpass_rows` takes them for one constant (the same bits where ``tau`` is
    that constant). ``restart`` (F, M), or (0, 0) for none, as :func:`lowpass_rows`'s. Session
    23: the pelvis offset's rise filter, whose time constant follows the walk's cycle
    frequency (:func:`freewalk.walking.plan._rise_time`); session 25: the toes' lift filter
    of the slowest walks (:data:`freewalk.walking.plan.TOES_UP_TIME_SLOW`)."""
    frames, rows = x.shape
    again = restart.shape[0] > 0
    for m in range(rows):
        y, v = _lowpass_start(x, carry, m)
        for k in range(frames):
            xk = x[k, m]
            if again:
                rests, y, v = _lowpass_restart(bool(restart[k, m]), xk, y, v)
                if rests:
                    out[k, m] = xk
                    continue
            w = 1.0 / tau[k, m]
            step = dt[k]
            y, v = _lowpass_step(y, v, xk, step, math.exp(-w * step), w, below, soft)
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



def _inline(f: F) -> F:
    """numba's ``register_jitable(inline="always")``: a helper of the compiled passes that numba
    inlines into its caller (its IR, before LLVM sees it), not a kernel of its own (no cache
    entry: its callers' machine code holds it); called from Python, the plain function. (A
    jitted helper that takes an array stays a call: LLVM did not inline the read-ahead's
    bins' reader, and the four chains of :func:`_ahead4` could not overlap across calls.)"""
    inlined: F = register_jitable(inline="always")(f)
    return inlined


@_inline
def _lowpass_start(x: FloatArray, carry: FloatArray, m: int) -> tuple[float, float]:
    """Row ``m``'s carried (value, rate) of the low-pass filter: a value that is not finite
    (no frame before) at rest on the first frame's input of ``x`` (F, M) (0 with no frame),
    a rate that is not finite at 0."""
    y = carry[m, 0]
    v = carry[m, 1]
    if not math.isfinite(y):
        y = x[0, m] if x.shape[0] else 0.0
    if not math.isfinite(v):
        v = 0.0
    return y, v


@_inline
def _lowpass_restart(restart: bool, xk: float, y: float, v: float) -> tuple[bool, float, float]:
    """A frame's restart of the low-pass filter (:func:`lowpass_rows`' ``restart``): where
    ``restart`` is set, True and a NaN (value, rate), the frame's output being its input
    ``xk`` and the frame after starting from rest on its own input; else False and the
    (value, rate) to step from: at rest on ``xk`` after a restart (a value that is not
    finite), or ``y``, ``v`` as they were."""
    if restart:
        return True, math.nan, math.nan
    if not math.isfinite(y):
        return False, xk, 0.0
    return False, y, v


@_inline
def _lowpass_step(y: float, v: float, xk: float, step: float, decay: float, w: float,
                  below: float, soft: bool) -> tuple[float, float]:
    """One frame of :func:`lowpass_rows`'s filter from (``y``, ``v``) with the input held at
    ``xk`` over ``step`` seconds (``decay`` = exp(-w step)): the new (value, rate)."""
    e = y - xk
    free = xk + (e + (v + w * e) * step) * decay
    v_free = (v - (v + w * e) * w * step) * decay
    if soft:
        a = -free
        b = -xk
        d = a - b
        new = -(0.5 * (a + b + math.sqrt(d * d + below * below)))
        return new, (v_free + (new - free) / max(step, 1e-9) if step > 0.0 else v_free)
    return free, v_free


@_inline
def _passed(table: FloatArray, m: int, ph0: float, n0: float, ph: float, nk: float,
            step: float) -> float:
    """Row ``m``'s ``table`` (M, B) written at the bin centres the frame passed, from the
    frame before (t% ``ph0``, need ``n0``) to this one (``ph``, ``nk``), linearly between
    them; returns the rate of t% over the ``step`` (0 where no frame came before, the step is
    not positive or the t% went back: nothing written)."""
    bins = table.shape[1]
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
    return rate


@_inline
def _coming(table: FloatArray, m: int, ph: float, i: int, step: float, rate: float,
            nk: float, pref: float, width: float) -> float:
    """The negated join of the need ``i`` steps ahead of t% ``ph`` (at ``rate``) read from row
    ``m`` of ``table``, linearly between bin centres (:func:`_join`). The two bins' indices
    are taken modulo B only where they wrap (the same bins)."""
    bins = table.shape[1]
    u = (ph + i * step * rate) * bins - 0.5
    lo = int(math.floor(u))
    if lo >= 0 and lo < bins - 1:
        return _join(table[m, lo], table[m, lo + 1], u - lo, nk, pref, width)
    return _join(table[m, lo % bins], table[m, (lo + 1) % bins], u - lo, nk, pref, width)


@_inline
def _join(a: float, b: float, f: float, nk: float, pref: float, width: float) -> float:
    """The need ``f`` of the way from bin value ``a`` to ``b`` (one never written, NaN: the
    frame's own need ``nk``) joined with the preference ``pref``, negated:
    -ramp_max(need, pref) (``width``)."""
    ni = a + (b - a) * f
    if math.isfinite(ni):
        return -(pref + _ramp(ni - pref, width))
    return -(pref + _ramp(nk - pref, width))


@_inline
def _toward(y: float, v: float, xi: float, w: float, step: float, decay: float,
            below: float) -> tuple[float, float]:
    """One step of the read-ahead's filter from (``y``, ``v``) towards the input ``xi``:
    :func:`lowpass_rows`'s exact step (``decay`` = exp(-w step)), its value rounded towards
    the input from 2 ``below`` under it, xi - smooth_ramp(d) with d = xi - free - below, and
    its rate times the ramp's slope. Where ``below`` > 0 and |d| >= ``below`` the ramp is
    d with the slope exactly 1 (d / below >= 1: its smootherstep of 1), or +0 with the slope
    +0 (d / below <= -1: of +0): those two are returned without the ramp's division (the
    same bits, a NaN d taking the ramp)."""
    e = y - xi
    free = xi + (e + (v + w * e) * step) * decay
    v_free = (v - (v + w * e) * w * step) * decay
    d = xi - free - below
    if below > 0.0:
        if d >= below:
            return xi - d, v_free
        if d <= -below:
            return xi, v_free * 0.0
    return xi - _ramp(d, below), v_free * _ramp_slope(d, below)


@_inline
def _ahead1(table: FloatArray, m: int, ph: float, nk: float, pref: float, x0: float,
            step: float, rate: float, count: int, decay: float, w: float, below: float,
            width: float) -> float:
    """The read-ahead of one frame of row ``m``: from rest on the join ``count`` steps ahead,
    through :func:`_toward` back to the frame's own join ``x0``; its value there."""
    y = _coming(table, m, ph, count, step, rate, nk, pref, width)
    v = 0.0
    for i in range(count - 1, 0, -1):
        y, v = _toward(y, v, _coming(table, m, ph, i, step, rate, nk, pref, width), w, step,
                       decay, below)
    return _toward(y, v, x0, w, step, decay, below)[0]


@_inline
def _ahead4(table: FloatArray, rows: IntArray, k: int, phase: FloatArray, need: FloatArray,
            prefer: FloatArray, rate: FloatArray, step: float, count: int, decay: FloatArray,
            w: FloatArray, below: float, width: float, out: FloatArray) -> None:
    """:func:`_ahead1` of frame ``k`` of the four ``rows`` at once, each from its own join in
    ``out`` (F, M) and into it, each with its own filter (``w`` and ``decay`` (4,)): four
    independent chains in one loop, which the CPU overlaps (one chain waits on each step's
    divisions and ramps)."""
    m0, m1, m2, m3 = rows[0], rows[1], rows[2], rows[3]
    p0, n0, f0, r0 = phase[k, m0], need[k, m0], prefer[k, m0], rate[0]
    p1, n1, f1, r1 = phase[k, m1], need[k, m1], prefer[k, m1], rate[1]
    p2, n2, f2, r2 = phase[k, m2], need[k, m2], prefer[k, m2], rate[2]
    p3, n3, f3, r3 = phase[k, m3], need[k, m3], prefer[k, m3], rate[3]
    w0, w1, w2, w3 = w[0], w[1], w[2], w[3]
    d0, d1, d2, d3 = decay[0], decay[1], decay[2], decay[3]
    y0 = _coming(table, m0, p0, count, step, r0, n0, f0, width)
    y1 = _coming(table, m1, p1, count, step, r1, n1, f1, width)
    y2 = _coming(table, m2, p2, count, step, r2, n2, f2, width)
    y3 = _coming(table, m3, p3, count, step, r3, n3, f3, width)
    v0 = v1 = v2 = v3 = 0.0
    for i in range(count - 1, 0, -1):
        c0 = _coming(table, m0, p0, i, step, r0, n0, f0, width)
        c1 = _coming(table, m1, p1, i, step, r1, n1, f1, width)
        c2 = _coming(table, m2, p2, i, step, r2, n2, f2, width)
        c3 = _coming(table, m3, p3, i, step, r3, n3, f3, width)
        y0, v0 = _toward(y0, v0, c0, w0, step, d0, below)
        y1, v1 = _toward(y1, v1, c1, w1, step, d1, below)
        y2, v2 = _toward(y2, v2, c2, w2, step, d2, below)
        y3, v3 = _toward(y3, v3, c3, w3, step, d3, below)
    out[k, m0] = _toward(y0, v0, out[k, m0], w0, step, d0, below)[0]
    out[k, m1] = _toward(y1, v1, out[k, m1], w1, step, d1, below)[0]
    out[k, m2] = _toward(y2, v2, out[k, m2], w2, step, d2, below)[0]
    out[k, m3] = _toward(y3, v3, out[k, m3], w3, step, d3, below)[0]


AHEAD_BLOCK = 4
"""Rows of :func:`lookahead_rows` taken together: their tables copied, then frame by frame
their bins written and, where all of them read ahead, their four chains in one loop
(:func:`_ahead4`). (Rows one by one, each read-ahead step waited on the one before: about
22 ns a step. All rows' bins first, then all read-aheads, lost the tables from the cache
between the two.)"""


@_jit
def lookahead_rows(need: FloatArray, prefer: FloatArray, phase: FloatArray, dt: FloatArray,
                   w: FloatArray, below: float, prefer_width: float, horizon: float,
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
    rest, through :func:`lowpass_rows`'s filter with its smooth minimum (``below``; its rate
    1 / time constant ``w`` (F, M), the frame's and row's: a crowd mixes speeds, session 21):
    ``out`` is the filter's value at the frame, never above the frame's own negated join,
    lowered ahead of a coming need by as much as the filter would have fallen to it.
    ``table`` starts as the ``carried`` table (M, B), copied row by row as each row begins
    (one pass over the table, not a copy then the rows; ``carried`` is never written).

    Rows are independent: they go in blocks of :data:`AHEAD_BLOCK` (session 20), a row's
    decay exp(-w dt) taken again only where its ``w`` is not the row's before it in the
    block; each row's operations are those of one row alone, in their order (the same bits)."""
    frames, rows = need.shape
    bins = table.shape[1]
    going = np.empty(AHEAD_BLOCK, dtype=np.int64)
    rate = np.empty(AHEAD_BLOCK)
    rw = np.empty(AHEAD_BLOCK)
    decay = np.empty(AHEAD_BLOCK)
    for b0 in range(0, rows, AHEAD_BLOCK):
        b1 = min(b0 + AHEAD_BLOCK, rows)
        for m in range(b0, b1):
            for j in range(bins):
                table[m, j] = carried[m, j]
        for k in range(frames):
            step = dt[k]
            n = 0
            for m in range(b0, b1):
                ph, nk, pref = phase[k, m], need[k, m], prefer[k, m]
                r = _passed(table, m, last[m, 0], last[m, 1], ph, nk, step)
                # (the frame's own join, where no read-ahead runs the value itself)
                out[k, m] = -(pref + _ramp(nk - pref, prefer_width))
                last[m, 0] = ph
                last[m, 1] = nk
                if r > 0.0:
                    going[n] = m
                    rate[n] = r
                    rw[n] = w[k, m]
                    if n > 0 and rw[n] == rw[n - 1]:
                        decay[n] = decay[n - 1]
                    else:
                        decay[n] = math.exp(-rw[n] * step)
                    n += 1
            if n == 0:
                continue
            # (rounded, not ceiled: the same count for a step of the same length
            # within rounding, in a clip and stepped frame by frame)
            count = max(min(int(horizon / step + 0.5), 256), 1)
            if n == AHEAD_BLOCK:
                _ahead4(table, going, k, phase, need, prefer, rate, step, count, decay, rw,
                        below, prefer_width, out)
                continue
            for i in range(n):
                m = going[i]
                out[k, m] = _ahead1(table, m, phase[k, m], need[k, m], prefer[k, m],
                                    out[k, m], step, rate[i], count, decay[i], rw[i], below,
                                    prefer_width)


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
