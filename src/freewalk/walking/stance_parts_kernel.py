"""The stance offset's stages after the turn (:func:`freewalk.walking.plan._stance_offset`) in
one compiled call (session 18): the slap's lag (:func:`slap_stage`), the
stretched leg's roll and its hold (:func:`held_stage`), the landing
turn (:func:`landing_stage`) and the roll's floor points, with the
filters' recursion (:func:`freewalk.walking.smooth_kernel.lowpass_rows`) and the slap's
``arcsin`` inside (numba's ``math.asin`` and ``math.exp`` give NumPy's bits on this CPU,
session 18), so that the stages' NumPy glue between the passes (row conversions,
temporaries, a dozen dispatches of many arguments) is gone.

Each stage here only *orders* the passes; every formula stays in its own pass, where it was
written: :mod:`freewalk.walking.stance_offset_kernel` (the slap's drive and output, the
stretch's need and softness, the landing turn, the roll), :mod:`freewalk.walking.hold_kernel`
(the hold's lift), :func:`freewalk.walking.plan_kernel.stretch_rows` (the stretch). A change
of one of those formulas is made there and reaches this call as it is. One formula lives
here, the newest: the held point moved so that the slap's lag turns the foot about its
coach's heel (:func:`slap_held_rows`, :func:`slap_held_rows`,
session 18).

Array layouts as :mod:`freewalk.walking.stance_offset_kernel`'s: row ``f * M + m`` is column
``m`` (a foot of a walker) of frame ``f``; ``(R, 3)`` points and vectors, ``(R,)`` scalars,
``(M, ...)`` values carried per column, ``(F,)`` the frames' time steps.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.hold_kernel import stretch_hold_rows
from freewalk.walking.plan_kernel import _rotvec_matrix, _turn, stretch_rows
from freewalk.walking.smooth_kernel import lowpass_rows
from freewalk.walking.stance_offset_kernel import (
    landing_turn_move,
    landing_turn_rows,
    roll_points_rows,
    roll_rows,
    slap_drive_rows,
    slap_out_rows,
    stance_move_rows,
    stretch_need_rows,
    stretch_softness_rows,
)


@_jit
def lowpass_steps(x: FloatArray, steps: FloatArray, w: float, below: float, soft: bool,
              restart: BoolArray, carried: FloatArray, out: FloatArray, carry: FloatArray
              ) -> None:
    """:func:`freewalk.walking.smooth.lowpass` of the rows ``x`` (R,) (F frames of M columns,
    ``steps`` (F,) given) into ``out`` (R,), from a copy of ``carried`` (M, 2) into ``carry``
    (M, 2): each frame's decay ``exp(-w dt)`` as NumPy's ``np.exp(-w * dt)`` takes it, then
    the recursion. ``restart`` (R,), or (0,) for none."""
    cols = carried.shape[0]
    frames = steps.shape[0]
    decay = np.empty(frames)
    for k in range(frames):
        decay[k] = math.exp(-w * steps[k])
    carry[:, :] = carried
    again = restart.reshape(frames, cols) if restart.shape[0] > 0 \
        else np.zeros((0, 0), dtype=np.bool_)
    lowpass_rows(x.reshape(frames, cols), steps, decay, w, below, soft, again, carry,
                 out.reshape(frames, cols))


@_jit
def slap_stage(foot_x: FloatArray, carried: FloatArray, steps: FloatArray, since: FloatArray,
               contact: BoolArray, swung: BoolArray, consts: FloatArray, w: float,
               lag: FloatArray, carry: FloatArray) -> None:
    """The slap's lag (R,) and its carry (M, 4) (:func:`slap_stage`): the
    coach's pitch ``arcsin(clip(foot_x[:, 2], -1, 1))``, the filter's input
    (``slap_drive_rows``), the filter (``w`` = 1 / SLAP_TIME, from ``carried[:, :2]``), the
    lag on the floor (``slap_out_rows``). ``consts``: :func:`slap_drive_rows`'s."""
    rows = foot_x.shape[0]
    pitch = np.empty(rows)
    for r in range(rows):
        s = foot_x[r, 2]
        if s > 1.0:  # (np.clip's: a NaN and -0.0 kept)
            s = 1.0
        elif s < -1.0:
            s = -1.0
        pitch[r] = math.asin(s)
    x = np.empty(rows)
    slap_drive_rows(pitch, carried, steps, since, contact, swung, consts, x, carry)
    e = np.empty(rows)
    filtered = np.empty((carried.shape[0], 2))
    lowpass_steps(x, steps, w, 0.0, False, np.zeros(0, dtype=np.bool_),
              np.ascontiguousarray(carried[:, :2]), e, filtered)
    slap_out_rows(e, contact, filtered, lag, carry)


