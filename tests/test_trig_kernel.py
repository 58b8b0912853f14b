"""freewalk.model.trig_kernel's sine and cosine against independent references: 80-bit long
double (``np.sin`` of ``np.longdouble``, x87 on this machine) over dense grids, the hard
cases of the reduction and hypothesis floats, the error in ULP of the float64 result; the
identities the kernels rely on; libm's values beyond the range; a loop over an array calling
it vectorizes (LLVM's vector types in its IR, no libm call)."""

from __future__ import annotations

import math
import re
from fractions import Fraction
from typing import Any

import numba
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from freewalk.checks import FloatArray
from freewalk.model import trig_kernel as tk

LONG = np.finfo(np.longdouble).nmant >= 63
needs_long = pytest.mark.skipif(not LONG, reason="np.longdouble is not 80-bit here")
PI_50 = Fraction("3.14159265358979323846264338327950288419716939937510")
"""pi to 50 decimals (the published digits): the reference for the split of pi/2."""
MAX_ULP = 1.0
"""The largest error allowed, in units in the last place of the float64 result; measured:
0.85 (bench/bench_trig.py prints it beside libm's 0.52)."""


@numba.njit
def near_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    for i in range(x.size):
        s[i], c[i] = tk.sin_cos_near(x[i])


@numba.njit
def any_loop(x: FloatArray, s: FloatArray, c: FloatArray) -> None:
    for i in range(x.size):
        s[i], c[i] = tk.sin_cos(x[i])


def values(x: FloatArray, loop: object = any_loop) -> tuple[FloatArray, FloatArray]:
    x = np.ascontiguousarray(x, dtype=np.float64)
    s, c = np.empty_like(x), np.empty_like(x)
    loop(x, s, c)  # type: ignore[operator]
    return s, c


def ulp_error(v: FloatArray, exact: FloatArray) -> FloatArray:
    """|v - exact| in units of the spacing of float64 at the exact value (rounded to float64)."""
    unit = np.spacing(np.abs(exact.astype(np.float64))).astype(np.longdouble)
    return np.asarray(np.abs((v.astype(np.longdouble) - exact) / unit), dtype=np.float64)


def largest_errors(x: FloatArray) -> tuple[float, float]:
    s, c = values(x)
    xl = x.astype(np.longdouble)
    return float(ulp_error(s, np.sin(xl)).max()), float(ulp_error(c, np.cos(xl)).max())


def hard_cases() -> FloatArray:
    """The floats nearest to multiples k pi/2 (k up to the range's end) and their neighbours:
    where the reduction cancels most."""
    k = np.unique(np.concatenate([np.arange(1, 2000), np.geomspace(2000, tk.NEAR / (np.pi / 2),
                                                                    5000).astype(np.int64)]))
    centre = (k.astype(np.longdouble) * (np.longdouble(np.pi) / 2)).astype(np.float64)
    near = [centre]
    for _ in range(3):
        near.append(np.nextafter(near[-1], np.inf))
    below = [np.nextafter(centre, -np.inf)]
    x = np.concatenate(near + below)
    x = x[np.abs(x) <= tk.NEAR]
    return np.concatenate([x, -x])


def test_split_of_half_pi_is_exact_in_its_parts() -> None:
    parts = (tk.HALF_PI_1, tk.HALF_PI_2, tk.HALF_PI_3)
    total = sum((Fraction(p) for p in parts), Fraction(0))
    assert abs(total - PI_50 / 2) < Fraction(1, 2**118)
    for p in parts[:2]:
        num, den = Fraction(p).numerator, Fraction(p).denominator
        assert den & (den - 1) == 0  # a dyadic rational
        assert num.bit_length() <= 33  # k * p exact for k < 2**20
    assert float(2 * tk.half_pi()) == math.pi
    assert float(2 / PI_50) == tk.TWO_OVER_PI


