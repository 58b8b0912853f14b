"""Compiled (numba) kernels of the local joint rotations (:mod:`freewalk.model.pose`), one batch row
at a time: the pelvis, the trunk, the arms, the coach legs (5.1 C) and the legs' rotations
from their joint angles. :mod:`freewalk.model.pose` holds the mapping's documentation and the typed
entry points and imports this module on first use. Each entry point here runs its rows
serially or split between threads in blocks, each block with its own scratch
(:func:`freewalk.threads.run`, the same result either way).

Layouts (float64, C-contiguous; N rows): trajectories ``traj`` (N, 19) in the column order of
:mod:`freewalk.model.trajectories.kernel` (degrees and leg lengths, the paper's signs); leg angles
``q`` (N, 2, 7) radians in the order of :data:`freewalk.walking.ik.DOFS`; local rotations ``local``
(N, 21, 3, 3) in the order of :data:`freewalk.model.skeleton.JOINTS`.
"""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.compiled import jit, parallel_jit
from freewalk.model.fk_kernel import borrowed, joint_into, place_row, placed_site_row
from freewalk.model.lanes import (
    asin4,
    asin_q,
    atan2_4,
    atan2_q,
    clamp_unit,
    cos_q,
    cos_sin4,
    lane_of,
    quad,
    sin_q,
    spread,
)
from freewalk.threads import run

# trajectory columns (freewalk.model.trajectories.kernel)
TILT, LIST, TORSION, THORAX = 3, 4, 5, 6
HIP, KNEE, ANKLE, TOE, SHOULDER, ELBOW = 7, 9, 11, 13, 15, 17
# joints (freewalk.model.skeleton.JOINTS)
HIPS, SPINE, CHEST, NECK = 0, 1, 2, 3
ARM = (6, 10)
FOREARM = (7, 11)
UPLEG, LEG, FOOT, TOEBASE = (13, 17), (14, 18), (15, 19), (16, 20)
SIGN = (1.0, -1.0)
"""+1 left, -1 right."""
PARALLEL_ROWS = 1024
"""Rows from which the parallel kernels here pay: a row of local rotations costs about
0.3 us; two threads were slower than one at 256 rows and 1.26 times faster at 1,024
(docs/performance.md, "Threads"; as :data:`freewalk.model.fk_kernel.PARALLEL_ROWS`)."""


@jit
def set_axis_cs(axis: int, c: float, s: float, out: FloatArray) -> None:
    """``out`` (3, 3) = the rotation about coordinate ``axis`` by the angle whose cosine is
    ``c`` and sine ``s`` (:func:`freewalk.model.rotations.axis_rotation`; the sines and
    cosines computed four at a time, :mod:`freewalk.model.lanes`, or once where two
    rotations share them)."""
    u, v = (axis + 1) % 3, (axis + 2) % 3
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    out[axis, axis] = 1.0
    out[u, u] = c
    out[v, v] = c
    out[u, v] = -s
    out[v, u] = s


@jit
def turn_by_cs(m: FloatArray, axis: int, c: float, s: float, scratch: FloatArray) -> None:
    """``m`` = m @ R_axis(angle) in place given the angle's cosine ``c`` and sine ``s``:
    column ``axis`` is kept, the other two turn."""
    u, v = (axis + 1) % 3, (axis + 2) % 3
    for i in range(3):
        scratch[i] = m[i, u]
        m[i, u] = scratch[i] * c + m[i, v] * s
        m[i, v] = m[i, v] * c - scratch[i] * s


Row = tuple[float, float, float]
Rows = tuple[Row, Row, Row]
"""A 3 x 3 matrix held as its three rows (values in registers, not an array in memory)."""


@jit
def turned_row(x: float, y: float, z: float, axis: int, c: float, s: float) -> Row:
    """Row (x, y, z) of m @ R_axis(angle) given the angle's cosine ``c`` and sine ``s``: the
    entry of column ``axis`` kept, column u = axis + 1 (mod 3) a c + b s and column v =
    axis + 2 (mod 3) b c - a s, a and b the row's entries u and v (:func:`turn_by_cs`'s
    products and sums, in its order: the same bits)."""
    if axis == 0:
        return x, y * c + z * s, z * c - y * s
    if axis == 1:
        return x * c - z * s, y, z * c + x * s
    return x * c + y * s, y * c - x * s, z


@jit
def turned(m: Rows, axis: int, c: float, s: float) -> Rows:
    """m @ R_axis(angle) (:func:`turned_row` of each row): :func:`turn_by_cs` on a matrix
    held in registers, so that a chain of turns goes through no memory (whose stores and
    loads the compiler must keep in order, as it cannot tell the arrays apart)."""
    a, b, d = m
    return (turned_row(a[0], a[1], a[2], axis, c, s), turned_row(b[0], b[1], b[2], axis, c, s),
            turned_row(d[0], d[1], d[2], axis, c, s))


@jit
def axis_rows(axis: int, c: float, s: float) -> Rows:
    """R_axis(angle) given its cosine ``c`` and sine ``s`` as three rows (the entries
    :func:`set_axis_cs` writes: zero off the axis' plane, one on the axis, -s at (u, v) and
    s at (v, u))."""
    if axis == 0:
        return (1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c)
    if axis == 1:
        return (c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c)
    return (c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0)


@jit
def store_rows(m: Rows, out: FloatArray) -> None:
    """``out`` (3, 3) = m."""
    for i in range(3):
        row = m[i]
        out[i, 0], out[i, 1], out[i, 2] = row[0], row[1], row[2]


@jit
def dot_column(a: FloatArray, i: int, m: Rows, j: int) -> float:
    """(a^T m)[i, j]: column i of ``a`` (3, 3) dotted with column j of ``m``, the products
    summed in the order 0, 1, 2."""
    return float(a[0, i] * m[0][j] + a[1, i] * m[1][j] + a[2, i] * m[2][j])


@jit
def same_bits(a: float, b: float) -> bool:
    """``a`` and ``b`` the same number, the sign of a zero included (NaN never)."""
    return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)


