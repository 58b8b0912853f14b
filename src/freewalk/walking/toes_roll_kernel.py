"""Compiled (numba) kernel of the planned correction's roll over the held toes ahead of the
take-off (:func:`freewalk.walking.plan._toes_roll`, 4.3, 5.2; session 23).

The share each foot takes is the toes' lift's (:func:`freewalk.walking.targets_kernel.leaving_rows`:
a smootherstep over seconds of the time to the support state's end, from the leg's t% per
second from the frame before, times a smootherstep of the contact's age), gated by the cycle
frequency (:func:`freewalk.walking.plan_kernel.slow_share`). The rotations are the plan's
(:func:`freewalk.walking.plan_kernel._rotvec_matrix`, ``_turn``, ``_matrix_rotvec``, the
product of two matrices as :func:`freewalk.walking.plan_kernel.compose_rows` takes it).

Array layouts (float64 unless said, C-contiguous): ``(F, N)`` one value per frame and foot of
every walker (a chunk's ``(F, ..., 2)`` flattened after its frame axis), ``(F, N, 3)`` vectors,
``(F, N, 4, 3)`` a foot's four support points, ``(F, N, 7)`` the feet's moves (translation of
the ball, rotation vector, roll).
"""

from __future__ import annotations

import math

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import (
    _clip_unit,
    _matrix_rotvec,
    _rotvec_matrix,
    _smootherstep,
    _turn,
    slow_share,
)
from freewalk.walking.targets_kernel import _rate


@_jit
def _product(a: tuple[float, float, float, float, float, float, float, float, float],
             b: tuple[float, float, float, float, float, float, float, float, float]
             ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The matrix product ``a b`` (row by row), its terms added left to right (as
    :func:`freewalk.walking.plan_kernel.compose_rows` adds them)."""
    return (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
            a[0] * b[2] + a[1] * b[5] + a[2] * b[8], a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
            a[3] * b[1] + a[4] * b[4] + a[5] * b[7], a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
            a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
            a[6] * b[2] + a[7] * b[5] + a[8] * b[8])


@_jit
def roll_share(phase: float, prev: float, step: float, stance: float, contact: bool,
               since: float, consts: FloatArray) -> float:
    """The share of the roll one foot takes in one frame: 0 out of contact or from its support
    state's end (t% ``phase`` at its Ds% ``stance``); else a smootherstep of the contact's age
    ``since`` over LEAVE_AGE times a smootherstep of (the time to the support state's end,
    at the t% per second from ``prev`` over ``step`` seconds, plus TOES_ROLL_BEFORE) over
    TOES_ROLL_BEFORE + TOES_ROLL_AFTER, times the cycle frequency's gate: a smootherstep in
    over TOES_ROLL_FC[0..1], out over TOES_ROLL_FC[2..3]. ``consts``: as
    :func:`toes_roll_rows`'."""
    before = phase - stance
    if not contact or before >= 0.0:
        return 0.0
    age, lead, span = consts[0], consts[1], consts[2]
    at_rest, per_fc = consts[4], consts[5]
    gate = (1.0 - slow_share(stance, at_rest, per_fc, consts[6], consts[7])) * slow_share(
        stance, at_rest, per_fc, consts[8], consts[9])
    if gate <= 0.0:
        return 0.0
    u = (before / _rate(phase, prev, step) + lead) / span
    return _smootherstep(_clip_unit(since / age)) * _smootherstep(_clip_unit(u)) * gate


@_jit
def toes_roll_rows(phase: FloatArray, stance: FloatArray, last: FloatArray, steps: FloatArray,
                   contact: BoolArray, since: FloatArray, off: FloatArray, sites: FloatArray,
                   ahead: FloatArray, consts: FloatArray, out: FloatArray) -> None:
    """Each foot's stance move ``off`` (F, N, 7) rolled over its held toes
    (:func:`freewalk.walking.plan._toes_roll`): where its share (:func:`roll_share`, ``phase``
    (F, N), ``stance`` (F, N // feet, the feet consecutive in a row's last axis), ``last``
    (N,) the state's t% for frame 0, ``steps`` (F,) the frames' seconds, ``contact``, ``since``
    (F, N)) is above 0, the moved foot (its coach's ``sites`` (F, N, 4, 3), heel, base, ball,
    extremity, moved by ``off`` about the ball) turned by TOES_ROLL times the share about the
    horizontal axis across its heading (its coach's ``ahead`` (F, N, 3), the foot's forward
    axis, turned by the move) through its moved extremity, heel up: ``out`` (F, N, 7) the composed
    move (the roll's rotation after the move's); elsewhere ``off`` as it is. ``consts``:
    LEAVE_AGE, TOES_ROLL_BEFORE, TOES_ROLL_BEFORE + TOES_ROLL_AFTER, TOES_ROLL, the support's
    share at fc = 0 and its loss per Hz (Ds% = a + b fc, 3.3), TOES_ROLL_FC's four."""
    feet = phase.shape[1] // stance.shape[1]
    amount = consts[3]
    for k in range(phase.shape[0]):
        for j in range(phase.shape[1]):
            for c in range(7):
                out[k, j, c] = off[k, j, c]
            prev = last[j] if k == 0 else phase[k - 1, j]
            share = roll_share(phase[k, j], prev, steps[k], stance[k, j // feet],
                               contact[k, j], since[k, j], consts)
            if share <= 0.0:
                continue
            m = _rotvec_matrix(off[k, j, 3], off[k, j, 4], off[k, j, 5])
            ball = sites[k, j, 2]
            tip = sites[k, j, 3]
            b0 = ball[0] + off[k, j, 0]
            b1 = ball[1] + off[k, j, 1]
            b2 = ball[2] + off[k, j, 2]
            t0, t1, t2 = _turn(m, tip[0] - ball[0], tip[1] - ball[1], tip[2] - ball[2])
            e0, e1, e2 = b0 + t0, b1 + t1, b2 + t2
            a0, a1, _ = _turn(m, ahead[k, j, 0], ahead[k, j, 1], ahead[k, j, 2])
            norm = math.sqrt(a0 * a0 + a1 * a1)
            if norm <= 0.0:
                continue
            w = amount * share / norm
            r = _rotvec_matrix(-a1 * w, a0 * w, 0.0)
            v = _matrix_rotvec(_product(r, m))
            n0, n1, n2 = _turn(r, b0 - e0, b1 - e1, b2 - e2)
            out[k, j, 0] = e0 + n0 - ball[0]
            out[k, j, 1] = e1 + n1 - ball[1]
            out[k, j, 2] = e2 + n2 - ball[2]
            out[k, j, 3] = v[0]
            out[k, j, 4] = v[1]
            out[k, j, 5] = v[2]
