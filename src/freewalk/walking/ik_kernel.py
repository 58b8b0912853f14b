"""Compiled (numba) kernels of the correction's inverse kinematics (Boulic, Magnenat-Thalmann
and Thalmann 1990, 5.2), one batch row at a time: the legs' forward kinematics, the support
tasks' errors and Jacobian, and the damped iteration

    delta_q = J+ delta_x + (I - J+ J) z

with the pelvis offset dz coupled to both legs. :mod:`freewalk.walking.ik` holds the model's names,
constants and the typed entry points (:func:`freewalk.walking.ik.solve`,
:func:`freewalk.walking.ik.leg_fk`);
this module holds only the arithmetic, written out per row so that a 15-unknown solve costs
microseconds instead of the hundreds of NumPy calls its batched form makes.

Array layouts (all float64, C-contiguous; N rows of the flattened batch, s the side, 0 left
and 1 right):

* ``geo`` (7, 2, 3): the rest offsets of hip, knee, ankle, toe and the heel, base and
  extremity sites, for a unit-height body (:class:`freewalk.walking.ik.LegGeometry`);
* a leg's state: ``sites`` (2, 4, 3) heel, base, toe, extremity; ``frames`` (2, 3, 3) the
  foot's long axis, the toe segment's long axis and the foot's transverse axis; ``axes`` and
  ``pivots`` (2, 7, 3) each DOF's world rotation axis (signed) and joint position;
* the tasks: ``point`` (N, 2, 4, 3), ``site_w`` (N, 2, 4, 3) the weights and floor heights
  of the site rows (point weight, floor height, height weight), ``lateral`` (N, 2, 3) and
  ``foot`` (N, 2, 6) the per-foot scalars (pitch, pitch weight, yaw weight, toe_yaw, roll,
  roll weight), as in :class:`freewalk.walking.ik.Tasks`.

Each leg has 19 task rows (4 sites x 3 coordinates, 4 site heights, pitch, yaw, roll) and 8
columns (its 7 DOFs and dz).

:func:`solve_rows` and :func:`fk_rows` run their rows serially or split between threads in
blocks, each block with its own scratch (:func:`freewalk.threads.run`, the same result
either way). :func:`solve_frames_rows` solves a chunk's frames in order, each from the legs
of the frame before, its walkers split between threads.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar

import numba
import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.compiled import parallel_jit as _parallel_jit
from freewalk.model.fk_kernel import borrowed
from freewalk.threads import run

F = TypeVar("F", bound=Callable[..., Any])

N_ROWS = 19
"""Task rows per leg."""
N_Q = 7
"""DOFs per leg."""
SIGN = (1.0, -1.0)
"""+1 left, -1 right (the sign of the lateral DOFs' axes)."""
KNEE = 3
"""The knee's DOF: at its lower limit the leg is straight (its reach singular)."""
TOE = 5
"""The toe joint's DOF: it moves only the extremity and turns only the toe segment."""
DENSE = (0, 1, 2, 3, 4, 6)
"""The DOFs whose Jacobian column has no zero by construction (all but the toe and dz)."""
N_DENSE = len(DENSE)
TOE_ROWS = (9, 10, 11, 15, 17)
"""The task rows the toe joint moves (:func:`jacobian_row`): the extremity's coordinates
and height and the yaw task (its axis blends towards the toe segment's)."""
DZ_ROWS = (2, 5, 8, 11, 12, 13, 14, 15)
"""The task rows the pelvis offset dz moves: the sites' heights, as points and as heights."""
Scratch = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                FloatArray]
"""A block's scratch arrays (:func:`_scratch`)."""


SOLVE_PARALLEL_ROWS = 200
"""Rows from which the parallel solve pays. Alone, a row's solve (6 iterations) costs
about 14 us and two threads were as fast as one at 16 rows, 1.4 times faster at 64 and 1.7
to 1.85 times at 128 to 1,024; but a whole crowd step at constraint 3 (which solves its
walkers' rows among NumPy work) was 11 % slower on two threads at 100 walkers and 8 %
faster at 200 (docs/performance.md, "Threads")."""
FK_PARALLEL_ROWS = 2048
"""Rows from which the parallel legs' forward kinematics pays: a row costs about a quarter
of a microsecond, half of the skeleton's (:data:`freewalk.model.fk_kernel.PARALLEL_ROWS`,
measured there), so twice its rows repay waking the second thread."""


PELVIS_DAMPING = 4.0
"""The pelvis offset's damping, relative to the joints' (it moves only where the legs cannot)."""
PELVIS_LOCKED = 1e12
"""The pelvis offset's damping when it is held (a solve with the pelvis planned, not free)."""
NO_HELD = np.zeros(2)
"""No leg's knee held at its limit (:func:`_solve_row`'s ``held``)."""


Rot = tuple[float, float, float, float, float, float, float, float, float]
"""A rotation matrix held in registers, row by row: (r00, r01, r02, r10, ..., r22)."""


@_jit
def _rows(rot: FloatArray) -> Rot:
    """The 3 x 3 array ``rot`` as a :data:`Rot`."""
    return (rot[0, 0], rot[0, 1], rot[0, 2], rot[1, 0], rot[1, 1], rot[1, 2],
            rot[2, 0], rot[2, 1], rot[2, 2])


@_jit
def _turn_x(r: Rot, c: float, s: float) -> Rot:
    """r @ Rx(angle), ``c`` and ``s`` the angle's cosine and sine
    (:func:`freewalk.model.rotations.axis_rotation`): column x kept, y' = y c + z s and
    z' = z c - y s."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return (r00, r01 * c + r02 * s, r02 * c - r01 * s,
            r10, r11 * c + r12 * s, r12 * c - r11 * s,
            r20, r21 * c + r22 * s, r22 * c - r21 * s)


@_jit
def _turn_y(r: Rot, c: float, s: float) -> Rot:
    """r @ Ry(angle): column y kept, z' = z c + x s and x' = x c - z s."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return (r00 * c - r02 * s, r01, r02 * c + r00 * s,
            r10 * c - r12 * s, r11, r12 * c + r10 * s,
            r20 * c - r22 * s, r21, r22 * c + r20 * s)


