"""The swinging foot's clearance lift (plan._clearance) against its NumPy expression: the
log-sum-exp of the points' shortfalls below ``clear`` then a softplus, to the bit (the
exponentials' sums compiled in plan_kernel.sum_rows in the reduction's order), and a
hand-worked foot."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking import plan, plan_kernel


def reference(pts: FloatArray, ground: FloatArray, clear: FloatArray) -> FloatArray:
    w = plan.CLEAR_SOFTNESS
    short = ground + clear[..., None] - pts[..., 2]
    top = short.max(axis=-1)
    lse = top + w * np.log(np.exp((short - top[..., None]) / w).sum(axis=-1))
    return np.asarray(w * np.logaddexp(0.0, lse / w))


def test_clearance_is_the_numpy_expression() -> None:
    rng = np.random.default_rng(4)
    for p in (2, 4):
        pts = rng.normal(size=(3, 40, 2, p, 3)) * 0.02
        ground = rng.normal(size=(3, 40, 2, p)) * 0.01
        clear = rng.uniform(0.0, 0.03, size=(3, 40, 2))
        got = plan._clearance(pts, ground, clear)
        want = reference(pts, ground, clear)
        assert got.shape == (3, 40, 2)
        # (the kernel's softplus is the C library's, not NumPy's logaddexp: within rounding)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_sum_rows_adds_left_to_right_as_numpy() -> None:
    rng = np.random.default_rng(6)
    for p in (2, 3, 4, 7):
        x = np.exp(rng.normal(size=(5000, p)) * 4)
        out = np.empty(5000)
        plan_kernel.sum_rows(x, out)
        np.testing.assert_array_equal(out, np.add.reduce(x, axis=-1))


def test_a_foot_well_above_its_clearance_is_not_lifted_and_one_below_is() -> None:
    w = plan.CLEAR_SOFTNESS
    pts = np.zeros((2, 4, 3))
    pts[0, :, 2] = 0.5  # half a metre up
    pts[1, :, 2] = -0.1  # all four points 0.1 m short of the floor
    lift = plan._clearance(pts, np.zeros((2, 4)), np.zeros(2))
    assert lift[0] < 1e-12
    # four equal shortfalls: their smooth maximum is 0.1 + w log 4, then a softplus of it
    assert abs(lift[1] - (0.1 + w * np.log(4.0))) < 1e-3
