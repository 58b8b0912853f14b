"""The compiled inverse kinematics (freewalk.walking.ik_kernel behind freewalk.walking.ik.solve and
freewalk.walking.ik.leg_fk) against the batched NumPy implementation in tests/reference_ik.py, and
the kernel's own task Jacobian against finite differences of its task errors.

The two solves run the same iteration (5.2: delta q = J+ e + (I - J+ J) z, damped, bounded,
clipped to the joint limits) in different orders of arithmetic; they agree to rounding
amplified by the damped systems' conditioning (about 1e-11 rad), so 1e-9 is asserted.

The solve's property runs 1,000 examples in the ci profile. Deliberate bugs (a scratch copy of
ik_kernel.py, session 14), each caught at the same example by 2,000 and 1,000 examples: one
polishing iteration fewer (example 4), the pelvis offset's bound 1.5 times DZ_LIMIT (39), the
warm start not clipped to the joint limits (3), a joint's step bound twice q_step (4)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from conftest import ci_examples
from hypothesis import given
from hypothesis import strategies as st
from reference_ik import leg_fk as reference_fk
from reference_ik import residuals as reference_residuals
from reference_ik import solve as reference_solve

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking import ik_kernel
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.ik import LIMITS_DEG, N_DOF, Tasks, leg_fk, solve, solve_frames

# the kernel's leg state: sites, frames, axes, pivots, lateral, foot
LegState = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]

TOL = 1e-9
LIMITS = np.radians(LIMITS_DEG)


def _batch(n: int, rng: np.random.Generator, reach: float = 0.03, active_p: float = 0.7
           ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, Tasks, FloatArray]:
    """n rows of legs near a walk's, tasks ``reach`` metres (standard deviation) from their
    sites, every task row weighted somewhere, legs on with probability ``active_p``."""
    root = rng.normal(size=(n, 3)) * 0.05 + [0.0, 0.0, 0.9]
    root_rot = axis_rotation(2, rng.uniform(-3, 3, n)) @ axis_rotation(
        0, rng.uniform(-0.1, 0.1, n))
    h = rng.uniform(1.5, 1.9, n)
    q_coach = np.radians(rng.uniform(-20.0, 60.0, (n, 2, N_DOF)))
    sites = reference_fk(LEG_GEOMETRY, root, root_rot, q_coach, h).sites
    heading = rng.uniform(-np.pi, np.pi, (n, 2))

    def weights(shape: tuple[int, ...]) -> FloatArray:
        return rng.uniform(0.0, 2.0, shape) * (rng.uniform(size=shape) < 0.6)

    tasks = Tasks(point=sites + rng.normal(size=(n, 2, 4, 3)) * reach,
                  point_w=weights((n, 2, 4)), height=rng.normal(size=(n, 2, 4)) * reach,
                  height_w=weights((n, 2, 4)), pitch=rng.normal(size=(n, 2)) * 0.1,
                  pitch_w=weights((n, 2)),
                  lateral=np.stack([-np.sin(heading), np.cos(heading), np.zeros((n, 2))], -1),
                  yaw_w=weights((n, 2)), toe_yaw=rng.uniform(0.0, 1.0, (n, 2)),
                  roll=rng.normal(size=(n, 2)) * 0.05, roll_w=weights((n, 2)))
    active = (rng.uniform(size=(n, 2)) < active_p).astype(np.float64)
    return root, root_rot, h, q_coach, tasks, active


def _assert_same(a: object, b: object) -> None:
    for field in ("q", "dz", "residual"):
        x, y = getattr(a, field), getattr(b, field)
        assert x.shape == y.shape, field
        np.testing.assert_allclose(x, y, rtol=0.0, atol=TOL, err_msg=field)


@ci_examples(1000)
@given(n=st.integers(0, 5), seed=st.integers(0, 2**32 - 1), allow_pelvis=st.booleans(),
       warm=st.booleans(), with_dz=st.booleans(), iterations=st.integers(0, 8),
       reach=st.sampled_from([0.0, 0.03, 0.3]), active_p=st.sampled_from([0.0, 0.5, 1.0]))
def test_solve_matches_the_numpy_reference(n: int, seed: int, allow_pelvis: bool, warm: bool,
                                           with_dz: bool, iterations: int, reach: float,
                                           active_p: float) -> None:
    rng = np.random.default_rng(seed)
    root, root_rot, h, q_coach, tasks, active = _batch(n, rng, reach, active_p)
    # a warm start partly outside the joint limits (the solve clips it first)
    q_start = q_coach + rng.normal(size=q_coach.shape) * 0.5 if warm else None
    dz_start = rng.normal(size=n) * 0.03 if with_dz else None
    kw: dict[str, Any] = {"q_start": q_start, "iterations": iterations,
                          "allow_pelvis": allow_pelvis, "dz_start": dz_start}
    _assert_same(solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active, **kw),
                 reference_solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active, **kw))


def test_unreachable_targets_drive_joints_to_their_limits() -> None:
    # targets half a metre away: the trust region and the joint limits both act, and the
    # two implementations put the same joints on the same limits
    rng = np.random.default_rng(11)
    root, root_rot, h, q_coach, tasks, active = _batch(40, rng, reach=0.5, active_p=1.0)
    sol = solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active)
    ref = reference_solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active)
    _assert_same(sol, ref)
    at_limit = np.isclose(sol.q, LIMITS[:, 0], atol=1e-12) | np.isclose(sol.q, LIMITS[:, 1],
                                                                        atol=1e-12)
    assert at_limit.sum() >= 10
    assert np.array_equal(at_limit, np.isclose(ref.q, LIMITS[:, 0], atol=1e-12)
                          | np.isclose(ref.q, LIMITS[:, 1], atol=1e-12))
    assert np.all((sol.q >= LIMITS[:, 0]) & (sol.q <= LIMITS[:, 1]))
    # the pelvis offset stays within DZ_LIMIT leg lengths
    assert np.abs(sol.dz).max() <= 0.08 * 0.53 * h.max() + 1e-12


def test_inactive_legs_keep_their_start() -> None:
    rng = np.random.default_rng(5)
    root, root_rot, h, q_coach, tasks, active = _batch(20, rng, reach=0.1)
    active[:, 1] = 0.0
    sol = solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active)
    np.testing.assert_array_equal(sol.q[:, 1], np.clip(q_coach[:, 1], LIMITS[:, 0],
                                                       LIMITS[:, 1]))
    assert np.abs(sol.q[:, 0] - q_coach[:, 0]).max() > 0.01  # the other leg did move


def test_leading_axes_broadcast() -> None:
    # a (2, 3) batch whose root and height are shared along the second axis
    rng = np.random.default_rng(2)
    root, root_rot, h, q_coach, tasks, active = _batch(6, rng)
    shaped = Tasks(*(np.asarray(getattr(tasks, f)).reshape(2, 3, *np.shape(getattr(tasks, f))[
        1:]) for f in tasks.__dataclass_fields__))
    root_b, h_b = root[[0, 3]][:, None, :], h[[0, 3]][:, None]
    sol = solve(LEG_GEOMETRY, root_b, root_rot.reshape(2, 3, 3, 3), h_b,
                q_coach.reshape(2, 3, 2, N_DOF), shaped, active.reshape(2, 3, 2))
    assert sol.q.shape == (2, 3, 2, N_DOF) and sol.dz.shape == (2, 3)
    full_root = np.broadcast_to(root_b, (2, 3, 3)).reshape(6, 3)
    full_h = np.broadcast_to(h_b, (2, 3)).reshape(6)
    ref = reference_solve(LEG_GEOMETRY, full_root, root_rot, full_h, q_coach, tasks, active)
    np.testing.assert_allclose(sol.q.reshape(6, 2, N_DOF), ref.q, atol=TOL, rtol=0.0)
    np.testing.assert_allclose(sol.dz.reshape(6), ref.dz, atol=TOL, rtol=0.0)


@pytest.mark.parametrize("batch", [(0,), (0, 3), (3, 0)])
def test_empty_batches(batch: tuple[int, ...]) -> None:
    z = np.zeros
    tasks = Tasks(point=z((*batch, 2, 4, 3)), point_w=z((*batch, 2, 4)),
                  height=z((*batch, 2, 4)), height_w=z((*batch, 2, 4)), pitch=z((*batch, 2)),
                  pitch_w=z((*batch, 2)), lateral=z((*batch, 2, 3)), yaw_w=z((*batch, 2)),
                  toe_yaw=z((*batch, 2)), roll=z((*batch, 2)), roll_w=z((*batch, 2)))
    sol = solve(LEG_GEOMETRY, z((*batch, 3)), z((*batch, 3, 3)), z(batch), z((*batch, 2, 7)),
                tasks, z((*batch, 2)))
    assert sol.q.shape == (*batch, 2, 7) and sol.dz.shape == batch
    assert sol.residual.shape == batch
    fk = leg_fk(LEG_GEOMETRY, z((*batch, 3)), z((*batch, 3, 3)), z((*batch, 2, 7)), z(batch))
    assert fk.sites.shape == (*batch, 2, 4, 3) and fk.axes.shape == (*batch, 2, 7, 3)


def test_leg_fk_matches_the_numpy_reference() -> None:
    rng = np.random.default_rng(9)
    root, root_rot, h, _, _, _ = _batch(12, rng)
    q = rng.uniform(LIMITS[:, 0], LIMITS[:, 1], (12, 2, N_DOF))
    mine = leg_fk(LEG_GEOMETRY, root.reshape(3, 4, 3), root_rot.reshape(3, 4, 3, 3),
                  q.reshape(3, 4, 2, N_DOF), h.reshape(3, 4))
    ref = reference_fk(LEG_GEOMETRY, root, root_rot, q, h)
    for field in ("sites", "foot_x", "toe_x", "foot_y", "axes", "pivots"):
        got = getattr(mine, field)
        np.testing.assert_allclose(got.reshape(12, *got.shape[2:]), getattr(ref, field),
                                   atol=1e-14, rtol=0.0, err_msg=field)


def _kernel_errors(root: FloatArray, root_rot: FloatArray, q: FloatArray, h: float,
                   tasks: Tasks) -> tuple[FloatArray, LegState]:
    """The kernel's task errors (2, 19) at (q, root) and its leg state."""
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, 7, 3)), np.empty((2, 7, 3))
    ik_kernel.fk_row(LEG_GEOMETRY.packed, root, root_rot, q, h, sites, frames, axes, pivots,
                     np.empty((7, 3, 3)))
    site_w = np.stack([tasks.point_w, tasks.height, tasks.height_w], axis=-1)
    foot = np.stack([tasks.pitch, tasks.pitch_w, tasks.yaw_w, tasks.toe_yaw, tasks.roll,
                     tasks.roll_w], axis=-1)
    err, w = np.empty((2, 19)), np.empty((2, 19))
    ik_kernel.residuals_row(sites, frames, tasks.point, site_w, tasks.lateral, foot,
                            np.ones(2), err, w)
    return err, (sites, frames, axes, pivots, tasks.lateral, foot)