@jit
def pelvis_into(row: FloatArray, out: FloatArray) -> tuple[float, float]:
    """``out`` = Rz(torsion) Rx(-list) Ry(-tilt) of trajectory row ``row`` (degrees), the
    turns in registers (:func:`turned`) and stored once, the three angles' cosines and sines
    in one call of the vector lanes (:func:`freewalk.model.lanes.cos_sin4`). Returns the
    cosine and sine of -tilt (radians), which the coach legs' thighs share
    (:func:`coach_from_pelvis`)."""
    (cz, cx, ct, _), (sz, sx, st, _) = cos_sin4(
        math.radians(row[TORSION]), math.radians(-row[LIST]), math.radians(-row[TILT]), 0.0)
    m = turned(axis_rows(2, cz, sz), 0, cx, sx)
    store_rows(turned(m, 1, ct, st), out)
    return ct, st


@jit
def same_pelvis(row: FloatArray, other: FloatArray) -> bool:
    """The pelvis angles (torsion, list, tilt) of trajectory rows ``row`` and ``other`` the
    same numbers, so that their pelvis rotations are the same (the unpersonified reference of
    a walker with a neutral personification)."""
    return (same_bits(row[TORSION], other[TORSION]) and same_bits(row[LIST], other[LIST])
            and same_bits(row[TILT], other[TILT]))


@jit
def _block(r: int, blocks: int, n: int) -> tuple[int, int]:
    """Rows [lo, hi) of block ``r`` when ``n`` rows are split into ``blocks`` blocks."""
    return r * n // blocks, (r + 1) * n // blocks


@jit
def coach_row(row: FloatArray, adduction: float, opening: float, turn: FloatArray,
              q: FloatArray, pelvis: FloatArray, thigh: FloatArray, held: FloatArray) -> None:
    """One row's coach legs q (2, 7) radians from its trajectories ``row``: the thigh held in
    the body frame as the tilted pelvis, then adduction ``adduction`` degrees towards the
    midline, hip flexion and the opening yaw s ``opening`` degrees + ``turn`` (2,) radians,
    taken relative to the pelvis and split as Rx(a) Ry(b) Rz(c)
    (:func:`freewalk.model.rotations.xyz_angles`) into adduction -s a, flexion -b and
    rotation s c; knee, ankle and toe flexion as they are; inversion 0. ``pelvis``,
    ``thigh`` (3, 3) are scratch (``pelvis`` holds the row's pelvis, :func:`pelvis_into`,
    after it); ``held`` (6,) the sines and cosines kept (:func:`held_cos_sin`)."""
    ct, st = pelvis_into(row, pelvis)
    coach_from_pelvis(row, pelvis, ct, st, adduction, opening, turn, q,
                      thigh.reshape((1, 3, 3)), False, held)


@jit
def coach_from_pelvis(row: FloatArray, pelvis: FloatArray, ct: float, st: float,
                      adduction: float, opening: float, turn: FloatArray, q: FloatArray,
                      uplegs: FloatArray, keep: bool, held: FloatArray) -> None:
    """:func:`coach_row` given the row's pelvis ``pelvis`` (3, 3) and the cosine ``ct`` and
    sine ``st`` of its -tilt (:func:`pelvis_into` returns them), so that a pass computing it
    once passes it on (:func:`local_from_pelvis`). The thighs share the tilt's and the
    adduction's sines and cosines (the right leg's adduction is the left's negated: the same
    cosine, the sine negated, as libm computes them, even and odd). With ``keep``, the
    thighs relative to the pelvis, pelvis^T thigh (the UpLeg joints' local rotations, which
    the angles q[k, :3] describe), go to ``uplegs`` (J, 3, 3) at the UpLeg joints (a local
    rotations' row, :func:`local_from_pelvis` then keeps them instead of building them
    again from the angles: three rotations of sines and cosines fewer a leg; the same
    rotation to about 1e-16).

    The adduction's and the left yaw's cosines and sines, angles that hold while a walker's
    gait and path do, are kept in ``held`` (6,) (:func:`held_cos_sin`: a crowd's row, kept
    from step to step, computed again only when an angle changes); the right yaw is the
    left's negated on a straight path (no turn): its cosine and sine then follow from
    them (even and odd, as the adduction's)."""
    ca, sa = held_cos_sin(held, 0, math.radians(-adduction))
    yaw0 = math.radians(opening) + turn[0]
    cy, sy = held_cos_sin(held, 1, yaw0)
    yaw1 = math.radians(SIGN[1] * opening) + turn[1]
    if same_bits(yaw1, -yaw0):
        cy1, sy1 = cy, -sy
    else:
        cy1, sy1 = math.cos(yaw1), math.sin(yaw1)
    # both hip flexions' cosines and sines in one call of the lanes
    cf, sf = cos_sin4(math.radians(-row[HIP]), math.radians(-row[HIP + 1]), 0.0, 0.0)
    l00, l01, l02, l12, l22 = thigh_entries(pelvis, ct, st, ca, SIGN[0] * sa, cf[0], sf[0],
                                            cy, sy, keep, uplegs, UPLEG[0])
    r00, r01, r02, r12, r22 = thigh_entries(pelvis, ct, st, ca, SIGN[1] * sa, cf[1], sf[1],
                                            cy1, sy1, keep, uplegs, UPLEG[1])
    # the split Rx(a) Ry(b) Rz(c) of both thighs: the four atan2 and two asin in the lanes
    a0, c0, a1, c1 = atan2_4(-l12, -l01, -r12, -r01, l22, l00, r22, r00)
    b0, b1, _, _ = asin4(min(max(l02, -1.0), 1.0), min(max(r02, -1.0), 1.0), 0.0, 0.0)
    leg_angles_into(q, 0, row, a0, b0, c0)
    leg_angles_into(q, 1, row, a1, b1, c1)


