"""The look-ahead's carried table (smooth.lookahead): the new table is a new array, the one
carried in is never written, and a stepped run whose table is filled row by row in the kernel
reads what a run over the whole chunk wrote (the table starts from the carried one)."""

from __future__ import annotations

import numpy as np

from freewalk.walking.smooth import LOOKAHEAD_BINS, lookahead


def test_the_carried_table_is_kept_and_continued() -> None:
    walkers, cycle, fps = 3, 1.2, 60.0
    times = np.arange(1, 181) / fps
    phase = np.mod(times / cycle + np.array([0.0, 0.3, 0.6])[:, None], 1.0).T  # (F, 3)
    need = np.sin(2 * np.pi * phase) * 0.02 + np.array([0.0, 0.01, 0.02])
    prefer = np.zeros_like(need)
    args = (0.03, 0.0005, 0.016, 0.15)
    table = np.full((walkers, LOOKAHEAD_BINS), np.nan)
    last = np.full((walkers, 2), np.nan)
    whole, table_w, last_w = lookahead(need, prefer, phase, times, table, last,
                                       np.full((), np.nan), *args)
    assert np.isnan(table).all() and np.isnan(last).all()  # nothing written into them
    # in two chunks: the second continues from the first's table, which it does not write
    first, table_1, last_1 = lookahead(need[:90], prefer[:90], phase[:90], times[:90], table,
                                       last, np.full((), np.nan), *args)
    kept = table_1.copy()
    second, table_2, _ = lookahead(need[90:], prefer[90:], phase[90:], times[90:], table_1,
                                   last_1, np.asarray(times[89]), *args)
    np.testing.assert_array_equal(table_1, kept)
    assert table_2 is not table_1 and np.isfinite(table_2).all()
    np.testing.assert_array_equal(np.concatenate([first, second]), whole)
    np.testing.assert_array_equal(table_2, table_w)
    # the second chunk reads the first's table: started from an empty one it differs
    fresh, _, _ = lookahead(need[90:], prefer[90:], phase[90:], times[90:], table, last_1,
                            np.asarray(times[89]), *args)
    assert not np.array_equal(fresh, second)