@pytest.mark.parametrize("toe_yaw", [0.0, 0.4, 1.0])
def test_kernel_jacobian_matches_finite_differences(toe_yaw: float) -> None:
    rng = np.random.default_rng(7)
    root = np.array([0.1, -0.2, 0.9])
    root_rot = axis_rotation(2, np.array(0.3)) @ axis_rotation(0, np.array(0.05))
    q = np.radians(rng.uniform(-25.0, 25.0, (2, 7)))
    q[:, 3] = np.radians(40.0)  # a bent knee, away from the straight-leg singularity
    _, _, _, _, tasks, _ = _batch(1, rng)
    tasks = Tasks(*(np.asarray(getattr(tasks, f))[0] for f in tasks.__dataclass_fields__))
    tasks = Tasks(**{**tasks.__dict__, "toe_yaw": np.full(2, toe_yaw)})
    h = 1.75
    err, state = _kernel_errors(root, root_rot, q, h, tasks)
    # the kernel's errors are the reference's (an independent check of the task rows)
    ref_err, _ = reference_residuals(reference_fk(LEG_GEOMETRY, root, root_rot, q,
                                                  np.array(h)), tasks)
    np.testing.assert_allclose(err, ref_err, atol=1e-14, rtol=0.0)
    jac = np.empty((2, 19, 8))
    ik_kernel.jacobian_row(*state, jac)
    eps = 1e-6
    for k in range(7):
        step = np.zeros((2, 7))
        step[:, k] = eps
        numeric = -(_kernel_errors(root, root_rot, q + step, h, tasks)[0]
                    - _kernel_errors(root, root_rot, q - step, h, tasks)[0]) / (2 * eps)
        np.testing.assert_allclose(jac[..., k], numeric, atol=1e-6)
    up = np.array([0.0, 0.0, eps])
    numeric_dz = -(_kernel_errors(root + up, root_rot, q, h, tasks)[0]
                   - _kernel_errors(root - up, root_rot, q, h, tasks)[0]) / (2 * eps)
    np.testing.assert_allclose(jac[..., 7], numeric_dz, atol=1e-6)


