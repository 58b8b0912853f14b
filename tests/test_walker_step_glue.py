"""One Walker's corrected step without a part of its Python (session 23, issue 12), each
against what it stands for:

- the plan's constants' arrays (``plan._Constants``) read the module's values again only
  after an attribute of the module was set: a constant patched after a walk has filled them
  is the next walk's, and the walk is its old one again once the patch is undone;
- the records a step builds without their ``__init__`` (``LegState``, ``Supports``,
  ``Chunk``, ``Plan``) hold every field;
- one walker's band gate (``plan._slow_band``) in floats is the array form's, to the bit,
  across the gates' bands and at their ends;
- ``correct.warm_iterations`` of one frame is the reduction's, and ``smooth.time_steps`` of
  one frame the clipped difference of its times.
"""

from __future__ import annotations

from dataclasses import fields
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.walking import correct as correct_module
from freewalk.walking import plan
from freewalk.walking.crowd import Walker
from freewalk.walking.ik import LegState
from freewalk.walking.supports import Supports


def _walk(steps: int = 40) -> FloatArray:
    """The positions of a corrected Walker's steps (constraint 3, VR 1.4)."""
    w = Walker(1.4, constraint=3)
    return np.stack([w.step(1 / 60).positions for _ in range(steps)])


def test_a_constant_set_after_a_walk_is_the_next_walks(monkeypatch: pytest.MonkeyPatch
                                                       ) -> None:
    before = _walk()
    hold = plan._HOLD_CONSTS()
    assert hold[0] == plan.HEEL_HOLD
    with monkeypatch.context() as m:
        m.setattr(plan, "LAND_EASE", 2.0 * plan.LAND_EASE)  # (read by _TURN_CONSTS, ...)
        m.setattr(plan, "HEEL_HOLD", 0.5 * plan.HEEL_HOLD)
        assert plan._HOLD_CONSTS()[0] == plan.HEEL_HOLD
        patched = _walk()
    assert plan._HOLD_CONSTS()[0] == plan.HEEL_HOLD == hold[0]
    assert np.abs(patched - before).max() > 1e-4  # (the landing's ease doubled moves it)
    assert_same_bits(_walk(), before)


def test_a_steps_records_built_without_init_hold_every_field(
        monkeypatch: pytest.MonkeyPatch) -> None:
    got: list[tuple[Any, Any]] = []
    planned = plan.plan

    def spy(ch: plan.Chunk) -> plan.Plan:
        done = planned(ch)
        got.append((ch, done))
        return done

    monkeypatch.setattr(correct_module, "plan", spy)
    w = Walker(1.2, constraint=3)
    for _ in range(3):
        w.step(1 / 60)
    assert len(got) >= 3  # (the start's correction too)
    for ch, done in got:
        assert set(done.__dict__) == {f.name for f in fields(plan.Plan)}
        assert set(ch.st.__dict__) == {f.name for f in fields(LegState)}
        assert set(ch.sup.__dict__) == {f.name for f in fields(Supports)}
        # (the chunk's cached properties join its fields in its dictionary)
        assert {f.name for f in fields(plan.Chunk)} <= set(ch.__dict__)


@pytest.mark.parametrize("fcs", [plan.LAND_MATCH_FC, plan.RELEASE_SLOW_FC,
                                 plan.LIFT_AHEAD_FAST_FC])
def test_one_walkers_band_is_the_array_forms(fcs: tuple[float, float]) -> None:
    lo, hi = fcs
    fc = np.concatenate([np.linspace(lo - 0.2, hi + 0.2, 101),
                         np.nextafter([lo, lo, hi, hi], [-1.0, 2.0, -1.0, 2.0])])
    stances = plan._STANCE_AT_REST - plan._STANCE_PER_FC * fc
    for stance in stances:
        one = np.full((1, 1), stance)
        ch = SimpleNamespace(pred=SimpleNamespace(stance=one),
                             contact=np.zeros((1, 1, 2), dtype=bool))
        got = plan._slow_band(ch, 0.25, 1.5, fcs)  # type: ignore[arg-type]
        want = np.broadcast_to(plan._band_of(one[..., None], 0.25, 1.5, fcs), (1, 1, 2))
        assert got.shape == (1, 1, 2)
        assert_same_bits(got, want)


def test_warm_iterations_of_one_frame_are_the_reductions() -> None:
    fine = correct_module.WARM_FINE_STEP
    for step in (0.0, fine, np.nextafter(fine, 1.0), 1 / 60, 0.5, np.nan):
        one = np.array([step])
        want = correct_module.WARM_ITERATIONS if float(np.max(one)) <= fine \
            else correct_module.WARM_ITERATIONS_COARSE
        assert correct_module.warm_iterations(one) == want


def test_time_steps_of_one_frame_are_the_clipped_differences() -> None:
    from freewalk.walking.smooth import LOWPASS_MAX_STEP, time_steps

    t = 12.5
    for step in (1 / 60, 1e-9, 0.0, -0.01, LOWPASS_MAX_STEP, np.nextafter(LOWPASS_MAX_STEP, 0.0),
                 0.3, np.nan):
        last = np.asarray(t - step)
        start = float(last) if np.isfinite(last) else t  # (NaN: the first frame, step 0)
        want = np.minimum(np.maximum(np.array([t - start]), 0.0), LOWPASS_MAX_STEP)
        assert_same_bits(time_steps(np.array([[t, t]]), 1, last), want)


def test_smootherstep_of_a_float_is_the_arrays() -> None:
    from freewalk.walking.smooth import smootherstep, smootherstep_of

    u = np.concatenate([np.random.default_rng(23).uniform(0.0, 1.0, 2000),
                        [0.0, -0.0, 1.0, 0.5, 5e-324, np.nextafter(1.0, 0.0), np.nan]])
    assert_same_bits(np.array([smootherstep_of(float(v)) for v in u]), smootherstep(u))
