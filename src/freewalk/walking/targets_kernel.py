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
from freewalk.walking.plan_kernel import _clip_unit, _smootherstep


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
    ``steps`` (F,), the frames' seconds). ``consts``: LEAVE_HIGH, LEAVE_HIGH_SPAN, LEAVE_AGE,
    the lift, LEAVE_SPAN, the toes' lift, LEAVE_TOES_BEFORE, LEAVE_TOES_BEFORE +
    LEAVE_TOES_AFTER."""
    high, high_span, age, lift, span = consts[0], consts[1], consts[2], consts[3], consts[4]
    toes, toes_before, toes_span = consts[5], consts[6], consts[7]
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
            tilt[k, j] = toes * _smootherstep(_clip_unit(u)) * share
