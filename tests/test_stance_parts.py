"""The stance offset's stages in one compiled call (freewalk.walking.stance_parts_kernel, in
plan._stance_offset, session 18) against the NumPy expressions they replaced
(test_stance_offset_rows.numpy_stance_offset: the slap's arcsin and filter NumPy's and
smooth.lowpass's, its turn about the heel plan._rotated's and NumPy's, the hold's filter
lowpass's, the stretch plan._stretch's), to the bit (NaN
at the same places, every other value's int64 view): random chunks (NaN among the inputs,
feet on and off the floor, strikes in the chunk and carried, each stage on and off, with and
without a batch axis) and every chunk of real walks (constraint 3 neutral and limping,
constraint 4 tired, constraint 5 on the bumpy ramp, a crowd at constraint 3)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
import stance_stages
from same_bits import assert_same_bits
from test_stance_offset_rows import numpy_slap_about_heel, numpy_stance_offset, spied_walk

from freewalk.checks import FloatArray
from freewalk.model.floor import FlatFloor, ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...]
                 ) -> tuple[Any, plan.Pivot, FloatArray]:
    """A chunk's and pivot's stand-ins of per-foot ``shape`` (F, ..., 2) with the turn's
    rotation vectors: legs near and beyond their reach (the stretch and its hold), young and
    old contacts (the slap, the landing turn), NaN in a few values."""
    def vec(scale: float, around: float = 0.0) -> FloatArray:
        return around + rng.normal(scale=scale, size=(*shape, 3))

    frames = shape[0]
    hip = vec(0.05, 0.9)
    ankle = vec(0.05, 0.1)
    sites = rng.normal(scale=0.1, size=(*shape, 4, 3))
    sites.reshape(-1)[rng.integers(0, sites.size)] = np.nan
    since = rng.uniform(-0.02, 0.4, size=shape)
    since.reshape(-1)[rng.integers(0, since.size)] = np.nan
    steps = rng.uniform(0.005, 0.03, size=frames)
    steps[rng.random(frames) < 0.2] = 0.0
    foot_x = vec(0.3)
    foot_x.reshape(-1)[rng.integers(0, foot_x.size, 2)] = (1.5, np.nan)
    weights = rng.dirichlet(np.ones(3), size=shape)[..., None]
    cols = shape[1:]
    slap = rng.normal(scale=0.05, size=(*cols, 4))
    slap.reshape(-1)[0] = np.nan
    hold = rng.normal(scale=0.05, size=(*cols, 2))
    hold.reshape(-1)[-1] = np.nan
    state = SimpleNamespace(slap=slap, stretch_hold=hold, last_time=0.5,
                            landing_turn=rng.normal(scale=0.03, size=cols),
                            contact=rng.random(cols) < 0.5, strike_pitch=np.zeros(cols),
                            flat_filter=np.zeros((*cols, 2)))
    ch = SimpleNamespace(
        contact=rng.random(shape) < 0.7, lateral=vec(1.0), ball=vec(0.1), hip=hip,
        ankle=ankle, sites=sites, anchors=rng.normal(scale=0.1, size=(*shape, 4, 3)),
        full=rng.uniform(0.7, 0.95, size=shape), steps=steps, state=state,
        st=SimpleNamespace(foot_x=foot_x, foot_y=vec(0.3)), variant=plan.Variant(),
        sup=SimpleNamespace(since=since, roll_from=rng.normal(scale=0.01, size=shape)),
        pred=SimpleNamespace(stance=rng.uniform(0.5, 0.7, size=shape[:-1]),
                             time=0.5 + np.cumsum(steps), floor=FlatFloor(0.01)))
    pv = plan.Pivot(weights=weights, tilt=np.zeros(shape), untilted=np.zeros(shape),
                    at=vec(0.1), held=vec(0.1), swung=rng.random(shape) < 0.8)
    return ch, pv, vec(0.2)


def stage_by_stage(ch: Any, pv: Any) -> tuple[FloatArray, ...]:
    """``plan._stance_offset`` of a level chunk as its stages' own functions, one call each
    (their early returns where a stage's constant is 0), composed in NumPy."""
    rot_s, _ = plan._turn_and_flatten(ch, pv)
    lag, slap = stance_stages.slap(ch, pv)
    lagged = rot_s - lag[..., None] * ch.lateral
    held_pv = stance_stages.slap_about_heel(ch, pv, lag, rot_s, lagged)
    rot_s = lagged
    d_s, rot_t, hold = stance_stages.stretch_held(ch, held_pv, rot_s)
    d_s, rot_s, landing = stance_stages.landing_turn(ch, pv, d_s, rot_t, rot_s)
    roll = plan._roll(ch)
    return (np.concatenate([d_s, rot_s, (roll - ch.st.foot_y[..., 2])[..., None]], axis=-1),
            hold, slap, pv.strike_or(ch.state.strike_pitch), ch.state.flat_filter, landing)


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("stages", ["all", "no heel", "stages", "none"])
def test_stance_parts_of_random_chunks_to_the_bit(shape: tuple[int, ...], stages: str,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """The whole stance offset after the turn (the turn given) against the NumPy
    composition, every stage on, and without the slap's turn about the heel
    (SLAP_PIVOT_HEEL 0); every stage on, and every stage off (their constants 0: the
    carried values passed on), against the stages' own functions (:func:`stage_by_stage`)."""
    if stages == "no heel":
        monkeypatch.setattr(plan, "SLAP_PIVOT_HEEL", 0.0)
    if stages == "none":
        for name in ("SLAP_TIME", "STRETCH_HOLD_TIME", "LANDING_TURN", "SLAP_PIVOT_HEEL"):
            monkeypatch.setattr(plan, name, 0.0)
    rng = np.random.default_rng(18)
    for _ in range(20):
        ch, pv, rot_s = random_chunk(rng, shape)
        monkeypatch.setattr(plan, "_turn_and_flatten", lambda ch, pv, r=rot_s: (r, None))
        want = (stage_by_stage if stages in ("stages", "none") else numpy_stance_offset)(
            cast(plan.Chunk, ch), pv)
        got = plan._stance_offset(cast(plan.Chunk, ch), pv)
        for g, w in zip(got, want, strict=True):
            assert_same_bits(g, w)


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
def test_slap_about_heel_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...]) -> None:
    """The held point moved so that the slap's lag turns the foot about its coach's heel
    (stance_stages.slap_about_heel, its compiled pass) against its NumPy expressions
    (test_stance_offset_rows.numpy_slap_about_heel): lags of 0 (the held point as it is),
    NaN and either sign, NaN among the rotations and points."""
    rng = np.random.default_rng(10)
    for _ in range(20):
        ch, pv, rot_s = random_chunk(rng, shape)
        lag = np.where(rng.random(shape) < 0.4, 0.0, rng.normal(scale=0.05, size=shape))
        lag.reshape(-1)[rng.integers(0, lag.size)] = np.nan
        rot_s.reshape(-1)[rng.integers(0, rot_s.size)] = np.nan
        lagged = rot_s - lag[..., None] * ch.lateral
        got = stance_stages.slap_about_heel(cast(plan.Chunk, ch), pv, lag, rot_s, lagged)
        want = numpy_slap_about_heel(ch, pv, lag, rot_s, lagged)
        assert_same_bits(got.held, want.held)
        moved = (got.held != pv.held).any(axis=-1)
        assert moved.any() and not moved[lag == 0.0].any()


