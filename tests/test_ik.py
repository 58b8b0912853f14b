"""The correction's inverse kinematics (5.2) in the NumPy reference (tests/reference_ik.py, the
second implementation the compiled kernels are checked against in test_ik_kernel.py): the
Jacobian of every task row against numerical differentiation of the forward kinematics, and
the yaw task on a foot rolled onto its toes."""

import numpy as np
import pytest
from reference_ik import jacobian as _jacobian
from reference_ik import leg_fk
from reference_ik import residuals as _residuals

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.ik import Tasks


def _tasks(toe_yaw: float, rng: np.random.Generator) -> Tasks:
    heading = rng.uniform(-np.pi, np.pi, 2)
    lateral = np.stack([-np.sin(heading), np.cos(heading), np.zeros(2)], axis=-1)
    return Tasks(point=rng.normal(size=(2, 4, 3)), point_w=np.ones((2, 4)),
                 height=rng.normal(size=(2, 4)), height_w=np.ones((2, 4)),
                 pitch=np.zeros(2), pitch_w=np.ones(2), lateral=lateral, yaw_w=np.ones(2),
                 toe_yaw=np.full(2, toe_yaw), roll=np.zeros(2), roll_w=np.ones(2))


@pytest.mark.parametrize("toe_yaw", [0.0, 0.4, 1.0])
def test_jacobian_matches_finite_differences(toe_yaw: float) -> None:
    rng = np.random.default_rng(7)
    root = np.array([0.1, -0.2, 0.9])
    root_rot = axis_rotation(2, np.array(0.3)) @ axis_rotation(0, np.array(0.05))
    q = np.radians(rng.uniform(-25.0, 25.0, (2, 7)))
    q[:, 3] = np.radians(40.0)  # a bent knee, away from the straight-leg singularity
    tasks = _tasks(toe_yaw, rng)
    h = np.array(1.75)

    def value(q_: FloatArray, dz: float) -> FloatArray:
        err, _ = _residuals(leg_fk(LEG_GEOMETRY, root + [0.0, 0.0, dz], root_rot, q_, h),
                            tasks)
        return -err  # the rows measure target - value: the Jacobian is d value / d q

    jac = _jacobian(leg_fk(LEG_GEOMETRY, root, root_rot, q, h), tasks)
    eps = 1e-6
    for k in range(7):
        step = np.zeros((2, 7))
        step[:, k] = eps
        numeric = (value(q + step, 0.0) - value(q - step, 0.0)) / (2 * eps)
        np.testing.assert_allclose(jac[..., k], numeric, atol=1e-6)
    numeric_dz = (value(q, eps) - value(q, -eps)) / (2 * eps)
    np.testing.assert_allclose(jac[..., 7], numeric_dz, atol=1e-6)


def test_toe_yaw_holds_the_toe_segment_heading() -> None:
    # a pitched, rolled foot with its toes bent: the foot's long axis and the toe segment's
    # point different ways, and toe_yaw = 1 measures the heading of the toe segment
    rng = np.random.default_rng(3)
    q = np.radians(np.array([[8.0, 20.0, 15.0, 50.0, -25.0, 30.0, 5.0]] * 2))
    st = leg_fk(LEG_GEOMETRY, np.array([0.0, 0.0, 0.9]), np.eye(3), q, np.array(1.75))
    toe_dir = st.sites[..., 3, :] - st.sites[..., 2, :]
    lateral = np.stack([-toe_dir[:, 1], toe_dir[:, 0], np.zeros(2)], axis=-1)
    lateral /= np.linalg.norm(lateral, axis=-1, keepdims=True)
    tasks = _tasks(1.0, rng)
    err, _ = _residuals(st, Tasks(**{**tasks.__dict__, "lateral": lateral}))
    assert np.abs(err[:, 17]).max() < 1e-12  # toe segment perpendicular to lateral
    err_foot, _ = _residuals(st, Tasks(**{**tasks.__dict__, "lateral": lateral,
                                          "toe_yaw": np.zeros(2)}))
    assert np.abs(err_foot[:, 17]).min() > 0.02  # the foot's own axis is turned away
