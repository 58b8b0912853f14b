"""The stance offset's compiled passes (freewalk.walking.stance_offset_kernel, in
plan._stance_offset) against the NumPy expressions they replaced, to the bit (NaN at the
same places, every other value's int64 view): the landing turn (stance_stages.landing_turn) and the
slap's lag (stance_stages.slap) on random chunks (NaN among the inputs; strikes in the chunk and
carried, feet still turned and none; steps of 0, pitches beyond the sine's range; with and
without a batch axis) and on the chunks of real walks (constraint 3 on the level, a limping
and a tired style; constraint 5 on the bumpy ramp)."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
import stance_stages
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.floor import FlatFloor, Floor, FunctionFloor, LevelFloor, ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Walker
from freewalk.walking.smooth import lowpass
from freewalk.walking.supports import last_index


def numpy_landing_turn(ch: Any, pv: Any, d_s: FloatArray, rot_s: FloatArray,
                       unstretched: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``plan._landing_turn`` before it was compiled, one array operation at a time (its
    ``_at_strike`` and ``smootherstep`` written out)."""
    state, v = ch.state, ch.variant
    if plan.LANDING_TURN <= 0.0 or v.uneven or v.flat:
        return d_s, rot_s, state.landing_turn
    contact, lateral = ch.contact, ch.lateral
    u = np.clip(pv.heel / plan.LANDING_TURN_HEEL, 0.0, 1.0)
    share = 1.0 - u * u * u * (10.0 + u * (6.0 * u - 15.0))
    roll = np.add.reduce((rot_s - unstretched) * lateral, axis=-1) * share
    values = np.where(contact & pv.swung, roll, 0.0)
    before = np.concatenate([np.broadcast_to(state.contact, contact.shape[1:])[None],
                             contact[:-1]])
    k = last_index(contact & ~before, -1)
    at = np.take_along_axis(values, np.maximum(k, 0), axis=0)
    eased = np.where(k >= 0, at, np.asarray(state.landing_turn)[None])
    u = np.clip(ch.sup.since / plan.LANDING_TURN, 0.0, 1.0)
    left = np.where(contact & pv.swung, 1.0 - u * u * u * (10.0 + u * (6.0 * u - 15.0)), 0.0)
    if not bool(np.any(left * eased != 0.0)):
        return d_s, rot_s, eased[-1]
    ball = ch.ball
    pivot = plan._rotated(rot_s, ball + d_s, pv.at, ball)
    rot_e = rot_s - (left * eased)[..., None] * lateral
    return pivot - plan._rotated(rot_e, ball, pv.at, ball), rot_e, eased[-1]


def numpy_slap(ch: Any, pv: Any) -> tuple[FloatArray, FloatArray]:
    """``plan._slap`` before it was compiled, one array operation at a time (the filter
    itself, :func:`~freewalk.walking.smooth.lowpass`, as it called it)."""
    state, contact = ch.state, ch.contact
    carried = state.slap
    pitch = np.arcsin(np.clip(ch.st.foot_x[..., 2], -1.0, 1.0))
    shape = pitch.shape
    carried = np.broadcast_to(carried, (*shape[1:], 4))
    seq = np.concatenate([carried[None, ..., 3], carried[None, ..., 2], pitch], axis=0)
    d2 = seq[2:] - 2.0 * seq[1:-1] + seq[:-2]
    dt = ch.steps.reshape(-1, *([1] * (len(shape) - 1)))
    since = ch.sup.since
    drive = (contact & (since > 0.0) & (since < plan.SLAP_SPAN) & pv.swung
             & np.isfinite(d2) & (dt > 0.0))
    # (on a height field its own time and share: session 18)
    time, share = ((plan.SLAP_FIELD_TIME, plan.SLAP_FIELD_SHARE) if ch.variant.uneven
                   else (plan.SLAP_TIME, plan.SLAP_SHARE))
    gain = share * time ** 2
    x = np.where(drive, -d2 * gain / np.where(dt > 0.0, dt * dt, 1.0), 0.0)
    e, carry = lowpass(x, ch.pred.time, carried[..., :2], state.last_time, time,
                       steps=ch.steps)
    last = np.stack([pitch[-1], seq[-2]], axis=-1)
    return np.where(contact, e, 0.0), np.concatenate([carry, last], axis=-1)