@pytest.mark.parametrize("constraint, style", [(3, "neutral"), (3, "limp_left"),
                                               (4, "tired"), (5, "neutral")])
def test_stance_parts_of_real_walks_to_the_bit(constraint: int, style: str,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """Every chunk of real walks, the six results and the stages' own functions (one call
    each) against the NumPy composition."""
    w = Walker(1.2, constraint=constraint, seed=6, style=style,
               floor=ramp_and_bumps() if constraint == 5 else None)
    seen = spied_walk(monkeypatch, "_stance_offset", w, 80)
    assert len(seen) >= 80
    for ch, pv in seen:
        for g, x in zip(plan._stance_offset(ch, pv), numpy_stance_offset(ch, pv), strict=True):
            assert_same_bits(g, x)


def test_stance_parts_of_a_crowd_to_the_bit(monkeypatch: pytest.MonkeyPatch) -> None:
    """A crowd's chunks (a batch axis of walkers, their VR apart) at constraint 3."""
    crowd = Crowd(6, vr=np.linspace(0.4, 2.2, 6), lane=np.arange(6) * 0.8, constraint=3,
                  seed=2)
    seen: list[tuple[Any, ...]] = []
    real = plan._stance_offset

    def spy(*args: Any) -> Any:
        seen.append(args)
        return real(*args)

    monkeypatch.setattr(plan, "_stance_offset", spy)
    for _ in range(40):
        crowd.step(1 / 60)
    monkeypatch.undo()
    assert seen and seen[0][0].contact.shape[1:] == (6, 2)
    for ch, pv in seen:
        for g, x in zip(plan._stance_offset(ch, pv), numpy_stance_offset(ch, pv), strict=True):
            assert_same_bits(g, x)
