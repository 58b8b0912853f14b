"""The feet's targets on a level floor in one compiled call
(:func:`freewalk.walking.plan._targets_level`,
:mod:`freewalk.walking.targets_glue_kernel`) against the stage-by-stage form it replaced
(:func:`freewalk.walking.plan._targets_staged`: each stage's compiled pass with NumPy's
``np.where``, ``np.min``, ``np.exp``, ``np.log``, ``np.logaddexp``, the filters' and the
look-ahead's Python between them, each stage checked against its NumPy expressions in
``test_plan_targets.py``), to the bit: on every chunk of real walks (a Walker at constraints
3 and 4, a crowd at 3) and on those chunks' inputs randomised (NaN among them, both sides of
each branch, with and without a batch axis, the variants' flags)."""

from __future__ import annotations

from collections.abc import Callable
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.model.floor import FlatFloor, LevelFloor, ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker

FIELDS = ("points", "ankles", "ground", "offset", "heading", "clear", "raised", "free",
          "toes_carry", "lift_table", "lift_last")


def spied_targets(run: Callable[[], None]) -> list[tuple[Any, ...]]:
    """The arguments of every :func:`plan._targets` call that ``run`` makes."""
    seen: list[tuple[Any, ...]] = []
    real = plan._targets

    def spy(*args: Any) -> Any:
        seen.append(args)
        return real(*args)

    mp = pytest.MonkeyPatch()
    mp.setattr(plan, "_targets", spy)
    try:
        run()
    finally:
        mp.undo()
    return seen


def captured(constraint: int, walkers: int, frames: int = 90) -> list[tuple[Any, ...]]:
    """The arguments of every :func:`plan._targets` call of a walk (a Walker, or a crowd of
    ``walkers``), its VR changed halfway."""
    def walk() -> None:
        w = (Crowd(walkers, vr=np.linspace(0.6, 2.2, walkers), constraint=constraint)
             if walkers else Walker(1.3, constraint=constraint, seed=2))
        for k in range(frames):
            if k == frames // 2:
                w.set_vr(2.0)
            w.step(1 / 60)
    return spied_targets(walk)


def assert_same_targets(ch: Any, off: Any, rel: Any, lowest: Any) -> plan.Targets:
    """:func:`plan._targets_level` and :func:`plan._targets_staged` of the same arguments,
    every field to the bit; returns the staged one."""
    want = plan._targets_staged(ch, off, rel, lowest)
    got = plan._targets_level(ch, off, rel, lowest)
    for name in FIELDS:
        assert_same_bits(getattr(got, name), getattr(want, name))
    return want


@pytest.mark.parametrize("constraint, walkers", [(3, 0), (4, 0), (3, 6)])
def test_targets_of_real_walks_to_the_bit(constraint: int, walkers: int) -> None:
    seen = captured(constraint, walkers)
    assert len(seen) >= 90 and seen[0][0].variant.flat == (constraint == 4)
    lifted = swung = False
    for ch, off, rel, lowest in seen:
        assert plan._level(ch.pred.floor)
        want = assert_same_targets(ch, off, rel, lowest)
        lifted |= bool((want.raised > 0.0).any())
        swung |= bool(want.free.any() and (~want.free).any())
    assert lifted and swung


FRAMES = 12
"""Frames of a random chunk."""


