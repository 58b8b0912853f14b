"""A second, independent implementation of the correction's inverse kinematics (5.2) in
batched NumPy, for the tests to compare the compiled kernels (freewalk.walking.ik_kernel) against.

It shares only the model's constants and data containers with freewalk.walking.ik (joint limits,
damping of each DOF, the polishing iterations, LegGeometry, Tasks, LegState); the forward
kinematics, the task rows, their Jacobian and the damped solve are written here again, over
whole batches with NumPy broadcasting, where the kernels loop over rows one at a time.

Each iteration applies delta_q = J+ delta_x + (I - J+ J) z with the damped pseudo-inverse
J+ = (J^T W J + lambda^2 I)^-1 J^T W and z = attraction (q_coach - q). This was the
package's own implementation before the kernels; its speed is bench/bench_ik.py's baseline.
"""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking.ik import (
    DOF_STIFFNESS,
    DZ_LIMIT,
    DZ_STEP,
    LIMITS_DEG,
    N_DOF,
    POLISH,
    POLISH_DAMPING,
    SIDES,
    STEP_LIMIT,
    LegGeometry,
    LegState,
    Solution,
    Tasks,
)


def _rx(a: FloatArray) -> FloatArray:
    return axis_rotation(0, a)


def _ry(a: FloatArray) -> FloatArray:
    return axis_rotation(1, a)


def _rz(a: FloatArray) -> FloatArray:
    return axis_rotation(2, a)


def leg_rotations(q: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Local rotations of UpLeg, Leg, Foot and ToeBase from q (..., 2, 7) in radians:
    Rx(-s add) Ry(-flex) Rz(s rot), Ry(knee), Ry(-ankle) Rx(-s inversion), Ry(-toe)."""
    s = SIDES
    up = _rx(-s * q[..., 0]) @ _ry(-q[..., 1]) @ _rz(s * q[..., 2])
    return up, _ry(q[..., 3]), _ry(-q[..., 4]) @ _rx(-s * q[..., 6]), _ry(-q[..., 5])


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _mv(m: FloatArray, v: FloatArray) -> FloatArray:
    return np.asarray(np.einsum("...ij,...j->...i", m, v))


def leg_fk(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, q: FloatArray,
           height: FloatArray) -> LegState:
    """Both legs from the pelvis (root (..., 3), orientation (..., 3, 3)), joint angles q
    (..., 2, 7) radians and body height (...) metres."""
    h = np.asarray(height, dtype=np.float64)[..., None, None]
    s = SIDES[:, None]
    rr = root_rot[..., None, :, :]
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
    r_add = rr @ axis_rotation(0, -SIDES * q[..., 0])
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


def _yaw_axis(foot: FloatArray, toe: FloatArray, tasks: Tasks, trailing: int = 1
              ) -> FloatArray:
    a = np.asarray(tasks.toe_yaw).reshape(np.shape(tasks.toe_yaw) + (1,) * trailing)
    return np.asarray(foot + a * (toe - foot))


def residuals(state: LegState, tasks: Tasks) -> tuple[FloatArray, FloatArray]:
    """Errors (..., 2, 19) and weights (..., 2, 19): 4 sites x 3, 4 heights, pitch, yaw,
    roll."""
    e_point = tasks.point - state.sites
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


def jacobian(state: LegState, tasks: Tasks) -> FloatArray:
    """(..., 2, 19, 8): rows as in :func:`residuals`, columns the leg's 7 DOFs and dz."""
    arm = state.sites[..., None, :, :] - state.pivots[..., :, None, :]
    d_site = _cross(np.broadcast_to(state.axes[..., :, None, :], arm.shape), arm)
    d_site[..., 5, :3, :] = 0.0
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
    jac[..., 2:12:3, n] = 1.0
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
        err, w = residuals(st, tasks)
        w = w * on[..., None]
        jl = jacobian(st, tasks)  # (..., 2, 19, 8): per leg, its 7 DOFs and dz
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
        step = np.clip(dq[..., :2 * N_DOF], -STEP_LIMIT, STEP_LIMIT).reshape(*batch, 2, N_DOF)
        q = np.clip(q + step * on[..., None], limits[:, 0], limits[:, 1])
        if allow_pelvis:
            dz = np.clip(dz + np.clip(dq[..., 2 * N_DOF], -DZ_STEP, DZ_STEP), -DZ_LIMIT * 0.53 * h,
                         DZ_LIMIT * 0.53 * h)
    st = leg_fk(geo, root + dz[..., None] * up, root_rot, q, h)
    err, w = residuals(st, tasks)
    w = w * on[..., None]
    residual = np.max(np.abs(err) * (w > 0), axis=(-1, -2)) if err.size else np.zeros(batch)
    return Solution(q=q, dz=dz, residual=np.asarray(residual))
