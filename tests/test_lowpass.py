"""The plan's low-pass filter (walking/smooth.lowpass, compiled in walking/smooth_kernel.py)
against the closed form of a critically damped second-order filter.

y'' + 2 w y' + w^2 y = w^2 x, from rest at 0, for a step of x to X at t = 0:
y(t) = X (1 - (1 + w t) e^{-w t}), y'(t) = X w^2 t e^{-w t}. The filter integrates each frame's
step exactly for the input held over it, so it meets the closed form to rounding at every frame
whatever the frame rate.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.walking.smooth import LOWPASS_MAX_STEP, lowpass

TAU = 0.1


def step_response(t: FloatArray, size: float, tau: float = TAU) -> tuple[FloatArray, FloatArray]:
    w = 1.0 / tau
    return (size * (1.0 - (1.0 + w * t) * np.exp(-w * t)),
            size * w * w * t * np.exp(-w * t))


def at_rest(value: float, shape: tuple[int, ...] = ()) -> FloatArray:
    carry = np.zeros((*shape, 2))
    carry[..., 0] = value
    return carry


@pytest.mark.parametrize("fps", [30.0, 60.0, 1000.0])
def test_the_step_response_is_the_closed_form(fps: float) -> None:
    times = np.arange(1, int(fps) + 1) / fps  # one second after the step at t = 0
    x = np.full(times.shape, 0.7)
    y, carry = lowpass(x, times, at_rest(0.0), np.asarray(0.0), TAU)
    expected, rate = step_response(times, 0.7)
    assert np.max(np.abs(y - expected)) < 1e-12
    assert carry.shape == (2,)
    assert carry[0] == pytest.approx(expected[-1], abs=1e-12)
    assert carry[1] == pytest.approx(rate[-1], abs=1e-10)
    # (the filter's own character: no overshoot, and 1 - 2 e^-1 of the way after tau)
    assert np.all(np.diff(y) > 0.0) and np.all(y < 0.7)
    k = int(round(TAU * fps)) - 1
    assert y[k] == pytest.approx(0.7 * (1.0 - 2.0 / math.e), abs=1e-12)


def test_uneven_steps_and_a_stall_are_integrated_exactly() -> None:
    # frames at uneven times, a repeated time (no step) and a gap longer than
    # LOWPASS_MAX_STEP, which counts as LOWPASS_MAX_STEP (a stalled stepper does not jump)
    times = np.array([0.013, 0.02, 0.02, 0.051, 0.051 + 0.7, 0.051 + 0.7 + 0.004])
    effective = np.array([0.013, 0.02, 0.02, 0.051, 0.051 + LOWPASS_MAX_STEP,
                          0.051 + LOWPASS_MAX_STEP + 0.004])
    y, _ = lowpass(np.full(6, -2.0), times, at_rest(0.0), np.asarray(0.0), TAU)
    assert np.max(np.abs(y - step_response(effective, -2.0)[0])) < 1e-12


def test_superposed_steps_follow_the_closed_form() -> None:
    # the input steps to 1 at t = 0 and down to 0.25 at t = 0.3: a linear filter's response
    # is the sum of the two steps' responses
    fps = 120.0
    times = np.arange(1, 121) / fps
    x = np.where(times <= 0.3 + 1e-12, 1.0, 0.25)
    y, _ = lowpass(x, times, at_rest(0.0), np.asarray(0.0), TAU)
    # (a frame's input is held over the step that ends at it: the input of the frames after
    # t = 0.3 acts from t = 0.3 on)
    expected = step_response(times, 1.0)[0] + step_response(np.maximum(times - 0.3, 0.0),
                                                            -0.75)[0]
    assert np.max(np.abs(y - expected)) < 1e-12


def test_rows_are_independent_and_a_chunk_can_be_split() -> None:
    rng = np.random.default_rng(4)
    times = np.arange(40) / 60.0
    x = rng.normal(size=(40, 3, 2))
    start = np.stack([rng.normal(size=(3, 2)), rng.normal(size=(3, 2))], axis=-1)
    y, carry = lowpass(x, times, start, np.asarray(-1.0 / 60.0), TAU)
    assert y.shape == x.shape and carry.shape == (3, 2, 2)
    for i in range(3):
        for j in range(2):
            yi, ci = lowpass(x[:, i, j], times, start[i, j], np.asarray(-1.0 / 60.0), TAU)
            assert np.array_equal(yi, y[:, i, j]) and np.array_equal(ci, carry[i, j])
    # the same frames in two chunks, the carry passed on
    y1, c1 = lowpass(x[:17], times[:17], start, np.asarray(-1.0 / 60.0), TAU)
    y2, c2 = lowpass(x[17:], times[17:], c1, np.asarray(times[16]), TAU)
    assert np.array_equal(np.concatenate([y1, y2]), y) and np.array_equal(c2, carry)


def test_no_carry_starts_at_rest_on_the_first_value() -> None:
    times = np.arange(10) / 60.0
    y, carry = lowpass(np.full((10, 4), 0.3), times, np.full((4, 2), np.nan),
                       np.asarray(np.nan), TAU)
    assert np.all(y == 0.3) and np.all(carry[..., 0] == 0.3) and np.all(carry[..., 1] == 0.0)


def test_below_never_exceeds_the_input_and_follows_it_down_at_once() -> None:
    below = 0.0005
    fps = 60.0
    times = np.arange(1, 91) / fps
    # rising: the filter's lag, under the input; then falling (at 0.3 m/s, from under the
    # filtered value): followed at once
    x = np.where(times <= 0.75 + 1e-12, 0.05, 0.05 - 0.3 * (times - 0.75))
    y, _ = lowpass(x, times, at_rest(0.0), np.asarray(0.0), TAU, below=below)
    assert np.all(y < x)
    rising = times <= 0.75 + 1e-12
    free = step_response(times, 0.05)[0]
    # the smooth minimum only ever takes off the value and, fed back, the rate (and the
    # filter's response grows with both), so the value stays under the free response; by
    # little where that is well below the input (at most below^2 / (4 (x - y)) a step), by a
    # few softnesses where it comes up to it
    lag = free[rising] - y[rising]
    assert np.all(lag > 0.0) and np.all(lag < 4.0 * below)
    far = (0.05 - free[rising]) > 20 * below
    assert np.all(lag[far] < 0.5 * below)
    # down: on the input from the first frame, within half the softness (the smooth
    # minimum's rounding where the two meet)
    assert np.all(np.abs(y[~rising] - x[~rising]) <= 0.5 * below + 1e-15)


def test_below_without_a_time_constant_is_the_input() -> None:
    x = np.linspace(0.0, 1.0, 5)
    carry = at_rest(0.0)
    y, c = lowpass(x, np.arange(5) / 60.0, carry, np.asarray(0.0), 0.0, below=0.001)
    assert y is x and c is carry


def test_a_time_constant_per_frame_and_row_is_each_row_s_own_filter() -> None:
    # session 25 (the toes' lift of the slowest walks): ``tau`` an array. Each row meets the
    # closed form of its own time constant; a time constant changed at a frame is the filter of
    # the first run up to it, carried on into the second's; a restart rests as the one
    # constant's filter rests (the same bits)
    fps = 60.0
    times = np.arange(1, 61) / fps
    taus = np.array([0.01, 0.04, 0.1])
    x = np.ones((60, 3))
    y, _ = lowpass(x, times, at_rest(0.0, (3,)), np.asarray(0.0), np.broadcast_to(taus, (60, 3)))
    for j, tau in enumerate(taus):
        np.testing.assert_allclose(y[:, j], step_response(times, 1.0, tau)[0], rtol=0.0,
                                   atol=1e-12)
    rng = np.random.default_rng(7)
    x = rng.normal(size=(60, 3))
    rest = rng.random((60, 3)) < 0.2
    tau = np.where(np.arange(60)[:, None] < 25, 0.04, 0.01) * np.ones((60, 3))
    got, carry = lowpass(x, times, at_rest(0.2, (3,)), np.asarray(0.0), tau, below=0.002,
                         restart=rest)
    y1, c1 = lowpass(x[:25], times[:25], at_rest(0.2, (3,)), np.asarray(0.0), 0.04,
                     below=0.002, restart=rest[:25])
    y2, c2 = lowpass(x[25:], times[25:], c1, np.asarray(times[24]), 0.01, below=0.002,
                     restart=rest[25:])
    assert np.array_equal(got, np.concatenate([y1, y2])) and np.array_equal(carry, c2,
                                                                            equal_nan=True)
    assert np.all(got[rest] == x[rest])