@pytest.mark.parametrize("blocks", [1, 2, 3, 7])
def test_parallel_blocks_give_the_serial_result(blocks: int,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """The rows split into ``blocks`` blocks, each with its own scratch, solve and place the
    legs exactly as the serial loop does (and as the NumPy reference, to TOL)."""
    rng = np.random.default_rng(11)
    n = 41  # not a multiple of any block count above
    root, root_rot, h, q_coach, tasks, active = _batch(n, rng, reach=0.05)
    q_start = q_coach + rng.normal(size=q_coach.shape) * 0.2
    args = (LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active, q_start)
    serial, serial_fk = solve(*args), leg_fk(LEG_GEOMETRY, root, root_rot, q_start, h)

    def split(_serial: object, parallel: Callable[..., None], _rows: int, _threshold: int,
              *kernel_args: object) -> None:
        parallel(blocks, *kernel_args)

    monkeypatch.setattr(ik_kernel, "run", split)
    split_sol, split_fk = solve(*args), leg_fk(LEG_GEOMETRY, root, root_rot, q_start, h)
    for field in ("q", "dz", "residual"):
        np.testing.assert_array_equal(getattr(split_sol, field), getattr(serial, field))
    for field in ("sites", "axes", "pivots", "foot_x", "toe_x", "foot_y"):
        np.testing.assert_array_equal(getattr(split_fk, field), getattr(serial_fk, field))
    _assert_same(split_sol, reference_solve(*args))


def _row(tasks: Tasks, sel: slice | tuple[slice, slice]) -> Tasks:
    return Tasks(**{f: getattr(tasks, f)[sel] for f in tasks.__dataclass_fields__})


def test_each_row_of_a_block_is_its_solve_alone() -> None:
    """A block's rows reuse one set of scratch arrays (allocated by the block's caller and
    borrowed, with the rows of every argument): each row's legs, pelvis offset and residual
    are exactly those of the row solved alone, whatever came before it in the block."""
    rng = np.random.default_rng(5)
    n = 9
    root, root_rot, h, q_coach, tasks, active = _batch(n, rng, reach=0.1, active_p=0.5)
    q_start = q_coach + rng.normal(size=q_coach.shape) * 0.3
    dz_start = rng.normal(size=n) * 0.02
    whole = solve(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active, q_start,
                  dz_start=dz_start)
    for r in range(n):
        s = slice(r, r + 1)
        one = solve(LEG_GEOMETRY, root[s], root_rot[s], h[s], q_coach[s], _row(tasks, s),
                    active[s], q_start[s], dz_start=dz_start[s])
        for field in ("q", "dz", "residual"):
            np.testing.assert_array_equal(getattr(one, field)[0], getattr(whole, field)[r])


def test_each_walker_of_a_chunk_is_its_solve_alone() -> None:
    """The same for the chunk's solve (frames in order, walkers in a block): a walker's
    frames solved among others are exactly its frames solved alone; a walker without legs
    before (NaN) starts from the coach, one with legs from them."""
    rng = np.random.default_rng(8)
    frames, walkers = 3, 4
    root, root_rot, h, q_coach, tasks, active = _batch(frames * walkers, rng, reach=0.05)

    def chunked(a: FloatArray) -> FloatArray:
        return a.reshape(frames, walkers, *a.shape[1:])

    root, root_rot, h, q_coach, active = (chunked(a) for a in (root, root_rot, h, q_coach,
                                                                active))
    tasks = Tasks(**{f: chunked(getattr(tasks, f)) for f in tasks.__dataclass_fields__})
    q_prev = q_coach[0] + rng.normal(size=q_coach[0].shape) * 0.1
    q_prev[1] = np.nan
    contact = rng.uniform(size=(frames, walkers, 2)) < 0.5
    dz_start = rng.normal(size=(frames, walkers)) * 0.01
    q, miss = solve_frames(LEG_GEOMETRY, root, root_rot, h, q_coach, tasks, active, q_prev,
                           contact, 2, 6, 0.002, 4, dz_start)
    for b in range(walkers):
        s = (slice(None), slice(b, b + 1))
        q_one, miss_one = solve_frames(LEG_GEOMETRY, root[s], root_rot[s], h[s], q_coach[s],
                                       _row(tasks, s), active[s], q_prev[b:b + 1],
                                       contact[s], 2, 6, 0.002, 4, dz_start[s])
        np.testing.assert_array_equal(q_one[:, 0], q[:, b])
        np.testing.assert_array_equal(miss_one[:, 0], miss[:, b])
