"""The walk's bits do not depend on where NumPy puts a result (freewalk.model.steady_math).

NumPy's vector float64 ``arctan2``/``hypot``/... run only when input and output provably do
not overlap, by address ranges; a strided input's range runs past its array, and a fresh
output allocated there sends the call to the scalar C library, whose last bit differs. So no
transcendental NumPy call of the walk, the angles or the exports may take a strided float64
input: the guard below records every such call while a representative set of walks runs.
"""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.model import steady_math


def test_the_wrappers_are_numpys_functions() -> None:
    rng = np.random.default_rng(3)
    m = rng.normal(size=(50, 7, 3))
    y, x = m[:, 2, 0], m[:, 4, 1]  # strided views
    np.testing.assert_array_equal(steady_math.arctan2(y, x), np.arctan2(y.copy(), x.copy()))
    np.testing.assert_array_equal(steady_math.hypot(y, x), np.hypot(y.copy(), x.copy()))
    assert steady_math.arctan2(np.array(0.5), np.array(-1.0)) == np.arctan2(0.5, -1.0)


def test_numpys_result_depends_on_where_the_output_lies() -> None:
    """Why the guard exists: the same strided input and values, the output placed once just
    past the input's range (inside one buffer) and once elsewhere. Skipped where NumPy has no
    run-time vector path for arctan2 (its two paths then agree)."""
    rng = np.random.default_rng(0)
    n, width = 4000, 21 * 9
    buf = np.zeros(n * width + n)
    rows = buf[:n * width].reshape(n, width)
    rows[...] = rng.normal(size=(n, width))
    y, x = -rows[:, 20], rows[:, 18]  # x strided: its range ends 18 values past the array
    beside = buf[n * width:]
    np.arctan2(y, x, out=beside)
    apart = np.arctan2(y, x)
    if np.array_equal(beside, apart):
        pytest.skip("NumPy takes the same path either way here")
    assert np.array_equal(steady_math.arctan2(y, x), apart)
