"""The feet's targets on a level floor (:func:`freewalk.walking.plan._targets`, 4.3) in one
compiled call (session 18): the coach foot moved by its offset, the swing's clearance
(:func:`freewalk.walking.plan._swing_clear`), the toes' need and lift with its filter
(:func:`freewalk.walking.plan._toes_up`), a leaving foot's lift
(:func:`freewalk.walking.plan._leaving`), the toes turned up about the heel, the whole foot's
clearance read ahead (:func:`freewalk.walking.plan._ahead` with the landed heel's hold,
:func:`freewalk.walking.plan._landing_need`) and the last lift over the floor
(:func:`freewalk.walking.plan._raised`), so that the NumPy glue between those passes (row
conversions, temporaries, ``np.where``, a dozen dispatches) is gone.

Each stage here only *orders* the passes; every formula stays in its own pass, where it was
written: :mod:`freewalk.walking.targets_kernel` (the clearance's share, the leaving lift, the
toes' tilt and lift), :mod:`freewalk.walking.plan_kernel` (the turn of the foot's points, the
clearance's smooth maximum, the heel's pivot), :mod:`freewalk.walking.smooth_kernel` (the
filters' recursions), :mod:`freewalk.walking.swing_lift_kernel` (the last lift). The NumPy
functions between them are here as NumPy takes them: ``np.exp``, ``np.log`` and
``np.logaddexp`` of float64 as numba's ``math.exp``, ``math.log`` and ``np.logaddexp`` (the
same bits on this CPU: session 18's checks, 200,000 random arguments, and bits.py),
``np.where``'s choice, ``np.min``'s NaN (:func:`freewalk.walking.plan_kernel._minimum`).

Array layouts: row ``f * M + m`` is column ``m`` (a foot of a walker) of frame ``f``; ``(R,
P, 3)`` a foot's points, ``(R, 3)`` vectors, ``(R,)`` scalars, ``(F, M)`` the same rows by
frame, ``(M, ...)`` values carried per column, ``(F,)`` the frames' time steps.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import (
    _clip_unit,
    _minimum,
    _smootherstep,
    clearance_parts,
    clearance_rows,
    heel_pivot_rows,
    rotated_points_rows,
    slow_share,
    sum_rows,
)
from freewalk.walking.smooth_kernel import lookahead_rows, lowpass_timed_rows
from freewalk.walking.stance_parts_kernel import lowpass_steps
from freewalk.walking.swing_lift_kernel import floor_rows, raise_arg_rows
from freewalk.walking.targets_kernel import (
    ahead_rates_rows,
    leaving_rows,
    swing_clear_rows,
    toes_lift_rows,
    toes_tilt_rows,
)
from freewalk.walking.turn_kernel import softplus_of


@_jit
def _exp(x: float) -> float:
    """``math.exp(x)`` (NumPy's bits), 1.0 at once for a zero of either sign: the lowest of
    a foot's points in :func:`_cleared` (its shortfall less the largest, exactly 0), each of
    a one-point heel's."""
    if x == 0.0:
        return 1.0
    return math.exp(x)


@_jit
def _log(x: float) -> float:
    """``math.log(x)`` (NumPy's bits), +0.0 at once for 1.0: the sum of one point's
    exponential (the landed heel's in :func:`_landing_hold`)."""
    if x == 1.0:
        return 0.0
    return math.log(x)


@_jit
def _cleared(points: FloatArray, ground: FloatArray, clear: FloatArray, width: float,
             out: FloatArray) -> None:
    """:func:`freewalk.walking.plan._clearance` of rows: each foot's lift ``out`` (R,) so that
    the lowest of its points ``points`` (R, P, 3) over ``ground`` (R, P) is ``clear`` (R,)
    above the floor (``clearance_parts``, the exponentials as ``np.exp``, ``sum_rows``, the
    logarithm as ``np.log``, ``clearance_rows``; ``width`` CLEAR_SOFTNESS)."""
    rows, n = points.shape[0], points.shape[1]
    scaled = np.empty((rows, n))
    top = np.empty(rows)
    clearance_parts(points, ground, clear, width, scaled, top)
    for r in range(rows):
        for i in range(n):
            scaled[r, i] = _exp(scaled[r, i])
    sum_rows(scaled, out)
    for r in range(rows):
        out[r] = _log(out[r])
    clearance_rows(top, out, width, out)


@_jit
def _cleared_where(where: BoolArray, points: FloatArray, ground: FloatArray,
                   clear: FloatArray, width: float, out: FloatArray) -> None:
    """:func:`_cleared` of the rows ``where`` (R,) is set, 0 elsewhere (``np.where``'s
    choice): those rows gathered (each row's values and operations as they are, so the same
    bits), the others' exponentials and logarithm not taken."""
    rows, n = points.shape[0], points.shape[1]
    k = 0
    for r in range(rows):
        if where[r]:
            k += 1
    sub_points, sub_ground = np.empty((k, n, 3)), np.empty((k, n))
    sub_clear, sub_out = np.empty(k), np.empty(k)
    j = 0
    for r in range(rows):
        if where[r]:
            for i in range(n):
                sub_ground[j, i] = ground[r, i]
                for c in range(3):
                    sub_points[j, i, c] = points[r, i, c]
            sub_clear[j] = clear[r]
            j += 1
    _cleared(sub_points, sub_ground, sub_clear, width, sub_out)
    j = 0
    for r in range(rows):
        if where[r]:
            out[r] = sub_out[j]
            j += 1
        else:
            out[r] = 0.0


@_jit
def _landing_hold(sites: FloatArray, ground: FloatArray, since: FloatArray,
                  held: BoolArray, lowest: BoolArray, phases: bool, consts: FloatArray,
                  out: FloatArray) -> None:
    """:func:`freewalk.walking.plan._landing_need` on a level floor where it is read
    (``held`` (R,): in contact, not swinging), else 0: the heel's (``sites`` (R, 4, 3), over
    ``ground`` (R, 4); where ``lowest`` (R,), its four points', their smooth maximum:
    ``plan.LAND_AHEAD_LOWEST``) :func:`_cleared` to the landing's descent (SWING_LIFT of one
    less the landing's ease, ``plan.Chunk.landed``: a smootherstep of the contact's age
    ``since`` (R,) over LAND_EASE; 0 with ``phases``), LAND_AHEAD of it faded out over
    LAND_AHEAD_SPAN of ``since``: ``out`` (R,). ``consts``: SWING_LIFT, LAND_AHEAD,
    LAND_AHEAD_SPAN, CLEAR_SOFTNESS, LAND_EASE."""
    lift, ahead, span, width, ease = consts[0], consts[1], consts[2], consts[3], consts[4]
    rows = out.shape[0]
    down = np.empty(rows)
    for r in range(rows):
        landed = _smootherstep(_clip_unit(since[r] / ease))
        down[r] = 0.0 if phases else lift * (1.0 - landed)
    by_heel = np.empty(rows, dtype=np.bool_)
    by_all = np.empty(rows, dtype=np.bool_)
    some = False
    for r in range(rows):
        by_heel[r] = held[r] and not lowest[r]
        by_all[r] = held[r] and lowest[r]
        some = some or by_all[r]
    _cleared_where(by_heel, sites[:, 0:1, :], ground[:, 0:1], down, width, out)
    if some:
        low = np.empty(rows)
        _cleared_where(by_all, sites, ground, down, width, low)
        for r in range(rows):
            if by_all[r]:
                out[r] = low[r]
    for r in range(rows):
        fade = 1.0 - _smootherstep(_clip_unit(since[r] / span))
        out[r] = ahead * fade * out[r] if held[r] else 0.0


@_jit
def _moved(sites: FloatArray, ankle: FloatArray, ball: FloatArray, off: FloatArray,
           foot: FloatArray) -> None:
    """The coach foot's four points ``sites`` (R, 4, 3) and its ``ankle`` (R, 3) turned
    rigidly by the offset ``off`` (R, 7): its rotation vector (columns 3-5) about the
    ``ball`` (R, 3), which moves by columns 0-2: ``foot`` (R, 5, 3), the ankle fifth."""
    rows = sites.shape[0]
    start = np.empty((rows, 5, 3))
    base = np.empty((rows, 3))
    for r in range(rows):
        for i in range(4):
            for c in range(3):
                start[r, i, c] = sites[r, i, c]
        for c in range(3):
            start[r, 4, c] = ankle[r, c]
            base[r, c] = ball[r, c] + off[r, c]
    rotated_points_rows(off[:, 3:6], base, start, ball, foot)


@_jit
def _toes_lifted(need: FloatArray, swinging: BoolArray, part: FloatArray, level: FloatArray,
                 steps: FloatArray, stance: FloatArray, carried: FloatArray, rest: bool,
                 w: float, below: float, mode: int, consts: FloatArray, gate: FloatArray,
                 out: FloatArray, carry: FloatArray) -> None:
    """:func:`freewalk.walking.plan._toes_up` on a level floor: the negated ``need`` (R,)
    through the filter (``w`` 1 / TOES_UP_TIME, ``below`` TOES_UP_SOFTNESS, from ``carried``
    (M, 2) into ``carry``; resting where the foot does not swing with ``rest``), then
    ``toes_lift_rows`` (``mode``, ``consts`` its own) into ``out`` (R,). Where a walk is
    slow (session 25: ``gate`` TOES_UP_TIME, TOES_UP_TIME_SLOW - TOES_UP_TIME, Ds% at fc = 0
    and its loss per Hz, TOES_UP_SLOW_FC[0] and its band; :func:`slow_share` of the Ds%
    ``stance`` (F, M // feet)), the filter's time constant per frame and foot is TOES_UP_TIME
    plus that difference times the share (``lowpass_timed_rows``; where no foot's share is
    above 0, or the difference is 0, the one constant: the same bits)."""
    rows = need.shape[0]
    neg = np.empty(rows)
    again = np.empty(rows if rest else 0, dtype=np.bool_)
    for r in range(rows):
        neg[r] = -need[r]
        if rest:
            again[r] = not swinging[r]
    held = np.empty(rows)
    tau = _toes_up_times(stance, carried.shape[0], gate)
    if tau.shape[0] == 0:
        lowpass_steps(neg, steps, w, below, True, again, carried, held, carry)
    else:
        frames, cols = steps.shape[0], carried.shape[0]
        carry[:, :] = carried
        restart = again.reshape(frames, cols) if rest else np.zeros((0, 0), dtype=np.bool_)
        lowpass_timed_rows(neg.reshape(frames, cols), steps, tau, below, True, restart,
                           carry, held.reshape(frames, cols))
    toes_lift_rows(need, held, part, level, swinging, mode, consts, out)


@_jit
def _toes_up_times(stance: FloatArray, cols: int, gate: FloatArray) -> FloatArray:
    """The toes' lift filter's time constant (F, ``cols``) by the walk's cycle frequency
    (:func:`_toes_lifted`'s ``gate``), or (0, 0) where it is TOES_UP_TIME throughout."""
    tau0, more = gate[0], gate[1]
    frames = stance.shape[0]
    if more == 0.0:
        return np.empty((0, 0))
    feet = cols // stance.shape[1] if stance.shape[1] else 1
    tau = np.empty((frames, cols))
    slow = False
    for k in range(frames):
        for j in range(cols):
            share = slow_share(stance[k, j // feet], gate[2], gate[3], gate[4], gate[5])
            slow = slow or share != 0.0
            tau[k, j] = tau0 + more * share
    return tau if slow else np.empty((0, 0))


@_jit
def targets_rows(sites: FloatArray, ankle: FloatArray, ball: FloatArray, off: FloatArray,
                 ground: FloatArray, progress: FloatArray, seen: BoolArray,
                 release_phase: FloatArray, support: BoolArray, contact: BoolArray,
                 coach_heading: FloatArray, part: FloatArray, phase: FloatArray,
                 stance: FloatArray, last_phase: FloatArray, since: FloatArray,
                 by_lowest: BoolArray,
                 steps: FloatArray, toes_carried: FloatArray, table_carried: FloatArray,
                 last_carried: FloatArray, leaving: bool, land: bool, phases: bool,
                 rest: bool, mode: int, consts: FloatArray, pts: FloatArray,
                 ankle_t: FloatArray, clear: FloatArray, swinging: BoolArray,
                 heading: FloatArray, raised: FloatArray, toes_carry: FloatArray,
                 table: FloatArray, last: FloatArray) -> None:
    """:func:`freewalk.walking.plan._targets` on a level floor (``ground`` (R, 4) the floor
    under the points, whichever points), its stages in its order: the coach foot moved
    (:func:`_moved`); ``clear``, ``swinging`` and ``heading`` (R,) (``swing_clear_rows``);
    the toes' need (:func:`_cleared_where` the foot swings, of points 2-3) and lift
    (:func:`_toes_lifted` into ``toes_carry`` (M, 2)); where ``leaving``, the leaving lift and
    toes' lift (``leaving_rows``) added; the toes turned up about the heel's pivot
    (``heel_pivot_rows``, ``toes_tilt_rows``, ``rotated_points_rows``) into ``pts`` (R, 4, 3)
    and ``ankle_t`` (R, 3); the whole foot's clearance where it swings, joined in contact
    (with ``land``) with the landed heel's hold (:func:`_landing_hold`), read ahead
    (``lookahead_rows`` into ``table`` (M, B) and
    ``last`` (M, 2)) and negated where the foot swings, else 0; the last lift ``raised``
    (R,) and the points over the floor (``raise_arg_rows``, ``np.logaddexp``,
    ``floor_rows``).

    ``by_lowest`` (R,): the feet whose landed hold is read at their lowest point, not the heel
    (``plan.LAND_AHEAD_LOWEST``). ``consts`` (51,), the passes' own in turn: 0-2
    ``swing_clear_rows``'s, 3-18 ``leaving_rows``'s, 19-21 ``toes_lift_rows``'s, 22-26
    :func:`_landing_hold`'s, 27-29 ``floor_rows``'s; then 1 / TOES_UP_TIME, TOES_UP_SOFTNESS,
    LIFT_AHEAD_TIME, AHEAD_SOFTNESS, the preference's width, LIFT_AHEAD, TOES_UP_MAX,
    CLEAR_SOFTNESS; 38-44 ``ahead_rates_rows``'s gate (the read-ahead's time constant by
    cycle frequency); 45-50 :func:`_toes_lifted`'s gate (the toes' lift filter's)."""
    clear_consts, leave_consts, toes_consts = consts[0:3], consts[3:19], consts[19:22]
    floor_consts, filter_consts = consts[27:30], consts[30:38]
    frames, cols = progress.shape[0], progress.shape[1]
    rows = frames * cols
    width = filter_consts[7]
    foot = np.empty((rows, 5, 3))
    _moved(sites, ankle, ball, off, foot)
    swing_clear_rows(progress, seen, release_phase, support, contact, coach_heading,
                     off.reshape((frames, cols, 7)), clear_consts,
                     clear.reshape((frames, cols)), swinging.reshape((frames, cols)),
                     heading.reshape((frames, cols)))
    free, on = swinging.reshape(rows), contact.reshape(rows)
    need = np.empty(rows)
    _cleared_where(free, foot[:, 2:4, :], ground[:, 2:4], clear.reshape(rows), width, need)
    level = np.empty(rows)
    lowest = np.empty(rows)
    for r in range(rows):
        level[r] = foot[r, 0, 2] - foot[r, 3, 2]
        h = foot[r, 0, 2] - ground[r, 0]
        for i in range(1, 4):
            h = _minimum(h, foot[r, i, 2] - ground[r, i])
        lowest[r] = h
    toes_up = np.empty(rows)
    _toes_lifted(need, free, part, level, steps, stance, toes_carried, rest, filter_consts[0],
                 filter_consts[1], mode, toes_consts, consts[45:51], toes_up, toes_carry)
    up = np.empty(rows)
    if leaving:
        tilt = np.empty(rows)
        leaving_rows(phase, stance, last_phase, steps, contact, since,
                     lowest.reshape((frames, cols)), leave_consts, up.reshape((frames, cols)),
                     tilt.reshape((frames, cols)))
        for r in range(rows):
            toes_up[r] = toes_up[r] + tilt[r]
    heel = np.empty((rows, 3))
    heel_pivot_rows(foot, heel)
    turn = np.empty((rows, 3))
    toes_tilt_rows(foot, heel, toes_up, heading.reshape(rows), filter_consts[6], turn)
    turned = np.empty((rows, 5, 3))
    rotated_points_rows(turn, heel, foot, heel, turned)
    for r in range(rows):
        for i in range(4):
            for c in range(3):
                pts[r, i, c] = turned[r, i, c]
        for c in range(3):
            ankle_t[r, c] = turned[r, 4, c]
    raise_by = np.empty(rows)
    _cleared_where(free, pts, ground, clear.reshape(rows), width, raise_by)
    coming = raise_by
    if land:
        coming = np.empty(rows)
        held = np.empty(rows, dtype=np.bool_)
        for r in range(rows):
            held[r] = on[r] and not free[r]
        _landing_hold(sites, ground, since.reshape(rows), held, by_lowest, phases,
                      consts[22:27], coming)
        for r in range(rows):
            if free[r]:
                coming[r] = raise_by[r]
    nothing = np.empty((frames, cols))
    nothing.fill(-1.0)
    ahead = np.empty((frames, cols))
    last[:, :] = last_carried
    rates = np.empty((frames, cols))
    ahead_rates_rows(stance, filter_consts[2], consts[38:45], rates)
    lookahead_rows(coming.reshape((frames, cols)), nothing, phase, steps, rates,
                   filter_consts[3], filter_consts[4], filter_consts[5], table_carried,
                   table, last, ahead)
    lift = ahead.reshape(rows)
    for r in range(rows):
        raise_by[r] = -lift[r] if free[r] else 0.0
    arg = np.empty((rows, 4))
    raise_arg_rows(pts, ground, raise_by, up if leaving else raise_by, leaving, on,
                   floor_consts, raised, ankle_t, arg)
    for r in range(rows):
        for i in range(4):
            arg[r, i] = softplus_of(arg[r, i])
    floor_rows(ground, on, arg, floor_consts, pts)


@_jit
def targets_of(sites: FloatArray, ankle: FloatArray, ball: FloatArray, off: FloatArray,
               ground: FloatArray, progress: FloatArray, seen: BoolArray,
               release_phase: FloatArray, support: BoolArray, contact: BoolArray,
               coach_heading: FloatArray, part: FloatArray, phase: FloatArray,
               stance: FloatArray, last_phase: FloatArray, since: FloatArray,
               by_lowest: BoolArray,
               steps: FloatArray, toes_carried: FloatArray, table_carried: FloatArray,
               last_carried: FloatArray, leaving: bool, land: bool, phases: bool,
               rest: bool, mode: int, consts: FloatArray, pts: FloatArray,
               ankle_t: FloatArray, clear: FloatArray, swinging: BoolArray,
               heading: FloatArray, raised: FloatArray, toes_carry: FloatArray,
               table: FloatArray, last: FloatArray) -> None:
    """:func:`targets_rows` of C-contiguous arrays in the chunk's shape as they are, made rows
    here (numba's reshapes of contiguous arrays are views, without NumPy's call each): (F,
    ..., 2, 4, 3) ``sites`` and ``pts``, (F, ..., 2, 3) vectors, (F, ..., 2, 7) ``off``, (F,
    ..., 2, 4) ``ground``, (F, ..., 2) scalars and flags, (F, ...) ``stance``, (..., 2, k)
    carried columns, (F,) ``steps``."""
    frames = progress.shape[0]
    v, fm = (-1, 3), (frames, -1)
    bins = table.shape[-1]
    targets_rows(sites.reshape((-1, 4, 3)), ankle.reshape(v), ball.reshape(v),
                 off.reshape((-1, 7)), ground.reshape((-1, 4)), progress.reshape(fm),
                 seen.reshape(fm), release_phase.reshape(-1), support.reshape(fm),
                 contact.reshape(fm), coach_heading.reshape(fm), part.reshape(-1),
                 phase.reshape(fm), stance.reshape(fm), last_phase.reshape(-1),
                 since.reshape(fm), by_lowest.reshape(-1), steps, toes_carried.reshape((-1, 2)),
                 table_carried.reshape((-1, bins)), last_carried.reshape((-1, 2)), leaving,
                 land, phases, rest, mode, consts, pts.reshape((-1, 4, 3)),
                 ankle_t.reshape(v), clear.reshape(fm), swinging.reshape(fm),
                 heading.reshape(fm), raised.reshape(-1), toes_carry.reshape((-1, 2)),
                 table.reshape((-1, bins)), last.reshape((-1, 2)))
