"""Compiled (numba) kernels of the planned correction's targets
(:func:`freewalk.walking.plan._targets`, 4.3): a foot about to take off lifted and its toes
turned up in its contact's last frames (:func:`freewalk.walking.plan._leaving`, with each
leg's t% per second from the frame before, :func:`_rate`: ``plan._phase_rate`` before
session 17).

The NumPy expressions' operations, in their order (the same bits): ``np.clip`` to [0, 1] as
NumPy clips (NaN kept, -0.0 to 0.0), the smootherstep in Horner's order, ``np.mod`` as NumPy's
floor remainder (``fmod``, then the divisor added where the signs differ). No transcendental
function here.

Array layouts (float64 unless said, C-contiguous): ``(F, N)`` one value per frame and foot of
every walker (a chunk's ``(F, ..., 2)`` flattened after its frame axis).
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import _clip_unit, _maximum, _smootherstep, slow_share


@_jit
def _mod(a: float, b: float) -> float:
    """``np.mod(a, b)`` of one pair: the remainder of C's ``fmod``, ``b`` added where its sign
    and the divisor's differ, a zero remainder signed as ``b`` (NaN kept)."""
    m: float = np.fmod(a, b)  # (exact: numba has no math.fmod)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


@_jit
def _rate(phase: float, prev: float, dt: float) -> float:
    """A leg's t% per second over a frame of ``dt`` seconds from ``prev`` to ``phase``
    (``plan._phase_rate`` before session 17): the rise modulo a cycle over ``dt``, 1 where
    there is no frame (``dt`` not > 0) or no rise."""
    rate = _mod(phase - prev, 1.0) / (dt if dt > 0.0 else 1.0)
    return rate if (dt > 0.0 and rate > 0.0) else 1.0


