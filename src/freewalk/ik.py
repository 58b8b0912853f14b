"""Correction by inverse kinematics (5.2), batched over any leading axes.

The unknowns are the two legs' joint angles q = (hip adduction, hip flexion, hip rotation,
knee flexion, ankle flexion, toe flexion, foot inversion) for the left and right leg, and,
"where allowed", a vertical offset dz of the pelvis (the paper keeps the pelvis out of the
correction; freewalk lets it drop a little when a leg cannot reach, with a strong damping so
the legs do the work). Foot inversion is freewalk's: without it the leg cannot rest a foot
flat on its sole when the knee's axis is tilted (a crouch on a tight turn).

Each iteration applies

    delta_q = J+ delta_x + (I - J+ J) z,

the pseudo-inverse solution of the main task (the support constraints) plus a secondary task z
projected on the main task's null space. J+ is the damped pseudo-inverse
(J^T W J + lambda^2 I)^-1 J^T W, stable near singularities (a straight knee); z is proportional
to the divergence from the coach legs (q_coach - q), so whatever the constraints leave free
keeps the personification. Joint limits are enforced after every iteration, and each step is
bounded (a trust region), so the knee never snaps through full extension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import FloatArray
from .rotations import axis_rotation
from .skeleton import JOINT_INDEX, Skeleton

DOFS = ("hip_adduction", "hip_flexion", "hip_rotation", "knee_flexion", "ankle_flexion",
        "toe_flexion", "foot_inversion")
N_DOF = len(DOFS)
LIMITS_DEG = np.array([(-25.0, 25.0), (-42.0, 120.0), (-40.0, 40.0), (0.5, 140.0),
                       (-50.0, 40.0), (-15.0, 70.0), (-10.0, 20.0)])
"""Joint limits, degrees, in the order of :data:`DOFS`. Hip flexion is in the model's
convention (the clinical angle minus the pelvis tilt offset P, about 12 deg): its -42 deg is
about 30 deg of clinical hip extension, the normal passive range. Foot inversion (the
subtalar joint, a roll about the foot's long axis; negative: eversion) has no curve in the
paper: the coach keeps it at 0 and the correction uses it to rest a foot flat on its sole."""
SIDES = np.array([1.0, -1.0])
"""+1 left, -1 right."""
DOF_STIFFNESS = np.array([2.0, 1.0, 10.0, 1.0, 1.0, 10.0, 4.0])
"""Relative damping of each DOF in the damped pseudo-inverse."""
POLISH = 2
"""Last iterations of a solve that refine the main task only (see :func:`solve`)."""
POLISH_DAMPING = 0.1
"""Damping of those iterations, relative to the others."""
DZ_LIMIT = 0.08
"""Largest pelvis drop or rise the correction may use, in leg lengths."""


@dataclass(frozen=True)
class LegGeometry:
    """Rest offsets of the leg chain for a unit-height body, (2 sides, 3) each."""

    hip: FloatArray
    knee: FloatArray
    ankle: FloatArray
    toe: FloatArray
    heel_site: FloatArray
    base_site: FloatArray
    extremity_site: FloatArray

    @staticmethod
    def of(unit: Skeleton) -> LegGeometry:
        j = JOINT_INDEX
        idx, offs = unit.site_offsets()
        off = unit.offsets

        def both(name: str) -> FloatArray:
            return np.stack([off[j["Left" + name]], off[j["Right" + name]]])

        return LegGeometry(
            hip=both("UpLeg"), knee=both("Leg"), ankle=both("Foot"), toe=both("ToeBase"),
            heel_site=np.stack([offs[0], offs[4]]), base_site=np.stack([offs[1], offs[5]]),
            extremity_site=np.stack([offs[3], offs[7]]),
        )


def _rx(a: FloatArray) -> FloatArray:
    return axis_rotation(0, a)


def _ry(a: FloatArray) -> FloatArray:
    return axis_rotation(1, a)


def _rz(a: FloatArray) -> FloatArray:
    return axis_rotation(2, a)


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a x b over the last axis (np.cross is several times slower on small trailing axes)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _mv(m: FloatArray, v: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...ij,...j->...i", m, v))


def leg_rotations(q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Local rotations of UpLeg, Leg, Foot and ToeBase from q (..., 2, 7) in radians:
    Rx(-s add) Ry(-flex) Rz(s rot), Ry(knee), Ry(-ankle) Rx(-s inversion), Ry(-toe)."""
    s = SIDES
    up = _rx(-s * q[..., 0]) @ _ry(-q[..., 1]) @ _rz(s * q[..., 2])
    return up, _ry(q[..., 3]), _ry(-q[..., 4]) @ _rx(-s * q[..., 6]), _ry(-q[..., 5])


@dataclass(frozen=True)
class LegState:
    """Forward kinematics of both legs: world positions (..., 2, 3) and frames."""

    sites: FloatArray
    """(..., 2, 4, 3): heel, base, toe, extremity of each foot."""
    foot_x: FloatArray
    """(..., 2, 3): the foot's long axis (parallel to the sole)."""
    toe_x: FloatArray
    """(..., 2, 3): the toe segment's long axis (toe to extremity)."""
    foot_y: FloatArray
    """(..., 2, 3): the foot's transverse axis (its vertical component: the foot's roll)."""
    axes: FloatArray
    """(..., 2, 7, 3): world rotation axis of each DOF (signed)."""
    pivots: FloatArray
    """(..., 2, 7, 3): world position of each DOF's joint."""


def leg_fk(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, q: FloatArray,
           height: FloatArray) -> LegState:
    """Both legs from the pelvis (root position (..., 3), orientation (..., 3, 3)), joint
    angles q (..., 2, 7) radians and body height (...) metres."""
    h = np.asarray(height, dtype=np.float64)[..., None, None]
    s = SIDES[:, None]
    rr = root_rot[..., None, :, :]  # (..., 1, 3, 3)
    up, knee_r, foot_r, toe_r = leg_rotations(q)
    r_up = rr @ up
    r_knee = r_up @ knee_r
    r_foot = r_knee @ foot_r
    r_toe = r_foot @ toe_r
    hip = root[..., None, :] + _mv(rr, h * geo.hip)
    knee = hip + _mv(r_up, h * geo.knee)
    ankle = knee + _mv(r_knee, h * geo.ankle)
    toe = ankle + _mv(r_foot, h * geo.toe)
    sites = np.stack([ankle + _mv(r_foot, h * geo.heel_site),
                      ankle + _mv(r_foot, h * geo.base_site),
                      toe,
                      toe + _mv(r_toe, h * geo.extremity_site)], axis=-2)
    r_add = rr @ _rx(-SIDES * q[..., 0])
    # a rotation's columns are its frame's axes: R @ e_k = R[..., :, k]
    axes = np.stack([
        -s * np.broadcast_to(rr[..., :, 0], hip.shape),
        -r_add[..., :, 1],
        s * r_up[..., :, 2],
        r_up[..., :, 1],
        -r_knee[..., :, 1],
        -r_foot[..., :, 1],
        -s * r_foot[..., :, 0],
    ], axis=-2)
    pivots = np.stack([hip, hip, hip, knee, ankle, toe, ankle], axis=-2)
    return LegState(sites=sites, foot_x=r_foot[..., :, 0], toe_x=r_toe[..., :, 0],
                    foot_y=r_foot[..., :, 1], axes=axes, pivots=pivots)


@dataclass(frozen=True)
class Tasks:
    """The main task (support constraints, 4.3) for a batch; weights 0 switch a row off.

    * ``point``: (..., 2, 4, 3) world targets of the support sites, ``point_w`` (..., 2, 4):
      the site is held at the target (constraints 3, 4, 5).
    * ``height``: (..., 2, 4) floor heights, ``height_w``: only the site's height is held
      (constraints 1, 2).
    * ``pitch``: (..., 2) target vertical component of the foot's long axis (0 = flat on a
      horizontal floor), ``pitch_w``.
    * ``lateral``: (..., 2, 3) a horizontal vector the foot's long axis must stay
      perpendicular to (fixed yaw, constraints 3, 4, 5), ``yaw_w``; ``toe_yaw`` (..., 2) in
      [0, 1] moves that axis from the foot's (0) to the toe segment's (1): a foot rolled onto
      its toes holds the heading of the part that is on the floor.
    * ``roll``: (..., 2) target vertical component of the foot's transverse axis (0: level
      across), ``roll_w``: a foot flat on the floor rests on its sole, not on its edge (its
      four support points lie on one line, so they leave the roll free).
    """

    point: FloatArray
    point_w: FloatArray
    height: FloatArray
    height_w: FloatArray
    pitch: FloatArray
    pitch_w: FloatArray
    lateral: FloatArray
    yaw_w: FloatArray
    toe_yaw: FloatArray
    roll: FloatArray
    roll_w: FloatArray


@dataclass(frozen=True)
class Solution:
    q: FloatArray
    """(..., 2, 7) corrected joint angles, radians."""
    dz: FloatArray
    """(...) pelvis vertical offset, metres."""
    residual: FloatArray
    """(...) largest remaining error of the main task, metres (or radians for orientation)."""


def _residuals(state: LegState, tasks: Tasks) -> tuple[FloatArray, FloatArray]:
    """Errors (..., 2, 19) and weights (..., 2, 19): 4 sites x 3, 4 heights, pitch, yaw,
    roll."""
    e_point = (tasks.point - state.sites)  # (..., 2, 4, 3)
    e_height = tasks.height - state.sites[..., 2]
    e_pitch = tasks.pitch - state.foot_x[..., 2]
    e_yaw = -np.sum(_yaw_axis(state.foot_x, state.toe_x, tasks) * tasks.lateral, axis=-1)
    e_roll = tasks.roll - state.foot_y[..., 2]
    err = np.concatenate([e_point.reshape(*e_point.shape[:-2], 12), e_height,
                          e_pitch[..., None], e_yaw[..., None], e_roll[..., None]], axis=-1)
    w = np.concatenate([np.repeat(tasks.point_w, 3, axis=-1), tasks.height_w,
                        tasks.pitch_w[..., None], tasks.yaw_w[..., None],
                        tasks.roll_w[..., None]], axis=-1)
    return err, w


def _yaw_axis(foot: FloatArray, toe: FloatArray, tasks: Tasks, trailing: int = 1
              ) -> FloatArray:
    """The axis whose heading the yaw task holds (or its derivatives): the foot's long axis
    blended towards the toe segment's by ``tasks.toe_yaw``."""
    a = np.asarray(tasks.toe_yaw).reshape(np.shape(tasks.toe_yaw) + (1,) * trailing)
    return np.asarray(foot + a * (toe - foot))


def _jacobian(state: LegState, tasks: Tasks) -> FloatArray:
    """(..., 2, 19, 8): rows as in :func:`_residuals`, columns the leg's 7 DOFs and dz."""
    arm = state.sites[..., None, :, :] - state.pivots[..., :, None, :]  # (..., 2, 7, 4, 3)
    d_site = _cross(np.broadcast_to(state.axes[..., :, None, :], arm.shape), arm)
    d_site[..., 5, :3, :] = 0.0  # the toe joint moves only the extremity
    d_foot = _cross(state.axes, np.broadcast_to(state.foot_x[..., None, :], state.axes.shape))
    d_foot[..., 5, :] = 0.0
    d_toe = _cross(state.axes, np.broadcast_to(state.toe_x[..., None, :], state.axes.shape))
    d_side = _cross(state.axes, np.broadcast_to(state.foot_y[..., None, :], state.axes.shape))
    d_side[..., 5, :] = 0.0
    shape = state.sites.shape[:-2]
    n = N_DOF
    jac = np.zeros((*shape, 19, n + 1))
    jac[..., :12, :n] = np.moveaxis(d_site.reshape(*shape, n, 12), -2, -1)
    jac[..., 12:16, :n] = np.moveaxis(d_site[..., 2], -2, -1)
    jac[..., 16, :n] = d_foot[..., 2]
    jac[..., 17, :n] = np.sum(_yaw_axis(d_foot, d_toe, tasks, 2) * tasks.lateral[..., None, :],
                              axis=-1)
    jac[..., 18, :n] = d_side[..., 2]
    jac[..., 2:12:3, n] = 1.0  # dz moves every site straight up
    jac[..., 12:16, n] = 1.0
    return jac


def spd_solve(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve a @ x = b for a batch of small symmetric positive definite matrices a (..., n, n)
    by Gaussian elimination without pivoting, vectorized over the batch.

    Written out because LAPACK's per-matrix calls, behind a multi-threaded BLAS, cost
    milliseconds each for 13 x 13 systems on a loaded machine; this costs n vector steps."""
    n = a.shape[-1]
    m = np.concatenate([a, b], axis=-1)
    for k in range(n):
        pivot = m[..., k, :] / m[..., k, k : k + 1]  # (..., n + r)
        m -= m[..., :, k : k + 1] * pivot[..., None, :]
        m[..., k, :] = pivot
    return np.asarray(m[..., n:])


def solve(
    geo: LegGeometry,
    root: FloatArray,
    root_rot: FloatArray,
    height: FloatArray,
    q_coach: FloatArray,
    tasks: Tasks,
    active: FloatArray,
    q_start: FloatArray | None = None,
    iterations: int = 8,
    damping: float = 0.02,
    attraction: float = 0.05,
    allow_pelvis: bool = True,
    dz_start: FloatArray | None = None,
) -> Solution:
    """Correct the legs of a batch towards the tasks (5.2).

    ``q_coach`` (..., 2, 7) radians are the coach legs; ``active`` (..., 2) is 1 for a leg
    under correction and 0 for a leg left to the coach. ``q_start`` is the first guess: the
    coach (the paper's low-divergence mode, the default) or the current legs (the
    high-divergence mode, with the same attraction towards the coach). Returns the corrected
    angles, the pelvis offset and the residual.
    """
    limits = np.radians(LIMITS_DEG)
    q = np.array(q_coach if q_start is None else q_start, dtype=np.float64)
    q = np.clip(q, limits[:, 0], limits[:, 1])
    batch = q.shape[:-2]
    dz = np.zeros(batch) if dz_start is None else np.array(dz_start, dtype=np.float64)
    h = np.asarray(height, dtype=np.float64)
    up = np.array([0.0, 0.0, 1.0])
    on = np.asarray(active, dtype=np.float64)
    lam2 = damping**2
    lam2_dz = 4.0 * lam2 if allow_pelvis else 1e12
    # hip rotation and the toe are stiffer: the legs reach with hip, knee and ankle flexion
    reg_q = DOF_STIFFNESS * lam2
    for it in range(iterations):
        if it == iterations - POLISH:
            # the last iterations polish the main task: no pull towards the coach (which
            # would leave a residual proportional to it) and a lighter damping
            attraction, reg_q, lam2_dz = 0.0, reg_q * POLISH_DAMPING, lam2_dz * POLISH_DAMPING
        st = leg_fk(geo, root + dz[..., None] * up, root_rot, q, h)
        err, w = _residuals(st, tasks)
        w = w * on[..., None]
        jl = _jacobian(st, tasks)  # (..., 2, 19, 8): per leg, its 7 DOFs and dz
        # With the damped pseudo-inverse J+ = A^-1 J^T W, A = J^T W J + L (L the damping),
        #   J+ e + (I - J+ J) z = A^-1 (J^T W e + L z):
        # the paper's solution as one damped solve with a single right-hand side. A has the
        # legs' 7 x 7 blocks on its diagonal, coupled only through dz: solved by the Schur
        # complement of dz.
        jq, jz = jl[..., :N_DOF], jl[..., N_DOF]
        jqt_w = np.swapaxes(jq, -1, -2) * w[..., None, :]  # (..., 2, 7, 19)
        a_q = jqt_w @ jq + np.diag(reg_q)  # (..., 2, 7, 7)
        c = np.einsum("...ij,...j->...i", jqt_w, jz)  # (..., 2, 7)
        z_q = (q_coach - q) * attraction
        z_z = -dz / h * attraction
        b_q = np.einsum("...ij,...j->...i", jqt_w, err) + reg_q * z_q
        b_z = np.sum(jz * w * err, axis=(-1, -2)) + lam2_dz * z_z
        d = np.sum(jz * w * jz, axis=(-1, -2)) + lam2_dz
        sol = spd_solve(a_q, np.stack([b_q, c], axis=-1))  # A_q^-1 [b_q, c]
        x_z = (b_z - np.sum(c * sol[..., 0], axis=(-1, -2))) / (
            d - np.sum(c * sol[..., 1], axis=(-1, -2)))
        dq_legs = sol[..., 0] - sol[..., 1] * x_z[..., None, None]
        dq = np.concatenate([dq_legs.reshape(*batch, 2 * N_DOF), x_z[..., None]], axis=-1)
        step = np.clip(dq[..., :2 * N_DOF], -0.15, 0.15).reshape(*batch, 2, N_DOF)
        q = np.clip(q + step * on[..., None], limits[:, 0], limits[:, 1])
        if allow_pelvis:
            dz = np.clip(dz + np.clip(dq[..., 2 * N_DOF], -0.02, 0.02), -DZ_LIMIT * 0.53 * h,
                         DZ_LIMIT * 0.53 * h)
    st = leg_fk(geo, root + dz[..., None] * up, root_rot, q, h)
    err, w = _residuals(st, tasks)
    w = w * on[..., None]
    residual = np.max(np.abs(err) * (w > 0), axis=(-1, -2)) if err.size else np.zeros(batch)
    return Solution(q=q, dz=dz, residual=np.asarray(residual))
