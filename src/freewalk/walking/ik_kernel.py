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
from freewalk.model.vectors import LANES
from freewalk.model.vectors import add as q_add
from freewalk.model.vectors import add_weighed as q_add_weighed
from freewalk.model.vectors import any_weighed as q_any_weighed
from freewalk.model.vectors import clip as q_clip
from freewalk.model.vectors import cos as q_cos
from freewalk.model.vectors import div as q_div
from freewalk.model.vectors import load as q_load
from freewalk.model.vectors import mul as q_mul
from freewalk.model.vectors import neg as q_neg
from freewalk.model.vectors import sin as q_sin
from freewalk.model.vectors import splat as q_splat
from freewalk.model.vectors import store as q_store
from freewalk.model.vectors import sub as q_sub
from freewalk.model.vectors import where_weighed as q_where_weighed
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


# --- Four walkers a register -------------------------------------------------------------
# The frames solve of four warm walkers at once (:func:`_frames_lanes`): each value one
# <4 x double> (:mod:`freewalk.model.vectors`), the walkers' rows gathered into a structure of
# arrays whose last axis holds the lanes (flat indices below: a (2, 19, 8, LANES) array's
# entry (s, r, j) at lane 0 is element ((s 19 + r) 8 + j) LANES). Each lane computes the row
# functions' operations in their order (:func:`fk_row`, :func:`_errors_row`,
# :func:`_weights_row`, :func:`jacobian_row`, :func:`_leg_system`, :func:`_schur`,
# :func:`_hold_knees`, :func:`_solve_row`), so each walker's result has the row kernel's
# bits; where the row kernel skips a task row without a weight, a lane adds +0
# (:func:`freewalk.model.vectors.add_weighed`) and a row without a weight in any lane is
# skipped.

@_jit
def _ld(a: FloatArray, i: int) -> Any:
    """The four lanes of entry ``i`` (flat, lanes excluded) of a lanes-last array."""
    return q_load(a, i * LANES)


@_jit
def _st(a: FloatArray, i: int, v: Any) -> None:
    """Write the four lanes ``v`` at entry ``i`` (flat, lanes excluded)."""
    q_store(a, i * LANES, v)


@_jit
def _turn_x_lanes(r: Any, c: Any, s: Any) -> Any:
    """:func:`_turn_x` of four lanes (``r`` nine quads)."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
    return (r0, q_add(q_mul(r1, c), q_mul(r2, s)), q_sub(q_mul(r2, c), q_mul(r1, s)),
            r3, q_add(q_mul(r4, c), q_mul(r5, s)), q_sub(q_mul(r5, c), q_mul(r4, s)),
            r6, q_add(q_mul(r7, c), q_mul(r8, s)), q_sub(q_mul(r8, c), q_mul(r7, s)))


@_jit
def _turn_y_lanes(r: Any, c: Any, s: Any) -> Any:
    """:func:`_turn_y` of four lanes."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
    return (q_sub(q_mul(r0, c), q_mul(r2, s)), r1, q_add(q_mul(r2, c), q_mul(r0, s)),
            q_sub(q_mul(r3, c), q_mul(r5, s)), r4, q_add(q_mul(r5, c), q_mul(r3, s)),
            q_sub(q_mul(r6, c), q_mul(r8, s)), r7, q_add(q_mul(r8, c), q_mul(r6, s)))