@jit
def thigh_entries(pelvis: FloatArray, ct: float, st: float, ca: float, sa: float, cf: float,
                  sf: float, cy: float, sy: float, keep: bool, uplegs: FloatArray, j: int
                  ) -> tuple[float, float, float, float, float]:
    """A thigh's rotation Rx(-tilt) Rx(-adduction) Ry(-flexion) Rz(yaw) given the angles'
    cosines and sines (the adduction's sine signed by the leg), relative to the pelvis,
    m = pelvis^T thigh: the entries m00, m01, m02, m12 and m22 that its split into angles
    reads (:func:`coach_from_pelvis`); with ``keep`` all of m to ``uplegs[j]``."""
    thigh = turned(axis_rows(1, ct, st), 0, ca, sa)
    thigh = turned(thigh, 1, cf, sf)
    thigh = turned(thigh, 2, cy, sy)
    if keep:
        for u in range(3):
            for v in range(3):
                uplegs[j, u, v] = dot_column(pelvis, u, thigh, v)
    return (dot_column(pelvis, 0, thigh, 0), dot_column(pelvis, 0, thigh, 1),
            dot_column(pelvis, 0, thigh, 2), dot_column(pelvis, 1, thigh, 2),
            dot_column(pelvis, 2, thigh, 2))


@jit
def leg_angles_into(q: FloatArray, k: int, row: FloatArray, a: float, b: float, c: float
                    ) -> None:
    """Leg ``k``'s angles q[k] (radians): the UpLeg's from its thigh's split (a, b, c), signed
    by the leg, then the knee, ankle and toe of ``row`` (degrees) and 0 for the toe's end."""
    upleg_angles_into(q, k, a, b, c)
    lower_angles_into(q, k, row)


@jit
def upleg_angles_into(q: FloatArray, k: int, a: float, b: float, c: float) -> None:
    """Leg ``k``'s UpLeg angles q[k, :3] (radians) from its thigh's split (a, b, c), signed
    by the leg."""
    s = SIGN[k]
    q[k, 0] = -s * a
    q[k, 1] = -b
    q[k, 2] = s * c


@jit
def lower_angles_into(q: FloatArray, k: int, row: FloatArray) -> None:
    """Leg ``k``'s knee, ankle and toe angles q[k, 3:6] (radians) of ``row`` (degrees), and 0
    for the toe's end q[k, 6]."""
    q[k, 3] = math.radians(row[KNEE + k])
    q[k, 4] = math.radians(row[ANKLE + k])
    q[k, 5] = math.radians(row[TOE + k])
    q[k, 6] = 0.0


@jit
def held_cos_sin(held: FloatArray, i: int, angle: float) -> tuple[float, float]:
    """The cosine and sine of ``angle`` (radians), kept in ``held`` (6,): entry ``i`` (0 or
    1) the angle they were computed at (NaN: none yet), entries 2 + 2 i and 3 + 2 i the
    cosine and sine; computed (and kept) where the angle is not that one, sign of a zero
    included, so that they are always those of ``angle``, bit for bit."""
    if same_bits(held[i], angle):
        return held[2 + 2 * i], held[3 + 2 * i]
    c, s = math.cos(angle), math.sin(angle)
    held[i], held[2 + 2 * i], held[3 + 2 * i] = angle, c, s
    return c, s


@jit
def _coach_block(lo: int, hi: int, traj: FloatArray, adduction: FloatArray,
                 opening: FloatArray, turn: FloatArray, q: FloatArray) -> None:
    """The coach legs q (N, 2, 7) radians of rows ``lo`` to ``hi`` (:func:`coach_row`)."""
    _coach_rows(lo, hi, traj, adduction, opening, turn, q, np.empty((2, 3, 3)),
                np.full(6, np.nan))


@jit
def _coach_rows(lo: int, hi: int, traj: FloatArray, adduction: FloatArray,
                opening: FloatArray, turn: FloatArray, q: FloatArray, mats: FloatArray,
                held: FloatArray) -> None:
    """:func:`_coach_block` with its scratch ``mats`` (2, 3, 3) and ``held`` (6,) (the
    block's kept sines and cosines, :func:`held_cos_sin`), every array borrowed
    (:func:`freewalk.model.fk_kernel.borrowed`: no reference counted a row)."""
    traj, adduction, opening, turn = borrowed(traj), borrowed(adduction), borrowed(
        opening), borrowed(turn)
    q, mats, held = borrowed(q), borrowed(mats), borrowed(held)
    pelvis, thigh = mats[0], mats[1]
    for r in range(lo, hi):
        coach_row(traj[r], adduction[r], opening[r], turn[r], q[r], pelvis, thigh, held)


@jit
def _coach_serial(traj: FloatArray, adduction: FloatArray, opening: FloatArray,
                  turn: FloatArray, q: FloatArray) -> None:
    _coach_block(0, traj.shape[0], traj, adduction, opening, turn, q)


@parallel_jit
def _coach_parallel(blocks: int, traj: FloatArray, adduction: FloatArray,
                    opening: FloatArray, turn: FloatArray, q: FloatArray) -> None:
    n = traj.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _coach_block(lo, hi, traj, adduction, opening, turn, q)


def coach_rows(traj: FloatArray, adduction: FloatArray, opening: FloatArray,
               turn: FloatArray, q: FloatArray) -> None:
    """The coach legs q (N, 2, 7) radians of every row (:func:`_coach_block`)."""
    run(_coach_serial, _coach_parallel, traj.shape[0], PARALLEL_ROWS,
        traj, adduction, opening, turn, q)


