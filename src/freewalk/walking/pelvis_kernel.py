"""Compiled (numba) passes of the pelvis offset (:func:`freewalk.walking.plan._pelvis`, 4.3),
in two calls about NumPy's hyperbolic tangent (session 18; before, about twenty calls and
conversions a step: the need's pass, three low-pass filters, the look-ahead, four rounded
maximums about NumPy's powers, the saturations' two passes and the smoothing's three).

:func:`need_ahead_rows`: the legs' need and the preference (``plan_kernel.pelvis_need_rows``),
the preference's filter (``smooth_kernel.lowpass_rows``), the legs' need joined and joined
with the preference (:func:`freewalk.walking.smooth.ramp_max`), the look-ahead
(``smooth_kernel.lookahead_rows``) and the saturations' arguments
(``plan_kernel.saturate_args``). Then the caller takes NumPy's ``tanh`` of them (NumPy's own
vectorized loop: numba's ``math.tanh`` gives other bits), and :func:`offset_rows` finishes:
the saturations (``plan_kernel.neg_saturated_rows``), the rise filter, and the smoothing last
within what the legs allow (its filter, two tail-less rounded minimums and the ease-in,
``plan_kernel.smooth_ease_rows``).

The same operations in the same order as the NumPy expressions they replaced (the same
bits): a filter's decays ``exp(-w dt)`` by ``math.exp`` (NumPy's ``np.exp`` gives the same
bits on this machine, as the session's check found), a ramp's fourth power ``u ** 4.0`` by
the C library's ``pow`` as NumPy's ``u ** 4`` takes it here (no SVML: the same bits; the test
compares them). On a machine where NumPy's power or exponential is its own SIMD loop these
would differ in the last bit, not in meaning.

Array layouts (float64, C-contiguous): F frames, B walkers (a Walker's batch of one, a
Crowd's), the two feet of a walker last: ``(F, B, 2, 3)`` a point per foot, ``(F, B, 2)`` a
value per foot, ``(F, B)`` a value per walker's frame, ``(F B,)`` its flat rows (frame-major),
``(B, 2)`` a carried (value, rate) or (t%, need) per walker, ``(B, K)`` the look-ahead's table
of K bins. ``consts``: :data:`freewalk.walking.plan._PELVIS_ROWS_CONSTS`'s order.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import FloatArray
from freewalk.compiled import jit
from freewalk.walking.plan_kernel import (
    neg_saturated_rows,
    pelvis_need_rows,
    saturate_args,
    smooth_ease_rows,
)
from freewalk.walking.smooth_kernel import lookahead_rows, lowpass_rows, lowpass_timed_rows

# (the constants' places in ``consts``; the first six are pelvis_need_rows's own)
_NEED = 6
_DZ_TIME, _DZ_SOFTNESS, _PREFER_SOFTNESS = 6, 7, 8
_AHEAD_TIME, _AHEAD_SOFTNESS, _AHEAD = 9, 10, 11
_RISE_TIME, _RISE_SOFTNESS = 12, 13
_SMOOTH_TIME, _MARGIN, _LAG, _ROUNDING, _EASE = 14, 15, 16, 17, 18
# (_SMOOTH_TIME and _MARGIN are the fast walks' values: the pass reads them per frame and walker,
# ``smooth_time`` and ``margin``, plan._smooth_rows)


@jit
def _ramp(x: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.smooth_ramp` of one value, as its compiled path takes
    it (``ramp_kernel.ramp_u`` then ``ramp_out``): u = clip((x / width + 1) * 0.5, 0, 1) as
    NumPy's clip (a NaN stays NaN), then x where x >= width, else 2 width u^4 (2.5 + u (u -
    3)), the power ``u ** 4.0`` (``pow``, as NumPy's ``u ** 4``)."""
    u = (x / width + 1.0) * 0.5
    if u == u:
        u = u if u > 0.0 else 0.0
        u = u if u < 1.0 else 1.0
    if x >= width:
        return x
    p: float = u ** 4.0
    return 2.0 * width * p * (2.5 + u * (u - 3.0))