@_jit
def _turn_z(r: Rot, c: float, s: float) -> Rot:
    """r @ Rz(angle): column z kept, x' = x c + y s and y' = y c - x s."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    return (r00 * c + r01 * s, r01 * c - r00 * s, r02,
            r10 * c + r11 * s, r11 * c - r10 * s, r12,
            r20 * c + r21 * s, r21 * c - r20 * s, r22)


@_jit
def _place(origin: tuple[float, float, float], r: Rot, offset: FloatArray, h: float
           ) -> tuple[float, float, float]:
    """origin + r @ (h offset): a joint or site from its parent."""
    o0, o1, o2 = offset[0], offset[1], offset[2]
    return (origin[0] + (r[0] * o0 + r[1] * o1 + r[2] * o2) * h,
            origin[1] + (r[3] * o0 + r[4] * o1 + r[5] * o2) * h,
            origin[2] + (r[6] * o0 + r[7] * o1 + r[8] * o2) * h)


@_jit
def _store(p: tuple[float, float, float], out: FloatArray) -> None:
    """``out`` (3) = the point ``p``."""
    out[0], out[1], out[2] = p[0], p[1], p[2]


@_jit
def _store_column(r: Rot, col: int, sign: float, out: FloatArray) -> None:
    """``out`` (3) = ``sign`` times column ``col`` of ``r`` (a frame's axis)."""
    out[0], out[1], out[2] = sign * r[col], sign * r[3 + col], sign * r[6 + col]


@_jit
def fk_row(geo: FloatArray, root: FloatArray, rr: FloatArray, q: FloatArray, h: float,
           sites: FloatArray, frames: FloatArray, axes: FloatArray, pivots: FloatArray,
           trig: FloatArray | None = None, sites_only: bool = False) -> None:
    """Forward kinematics of both legs of one row: the pelvis at ``root`` (3) turned by
    ``rr`` (3, 3), joint angles ``q`` (2, 7) radians, body height ``h`` metres. The local
    rotations are Rx(-s add) Ry(-flex) Rz(s rot) at the hip, Ry(knee), Ry(-ankle)
    Rx(-s inversion) at the ankle and Ry(-toe) at the toe
    (:func:`freewalk.model.pose.set_legs`); the leg's rotations are held in registers
    (:data:`Rot`), not stored.
    Writes ``sites``, ``frames``, ``axes`` and ``pivots``.
    Where given, also ``trig`` (2, 7, 2): the cosine and sine of each DOF's angle as its
    rotation takes it (-s add, -flex, s rot, knee, -ankle, -toe, -s inversion: those of
    :func:`freewalk.model.pose_kernel.legs_into`), so that the legs' local rotations of the
    solve's result need no sine or cosine again (:func:`_frames_block`). With ``sites_only``,
    ``frames``, ``axes`` and ``pivots`` are not written (a solve's last forward kinematics:
    only its sites and ``trig`` are read, :func:`_solve_row`)."""
    r_root = _rows(rr)
    origin = (root[0], root[1], root[2])
    for s in range(2):
        sg = SIGN[s]
        angles = (-sg * q[s, 0], -q[s, 1], sg * q[s, 2], q[s, 3], -q[s, 4], -q[s, 5],
                  -sg * q[s, 6])
        c0, s0 = math.cos(angles[0]), math.sin(angles[0])
        c1, s1 = math.cos(angles[1]), math.sin(angles[1])
        c2, s2 = math.cos(angles[2]), math.sin(angles[2])
        c3, s3 = math.cos(angles[3]), math.sin(angles[3])
        c4, s4 = math.cos(angles[4]), math.sin(angles[4])
        c5, s5 = math.cos(angles[5]), math.sin(angles[5])
        c6, s6 = math.cos(angles[6]), math.sin(angles[6])
        r_add = _turn_x(r_root, c0, s0)
        r_flex = _turn_y(r_add, c1, s1)
        r_up = _turn_z(r_flex, c2, s2)
        r_knee = _turn_y(r_up, c3, s3)
        r_mid = _turn_y(r_knee, c4, s4)
        r_foot = _turn_x(r_mid, c6, s6)
        r_toe = _turn_y(r_foot, c5, s5)
        if trig is not None:
            t = trig[s]
            t[0, 0], t[0, 1], t[1, 0], t[1, 1], t[2, 0], t[2, 1] = c0, s0, c1, s1, c2, s2
            t[3, 0], t[3, 1], t[4, 0], t[4, 1], t[5, 0], t[5, 1] = c3, s3, c4, s4, c5, s5
            t[6, 0], t[6, 1] = c6, s6
        hip = _place(origin, r_root, geo[0, s], h)
        knee = _place(hip, r_up, geo[1, s], h)
        ankle = _place(knee, r_knee, geo[2, s], h)
        toe = _place(ankle, r_foot, geo[3, s], h)
        _store(_place(ankle, r_foot, geo[4, s], h), sites[s, 0])
        _store(_place(ankle, r_foot, geo[5, s], h), sites[s, 1])
        _store(toe, sites[s, 2])
        _store(_place(toe, r_toe, geo[6, s], h), sites[s, 3])
        if sites_only:
            continue
        for j, p in enumerate((hip, hip, hip, knee, ankle, toe, ankle)):
            _store(p, pivots[s, j])
        # a rotation's columns are its frame's axes
        _store_column(r_foot, 0, 1.0, frames[s, 0])
        _store_column(r_toe, 0, 1.0, frames[s, 1])
        _store_column(r_foot, 1, 1.0, frames[s, 2])
        _store_column(r_root, 0, -sg, axes[s, 0])
        _store_column(r_add, 1, -1.0, axes[s, 1])
        _store_column(r_up, 2, sg, axes[s, 2])
        _store_column(r_up, 1, 1.0, axes[s, 3])
        _store_column(r_knee, 1, -1.0, axes[s, 4])
        _store_column(r_foot, 1, -1.0, axes[s, 5])
        _store_column(r_foot, 0, -sg, axes[s, 6])


@_jit
def residuals_row(sites: FloatArray, frames: FloatArray, point: FloatArray, site_w: FloatArray,
                  lateral: FloatArray, foot: FloatArray, active: FloatArray, err: FloatArray,
                  w: FloatArray) -> None:
    """The main task's errors (target - value) ``err`` (2, 19) and weights ``w`` (2, 19) of
    one row, each leg's weights times its ``active`` flag (2): :func:`_errors_row` and
    :func:`_weights_row`."""
    _errors_row(sites, frames, point, site_w, lateral, foot, err)
    _weights_row(site_w, foot, active, w)


@_jit
def _errors_row(sites: FloatArray, frames: FloatArray, point: FloatArray, site_w: FloatArray,
                lateral: FloatArray, foot: FloatArray, err: FloatArray) -> None:
    """The main task's errors (target - value) ``err`` (2, 19) of one row: each site's point
    and height, the foot's pitch, the yaw (the lateral direction's component along the
    foot's axis blended towards the toe segment's) and the roll."""
    for s in range(2):
        for k in range(4):
            for c in range(3):
                err[s, 3 * k + c] = point[s, k, c] - sites[s, k, c]
            err[s, 12 + k] = site_w[s, k, 1] - sites[s, k, 2]
        blend = foot[s, 3]
        held = 0.0  # the yaw task's axis: the foot's, blended towards the toe segment's
        for c in range(3):
            held += (frames[s, 0, c] + blend * (frames[s, 1, c] - frames[s, 0, c])) * lateral[s, c]
        err[s, 16] = foot[s, 0] - frames[s, 0, 2]
        err[s, 17] = -held
        err[s, 18] = foot[s, 4] - frames[s, 2, 2]


@_jit
def _weights_row(site_w: FloatArray, foot: FloatArray, active: FloatArray, w: FloatArray
                 ) -> None:
    """The main task's weights ``w`` (2, 19) of one row, each leg's times its ``active``
    flag (2); they do not depend on the legs, so a solve writes them once
    (:func:`_solve_row`)."""
    for s in range(2):
        on = active[s]
        for k in range(4):
            for c in range(3):
                w[s, 3 * k + c] = site_w[s, k, 0] * on
            w[s, 12 + k] = site_w[s, k, 2] * on
        w[s, 16] = foot[s, 1] * on
        w[s, 17] = foot[s, 2] * on
        w[s, 18] = foot[s, 5] * on


@_jit
def jacobian_row(sites: FloatArray, frames: FloatArray, axes: FloatArray, pivots: FloatArray,
                 lateral: FloatArray, foot: FloatArray, jac: FloatArray,
                 w: FloatArray | None = None) -> None:
    """d value / d (q, dz) of each task row, ``jac`` (2, 19, 8), where the value is what the
    row's error subtracts from its target. A DOF turning about the unit axis a through the
    pivot p moves a point x at a x (x - p) and turns a frame axis f at a x f; the toe joint
    moves only the extremity and turns only the toe segment; dz moves every site up.
    Where the task weights ``w`` (2, 19) are given, a leg whose yaw row weighs 0 has that
    row's rates left 0, not computed: the normal equations read no row without a weight
    (:func:`_leg_system`)."""
    for s in range(2):
        blend = foot[s, 3]
        lx, ly, lz = lateral[s, 0], lateral[s, 1], lateral[s, 2]
        yaw = w is None or w[s, 17] != 0.0
        for j in range(N_Q):
            ax, ay, az = axes[s, j, 0], axes[s, j, 1], axes[s, j, 2]
            px, py, pz = pivots[s, j, 0], pivots[s, j, 1], pivots[s, j, 2]
            for k in range(4):
                if j == 5 and k < 3:
                    dx = dy = dz = 0.0
                else:
                    rx = sites[s, k, 0] - px
                    ry = sites[s, k, 1] - py
                    rz = sites[s, k, 2] - pz
                    dx = ay * rz - az * ry
                    dy = az * rx - ax * rz
                    dz = ax * ry - ay * rx
                jac[s, 3 * k, j] = dx
                jac[s, 3 * k + 1, j] = dy
                jac[s, 3 * k + 2, j] = dz
                jac[s, 12 + k, j] = dz
            # the frame axes' rates: a x f (the toe joint turns neither the foot nor its side)
            if j == 5:
                fz = side_z = 0.0
            else:
                fz = ax * frames[s, 0, 1] - ay * frames[s, 0, 0]
                side_z = ax * frames[s, 2, 1] - ay * frames[s, 2, 0]
            jac[s, 16, j] = fz
            jac[s, 18, j] = side_z
            if not yaw:
                jac[s, 17, j] = 0.0
                continue
            tx = ay * frames[s, 1, 2] - az * frames[s, 1, 1]
            ty = az * frames[s, 1, 0] - ax * frames[s, 1, 2]
            tz = ax * frames[s, 1, 1] - ay * frames[s, 1, 0]
            if j == 5:
                fx = fy = 0.0
            else:
                fx = ay * frames[s, 0, 2] - az * frames[s, 0, 1]
                fy = az * frames[s, 0, 0] - ax * frames[s, 0, 2]
            jac[s, 17, j] = ((fx + blend * (tx - fx)) * lx + (fy + blend * (ty - fy)) * ly
                             + (fz + blend * (tz - fz)) * lz)
        for r in range(N_ROWS):
            jac[s, r, N_Q] = 0.0
        for k in range(4):
            jac[s, 3 * k + 2, N_Q] = 1.0
            jac[s, 12 + k, N_Q] = 1.0


@_jit
def _eliminate(m: FloatArray) -> None:
    """Gauss-Jordan elimination without pivoting of one leg's system ``m`` (8, 9), its first
    7 rows [A | B] with A (7, 7) symmetric positive definite (the damping makes it so): leaves
    A^-1 B in its columns 7 and 8. Step k divides each entry j > k of the pivot row by the
    pivot and subtracts it, times each other row's factor (its column k, read before the
    step and unchanged by it), from that row: column by column, with the seven factors held
    in registers and the sizes constants, but per entry the same operations in the same
    order as row by row."""
    for k in range(N_Q):
        inv = m[k, k]
        f0, f1, f2, f3, f4, f5, f6 = m[0, k], m[1, k], m[2, k], m[3, k], m[4, k], m[5, k], m[6, k]
        for j in range(k + 1, N_Q + 2):
            pj = m[k, j] / inv
            m[k, j] = pj
            # every row but k (the pivot's own row is done)
            if k != 0:
                m[0, j] -= f0 * pj
            if k != 1:
                m[1, j] -= f1 * pj
            if k != 2:
                m[2, j] -= f2 * pj
            if k != 3:
                m[3, j] -= f3 * pj
            if k != 4:
                m[4, j] -= f4 * pj
            if k != 5:
                m[5, j] -= f5 * pj
            if k != 6:
                m[6, j] -= f6 * pj


@_jit
def _clip(x: float, lo: float, hi: float) -> float:
    """x within [lo, hi] (NaN stays NaN, as np.clip)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@_jit
def _residual(err: FloatArray, w: FloatArray) -> float:
    """Largest |error| of the rows with a positive weight (NaN if any is NaN)."""
    worst = 0.0
    for s in range(2):
        for r in range(N_ROWS):
            v = abs(err[s, r]) * (1.0 if w[s, r] > 0.0 else 0.0)
            if math.isnan(v) or math.isnan(worst):
                worst = math.nan
            elif v > worst:
                worst = v
    return worst


@_jit
def _sparse_column(jac: FloatArray, w: FloatArray, err: FloatArray, col: int,
                   nonzero: tuple[int, ...], m: FloatArray, own_row: bool) -> None:
    """Column ``col`` of one leg's normal equations ``m`` (8, 9) in its dense rows and its
    own row (:func:`_leg_system`), J's column ``col`` nonzero only in the task rows
    ``nonzero``: the same sums, in the same order, without the zeros. Without ``own_row``,
    that row's entries in the joints' columns (0 to 6) are neither summed nor written."""
    d0 = d1 = d2 = d3 = d4 = d6 = 0.0  # the dense rows' entries, m[i, col]
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = 0.0  # its own row, m[col, :]
    for r in nonzero:
        wr = w[r]
        if wr == 0.0:
            continue
        jc = jac[r, col]
        j0, j1, j2, j3, j4, j5, j6, j7 = (jac[r, 0], jac[r, 1], jac[r, 2], jac[r, 3],
                                          jac[r, 4], jac[r, 5], jac[r, 6], jac[r, 7])
        d0 += j0 * wr * jc
        d1 += j1 * wr * jc
        d2 += j2 * wr * jc
        d3 += j3 * wr * jc
        d4 += j4 * wr * jc
        d6 += j6 * wr * jc
        wc = jc * wr
        if own_row:
            a0 += wc * j0
            a1 += wc * j1
            a2 += wc * j2
            a3 += wc * j3
            a4 += wc * j4
            a5 += wc * j5
            a6 += wc * j6
        a7 += wc * j7
        a8 += wc * err[r]
    m[0, col], m[1, col], m[2, col], m[3, col], m[4, col], m[6, col] = d0, d1, d2, d3, d4, d6
    if own_row:
        m[col, 0], m[col, 1], m[col, 2], m[col, 3], m[col, 4] = a0, a1, a2, a3, a4
        m[col, 5], m[col, 6] = a5, a6
    m[col, 7], m[col, 8] = a7, a8


@_jit
def _leg_system(jac: FloatArray, w: FloatArray, err: FloatArray, q_coach: FloatArray,
                q: FloatArray, stiffness: FloatArray, lam2: float, scale: float,
                attraction: float, m: FloatArray, rows: FloatArray, w_rows: FloatArray,
                dz_row: bool = True) -> None:
    """One leg's part of the damped normal equations, ``m`` (8, 9) = J^T W [J | e] + the
    damping: its first 7 rows [A_q | c | b_q] with A_q = J_q^T W J_q + L, c = J_q^T W J_dz
    and b_q = J_q^T W e + L z (z = attraction (q_coach - q), L the damping lambda^2 times each
    DOF's stiffness and ``scale``); its last row [c^T | J_dz^T W J_dz | J_dz^T W e].
    ``jac`` (19, 8), ``w`` and ``err`` (19) are the leg's task rows; ``rows`` (19, 9) and
    ``w_rows`` (19, 8) are scratch.

    Each entry is the sum over the rows with a weight, in row order, of (J_ri w_r) J_rj (or
    e_r). J's zeros are not added (:data:`TOE_ROWS`, :data:`DZ_ROWS`): the products they
    would add are zeros, which leave a sum that starts at +0 unchanged (finite J and W; a
    NaN or infinite weight or error spoils the whole solve either way).

    Without ``dz_row``, the last row holds only its last two entries: the elimination
    (:func:`_eliminate`) and the Schur complement (:func:`_schur`) read no other (the
    coupling c is read from the joints' rows)."""
    live = 0  # the rows with a weight, packed: their dense columns [J_d | e] and W J_d
    for r in range(N_ROWS):
        wr = w[r]
        if wr != 0.0:
            j0, j1, j2, j3, j4, j6 = jac[r, 0], jac[r, 1], jac[r, 2], jac[r, 3], jac[r, 4], jac[
                r, 6]
            rows[live, 0], rows[live, 1], rows[live, 2] = j0, j1, j2
            rows[live, 3], rows[live, 4], rows[live, 5], rows[live, 6] = j3, j4, j6, err[r]
            w_rows[live, 0], w_rows[live, 1], w_rows[live, 2] = j0 * wr, j1 * wr, j2 * wr
            w_rows[live, 3], w_rows[live, 4], w_rows[live, 5] = j3 * wr, j4 * wr, j6 * wr
            live += 1
    # the dense block, each row of it as seven independent sums held in registers (no store
    # inside the loop that could alias its inputs, so the sums pipeline)
    for d in range(N_DENSE):
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = 0.0
        for k in range(live):
            wk = w_rows[k, d]
            a0 += wk * rows[k, 0]
            a1 += wk * rows[k, 1]
            a2 += wk * rows[k, 2]
            a3 += wk * rows[k, 3]
            a4 += wk * rows[k, 4]
            a5 += wk * rows[k, 5]
            a6 += wk * rows[k, 6]
        i = d if d < TOE else d + 1
        m[i, 0], m[i, 1], m[i, 2], m[i, 3], m[i, 4] = a0, a1, a2, a3, a4
        m[i, 6], m[i, N_Q + 1] = a5, a6
    # the sparse columns of J, the toe joint's and dz's: the dense rows' entries there, and
    # their own rows of m
    _sparse_column(jac, w, err, TOE, TOE_ROWS, m, True)
    _sparse_column(jac, w, err, N_Q, DZ_ROWS, m, dz_row)
    for i in range(N_Q):
        reg = stiffness[i] * lam2 * scale
        m[i, i] += reg
        m[i, N_Q + 1] += reg * (q_coach[i] - q[i]) * attraction


@_jit
def _schur(m: FloatArray, lam2_dz: float, z_z: float, c: FloatArray) -> float:
    """The pelvis unknown of the whole system by the Schur complement of dz:
    (d - sum c^T A_q^-1 c) x_z = b_z - sum c^T A_q^-1 b_q over the legs, with
    d = sum J_dz^T W J_dz + lambda_dz^2 and b_z = sum J_dz^T W e + lambda_dz^2 z_z; ``m``
    (2, 8, 9) the legs' systems (:func:`_leg_system`). Leaves [A_q^-1 c | A_q^-1 b_q] in each
    leg's columns 7 and 8 (its dq = A_q^-1 b_q - A_q^-1 c x_z). ``c`` (7) is scratch."""
    b_z = lam2_dz * z_z
    d = lam2_dz
    for s in range(2):
        b_z += m[s, N_Q, N_Q + 1]
        d += m[s, N_Q, N_Q]
    c_b = 0.0
    c_c = 0.0
    for s in range(2):
        for i in range(N_Q):
            c[i] = m[s, i, N_Q]
        _eliminate(m[s])
        for i in range(N_Q):
            c_b += c[i] * m[s, i, N_Q + 1]
            c_c += c[i] * m[s, i, N_Q]
    return (b_z - c_b) / (d - c_c)


@_jit
def _scratch() -> Scratch:
    """The scratch arrays of one block of solves (:func:`_solve_row`'s), allocated once per
    block by the block's caller (:func:`_solve_serial`, :func:`_solve_parallel`...; the block
    borrows them, which it could not do with arrays it allocated itself): the legs' support
    sites, foot frames, joint axes and pivots, each leg's residuals,
    weights and Jacobian, each leg's J^T W [J | e] + damping, the lifted root, the Schur
    complement's column, the work rows of the normal equations and a row's start legs
    (2, 7)."""
    return (np.empty((2, 4, 3)), np.empty((2, 3, 3)), np.empty((2, N_Q, 3)),
            np.empty((2, N_Q, 3)), np.empty((2, N_ROWS)),
            np.empty((2, N_ROWS)), np.empty((2, N_ROWS, N_Q + 1)),
            np.empty((2, N_Q + 1, N_Q + 2)), np.empty(3), np.empty(N_Q),
            np.empty((N_ROWS, N_Q + 2)), np.empty((N_ROWS, N_Q + 1)), np.empty((2, N_Q)))


@_jit
def _borrowed_scratch(scratch: Scratch) -> Scratch:
    """The block's scratch arrays (:func:`_scratch`), each borrowed
    (:func:`freewalk.model.fk_kernel.borrowed`): the rows that pass them on count no
    references."""
    sites, frames, axes, pivots, err, w, jac, m, lifted, c, rows, w_rows, start = scratch
    return (borrowed(sites), borrowed(frames), borrowed(axes), borrowed(pivots),
            borrowed(err), borrowed(w), borrowed(jac), borrowed(m), borrowed(lifted),
            borrowed(c), borrowed(rows), borrowed(w_rows), borrowed(start))


@_jit
def _solve_block(lo: int, hi: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                 height: FloatArray, q_coach: FloatArray, q_start: FloatArray,
                 dz_start: FloatArray, active: FloatArray, point: FloatArray,
                 site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                 limits: FloatArray, stiffness: FloatArray, params: FloatArray,
                 q: FloatArray, dz: FloatArray, residual: FloatArray, scratch: Scratch
                 ) -> None:
    """Correct the legs of rows ``lo`` to ``hi`` towards their tasks (5.2); writes their
    ``q`` (N, 2, 7), ``dz`` (N) and ``residual`` (N). ``scratch`` (:func:`_scratch`) is
    allocated by the caller, once per block. Every array is borrowed
    (:func:`freewalk.model.fk_kernel.borrowed`): the rows taken of them and the row
    functions they are passed to count no references.

    ``params`` = (iterations, polishing iterations, their damping factor, the damping
    lambda, the attraction towards the coach, allow the pelvis (1) or not (0), the largest
    |dz| in body heights, the largest step of a joint angle in radians and of dz in metres),
    as :func:`freewalk.walking.ik.solve` sets them. Per iteration, with the damped pseudo-inverse
    J+ = A^-1 J^T W, A = J^T W J + L (L the damping): J+ e + (I - J+ J) z = A^-1 (J^T W e +
    L z), z the pull towards the coach; A holds the legs' 7 x 7 blocks on its diagonal,
    coupled only through dz, and is solved by the Schur complement of dz. Each step is
    bounded (a trust region) and the joint limits are applied after it."""
    iterations = int(params[0])
    geo, root, root_rot, height = borrowed(geo), borrowed(root), borrowed(root_rot), borrowed(
        height)
    q_coach, dz_start, active = borrowed(q_coach), borrowed(dz_start), borrowed(active)
    point, site_w, lateral, foot = borrowed(point), borrowed(site_w), borrowed(lateral), borrowed(
        foot)
    limits, stiffness, q, dz = borrowed(limits), borrowed(stiffness), borrowed(q), borrowed(dz)
    q_start, residual, params = borrowed(q_start), borrowed(residual), borrowed(params)
    work = _borrowed_scratch(scratch)
    err, w = work[4], work[5]
    for n in range(lo, hi):
        dz[n] = _solve_row(geo, root[n], root_rot[n], height[n], q_coach[n], q_start[n],
                           dz_start[n], active[n], point[n], site_w[n], lateral[n], foot[n],
                           limits, stiffness, iterations, params, q[n], work, NO_HELD, None)
        residual[n] = _residual(err, w)


@_jit
def _block(b: int, blocks: int, n: int) -> tuple[int, int]:
    """Rows [lo, hi) of block ``b`` when ``n`` rows are split into ``blocks`` blocks."""
    return b * n // blocks, (b + 1) * n // blocks


@_jit
def _solve_serial(geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                  height: FloatArray, q_coach: FloatArray, q_start: FloatArray,
                  dz_start: FloatArray, active: FloatArray, point: FloatArray,
                  site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                  limits: FloatArray, stiffness: FloatArray, params: FloatArray,
                  q: FloatArray, dz: FloatArray, residual: FloatArray) -> None:
    _solve_block(0, root.shape[0], geo, root, root_rot, height, q_coach, q_start, dz_start,
                 active, point, site_w, lateral, foot, limits, stiffness, params, q, dz,
                 residual, _scratch())


@_parallel_jit
def _solve_parallel(blocks: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                    height: FloatArray, q_coach: FloatArray, q_start: FloatArray,
                    dz_start: FloatArray, active: FloatArray, point: FloatArray,
                    site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                    limits: FloatArray, stiffness: FloatArray, params: FloatArray,
                    q: FloatArray, dz: FloatArray, residual: FloatArray) -> None:
    n = root.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _solve_block(lo, hi, geo, root, root_rot, height, q_coach, q_start, dz_start,
                     active, point, site_w, lateral, foot, limits, stiffness, params, q, dz,
                     residual, _scratch())


def solve_rows(geo: FloatArray, root: FloatArray, root_rot: FloatArray, height: FloatArray,
               q_coach: FloatArray, q_start: FloatArray, dz_start: FloatArray,
               active: FloatArray, point: FloatArray, site_w: FloatArray, lateral: FloatArray,
               foot: FloatArray, limits: FloatArray, stiffness: FloatArray,
               params: FloatArray, q: FloatArray, dz: FloatArray, residual: FloatArray
               ) -> None:
    """Correct the legs of N rows towards their tasks (5.2); writes ``q`` (N, 2, 7), ``dz``
    (N) and ``residual`` (N) (:func:`_solve_block`; ``params`` as it documents)."""
    run(_solve_serial, _solve_parallel, root.shape[0], SOLVE_PARALLEL_ROWS,
        geo, root, root_rot, height, q_coach, q_start, dz_start, active, point, site_w,
        lateral, foot, limits, stiffness, params, q, dz, residual)


@_jit
def _hold_knees(jac: FloatArray, w: FloatArray, err: FloatArray, q_coach: FloatArray,
                qn: FloatArray, stiffness: FloatArray, lam2: float, scale: float,
                attraction: float, m: FloatArray, rows: FloatArray, w_rows: FloatArray,
                c: FloatArray, lam2_dz: float, z_z: float, x_z: float, held: FloatArray,
                active: FloatArray, limits: FloatArray, q_step: float) -> float:
    """An iteration's step with the knee of each leg in ``held`` (2) that the step (``m`` as
    :func:`_schur` leaves it, the pelvis unknown ``x_z``) would take past its limit held at
    that limit: the legs' systems (:func:`_leg_system`) made again, the knee's row replaced
    by dq_knee = limit - q_knee, and solved again (the other DOFs' step given the knee's:
    clipping the knee after a step solved for its free motion leaves the rest of the step
    aimed at a reach the leg no longer has, a straight swinging knee's target missed by
    10-30 mm in alternate frames). Returns the pelvis unknown; ``m`` left as :func:`_schur`
    leaves it. Without such a knee, ``x_z`` and ``m`` unchanged."""
    b0 = _knee_bound(m[0], x_z, held[0] * active[0], qn[0, KNEE], limits, q_step)
    b1 = _knee_bound(m[1], x_z, held[1] * active[1], qn[1, KNEE], limits, q_step)
    if math.isnan(b0) and math.isnan(b1):
        return x_z
    for s in range(2):
        _leg_system(jac[s], w[s], err[s], q_coach[s], qn[s], stiffness, lam2, scale,
                    attraction, m[s], rows, w_rows, False)
        b = b0 if s == 0 else b1
        if not math.isnan(b):
            for j in range(N_Q + 2):
                m[s, KNEE, j] = 0.0
            m[s, KNEE, KNEE] = 1.0
            m[s, KNEE, N_Q + 1] = b - qn[s, KNEE]
    return _schur(m, lam2_dz, z_z, c)


@_jit
def _knee_bound(m: FloatArray, x_z: float, on: float, q_knee: float, limits: FloatArray,
                q_step: float) -> float:
    """The knee limit that one leg's step (its solved system ``m`` (8, 9), the pelvis unknown
    ``x_z``, bounded by ``q_step``) would take its knee ``q_knee`` past, where ``on``; NaN
    if none (or not ``on``)."""
    if on == 0.0:
        return math.nan
    v = q_knee + _clip(m[KNEE, N_Q + 1] - m[KNEE, N_Q] * x_z, -q_step, q_step)
    lo, hi = float(limits[KNEE, 0]), float(limits[KNEE, 1])
    if v < lo:
        return lo
    if v > hi:
        return hi
    return math.nan


@_jit
def _solve_row(geo: FloatArray, root: FloatArray, root_rot: FloatArray, h: float,
               q_coach: FloatArray, q_start: FloatArray, dz_start: float, active: FloatArray,
               point: FloatArray, site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
               limits: FloatArray, stiffness: FloatArray, iterations: int,
               params: FloatArray, qn: FloatArray, work: Scratch, held: FloatArray,
               trig: FloatArray | None) -> float:
    """One row of :func:`solve_rows`, ``iterations`` of it: writes its legs into ``qn``
    (2, 7) and returns its pelvis offset; leaves the final legs' support sites in ``work``'s
    ``sites`` and, without ``trig``, their residuals in its ``err`` and ``w`` (the rest is
    scratch). ``trig`` (2, 7, 2), where given (:func:`_frames_block`), receives the cosines
    and sines of the final legs' angles (:func:`fk_row`), and the residuals are not
    computed (that caller reads only the sites). A leg whose ``held`` (2) is nonzero has its
    knee held at its limit where a step would take it past (:func:`_hold_knees`).
    ``params`` as :func:`_solve_block` documents (its first entry, the iterations, is not
    read here); ``work``: the block's scratch, borrowed (:func:`_borrowed_scratch`). The
    weights are written once, before the iterations (:func:`_weights_row`); each
    iteration's Jacobian leaves out the yaw rows without a weight and each leg's system the
    part of dz's row that nothing reads (:func:`jacobian_row`, :func:`_leg_system`)."""
    polish = int(params[1])
    polish_damping = params[2]
    lam2 = params[3] * params[3]
    attraction0 = params[4]
    allow_pelvis = params[5] > 0.0
    dz_limit = params[6]
    q_step = params[7]
    dz_step = params[8]
    sites, frames, axes, pivots, err, w, jac, m, lifted, c, rows, w_rows, _ = work
    for s in range(2):
        for i in range(N_Q):
            qn[s, i] = _clip(q_start[s, i], limits[i, 0], limits[i, 1])
    dzn = dz_start
    attraction = attraction0
    reg_scale = 1.0
    lam2_dz = PELVIS_DAMPING * lam2 if allow_pelvis else PELVIS_LOCKED
    _weights_row(site_w, foot, active, w)
    for it in range(iterations):
        if it == iterations - polish:
            # the last iterations polish the main task: no pull towards the coach (which
            # would leave a residual proportional to it) and a lighter damping
            attraction, reg_scale, lam2_dz = 0.0, polish_damping, lam2_dz * polish_damping
        lifted[0], lifted[1], lifted[2] = root[0], root[1], root[2] + dzn
        fk_row(geo, lifted, root_rot, qn, h, sites, frames, axes, pivots)
        _errors_row(sites, frames, point, site_w, lateral, foot, err)
        jacobian_row(sites, frames, axes, pivots, lateral, foot, jac, w)
        for s in range(2):
            _leg_system(jac[s], w[s], err[s], q_coach[s], qn[s], stiffness, lam2,
                        reg_scale, attraction, m[s], rows, w_rows, False)
        x_z = _schur(m, lam2_dz, -dzn / h * attraction, c)
        if held[0] != 0.0 or held[1] != 0.0:
            x_z = _hold_knees(jac, w, err, q_coach, qn, stiffness, lam2, reg_scale, attraction,
                              m, rows, w_rows, c, lam2_dz, -dzn / h * attraction, x_z, held,
                              active, limits, q_step)
        for s in range(2):
            on = active[s]
            for i in range(N_Q):
                step = _clip(m[s, i, N_Q + 1] - m[s, i, N_Q] * x_z, -q_step, q_step)
                qn[s, i] = _clip(qn[s, i] + step * on, limits[i, 0], limits[i, 1])
        if allow_pelvis:
            bound = dz_limit * h
            dzn = _clip(dzn + _clip(x_z, -dz_step, dz_step), -bound, bound)
    lifted[0], lifted[1], lifted[2] = root[0], root[1], root[2] + dzn
    if trig is None:
        fk_row(geo, lifted, root_rot, qn, h, sites, frames, axes, pivots)
        _errors_row(sites, frames, point, site_w, lateral, foot, err)
    else:
        fk_row(geo, lifted, root_rot, qn, h, sites, frames, axes, pivots, trig, True)
    return dzn


@_jit
def _fk_block(lo: int, hi: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
              q: FloatArray, height: FloatArray, sites: FloatArray, frames: FloatArray,
              axes: FloatArray, pivots: FloatArray) -> None:
    """:func:`fk_row` of rows ``lo`` to ``hi``. Every array is borrowed (as in
    :func:`_solve_block`)."""
    geo, root, root_rot, q = borrowed(geo), borrowed(root), borrowed(root_rot), borrowed(q)
    height, sites, frames = borrowed(height), borrowed(sites), borrowed(frames)
    axes, pivots = borrowed(axes), borrowed(pivots)
    for n in range(lo, hi):
        fk_row(geo, root[n], root_rot[n], q[n], height[n], sites[n], frames[n], axes[n],
               pivots[n])


@_jit
def _fk_serial(geo: FloatArray, root: FloatArray, root_rot: FloatArray, q: FloatArray,
               height: FloatArray, sites: FloatArray, frames: FloatArray, axes: FloatArray,
               pivots: FloatArray) -> None:
    _fk_block(0, root.shape[0], geo, root, root_rot, q, height, sites, frames, axes, pivots)


@_parallel_jit
def _fk_parallel(blocks: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                 q: FloatArray, height: FloatArray, sites: FloatArray, frames: FloatArray,
                 axes: FloatArray, pivots: FloatArray) -> None:
    n = root.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _fk_block(lo, hi, geo, root, root_rot, q, height, sites, frames, axes, pivots)


def fk_rows(geo: FloatArray, root: FloatArray, root_rot: FloatArray, q: FloatArray,
            height: FloatArray, sites: FloatArray, frames: FloatArray, axes: FloatArray,
            pivots: FloatArray) -> None:
    """:func:`fk_row` over N rows: writes ``sites`` (N, 2, 4, 3), ``frames`` (N, 2, 3, 3),
    ``axes`` and ``pivots`` (N, 2, 7, 3)."""
    run(_fk_serial, _fk_parallel, root.shape[0], FK_PARALLEL_ROWS,
        geo, root, root_rot, q, height, sites, frames, axes, pivots)


@_jit
def _contact_miss(sites: FloatArray, point: FloatArray, contact: FloatArray) -> float:
    """How far the sites (2, 4, 3) of the feet in ``contact`` (2: 1 or 0) are from their
    targets ``point`` at most, metres (NaN if any is NaN)."""
    worst = 0.0
    for s in range(2):
        if contact[s] == 0.0:
            continue
        for k in range(4):
            for c in range(3):
                v = abs(sites[s, k, c] - point[s, k, c])
                if math.isnan(v) or math.isnan(worst):
                    worst = math.nan
                elif v > worst:
                    worst = v
    return worst


@_jit
def _frames_block(lo: int, hi: int, frames: int, geo: FloatArray, root: FloatArray,
                  root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
                  q_prev: FloatArray, dz_start: FloatArray, active: FloatArray,
                  point: FloatArray, site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                  contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                  params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                  trig: FloatArray, scratch: Scratch) -> None:
    """The solves of the walkers ``lo`` to ``hi`` of a chunk of ``frames`` frames (row n = f B
    + b, B walkers), frame after frame, each from the legs the frame before ended with
    (``q_prev`` (B, 2, 7) before the first frame; not finite: from the coach). ``params`` as
    :func:`_solve_block`'s, then (iterations from the coach, the largest contact miss left
    without a retry, the retry's iterations, nonzero: the knees of the legs not in
    ``contact`` held at their limits, :func:`_hold_knees`). A frame whose feet in
    ``contact`` miss their targets by more is solved again from there. Writes ``q``, ``dz``
    and ``miss`` (N) and
    ``trig`` (N, 2, 7, 2): the cosines and sines of each row's final legs' angles
    (:func:`fk_row`'s).
    ``scratch`` (:func:`_scratch`) is allocated by the caller, once per block; every array is
    borrowed, as in :func:`_solve_block`."""
    warm_iterations = int(params[0])
    cold_iterations = int(params[9])
    retry_miss = params[10]
    retry_iterations = int(params[11])
    hold_swing = params[12]
    geo, root, root_rot, height = borrowed(geo), borrowed(root), borrowed(root_rot), borrowed(
        height)
    q_coach, dz_start, active = borrowed(q_coach), borrowed(dz_start), borrowed(active)
    point, site_w, lateral, foot = borrowed(point), borrowed(site_w), borrowed(lateral), borrowed(
        foot)
    limits, stiffness, q, dz = borrowed(limits), borrowed(stiffness), borrowed(q), borrowed(dz)
    q_prev, contact, miss, trig = borrowed(q_prev), borrowed(contact), borrowed(
        miss), borrowed(trig)
    params = borrowed(params)
    work = _borrowed_scratch(scratch)
    sites, start = work[0], work[12]
    walkers = q_prev.shape[0]
    held = np.empty(2)
    for b in range(lo, hi):
        warm = True
        for s in range(2):
            for i in range(N_Q):
                start[s, i] = q_prev[b, s, i]
                warm = warm and math.isfinite(q_prev[b, s, i])
        for f in range(frames):
            n = f * walkers + b
            held[0] = (1.0 - contact[n, 0]) * hold_swing
            held[1] = (1.0 - contact[n, 1]) * hold_swing
            if not warm:
                for s in range(2):
                    for i in range(N_Q):
                        start[s, i] = q_coach[n, s, i]
            iterations = warm_iterations if warm else cold_iterations
            dzn = _solve_row(geo, root[n], root_rot[n], height[n], q_coach[n], start,
                             dz_start[n], active[n], point[n], site_w[n], lateral[n], foot[n],
                             limits, stiffness, iterations, params, q[n], work, held,
                             trig[n])
            worst = _contact_miss(sites, point[n], contact[n])
            if worst > retry_miss:
                for s in range(2):
                    for i in range(N_Q):
                        start[s, i] = q[n, s, i]
                dzn = _solve_row(geo, root[n], root_rot[n], height[n], q_coach[n], start,
                                 dzn, active[n], point[n], site_w[n], lateral[n], foot[n],
                                 limits, stiffness, retry_iterations, params, q[n], work,
                                 held, trig[n])
                worst = _contact_miss(sites, point[n], contact[n])
            dz[n] = dzn
            miss[n] = worst
            for s in range(2):
                for i in range(N_Q):
                    start[s, i] = q[n, s, i]
            warm = True


@_jit
def _frames_serial(frames: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                   height: FloatArray, q_coach: FloatArray, q_prev: FloatArray,
                   dz_start: FloatArray, active: FloatArray, point: FloatArray,
                   site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                   contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                   params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                   trig: FloatArray) -> None:
    _frames_block(0, q_prev.shape[0], frames, geo, root, root_rot, height, q_coach, q_prev,
                  dz_start, active, point, site_w, lateral, foot, contact, limits, stiffness,
                  params, q, dz, miss, trig, _scratch())


@_parallel_jit
def _frames_parallel(blocks: int, frames: int, geo: FloatArray, root: FloatArray,
                     root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
                     q_prev: FloatArray, dz_start: FloatArray, active: FloatArray,
                     point: FloatArray, site_w: FloatArray, lateral: FloatArray,
                     foot: FloatArray, contact: FloatArray, limits: FloatArray,
                     stiffness: FloatArray, params: FloatArray, q: FloatArray,
                     dz: FloatArray, miss: FloatArray, trig: FloatArray) -> None:
    n = q_prev.shape[0]
    for blk in numba.prange(blocks):
        lo, hi = _block(blk, blocks, n)
        _frames_block(lo, hi, frames, geo, root, root_rot, height, q_coach, q_prev, dz_start,
                      active, point, site_w, lateral, foot, contact, limits, stiffness,
                      params, q, dz, miss, trig, _scratch())


def solve_frames_rows(frames: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                      height: FloatArray, q_coach: FloatArray, q_prev: FloatArray,
                      dz_start: FloatArray, active: FloatArray, point: FloatArray,
                      site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                      contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                      params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                      trig: FloatArray) -> None:
    """The solves of a chunk of ``frames`` frames of B walkers (N = frames B rows, frames
    first), each walker's frames in order, each from the frame before's legs
    (:func:`_frames_block`); the walkers split between threads. Writes ``q`` (N, 2, 7), ``dz``
    and ``miss`` (N) and ``trig`` (N, 2, 7, 2), the cosines and sines of q's angles as the
    legs' rotations take them (:func:`fk_row`)."""
    run(_frames_serial, _frames_parallel, q_prev.shape[0], SOLVE_PARALLEL_ROWS,
        frames, geo, root, root_rot, height, q_coach, q_prev, dz_start, active, point, site_w,
        lateral, foot, contact, limits, stiffness, params, q, dz, miss, trig)


@_jit
def planned_tasks_rows(weights: FloatArray, contact: BoolArray, ground: FloatArray,
                       roll: FloatArray, sin_h: FloatArray, cos_h: FloatArray,
                       pivot_weight: float, site_w: FloatArray, foot: FloatArray,
                       lateral: FloatArray, in_contact: FloatArray) -> None:
    """The planned correction's tasks of N rows written in the solve's packing
    (:func:`freewalk.walking.ik._pack`'s, which the kernels above take): ``site_w``
    (N, 2, 4, 3) each support site's point weight, floor height and height weight (0), the
    point weight 1 + ``pivot_weight`` share contact at the heel, ball and extremity
    (``weights`` (N, 2, 3): the pivot's shares; the share times 1.0 or 0.0 as the contact,
    ``contact`` (N, 2), then plus 1) and 1 at the base, the height that of ``ground``
    (N, 2, 4); ``foot`` (N, 2, 6) the pitch, its weight, the yaw's weight and the toe's yaw
    (all 0), the roll ``roll`` (N, 2) and its weight (1); ``lateral`` (N, 2, 3) each foot's
    lateral axis (-sin, cos, 0) from the sines and cosines of its heading; ``in_contact``
    (N, 2) the contact as 1.0 or 0.0."""
    n = contact.shape[0]
    for i in range(n):
        for f in range(2):
            on = 1.0 if contact[i, f] else 0.0
            in_contact[i, f] = on
            for k in range(4):
                if k == 1:
                    w = 1.0
                else:
                    w = pivot_weight * weights[i, f, 0 if k == 0 else k - 1] * on + 1.0
                site_w[i, f, k, 0] = w
                site_w[i, f, k, 1] = ground[i, f, k]
                site_w[i, f, k, 2] = 0.0
            for k in range(4):
                foot[i, f, k] = 0.0
            foot[i, f, 4] = roll[i, f]
            foot[i, f, 5] = 1.0
            lateral[i, f, 0] = -sin_h[i, f]
            lateral[i, f, 1] = cos_h[i, f]
            lateral[i, f, 2] = 0.0