@jit
def legs_into(q: FloatArray, local: FloatArray, scratch: FloatArray, upleg: bool = True,
              trig: FloatArray | None = None) -> None:
    """One row's leg joints from q (2, 7) radians: UpLeg Rx(-s add) Ry(-flex) Rz(s rot)
    (not without ``upleg``: ``local`` holds them), Leg Ry(knee), Foot Ry(-ankle)
    Rx(-s inversion), ToeBase Ry(-toe). ``trig`` (2, 7, 2), where given, holds the cosine
    and sine of each of those angles (the IK solve's, :func:`freewalk.walking.ik_kernel.fk_row`:
    the same numbers), which are then not computed again; else they are computed four at a
    time in the vector lanes (:func:`leg_lanes`)."""
    if trig is None:
        cs, sn = leg_lanes(q, upleg)
    else:
        cs, sn = leg_held(trig)
    for k in range(2):
        s = SIGN[k]
        if upleg:
            up = local[UPLEG[k]]
            set_axis_cs(0, cs[LEG_LANE[0] + k], sn[LEG_LANE[0] + k], up)
            turn_by_cs(up, 1, cs[LEG_LANE[1] + k], sn[LEG_LANE[1] + k], scratch)
            turn_by_cs(up, 2, cs[LEG_LANE[2] + k], sn[LEG_LANE[2] + k], scratch)
        set_axis_cs(1, cs[LEG_LANE[3] + k], sn[LEG_LANE[3] + k], local[LEG[k]])
        foot = local[FOOT[k]]
        set_axis_cs(1, cs[LEG_LANE[4] + k], sn[LEG_LANE[4] + k], foot)
        if q[k, 6] != 0.0:
            # (no inversion, the coach's: Rx(0) leaves Ry(-ankle) as it is, bit for bit)
            c, si = _cos_sin(-s * q[k, 6], trig, k, 6)
            turn_by_cs(foot, 0, c, si, scratch)
        set_axis_cs(1, cs[LEG_LANE[5] + k], sn[LEG_LANE[5] + k], local[TOEBASE[k]])


LEG_LANE = (6, 8, 10, 0, 2, 4)
"""Where :func:`leg_lanes` puts DOF i's (0 to 5) cosine and sine of the left leg (the right
leg's is next): the knee, ankle and toe first (the lanes every call computes), then the
UpLeg's three."""


@jit
def leg_angles(q: FloatArray, k: int) -> tuple[float, float, float, float, float, float]:
    """The angles of leg ``k``'s rotations (:func:`legs_into`) from its DOFs q[k, :6]:
    -s adduction, -flexion, s rotation, knee, -ankle, -toe (s = +1 left, -1 right)."""
    s = SIGN[k]
    return -s * q[k, 0], -q[k, 1], s * q[k, 2], q[k, 3], -q[k, 4], -q[k, 5]


@jit
def leg_lanes(q: FloatArray, upleg: bool) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The cosines and sines (two 12-tuples, :data:`LEG_LANE`'s order) of both legs'
    rotations' angles (:func:`leg_angles`), four at a time
    (:func:`freewalk.model.lanes.cos_sin4`); the UpLeg's only with ``upleg`` (else 1 and 0
    in their lanes, unread)."""
    left, right = leg_angles(q, 0), leg_angles(q, 1)
    c0, s0 = cos_sin4(left[3], right[3], left[4], right[4])
    c1, s1 = cos_sin4(left[5], right[5], left[0], right[0])
    if upleg:
        c2, s2 = cos_sin4(left[1], right[1], left[2], right[2])
    else:
        c2, s2 = (1.0, 1.0, 1.0, 1.0), (0.0, 0.0, 0.0, 0.0)
    return c0 + c1 + c2, s0 + s1 + s2


@jit
def leg_held(trig: FloatArray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """:func:`leg_lanes`'s tuples read from ``trig`` (2, 7, 2) (:func:`legs_into`)."""
    return ((trig[0, 3, 0], trig[1, 3, 0], trig[0, 4, 0], trig[1, 4, 0], trig[0, 5, 0],
             trig[1, 5, 0], trig[0, 0, 0], trig[1, 0, 0], trig[0, 1, 0], trig[1, 1, 0],
             trig[0, 2, 0], trig[1, 2, 0]),
            (trig[0, 3, 1], trig[1, 3, 1], trig[0, 4, 1], trig[1, 4, 1], trig[0, 5, 1],
             trig[1, 5, 1], trig[0, 0, 1], trig[1, 0, 1], trig[0, 1, 1], trig[1, 1, 1],
             trig[0, 2, 1], trig[1, 2, 1]))


@jit
def _cos_sin(angle: float, trig: FloatArray | None, k: int, i: int) -> tuple[float, float]:
    """The cosine and sine of ``angle``, leg ``k``'s DOF ``i``: ``trig[k, i]`` where given
    (:func:`legs_into`), else computed."""
    if trig is None:
        return math.cos(angle), math.sin(angle)
    return trig[k, i, 0], trig[k, i, 1]


@jit
def _leg_block(lo: int, hi: int, q: FloatArray, local: FloatArray) -> None:
    """The leg joints of rows ``lo`` to ``hi`` from q (N, 2, 7), in place in ``local``."""
    _leg_rows(lo, hi, q, local, np.empty(3))


@jit
def _leg_rows(lo: int, hi: int, q: FloatArray, local: FloatArray, scratch: FloatArray
              ) -> None:
    """:func:`_leg_block` with its scratch (3,), every array borrowed."""
    q, local, scratch = borrowed(q), borrowed(local), borrowed(scratch)
    for r in range(lo, hi):
        legs_into(q[r], local[r], scratch)


@jit
def _leg_serial(q: FloatArray, local: FloatArray) -> None:
    _leg_block(0, q.shape[0], q, local)


@parallel_jit
def _leg_parallel(blocks: int, q: FloatArray, local: FloatArray) -> None:
    n = q.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _leg_block(lo, hi, q, local)


def leg_rows(q: FloatArray, local: FloatArray) -> None:
    """The leg joints of every row from q (N, 2, 7), in place in ``local``."""
    run(_leg_serial, _leg_parallel, q.shape[0], PARALLEL_ROWS, q, local)