@jit
def _ramp_max(a: float, b: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.ramp_max` of one value: ``b + smooth_ramp(a - b)``."""
    return b + _ramp(a - b, width)


@jit
def _lowpass(x: FloatArray, dt: FloatArray, tau: float, below: float, soft: bool,
             carry: FloatArray, out: FloatArray) -> None:
    """:func:`freewalk.walking.smooth.lowpass` of ``x`` (F, M) into ``out`` (F, M), from and
    back into ``carry`` (M, 2), without restarts: w = 1 / tau, each frame's decay exp(-w dt)
    (``dt`` (F,)), then ``smooth_kernel.lowpass_rows``."""
    w = 1.0 / tau
    decay = np.empty(dt.shape[0])
    for k in range(dt.shape[0]):
        decay[k] = math.exp(-w * dt[k])
    lowpass_rows(x, dt, decay, w, below, soft, np.zeros((0, 0), dtype=np.bool_), carry, out)


@jit
def need_ahead_rows(hip: FloatArray, ankle: FloatArray, ankle_t: FloatArray,
                    full: FloatArray, raised: FloatArray, heights: FloatArray,
                    phase: FloatArray, dt: FloatArray, filt: FloatArray, last: FloatArray,
                    rise: FloatArray, smooth: FloatArray, table_in: FloatArray,
                    consts: FloatArray, uneven: bool, unclear: bool, ahead: bool,
                    keep: FloatArray, arg: FloatArray, carry: FloatArray, table: FloatArray
                    ) -> None:
    """The pelvis offset's first pass, to the saturations' arguments ``arg`` (2, F B).

    The legs' need (F, B, 2) and the preference's input and the limit (F B,) from the hips,
    ankles and their targets (``hip``, ``ankle``, ``ankle_t`` (F, B, 2, 3)), the legs' ``full``
    lengths and clearance lift ``raised`` (F, B, 2), the ``heights`` (F, B)
    (``pelvis_need_rows``, ``uneven``, ``unclear``); the preference through the filter of
    DZ_TIME from ``carry[0]``; ``legs``, the rounded maximum of the two feet's needs
    (DZ_SOFTNESS), and ``now``, of it and the preference (DZ_PREFER_SOFTNESS); where
    ``ahead``, the look-ahead of ``legs`` (the first foot's t% of ``phase`` (F, B, 2), the
    ``table_in`` (B, K) read into ``table``, its last frame from ``carry[1]``), negated, else
    ``now``: the offset before its saturation, ``soft``. ``keep`` (3, F B) holds ``soft``,
    ``now`` and the limit for :func:`offset_rows`; ``carry`` (4, B, 2) starts as the four
    carried states (B, 2): the preference's filter ``filt``, the look-ahead's ``last`` frame,
    the ``rise`` filter and the ``smooth``ing's filter, and the first two are brought to the
    chunk's end.
    ``dt`` (F,): the frames' time steps."""
    frames, walkers = heights.shape
    rows = frames * walkers * 2
    carry[0] = filt
    carry[1] = last
    carry[2] = rise
    carry[3] = smooth
    need = np.empty(rows)
    soft, now, limit = keep[0], keep[1], keep[2]
    pref = np.empty(frames * walkers)
    pelvis_need_rows(hip.reshape(rows, 3), ankle.reshape(rows, 3), ankle_t.reshape(rows, 3),
                     full.reshape(rows), raised.reshape(rows), heights.reshape(-1), uneven,
                     unclear, consts[:_NEED], need, pref, limit)
    prefer = np.empty((frames, walkers))
    _lowpass(pref.reshape(frames, walkers), dt, consts[_DZ_TIME], 0.0, False,
             carry[0], prefer)
    legs = np.empty((frames, walkers))
    for k in range(frames):
        for m in range(walkers):
            i = k * walkers + m
            joined = _ramp_max(need[2 * i], need[2 * i + 1], consts[_DZ_SOFTNESS])
            legs[k, m] = joined
            now[i] = _ramp_max(joined, prefer[k, m], consts[_PREFER_SOFTNESS])
    if ahead:
        ph = np.empty((frames, walkers))
        for k in range(frames):
            for m in range(walkers):
                ph[k, m] = phase[k, m, 0]
        came = np.empty((frames, walkers))
        # (one time constant for every walker and frame: the pelvis's, DZ_AHEAD_TIME)
        w = np.empty((frames, walkers))
        w.fill(1.0 / consts[_AHEAD_TIME])
        lookahead_rows(legs, prefer, ph, dt, w,
                       consts[_AHEAD_SOFTNESS], consts[_PREFER_SOFTNESS], consts[_AHEAD],
                       table_in, table, carry[1], came)
        flat = came.reshape(-1)
        for i in range(soft.shape[0]):
            soft[i] = -flat[i]
    else:
        soft[:] = now
    saturate_args(soft, now, limit, arg)


@jit
def offset_rows(keep: FloatArray, tangent: FloatArray, times: FloatArray, dt: FloatArray,
                since: FloatArray, consts: FloatArray, rise_time: FloatArray,
                smooth_time: FloatArray, margin: FloatArray, smooth: bool,
                carry: FloatArray, out: FloatArray) -> None:
    """The pelvis offset's second pass, from :func:`need_ahead_rows`'s ``keep`` and the
    tangents of its arguments (``tangent`` (2, F B)), into ``out`` (F, B).

    The saturations, ``dz = -saturate(soft, limit)`` and ``allowed = -saturate(now,
    limit)``; ``dz`` through the rise filter (its time constant ``rise_time`` (F, B) seconds,
    :func:`freewalk.walking.plan._rise_time`, its smooth minimum DZ_RISE_SOFTNESS; none
    where DZ_RISE_TIME <= 0) from ``carry[2]``; then, where ``smooth``,
    through the smoothing's filter (its time constant ``smooth_time`` (F, B) seconds,
    :func:`freewalk.walking.plan._smooth_rows`) from ``carry[3]``, ``lagged``, kept below
    ``cap``, the tail-less rounded minimum (DZ_SMOOTH_ROUNDING) of ``allowed`` less
    ``margin`` (F, B) and dz + DZ_SMOOTH_LAG, by another: ``-ramp_max(-lagged, -cap)``, eased
    in from dz over DZ_SMOOTH_EASE from ``since`` (B,) or (1,) (``smooth_ease_rows``: a NaN
    start is the chunk's first time of ``times`` (F,), replaced in place; without the ease,
    the smoothed offset itself)."""
    frames, walkers = out.shape
    n = frames * walkers
    both = np.empty((2, n))
    neg_saturated_rows(keep[0], keep[1], keep[2], tangent, both)
    dz, allowed = both[0], both[1]
    none = np.zeros((0, 0), dtype=np.bool_)  # (no restarts)
    if consts[_RISE_TIME] > 0.0:
        risen = np.empty(n)
        lowpass_timed_rows(dz.reshape(frames, walkers), dt, rise_time, consts[_RISE_SOFTNESS],
                           True, none, carry[2], risen.reshape(frames, walkers))
        dz = risen
    flat = out.reshape(n)
    if not smooth:
        flat[:] = dz
        return
    lagged = np.empty(n)
    lowpass_timed_rows(dz.reshape(frames, walkers), dt, smooth_time, 0.0, False, none, carry[3],
                       lagged.reshape(frames, walkers))
    margins = margin.reshape(n)
    lag, r = consts[_LAG], consts[_ROUNDING]
    ease = consts[_EASE] > 0.0
    smoothed = np.empty(n) if ease else flat
    for i in range(n):
        cap = -_ramp_max(-(allowed[i] - margins[i]), -(dz[i] + lag), r)
        smoothed[i] = -_ramp_max(-lagged[i], -cap, r)
    if ease:
        smooth_ease_rows(dz.reshape(frames, walkers), smoothed.reshape(frames, walkers),
                         times, since, consts[_EASE], out)
    else:
        for j in range(since.shape[0]):
            if math.isnan(since[j]):
                since[j] = times[0]

