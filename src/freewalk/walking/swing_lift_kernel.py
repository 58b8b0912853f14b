"""Compiled (numba) passes of the swing's lift (:func:`freewalk.walking.plan._swing_lift`,
4.3): a swinging foot following the pelvis offset, the lift a landed foot carries down into
its contact, the clearance of the swinging feet and the floor's smooth maximum, each pass the
NumPy expressions' operations in their order, so the same bits (session 17: about forty
ufunc calls of two feet a step, each about a microsecond).

The exponentials and logarithms were NumPy's, one call each between the passes: the
clearance's ``np.exp`` and ``np.log`` (:func:`freewalk.walking.plan._clearance`'s) and the
floor's softplus, ``np.logaddexp(0.0, x / width)``. Session 18 (pivotlift): numba's
``math.exp``, ``math.log`` and ``np.logaddexp`` give NumPy's bits on this machine (no
AVX-512: NumPy's loops call the C library's), so :func:`swing_lift_rows` takes them in one
call with the passes.

Array layouts (float64 unless said, C-contiguous): ``(F, M)`` one value per frame and column
(a foot of a walker, the two feet of a walker consecutive), ``(M,)`` a value per column
carried from the chunk before, ``(F, M // 2)`` one value per frame and walker, ``(F, M, P,
3)`` a foot's P target points, ``(F, M, P)`` the floor under them.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import (
    _clip_unit,
    _maximum,
    _smootherstep,
    _softplus,
    clearance_parts,
    sum_rows,
)


@_jit
def _push_share(pitch: float, per_push: float, lo: float, hi: float) -> float:
    """:data:`freewalk.walking.plan.CLEAR_PUSH_SOFTNESS` (``per_push``) times a smootherstep
    of the strike's ``pitch`` in size over [``lo``, ``hi``] (CLEAR_PUSH_PITCH): the width the
    clearance's softplus gains per metre the follow pushes a swinging foot down (NumPy's
    ``per_push * smootherstep(clip((abs(pitch) - lo) / (hi - lo), 0, 1))``; NaN kept)."""
    return per_push * _smootherstep(_clip_unit((abs(pitch) - lo) / (hi - lo)))


@_jit
def lift_rows(contact: BoolArray, release_phase: FloatArray, part: FloatArray,
              dz: FloatArray, raised: FloatArray, carried: FloatArray, since: FloatArray,
              free: BoolArray, ground: FloatArray, clear: FloatArray, pitch: FloatArray,
              uneven: bool, phases: bool, consts: FloatArray, pts: FloatArray,
              swing_lift: FloatArray, landed_lift: FloatArray, scaled: FloatArray,
              top: FloatArray, wide: FloatArray) -> bool:
    """The swing's lift and the lift carried into the contact, added to the targets' heights,
    then the first half of the swinging feet's clearance. A row r is column ``r % M`` of
    frame ``r // M``, M the columns of ``carried`` (M,).

    Per row: the follow, 0 where the foot is in ``contact`` or its ``release_phase`` < 0
    (never released), else the smootherstep of the swing's ``part`` over FOLLOW_SPAN clipped
    to [0, 1]; ``swing_lift`` the follow times the walker's pelvis offset ``dz`` (F, M // 2;
    the two feet of a walker consecutive columns), less the clearance's ``raised`` lift where
    ``uneven``; ``landed_lift`` the swing's lift at the column's last frame out of contact up
    to this one, else the ``carried`` one (:func:`freewalk.walking.supports.last_index`'s
    index, taken). Each of the foot's points ``pts`` (R, P, 3) rises by ``max(landed_lift,
    0) ease`` in contact (``ease`` 0 where ``phases``, else one less the smootherstep of
    ``since`` over LAND_EASE clipped: one less ``Chunk.landed``), by the swing's lift out of
    it. ``np.maximum`` as NumPy's (:func:`freewalk.walking.plan_kernel._maximum`).

    Then, where any foot is ``free`` (swings; the result: True), the points' shortfalls
    under ``clear`` (R,) above the ``ground`` (R, P):
    :func:`freewalk.walking.plan_kernel.clearance_parts` into ``scaled`` (R, P) and ``top``
    (R,), whose exponentials the caller takes; and ``wide`` (R,), the width of the softplus
    that lifts each foot to its clearance (:func:`floor_arg_rows`): CLEAR_SOFTNESS, plus
    :func:`_push_share` of the strike's ``pitch`` (R,) times the depth the follow pushes the
    foot down by (its ``-follow dz`` where positive; session 24,
    :data:`freewalk.walking.plan.CLEAR_PUSH_SOFTNESS`), exactly CLEAR_SOFTNESS where that
    share is 0 (or NaN) or the follow lifts. ``consts``: FOLLOW_SPAN, LAND_EASE,
    CLEAR_SOFTNESS, CLEAR_PUSH_SOFTNESS, CLEAR_PUSH_PITCH's two ends."""
    follow_span, land_ease, clear_w = consts[0], consts[1], consts[2]
    cols, n = carried.shape[0], pts.shape[1]
    frames = pts.shape[0] // cols
    for j in range(cols):
        last = -1
        for k in range(frames):
            r = k * cols + j
            on = contact[r]
            if on or release_phase[r] < 0.0:
                follow = 0.0
            else:
                follow = _smootherstep(_clip_unit(part[r] / follow_span))
            s = follow * dz[k, j // 2]
            k_push = _push_share(pitch[r], consts[3], consts[4], consts[5])
            wide[r] = clear_w + k_push * -s if k_push > 0.0 and s < 0.0 else clear_w
            if uneven:
                s = s - raised[r]
            swing_lift[r] = s
            if not on:
                last = r
            landed = swing_lift[last] if last >= 0 else carried[j]
            landed_lift[r] = landed
            if on:
                ease = 0.0 if phases else 1.0 - _smootherstep(_clip_unit(since[r] / land_ease))
                lift = _maximum(landed, 0.0) * ease
            else:
                lift = s
            for i in range(n):
                pts[r, i, 2] += lift
    for r in range(free.shape[0]):
        if free[r]:
            clearance_parts(pts, ground, clear, clear_w, scaled, top)
            return True
    return False


@_jit
def _raise_point_args(pts: FloatArray, ground: FloatArray, r: int, lift: float, width: float,
                      arg: FloatArray) -> None:
    """Row ``r``'s points' heights ``pts`` (R, P, 3) raised by ``lift``, then ``arg`` (R, P)
    each height over its ``ground`` (R, P) over the floor's ``width``: the softplus's
    argument."""
    for i in range(pts.shape[1]):
        z = pts[r, i, 2] + lift
        pts[r, i, 2] = z
        arg[r, i] = (z - ground[r, i]) / width


@_jit
def floor_arg_rows(pts: FloatArray, ground: FloatArray, free: BoolArray, contact: BoolArray,
                   top: FloatArray, log_sum: FloatArray, cleared: bool, consts: FloatArray,
                   wide: FloatArray, arg: FloatArray) -> None:
    """The swinging feet's clearance added to their points' heights, then the floor's
    softplus argument of every point.

    Per foot r (R,): where ``cleared`` (some foot swings) and the foot is ``free``, the
    softplus, ``wide`` (R,) wide (:func:`lift_rows`'s), of the smooth maximum of its
    shortfalls (``top + CLEAR_SOFTNESS log_sum``,
    :func:`freewalk.walking.plan_kernel.clearance_rows`'s; ``log_sum`` read only there), else
    0, added to each of its
    points' heights ``pts`` (R, P, 3); then ``arg`` (R, P) the height over the ``ground``
    (R, P) over the width, HOVER_SOFTNESS in ``contact``, FLOOR_SOFTNESS out of it.
    ``consts``: CLEAR_SOFTNESS, HOVER_SOFTNESS, FLOOR_SOFTNESS."""
    clear_w, hover, floor = consts[0], consts[1], consts[2]
    for r in range(pts.shape[0]):
        # (only a free foot's: ``log_sum`` is only the free feet's)
        add = _softplus(top[r] + clear_w * log_sum[r], wide[r]) if cleared and free[r] \
            else 0.0
        _raise_point_args(pts, ground, r, add, hover if contact[r] else floor, arg)


@_jit
def raise_arg_rows(pts: FloatArray, ground: FloatArray, raise_by: FloatArray,
                   leave_up: FloatArray, leaving: bool, contact: BoolArray, consts: FloatArray,
                   raised: FloatArray, ankle: FloatArray, arg: FloatArray) -> None:
    """The targets' last lift (:func:`freewalk.walking.plan._targets`): per foot r (R,), the
    clearance's ``raise_by`` plus, where ``leaving``, a leaving foot's ``leave_up`` is its
    ``raised`` lift, added to its ankle's height ``ankle`` (R, 3) and its points' ``pts`` (R,
    P, 3); then ``arg`` (R, P), the floor's softplus argument as :func:`floor_arg_rows`
    writes it. ``consts``: CLEAR_SOFTNESS, HOVER_SOFTNESS, FLOOR_SOFTNESS."""
    hover, floor = consts[1], consts[2]
    for r in range(pts.shape[0]):
        lift = raise_by[r] + leave_up[r] if leaving else raise_by[r]
        raised[r] = lift
        _raise_point_args(pts, ground, r, lift, hover if contact[r] else floor, arg)
        ankle[r, 2] += lift


@_jit
def floor_rows(ground: FloatArray, contact: BoolArray, soft: FloatArray, consts: FloatArray,
               pts: FloatArray) -> None:
    """Each point's height ``pts`` (R, P, 3) kept above the floor: its ``ground`` (R, P) plus
    the width (HOVER_SOFTNESS in ``contact`` (R,), else FLOOR_SOFTNESS) times ``soft`` (R,
    P), NumPy's ``logaddexp(0, arg)`` of :func:`floor_arg_rows`'s argument. ``consts``:
    CLEAR_SOFTNESS, HOVER_SOFTNESS, FLOOR_SOFTNESS."""
    hover, floor = consts[1], consts[2]
    n = pts.shape[1]
    for r in range(pts.shape[0]):
        width = hover if contact[r] else floor
        for i in range(n):
            pts[r, i, 2] = ground[r, i] + width * soft[r, i]


SOFTPLUS_LINEAR = 40.0
"""The argument above which :func:`_softplus_of` is the argument itself. NumPy's (and
numba's) ``logaddexp(0, a)`` of an ``a`` > 0 is ``a + log1p(exp(-a))``; above 40 the
added term is at most exp(-40) < 4.3e-18, less than half a unit in the last place of any
a >= 32 (2^-48 > 3.5e-15), so the sum rounds to ``a``: the same bits (an infinite ``a``
too: exp(-inf) = 0)."""


@_jit
def _softplus_of(a: float) -> float:
    """``np.logaddexp(0.0, a)``, without its exponential and logarithm where ``a`` >
    :data:`SOFTPLUS_LINEAR` (the same bits: there it is ``a``). A third of a crowd's floor
    arguments (a swinging foot's points, their height over the floor over FLOOR_SOFTNESS)
    are above it."""
    if a > SOFTPLUS_LINEAR:
        return a
    s: float = np.logaddexp(0.0, a)
    return s


@_jit
def swing_lift_rows(contact: BoolArray, release_phase: FloatArray, part: FloatArray,
                    dz: FloatArray, raised: FloatArray, carried: FloatArray, since: FloatArray,
                    free: BoolArray, ground: FloatArray, clear: FloatArray, pitch: FloatArray,
                    uneven: bool, phases: bool, lift_consts: FloatArray,
                    floor_consts: FloatArray, pts: FloatArray, swing_lift: FloatArray,
                    landed_lift: FloatArray) -> None:
    """The whole swing's lift in one call (:func:`freewalk.walking.plan._swing_lift`):
    :func:`lift_rows` (``lift_consts``), then, where it cleared a foot, each shortfall's
    exponential, their sum per foot (:func:`freewalk.walking.plan_kernel.sum_rows`) and its
    logarithm (``np.exp``, ``np.add.reduce`` and ``np.log`` as NumPy took them, the same
    bits; the free feet's only, session 20), :func:`floor_arg_rows` and :func:`floor_rows`
    about the softplus ``np.logaddexp(0, arg)`` of each point (:func:`_softplus_of`,
    ``floor_consts``). Arrays as :func:`lift_rows`
    takes them; ``swing_lift`` and ``landed_lift`` (R,) written, ``pts`` (R, P, 3) moved."""
    rows, n = pts.shape[0], pts.shape[1]
    scaled = np.empty((rows, n))
    top, log_sum, wide = np.empty(rows), np.empty(rows), np.empty(rows)
    cleared = lift_rows(contact, release_phase, part, dz, raised, carried, since, free,
                        ground, clear, pitch, uneven, phases, lift_consts, pts, swing_lift,
                        landed_lift, scaled, top, wide)
    if cleared:
        # (the free feet's only: :func:`floor_arg_rows` reads no other foot's; the others'
        # sums are of their shortfalls as they are, never read)
        for r in range(rows):
            if free[r]:
                for i in range(n):
                    scaled[r, i] = math.exp(scaled[r, i])
        sum_rows(scaled, log_sum)
        for r in range(rows):
            if free[r]:
                log_sum[r] = math.log(log_sum[r])
    floor_arg_rows(pts, ground, free, contact, top, log_sum, cleared, floor_consts, wide,
                   scaled)
    for r in range(rows):
        for i in range(n):
            scaled[r, i] = _softplus_of(scaled[r, i])
    floor_rows(ground, contact, scaled, floor_consts, pts)