@jit
def corrected_row(q: FloatArray, trig: FloatArray, local: FloatArray, parents: IntArray,
                  offsets: FloatArray, joints: IntArray, site_joint: IntArray,
                  site_offsets: FloatArray, root: FloatArray, h: float, rel: FloatArray,
                  world: FloatArray, sites: FloatArray, positions: FloatArray,
                  scratch: FloatArray) -> None:
    """One row of a corrected pose (5.2) while the row is at hand: the legs' local rotations
    from the corrected angles ``q`` (2, 7) and their cosines and sines ``trig`` (2, 7, 2)
    into ``local`` (J, 3, 3) (:func:`legs_into`), the
    leg chain ``joints`` (parents first) of ``rel`` (J, 3) and ``world`` (J, 3, 3) again
    from them (:func:`freewalk.model.fk_kernel.joint_into`, for H = 1 m), the support sites
    ``sites`` (S, 3) placed on a body of height ``h`` at ``root`` (3,)
    (:func:`freewalk.model.fk_kernel.placed_site_row`) and every joint placed, ``positions``
    (J, 3) = rel * h + root (:func:`freewalk.model.fk_kernel.place_row`): the same bits as
    those kernels' passes one after the other."""
    legs_into(q, local, scratch, True, trig)
    for j in joints:
        joint_into(j, parents[j], offsets, local, rel, world)
    placed_site_row(site_joint, site_offsets, rel, world, h, root, sites)
    place_row(rel, root, h, positions)


@jit
def _corrected_block(lo: int, hi: int, q: FloatArray, trig: FloatArray, local: FloatArray,
                     parents: IntArray, offsets: FloatArray, joints: IntArray,
                     site_joint: IntArray,
                     site_offsets: FloatArray, root: FloatArray, height: FloatArray,
                     rel: FloatArray, world: FloatArray, sites: FloatArray,
                     positions: FloatArray) -> None:
    """Rows ``lo`` to ``hi`` of :func:`corrected_rows` (:func:`corrected_row`)."""
    _corrected_rows(lo, hi, q, trig, local, parents, offsets, joints, site_joint,
                    site_offsets, root, height, rel, world, sites, positions, np.empty(3))


@jit
def _corrected_rows(lo: int, hi: int, q: FloatArray, trig: FloatArray, local: FloatArray,
                    parents: IntArray, offsets: FloatArray, joints: IntArray,
                    site_joint: IntArray,
                    site_offsets: FloatArray, root: FloatArray, height: FloatArray,
                    rel: FloatArray, world: FloatArray, sites: FloatArray,
                    positions: FloatArray, scratch: FloatArray) -> None:
    """:func:`_corrected_block` with its scratch (3,), every array borrowed."""
    q, trig, local = borrowed(q), borrowed(trig), borrowed(local)
    parents, offsets = borrowed(parents), borrowed(offsets)
    joints, site_joint, site_offsets = borrowed(joints), borrowed(site_joint), borrowed(
        site_offsets)
    root, height, rel, world = borrowed(root), borrowed(height), borrowed(rel), borrowed(
        world)
    sites, positions, scratch = borrowed(sites), borrowed(positions), borrowed(scratch)
    for r in range(lo, hi):
        corrected_row(q[r], trig[r], local[r], parents, offsets, joints, site_joint,
                      site_offsets, root[r], height[r], rel[r], world[r], sites[r],
                      positions[r], scratch)


@jit
def _corrected_serial(q: FloatArray, trig: FloatArray, local: FloatArray,
                      parents: IntArray, offsets: FloatArray, joints: IntArray,
                      site_joint: IntArray, site_offsets: FloatArray, root: FloatArray,
                      height: FloatArray,
                      rel: FloatArray, world: FloatArray, sites: FloatArray,
                      positions: FloatArray) -> None:
    _corrected_block(0, q.shape[0], q, trig, local, parents, offsets, joints, site_joint,
                     site_offsets, root, height, rel, world, sites, positions)


@parallel_jit
def _corrected_parallel(blocks: int, q: FloatArray, trig: FloatArray, local: FloatArray,
                        parents: IntArray, offsets: FloatArray, joints: IntArray,
                        site_joint: IntArray, site_offsets: FloatArray, root: FloatArray,
                        height: FloatArray,
                        rel: FloatArray, world: FloatArray, sites: FloatArray,
                        positions: FloatArray) -> None:
    n = q.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _corrected_block(lo, hi, q, trig, local, parents, offsets, joints, site_joint,
                         site_offsets, root, height, rel, world, sites, positions)


def corrected_rows(q: FloatArray, trig: FloatArray, local: FloatArray, parents: IntArray,
                   offsets: FloatArray, joints: IntArray, site_joint: IntArray,
                   site_offsets: FloatArray, root: FloatArray, height: FloatArray,
                   rel: FloatArray, world: FloatArray, sites: FloatArray, positions: FloatArray
                   ) -> None:
    """The corrected pose of every row in one pass (:func:`corrected_row`): ``q`` (N, 2, 7)
    radians and their cosines and sines ``trig`` (N, 2, 7, 2), ``root`` (N, 3), ``height``
    (N,); ``local`` (N, J, 3, 3), ``rel`` (N, J, 3) and ``world`` (N, J, 3, 3) updated in
    place; writes ``sites`` (N, S, 3) and ``positions`` (N, J, 3)."""
    run(_corrected_serial, _corrected_parallel, q.shape[0], PARALLEL_ROWS, q, trig, local,
        parents, offsets, joints, site_joint, site_offsets, root, height, rel, world, sites,
        positions)


@jit
def local_row(row: FloatArray, reference: FloatArray, q: FloatArray, out: FloatArray,
              pelvis: FloatArray, scratch: FloatArray) -> None:
    """One row's local rotations ``out`` (21, 3, 3): the pelvis of its trajectories ``row``
    at the root, the Spine undoing the pelvis of ``reference`` (transposed), the Chest by the
    thorax torsion and the Neck back, the shoulder and elbow flexions Ry(-a), the legs from
    ``q`` (2, 7), identity elsewhere. ``pelvis`` (3, 3) and ``scratch`` (3,) are scratch."""
    pelvis_into(row, pelvis)
    local_from_pelvis(row, pelvis, reference, q, out, pelvis, scratch)