@_jit
def _turn_z_lanes(r: Any, c: Any, s: Any) -> Any:
    """:func:`_turn_z` of four lanes."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = r
    return (q_add(q_mul(r0, c), q_mul(r1, s)), q_sub(q_mul(r1, c), q_mul(r0, s)), r2,
            q_add(q_mul(r3, c), q_mul(r4, s)), q_sub(q_mul(r4, c), q_mul(r3, s)), r5,
            q_add(q_mul(r6, c), q_mul(r7, s)), q_sub(q_mul(r7, c), q_mul(r6, s)), r8)


@_jit
def _place_lanes(o: Any, r: Any, offset: FloatArray, h: Any) -> Any:
    """:func:`_place` of four lanes (``o`` three quads, ``offset`` the same for all)."""
    o0, o1, o2 = q_splat(offset[0]), q_splat(offset[1]), q_splat(offset[2])
    return (q_add(o[0], q_mul(q_add(q_add(q_mul(r[0], o0), q_mul(r[1], o1)), q_mul(r[2], o2)), h)),
            q_add(o[1], q_mul(q_add(q_add(q_mul(r[3], o0), q_mul(r[4], o1)), q_mul(r[5], o2)), h)),
            q_add(o[2], q_mul(q_add(q_add(q_mul(r[6], o0), q_mul(r[7], o1)), q_mul(r[8], o2)), h)))


@_jit
def _st_point(a: FloatArray, i: int, p: Any) -> None:
    """Write the point ``p`` (three quads) at entries i, i + 1, i + 2."""
    _st(a, i, p[0])
    _st(a, i + 1, p[1])
    _st(a, i + 2, p[2])


@_jit
def _st_column(a: FloatArray, i: int, r: Any, col: int, sign: float) -> None:
    """:func:`_store_column` of four lanes at entries i to i + 2."""
    sg = q_splat(sign)
    _st(a, i, q_mul(sg, r[col]))
    _st(a, i + 1, q_mul(sg, r[3 + col]))
    _st(a, i + 2, q_mul(sg, r[6 + col]))


@_jit
def _fk_lanes(geo: FloatArray, root: FloatArray, rr: FloatArray, q: FloatArray, h: FloatArray,
              sites: FloatArray, frames: FloatArray, axes: FloatArray, pivots: FloatArray,
              trig: FloatArray | None = None, sites_only: bool = False) -> None:
    """:func:`fk_row` of four lanes: ``root`` (3, LANES), ``rr`` (9, LANES) the rotation's
    entries row by row, ``q`` (2, 7, LANES), ``h`` (LANES); writes ``sites`` (2, 4, 3,
    LANES) and, but with ``sites_only``, ``frames`` (2, 3, 3, LANES), ``axes`` and
    ``pivots`` (2, 7, 3, LANES); where given, ``trig`` (2, 7, 2, LANES)."""
    r_root = (_ld(rr, 0), _ld(rr, 1), _ld(rr, 2), _ld(rr, 3), _ld(rr, 4), _ld(rr, 5),
              _ld(rr, 6), _ld(rr, 7), _ld(rr, 8))
    origin = (_ld(root, 0), _ld(root, 1), _ld(root, 2))
    hv = _ld(h, 0)
    for s in range(2):
        sg = SIGN[s]
        a0 = q_mul(q_splat(-sg), _ld(q, 7 * s))
        a1 = q_neg(_ld(q, 7 * s + 1))
        a2 = q_mul(q_splat(sg), _ld(q, 7 * s + 2))
        a3 = _ld(q, 7 * s + 3)
        a4 = q_neg(_ld(q, 7 * s + 4))
        a5 = q_neg(_ld(q, 7 * s + 5))
        a6 = q_mul(q_splat(-sg), _ld(q, 7 * s + 6))
        c0, s0 = q_cos(a0), q_sin(a0)
        c1, s1 = q_cos(a1), q_sin(a1)
        c2, s2 = q_cos(a2), q_sin(a2)
        c3, s3 = q_cos(a3), q_sin(a3)
        c4, s4 = q_cos(a4), q_sin(a4)
        c5, s5 = q_cos(a5), q_sin(a5)
        c6, s6 = q_cos(a6), q_sin(a6)
        r_add = _turn_x_lanes(r_root, c0, s0)
        r_flex = _turn_y_lanes(r_add, c1, s1)
        r_up = _turn_z_lanes(r_flex, c2, s2)
        r_knee = _turn_y_lanes(r_up, c3, s3)
        r_mid = _turn_y_lanes(r_knee, c4, s4)
        r_foot = _turn_x_lanes(r_mid, c6, s6)
        r_toe = _turn_y_lanes(r_foot, c5, s5)
        if trig is not None:
            t = 14 * s
            _st(trig, t, c0)
            _st(trig, t + 1, s0)
            _st(trig, t + 2, c1)
            _st(trig, t + 3, s1)
            _st(trig, t + 4, c2)
            _st(trig, t + 5, s2)
            _st(trig, t + 6, c3)
            _st(trig, t + 7, s3)
            _st(trig, t + 8, c4)
            _st(trig, t + 9, s4)
            _st(trig, t + 10, c5)
            _st(trig, t + 11, s5)
            _st(trig, t + 12, c6)
            _st(trig, t + 13, s6)
        hip = _place_lanes(origin, r_root, geo[0, s], hv)
        knee = _place_lanes(hip, r_up, geo[1, s], hv)
        ankle = _place_lanes(knee, r_knee, geo[2, s], hv)
        toe = _place_lanes(ankle, r_foot, geo[3, s], hv)
        b = 12 * s
        _st_point(sites, b, _place_lanes(ankle, r_foot, geo[4, s], hv))
        _st_point(sites, b + 3, _place_lanes(ankle, r_foot, geo[5, s], hv))
        _st_point(sites, b + 6, toe)
        _st_point(sites, b + 9, _place_lanes(toe, r_toe, geo[6, s], hv))
        if sites_only:
            continue
        p = 21 * s
        _st_point(pivots, p, hip)
        _st_point(pivots, p + 3, hip)
        _st_point(pivots, p + 6, hip)
        _st_point(pivots, p + 9, knee)
        _st_point(pivots, p + 12, ankle)
        _st_point(pivots, p + 15, toe)
        _st_point(pivots, p + 18, ankle)
        f = 9 * s
        _st_column(frames, f, r_foot, 0, 1.0)
        _st_column(frames, f + 3, r_toe, 0, 1.0)
        _st_column(frames, f + 6, r_foot, 1, 1.0)
        _st_column(axes, p, r_root, 0, -sg)
        _st_column(axes, p + 3, r_add, 1, -1.0)
        _st_column(axes, p + 6, r_up, 2, sg)
        _st_column(axes, p + 9, r_up, 1, 1.0)
        _st_column(axes, p + 12, r_knee, 1, -1.0)
        _st_column(axes, p + 15, r_foot, 1, -1.0)
        _st_column(axes, p + 18, r_foot, 0, -sg)


@_jit
def _errors_lanes(sites: FloatArray, frames: FloatArray, point: FloatArray, site_w: FloatArray,
                  lateral: FloatArray, foot: FloatArray, err: FloatArray) -> None:
    """:func:`_errors_row` of four lanes: ``point``, ``site_w`` (2, 4, 3, LANES),
    ``lateral`` (2, 3, LANES), ``foot`` (2, 6, LANES); writes ``err`` (2, 19, LANES)."""
    for s in range(2):
        for k in range(4):
            for c in range(3):
                i = 12 * s + 3 * k + c
                _st(err, N_ROWS * s + 3 * k + c, q_sub(_ld(point, i), _ld(sites, i)))
            _st(err, N_ROWS * s + 12 + k,
                q_sub(_ld(site_w, 12 * s + 3 * k + 1), _ld(sites, 12 * s + 3 * k + 2)))
        blend = _ld(foot, 6 * s + 3)
        held = q_splat(0.0)
        for c in range(3):
            f0 = _ld(frames, 9 * s + c)
            f1 = _ld(frames, 9 * s + 3 + c)
            held = q_add(held, q_mul(q_add(f0, q_mul(blend, q_sub(f1, f0))),
                                     _ld(lateral, 3 * s + c)))
        _st(err, N_ROWS * s + 16, q_sub(_ld(foot, 6 * s), _ld(frames, 9 * s + 2)))
        _st(err, N_ROWS * s + 17, q_neg(held))
        _st(err, N_ROWS * s + 18, q_sub(_ld(foot, 6 * s + 4), _ld(frames, 9 * s + 8)))


@_jit
def _weights_lanes(site_w: FloatArray, foot: FloatArray, active: FloatArray, w: FloatArray
                   ) -> None:
    """:func:`_weights_row` of four lanes: writes ``w`` (2, 19, LANES)."""
    for s in range(2):
        on = _ld(active, s)
        for k in range(4):
            point_w = q_mul(_ld(site_w, 12 * s + 3 * k), on)
            for c in range(3):
                _st(w, N_ROWS * s + 3 * k + c, point_w)
            _st(w, N_ROWS * s + 12 + k, q_mul(_ld(site_w, 12 * s + 3 * k + 2), on))
        _st(w, N_ROWS * s + 16, q_mul(_ld(foot, 6 * s + 1), on))
        _st(w, N_ROWS * s + 17, q_mul(_ld(foot, 6 * s + 2), on))
        _st(w, N_ROWS * s + 18, q_mul(_ld(foot, 6 * s + 5), on))


@_jit
def _jacobian_lanes(sites: FloatArray, frames: FloatArray, axes: FloatArray, pivots: FloatArray,
                    lateral: FloatArray, foot: FloatArray, jac: FloatArray, w: FloatArray
                    ) -> None:
    """:func:`jacobian_row` with the weights of four lanes: writes ``jac`` (2, 19, 8, LANES);
    a lane whose yaw row weighs 0 has that row's rates +0."""
    zero = q_splat(0.0)
    one = q_splat(1.0)
    for s in range(2):
        blend = _ld(foot, 6 * s + 3)
        lx, ly, lz = _ld(lateral, 3 * s), _ld(lateral, 3 * s + 1), _ld(lateral, 3 * s + 2)
        yaw_w = _ld(w, N_ROWS * s + 17)
        f0 = (_ld(frames, 9 * s), _ld(frames, 9 * s + 1), _ld(frames, 9 * s + 2))
        f1 = (_ld(frames, 9 * s + 3), _ld(frames, 9 * s + 4), _ld(frames, 9 * s + 5))
        f2 = (_ld(frames, 9 * s + 6), _ld(frames, 9 * s + 7), _ld(frames, 9 * s + 8))
        base = N_ROWS * (N_Q + 1) * s
        for j in range(N_Q):
            a = 21 * s + 3 * j
            ax, ay, az = _ld(axes, a), _ld(axes, a + 1), _ld(axes, a + 2)
            px, py, pz = _ld(pivots, a), _ld(pivots, a + 1), _ld(pivots, a + 2)
            for k in range(4):
                if j == TOE and k < 3:
                    dx = dy = dz = zero
                else:
                    i = 12 * s + 3 * k
                    rx = q_sub(_ld(sites, i), px)
                    ry = q_sub(_ld(sites, i + 1), py)
                    rz = q_sub(_ld(sites, i + 2), pz)
                    dx = q_sub(q_mul(ay, rz), q_mul(az, ry))
                    dy = q_sub(q_mul(az, rx), q_mul(ax, rz))
                    dz = q_sub(q_mul(ax, ry), q_mul(ay, rx))
                _st(jac, base + 3 * k * 8 + j, dx)
                _st(jac, base + (3 * k + 1) * 8 + j, dy)
                _st(jac, base + (3 * k + 2) * 8 + j, dz)
                _st(jac, base + (12 + k) * 8 + j, dz)
            if j == TOE:
                fz = side_z = fx = fy = zero
            else:
                fz = q_sub(q_mul(ax, f0[1]), q_mul(ay, f0[0]))
                side_z = q_sub(q_mul(ax, f2[1]), q_mul(ay, f2[0]))
                fx = q_sub(q_mul(ay, f0[2]), q_mul(az, f0[1]))
                fy = q_sub(q_mul(az, f0[0]), q_mul(ax, f0[2]))
            _st(jac, base + 16 * 8 + j, fz)
            _st(jac, base + 18 * 8 + j, side_z)
            tx = q_sub(q_mul(ay, f1[2]), q_mul(az, f1[1]))
            ty = q_sub(q_mul(az, f1[0]), q_mul(ax, f1[2]))
            tz = q_sub(q_mul(ax, f1[1]), q_mul(ay, f1[0]))
            yaw = q_add(q_add(q_mul(q_add(fx, q_mul(blend, q_sub(tx, fx))), lx),
                              q_mul(q_add(fy, q_mul(blend, q_sub(ty, fy))), ly)),
                        q_mul(q_add(fz, q_mul(blend, q_sub(tz, fz))), lz))
            _st(jac, base + 17 * 8 + j, q_where_weighed(yaw_w, yaw))
        for r in range(N_ROWS):
            _st(jac, base + r * 8 + N_Q, zero)
        for k in range(4):
            _st(jac, base + (3 * k + 2) * 8 + N_Q, one)
            _st(jac, base + (12 + k) * 8 + N_Q, one)


