"""The pelvis's look-ahead (walking/smooth.lookahead, compiled in walking/smooth_kernel.py): the
legs' coming need read from the cycle before, causally, the same frame by frame as in one chunk.

Expectations from its definition, not from its output: a need that does not change is passed
through exactly; before the table holds a cycle nothing is read ahead; the output never rises
above the frame's own need (in the negated sense: never less lowering); on an exactly periodic
need, a step of the need that comes every cycle is anticipated on the second cycle (the value
comes down over the frames before it, as a critically damped filter run backwards from the
step would: one frame ahead by at most (1 + w dt) e^{-w dt} of the step), and not further
ahead than the horizon.
"""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking.smooth import LOOKAHEAD_BINS, lookahead

FPS = 60.0
TAU = 0.03
BELOW = 0.0005
WIDTH = 0.016
HORIZON = 0.15
CYCLE = 1.2  # seconds


def _run(need: FloatArray, prefer: FloatArray, times: FloatArray, phase: FloatArray,
         stepped: bool = False) -> FloatArray:
    table = np.full(LOOKAHEAD_BINS, np.nan)
    last = np.full(2, np.nan)
    last_time = np.full((), np.nan)
    if not stepped:
        out, _, _ = lookahead(need, prefer, phase, times, table, last, last_time, TAU, BELOW,
                              WIDTH, HORIZON)
        return out
    parts = []
    for k in range(len(times)):
        o, table, last = lookahead(need[k:k + 1], prefer[k:k + 1], phase[k:k + 1],
                                   times[k:k + 1], table, last, last_time, TAU, BELOW, WIDTH,
                                   HORIZON)
        last_time = np.asarray(times[k])
        parts.append(o)
    return np.concatenate(parts)


def _walk(seconds: float = 3 * CYCLE) -> tuple[FloatArray, FloatArray]:
    times = np.arange(1, int(seconds * FPS) + 1) / FPS
    return times, np.mod(times / CYCLE, 1.0)


def _join(need: FloatArray, prefer: FloatArray) -> FloatArray:
    # the rounded maximum of the need and the preference, exact beyond WIDTH apart
    return np.maximum(need, prefer)


def test_a_need_that_does_not_change_is_passed_through() -> None:
    times, phase = _walk()
    need = np.full(times.shape, 0.02)
    prefer = np.full(times.shape, -0.05)  # far below: the join is the need itself
    out = _run(need, prefer, times, phase)
    assert np.max(np.abs(out + _join(need, prefer))) < 1e-12


def test_a_coming_step_is_anticipated_from_the_cycle_before() -> None:
    times, phase = _walk()
    step_at = 0.5  # t% of the cycle where the need rises by 20 mm, every cycle
    need = np.where(phase >= step_at, 0.02, 0.0)
    prefer = np.full(times.shape, -0.05)
    out = _run(need, prefer, times, phase)
    own = -_join(need, prefer)
    # never less lowering than the frame's own need
    assert np.all(out <= own + 1e-12)
    first = times < CYCLE
    # the first cycle has no cycle before it: nothing is read ahead
    assert np.max(np.abs(out[first] - own[first])) < 1e-12
    # the second cycle: the frames before the step come down ahead of it
    second = np.nonzero((times >= CYCLE) & (times < 2 * CYCLE))[0]
    k_step = second[np.argmax(phase[second] >= step_at)]
    w_dt = 1.0 / (TAU * FPS)
    one_ahead = 0.02 * (1.0 + w_dt) * np.exp(-w_dt)
    lowered = own[k_step - 1] - out[k_step - 1]
    # (the table holds the cycle at bin centres, linearly between them and between frames:
    # the step is read spread over a frame, so one frame ahead lies between half of it and it)
    assert 0.5 * one_ahead <= lowered <= one_ahead + 1e-9
    assert np.all(np.diff(out[k_step - 6:k_step]) <= 1e-12)  # it comes down steadily
    # ... and not before the horizon
    far = k_step - int(np.ceil(HORIZON * FPS)) - 1
    assert abs(out[far] - own[far]) < 1e-12


def test_stepped_frame_by_frame_it_is_the_same_as_in_one_chunk() -> None:
    times, phase = _walk()
    need = 0.01 * np.sin(2 * np.pi * phase) ** 2 + 0.004 * np.sin(6 * np.pi * phase)
    prefer = 0.003 * np.cos(2 * np.pi * phase)
    whole = _run(need, prefer, times, phase)
    stepped = _run(need, prefer, times, phase, stepped=True)
    assert np.max(np.abs(whole - stepped)) < 1e-12


def test_it_does_not_read_the_frames_to_come() -> None:
    times, phase = _walk()
    need = 0.01 * np.sin(2 * np.pi * phase) ** 2
    prefer = np.zeros(times.shape)
    changed = need.copy()
    cut = len(times) // 2
    changed[cut:] += 0.03
    a = _run(need, prefer, times, phase)
    b = _run(changed, prefer, times, phase)
    assert np.array_equal(a[:cut], b[:cut])
