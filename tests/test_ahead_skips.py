"""Work the plan's passes skip where its result is known (session 20), against the whole
operation each skip stands for, to the bit:

- ``swing_lift_kernel._softplus_of``: NumPy's ``np.logaddexp(0, a)`` of every value, those
  above SOFTPLUS_LINEAR (returned as they are) and those about it included;
- ``stance_parts_kernel.lifted_stretch``: the stretch again at least at the hold's pitch on
  the lifted rows only, against ``plan_kernel.stretch_rows`` of every row (the call it
  replaces), rows the hold does not lift (-1) among them.
"""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.walking.plan_kernel import stretch_rows
from freewalk.walking.stance_parts_kernel import lifted_stretch
from freewalk.walking.swing_lift_kernel import SOFTPLUS_LINEAR, _softplus_of


def test_the_floors_softplus_is_numpys_logaddexp_to_the_bit() -> None:
    rng = np.random.default_rng(7)
    edge = np.nextafter(SOFTPLUS_LINEAR, [-np.inf, np.inf])
    values = np.concatenate([
        rng.normal(0.0, 30.0, 4000), rng.uniform(30.0, 50.0, 4000), rng.uniform(-50.0, -30.0, 100),
        [SOFTPLUS_LINEAR, *edge, 0.0, -0.0, 1e300, -1e300, np.inf, -np.inf, np.nan, 5e-324]])
    got = np.array([_softplus_of(float(a)) for a in values])
    with np.errstate(invalid="ignore"):  # (the NaN's)
        want = np.logaddexp(0.0, values)
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    assert (values > SOFTPLUS_LINEAR).sum() > 1000  # (the skipped side well met)


def _feet(rows: int, seed: int) -> tuple[FloatArray, ...]:
    """Random stance feet: a foot turned a little about its pivot, its points about it, a hip
    above it a little more or less than the leg's length away (some legs stretched)."""
    rng = np.random.default_rng(seed)
    rot_s = rng.normal(0.0, 0.2, (rows, 3))
    at = rng.normal(0.0, 0.05, (rows, 3))
    held = at + rng.normal(0.0, 0.01, (rows, 3))
    ankle = at + np.array([0.0, 0.0, 0.08]) + rng.normal(0.0, 0.01, (rows, 3))
    ball = at + np.array([0.12, 0.0, 0.0]) + rng.normal(0.0, 0.01, (rows, 3))
    tip = ball + np.array([0.06, 0.0, 0.0])
    full = rng.uniform(0.8, 0.9, rows)
    hip = ankle + np.array([0.0, 0.0, 1.0])[None] * rng.uniform(0.75, 0.95, (rows, 1))
    hip_up = hip + np.array([0.0, 0.0, 0.02])
    lateral = np.tile([0.0, 1.0, 0.0], (rows, 1))
    weights = rng.dirichlet([1.0, 1.0, 1.0], rows)
    soft = rng.uniform(0.005, 0.02, rows)
    least = np.where(rng.random(rows) < 0.3, rng.uniform(-0.1, 0.4, rows), -1.0)
    return (rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full, weights, soft, least)


@pytest.mark.parametrize("rows, seed", [(1, 0), (40, 1), (501, 2)])
def test_the_lifted_rows_stretch_is_the_whole_calls_to_the_bit(rows: int, seed: int) -> None:
    rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full, weights, soft, least = \
        _feet(rows, seed)
    consts = np.array([0.97, 0.01, 0.2, 0.5])  # STRETCH, ROUNDING, MIN_RATE, MAX_PITCH

    def stretch(least: FloatArray, d_s: FloatArray, rot: FloatArray, whole: bool) -> None:
        run = stretch_rows if whole else lifted_stretch
        run(rot_s, held, at, ankle, ball, tip, hip_up, hip, lateral, full, weights, soft, least,
            consts, d_s, rot)

    first_d, first_rot = np.empty((2, rows, 3))
    stretch(np.zeros(0), first_d, first_rot, True)
    want_d, want_rot = np.empty((2, rows, 3))
    stretch(least, want_d, want_rot, True)
    got_d, got_rot = first_d.copy(), first_rot.copy()
    stretch(least, got_d, got_rot, False)
    for got, want in ((got_d, want_d), (got_rot, want_rot)):
        assert np.array_equal(got.view(np.int64), want.view(np.int64))
    if rows > 100:  # (the hold lifts some rows above their own stretch: the call matters)
        assert (want_rot != first_rot).any() and (want_rot == first_rot).all(axis=1).any()