def numpy_slap_about_heel(ch: Any, pv: Any, lag: FloatArray, rot_s: FloatArray,
                          lagged: FloatArray) -> Any:
    """``plan._slap_about_heel`` before it was compiled (session 18's h18-strike), one array
    operation at a time: ``pv`` with its held point moved by SLAP_PIVOT_HEEL of the way from
    where the foot turned with the lag puts its coach's heel to where the turn alone does,
    where there is a lag."""
    if plan.SLAP_PIVOT_HEEL <= 0.0:
        return pv
    heel = ch.sites[..., 0, :]
    moved = plan._rotated(rot_s, pv.held, heel, pv.at) - plan._rotated(lagged, pv.held, heel,
                                                                       pv.at)
    held = np.where((lag != 0.0)[..., None], pv.held + plan.SLAP_PIVOT_HEEL * moved, pv.held)
    if isinstance(pv, plan.Pivot):
        return dataclasses.replace(pv, held=held)
    return SimpleNamespace(**{**vars(pv), "held": held})


def numpy_roll(ch: Any) -> FloatArray:
    """``plan._roll`` before it was compiled."""
    st, fl = ch.st, ch.pred.floor
    if not ch.variant.tilt:
        return np.asarray(st.foot_y[..., 2])
    lateral = ch.lateral
    centre = 0.5 * (ch.anchors[..., 0, :2] + ch.anchors[..., 3, :2])
    across = 0.5 * (fl.height(centre + plan.ROLL_SPAN * lateral[..., :2])
                    - fl.height(centre - plan.ROLL_SPAN * lateral[..., :2])) / plan.ROLL_SPAN
    roll_s = across / np.sqrt(1.0 + across * across) + ch.sup.roll_from
    return np.asarray(roll_s + plan.ROLL_KEEP * (st.foot_y[..., 2] - roll_s))


def numpy_softness(ch: Any) -> FloatArray:
    """``plan._stretch_softness`` before it was compiled."""
    stance = ch.pred.stance[..., None]
    fc = (plan._STANCE_AT_REST - stance) / plan._STANCE_PER_FC
    lo, hi = plan.STRETCH_SLOW_FC
    u = np.clip((fc - lo) / (hi - lo), 0.0, 1.0)
    slow = 1.0 - u * u * u * (10.0 + u * (6.0 * u - 15.0))
    ramp = plan.STRETCH_SLOW_RAMP_FLAT if ch.variant.flat else plan.STRETCH_SLOW_RAMP
    u = np.clip(ch.sup.since / ramp, 0.0, 1.0)
    narrow = slow * (u * u * u * (10.0 + u * (6.0 * u - 15.0)))
    return np.asarray(plan.STRETCH_SOFTNESS
                      - (plan.STRETCH_SOFTNESS - plan.STRETCH_SLOW_SOFTNESS) * narrow)


def numpy_need(ch: Any, rot: FloatArray, rot_s: FloatArray) -> FloatArray:
    """The stretched leg's roll in ``plan._stretch_held`` before it was compiled."""
    return np.asarray(np.where(ch.contact, np.add.reduce((rot - rot_s) * ch.lateral, axis=-1),
                               0.0))


