"""The IK solve's normal equations and their elimination (freewalk.walking.ik_kernel,
5.2: each leg's J^T W [J | e] + the damping, solved by Gauss-Jordan and the Schur complement
of dz), checked against

* the dense sums they replaced, written here in plain Python: every one of the 19 task
  rows with a weight, in row order, J's structural zeros included; the kernel skips those
  zeros (the toe joint's and dz's columns), which must leave the same bits;
* NumPy's J^T W J and ``np.linalg.solve`` (an independent order of arithmetic: to rounding);
* the structure the skipping relies on: the kernel's own Jacobian is zero outside
  TOE_ROWS in the toe's column and outside DZ_ROWS (where it is 1) in dz's.
"""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking import ik_kernel
from freewalk.walking.correct import LEG_GEOMETRY

N_ROWS, N_Q = ik_kernel.N_ROWS, ik_kernel.N_Q


def _jacobian(rng: np.random.Generator) -> FloatArray:
    """The kernel's task Jacobian (2, 19, 8) of random legs (its structure is the model's)."""
    root = rng.normal(size=3) * 0.05 + [0.0, 0.0, 0.9]
    root_rot = axis_rotation(2, np.array(rng.uniform(-3, 3))) @ axis_rotation(
        0, np.array(rng.uniform(-0.1, 0.1)))
    q = np.radians(rng.uniform(-30.0, 50.0, (2, N_Q)))
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, N_Q, 3)), np.empty((2, N_Q, 3))
    ik_kernel.fk_row(LEG_GEOMETRY.packed, root, root_rot, q, 1.75, sites, frames, axes, pivots)
    heading = rng.uniform(-np.pi, np.pi, 2)
    lateral = np.stack([-np.sin(heading), np.cos(heading), np.zeros(2)], -1)
    foot = np.zeros((2, 6))
    foot[:, 3] = rng.uniform(0.0, 1.0, 2)  # the yaw axis' blend towards the toe segment
    jac = np.empty((2, N_ROWS, N_Q + 1))
    ik_kernel.jacobian_row(sites, frames, axes, pivots, lateral, foot, jac)
    return jac


def _dense_reference(jac: FloatArray, w: FloatArray, err: FloatArray, q_coach: FloatArray,
                     q: FloatArray, stiffness: FloatArray, lam2: float, scale: float,
                     attraction: float) -> FloatArray:
    """One leg's system (8, 9) as the dense sums: every weighted row, in order, zeros
    included, each product (J_ri w_r) J_rj; then the damping."""
    m = np.zeros((N_Q + 1, N_Q + 2))
    for i in range(N_Q + 1):
        for j in range(N_Q + 2):
            acc = 0.0
            for r in range(N_ROWS):
                if w[r] != 0.0:
                    right = err[r] if j == N_Q + 1 else jac[r, j]
                    acc += float(jac[r, i] * w[r]) * float(right)
            m[i, j] = acc
    for i in range(N_Q):
        reg = stiffness[i] * lam2 * scale
        m[i, i] += reg
        m[i, N_Q + 1] += reg * (q_coach[i] - q[i]) * attraction
    return m


def _weights(rng: np.random.Generator, kind: str) -> FloatArray:
    w = rng.uniform(0.0, 2.0, N_ROWS)
    if kind == "a crowd's":  # the sites' points and the roll: what a stance foot weighs
        w[12:18] = 0.0
    elif kind == "sparse":
        w *= rng.uniform(size=N_ROWS) < 0.5
    elif kind == "none":
        w[:] = 0.0
    return w


def _system(jac: FloatArray, w: FloatArray, err: FloatArray, q_coach: FloatArray,
            q: FloatArray, stiffness: FloatArray, lam2: float, scale: float,
            attraction: float) -> FloatArray:
    m = np.full((N_Q + 1, N_Q + 2), np.nan)  # every entry must be written
    ik_kernel._leg_system(jac, w, err, q_coach, q, stiffness, lam2, scale, attraction, m,
                          np.empty((N_ROWS, N_Q + 2)), np.empty((N_ROWS, N_Q + 1)))
    return m


def test_the_jacobian_has_the_zeros_the_normal_equations_skip() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        jac = _jacobian(rng)
        others = [r for r in range(N_ROWS) if r not in ik_kernel.TOE_ROWS]
        assert np.all(jac[:, others, ik_kernel.TOE] == 0.0)
        assert np.all(jac[:, list(ik_kernel.TOE_ROWS), ik_kernel.TOE] != 0.0)
        others = [r for r in range(N_ROWS) if r not in ik_kernel.DZ_ROWS]
        assert np.all(jac[:, others, N_Q] == 0.0)
        assert np.all(jac[:, list(ik_kernel.DZ_ROWS), N_Q] == 1.0)
        dense = list(ik_kernel.DENSE)
        assert sorted(dense + [ik_kernel.TOE]) == list(range(N_Q))


@pytest.mark.parametrize("kind", ["all", "a crowd's", "sparse", "none"])
def test_leg_system_is_the_dense_sums_bit_for_bit(kind: str) -> None:
    rng = np.random.default_rng(11)
    stiffness = rng.uniform(0.5, 3.0, N_Q)
    for trial in range(25):
        jac = _jacobian(rng)
        for s in range(2):
            w = _weights(rng, kind)
            err = rng.normal(size=N_ROWS) * 0.02
            q_coach, q = rng.normal(size=N_Q), rng.normal(size=N_Q)
            args = (jac[s], w, err, q_coach, q, stiffness, 4e-4, [1.0, 0.1][trial % 2],
                    [0.05, 0.0][trial % 2])
            got = _system(*args)
            want = _dense_reference(*args)
            assert np.array_equal(got.view(np.int64), want.view(np.int64)), (trial, s)


def test_leg_system_is_j_t_w_j_plus_the_damping() -> None:
    rng = np.random.default_rng(5)
    stiffness = rng.uniform(0.5, 3.0, N_Q)
    jac = _jacobian(rng)[0]
    w = _weights(rng, "sparse")
    err = rng.normal(size=N_ROWS) * 0.02
    q_coach, q = rng.normal(size=N_Q), rng.normal(size=N_Q)
    got = _system(jac, w, err, q_coach, q, stiffness, 4e-4, 1.0, 0.05)
    want = jac.T @ (w[:, None] * np.column_stack([jac, err]))
    damping = stiffness * 4e-4
    want[np.arange(N_Q), np.arange(N_Q)] += damping
    want[:N_Q, N_Q + 1] += damping * (q_coach - q) * 0.05
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-16)


def test_elimination_solves_each_legs_system() -> None:
    rng = np.random.default_rng(9)
    for _ in range(10):
        jac = _jacobian(rng)[1]
        m = _system(jac, _weights(rng, "all"), rng.normal(size=N_ROWS) * 0.02,
                    rng.normal(size=N_Q), rng.normal(size=N_Q), np.ones(N_Q), 4e-4, 1.0, 0.05)
        a, b = m[:N_Q, :N_Q].copy(), m[:N_Q, N_Q:].copy()
        ik_kernel._eliminate(m)
        np.testing.assert_allclose(m[:N_Q, N_Q:], np.linalg.solve(a, b), rtol=1e-9,
                                   atol=1e-12)