@_jit
def slap_held_rows(rot_s: FloatArray, lagged: FloatArray, lag: FloatArray, held: FloatArray,
                   heel: FloatArray, at: FloatArray, share: float, out: FloatArray) -> None:
    """The held point (R, 3) of each foot for the stretch (the slap turned about the heel,
    SLAP_PIVOT_HEEL): where the slap's lag is not 0 (a NaN lag included), ``held`` moved by
    ``share`` (SLAP_PIVOT_HEEL) of the way from where the foot turned by ``lagged`` (with the
    lag) puts its coach's ``heel`` to where ``rot_s`` alone puts it, each turned about the
    pivot ``at``, which goes to ``held`` (:func:`freewalk.walking.plan_kernel.rotated_rows`'s
    ``held + R(rot) (heel - at)``): out = held + share ((held + R(rot_s) (heel - at)) -
    (held + R(lagged) (heel - at))); elsewhere ``held``."""
    for r in range(held.shape[0]):
        if lag[r] == 0.0:
            for i in range(3):
                out[r, i] = held[r, i]
            continue
        p0, p1, p2 = heel[r, 0] - at[r, 0], heel[r, 1] - at[r, 1], heel[r, 2] - at[r, 2]
        m = _rotvec_matrix(rot_s[r, 0], rot_s[r, 1], rot_s[r, 2])
        a0, a1, a2 = _turn(m, p0, p1, p2)
        m = _rotvec_matrix(lagged[r, 0], lagged[r, 1], lagged[r, 2])
        b0, b1, b2 = _turn(m, p0, p1, p2)
        h0, h1, h2 = held[r, 0], held[r, 1], held[r, 2]
        out[r, 0] = h0 + share * ((h0 + a0) - (h0 + b0))
        out[r, 1] = h1 + share * ((h1 + a1) - (h1 + b1))
        out[r, 2] = h2 + share * ((h2 + a2) - (h2 + b2))


@_jit
def held_stage(rot_s: FloatArray, held: FloatArray, at: FloatArray, ankle: FloatArray,
               ball: FloatArray, tip: FloatArray, hip_up: FloatArray, hip: FloatArray,
               lateral: FloatArray, full: FloatArray, weights: FloatArray, stance: FloatArray,
               since: FloatArray, contact: BoolArray, steps: FloatArray,
               carried: FloatArray, hold: bool, w: float, below: float,
               soft_consts: FloatArray, stretch_consts: FloatArray, hold_consts: FloatArray,
               d_s: FloatArray, rot: FloatArray, carry: FloatArray) -> None:
    """The stretched leg's roll and its hold (:func:`held_stage`):
    the onset's width (``stretch_softness_rows``), the stretch (``stretch_rows``: the ball's
    move ``d_s`` and rotation ``rot``); with ``hold``, the roll it adds on the floor
    (``stretch_need_rows``), its negation through the filter (``w`` = 1 / STRETCH_HOLD_TIME,
    a smooth minimum ``below`` wide, at rest off the floor; from ``carried`` (M, 2) into
    ``carry``), the hold's pitch (``stretch_hold_rows``) and, where it lifts any foot, the
    stretch again at least at it."""
    rows = rot_s.shape[0]
    soft = np.empty(rows)
    stretch_softness_rows(stance, since, soft_consts, soft)
    stretch_rows(rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full, weights, soft,
                 np.zeros(0), stretch_consts, d_s, rot)
    if not hold:
        return
    need = np.empty(rows)
    stretch_need_rows(rot, rot_s, lateral, contact, need)
    kept = np.empty(rows)
    lowpass_steps(-need, steps, w, below, True, ~contact, carried, kept, carry)
    pitch = np.empty(rows)
    if stretch_hold_rows(need, kept, since, hold_consts, pitch):
        if stretch_consts[3] >= 0.0:
            lifted_stretch(rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full,
                           weights, soft, pitch, stretch_consts, d_s, rot)
        else:
            stretch_rows(rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full,
                         weights, soft, pitch, stretch_consts, d_s, rot)