def numpy_stance_offset(ch: plan.Chunk, pv: plan.Pivot) -> tuple[FloatArray, ...]:
    """``plan._stance_offset`` with the expressions compiled since in NumPy (the landing
    turn, the slap, the stretch's need, the roll, the move's rows; the stages that were
    compiled before called as they are)."""
    import freewalk.walking.hold_kernel as hold_kernel

    rot_s, _ = plan._turn_and_flatten(ch, pv)
    lag, slap = numpy_slap(ch, pv)
    lagged = rot_s - lag[..., None] * ch.lateral
    # (the stretch on the pivot whose held point turns the lag about the heel: session 18)
    held_pv = numpy_slap_about_heel(ch, pv, lag, rot_s, lagged)
    rot_s = lagged
    d_s, rot_t = plan._stretch(ch, held_pv, rot_s)
    hold = ch.state.stretch_hold
    if not ch.variant.flat:
        need = numpy_need(ch, rot_t, rot_s)
        held, hold = lowpass(-need, ch.pred.time, ch.state.stretch_hold, ch.state.last_time,
                             plan.STRETCH_HOLD_TIME, below=plan.STRETCH_HOLD_SOFTNESS,
                             steps=ch.steps, restart=~ch.contact)
        pitch = np.empty(need.shape)
        if hold_kernel.stretch_hold_rows(need.reshape(-1), np.ascontiguousarray(held).reshape(-1),
                                         np.ascontiguousarray(ch.sup.since).reshape(-1),
                                         np.array([plan.HEEL_HOLD, plan.STRETCH_HOLD_FROM,
                                                   plan.STRETCH_HOLD_SPAN]),
                                         pitch.reshape(-1)):
            d_s, rot_t = plan._stretch(ch, held_pv, rot_s, pitch)
    d_s, rot_s, landing = numpy_landing_turn(ch, pv, d_s, rot_t, rot_s)
    fl, ball, contact = ch.pred.floor, ch.ball, ch.contact
    if ch.variant.phases:
        pts_s = plan._rotated_points(rot_s, ball + d_s, ch.sites, ball)
        low = np.minimum.reduce(pts_s[..., 2] - fl.height(pts_s), axis=-1)
        d_s = d_s.copy()
        d_s[..., 2] -= np.where(contact, np.maximum(low, 0.0), 0.0)
    if ch.variant.uneven:
        d_s, rot_s = plan._rest_rigid(ch.sites, ball, pv.at, d_s, rot_s, ch.headings, fl,
                                      contact)
    roll = numpy_roll(ch)
    strike, flat = pv.strike_or(ch.state.strike_pitch), ch.state.flat_filter
    if ch.variant.flat:
        d_s, rot_s, roll, strike, flat = plan._lay_flat(ch, pv, d_s, rot_s, roll)
    return (np.concatenate([d_s, rot_s, (roll - ch.st.foot_y[..., 2])[..., None]], axis=-1),
            hold, slap, strike, flat, landing)


def random_landing(rng: np.random.Generator, shape: tuple[int, ...], recent: bool
                   ) -> tuple[Any, Any, FloatArray, FloatArray, FloatArray]:
    """A chunk's and pivot's stand-ins of per-foot ``shape`` (F, ..., 2) and the move's
    arrays, NaN in a few values of each; ``recent``: some feet landed within LANDING_TURN
    (still turned), else every contact older (and the roll's inputs without NaN, which
    would leave a NaN weight)."""
    def vec(scale: float, nan: bool = True) -> FloatArray:
        x = rng.normal(scale=scale, size=(*shape, 3))
        if nan:
            x.reshape(-1)[rng.integers(0, x.size, 2)] = np.nan
        return x

    contact = rng.random(shape) < 0.6
    since = rng.uniform(0.0, 0.3 if recent else 0.0, size=shape) \
        + (0.0 if recent else plan.LANDING_TURN + 0.01)
    since.reshape(-1)[rng.integers(0, since.size)] = np.nan if recent else 1.0
    heel = rng.uniform(-0.1, 0.4, size=shape)
    if recent:
        heel.reshape(-1)[rng.integers(0, heel.size)] = np.nan
    carried = rng.normal(scale=0.03, size=shape[1:])
    carried.reshape(-1)[0] = -0.0
    state = SimpleNamespace(contact=rng.random(shape[1:]) < 0.5, landing_turn=carried)
    ch = SimpleNamespace(contact=contact, lateral=vec(1.0, recent), ball=vec(0.2),
                         sup=SimpleNamespace(since=since), state=state,
                         variant=plan.Variant())
    pv = SimpleNamespace(heel=heel, swung=rng.random(shape) < 0.8, at=vec(0.2))
    rot_s = vec(0.3, recent)
    unstretched = rot_s + np.where(rng.random((*shape, 1)) < 0.5, 0.0, vec(0.05, recent))
    return ch, pv, vec(0.05), rot_s, unstretched


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("recent", [False, True])
def test_landing_turn_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...],
                                                          recent: bool) -> None:
    rng = np.random.default_rng(17)
    moved = 0
    for _ in range(30):
        ch, pv, d_s, rot_s, unstretched = random_landing(rng, shape, recent)
        want = numpy_landing_turn(ch, pv, d_s, rot_s, unstretched)
        moved += want[1] is not rot_s
        got = stance_stages.landing_turn(cast(plan.Chunk, ch), cast(plan.Pivot, pv), d_s, rot_s,
                                 unstretched)
        for g, w in zip(got, want, strict=True):
            assert_same_bits(g, w)
    # (both sides met: the feet turned back, and none, where the contacts are old)
    assert (moved > 0) == recent


