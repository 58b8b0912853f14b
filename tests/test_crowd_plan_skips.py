"""Work the plan's passes skip where its result is known (session 21, a crowd's plan
passes), against the whole operation each skip stands for, to the bit:

- ``turn_kernel.softplus_of``: NumPy's ``np.logaddexp(0, a)`` of every value, those below
  SOFTPLUS_TINY (``exp(a)``, the logarithm not taken), above SOFTPLUS_LINEAR and about both;
- ``targets_glue_kernel._exp`` and ``_log``: ``np.exp`` and ``np.log``, the zeros and the
  one they return at once among the values, and the one-point clearance (the landed heel's)
  they make callless against ``plan._clearance``;
- ``turn_kernel.turn_flatten``: the shank's share of a foot on the floor whose knee is
  straighter than SHANK_KNEE (its weight a zero) taken only where the zero's sign reaches the
  rotation vector, against the NumPy expressions on level floors (where the zeros' signs
  decide the vectors' first two components).
"""

from __future__ import annotations

import numpy as np
import pytest
from same_bits import assert_same_bits
from test_turn_kernel import assert_turn_is_numpy, random_chunk

from freewalk.walking import plan
from freewalk.walking.swing_lift_kernel import SOFTPLUS_LINEAR
from freewalk.walking.targets_glue_kernel import _cleared, _exp, _log
from freewalk.walking.turn_kernel import SOFTPLUS_TINY, softplus_of


def test_softplus_of_is_numpys_logaddexp_to_the_bit() -> None:
    rng = np.random.default_rng(21)
    ends = [*np.nextafter(SOFTPLUS_TINY, [-np.inf, np.inf]),
            *np.nextafter(SOFTPLUS_LINEAR, [-np.inf, np.inf])]
    values = np.concatenate([
        rng.normal(0.0, 30.0, 4000), rng.uniform(-50.0, -30.0, 4000),
        rng.uniform(-800.0, -40.0, 2000), rng.uniform(30.0, 50.0, 1000),
        [SOFTPLUS_TINY, SOFTPLUS_LINEAR, *ends, 0.0, -0.0, -745.2, -1e300, 1e300, -np.inf,
         np.inf, np.nan, 5e-324, -5e-324]])
    got = np.array([softplus_of(float(a)) for a in values])
    with np.errstate(invalid="ignore"):  # (the NaN's)
        want = np.logaddexp(0.0, values)
    assert_same_bits(got, want)
    assert (values < SOFTPLUS_TINY).sum() > 2000  # (the skipped side well met)
    assert (got[values < SOFTPLUS_TINY] == 0.0).any()  # (exp's underflow to 0 among them)


def test_exp_and_log_are_numpys_to_the_bit() -> None:
    rng = np.random.default_rng(21)
    values = np.concatenate([rng.normal(0.0, 3.0, 500), [0.0, -0.0, 1.0, np.nan, -np.inf,
                                                          np.inf, 5e-324, -800.0]])
    with np.errstate(invalid="ignore", divide="ignore"):
        assert_same_bits(np.array([_exp(float(x)) for x in values]), np.exp(values))
        positive = np.concatenate([np.abs(values), [1.0, np.nextafter(1.0, 2.0)]])
        assert_same_bits(np.array([_log(float(x)) for x in positive]), np.log(positive))


@pytest.mark.filterwarnings("ignore:invalid value encountered")  # (NaN among the values)
def test_one_points_clearance_is_the_planners() -> None:
    """A foot of one point (the landed heel's hold): its exponential is exp(0) and its sum's
    logarithm log(1), both returned without the call."""
    rng = np.random.default_rng(21)
    pts = rng.normal(scale=0.05, size=(50, 1, 3))
    ground = rng.normal(scale=0.02, size=(50, 1))
    clear = rng.uniform(-0.01, 0.05, size=50)
    pts[3, 0, 2], clear[5] = np.nan, np.nan
    out = np.empty(50)
    _cleared(pts, ground, clear, plan.CLEAR_SOFTNESS, out)
    assert_same_bits(out, plan._clearance(pts, ground, clear))


@pytest.mark.filterwarnings("ignore:invalid value encountered")  # (NaN among the values)
def test_straight_knees_on_the_floor_keep_the_zeros_signs() -> None:
    """Level floors (no tilt), every foot on the floor, half the knees straighter than
    SHANK_KNEE (the share's weight a zero), headings on their coach's for half the feet (a
    turn of +0.0) and turned either way for the others: both zeros' signs among the straight
    knees' results, each as NumPy's expressions have it."""
    rng = np.random.default_rng(21)
    signs = set()
    for _ in range(12):
        ch, pv = random_chunk(rng, (6, 5, 2))
        pv.tilt[...] = 0.0
        pv.untilted[...] = 0.0
        ch.sup.contact[...] = True
        knee = ch.pred.q_coach[..., 3]
        straight = rng.random(knee.shape) < 0.5
        knee[straight] = rng.uniform(0.0, plan.SHANK_KNEE, size=straight.sum())
        same = rng.random(ch.headings.shape) < 0.5
        ch.headings[same] = ch.coach_heading[same]
        rot, _ = assert_turn_is_numpy(ch, pv)
        off = rot[straight][:, :2]
        zeros = off[off == 0.0]
        signs |= set(np.signbit(zeros).tolist())
    assert signs == {False, True}
