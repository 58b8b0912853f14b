"""Session 18's fused calls of the pivot and the swing's lift (pivotlift) against what they
replaced, to the bit (int64 views equal, NaN's bits and the sign of zero too):

- ``swing_lift_kernel.swing_lift_rows`` against session 17's three passes about NumPy's
  ``np.exp``, the rows' sum and ``np.log`` of the clearance and the floor's
  ``np.logaddexp(0, x)``;
- ``pivot_kernel.pivot_rest`` against ``pivot_mid``, NumPy's ``u ** 4`` and ``pivot_tail``;
- numba's ``math.exp``, ``math.log``, ``np.logaddexp`` and ``math.pow(u, 4.0)`` against
  NumPy's on random arguments (NaN, infinities, zeros of both signs, subnormals among them).

The kernels' arguments are those ``plan._swing_lift`` and ``plan._pivot`` pass them: random
chunks (NaN among the inputs, both sides of each branch: feet cleared or none swinging, the
hover ramped or not; with and without a batch axis, and two) and every chunk of real walks
(a Walker and a crowd at constraint 3, and 5 on the bumpy ramp)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

import numba
import numpy as np
import pytest
from test_pivot_kernel import VARIANTS, random_chunk
from test_plan_swing_lift import _namespace_copy, random_swing

import freewalk.walking.pivot_kernel as pivot_kernel
import freewalk.walking.swing_lift_kernel as swing_lift_kernel
from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker


def assert_bits(got: Any, want: Any) -> None:
    """The same shape and dtype and the same bits (float64: int64 views, NaN's too)."""
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape and got.dtype == want.dtype
    if want.dtype == np.float64:
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
    else:
        np.testing.assert_array_equal(got, want)


def _copies(args: tuple[Any, ...]) -> list[Any]:
    """A kernel's arguments, its arrays copied."""
    return [a.copy() if isinstance(a, np.ndarray) else a for a in args]


def numpy_swing_lift_rows(args: tuple[Any, ...]) -> tuple[FloatArray, ...]:
    """Session 17's ``plan._swing_lift`` calls on copies of ``swing_lift_rows``'s
    arguments: ``lift_rows``, NumPy's ``log(sum(exp))`` where it cleared a foot,
    ``floor_arg_rows``, NumPy's ``logaddexp(0, arg)``, ``floor_rows``. Returns the points
    and the two lifts."""
    import freewalk.walking.plan_kernel as plan_kernel

    (contact, phase, part, dz, raised, carried, since, free, ground, clear, pitch, uneven,
     phases, lift_consts, floor_consts, pts, swing, landed) = _copies(args)
    rows, n = pts.shape[0], pts.shape[1]
    scaled, top, log_sum = np.empty((rows, n)), np.empty(rows), np.empty(rows)
    wide = np.empty(rows)
    cleared = swing_lift_kernel.lift_rows(
        contact, phase, part, dz, raised, carried, since, free, ground, clear, pitch, uneven,
        phases, lift_consts, pts, swing, landed, scaled, top, wide)
    if cleared:
        plan_kernel.sum_rows(np.exp(scaled), log_sum)
        log_sum = np.log(log_sum)
    swing_lift_kernel.floor_arg_rows(pts, ground, free, contact, top, log_sum, cleared,
                                     floor_consts, wide, scaled)
    swing_lift_kernel.floor_rows(ground, contact, np.logaddexp(0.0, scaled), floor_consts, pts)
    return pts, swing, landed


def numpy_pivot_rest(args: tuple[Any, ...]) -> tuple[FloatArray, ...]:
    """``pivot_mid``, NumPy's ``u ** 4`` (with the ramp) and ``pivot_tail`` on copies of
    ``pivot_rest``'s arguments, as ``plan._pivot`` called them in session 17. Returns the
    weights, the pivots, the swung flags and where the pivots are held."""
    (anchors, sites, heel_z, sig, level, since, phase, stance, heights, reach, pivots,
     ground_s, ground_a, contact, was_on, was_swung, consts, strike, ramp, width, ease_consts,
     held_consts, slow_consts, weights, at, swung, held, stretch_w, low_share,
     low) = _copies(args)
    above, hover, u = np.empty(at.shape), np.empty(at.shape), np.empty(at.shape)
    slow = np.empty(swung.shape)
    pivot_kernel.pivot_mid(anchors, sites, heel_z, sig, level, since, phase, stance, heights,
                           reach, pivots, ground_s, ground_a, contact, was_on, was_swung,
                           consts, strike, ramp, width, weights, at, above, swung, slow,
                           stretch_w, u.reshape(-1), low_share, low)
    power = u ** 4 if ramp else u
    pivot_kernel.pivot_tail(anchors, sites, above, u.reshape(-1), power.reshape(-1), ramp,
                            width, weights, contact, swung, since, slow, ease_consts,
                            held_consts, slow_consts, hover, np.empty(swung.shape), held)
    return weights, at, swung, held, stretch_w, low


def spy_checks(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Make each call of ``swing_lift_rows`` and ``pivot_rest`` also check its outputs
    against :func:`numpy_swing_lift_rows` and :func:`numpy_pivot_rest`; the counts of
    checked calls (swing lifts, pivots)."""
    counts = [0, 0]

    def spy(kernel: Callable[..., None], reference: Callable[..., tuple[FloatArray, ...]],
            outputs: tuple[int, ...], slot: int) -> Callable[..., None]:
        def checked(*args: Any) -> None:
            want = reference(args)
            kernel(*args)
            for i, w in zip(outputs, want, strict=True):
                assert_bits(args[i], w)
            counts[slot] += 1
        return checked

    monkeypatch.setattr(swing_lift_kernel, "swing_lift_rows", spy(
        swing_lift_kernel.swing_lift_rows, numpy_swing_lift_rows, (15, 16, 17), 0))
    monkeypatch.setattr(pivot_kernel, "pivot_rest", spy(
        pivot_kernel.pivot_rest, numpy_pivot_rest, (23, 24, 25, 26, 27, 29), 1))
    return counts


SHAPES = [(5, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)]


@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")
@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("uneven, phases", [(False, False), (True, False), (False, True)])
@pytest.mark.parametrize("swinging", [True, False])
def test_swing_lift_rows_is_the_passes_about_numpy_to_the_bit(
        shape: tuple[int, ...], uneven: bool, phases: bool, swinging: bool,
        monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(18)
    counts = spy_checks(monkeypatch)
    for _ in range(8):
        ch, tg, rel, dz = random_swing(rng, shape, uneven, phases, swinging)
        # (strike pitches either side of CLEAR_PUSH_PITCH: the clearance widened in part)
        plan._swing_lift(cast(plan.Chunk, ch), _namespace_copy(tg, tg.points.copy()), rel, dz,
                         rng.uniform(-0.3, 0.3, size=shape))
    assert counts[0] == 8


@pytest.mark.filterwarnings("ignore:invalid value encountered in logaddexp")  # (NaN pitches)
@pytest.mark.parametrize("shape", [(6, 5, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("variant", VARIANTS, ids=repr)
def test_pivot_rest_is_the_passes_about_numpy_to_the_bit(
        shape: tuple[int, ...], variant: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(18)
    counts = spy_checks(monkeypatch)
    for _ in range(6):
        plan._pivot(random_chunk(rng, shape, variant))
    assert counts[1] == 6


@pytest.mark.parametrize("constraint", [3, 5])
def test_the_fused_calls_of_real_walks_to_the_bit(constraint: int,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """Every chunk of a Walker's walk (a VR change among them) and a crowd of 4's at
    ``constraint`` (5: the Walker on the bumpy ramp)."""
    counts = spy_checks(monkeypatch)
    floor = ramp_and_bumps() if constraint == 5 else None
    w = Walker(1.3, constraint=constraint, seed=2, floor=floor)
    crowd = Crowd(4, vr=np.linspace(0.5, 2.0, 4), constraint=constraint, seed=3)
    for k in range(70):
        if k == 35:
            w.set_vr(2.2)
        w.step(1 / 60)
        crowd.step(1 / 60)
    assert counts[0] >= 140 and counts[1] >= 140


@numba.njit(cache=False)
def _numba_functions(x: FloatArray, out: FloatArray) -> None:  # pragma: no cover (compiled)
    for i in range(x.shape[0]):
        v = x[i]
        out[0, i] = math.exp(v)
        out[1, i] = math.log(v)
        out[2, i] = np.logaddexp(0.0, v)
        out[3, i] = math.pow(v, 4.0)


def test_numbas_exp_log_logaddexp_and_pow_are_numpys_bits() -> None:
    """The C library's functions numba calls give NumPy's bits on this machine's float64
    loops (a CPU without AVX-512: NumPy's own SIMD exp and log are not taken)."""
    rng = np.random.default_rng(18)
    special = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, -np.nan, 5e-324, 1e-310, 1e-300,
                        1.0, -1.0, 2.0, 709.8, -745.2, 36.0, -36.0, 37.0, 1e300])
    x = np.concatenate([special, rng.normal(0.0, 5.0, 50_000), rng.uniform(-800, 800, 50_000),
                        np.exp(rng.uniform(-700, 700, 50_000)), rng.uniform(0.0, 1.0, 50_000),
                        rng.uniform(-1e-8, 1e-8, 20_000)])
    out = np.empty((4, x.size))
    _numba_functions(x, out)
    with np.errstate(all="ignore"):
        want = [np.exp(x), np.log(x), np.logaddexp(0.0, x), x ** 4]
    for got, w in zip(out, want, strict=True):
        assert_bits(got, w)
    assert np.isnan(want[1]).any() and np.isinf(want[0]).any()


def test_the_random_swings_clear_and_ramp() -> None:
    """The random inputs meet both sides: a foot cleared (its exponentials taken) and none."""
    rng = np.random.default_rng(18)
    free = [random_swing(rng, (5, 7, 2), False, False, s)[1].free.any() for s in (True, False)]
    assert free == [True, False]
