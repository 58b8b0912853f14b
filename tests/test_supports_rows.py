"""The support analysis's per-walker and per-foot booleans compiled (supports_kernel.laid_rows,
cut_rows) against the NumPy expressions of their rules and hand-worked feet (5.1 E)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from freewalk.walking import supports
from freewalk.walking.supports import SupportState


def test_laid_is_false_for_a_walker_with_a_nan_anchor() -> None:
    state = SupportState.empty((4,))
    anchors = np.zeros((4, 2, 4, 3))
    anchors[1, 1, 3, 2] = np.nan  # one coordinate of one point
    anchors[3] = np.nan  # none laid
    assert replace(state, anchors=anchors).laid().tolist() == [True, False, True, False]
    one = replace(SupportState.empty(()), anchors=anchors[1])
    assert one.laid().shape == () and not one.laid()
    rng = np.random.default_rng(5)
    many = rng.normal(size=(3, 60, 2, 4, 3))
    many[rng.random(many.shape) < 0.01] = np.nan
    want = ~np.isnan(many).any(axis=(-1, -2, -3))
    assert 0 < want.sum() < want.size
    np.testing.assert_array_equal(replace(state, anchors=many).laid(), want)


def test_a_foot_takes_off_when_every_point_it_holds_is_out_of_reach() -> None:
    lift = supports.LIFT
    on, off = 0.0, -2 * lift  # a point held on the floor, a point lifted above it
    depth = np.array([[on, on, off, off],  # both held points lost: cut
                      [on, on, off, off],  # one held point kept: not cut
                      [off, off, off, off],  # nothing held: not cut
                      [on, off, on, np.nan]])  # a NaN depth is not held
    lost = np.array([[True, True, False, False],
                     [True, False, True, True],
                     [True, True, True, True],
                     [True, False, True, False]])
    assert supports._cut(depth, lost).tolist() == [True, False, False, True]
    rng = np.random.default_rng(8)
    d = rng.uniform(-3 * lift, lift, size=(5, 40, 2, 4))
    lo = rng.random(d.shape) < 0.6
    held = d > -lift
    want = ~(held & ~lo).any(axis=-1) & (held & lo).any(axis=-1)
    assert 0 < want.sum() < want.size
    np.testing.assert_array_equal(supports._cut(d, lo), want)