def spied_walk(monkeypatch: pytest.MonkeyPatch, name: str, walker: Walker, steps: int
               ) -> list[tuple[Any, ...]]:
    """The arguments of every call of ``plan.<name>`` over ``steps`` steps of ``walker``."""
    seen: list[tuple[Any, ...]] = []
    real = getattr(plan, name)

    def spy(*args: Any) -> Any:
        seen.append(args)
        return real(*args)

    monkeypatch.setattr(plan, name, spy)
    for _ in range(steps):
        walker.step(1 / 60)
    monkeypatch.undo()
    return seen


def landing_args(ch: plan.Chunk, pv: plan.Pivot) -> tuple[Any, ...]:
    """``plan._landing_turn``'s arguments in ``plan._stance_offset`` of ``ch`` and ``pv``."""
    rot_s, _ = plan._turn_and_flatten(ch, pv)
    lag, _ = stance_stages.slap(ch, pv)
    lagged = rot_s - lag[..., None] * ch.lateral
    held_pv = stance_stages.slap_about_heel(ch, pv, lag, rot_s, lagged)
    d_s, rot_t, _ = stance_stages.stretch_held(ch, held_pv, lagged)
    return ch, pv, d_s, rot_t, lagged


@pytest.mark.parametrize("constraint, style", [(3, "neutral"), (3, "limp_left"),
                                               (5, "neutral")])