@_jit
def _leg_system_lanes(jac: FloatArray, w: FloatArray, err: FloatArray, q_coach: FloatArray,
                      q: FloatArray, stiffness: FloatArray, lam2: float, scale: float,
                      attraction: float, m: FloatArray) -> None:
    """:func:`_leg_system` (without dz's row) of one leg of four lanes: ``jac`` (19, 8,
    LANES), ``w`` and ``err`` (19, LANES), ``q_coach`` and ``q`` (7, LANES); writes ``m``
    (8, 9, LANES)."""
    for d in range(N_DENSE):
        col = DENSE[d]
        a0 = a1 = a2 = a3 = a4 = a5 = a6 = q_splat(0.0)
        for r in range(N_ROWS):
            wr = _ld(w, r)
            if not q_any_weighed(wr):
                continue
            wk = q_mul(_ld(jac, r * 8 + col), wr)
            a0 = q_add_weighed(a0, wk, _ld(jac, r * 8), wr)
            a1 = q_add_weighed(a1, wk, _ld(jac, r * 8 + 1), wr)
            a2 = q_add_weighed(a2, wk, _ld(jac, r * 8 + 2), wr)
            a3 = q_add_weighed(a3, wk, _ld(jac, r * 8 + 3), wr)
            a4 = q_add_weighed(a4, wk, _ld(jac, r * 8 + 4), wr)
            a5 = q_add_weighed(a5, wk, _ld(jac, r * 8 + 6), wr)
            a6 = q_add_weighed(a6, wk, _ld(err, r), wr)
        i = d if d < TOE else d + 1
        _st(m, i * 9, a0)
        _st(m, i * 9 + 1, a1)
        _st(m, i * 9 + 2, a2)
        _st(m, i * 9 + 3, a3)
        _st(m, i * 9 + 4, a4)
        _st(m, i * 9 + 6, a5)
        _st(m, i * 9 + N_Q + 1, a6)
    _sparse_column_lanes(jac, w, err, TOE, TOE_ROWS, m, True)
    _sparse_column_lanes(jac, w, err, N_Q, DZ_ROWS, m, False)
    pull = q_splat(attraction)
    for i in range(N_Q):
        reg = q_splat(stiffness[i] * lam2 * scale)
        _st(m, i * 9 + i, q_add(_ld(m, i * 9 + i), reg))
        _st(m, i * 9 + N_Q + 1, q_add(_ld(m, i * 9 + N_Q + 1),
                                      q_mul(q_mul(reg, q_sub(_ld(q_coach, i), _ld(q, i))), pull)))


