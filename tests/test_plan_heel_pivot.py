"""The point a swinging foot's toes turn up about (plan._heel_pivot, compiled in
plan_kernel.heel_pivot_rows) against its NumPy expression, to the bit, NaN and ties included,
and a hand-worked foot."""

from __future__ import annotations

import numpy as np

from freewalk.walking import plan


def test_heel_pivot_is_the_numpy_expression() -> None:
    rng = np.random.default_rng(9)
    foot = rng.normal(size=(3, 30, 2, 5, 3))
    foot[0, 0, 0, 0, 2] = np.nan  # a NaN heel
    foot[0, 0, 1, 3, 2] = np.nan  # a NaN extremity
    foot[1, 0, 0, 2, 2] = foot[1, 0, 0, 0, 2]  # a tie
    pts = foot[..., :4, :]  # (strided, as _targets passes them)
    want = pts[..., 0, :].copy()
    want[..., 2] = np.minimum(want[..., 2], np.minimum.reduce(pts[..., 2:, 2], axis=-1))
    got = plan._heel_pivot(pts)
    np.testing.assert_array_equal(got, want)
    assert np.isnan(got[0, 0, :, 2]).all()


def test_heel_lowered_to_the_lower_toes() -> None:
    pts = np.array([[[0.0, 0.1, 0.05], [0.1, 0.1, 0.0], [0.2, 0.1, -0.02], [0.25, 0.1, 0.01]],
                    [[0.0, 0.0, 0.0], [0.1, 0.0, 0.1], [0.2, 0.0, 0.2], [0.25, 0.0, 0.3]]])
    assert plan._heel_pivot(pts).tolist() == [[0.0, 0.1, -0.02], [0.0, 0.0, 0.0]]