@jit
def rotated_here(j: int) -> bool:
    """Whether :func:`local_from_pelvis` writes joint ``j``'s every entry with a rotation of
    its own (the trunk, the arms, the legs; the UpLeg joints built or kept): only the other
    joints (the head, the shoulders, the hands) take the identity, so that no entry is
    written twice."""
    return (j <= NECK or j == ARM[0] or j == ARM[1] or j == FOREARM[0] or j == FOREARM[1]
            or j == UPLEG[0] or j == UPLEG[1] or j == LEG[0] or j == LEG[1] or j == FOOT[0]
            or j == FOOT[1] or j == TOEBASE[0] or j == TOEBASE[1])


@jit
def local_from_pelvis(row: FloatArray, row_pelvis: FloatArray, reference: FloatArray,
                      q: FloatArray, out: FloatArray, pelvis: FloatArray, scratch: FloatArray,
                      upleg: bool = True) -> None:
    """:func:`local_row` given the pelvis ``row_pelvis`` (3, 3) of ``row``
    (:func:`pelvis_into`, as :func:`coach_from_pelvis` takes it): computed once by a pass
    that needs it for both. ``pelvis`` (3, 3) may be ``row_pelvis`` itself (it is read
    first, then used as scratch). Without ``upleg`` the UpLeg joints of ``out`` are kept as
    they are (the coach legs' thighs relative to the pelvis, :func:`coach_from_pelvis`
    with ``keep``)."""
    for j in range(out.shape[0]):
        if not rotated_here(j):
            for a in range(3):
                for b in range(3):
                    out[j, a, b] = 1.0 if a == b else 0.0
    for a in range(3):
        for b in range(3):
            out[HIPS, a, b] = row_pelvis[a, b]
    if same_pelvis(row, reference):
        # the reference's pelvis is the row's (a neutral personification of the pelvis)
        for a in range(3):
            for b in range(3):
                out[SPINE, a, b] = out[HIPS, b, a]
    else:
        pelvis_into(reference, pelvis)
        for a in range(3):
            for b in range(3):
                out[SPINE, a, b] = pelvis[b, a]
    # the thorax, shoulders and elbows in the lanes, four at a time
    c, s = cos_sin4(math.radians(row[THORAX]), math.radians(-row[SHOULDER]),
                    math.radians(-row[SHOULDER + 1]), math.radians(-row[ELBOW]))
    ce, se = cos_sin4(math.radians(-row[ELBOW + 1]), 0.0, 0.0, 0.0)
    set_axis_cs(2, c[0], s[0], out[CHEST])
    # the Neck turns back by the thorax torsion: Rz(-a) = Rz(a)^T (cos even, sin odd: the
    # same values as computing it, without two more transcendental calls)
    for a in range(3):
        for b in range(3):
            out[NECK, a, b] = out[CHEST, b, a]
    for k in range(2):
        set_axis_cs(1, c[1 + k], s[1 + k], out[ARM[k]])
    set_axis_cs(1, c[3], s[3], out[FOREARM[0]])
    set_axis_cs(1, ce[0], se[0], out[FOREARM[1]])
    legs_into(q, out, scratch, upleg)


@jit
def _local_block(lo: int, hi: int, traj: FloatArray, reference: FloatArray, q: FloatArray,
                 local: FloatArray) -> None:
    """Every joint's local rotation (N, 21, 3, 3) of rows ``lo`` to ``hi``
    (:func:`local_row`)."""
    _local_rows(lo, hi, traj, reference, q, local, np.empty((3, 3)), np.empty(3))


@jit
def _local_rows(lo: int, hi: int, traj: FloatArray, reference: FloatArray, q: FloatArray,
                local: FloatArray, pelvis: FloatArray, scratch: FloatArray) -> None:
    """:func:`_local_block` with its scratch ``pelvis`` (3, 3) and ``scratch`` (3,), every
    array borrowed."""
    traj, reference, q, local = borrowed(traj), borrowed(reference), borrowed(q), borrowed(
        local)
    pelvis, scratch = borrowed(pelvis), borrowed(scratch)
    for r in range(lo, hi):
        local_row(traj[r], reference[r], q[r], local[r], pelvis, scratch)


@jit
def _local_serial(traj: FloatArray, reference: FloatArray, q: FloatArray,
                  local: FloatArray) -> None:
    _local_block(0, traj.shape[0], traj, reference, q, local)


@parallel_jit
def _local_parallel(blocks: int, traj: FloatArray, reference: FloatArray,
                    q: FloatArray, local: FloatArray) -> None:
    n = traj.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _local_block(lo, hi, traj, reference, q, local)


def local_rows(traj: FloatArray, reference: FloatArray, q: FloatArray,
               local: FloatArray) -> None:
    """Every joint's local rotation (N, 21, 3, 3) of every row (:func:`_local_block`)."""
    run(_local_serial, _local_parallel, traj.shape[0], PARALLEL_ROWS,
        traj, reference, q, local)


@jit
def _pelvis_block(lo: int, hi: int, traj: FloatArray, out: FloatArray) -> None:
    """``out`` (N, 3, 3): the pelvis Rz(torsion) Rx(-list) Ry(-tilt) of rows ``lo`` to
    ``hi``."""
    _pelvis_rows(lo, hi, traj, out)


@jit
def _pelvis_rows(lo: int, hi: int, traj: FloatArray, out: FloatArray) -> None:
    """:func:`_pelvis_block`, every array borrowed."""
    traj, out = borrowed(traj), borrowed(out)
    for r in range(lo, hi):
        pelvis_into(traj[r], out[r])


@jit
def _pelvis_serial(traj: FloatArray, out: FloatArray) -> None:
    _pelvis_block(0, traj.shape[0], traj, out)


@parallel_jit
def _pelvis_parallel(blocks: int, traj: FloatArray, out: FloatArray) -> None:
    n = traj.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _pelvis_block(lo, hi, traj, out)


def pelvis_rows(traj: FloatArray, out: FloatArray) -> None:
    """``out`` (N, 3, 3): the pelvis Rz(torsion) Rx(-list) Ry(-tilt) of every row."""
    run(_pelvis_serial, _pelvis_parallel, traj.shape[0], PARALLEL_ROWS, traj, out)