@_jit
def _sparse_column_lanes(jac: FloatArray, w: FloatArray, err: FloatArray, col: int,
                         nonzero: tuple[int, ...], m: FloatArray, own_row: bool) -> None:
    """:func:`_sparse_column` of four lanes."""
    d0 = d1 = d2 = d3 = d4 = d6 = q_splat(0.0)
    a0 = a1 = a2 = a3 = a4 = a5 = a6 = a7 = a8 = q_splat(0.0)
    for r in nonzero:
        wr = _ld(w, r)
        if not q_any_weighed(wr):
            continue
        jc = _ld(jac, r * 8 + col)
        j0, j1, j2, j3 = _ld(jac, r * 8), _ld(jac, r * 8 + 1), _ld(jac, r * 8 + 2), _ld(
            jac, r * 8 + 3)
        j4, j5, j6, j7 = _ld(jac, r * 8 + 4), _ld(jac, r * 8 + 5), _ld(jac, r * 8 + 6), _ld(
            jac, r * 8 + 7)
        d0 = q_add_weighed(d0, q_mul(j0, wr), jc, wr)
        d1 = q_add_weighed(d1, q_mul(j1, wr), jc, wr)
        d2 = q_add_weighed(d2, q_mul(j2, wr), jc, wr)
        d3 = q_add_weighed(d3, q_mul(j3, wr), jc, wr)
        d4 = q_add_weighed(d4, q_mul(j4, wr), jc, wr)
        d6 = q_add_weighed(d6, q_mul(j6, wr), jc, wr)
        wc = q_mul(jc, wr)
        if own_row:
            a0 = q_add_weighed(a0, wc, j0, wr)
            a1 = q_add_weighed(a1, wc, j1, wr)
            a2 = q_add_weighed(a2, wc, j2, wr)
            a3 = q_add_weighed(a3, wc, j3, wr)
            a4 = q_add_weighed(a4, wc, j4, wr)
            a5 = q_add_weighed(a5, wc, j5, wr)
            a6 = q_add_weighed(a6, wc, j6, wr)
        a7 = q_add_weighed(a7, wc, j7, wr)
        a8 = q_add_weighed(a8, wc, _ld(err, r), wr)
    _st(m, col, d0)
    _st(m, 9 + col, d1)
    _st(m, 18 + col, d2)
    _st(m, 27 + col, d3)
    _st(m, 36 + col, d4)
    _st(m, 54 + col, d6)
    if own_row:
        _st(m, col * 9, a0)
        _st(m, col * 9 + 1, a1)
        _st(m, col * 9 + 2, a2)
        _st(m, col * 9 + 3, a3)
        _st(m, col * 9 + 4, a4)
        _st(m, col * 9 + 5, a5)
        _st(m, col * 9 + 6, a6)
    _st(m, col * 9 + N_Q, a7)
    _st(m, col * 9 + N_Q + 1, a8)


