"""The work two plan passes skip (session 19, a crowd's plan passes) leaves their bits: the
clearance of the feet that swing only (:func:`freewalk.walking.targets_glue_kernel.
_cleared_where` against NumPy's ``np.where`` of :func:`freewalk.walking.plan._clearance`),
and the shank's share of a foot off the floor, a zero, taken only where its sign reaches the
rotation vector (:func:`freewalk.walking.turn_kernel.turn_flatten` against the NumPy
expressions of ``plan._turn_and_flatten`` on a level floor, where the zeros' signs decide
the vectors' first two components)."""

from __future__ import annotations

import numpy as np
import pytest
from same_bits import assert_same_bits
from test_turn_kernel import assert_turn_is_numpy, random_chunk

from freewalk.walking import plan


@pytest.mark.parametrize("points", [2, 4])
@pytest.mark.filterwarnings("ignore:invalid value encountered")  # (NaN among the values)
def test_cleared_where_is_numpys_choice_of_the_clearance(points: int) -> None:
    import freewalk.walking.targets_glue_kernel as glue

    rng = np.random.default_rng(19)
    for rows in (0, 1, 7, 200):
        pts = rng.normal(scale=0.05, size=(rows, points, 3))
        ground = rng.normal(scale=0.02, size=(rows, points))
        clear = rng.uniform(-0.01, 0.05, size=rows)
        if rows > 3:
            pts[1, 0, 2], clear[2] = np.nan, np.nan  # (NaN: swinging or not)
        for where in (rng.random(rows) < 0.5, np.ones(rows, bool), np.zeros(rows, bool)):
            out = np.full(rows, 7.0)
            glue._cleared_where(where, pts, ground, clear, plan.CLEAR_SOFTNESS, out)
            want = np.where(where, plan._clearance(pts, ground, clear), 0.0)
            assert_same_bits(out, want)


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_off_the_floor_shares_keep_the_zeros_signs() -> None:
    """Level floors (no tilt), feet off the floor (a third), headings on their coach's for
    half of them (a turn of +0.0) and turned either way for the others (-0.0 where the turn
    is negative), flattening turns of both signs: both zeros among the results."""
    rng = np.random.default_rng(19)
    signs = set()
    for _ in range(12):
        ch, pv = random_chunk(rng, (6, 5, 2))
        pv.tilt[...] = 0.0
        pv.untilted[...] = 0.0
        same = rng.random(ch.headings.shape) < 0.5
        ch.headings[same] = ch.coach_heading[same]
        rot, _ = assert_turn_is_numpy(ch, pv)
        off = rot[~ch.contact][:, :2]
        zeros = off[off == 0.0]
        signs |= set(np.signbit(zeros).tolist())
    assert signs == {False, True}
