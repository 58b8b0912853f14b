"""The pivot of each foot (plan._pivot, compiled in pivot_kernel's three passes) against the
NumPy expressions it replaced, to the bit (NaN at the same places, the other values' int64
views): the tilt and the untilted slope, the logistic shares (``sigmoid``, one operation at a
time), the hover's ``smooth_ramp`` (its NumPy expression) and the unchanged row kernels of
plan_kernel about them. On random chunks (NaN among the points, coach heels above and below
the level, hovers on both sides of the rounding, every variant: tilted or not, level or
uneven, a mandatory support range, a foot laid flat; with and without a batch axis, and two)
and on the chunks of real walks (constraint 3 on the level, 4, and 5 on the bumpy ramp)."""

from __future__ import annotations

import math
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.floor import LevelFloor, ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker


def numpy_sigmoid(x: FloatArray) -> FloatArray:
    """The logistic function as ``smooth.sigmoid`` writes it."""
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * x)))


def numpy_smooth_ramp(x: FloatArray, w: float) -> FloatArray:
    """``smooth.smooth_ramp``'s NumPy expression."""
    u = np.clip((x / w + 1.0) * 0.5, 0.0, 1.0)
    inside = 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))
    return np.asarray(np.where(x >= w, x, inside))


def numpy_pivot(ch: Any) -> dict[str, FloatArray]:
    """``plan._pivot`` before its glue was compiled: the shares' tilt and logistic functions
    and the hover's ramp NumPy's expressions, about plan_kernel's rows."""
    import freewalk.walking.plan_kernel as plan_kernel

    v = ch.variant
    slope = plan._sole_pitch(ch.anchors)
    tilt = slope if v.tilt else np.zeros_like(slope)
    if v.uneven and v.tilt:
        tilt = plan._slope_tilt(slope, plan._sole_pitch(ch.sites))
    untilted = slope - tilt
    w_heel = numpy_sigmoid((ch.st.foot_x[..., 2] - untilted) / plan.PIVOT_BAND)
    w_ext = numpy_sigmoid(-(ch.st.toe_x[..., 2] - untilted) / plan.PIVOT_BAND)
    level = np.zeros_like(untilted) if v.uneven else untilted
    c = ch.contact.shape
    walkers = math.prod(c[1:-1])
    foot = (c[0], walkers, 2)

    def rows(x: Any, tail: tuple[int, ...] = ()) -> Any:
        return np.ascontiguousarray(np.broadcast_to(x, (*c, *tail))).reshape(*foot, *tail)

    fl = ch.pred.floor
    ground_sites = fl.height(ch.sites)
    ground_anc = fl.height(ch.anchors)
    weights, at, above, stretch_w = np.empty((4, *foot, 3))
    swung = np.empty(foot, dtype=np.bool_)
    slow = np.empty(foot)
    strike = plan._pivot_strike(cast(plan.Chunk, ch), untilted)
    heights = np.ascontiguousarray(np.broadcast_to(ch.pred.heights, c[:-1])).reshape(foot[:2])
    low = np.array(np.broadcast_to(ch.state.land_low, c[1:]), dtype=float).reshape(walkers, 2)
    plan_kernel.pivot_rows(
        rows(ch.anchors, (4, 3)), rows(ch.sites, (4, 3)), rows(ch.st.foot_x[..., 2]),
        rows(w_heel), rows(w_ext), rows(level), rows(ch.sup.since),
        rows(ch.pred.cycle.phase), rows(np.asarray(ch.pred.stance)[..., None]), heights,
        ch.geo.heel_ball_reach, rows(ch.st.pivots, (7, 3)),
        rows(ground_sites, (4,)), rows(ground_anc, (4,)), rows(ch.contact),
        np.ascontiguousarray(np.broadcast_to(ch.state.contact, c[1:])).reshape(walkers, 2),
        np.ascontiguousarray(np.broadcast_to(ch.state.swung, c[1:])).reshape(walkers, 2),
        plan._PIVOT_CONSTS(v), rows(strike), weights, at, above, swung, slow, stretch_w,
        plan._land_low(v, fl), low)
    hover = np.zeros_like(above) if v.phases else numpy_smooth_ramp(above, plan.PIVOT_HOVER)
    ease, held = np.empty(foot), np.empty((*foot, 3))
    plan_kernel.land_ease_rows(rows(ch.contact).reshape(-1), swung.reshape(-1),
                               rows(ch.sup.since).reshape(-1),
                               plan._EASE_CONSTS_FLAT if v.flat else plan._EASE_CONSTS,
                               plan._SLOW_HEEL_CONSTS(v)[0], slow.reshape(-1),
                               ease.reshape(-1))
    plan_kernel.held_rows(rows(ch.anchors, (4, 3)), rows(ch.sites, (4, 3)), hover, weights,
                          ease, not v.phases, plan._HELD_CONSTS, plan._SLOW_HEEL_CONSTS(v),
                          slow, held)
    return {"weights": weights.reshape(*c, 3, 1), "tilt": np.asarray(tilt),
            "untilted": untilted, "at": at.reshape(*c, 3), "held": held.reshape(*c, 3),
            "swung": swung.reshape(c), "w_heel": w_heel, "hover": hover,
            "low": low.reshape(np.shape(ch.state.land_low))}