def test_landing_turn_of_real_walks_to_the_bit(constraint: int, style: str,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    w = Walker(0.8, constraint=constraint, seed=2, style=style,
               floor=ramp_and_bumps() if constraint == 5 else None)
    # (the landing turn's arguments as the stance offset's stages make them: since session
    # 18 its one compiled call runs them, plan._landing_turn is their stage-by-stage form)
    seen = [landing_args(ch, pv) for ch, pv in spied_walk(monkeypatch, "_stance_offset", w, 120)]
    assert len(seen) >= 120
    moved = 0
    for args in seen:
        want = numpy_landing_turn(*args)
        moved += want[1] is not args[3]
        for g, x in zip(stance_stages.landing_turn(*args), want, strict=True):
            assert_same_bits(g, x)
    # (limp_left's right foot lands on its ball: its roll is eased in; a heel strike's is
    # faded out by the heel's share, and a height field has no landing turn)
    assert (moved > 0) == (style == "limp_left")


def random_slap(rng: np.random.Generator, shape: tuple[int, ...], batch_carry: bool,
                field: bool = False) -> tuple[Any, Any]:
    """A chunk's and pivot's stand-ins for the slap of per-foot ``shape`` (F, ..., 2): the
    coach's pitch's sine (a few beyond +-1 and NaN), contacts young and old, steps of 0
    among them; the carry one per foot of the batch or one (2, 4) for all
    (``batch_carry``); on a height field with ``field`` (its own time and share)."""
    frames = shape[0]
    sine = rng.uniform(-0.4, 0.4, size=shape)
    sine.reshape(-1)[rng.integers(0, sine.size, 2)] = (1.5, np.nan)
    foot_x = np.zeros((*shape, 3))
    foot_x[..., 2] = sine
    since = rng.uniform(-0.02, 0.3, size=shape)
    since.reshape(-1)[rng.integers(0, since.size)] = np.nan
    steps = rng.uniform(0.005, 0.03, size=frames)
    steps[rng.random(frames) < 0.2] = 0.0
    slap = rng.normal(scale=0.05, size=(*shape[1:], 4) if batch_carry else (2, 4))
    slap.reshape(-1)[0] = np.nan
    state = SimpleNamespace(slap=slap, last_time=0.5)
    ch = SimpleNamespace(contact=rng.random(shape) < 0.7, st=SimpleNamespace(foot_x=foot_x),
                         sup=SimpleNamespace(since=since), steps=steps,
                         pred=SimpleNamespace(time=0.5 + np.cumsum(steps)), state=state,
                         variant=plan.Variant(uneven=field))
    return ch, SimpleNamespace(swung=rng.random(shape) < 0.8)


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("batch_carry, field", [(False, False), (True, False), (True, True)])
def test_slap_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], batch_carry: bool,
                                                  field: bool) -> None:
    rng = np.random.default_rng(13)
    driven = 0
    for _ in range(30):
        ch, pv = random_slap(rng, shape, batch_carry, field)
        want = numpy_slap(ch, pv)
        driven += bool((want[0] != 0.0).any())
        for g, w in zip(stance_stages.slap(cast(plan.Chunk, ch), cast(plan.Pivot, pv)), want,
                        strict=True):
            assert_same_bits(g, w)
    assert driven > 0