def test_taylor_coefficients() -> None:
    assert tk.S3 == -1 / 6 and tk.C4 == 1 / 24 and tk.S5 == 1 / 120
    assert tk.S15 == -1 / 1307674368000 and tk.S17 == 1 / 355687428096000
    assert tk.C14 == -1 / 87178291200 and tk.C16 == 1 / 20922789888000


@needs_long
@pytest.mark.parametrize("lo, hi, n", [(-math.pi / 4, math.pi / 4, 400_001),
                                       (-2 * math.pi, 2 * math.pi, 1_000_001),
                                       (-100.0, 100.0, 1_000_001)])
def test_dense_grid_within_one_ulp(lo: float, hi: float, n: int) -> None:
    x = np.linspace(lo, hi, n)
    es, ec = largest_errors(x)
    print(f"[{lo:.3g}, {hi:.3g}] sin {es:.3f} ULP, cos {ec:.3f} ULP")
    assert es <= MAX_ULP and ec <= MAX_ULP


@needs_long
def test_random_over_the_range_within_one_ulp() -> None:
    x = np.random.default_rng(12).uniform(-tk.NEAR, tk.NEAR, 1_000_000)
    es, ec = largest_errors(x)
    assert es <= MAX_ULP and ec <= MAX_ULP


@needs_long
def test_near_multiples_of_half_pi_within_one_ulp() -> None:
    es, ec = largest_errors(hard_cases())
    assert es <= MAX_ULP and ec <= MAX_ULP


@needs_long
@given(st.floats(-tk.NEAR, tk.NEAR, allow_nan=False))
def test_hypothesis_floats_within_one_ulp(x: float) -> None:
    s, c = tk.sin_cos(x)
    xl = np.longdouble(x)
    assert ulp_error(np.array([s]), np.array([np.sin(xl)]))[0] <= MAX_ULP
    assert ulp_error(np.array([c]), np.array([np.cos(xl)]))[0] <= MAX_ULP
    assert tk.sin(x) == s and tk.cos(x) == c


def test_identities_bit_for_bit() -> None:
    x = np.concatenate([np.linspace(0, 50, 200_001), hard_cases(),
                        np.random.default_rng(3).uniform(0, tk.NEAR, 100_000)])
    s, c = values(x)
    sn, cn = values(-x)
    assert np.array_equal(sn.view(np.int64), (-s).view(np.int64))
    assert np.array_equal(cn.view(np.int64), c.view(np.int64))
    assert np.abs(s).max() <= 1.0 and np.abs(c).max() <= 1.0
    assert tk.sin_cos(0.0) == (0.0, 1.0) and math.copysign(1.0, tk.sin_cos(0.0)[0]) == 1.0
    assert tk.sin_cos(-0.0) == (0.0, 1.0) and math.copysign(1.0, tk.sin_cos(-0.0)[0]) == -1.0
    tiny = np.array([5e-324, 1e-300, 1e-160, 1e-9])
    ts, tc = values(tiny)
    assert np.array_equal(ts, tiny) and np.array_equal(tc, np.ones(4))


def test_beyond_the_range_libm() -> None:
    x = np.array([tk.NEAR * (1 + 1e-15), 1e6, -3.5e7, 1e300, -1e308, 2.0**60])
    s, c = values(x)
    assert np.array_equal(s, np.sin(x)) and np.array_equal(c, np.cos(x))
    s, c = values(np.array([np.inf, -np.inf, np.nan]))
    assert np.isnan(s).all() and np.isnan(c).all()
    # the range's edge itself is in range and accurate
    assert abs(tk.sin_cos(tk.NEAR)[0] - math.sin(tk.NEAR)) <= 2 * np.spacing(1.0)


def test_a_loop_calling_it_vectorizes() -> None:
    values(np.linspace(-1.0, 1.0, 64), near_loop)
    loop: Any = near_loop
    ir = loop.inspect_llvm(loop.signatures[0])
    assert re.search(r"<(4|8) x double>", ir)
    assert not re.search(r"call [^\n]*@(sin|cos|sincos)\b", ir)