def assert_pivot_is_numpy(ch: Any) -> dict[str, FloatArray]:
    """plan._pivot of ``ch`` the same bits as :func:`numpy_pivot`'s: its NumPy reference
    returned."""
    want = numpy_pivot(ch)
    got = plan._pivot(cast(plan.Chunk, ch))
    for name in ("weights", "tilt", "untilted", "at", "held", "swung", "low"):
        assert_same_bits(getattr(got, name), want[name])
    return want


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...], variant: Any) -> Any:
    """A chunk's stand-in of per-foot ``shape`` (F, ..., 2): the points near the floor (the
    coach's heels and toes about the sole's slope, the anchors' heights within and beyond
    the hover's rounding), NaN in a few coordinates (on a height field, heights only); the
    coach's points views of its joints, as the coach's are."""
    def pts(scale: float, tail: tuple[int, ...]) -> FloatArray:
        x = rng.normal(scale=scale, size=(*shape, *tail))
        x.reshape(-1)[rng.integers(0, x.size, 2)] = np.nan
        return x

    sites = pts(0.1, (4, 3))
    anchors = sites + rng.normal(scale=0.004, size=sites.shape)
    anchors[..., 3, 2] = anchors[..., 0, 2] + rng.normal(scale=0.05, size=shape)
    if variant.uneven:  # (a height field takes no NaN where: NaN heights only)
        for x in (sites, anchors):
            x[..., :2] = np.nan_to_num(x[..., :2])
            x[..., 2].reshape(-1)[rng.integers(0, x[..., 2].size, 2)] = np.nan
    joints = pts(0.05, (9,))  # (heel and toes: strided views, as the coach's)
    contact = rng.random(shape) < 0.6
    batch = shape[1:-1]
    floor = ramp_and_bumps() if variant.uneven else LevelFloor(
        z=rng.normal(scale=0.01, size=shape[:-1]))
    return SimpleNamespace(
        anchors=anchors, sites=sites, contact=contact, variant=variant,
        st=SimpleNamespace(foot_x=joints[..., 0:3], toe_x=joints[..., 3:6],
                           pivots=pts(0.5, (7, 3))),
        sup=SimpleNamespace(since=rng.uniform(-0.05, 0.6, size=shape)),
        pred=SimpleNamespace(floor=floor, heights=rng.uniform(1.5, 2.0, size=shape[:-1]),
                             cycle=SimpleNamespace(phase=rng.random(shape)),
                             stance=plan._STANCE_AT_REST - plan._STANCE_PER_FC * rng.uniform(
                                 0.3, 0.7, size=shape[:-1])),
        state=SimpleNamespace(contact=rng.random((*batch, 2)) < 0.5,
                              swung=rng.random((*batch, 2)) < 0.5,
                              land_low=rng.uniform(0.0, 0.003, size=(*batch, 2)),
                              strike_pitch=rng.normal(scale=0.1, size=(*batch, 2))),
        geo=SimpleNamespace(heel_ball_reach=rng.uniform(0.4, 0.6, size=(2, 2))))


VARIANTS = [plan.Variant(), plan.Variant(tilt=False), plan.Variant(uneven=True),
            plan.Variant(tilt=False, uneven=True), plan.Variant(phases=True),
            plan.Variant(flat=True)]


@pytest.mark.parametrize("shape", [(6, 5, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("variant", VARIANTS, ids=repr)
@pytest.mark.filterwarnings("ignore:invalid value encountered in logaddexp")  # (NaN pitches)
def test_pivot_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], variant: Any
                                                   ) -> None:
    rng = np.random.default_rng(17)
    for _ in range(10):
        assert_pivot_is_numpy(random_chunk(rng, shape, variant))


def test_random_chunks_meet_both_sides_of_each_branch() -> None:
    """The coach's heels above and below the level (the heel's hold on or off), the hover
    below, within and beyond its rounding, NaN in the shares: the branches above are met."""
    rng = np.random.default_rng(17)
    ch = random_chunk(rng, (6, 5, 2), plan.Variant())
    want = numpy_pivot(ch)
    above = ch.st.foot_x[..., 2] > want["untilted"]
    assert above.any() and (~above & ~np.isnan(want["untilted"])).any()
    hover = want["hover"]
    assert (hover == 0.0).any() and ((hover > 0.0) & (hover < 0.01)).any()
    assert (hover > 2 * plan.PIVOT_HOVER).any() and np.isnan(want["w_heel"]).any()


@pytest.mark.parametrize("constraint", [3, 4, 5])
def test_pivot_of_real_walks_to_the_bit(constraint: int, monkeypatch: pytest.MonkeyPatch
                                        ) -> None:
    """Every chunk of a Walker's and a Crowd's walk (a VR change among them) at
    ``constraint`` (5: on the bumpy ramp)."""
    seen: list[plan.Chunk] = []
    real = plan._pivot

    def spy(ch: plan.Chunk) -> Any:
        seen.append(ch)
        return real(ch)

    monkeypatch.setattr(plan, "_pivot", spy)
    floor = ramp_and_bumps() if constraint == 5 else None
    w = Walker(1.3, constraint=constraint, seed=2, floor=floor)
    crowd = Crowd(4, vr=np.linspace(0.5, 2.0, 4), constraint=constraint, seed=3)
    for k in range(80):
        if k == 40:
            w.set_vr(2.2)
        w.step(1 / 60)
        crowd.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 160 and seen[0].variant.uneven == (constraint == 5)
    for ch in seen:
        assert_pivot_is_numpy(ch)
