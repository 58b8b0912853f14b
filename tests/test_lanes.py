"""The sines and cosines four at a time (:mod:`freewalk.model.lanes`, session 21): glibc's
libmvec within its documented 4 ulp of NumPy's ``np.sin`` / ``np.cos`` on random angles of
the pass's range and on the edge angles, and libm's scalar calls, NumPy's bits, where the
library is absent (a finder that finds nothing)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba
import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model import lanes

F = TypeVar("F", bound=Callable[..., Any])
ULP = 4.0
"""libmvec's documented maximum error of ``sin`` and ``cos``."""


def njit(f: F) -> F:
    """numba's ``njit`` (no cache: the intrinsics chosen in the test) keeping ``f``'s
    signature for mypy."""
    return cast(F, numba.njit(error_model="numpy")(f))


def _runner(available: bool) -> Callable[[FloatArray, FloatArray, FloatArray, FloatArray,
                                          FloatArray], None]:
    """A compiled loop writing the lanes' sines and cosines of ``x`` (its size a multiple of
    4) three ways: ``sin4``, ``cos4`` and ``cos_sin4`` (libmvec's where ``available``)."""
    sin4, cos4, cos_sin4 = lanes.chosen(available)[:3]

    @njit
    def run(x: FloatArray, s: FloatArray, c: FloatArray, s2: FloatArray, c2: FloatArray
            ) -> None:
        for i in range(0, x.size, 4):
            s[i], s[i + 1], s[i + 2], s[i + 3] = sin4(x[i], x[i + 1], x[i + 2], x[i + 3])
            c[i], c[i + 1], c[i + 2], c[i + 3] = cos4(x[i], x[i + 1], x[i + 2], x[i + 3])
            (c2[i], c2[i + 1], c2[i + 2], c2[i + 3]), (s2[i], s2[i + 1], s2[i + 2],
                                                       s2[i + 3]) = cos_sin4(
                x[i], x[i + 1], x[i + 2], x[i + 3])
    return run


def _lanes(x: FloatArray, available: bool) -> tuple[FloatArray, FloatArray]:
    """The sines and cosines of ``x`` in the lanes (each both ways: the same bits)."""
    s, c, s2, c2 = (np.empty_like(x) for _ in range(4))
    _runner(available)(x, s, c, s2, c2)
    assert np.array_equal(s.view(np.int64), s2.view(np.int64))
    assert np.array_equal(c.view(np.int64), c2.view(np.int64))
    return s, c


def _ulps(got: FloatArray, want: FloatArray) -> FloatArray:
    """|got - want| in units in the last place of ``want`` (the smallest subnormal's at 0);
    equal NaNs, or equal infinities, count 0."""
    same = (got == want) | (np.isnan(got) & np.isnan(want))
    with np.errstate(invalid="ignore"):
        return np.where(same, 0.0, np.abs(got - want) / np.spacing(np.abs(want)))


def _angles() -> FloatArray:
    """Random angles of the pass's ranges: joint angles of -pi to pi (degrees turned to
    radians), and the Appendix A cycle angles 2 pi (2 t% + a) of walks up to an hour at 2
    cycles a second (|x| < 1e5)."""
    rng = np.random.default_rng(21)
    return np.concatenate([rng.uniform(-math.pi, math.pi, 40_000),
                           rng.uniform(-1e5, 1e5, 40_000), rng.normal(0.0, 0.3, 40_000)])


EDGES = np.array([0.0, -0.0, 1e-300, -1e-300, 5e-324, 1e-8, math.pi / 2, math.pi,
                  3 * math.pi / 2, 2 * math.pi, -math.pi / 2, -math.pi, 100 * math.pi,
                  1e6 * math.pi / 2, 1e22, 1e300, -1e300, 2.0 ** 1000, math.inf, -math.inf,
                  math.nan, 0.0, 0.0, 0.0])
"""Zeros of both signs, tiny and subnormal angles, multiples of pi/2 (whose sines or cosines
are tiny, not 0), huge angles (the argument reduction's slow path) and non-finite ones (the
size a multiple of 4)."""


@pytest.mark.skipif(not lanes.MVEC, reason="no libmvec here (the fallback is tested below)")
@pytest.mark.parametrize("x", [_angles(), EDGES], ids=["random", "edges"])
def test_the_lanes_are_within_four_ulp_of_numpy(x: FloatArray) -> None:
    s, c = _lanes(x, True)
    with np.errstate(invalid="ignore"):
        want_s, want_c = np.sin(x), np.cos(x)
    assert _ulps(s, want_s).max() <= ULP
    assert _ulps(c, want_c).max() <= ULP
    assert np.abs(s).max(initial=0.0, where=np.isfinite(s)) <= 1.0