@_jit
def _eliminate_lanes(m: FloatArray) -> None:
    """:func:`_eliminate` of four lanes (``m`` (8, 9, LANES))."""
    for k in range(N_Q):
        inv = _ld(m, k * 9 + k)
        f0, f1, f2, f3 = _ld(m, k), _ld(m, 9 + k), _ld(m, 18 + k), _ld(m, 27 + k)
        f4, f5, f6 = _ld(m, 36 + k), _ld(m, 45 + k), _ld(m, 54 + k)
        for j in range(k + 1, N_Q + 2):
            pj = q_div(_ld(m, k * 9 + j), inv)
            _st(m, k * 9 + j, pj)
            if k != 0:
                _st(m, j, q_sub(_ld(m, j), q_mul(f0, pj)))
            if k != 1:
                _st(m, 9 + j, q_sub(_ld(m, 9 + j), q_mul(f1, pj)))
            if k != 2:
                _st(m, 18 + j, q_sub(_ld(m, 18 + j), q_mul(f2, pj)))
            if k != 3:
                _st(m, 27 + j, q_sub(_ld(m, 27 + j), q_mul(f3, pj)))
            if k != 4:
                _st(m, 36 + j, q_sub(_ld(m, 36 + j), q_mul(f4, pj)))
            if k != 5:
                _st(m, 45 + j, q_sub(_ld(m, 45 + j), q_mul(f5, pj)))
            if k != 6:
                _st(m, 54 + j, q_sub(_ld(m, 54 + j), q_mul(f6, pj)))


@_jit
def _schur_lanes(m: FloatArray, lam2_dz: float, z_z: Any) -> Any:
    """:func:`_schur` of four lanes (``m`` (2, 8, 9, LANES), ``z_z`` a quad): returns the
    pelvis unknowns."""
    damping = q_splat(lam2_dz)
    b_z = q_mul(damping, z_z)
    d = damping
    for s in range(2):
        b_z = q_add(b_z, _ld(m[s], N_Q * 9 + N_Q + 1))
        d = q_add(d, _ld(m[s], N_Q * 9 + N_Q))
    c_b = q_splat(0.0)
    c_c = q_splat(0.0)
    for s in range(2):
        ms = m[s]
        c = (_ld(ms, N_Q), _ld(ms, 9 + N_Q), _ld(ms, 18 + N_Q), _ld(ms, 27 + N_Q),
             _ld(ms, 36 + N_Q), _ld(ms, 45 + N_Q), _ld(ms, 54 + N_Q))
        _eliminate_lanes(ms)
        for i in range(N_Q):
            c_b = q_add(c_b, q_mul(c[i], _ld(ms, i * 9 + N_Q + 1)))
            c_c = q_add(c_c, q_mul(c[i], _ld(ms, i * 9 + N_Q)))
    return q_div(q_sub(b_z, c_b), q_sub(d, c_c))


@_jit
def _hold_knees_lanes(m: FloatArray, unsolved: FloatArray, x_z: FloatArray, held: FloatArray,
                      active: FloatArray, qn: FloatArray, limits: FloatArray, q_step: float,
                      lam2_dz: float, z_z: Any, bound: FloatArray, x_held: FloatArray) -> None:
    """:func:`_hold_knees` of four lanes: ``m`` as :func:`_schur_lanes` leaves it,
    ``unsolved`` its copy before (the legs' systems made again, the same bits), ``x_z``
    (LANES) the pelvis unknowns, updated; a lane with a knee to hold takes the system
    solved again. ``bound`` (2, LANES) and ``x_held`` (LANES) are scratch."""
    some = False
    for s in range(2):
        for lane in range(LANES):
            b = _knee_bound(m[s, :, :, lane], x_z[lane], held[s, lane] * active[s, lane],
                            qn[s, KNEE, lane], limits, q_step)
            bound[s, lane] = b
            if not math.isnan(b):
                some = True
                for j in range(N_Q + 2):
                    unsolved[s, KNEE, j, lane] = 0.0
                unsolved[s, KNEE, KNEE, lane] = 1.0
                unsolved[s, KNEE, N_Q + 1, lane] = b - qn[s, KNEE, lane]
    if not some:
        return
    _st(x_held, 0, _schur_lanes(unsolved, lam2_dz, z_z))
    for lane in range(LANES):
        if math.isnan(bound[0, lane]) and math.isnan(bound[1, lane]):
            continue
        x_z[lane] = x_held[lane]
        for s in range(2):
            for i in range(N_Q + 1):
                for j in range(N_Q + 2):
                    m[s, i, j, lane] = unsolved[s, i, j, lane]