@_jit
def lifted_stretch(rot_s: FloatArray, held: FloatArray, at: FloatArray, ankle: FloatArray,
                   ball: FloatArray, tip: FloatArray, hip_up: FloatArray, hip: FloatArray,
                   lateral: FloatArray, full: FloatArray, weights: FloatArray,
                   soft: FloatArray, least: FloatArray, consts: FloatArray, d_s: FloatArray,
                   rot: FloatArray) -> None:
    """``stretch_rows`` at least at the hold's pitch ``least`` (R,), run again only on the
    rows the hold lifts (``least`` not -1, :func:`freewalk.walking.hold_kernel.
    stretch_hold_rows`), gathered, their ``d_s`` and ``rot`` written back; the other rows keep
    the first stretch's. The same bits as the whole call with STRETCH_MAX_PITCH >= 0: the
    stretch's own pitch is then NaN, a zero of either sign or positive (a clip to [0,
    STRETCH_MAX_PITCH] times the heel's share squared), so its maximum with -1 (``max``'s:
    the first unless the second is larger) is that pitch itself: an unlifted row's second
    stretch is its first. (Session 20: about a quarter of a crowd's feet are lifted; the
    second whole call was 2.7 ms of a crowd of 10,000's step.)"""
    at_rows = np.flatnonzero(least != -1.0)
    d_few, rot_few = np.empty((2, at_rows.shape[0], 3))
    stretch_rows(rot_s[at_rows], held[at_rows], at[at_rows], ankle[at_rows], ball[at_rows],
                 tip[at_rows], hip_up[at_rows], hip[at_rows], lateral[at_rows], full[at_rows],
                 weights[at_rows], soft[at_rows], least[at_rows], consts, d_few, rot_few)
    for i in range(at_rows.shape[0]):
        r = at_rows[i]
        for j in range(3):
            d_s[r, j] = d_few[i, j]
            rot[r, j] = rot_few[i, j]


@_jit
def landing_stage(heel: FloatArray, rot_s: FloatArray, unstretched: FloatArray,
                  lateral: FloatArray, contact: BoolArray, swung: BoolArray,
                  since: FloatArray, contact0: BoolArray, carried: FloatArray,
                  consts: FloatArray, d_s: FloatArray, ball: FloatArray, at: FloatArray,
                  d_out: FloatArray, rot_out: FloatArray, eased: FloatArray) -> bool:
    """The landing turn (:func:`landing_stage`): its weight
    (``landing_turn_rows``, the eased roll of the last frame into ``eased`` (M,)) and, where
    any foot is still turned, the turn (``landing_turn_move``) into ``d_out`` and
    ``rot_out``; else those are ``d_s`` and ``rot_s``. True where a foot is turned."""
    scale = np.empty(rot_s.shape[0])
    moved = landing_turn_rows(heel, rot_s, unstretched, lateral, contact, swung, since,
                              contact0, carried, consts, scale, eased)
    if moved:
        landing_turn_move(rot_s, d_s, ball, at, lateral, scale, d_out, rot_out)
    else:
        d_out[:, :] = d_s
        rot_out[:, :] = rot_s
    return moved


@_jit
def stance_parts(rot_s: FloatArray, foot_x: FloatArray, lateral: FloatArray,
                 held: FloatArray, at: FloatArray, ankle: FloatArray, ball: FloatArray,
                 sites: FloatArray, hip_up: FloatArray, hip: FloatArray, anchors: FloatArray,
                 full: FloatArray, weights: FloatArray, stance: FloatArray, since: FloatArray,
                 contact: BoolArray, swung: BoolArray, contact0: BoolArray, steps: FloatArray,
                 slap_carried: FloatArray, hold_carried: FloatArray,
                 landing_carried: FloatArray, slap: bool, hold: bool, landing: bool,
                 w_slap: float, pivot_heel: float, w_hold: float, below: float,
                 slap_consts: FloatArray, soft_consts: FloatArray, stretch_consts: FloatArray,
                 hold_consts: FloatArray, landing_consts: FloatArray, span: float,
                 d_out: FloatArray, rot_out: FloatArray, slap_carry: FloatArray,
                 hold_carry: FloatArray, eased: FloatArray, left: FloatArray,
                 right: FloatArray) -> None:
    """The stance offset after the turn (``rot_s``, :func:`freewalk.walking.plan.
    _turn_and_flatten`), in its order: with ``slap`` the slap's lag (:func:`slap_stage`;
    else 0) turns the foot back about its lateral axis, ``rot_s - lag lateral``, and, with
    ``pivot_heel`` (SLAP_PIVOT_HEEL) above 0, moves the held point the stretch turns it about
    towards its coach's heel, ``sites[:, 0]`` (:func:`slap_held_rows`); the stretch and, with
    ``hold``, its hold (:func:`held_stage`; the tip ``sites[:, 3]``); with ``landing`` the
    landing turn (:func:`landing_stage`; else the stretch's move as it is) into ``d_out``
    and ``rot_out``; the roll's two floor points ``left``, ``right`` (R, 2)
    (``roll_points_rows``, ``span`` = ROLL_SPAN). ``w_slap`` = 1 / SLAP_TIME (on a height
    field 1 / SLAP_FIELD_TIME), ``w_hold`` = 1 / STRETCH_HOLD_TIME, ``below`` =
    STRETCH_HOLD_SOFTNESS. The carries out: ``slap_carry`` (M, 4), ``hold_carry`` (M, 2),
    ``eased`` (M,) (each written only where its stage runs)."""
    rows = rot_s.shape[0]
    lag = np.zeros(rows)
    if slap:
        slap_stage(foot_x, slap_carried, steps, since, contact, swung, slap_consts, w_slap,
                   lag, slap_carry)
    turned = np.empty((rows, 3))
    for r in range(rows):
        for i in range(3):
            turned[r, i] = rot_s[r, i] - lag[r] * lateral[r, i]
    about = held
    if slap and pivot_heel > 0.0:
        about = np.empty((rows, 3))
        slap_held_rows(rot_s, turned, lag, held, np.ascontiguousarray(sites[:, 0]), at,
                       pivot_heel, about)
    tip = np.ascontiguousarray(sites[:, 3])
    d_s, rot = np.empty((rows, 3)), np.empty((rows, 3))
    held_stage(turned, about, at, ankle, ball, tip, hip_up, hip, lateral, full, weights,
               stance, since, contact, steps, hold_carried, hold, w_hold, below,
               soft_consts, stretch_consts, hold_consts, d_s, rot, hold_carry)
    if landing:
        heel = np.ascontiguousarray(weights[:, 0])
        landing_stage(heel, rot, turned, lateral, contact, swung, since, contact0,
                      landing_carried, landing_consts, d_s, ball, at, d_out, rot_out, eased)
    else:
        d_out[:, :] = d_s
        rot_out[:, :] = rot
    roll_points_rows(anchors, lateral, span, left, right)