@pytest.mark.skipif(not lanes.MVEC, reason="no libmvec here")
def test_the_lanes_keep_a_zeros_sign_and_give_nan_off_the_finite() -> None:
    s, c = _lanes(EDGES, True)
    assert math.copysign(1.0, s[1]) == -1.0 and math.copysign(1.0, s[0]) == 1.0
    assert c[0] == c[1] == 1.0
    assert s[2] == 1e-300 and c[2] == 1.0
    assert np.isnan(s[-6:-3]).all() and np.isnan(c[-6:-3]).all()


def test_without_the_library_the_lanes_are_libms_calls() -> None:
    assert not lanes.mvec_available(lambda name: None)
    assert lanes.chosen(False) != lanes.chosen(True)
    x = np.concatenate([_angles(), EDGES])
    s, c = _lanes(x, False)
    # (numba's math.sin and math.cos, libm's: NumPy's bits on this machine, zeros' signs too)
    with np.errstate(invalid="ignore"):
        pairs = ((s, np.sin(x)), (c, np.cos(x)))
    for got, want in pairs:
        finite = np.isfinite(want)
        assert np.array_equal(got[finite].view(np.int64), want[finite].view(np.int64))
        assert np.isnan(got[~finite]).all()


def test_a_library_that_fails_to_load_is_not_used() -> None:
    assert not lanes.mvec_available(lambda name: "/nonexistent/libmvec.so.1")


def test_a_samples_appendix_a_trajectories_are_the_formulas_in_the_lanes() -> None:
    from freewalk.model.trajectories import kernel as tk

    rng = np.random.default_rng(5)
    points = np.full(6, 2, np.int64)
    kt, ky = np.tile([0.1, 0.6], (6, 1)), rng.uniform(-20.0, 20.0, (6, 2))
    shoulder, row = np.array([3.0, 7.0]), np.empty(19)
    for t, v, d in zip(rng.uniform(-3.0, 500.0, 300), rng.uniform(0.1, 2.9, 300),
                       rng.uniform(0.5, 0.7, 300), strict=True):
        tk.sample_row(points, shoulder, t, v, d, np.ones(6), kt, ky, row)
        # (the paper's formulas, NumPy's sines and cosines)
        want = [tk.vertical_at(t, v), tk.lateral_at(t, v), tk.forward_at(t, v, d),
                tk.pelvis_tilt_at(t, v), tk.pelvis_list_at(t, v), tk.pelvis_torsion_at(t, v)]
        np.testing.assert_allclose(row[:6], want, rtol=0, atol=1e-14)
        np.testing.assert_allclose(
            row[15:17], [3.0 - 3.5 * v - 7.0 * v * math.cos(2 * math.pi * t),
                         3.0 - 3.5 * v - 7.0 * v * math.cos(2 * math.pi * (t + 0.5))],
            rtol=0, atol=1e-12)


def _inverse_runner(available: bool) -> Callable[[FloatArray, FloatArray, FloatArray,
                                                  FloatArray, FloatArray], None]:
    """A compiled loop writing the lanes' ``atan2(y, x)`` and ``asin(a)`` (sizes a multiple
    of 4): :func:`freewalk.model.lanes.atan2_4` and ``asin4`` (libmvec's where
    ``available``)."""
    asin4, atan2_4 = lanes.chosen(available)[3:]

    @njit
    def run(y: FloatArray, x: FloatArray, a: FloatArray, t: FloatArray, s: FloatArray
            ) -> None:
        for i in range(0, y.size, 4):
            t[i], t[i + 1], t[i + 2], t[i + 3] = atan2_4(y[i], y[i + 1], y[i + 2], y[i + 3],
                                                         x[i], x[i + 1], x[i + 2], x[i + 3])
            s[i], s[i + 1], s[i + 2], s[i + 3] = asin4(a[i], a[i + 1], a[i + 2], a[i + 3])
    return run


def _inverses(y: FloatArray, x: FloatArray, a: FloatArray, available: bool
              ) -> tuple[FloatArray, FloatArray]:
    """The lanes' atan2(y, x) and asin(a)."""
    t, s = np.empty_like(y), np.empty_like(a)
    _inverse_runner(available)(y, x, a, t, s)
    return t, s


