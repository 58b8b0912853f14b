"""The plan's distances between points (plan._distance, compiled in
plan_kernel.distance_rows) against NumPy's norm of the difference, to the bit, in 3-D and
horizontally, for strided and broadcast points."""

from __future__ import annotations

import numpy as np

from freewalk.walking import plan


def test_distance_is_numpys_norm_of_the_difference_to_the_bit() -> None:
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(4, 50, 2, 4, 3))
    a = pts[..., 3, :]  # strided
    b = rng.normal(size=(4, 50, 2, 3))
    for axes in (2, 3):
        d = (a - b)[..., :axes]
        want = np.sqrt(np.add.reduce(d * d, axis=-1))
        got = plan._distance(a, b, axes)
        assert got.shape == (4, 50, 2)
        np.testing.assert_array_equal(got, want)
    # broadcast: one point against many
    c = rng.normal(size=3)
    np.testing.assert_array_equal(plan._distance(b, c), np.linalg.norm(b - c, axis=-1))


def test_distance_of_hand_worked_points() -> None:
    a = np.array([[3.0, 4.0, 12.0], [1.0, 1.0, 1.0]])
    b = np.zeros(3)
    assert plan._distance(a, b).tolist() == [13.0, np.sqrt(3.0)]
    assert plan._distance(a, b, 2).tolist() == [5.0, np.sqrt(2.0)]
