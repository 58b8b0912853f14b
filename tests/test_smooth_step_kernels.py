"""Session 16: :func:`freewalk.walking.smooth.smootherstep` and
:func:`~freewalk.walking.smooth.hermite_basis` of a C-contiguous float64 array in one
compiled pass (:func:`freewalk.walking.smooth_kernel.smootherstep_rows`,
:func:`~freewalk.walking.smooth_kernel.hermite_rows`): the same bits as their NumPy
expressions, written here as they were, on values inside and outside [0, 1], NaN, the
infinities and signed zeros, of any shape (a 0-d array, an empty one, a strided view that
takes the NumPy path)."""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.walking.smooth import hermite_basis, smootherstep


def _same_bits(a: FloatArray, b: FloatArray) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _smootherstep_numpy(u: FloatArray) -> FloatArray:
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))


def _hermite_numpy(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    u2 = u * u
    u3 = u2 * u
    return (1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2,
            u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2)


def _cases() -> list[FloatArray]:
    rng = np.random.default_rng(16)
    special = np.array([np.nan, np.inf, -np.inf, 0.0, -0.0, 1.0, 0.5, 1e-300, -2.0, 3.0])
    wide = rng.uniform(-0.5, 1.5, (40, 3, 2))
    return [wide, special, rng.uniform(0.0, 1.0, (1, 2)), np.asarray(0.25),
            np.zeros((0, 2)), wide[:, 1], wide.transpose(2, 0, 1)]


@pytest.mark.parametrize("k", range(7))
def test_smootherstep_is_the_numpy_expression(k: int) -> None:
    u = _cases()[k]
    with np.errstate(invalid="ignore"):
        want = _smootherstep_numpy(u)
    got = smootherstep(u)
    assert type(got) is np.ndarray and _same_bits(got, want)


@pytest.mark.parametrize("k", range(7))
def test_hermite_basis_is_the_numpy_expressions(k: int) -> None:
    u = _cases()[k]
    with np.errstate(invalid="ignore"):
        want = _hermite_numpy(u)
    got = hermite_basis(u)
    assert _same_bits(got[0], want[0]) and _same_bits(got[1], want[1])


def test_the_ends_of_the_smooth_steps() -> None:
    # (hand-worked: 0 and 1 at the ends, 1/2 in the middle; h0 from 1 to 0, h1 0 at both ends)
    u = np.array([0.0, 0.5, 1.0])
    assert smootherstep(u).tolist() == [0.0, 0.5, 1.0]
    h0, h1 = hermite_basis(u)
    assert h0.tolist() == [1.0, 0.5, 0.0] and h1[0] == 0.0 and h1[2] == 0.0
    assert h1[1] == 0.5 - 6.0 / 8 + 8.0 / 16 - 3.0 / 32