LaneScratch = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                    FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                    FloatArray, FloatArray]
"""The scratch arrays of the solve of four lanes (:func:`_lane_scratch`)."""
LaneRows = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                 FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                 FloatArray, FloatArray]
"""Four walkers' rows of one frame in lanes (:func:`_lane_rows`)."""


@_jit
def _lane_scratch() -> LaneScratch:
    """The solve of four lanes' scratch (:func:`_solve_lanes`): the sites, frames, axes and
    pivots, the errors and weights (2, 19, LANES), the Jacobian, the legs' systems and their
    copy before the solve (2, 8, 9, LANES), the lifted root, the pelvis unknowns and offsets,
    the knees' bounds and the held solve's unknowns."""
    return (np.empty((2, 4, 3, LANES)), np.empty((2, 3, 3, LANES)),
            np.empty((2, N_Q, 3, LANES)), np.empty((2, N_Q, 3, LANES)),
            np.empty((2, N_ROWS, LANES)), np.empty((2, N_ROWS, LANES)),
            np.empty((2, N_ROWS, N_Q + 1, LANES)), np.empty((2, N_Q + 1, N_Q + 2, LANES)),
            np.empty((2, N_Q + 1, N_Q + 2, LANES)), np.empty((3, LANES)), np.empty(LANES),
            np.empty(LANES), np.empty((2, LANES)), np.empty(LANES))


@_jit
def _lane_rows() -> LaneRows:
    """Four walkers' rows in lanes: root (3), root_rot (9), height, the coach's legs (2, 7),
    the start legs (2, 7), dz_start, active (2), point and site_w (2, 4, 3), lateral (2, 3),
    foot (2, 6), the held knees (2), the solved legs (2, 7) and their trig (2, 7, 2); each
    with a last axis of LANES."""
    return (np.empty((3, LANES)), np.empty((9, LANES)), np.empty(LANES),
            np.empty((2, N_Q, LANES)), np.empty((2, N_Q, LANES)), np.empty(LANES),
            np.empty((2, LANES)), np.empty((2, 4, 3, LANES)), np.empty((2, 4, 3, LANES)),
            np.empty((2, 3, LANES)), np.empty((2, 6, LANES)), np.empty((2, LANES)),
            np.empty((2, N_Q, LANES)), np.empty((2, N_Q, 2, LANES)))


@_jit
def _borrowed_lane_rows(t: LaneRows) -> LaneRows:
    """The arrays of ``t`` (:func:`_lane_rows`), each borrowed
    (:func:`freewalk.model.fk_kernel.borrowed`)."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13 = t
    return (borrowed(a0), borrowed(a1), borrowed(a2), borrowed(a3), borrowed(a4),
            borrowed(a5), borrowed(a6), borrowed(a7), borrowed(a8), borrowed(a9),
            borrowed(a10), borrowed(a11), borrowed(a12), borrowed(a13))


@_jit
def _borrowed_lane_scratch(t: LaneScratch) -> LaneScratch:
    """The arrays of ``t`` (:func:`_lane_scratch`), each borrowed."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13 = t
    return (borrowed(a0), borrowed(a1), borrowed(a2), borrowed(a3), borrowed(a4),
            borrowed(a5), borrowed(a6), borrowed(a7), borrowed(a8), borrowed(a9),
            borrowed(a10), borrowed(a11), borrowed(a12), borrowed(a13))