@_jit
def leaving_rows(phase: FloatArray, stance: FloatArray, last: FloatArray, steps: FloatArray,
                 contact: BoolArray, since: FloatArray, height: FloatArray,
                 consts: FloatArray, up: FloatArray, tilt: FloatArray) -> None:
    """A foot about to take off (:func:`freewalk.walking.plan._leaving`): ``up`` (F, N) how far
    it is lifted straight up, ``tilt`` (F, N) how far its toes are lifted.

    Per frame k and foot j: t% ``phase`` (F, N) less its Ds% ``stance`` (F, N // feet, the
    feet consecutive in a row's last axis, ``feet = N // stance.shape[1]``) is ``before``;
    the share is a smootherstep of the contact's age ``since`` (F, N) over LEAVE_AGE, times
    one less a smootherstep of the lowest point's ``height`` (F, N) over the LEAVE_HIGH band
    (where LEAVE_HIGH_SPAN > 0), where the foot is in ``contact`` (F, N) and before its
    support state's end, else 0; ``up`` the share of the lift's smootherstep over LEAVE_SPAN;
    ``tilt`` (where the toes' lift > 0, else 0) the share of the toes' lift's smootherstep over
    LEAVE_TOES_BEFORE + LEAVE_TOES_AFTER seconds, ``before`` over the leg's t% per second
    (:func:`_rate`: from the frame before, ``last`` (N,) the state's last t% for frame 0, over
    ``steps`` (F,), the frames' seconds). The toes' lift is the slowest walks' where the cycle
    frequency ``fc = (at_rest - stance) / per_fc`` is low: the lift plus ``slow_extra`` times
    ``1 - smootherstep(clip((fc - lo) / band, 0, 1))`` (:func:`freewalk.walking.plan._leaving`,
    LEAVE_TOES_SLOW), and the fastest walks' where it is high: plus ``fast_extra`` times
    ``smootherstep(clip((fc - fast_lo) / fast_band, 0, 1))`` (LEAVE_TOES_FAST; below
    ``fast_lo`` a zero added, the same bits). ``consts``: LEAVE_HIGH, LEAVE_HIGH_SPAN,
    LEAVE_AGE, the lift, LEAVE_SPAN, the toes' lift, LEAVE_TOES_BEFORE, LEAVE_TOES_BEFORE +
    LEAVE_TOES_AFTER, at_rest, per_fc, lo, band, slow_extra, fast_lo, fast_band, fast_extra."""
    high, high_span, age, lift, span = consts[0], consts[1], consts[2], consts[3], consts[4]
    toes, toes_before, toes_span = consts[5], consts[6], consts[7]
    at_rest, per_fc, lo, band, slow_extra = consts[8], consts[9], consts[10], consts[11], consts[12]
    fast_lo, fast_band, fast_extra = consts[13], consts[14], consts[15]
    feet = phase.shape[1] // stance.shape[1]
    for k in range(phase.shape[0]):
        for j in range(phase.shape[1]):
            before = phase[k, j] - stance[k, j // feet]
            low = 1.0
            if high_span > 0.0:
                low = 1.0 - _smootherstep(_clip_unit((height[k, j] - high) / high_span))
            share = 0.0
            if contact[k, j] and before < 0.0:
                share = _smootherstep(_clip_unit(since[k, j] / age)) * low
            up[k, j] = lift * _smootherstep(_clip_unit(before / span + 1.0)) * share
            if toes <= 0.0:
                tilt[k, j] = 0.0
                continue
            prev = last[j] if k == 0 else phase[k - 1, j]
            u = (before / _rate(phase[k, j], prev, steps[k]) + toes_before) / toes_span
            ds = stance[k, j // feet]
            slow = slow_share(ds, at_rest, per_fc, lo, band)
            fast = 1.0 - slow_share(ds, at_rest, per_fc, fast_lo, fast_band)
            lift_toes = toes + slow_extra * slow + fast_extra * fast
            tilt[k, j] = lift_toes * _smootherstep(_clip_unit(u)) * share


@_jit
def swing_clear_rows(progress: FloatArray, seen: BoolArray, release_phase: FloatArray,
                 support: BoolArray, contact: BoolArray, coach_heading: FloatArray,
                 off: FloatArray, consts: FloatArray, clear: FloatArray, swinging: BoolArray,
                 heading: FloatArray) -> None:
    """The swing's clearance of each foot (:func:`freewalk.walking.plan._targets`): per frame
    k and foot j, ``clear`` (F, N) SWING_LIFT of the lift's share at the release's
    ``progress`` (F, N), ``start + (1 - start)`` a smootherstep of its clipped ``progress /
    span``, where the foot ``swinging`` (F, N): not in ``contact`` (F, N) and not
    ``never`` released yet (no contact ``seen`` (F, N), the state's ``release_phase`` (N,)
    below 0, in the walk motor's ``support``, F, N), else 0; and each target's ``heading``
    (F, N), the coach's (F, N) and the turn's yaw, ``off`` (F, N, 7) column 5. ``consts``:
    the share's start, its span, SWING_LIFT."""
    start, span, lift = consts[0], consts[1], consts[2]
    for k in range(progress.shape[0]):
        for j in range(progress.shape[1]):
            never = not seen[k, j] and release_phase[j] < 0.0 and support[k, j]
            free = not (contact[k, j] or never)
            swinging[k, j] = free
            lam = start + (1.0 - start) * _smootherstep(_clip_unit(progress[k, j] / span))
            clear[k, j] = lift * lam if free else 0.0
            heading[k, j] = coach_heading[k, j] + off[k, j, 5]


@_jit
def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip(x, lo, hi)`` of one value, to the bit: NaN kept, the maximum with ``lo``
    then the minimum with ``hi`` as NumPy's clip takes them (-0.0 to a ``lo`` of 0.0)."""
    if math.isnan(x):
        return x
    m = x if x > lo else lo
    return m if m < hi else hi


@_jit
def toes_tilt_rows(pts: FloatArray, heel: FloatArray, toes_up: FloatArray,
                   heading: FloatArray, toes_max: float, tilt: FloatArray) -> None:
    """The rotation vector ``tilt`` (R, 3) that turns a foot's toes up about its heel's
    pivot (:func:`freewalk.walking.plan._targets`): per foot, its toes' lift ``toes_up``
    (R,) over the arm, the horizontal distance of its extremity (``pts`` (R, 4, 3), point 3)
    from the pivot ``heel`` (R, 3), at least 1 mm, clipped to [0, ``toes_max``]
    (TOES_UP_MAX) and negated, times the foot's lateral axis at its ``heading`` (R,),
    (-sin, cos, 0): :func:`freewalk.walking.plan_kernel.lateral_rows`'s."""
    for r in range(toes_up.shape[0]):
        d = pts[r, 3, 0] - heel[r, 0]
        s = d * d
        d = pts[r, 3, 1] - heel[r, 1]
        s += d * d
        arm = _maximum(math.sqrt(s), 1e-3)
        turn = -_clip(toes_up[r] / arm, 0.0, toes_max)
        tilt[r, 0] = turn * -math.sin(heading[r])
        tilt[r, 1] = turn * math.cos(heading[r])
        tilt[r, 2] = turn * 0.0


@_jit
def toes_lift_rows(need: FloatArray, held: FloatArray, part: FloatArray, level: FloatArray,
                   swinging: BoolArray, mode: int, consts: FloatArray, out: FloatArray
                   ) -> None:
    """A swinging foot's toes' lift (:func:`freewalk.walking.plan._toes_up`) after its filter,
    per foot (R,): the fade, one less a smootherstep of the swing's ``part`` past TOES_UP_FADE
    over the rest of it; ``mode`` 0 the maximum of the toes' ``need`` and the filter's
    negated ``held`` value, faded; 1 (a foot laid flat, constraint 4) the need less what does
    not level it (its ``level``, the heel's height over the toes', over TOES_UP_LEVEL_BAND),
    by the fade, or the held value faded, the higher; 2 the need or the held value faded, the
    higher; 0 where the foot does not swing (``swinging``). ``consts``: TOES_UP_FADE, 1 -
    TOES_UP_FADE, TOES_UP_LEVEL_BAND. ``np.maximum`` as NumPy's
    (:func:`freewalk.walking.plan_kernel._maximum`)."""
    start, rest, band = consts[0], consts[1], consts[2]
    for r in range(need.shape[0]):
        fade = 1.0 - _smootherstep(_clip_unit((part[r] - start) / rest))
        n = need[r]
        if mode == 0:
            lift = _maximum(n, -held[r]) * fade
        elif mode == 1:
            share = _smootherstep(_clip_unit(level[r] / band))
            kept = n - (1.0 - fade) * share * _maximum(n - _maximum(level[r], 0.0), 0.0)
            lift = _maximum(kept, -held[r] * fade)
        else:
            lift = _maximum(n, -held[r] * fade)
        out[r] = lift if swinging[r] else 0.0


@_jit
def ahead_rates_rows(stance: FloatArray, tau: float, gate: FloatArray, out: FloatArray
                     ) -> None:
    """The rate ``out`` (F, N) = 1 / time constant of the swing lift's read-ahead filter
    (:func:`freewalk.walking.plan._ahead`, session 21) per frame and foot, by the walk's cycle
    frequency fc read from its Ds% ``stance`` (F, N // feet, as :func:`leaving_rows` reads
    it): ``tau`` (LIFT_AHEAD_TIME) plus ``gate[6]`` (LIFT_AHEAD_TIME_MID - LIFT_AHEAD_TIME)
    times the band's share, 1 between two bands of fc and 0 below the lower and above the
    upper: 1 - :func:`slow_share` over the lower band (``gate[2]`` Hz, ``gate[3]`` wide) times
    :func:`slow_share` over the upper (``gate[4]``, ``gate[5]``); ``gate[0:2]``: Ds% at fc =
    0 and its loss per Hz. Where ``gate[6]`` is 0 the rate is 1 / ``tau`` at every speed
    (exactly: the share is not taken)."""
    at_rest, per_fc, lo, lo_band, hi, hi_band, more = (gate[0], gate[1], gate[2], gate[3],
                                                       gate[4], gate[5], gate[6])
    feet = out.shape[1] // stance.shape[1]
    for k in range(out.shape[0]):
        for j in range(out.shape[1]):
            t = tau
            if more != 0.0:
                s = stance[k, j // feet]
                share = (slow_share(s, at_rest, per_fc, hi, hi_band)
                         * (1.0 - slow_share(s, at_rest, per_fc, lo, lo_band)))
                t = tau + more * share
            out[k, j] = 1.0 / t