def _inverse_arguments() -> tuple[FloatArray, FloatArray, FloatArray]:
    """Random (y, x) of the split's range (entries of a rotation, -1 to 1), of wide ranges of
    magnitude, and random sines a in [-1, 1] (uniform, and near +-1 and 0)."""
    rng = np.random.default_rng(12)
    n = 40_000
    y = np.concatenate([rng.uniform(-1.0, 1.0, n), rng.normal(0.0, 1.0, n)
                        * 10.0 ** rng.uniform(-300.0, 300.0, n)])
    x = np.concatenate([rng.uniform(-1.0, 1.0, n), rng.normal(0.0, 1.0, n)
                        * 10.0 ** rng.uniform(-300.0, 300.0, n)])
    a = np.concatenate([rng.uniform(-1.0, 1.0, n), 1.0 - rng.uniform(0.0, 1e-6, n // 2),
                        -1.0 + rng.uniform(0.0, 1e-6, n // 2)])
    return y, x, a


INF, NAN = math.inf, math.nan
_PAIRS = [(0.0, 0.0), (-0.0, 0.0), (0.0, -0.0), (-0.0, -0.0), (0.0, 1.0), (-0.0, 1.0),
          (0.0, -1.0), (-0.0, -1.0), (1.0, 0.0), (-1.0, 0.0), (1.0, -0.0), (5e-324, 1.0),
          (1e-300, -1.0), (1.0, 1e-300), (1e300, 1e-300), (1e-300, 1e300), (INF, 1.0),
          (-INF, 1.0), (1.0, INF), (1.0, -INF), (-1.0, INF), (-1.0, -INF), (INF, INF),
          (INF, -INF), (-INF, INF), (-INF, -INF), (NAN, 1.0), (1.0, NAN), (NAN, NAN),
          (1.0, 1.0), (-1.0, -1.0), (0.0, 0.0)]
EDGE_Y, EDGE_X = (np.array(v) for v in zip(*_PAIRS, strict=True))
"""atan2's edge arguments: zeros of both signs on both sides, tiny, subnormal and huge
ratios, infinities, NaN (C99's special cases; the size a multiple of 4)."""
EDGE_A = np.array([0.0, -0.0, 1.0, -1.0, 5e-324, -5e-324, 1e-300, 1e-8, 0.5, -0.5,
                   np.nextafter(1.0, 0.0), np.nextafter(-1.0, 0.0), np.nextafter(1.0, 2.0),
                   -2.0, INF, -INF, NAN, 1e-16, 0.0, 0.0] + [0.0] * 12)
"""asin's edge arguments: signed zeros, tiny and subnormal ones, |a| = 1 and its
neighbours, beyond 1 (NaN), infinities and NaN (as many as :data:`EDGE_Y`)."""


@pytest.mark.skipif(not lanes.MVEC, reason="no libmvec here (the fallback is tested below)")
@pytest.mark.parametrize("args", [_inverse_arguments(), (EDGE_Y, EDGE_X, EDGE_A)],
                         ids=["random", "edges"])
def test_the_inverse_lanes_are_within_four_ulp_of_numpy(
        args: tuple[FloatArray, FloatArray, FloatArray]) -> None:
    y, x, a = args
    t, s = _inverses(y, x, a, True)
    with np.errstate(invalid="ignore"):
        want_t, want_s = np.arctan2(y, x), np.arcsin(a)
    assert _ulps(t, want_t).max() <= ULP
    assert _ulps(s, want_s).max() <= ULP
    # NaN exactly where NumPy's is; zeros and infinities' exact results with their signs
    assert np.array_equal(np.isnan(t), np.isnan(want_t))
    assert np.array_equal(np.isnan(s), np.isnan(want_s))
    exact = (want_t == 0.0) | ~np.isfinite(y) | (x == 0.0)
    assert np.array_equal(np.signbit(t[exact]), np.signbit(want_t[exact]))
    exact = (want_s == 0.0) | (np.abs(a) == 1.0)
    assert np.array_equal(s[exact].view(np.int64), want_s[exact].view(np.int64))


def test_the_split_of_a_right_angle_is_exact_in_the_lanes() -> None:
    # (hand-worked: atan2 of (1, 0), (0, -1), (-1, 0); asin of 1 and -1; pi's double)
    t, s = _inverses(np.array([1.0, 0.0, -1.0, 0.0]), np.array([0.0, -1.0, 0.0, 1.0]),
                     np.array([1.0, -1.0, 0.0, -0.0]), lanes.MVEC)
    np.testing.assert_array_equal(t, [math.pi / 2, math.pi, -math.pi / 2, 0.0])
    np.testing.assert_array_equal(s, [math.pi / 2, -math.pi / 2, 0.0, -0.0])
    assert np.signbit(s[3])


def test_without_the_library_the_inverse_lanes_are_libms_calls() -> None:
    y, x, a = (np.concatenate(v) for v in zip(_inverse_arguments(), (EDGE_Y, EDGE_X, EDGE_A),
                                              strict=True))
    y, x, a = y[:80_000], x[:80_000], a[:80_000]
    t, s = _inverses(y, x, a, False)
    # (numba's math.atan2 and math.asin, libm's: NumPy's bits on this machine)
    with np.errstate(invalid="ignore"):
        pairs = ((t, np.arctan2(y, x)), (s, np.arcsin(a)))
    for got, want in pairs:
        finite = ~np.isnan(want)
        assert np.array_equal(got[finite].view(np.int64), want[finite].view(np.int64))
        assert np.isnan(got[~finite]).all()


def _quad_runner(available: bool) -> Callable[..., None]:
    """A compiled loop of four angles at a time: their cosines, sines, arcsines (of their
    sines) and atan2 (of their sines and cosines) as quads (:func:`lanes.cos_q` ...) into
    ``q`` (4, N) and by the four-lane calls (:func:`lanes.cos_sin4` ...) into ``w``; and
    ``x y + z - x``, ``2 - x``, ``-x`` and the clamp to [-1, 1] of ``3 x`` as quads into
    ``a`` (4, N) and row by row in floats into ``b``."""
    cos_q, sin_q, asin_q, atan2_q = lanes.chosen_quad(available)
    cos_sin4, asin4, atan2_4 = (lanes.chosen(available)[k] for k in (2, 3, 4))
    quad, lane_of, clamp_unit = lanes.quad, lanes.lane_of, lanes.clamp_unit

    @njit
    def run(x: FloatArray, y: FloatArray, q: FloatArray, w: FloatArray, a: FloatArray,
            b: FloatArray) -> None:
        for i in range(0, x.size, 4):
            v = quad(x[i], x[i + 1], x[i + 2], x[i + 3])
            u = quad(y[i], y[i + 1], y[i + 2], y[i + 3])
            c, s = cos_q(v), sin_q(v)
            outs = (c, s, asin_q(s), atan2_q(s, c))
            maths = (v * u + v - u, 2.0 - v, -v, clamp_unit(v * 3.0))
            for k in range(4):
                for m in range(4):
                    q[m, i + k] = lane_of(outs[m], k)
                    a[m, i + k] = lane_of(maths[m], k)
            (c0, c1, c2, c3), (s0, s1, s2, s3) = cos_sin4(x[i], x[i + 1], x[i + 2], x[i + 3])
            w[0, i], w[0, i + 1], w[0, i + 2], w[0, i + 3] = c0, c1, c2, c3
            w[1, i], w[1, i + 1], w[1, i + 2], w[1, i + 3] = s0, s1, s2, s3
            w[2, i], w[2, i + 1], w[2, i + 2], w[2, i + 3] = asin4(s0, s1, s2, s3)
            w[3, i], w[3, i + 1], w[3, i + 2], w[3, i + 3] = atan2_4(s0, s1, s2, s3, c0, c1,
                                                                     c2, c3)
            for k in range(4):
                t, z = x[i + k], y[i + k]
                b[0, i + k] = t * z + t - z
                b[1, i + k] = 2.0 - t
                b[2, i + k] = -t
                b[3, i + k] = min(max(t * 3.0, -1.0), 1.0)
    return run


@pytest.mark.parametrize("available", [True, False])
def test_four_walkers_a_vector_are_the_lanes_and_floats_bit_for_bit(available: bool) -> None:
    # (session 24: pose_kernel.pose_quad computes four rows' numbers as one quad each; every
    # lane must be what the row alone gives)
    if available and not lanes.MVEC:
        pytest.skip("no libmvec here")
    x = np.concatenate([_angles()[::30], EDGES])
    y = np.random.default_rng(4).normal(0.0, 2.0, x.size)
    y[:4] = -0.0  # (zeros' signs through the sums)
    q, w, a, b = (np.empty((4, x.size)) for _ in range(4))
    _quad_runner(available)(x, y, q, w, a, b)
    assert np.array_equal(q.view(np.int64), w.view(np.int64))
    assert np.array_equal(a.view(np.int64), b.view(np.int64))
    assert np.isnan(q[0, -6:-3]).all()  # (the non-finite angles' lanes, NaN both ways)