@jit
def pose_row(row: FloatArray, reference: FloatArray, adduction: float, opening: float,
             turn: FloatArray, q: FloatArray, out: FloatArray, pelvis: FloatArray,
             scratch: FloatArray, held: FloatArray) -> None:
    """One row's coach legs ``q`` (2, 7) (5.1 C: :func:`coach_from_pelvis`, the thighs
    relative to the pelvis kept as the UpLeg joints) and local rotations ``out`` (J, 3, 3)
    (5.1 D: :func:`local_from_pelvis` without the UpLeg joints) of its trajectories ``row``
    and its unpersonified ``reference``, the pelvis computed once, as the fused pass takes
    them (:func:`pose_quad` for four rows at once). ``pelvis`` (3, 3) and ``scratch`` (3,)
    are scratch, ``held`` (6,) the row's kept cosines and sines (:func:`held_cos_sin`)."""
    ct, st = pelvis_into(row, pelvis)
    coach_from_pelvis(row, pelvis, ct, st, adduction, opening, turn, q, out, True, held)
    local_from_pelvis(row, pelvis, reference, q, out, pelvis, scratch, False)


QUAD_ROWS = 4
"""Rows :func:`pose_quad` computes at once (:data:`freewalk.model.lanes.LANES`)."""


@jit
def quad_column(t: FloatArray, c: int) -> Any:
    """Column ``c`` of four rows ``t`` (4, C) as one :class:`freewalk.model.lanes.QuadType`."""
    return quad(t[0, c], t[1, c], t[2, c], t[3, c])


@jit
def quad_entry(q: FloatArray, r: int, k: int, i: int) -> Any:
    """q[r + w, k, i] of the four rows w = 0 to 3 as one quad."""
    return quad(q[r, k, i], q[r + 1, k, i], q[r + 2, k, i], q[r + 3, k, i])


@jit
def axis_quads(axis: int, c: Any, s: Any) -> Any:
    """:func:`axis_rows` of four rows (the cosine ``c`` and sine ``s`` quads; one and zero
    in every lane)."""
    one, zero = spread(1.0), spread(0.0)
    if axis == 0:
        return (one, zero, zero), (zero, c, -s), (zero, s, c)
    if axis == 1:
        return (c, zero, s), (zero, one, zero), (-s, zero, c)
    return (c, -s, zero), (s, c, zero), (zero, zero, one)


@jit
def radians_quad(t: FloatArray, c: int, sign: float) -> Any:
    """math.radians(sign * column ``c``) of four rows: the angle of :func:`pose_row`'s
    calls (``sign`` 1 or -1: the negation, exact, before the product as there)."""
    v = quad_column(t, c)
    if sign < 0.0:
        v = -v
    return v * (math.pi / 180.0)


@jit
def pelvis_quads(t: FloatArray) -> Any:
    """:func:`pelvis_into` of four rows ``t`` (4, C): Rz(torsion) Rx(-list) Ry(-tilt), and
    the quads of the -tilt's cosine and sine (the thighs')."""
    z, x, y = radians_quad(t, TORSION, 1.0), radians_quad(t, LIST, -1.0), radians_quad(
        t, TILT, -1.0)
    ct, st = cos_q(y), sin_q(y)
    m = turned(turned(axis_quads(2, cos_q(z), sin_q(z)), 0, cos_q(x), sin_q(x)), 1, ct, st)
    return m, ct, st


@jit
def dot_quads(p: Any, i: int, m: Any, j: int) -> Any:
    """(p^T m)[i, j] of quads held as rows (:func:`dot_column`'s sum, in its order)."""
    return p[0][i] * m[0][j] + p[1][i] * m[1][j] + p[2][i] * m[2][j]


@jit
def relative_quads(p: Any, m: Any) -> Any:
    """p^T m of quads held as rows (:func:`dot_quads` of every entry)."""
    return ((dot_quads(p, 0, m, 0), dot_quads(p, 0, m, 1), dot_quads(p, 0, m, 2)),
            (dot_quads(p, 1, m, 0), dot_quads(p, 1, m, 1), dot_quads(p, 1, m, 2)),
            (dot_quads(p, 2, m, 0), dot_quads(p, 2, m, 1), dot_quads(p, 2, m, 2)))


@jit
def held_quads(adduction: FloatArray, opening: FloatArray, turn: FloatArray,
               held: FloatArray, r: int, keep: bool, out: FloatArray) -> None:
    """The kept cosines and sines of :func:`coach_from_flexion` (the adduction's, the left
    and the right yaw's) of rows r to r + 3, walker by walker (:func:`held_cos_sin`, ``held``
    row r + w with ``keep``, else row 0 in turn), into ``out`` (4, 6), row w: ca, sa,
    cy0, sy0, cy1, sy1."""
    for w in range(QUAD_ROWS):
        g = r + w if keep else 0
        out[w, 0], out[w, 1] = held_cos_sin(held[g], 0, math.radians(-adduction[r + w]))
        yaw0 = math.radians(opening[r + w]) + turn[r + w, 0]
        out[w, 2], out[w, 3] = held_cos_sin(held[g], 1, yaw0)
        yaw1 = math.radians(SIGN[1] * opening[r + w]) + turn[r + w, 1]
        if same_bits(yaw1, -yaw0):
            out[w, 4], out[w, 5] = out[w, 2], -out[w, 3]
        else:
            out[w, 4], out[w, 5] = math.cos(yaw1), math.sin(yaw1)


@jit
def thigh_quads(pelvis: Any, ct: Any, st: Any, t: FloatArray, k: int, cs: FloatArray
                ) -> Any:
    """:func:`thigh_entries` of leg ``k`` of four rows: pelvis^T Ry(-tilt) Rx(-s adduction)
    Ry(-flexion) Rz(yaw), every entry (the UpLeg joint's local rotation)."""
    f = radians_quad(t, HIP + k, -1.0)
    thigh = turned(axis_quads(1, ct, st), 0, quad_column(cs, 0),
                   quad_column(cs, 1) * SIGN[k])
    thigh = turned(thigh, 1, cos_q(f), sin_q(f))
    thigh = turned(thigh, 2, quad_column(cs, 2 + 2 * k), quad_column(cs, 3 + 2 * k))
    return relative_quads(pelvis, thigh)


