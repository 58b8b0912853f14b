"""The bit-for-bit comparison the compiled plan terms' tests make against the NumPy
expressions they replaced."""

from __future__ import annotations

from typing import Any

import numpy as np


def assert_same_bits(got: Any, want: Any) -> None:
    """The same shape and dtype; float64 values: NaN at the same places and every other
    value the same float64 (its sign of zero too); any other dtype: equal values."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape and got.dtype == want.dtype
    if want.dtype != np.float64:
        np.testing.assert_array_equal(got, want)
        return
    nan = np.isnan(want)
    np.testing.assert_array_equal(np.isnan(got), nan)
    np.testing.assert_array_equal(got[~nan].view(np.int64), want[~nan].view(np.int64))
