"""The read-ahead's rows in blocks (``smooth_kernel.lookahead_rows``, session 20: four rows'
chains in one loop, the decay once a frame and rate, the filter's ramp skipped where it is exact)
against the definition taken one row at a time: for each frame the bins the frame passed
written, the joins of the coming ``horizon`` read from the table, and the critically damped
filter run backwards through them from rest, its value rounded towards each input from
2 ``below`` under it. The reference is written here from that definition (compiled, so
that its ``u ** 4`` is numba's as the kernel's is); every output compared to the bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.walking.smooth_kernel import lookahead_rows


@numba.njit(error_model="numpy")
def _smooth_ramp(x: float, width: float) -> float:
    # (:func:`freewalk.walking.smooth.smooth_ramp`: x beyond the width, else 2 w u^4 (2.5 +
    # u (u - 3)) of u = clip((x / w + 1) / 2, 0, 1))
    if x >= width:
        return x
    u = min(max((x / width + 1.0) * 0.5, 0.0), 1.0)
    return 2.0 * width * u ** 4 * (2.5 + u * (u - 3.0))


@numba.njit(error_model="numpy")
def _ramp_slope(x: float, width: float) -> float:
    u = min(max((x / width + 1.0) * 0.5, 0.0), 1.0)
    return u * u * u * (10.0 + u * (6.0 * u - 15.0))


@numba.njit(error_model="numpy")
def _one_row(need: FloatArray, prefer: FloatArray, phase: FloatArray, dt: FloatArray,
             rates: FloatArray, below: float, width: float, horizon: float, table: FloatArray,
             last: FloatArray, out: FloatArray, seen: FloatArray) -> None:
    """One row's frames (``need``, ``prefer``, ``phase``, the filter's rate ``rates``, (F,)),
    its ``table`` (B,) and
    ``last`` (2,) in place, as the definition reads; ``seen`` (4,) counts the frames read
    ahead and the filter's steps whose ramp is the difference itself, 0, or between."""
    bins = table.shape[0]
    for k in range(need.shape[0]):
        ph, nk, p, step, w = phase[k], need[k], prefer[k], dt[k], rates[k]
        rate = 0.0
        if step > 0.0 and math.isfinite(last[0]) and math.isfinite(last[1]):
            adv = (ph - last[0]) - math.floor(ph - last[0])
            if adv < 0.5:
                rate = adv / step
                start, end = last[0] * bins - 0.5, (last[0] + adv) * bins - 0.5
                j = int(math.floor(start)) + 1
                while j <= end:
                    frac = (j - start) / (end - start) if end > start else 1.0
                    table[j % bins] = last[1] + (nk - last[1]) * frac
                    j += 1
        joined = -(p + _smooth_ramp(nk - p, width))
        y = joined
        if rate > 0.0:
            seen[0] += 1
            count = max(min(int(horizon / step + 0.5), 256), 1)
            inputs = np.empty(count + 1)
            inputs[0] = joined
            for i in range(1, count + 1):
                u = (ph + i * step * rate) * bins - 0.5
                lo = int(math.floor(u))
                a, b = table[lo % bins], table[(lo + 1) % bins]
                ni = a + (b - a) * (u - lo)
                ni = ni if math.isfinite(ni) else nk
                inputs[i] = -(p + _smooth_ramp(ni - p, width))
            y, v = inputs[count], 0.0
            e_w = math.exp(-w * step)
            for i in range(count - 1, -1, -1):
                x = inputs[i]
                e = y - x
                free = x + (e + (v + w * e) * step) * e_w
                v_free = (v - (v + w * e) * w * step) * e_w
                d = x - free - below
                seen[1 if d >= below else 2 if d <= -below else 3] += 1
                y = x - _smooth_ramp(d, below)
                v = v_free * _ramp_slope(d, below)
        out[k] = y
        last[0], last[1] = ph, nk


def _chunk(rows: int, frames: int, seed: int) -> tuple[FloatArray, ...]:
    """Random rows of a walk: t% advancing at each row's own rate (a few rows going back,
    one frame not advancing, some rows with no frame before), needs on both sides of the
    preference, carried tables with bins never written (NaN)."""
    rng = np.random.default_rng(seed)
    dt = rng.uniform(0.01, 0.03, frames)
    dt[frames // 2] = 0.0
    rate = rng.uniform(0.3, 1.5, rows)
    start = rng.uniform(0.0, 1.0, rows)
    phase = np.mod(start + np.cumsum(dt)[:, None] * rate, 1.0)
    phase[1, ::5] = np.mod(phase[1, ::5] - 0.3, 1.0)  # (t% back: nothing read ahead)
    need = rng.normal(0.0, 0.02, (frames, rows))
    need[:, 1::3] = rng.normal(0.0, 0.0004, (frames, len(range(1, rows, 3))))
    prefer = rng.normal(0.0, 0.01, (frames, rows))
    carried = rng.normal(0.0, 0.02, (rows, 40))
    carried[rng.random(carried.shape) < 0.3] = np.nan
    last = np.stack([np.mod(start - 0.02, 1.0), rng.normal(0.0, 0.02, rows)], axis=1)
    last[::4] = np.nan
    return need, prefer, phase, dt, carried, last


@pytest.mark.parametrize("rows, frames, seed", [(1, 4, 0), (4, 3, 1), (11, 6, 2), (23, 2, 3)])
@pytest.mark.parametrize("below, width", [(0.0005, 0.016), (0.0005, 1e-9), (0.0, 0.016)])
@pytest.mark.parametrize("mixed", [False, True])
def test_lookahead_rows_are_each_row_alone_to_the_bit(rows: int, frames: int, seed: int,
                                                      below: float, width: float,
                                                      mixed: bool) -> None:
    need, prefer, phase, dt, carried, last = _chunk(rows, frames, seed)
    horizon = 0.15
    # (``mixed``: each frame and row its own filter, as a crowd of several speeds reads its
    # lift ahead since session 21, neighbours in a block alike or not)
    w = np.full(need.shape, 1.0 / 0.03)
    if mixed:
        pick = np.random.default_rng(seed + 10).random(need.shape) < 0.5
        w[pick] = 1.0 / 0.05
    table, got_last, out = np.empty_like(carried), last.copy(), np.empty_like(need)
    lookahead_rows(need, prefer, phase, dt, w, below, width, horizon, carried, table, got_last,
                   out)
    want_table, want_last, want = carried.copy(), last.copy(), np.empty_like(need)
    seen = np.zeros(4)
    for m in range(rows):
        row_out = np.empty(frames)
        _one_row(need[:, m].copy(), prefer[:, m].copy(), phase[:, m].copy(), dt,
                 w[:, m].copy(), below, width, horizon, want_table[m], want_last[m], row_out,
                 seen)
        want[:, m] = row_out
    for got, expected in ((out, want), (table, want_table), (got_last, want_last)):
        assert np.array_equal(got.view(np.int64), expected.view(np.int64))
    # (the larger chunks meet what the blocks take apart: frames read ahead and not, whole
    # blocks and rows left over, the ramp's three parts)
    if rows > 4:
        assert 0 < seen[0] < rows * frames and (seen[1:] > 0).all()