@_jit
def roll_move(left: FloatArray, right: FloatArray, roll_from: FloatArray, coach: FloatArray,
              consts: FloatArray, d_s: FloatArray, rot_s: FloatArray, move: FloatArray
              ) -> None:
    """The roll (``roll_rows``, from the floor's heights at the points :func:`stance_parts`
    gives) and the move's rows (R, 7) (``stance_move_rows``), in one call."""
    roll = np.empty(left.shape[0])
    roll_rows(left, right, roll_from, coach, consts, roll)
    stance_move_rows(d_s, rot_s, roll, coach, move)


@_jit
def stance_parts_of(rot_s: FloatArray, foot_x: FloatArray, lateral: FloatArray,
                    held: FloatArray, at: FloatArray, ankle: FloatArray, ball: FloatArray,
                    sites: FloatArray, hip_up: FloatArray, hip: FloatArray,
                    anchors: FloatArray, full: FloatArray, weights: FloatArray,
                    stance: FloatArray, since: FloatArray, contact: BoolArray,
                    swung: BoolArray, contact0: BoolArray, steps: FloatArray,
                    slap_carried: FloatArray, hold_carried: FloatArray,
                    landing_carried: FloatArray, slap: bool, hold: bool, landing: bool,
                    w_slap: float, pivot_heel: float, w_hold: float, below: float,
                    slap_consts: FloatArray, soft_consts: FloatArray,
                    stretch_consts: FloatArray, hold_consts: FloatArray,
                    landing_consts: FloatArray, span: float, d_out: FloatArray,
                    rot_out: FloatArray, slap_carry: FloatArray, hold_carry: FloatArray,
                    eased: FloatArray, pts: FloatArray) -> None:
    """:func:`stance_parts` of C-contiguous arrays in the chunk's shape (F, ..., 2, ...) as
    they are, made rows here (numba's reshapes of contiguous arrays are views, without
    NumPy's call each: a step of one walker made about thirty): (F, ..., 2, 3) vectors,
    (F, ..., 2, 4, 3) ``sites`` and ``anchors``, (F, ..., 2) scalars and flags, (..., 2, k)
    carried columns, ``pts`` (2, F, ..., 2, 2) the roll's floor points."""
    v = (-1, 3)
    rows = pts.reshape((2, -1, 2))
    stance_parts(rot_s.reshape(v), foot_x.reshape(v), lateral.reshape(v), held.reshape(v),
                 at.reshape(v), ankle.reshape(v), ball.reshape(v),
                 sites.reshape((-1, 4, 3)), hip_up.reshape(v), hip.reshape(v),
                 anchors.reshape((-1, 4, 3)),
                 full.reshape(-1), weights.reshape(v), stance.reshape(-1), since.reshape(-1),
                 contact.reshape(-1), swung.reshape(-1), contact0.reshape(-1), steps,
                 slap_carried.reshape((-1, 4)), hold_carried.reshape((-1, 2)),
                 landing_carried.reshape(-1), slap, hold, landing, w_slap, pivot_heel,
                 w_hold, below, slap_consts, soft_consts, stretch_consts, hold_consts,
                 landing_consts, span,
                 d_out.reshape(v), rot_out.reshape(v), slap_carry.reshape((-1, 4)),
                 hold_carry.reshape((-1, 2)), eased.reshape(-1), rows[0], rows[1])
