"""The borrowed view of the compiled kernels (model/fk_kernel.borrowed): the same array, its
rows read and written through it, its views' reference counting skipped."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.fk_kernel import borrowed

F = TypeVar("F", bound=Callable[..., Any])


def njit(f: F) -> F:
    """numba's ``njit`` keeping ``f``'s signature for mypy (numba's stubs take a bare
    ``@numba.njit`` for its decorator factory)."""
    return cast(F, numba.njit(f))


@njit
def _rows_through(a: FloatArray, b: FloatArray) -> float:
    """Row r of ``b`` = 2 * row r of ``a`` + r, through borrowed views; the sum of ``a``
    read through them."""
    a, b = borrowed(a), borrowed(b)
    total = 0.0
    for r in range(a.shape[0]):
        row, out = a[r], b[r]
        for j in range(row.shape[0]):
            out[j] = 2.0 * row[j] + r
            total += row[j]
    return total


@njit
def _shape_of(a: FloatArray) -> tuple[int, int, int]:
    v = borrowed(a)
    return v.shape[0], v.shape[1], v[1].shape[0]


def test_a_borrowed_array_reads_and_writes_its_data() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(50, 7))
    b = np.zeros((50, 7))
    total = _rows_through(a, b)
    assert np.isclose(total, a.sum(), rtol=1e-12)
    np.testing.assert_array_equal(b, 2.0 * a + np.arange(50)[:, None])


def test_a_borrowed_view_keeps_shape_and_strides() -> None:
    a = np.zeros((4, 5, 3))[:, ::2]  # not contiguous: strides are kept
    assert _shape_of(a) == (4, 3, 3)
    b = np.zeros((6, 4))
    _rows_through(np.ones((6, 4)), b)
    assert (b == 2.0 + np.arange(6)[:, None]).all()
