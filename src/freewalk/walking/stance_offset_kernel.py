"""Compiled (numba) passes of the stance offset (:func:`freewalk.walking.plan._stance_offset`):
the landing's eased roll (:func:`freewalk.walking.stance_parts_kernel.landing_stage`), each pass the
NumPy expressions' operations in their order, so the same bits (session 17: a dozen to forty ufunc
calls of two feet a step, each about a microsecond).

Array layouts (float64 unless said, C-contiguous): a row is one foot of one frame of one
walker, the frames first: row ``f * M + m`` is column ``m`` (a foot of a walker) of frame
``f``, M columns; ``(R, 3)`` points and vectors, ``(R,)`` scalars per foot, ``(M,)`` a value
per column carried from the chunk before.
"""

from __future__ import annotations

import math

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import (
    _clip_unit,
    _rotvec_matrix,
    _smootherstep,
    _turn,
    slow_share,
)


@_jit
def landing_turn_rows(heel: FloatArray, rot_s: FloatArray, unstretched: FloatArray,
                      lateral: FloatArray, contact: BoolArray, swung: BoolArray,
                      since: FloatArray, contact0: BoolArray, carried: FloatArray,
                      consts: FloatArray, scale: FloatArray, eased_last: FloatArray) -> bool:
    """The landing turn's weight (:func:`freewalk.walking.stance_parts_kernel.landing_stage`): per
    row, the
    stretch's roll ``((rot_s - unstretched) . lateral) * (1 - smootherstep(clip(heel /
    LANDING_TURN_HEEL, 0, 1)))`` of a foot in ``contact`` after a swing (``swung``; else 0),
    taken at its column's last strike (a contact whose frame before was not one; before the
    chunk's first frame, ``contact0``) in the chunk, else ``carried``: the eased roll; times
    ``1 - smootherstep(clip(since / LANDING_TURN, 0, 1))`` of a foot in contact after a swing
    (else 0) into ``scale`` (R,). ``eased_last`` (M,): the eased roll of the last frame.
    True where any ``scale`` is not 0 (a NaN too, as NumPy's ``!=``). ``consts``:
    LANDING_TURN, LANDING_TURN_HEEL. The sum over the three axes as NumPy's reduction adds
    them: left to right from 0.0 (three -0.0 add to 0.0)."""
    turn, heel_span = consts[0], consts[1]
    cols = contact0.shape[0]
    frames = contact.shape[0] // cols
    moved = False
    for m in range(cols):
        eased = carried[m]
        before = contact0[m]
        for f in range(frames):
            r = f * cols + m
            on = contact[r]
            landed = on and swung[r]
            if on and not before:
                if landed:
                    share = 1.0 - _smootherstep(_clip_unit(heel[r] / heel_span))
                    eased = (0.0 + (rot_s[r, 0] - unstretched[r, 0]) * lateral[r, 0]
                             + (rot_s[r, 1] - unstretched[r, 1]) * lateral[r, 1]
                             + (rot_s[r, 2] - unstretched[r, 2]) * lateral[r, 2]) * share
                else:
                    eased = 0.0
            before = on
            if landed:
                s = (1.0 - _smootherstep(_clip_unit(since[r] / turn))) * eased
            else:
                s = 0.0 * eased
            scale[r] = s
            if s != 0.0:
                moved = True
        eased_last[m] = eased
    return moved