@pytest.mark.parametrize("constraint, style", [(3, "neutral"), (3, "tired"), (5, "neutral")])
def test_slap_of_real_walks_to_the_bit(constraint: int, style: str,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    w = Walker(1.3, constraint=constraint, seed=2, style=style,
               floor=ramp_and_bumps() if constraint == 5 else None)
    seen = spied_walk(monkeypatch, "_stance_offset", w, 120)  # (its (ch, pv): the slap's)
    assert len(seen) >= 120
    driven = 0
    for args in seen:
        want = numpy_slap(*args)
        driven += bool((want[0] != 0.0).any())
        for g, x in zip(stance_stages.slap(*args), want, strict=True):
            assert_same_bits(g, x)
    assert driven > 0


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("floor", ["flat", "level", "function"])
def test_roll_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...], floor: str) -> None:
    """The roll on a flat floor, a level floor per frame and walker, and a height function
    (NaN in the anchors, the lateral axes and the coach's roll)."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        fl: Floor = {"flat": FlatFloor(0.1),
                     "level": LevelFloor(rng.normal(size=shape[:-1])),
                     "function": FunctionFloor(lambda x, y: 0.05 * np.sin(3 * x) * y)}[floor]
        anchors = rng.normal(size=(*shape, 4, 3))
        lateral = rng.normal(size=(*shape, 3))
        foot_y = rng.normal(scale=0.3, size=(*shape, 3))
        for x in (anchors, lateral, foot_y):
            x.reshape(-1)[rng.integers(0, x.size)] = np.nan
        if floor == "function":  # (its heights checked finite: no NaN point)
            anchors = np.nan_to_num(anchors)
            lateral = np.nan_to_num(lateral)
        ch = SimpleNamespace(st=SimpleNamespace(foot_y=foot_y), anchors=anchors,
                             lateral=lateral, contact=np.zeros(shape, dtype=bool),
                             pred=SimpleNamespace(floor=fl), variant=plan.Variant(),
                             sup=SimpleNamespace(roll_from=rng.normal(scale=0.01,
                                                                      size=shape)))
        assert_same_bits(plan._roll(cast(plan.Chunk, ch)), numpy_roll(ch))


@pytest.mark.parametrize("shape", [(6, 7, 2), (1, 1, 2), (3, 2, 4, 2)])
def test_need_and_move_rows_are_the_numpy_expressions_to_the_bit(shape: tuple[int, ...]
                                                                 ) -> None:
    """The stretch's need (where and the sum over the axes, -0.0 terms among them) and the
    move's rows (the concatenation) against NumPy's."""
    import freewalk.walking.stance_offset_kernel as stance_kernel

    rng = np.random.default_rng(8)
    rot, rot_s, lateral, d_s, foot_y = rng.normal(size=(5, *shape, 3))
    rot_s.reshape(-1)[:6] = rot.reshape(-1)[:6]  # ((rot - rot_s) . lateral: 0.0 + -0.0 ...)
    lateral.reshape(-1)[:3] = -lateral.reshape(-1)[:3] ** 2
    rot.reshape(-1)[rng.integers(0, rot.size, 2)] = np.nan
    contact = rng.random(shape) < 0.5
    contact.reshape(-1)[:2] = True
    roll = rng.normal(size=shape)
    need = np.empty(shape)
    stance_kernel.stretch_need_rows(rot.reshape(-1, 3), rot_s.reshape(-1, 3),
                                    lateral.reshape(-1, 3), contact.reshape(-1),
                                    need.reshape(-1))
    ch = SimpleNamespace(contact=contact, lateral=lateral)
    assert_same_bits(need, numpy_need(ch, rot, rot_s))
    move = np.empty((*shape, 7))
    stance_kernel.stance_move_rows(d_s.reshape(-1, 3), rot.reshape(-1, 3), roll.reshape(-1),
                                   foot_y.reshape(-1, 3), move.reshape(-1, 7))
    assert_same_bits(move, np.concatenate([d_s, rot, (roll - foot_y[..., 2])[..., None]],
                                          axis=-1))


@pytest.mark.parametrize("constraint, style", [(3, "neutral"), (3, "limp_left"),
                                               (4, "tired"), (5, "neutral")])
def test_stance_offset_of_real_walks_to_the_bit(constraint: int, style: str,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """The whole stance offset of every chunk of real walks against its NumPy expressions
    (:func:`numpy_stance_offset`), all six of its results."""
    w = Walker(1.1, constraint=constraint, seed=4, style=style,
               floor=ramp_and_bumps() if constraint == 5 else None)
    seen = spied_walk(monkeypatch, "_stance_offset", w, 90)
    assert len(seen) >= 90
    for ch, pv in seen:
        assert_same_bits(plan._stretch_softness(ch), numpy_softness(ch))
        want = numpy_stance_offset(ch, pv)
        for g, x in zip(plan._stance_offset(ch, pv), want, strict=True):
            assert_same_bits(g, x)


@pytest.mark.parametrize("shape", [(6, 7, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
def test_softness_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...]) -> None:
    """The stretch's onset width over cycle frequencies below, within and above the slow
    blend (its support share from 0.5 to 0.7) and contacts before and after its ramp, NaN
    among them."""
    rng = np.random.default_rng(9)
    at_ends = between = 0
    for _ in range(10):
        stance = rng.uniform(0.5, 0.7, size=shape[:-1])
        since = rng.uniform(-0.001, 0.003, size=shape)
        if stance.size > 1:  # (a walker of one frame: its NaN would be all of it)
            stance.reshape(-1)[0] = np.nan
        since.reshape(-1)[-1] = np.nan
        ch = SimpleNamespace(pred=SimpleNamespace(stance=stance),
                             sup=SimpleNamespace(since=since),
                             contact=np.zeros(shape, dtype=bool),
                             variant=SimpleNamespace(flat=False))
        want = numpy_softness(ch)
        assert_same_bits(plan._stretch_softness(cast(plan.Chunk, ch)), want)
        ends = (want == plan.STRETCH_SOFTNESS) | (want == plan.STRETCH_SLOW_SOFTNESS)
        at_ends += int(ends.sum())
        between += int((~ends & ~np.isnan(want)).sum())
    assert at_ends > 0 and between > 0