@jit
def store_quads(m: Any, w: int, out: FloatArray, transposed: bool) -> None:
    """``out`` (3, 3) = lane ``w`` of ``m`` (quads held as rows), or its transpose."""
    for i in range(3):
        row = m[i]
        for j in range(3):
            if transposed:
                out[j, i] = lane_of(row[j], w)
            else:
                out[i, j] = lane_of(row[j], w)


@jit
def store_axis(axis: int, c: Any, s: Any, w: int, out: FloatArray) -> None:
    """``out`` (3, 3) = :func:`set_axis_cs` of lane ``w`` of the quads ``c`` and ``s``."""
    set_axis_cs(axis, lane_of(c, w), lane_of(s, w), out)


@jit
def pose_quad(t: FloatArray, reference: FloatArray, adduction: FloatArray,
              opening: FloatArray, turn: FloatArray, q: FloatArray, local: FloatArray,
              held: FloatArray, r: int, keep: bool, cs: FloatArray) -> None:
    """:func:`pose_row` of the four rows r to r + 3 at once (personified trajectories ``t``
    and ``reference`` (4, C), rows w of the four): every number a
    :class:`freewalk.model.lanes.QuadType` of the four walkers, so each product, sum and
    libmvec call is one for four rows (for four rows 38 calls of cosines or sines, 4 of
    atan2 and 2 of asin, against 48 to 56, 4 and 4 of pose_row's four-lane calls, whose
    lanes are not all used), and each walker's coach legs q[r + w] and local rotations
    local[r + w] are stored once at the end. Lane w is the same IEEE operations as
    :func:`pose_row` on row w alone, in the same order, so the same bits (float64, and a
    float32 ``q`` and ``local`` rounded where pose_row rounds: the knee, ankle and toe
    angles read back from ``q``, as :func:`legs_into` reads them). The Spine's reference
    pelvis is computed for every lane: where it is the row's own (:func:`same_pelvis`) the
    same angles give the same bits as the transpose pose_row takes. ``held`` as
    :func:`held_quads` takes it; ``cs`` (4, 6) scratch."""
    pelvis, ct, st = pelvis_quads(t)
    spine, _, _ = pelvis_quads(reference)
    held_quads(adduction, opening, turn, held, r, keep, cs)
    legs = (thigh_quads(pelvis, ct, st, t, 0, cs), thigh_quads(pelvis, ct, st, t, 1, cs))
    # the split Rx(a) Ry(b) Rz(c) of both thighs (coach_from_flexion's)
    a0, c0 = atan2_q(-legs[0][1][2], legs[0][2][2]), atan2_q(-legs[0][0][1], legs[0][0][0])
    a1, c1 = atan2_q(-legs[1][1][2], legs[1][2][2]), atan2_q(-legs[1][0][1], legs[1][0][0])
    b0, b1 = asin_q(clamp_unit(legs[0][0][2])), asin_q(clamp_unit(legs[1][0][2]))
    for w in range(QUAD_ROWS):
        upleg_angles_into(q[r + w], 0, lane_of(a0, w), lane_of(b0, w), lane_of(c0, w))
        upleg_angles_into(q[r + w], 1, lane_of(a1, w), lane_of(b1, w), lane_of(c1, w))
        for k in range(2):
            lower_angles_into(q[r + w], k, t[w])
    thorax = radians_quad(t, THORAX, 1.0)
    ch, sh = cos_q(thorax), sin_q(thorax)
    arms = (radians_quad(t, SHOULDER, -1.0), radians_quad(t, SHOULDER + 1, -1.0),
            radians_quad(t, ELBOW, -1.0), radians_quad(t, ELBOW + 1, -1.0))
    ca = (cos_q(arms[0]), cos_q(arms[1]), cos_q(arms[2]), cos_q(arms[3]))
    sa = (sin_q(arms[0]), sin_q(arms[1]), sin_q(arms[2]), sin_q(arms[3]))
    # the knee, ankle and toe as legs_into reads them from q: knee, -ankle, -toe
    lower = (quad_entry(q, r, 0, 3), quad_entry(q, r, 1, 3), -quad_entry(q, r, 0, 4),
             -quad_entry(q, r, 1, 4), -quad_entry(q, r, 0, 5), -quad_entry(q, r, 1, 5))
    cl = (cos_q(lower[0]), cos_q(lower[1]), cos_q(lower[2]), cos_q(lower[3]),
          cos_q(lower[4]), cos_q(lower[5]))
    sl = (sin_q(lower[0]), sin_q(lower[1]), sin_q(lower[2]), sin_q(lower[3]),
          sin_q(lower[4]), sin_q(lower[5]))
    for w in range(QUAD_ROWS):
        out = local[r + w]
        for j in range(out.shape[0]):
            if not rotated_here(j):
                for a in range(3):
                    for b in range(3):
                        out[j, a, b] = 1.0 if a == b else 0.0
        store_quads(pelvis, w, out[HIPS], False)
        store_quads(spine, w, out[SPINE], True)
        store_axis(2, ch, sh, w, out[CHEST])
        for a in range(3):
            for b in range(3):
                out[NECK, a, b] = out[CHEST, b, a]
        for k in range(2):
            store_axis(1, ca[k], sa[k], w, out[ARM[k]])
            store_axis(1, ca[2 + k], sa[2 + k], w, out[FOREARM[k]])
            store_quads(legs[k], w, out[UPLEG[k]], False)
            store_axis(1, cl[k], sl[k], w, out[LEG[k]])
            store_axis(1, cl[2 + k], sl[2 + k], w, out[FOOT[k]])
            store_axis(1, cl[4 + k], sl[4 + k], w, out[TOEBASE[k]])