@_jit
def landing_turn_move(rot_s: FloatArray, d_s: FloatArray, ball: FloatArray, at: FloatArray,
                      lateral: FloatArray, scale: FloatArray, d_out: FloatArray,
                      rot_out: FloatArray) -> None:
    """The landed foot turned back by ``scale`` (R,) about its lateral axis (R, 3) and about
    its pivot ``at`` held where the whole move (``d_s``, ``rot_s``) puts it: ``rot_out =
    rot_s - scale lateral``, ``d_out = pivot - (ball + R(rot_out) (at - ball))``, the pivot
    ``(ball + d_s) + R(rot_s) (at - ball)`` (:func:`freewalk.walking.plan._rotated`'s
    operations)."""
    for r in range(rot_s.shape[0]):
        c0, c1, c2 = ball[r, 0], ball[r, 1], ball[r, 2]
        p0, p1, p2 = at[r, 0] - c0, at[r, 1] - c1, at[r, 2] - c2
        m = _rotvec_matrix(rot_s[r, 0], rot_s[r, 1], rot_s[r, 2])
        t0, t1, t2 = _turn(m, p0, p1, p2)
        q0 = (c0 + d_s[r, 0]) + t0
        q1 = (c1 + d_s[r, 1]) + t1
        q2 = (c2 + d_s[r, 2]) + t2
        s = scale[r]
        e0 = rot_s[r, 0] - s * lateral[r, 0]
        e1 = rot_s[r, 1] - s * lateral[r, 1]
        e2 = rot_s[r, 2] - s * lateral[r, 2]
        rot_out[r, 0], rot_out[r, 1], rot_out[r, 2] = e0, e1, e2
        m = _rotvec_matrix(e0, e1, e2)
        t0, t1, t2 = _turn(m, p0, p1, p2)
        d_out[r, 0] = q0 - (c0 + t0)
        d_out[r, 1] = q1 - (c1 + t1)
        d_out[r, 2] = q2 - (c2 + t2)


@_jit
def slap_drive_rows(pitch: FloatArray, carried: FloatArray, steps: FloatArray,
                    since: FloatArray, contact: BoolArray, swung: BoolArray,
                    consts: FloatArray, x: FloatArray, carry: FloatArray) -> None:
    """The slap's lag's input (:func:`freewalk.walking.stance_parts_kernel.slap_stage`): per row,
    the coach's
    pitch's second difference over the frames, ``d2 = (p - 2 p_1) + p_2`` (the two frames
    before; before the chunk's first frames, the carried pitches ``carried[:, 2]`` (the last
    frame's) and ``carried[:, 3]``), and ``x = (-d2 gain) / dt^2`` where the foot is in
    ``contact`` after a swing (``swung``), ``0 < since < SLAP_SPAN``, d2 is finite and the
    frame's step ``dt > 0`` (``steps``, (F,)); else 0. Writes each column's last two
    pitches into ``carry[:, 2]`` (the last frame's) and ``carry[:, 3]`` (the one before).
    ``consts``: SLAP_SPAN, gain (SLAP_SHARE SLAP_TIME^2)."""
    span, gain = consts[0], consts[1]
    cols = carried.shape[0]
    frames = pitch.shape[0] // cols
    for m in range(cols):
        p2, p1 = carried[m, 3], carried[m, 2]
        for f in range(frames):
            r = f * cols + m
            p = pitch[r]
            d2 = p - 2.0 * p1 + p2
            dt = steps[f]
            s = since[r]
            if contact[r] and s > 0.0 and s < span and swung[r] and math.isfinite(d2) \
                    and dt > 0.0:
                x[r] = -d2 * gain / (dt * dt)
            else:
                x[r] = 0.0
            p2, p1 = p1, p
        carry[m, 2] = p1
        carry[m, 3] = p2


@_jit
def slap_out_rows(e: FloatArray, contact: BoolArray, filtered: FloatArray, lag: FloatArray,
                  carry: FloatArray) -> None:
    """The slap's lag (R,): the filter's ``e`` where the foot is in ``contact``, else 0; the
    filter's carry ``filtered`` (M, 2) into ``carry[:, :2]``."""
    for r in range(e.shape[0]):
        lag[r] = e[r] if contact[r] else 0.0
    for m in range(filtered.shape[0]):
        carry[m, 0] = filtered[m, 0]
        carry[m, 1] = filtered[m, 1]