@_jit
def _solve_lanes(geo: FloatArray, rows: LaneRows, limits: FloatArray, stiffness: FloatArray,
                 iterations: int, params: FloatArray, work: LaneScratch) -> None:
    """:func:`_solve_row` of four walkers in lanes (``rows``, :func:`_lane_rows`: their
    solved legs and trig written there, the pelvis offsets left in ``work``'s 12th array and
    the final sites in its first), ``iterations`` each, with the trig and the knees held
    where ``rows``' held is nonzero."""
    root, rr, h, q_coach, q_start, dz_start, active, point, site_w, lateral, foot, held, qn, \
        trig = rows
    sites, frames, axes, pivots, err, w, jac, m, unsolved, lifted, x_z, dzn, bound, \
        x_held = work
    polish = int(params[1])
    polish_damping = params[2]
    lam2 = params[3] * params[3]
    attraction = params[4]
    allow_pelvis = params[5] > 0.0
    q_step = params[7]
    for s in range(2):
        for i in range(N_Q):
            _st(qn, N_Q * s + i, q_clip(_ld(q_start, N_Q * s + i), q_splat(limits[i, 0]),
                                        q_splat(limits[i, 1])))
    _st(dzn, 0, _ld(dz_start, 0))
    reg_scale = 1.0
    lam2_dz = PELVIS_DAMPING * lam2 if allow_pelvis else PELVIS_LOCKED
    _weights_lanes(site_w, foot, active, w)
    hold = False
    for s in range(2):
        for lane in range(LANES):
            hold = hold or held[s, lane] != 0.0
    step_hi, step_lo = q_splat(q_step), q_splat(-q_step)
    for it in range(iterations):
        if it == iterations - polish:
            attraction, reg_scale, lam2_dz = 0.0, polish_damping, lam2_dz * polish_damping
        dz = _lifted_lanes(root, dzn, lifted)
        _fk_lanes(geo, lifted, rr, qn, h, sites, frames, axes, pivots)
        _errors_lanes(sites, frames, point, site_w, lateral, foot, err)
        _jacobian_lanes(sites, frames, axes, pivots, lateral, foot, jac, w)
        for s in range(2):
            _leg_system_lanes(jac[s], w[s], err[s], q_coach[s], qn[s], stiffness, lam2,
                              reg_scale, attraction, m[s])
        z_z = q_mul(q_div(q_neg(dz), _ld(h, 0)), q_splat(attraction))
        if hold:
            unsolved[:] = m
        _st(x_z, 0, _schur_lanes(m, lam2_dz, z_z))
        if hold:
            _hold_knees_lanes(m, unsolved, x_z, held, active, qn, limits, q_step, lam2_dz,
                              z_z, bound, x_held)
        xz = _ld(x_z, 0)
        for s in range(2):
            on = _ld(active, s)
            ms = m[s]
            for i in range(N_Q):
                step = q_clip(q_sub(_ld(ms, i * 9 + N_Q + 1), q_mul(_ld(ms, i * 9 + N_Q), xz)),
                              step_lo, step_hi)
                _st(qn, N_Q * s + i, q_clip(q_add(_ld(qn, N_Q * s + i), q_mul(step, on)),
                                            q_splat(limits[i, 0]), q_splat(limits[i, 1])))
        if allow_pelvis:
            bound_dz = q_mul(q_splat(params[6]), _ld(h, 0))
            _st(dzn, 0, q_clip(q_add(dz, q_clip(xz, q_splat(-params[8]), q_splat(params[8]))),
                               q_neg(bound_dz), bound_dz))
    _lifted_lanes(root, dzn, lifted)
    _fk_lanes(geo, lifted, rr, qn, h, sites, frames, axes, pivots, trig, True)


@_jit
def _lifted_lanes(root: FloatArray, dzn: FloatArray, lifted: FloatArray) -> Any:
    """``lifted`` (3, LANES) = the root raised by the pelvis offsets ``dzn``; returns them."""
    dz = _ld(dzn, 0)
    _st(lifted, 0, _ld(root, 0))
    _st(lifted, 1, _ld(root, 1))
    _st(lifted, 2, q_add(_ld(root, 2), dz))
    return dz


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
def _frames_lanes_block(lo: int, hi: int, frames: int, geo: FloatArray, root: FloatArray,
                  root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
                  q_prev: FloatArray, dz_start: FloatArray, active: FloatArray,
                  point: FloatArray, site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                  contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                  params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                  trig: FloatArray, scratch: Scratch) -> None:
    """:func:`_frames_block`'s solves (the same arguments, outputs and bits), four walkers in
    a row whose start legs are all finite solved together in lanes (:func:`_frames_lanes`),
    the others one by one by :func:`_frames_block` itself, the row kernel, which a Walker's
    and a small crowd's solve call directly
    (:func:`freewalk.walking.planned_solve_kernel.planned_solve`)."""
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
    held = np.empty(2)
    if hi - lo < LANES:
        _frames_block(lo, hi, frames, geo, root, root_rot, height, q_coach, q_prev, dz_start,
                      active, point, site_w, lateral, foot, contact, limits, stiffness, params,
                      q, dz, miss, trig, scratch)
        return
    lanes = _lane_rows()
    lane_work = _lane_scratch()
    b = lo
    while b < hi:
        if b + LANES <= hi and _warm_lanes(q_prev, b):
            _frames_lanes(b, frames, geo, root, root_rot, height, q_coach, q_prev, dz_start,
                          active, point, site_w, lateral, foot, contact, limits, stiffness,
                          params, q, dz, miss, trig, work, held, lanes, lane_work)
            b += LANES
        else:
            _frames_block(b, b + 1, frames, geo, root, root_rot, height, q_coach, q_prev,
                          dz_start, active, point, site_w, lateral, foot, contact, limits,
                          stiffness, params, q, dz, miss, trig, scratch)
            b += 1


@_jit
def _warm_lanes(q_prev: FloatArray, b: int) -> bool:
    """Whether the walkers ``b`` to ``b + LANES`` all start from finite legs."""
    for k in range(b, b + LANES):
        for s in range(2):
            for i in range(N_Q):
                if not math.isfinite(q_prev[k, s, i]):
                    return False
    return True


@_jit
def _retried(n: int, dzn: float, worst: float, geo: FloatArray, root: FloatArray,
             root_rot: FloatArray, height: FloatArray, q_coach: FloatArray, active: FloatArray,
             point: FloatArray, site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
             contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
             params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
             trig: FloatArray, work: Scratch, held: FloatArray) -> None:
    """Row ``n``'s solve ended with its legs in ``q[n]``, its pelvis offset ``dzn`` and its
    feet in contact ``worst`` from their targets: where that is more than the retry's miss,
    solved again from there (``held`` the knees held), one row; writes ``dz[n]`` and
    ``miss[n]``."""
    if worst > params[10]:
        start = work[12]
        for s in range(2):
            for i in range(N_Q):
                start[s, i] = q[n, s, i]
        dzn = _solve_row(geo, root[n], root_rot[n], height[n], q_coach[n], start, dzn,
                         active[n], point[n], site_w[n], lateral[n], foot[n], limits,
                         stiffness, int(params[11]), params, q[n], work, held, trig[n])
        worst = _contact_miss(work[0], point[n], contact[n])
    dz[n] = dzn
    miss[n] = worst