def randomised(rng: np.random.Generator, ch: Any, off: Any, rel: Any, phases: bool,
               flat: bool, floor: Any) -> tuple[Any, Any, Any, Any]:
    """A chunk's, offset's and release's stand-ins of a real chunk's shapes, their inputs
    random about its values (NaN in a few of each float input; frames of no time; contacts,
    supports, swings and releases on both sides), and the feet whose landed hold is read at
    their lowest point (``plan.LAND_AHEAD_LOWEST``), at random."""
    def nan_in(x: Any) -> Any:
        x = np.array(x, dtype=np.float64)
        if rng.random() < 0.5:
            x.reshape(-1)[rng.integers(0, x.size)] = np.nan
        return x

    def moved(x: Any, scale: float) -> Any:
        x = np.repeat(np.asarray(x)[:1], frames, 0)  # (a step's frame, FRAMES of them)
        return nan_in(x + rng.normal(scale=scale, size=x.shape))

    frames, cols = FRAMES, ch.contact.shape[1:]
    shape = (frames, *cols)
    steps = rng.uniform(0.005, 0.03, size=frames)
    steps[rng.random(frames) < 0.3] = 0.0
    state = ch.state
    since = nan_in(rng.uniform(-0.02, 0.2, size=shape))
    u = np.clip(since / plan.LAND_EASE, 0.0, 1.0)  # (plan.Chunk.landed, NumPy's expression)
    landed = u * u * u * (10.0 + u * (6.0 * u - 15.0))
    table = np.asarray(state.lift_table) + rng.uniform(-0.01, 0.01,
                                                       size=np.shape(state.lift_table))
    new_ch = SimpleNamespace(
        pred=SimpleNamespace(
            floor=floor, time=ch.pred.time,
            cycle=SimpleNamespace(phase=nan_in(rng.uniform(0.0, 1.0, size=shape)),
                                  support=rng.random(shape) < 0.5),
            stance=nan_in(rng.uniform(0.55, 0.7, size=shape[:-1]))),
        contact=rng.random(shape) < 0.5, sites=moved(ch.sites, 0.02),
        ankle=moved(ch.ankle, 0.02), ball=moved(ch.ball, 0.02),
        coach_heading=nan_in(rng.uniform(-4.0, 4.0, size=shape)),
        sup=SimpleNamespace(since=since), landed=landed, steps=steps,
        state=SimpleNamespace(
            release_phase=np.where(rng.random(cols) < 0.5, -1.0,
                                   rng.uniform(0.0, 1.0, size=cols)),
            last_phase=nan_in(rng.uniform(0.0, 1.0, size=cols)),
            toes_up=nan_in(rng.normal(scale=0.01, size=(*cols, 2))),
            lift_table=nan_in(table),
            lift_last=nan_in(np.asarray(state.lift_last)), last_time=state.last_time),
        variant=SimpleNamespace(phases=phases, flat=flat))
    new_off = moved(off, 0.05)
    new_rel = SimpleNamespace(progress=nan_in(rng.uniform(-0.1, 1.2, size=shape)),
                              seen=rng.random(shape) < 0.5,
                              part=nan_in(rng.uniform(-0.1, 1.3, size=shape)))
    return new_ch, new_off, new_rel, rng.random(shape) < 0.5


@pytest.mark.parametrize("walkers", [0, 6])
@pytest.mark.parametrize("phases, flat", [(False, False), (False, True), (True, False)])
def test_targets_of_random_chunks_to_the_bit(walkers: int, phases: bool, flat: bool) -> None:
    rng = np.random.default_rng(20)
    seen = captured(3, walkers, frames=40)
    chunks = [seen[k] for k in range(0, len(seen), 4)]
    lifted = leaving = False
    for n, (ch, off, rel, _) in enumerate(chunks):
        cols = ch.contact.shape[1:-1]
        floor = FlatFloor(0.013) if n % 2 else LevelFloor(
            rng.uniform(-0.02, 0.02, size=(FRAMES, *cols)))
        args = randomised(rng, ch, off, rel, phases, flat, floor)
        want = assert_same_targets(*args)
        lifted |= bool((want.raised > 0.0).any())
        leaving |= bool((~want.free & (want.raised > 0.0)).any())
    assert lifted and (leaving or phases)


def test_a_height_field_and_the_switches_keep_the_stages(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    """On a height field (constraint 5's bumpy ramp), or with the look-ahead or the toes'
    filter off, :func:`plan._targets` is the stage-by-stage form."""
    calls: list[int] = []

    def level(*args: Any) -> plan.Targets:
        calls.append(1)
        return plan._targets_staged(*args)

    monkeypatch.setattr(plan, "_targets_level", level)
    w = Walker(1.3, constraint=5, seed=2, floor=ramp_and_bumps())
    for _ in range(10):
        w.step(1 / 60)
    assert not calls
    ch, off, rel, lowest = captured(3, 0, frames=3)[-1]
    plan._targets(ch, off, rel, lowest)
    assert calls
    for name in ("LIFT_AHEAD", "TOES_UP_TIME"):
        calls.clear()
        with monkeypatch.context() as m:
            m.setattr(plan, name, 0.0)
            plan._targets(cast(plan.Chunk, ch), off, rel, lowest)
        assert not calls


@pytest.mark.parametrize("constraint", [3, 4])
def test_the_slowest_walks_toes_filter_is_the_staged_one_to_the_bit(constraint: int) -> None:
    # session 25: below 0.55 Hz the toes' lift filter takes a time constant per frame and foot
    # (plan.TOES_UP_TIME_SLOW); a Walker at VR 0.3 and a crowd across the band (VR 0.3-0.7)
    def walk() -> None:
        for w in (Walker(0.3, constraint=constraint, seed=2),
                  Crowd(4, vr=np.linspace(0.3, 0.7, 4), constraint=constraint)):
            for _ in range(90):
                w.step(1 / 60)
    seen = spied_targets(walk)
    tau = np.asarray(plan._toes_up_time(seen[-1][0]))  # (the crowd's last chunk)
    assert tau.min() == pytest.approx(plan.TOES_UP_TIME_SLOW) and tau.max() == plan.TOES_UP_TIME
    for args in seen:
        assert_same_targets(*args)