@_jit
def stretch_need_rows(rot: FloatArray, rot_s: FloatArray, lateral: FloatArray,
                      contact: BoolArray, out: FloatArray) -> None:
    """The stretched leg's roll (R,) (:func:`freewalk.walking.stance_parts_kernel.held_stage`):
    ``(rot -
    rot_s) . lateral`` where the foot is in ``contact``, else 0 (the sum as NumPy's
    reduction adds it: left to right from 0.0)."""
    for r in range(out.shape[0]):
        if contact[r]:
            out[r] = (0.0 + (rot[r, 0] - rot_s[r, 0]) * lateral[r, 0]
                      + (rot[r, 1] - rot_s[r, 1]) * lateral[r, 1]
                      + (rot[r, 2] - rot_s[r, 2]) * lateral[r, 2])
        else:
            out[r] = 0.0


@_jit
def roll_points_rows(anchors: FloatArray, lateral: FloatArray, span: float,
                     left: FloatArray, right: FloatArray) -> None:
    """The two floor points (R, 2) across each foot its roll is read at
    (:func:`freewalk.walking.plan._roll`): the centre of the heel's and the extremity's
    anchors (``anchors`` (R, 4, 3)), ``0.5 (a_0 + a_3)``, plus and minus ``span`` times the
    horizontal lateral axis."""
    for r in range(left.shape[0]):
        for i in range(2):
            centre = 0.5 * (anchors[r, 0, i] + anchors[r, 3, i])
            step = span * lateral[r, i]
            left[r, i] = centre + step
            right[r, i] = centre - step


@_jit
def roll_rows(left: FloatArray, right: FloatArray, roll_from: FloatArray, coach: FloatArray,
              consts: FloatArray, out: FloatArray) -> None:
    """The foot's roll (R,) (:func:`freewalk.walking.plan._roll`) from the floor's heights
    ``left`` and ``right`` at the points :func:`roll_points_rows` gives: the slope across,
    ``0.5 (left - right) / span``, as a sine, plus ``roll_from``, then ROLL_KEEP of the way to
    the coach's roll (``coach`` (R, 3): the foot's y axis, its third coordinate). ``consts``:
    ROLL_SPAN, ROLL_KEEP."""
    span, keep = consts[0], consts[1]
    for r in range(out.shape[0]):
        across = 0.5 * (left[r] - right[r]) / span
        roll_s = across / math.sqrt(1.0 + across * across) + roll_from[r]
        out[r] = roll_s + keep * (coach[r, 2] - roll_s)


@_jit
def stance_move_rows(d_s: FloatArray, rot_s: FloatArray, roll: FloatArray, coach: FloatArray,
                     out: FloatArray) -> None:
    """The move (R, 7) of each coach foot onto its place (:func:`freewalk.walking.plan.
    _stance_offset`): its ball's translation ``d_s``, its rotation vector ``rot_s`` and its
    ``roll`` less the coach's (``coach`` (R, 3), the foot's y axis: its third coordinate)."""
    for r in range(out.shape[0]):
        for i in range(3):
            out[r, i] = d_s[r, i]
            out[r, 3 + i] = rot_s[r, i]
        out[r, 6] = roll[r] - coach[r, 2]


@_jit
def stretch_softness_rows(stance: FloatArray, since: FloatArray, consts: FloatArray,
                          out: FloatArray) -> None:
    """The width (R,) of the stretch roll's onset (:func:`freewalk.walking.plan.
    _stretch_softness`): the cycle frequency ``fc = (at_rest - stance) / per_fc`` read from
    the support's share ``stance``, ``slow = 1 - smootherstep(clip((fc - lo) / (hi - lo), 0,
    1))``, ``narrow = slow * smootherstep(clip(since / ramp, 0, 1))``, ``soft - (soft -
    slow_soft) narrow``. ``consts``: at_rest, per_fc, lo, hi - lo, ramp, soft, soft -
    slow_soft."""
    at_rest, per_fc, lo, band, ramp = consts[0], consts[1], consts[2], consts[3], consts[4]
    soft, drop = consts[5], consts[6]
    for r in range(out.shape[0]):
        slow = slow_share(stance[r], at_rest, per_fc, lo, band)
        narrow = slow * _smootherstep(_clip_unit(since[r] / ramp))
        out[r] = soft - drop * narrow