@_jit
def _frames_lanes(b: int, frames: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                  height: FloatArray, q_coach: FloatArray, q_prev: FloatArray,
                  dz_start: FloatArray, active: FloatArray, point: FloatArray,
                  site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                  contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                  params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                  trig: FloatArray, work: Scratch, held: FloatArray, lanes: LaneRows,
                  lane_work: LaneScratch) -> None:
    """The frames of the four warm walkers ``b`` to ``b + LANES`` together: each
    frame their rows gathered into ``lanes`` (:func:`_lane_rows`), solved in lanes
    (:func:`_solve_lanes`) and written back, a walker whose feet miss their targets solved
    again alone (:func:`_retried`). ``lanes`` and ``lane_work`` are borrowed (the caller's:
    the calls and views below count no references)."""
    walkers = q_prev.shape[0]
    hold_swing = params[12]
    lanes, lane_work = _borrowed_lane_rows(lanes), _borrowed_lane_scratch(lane_work)
    for f in range(frames):
        for lane in range(LANES):
            n = f * walkers + b + lane
            start = q_prev[b + lane] if f == 0 else q[n - walkers]
            _gather_lane(lane, n, start, hold_swing, root, root_rot, height, q_coach,
                         dz_start, active, point, site_w, lateral, foot, contact, lanes)
        _solve_lanes(geo, lanes, limits, stiffness, int(params[0]), params, lane_work)
        solved, solved_trig, sites, dzn = lanes[12], lanes[13], lane_work[0], lane_work[11]
        for lane in range(LANES):
            n = f * walkers + b + lane
            for s in range(2):
                for i in range(N_Q):
                    q[n, s, i] = solved[s, i, lane]
                    trig[n, s, i, 0] = solved_trig[s, i, 0, lane]
                    trig[n, s, i, 1] = solved_trig[s, i, 1, lane]
                held[s] = lanes[11][s, lane]
            _retried(n, dzn[lane], _contact_miss(sites[:, :, :, lane], point[n], contact[n]),
                     geo, root, root_rot, height, q_coach, active, point, site_w, lateral,
                     foot, contact, limits, stiffness, params, q, dz, miss, trig, work, held)


@_jit
def _gather_lane(lane: int, n: int, start: FloatArray, hold_swing: float, root: FloatArray,
                 root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
                 dz_start: FloatArray, active: FloatArray, point: FloatArray,
                 site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                 contact: FloatArray, lanes: LaneRows) -> None:
    """Row ``n``'s arrays (its start legs ``start`` (2, 7)) into lane ``lane`` of ``lanes``."""
    l_root, l_rot, l_h, l_coach, l_start, l_dz, l_on, l_point, l_site_w, l_lateral, l_foot, \
        l_held = lanes[:12]
    for i in range(3):
        l_root[i, lane] = root[n, i]
        for j in range(3):
            l_rot[3 * i + j, lane] = root_rot[n, i, j]
    l_h[lane] = height[n]
    l_dz[lane] = dz_start[n]
    for s in range(2):
        l_on[s, lane] = active[n, s]
        l_held[s, lane] = (1.0 - contact[n, s]) * hold_swing
        for i in range(N_Q):
            l_coach[s, i, lane] = q_coach[n, s, i]
            l_start[s, i, lane] = start[s, i]
        for k in range(4):
            for c in range(3):
                l_point[s, k, c, lane] = point[n, s, k, c]
                l_site_w[s, k, c, lane] = site_w[n, s, k, c]
        for c in range(3):
            l_lateral[s, c, lane] = lateral[n, s, c]
        for c in range(6):
            l_foot[s, c, lane] = foot[n, s, c]


@_jit
def _frames_serial(frames: int, geo: FloatArray, root: FloatArray, root_rot: FloatArray,
                   height: FloatArray, q_coach: FloatArray, q_prev: FloatArray,
                   dz_start: FloatArray, active: FloatArray, point: FloatArray,
                   site_w: FloatArray, lateral: FloatArray, foot: FloatArray,
                   contact: FloatArray, limits: FloatArray, stiffness: FloatArray,
                   params: FloatArray, q: FloatArray, dz: FloatArray, miss: FloatArray,
                   trig: FloatArray) -> None:
    _frames_lanes_block(0, q_prev.shape[0], frames, geo, root, root_rot, height, q_coach,
                        q_prev, dz_start, active, point, site_w, lateral, foot, contact, limits,
                        stiffness, params, q, dz, miss, trig, _scratch())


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
        _frames_lanes_block(lo, hi, frames, geo, root, root_rot, height, q_coach, q_prev,
                            dz_start, active, point, site_w, lateral, foot, contact, limits,
                            stiffness, params, q, dz, miss, trig, _scratch())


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
