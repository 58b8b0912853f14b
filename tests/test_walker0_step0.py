"""Session 15 (c0step): a batch's uncorrected step (constraint 0) in one compiled call.

:func:`freewalk.walking.pipeline.step0` is checked against the stages it replaces, called
one by one (:func:`~freewalk.walking.predict.predict` then
:func:`~freewalk.walking.supports.unlaid_step`), bit for bit, over steps that take every
foot through contacts starting and ending; its two arithmetic helpers against the NumPy
expressions they replace; and the steps it does not take are left to those stages.
"""

from __future__ import annotations

import dataclasses
from dataclasses import fields

import numpy as np
import pytest

from freewalk.frozen import built
from freewalk.model.motor import LEG_FRACTION
from freewalk.paths import Path
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.pipeline import step0
from freewalk.walking.predict import predict
from freewalk.walking.records import LastPose, Moment, Pose
from freewalk.walking.supports import SupportState, unlaid_step

DT = 1.0 / 60.0


def same_bits(a: object, b: object) -> bool:
    """Equal shapes, dtypes and bytes (NaN equal to NaN of the same bits, -0.0 not 0.0)."""
    x, y = np.asarray(a), np.asarray(b)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


@pytest.mark.parametrize(("n", "phases", "public", "style"), [
    (1, False, True, "neutral"), (1, True, False, "neutral"), (6, False, False, "tired"),
    (6, True, True, "neutral")])
def test_step0_is_the_stages_one_by_one(n: int, phases: bool, public: bool,
                                        style: str) -> None:
    crowd = Crowd(n, vr=np.linspace(0.5, 2.5, n), lane=np.arange(n) * 0.7, constraint=0,
                  phases=phases, public_path=public, style=style, height=1.6)
    for k in range(45):
        crowd.step(DT)
        st = crowd.state
        moment = crowd._moment(False)
        done = step0(crowd.model, st.options, moment, st.support)
        assert done is not None
        pose, state = done
        pred = predict(crowd.model, st.options, moment)
        contact, active, carried = unlaid_step(pred, st.support, phases)
        expected = {
            "time": np.asarray(moment.time, dtype=np.float64), "positions": pred.positions,
            "rotations": pred.world, "local": pred.local, "sites": pred.sites,
            "phase": pred.cycle.phase, "support": pred.cycle.support,
            "double_support": pred.cycle.double_support, "contact": contact,
            "active_support": active, "residual": np.zeros(n), "coach": pred.q_coach,
            "progress": pred.arc}
        for name, value in expected.items():
            assert same_bits(getattr(pose, name), value), (k, name)
        for f in fields(SupportState):
            assert same_bits(getattr(state, f.name), getattr(carried, f.name)), (k, f.name)
        assert not np.shares_memory(pose.contact, state.contact)


def test_arc_and_level_rows_are_their_expressions() -> None:
    from freewalk.walking.step0_kernel import arc_rows, level_rows

    rng = np.random.default_rng(3)
    start, d_pers, h = rng.normal(size=7), rng.uniform(0, 50, 7), rng.uniform(0.5, 2.5, 7)
    arc = np.empty(7)
    assert arc_rows(start, d_pers, LEG_FRACTION, h, arc)
    assert same_bits(arc, start + d_pers * LEG_FRACTION * h)
    d_pers[3] = np.inf
    assert not arc_rows(start, d_pers, LEG_FRACTION, h, arc)
    position, tcp = rng.normal(size=(7, 3)), rng.uniform(0, 0.1, 7)
    position[0, 2] = -0.0
    z = np.empty(7)
    level_rows(position, True, tcp, h, z)
    assert same_bits(z, position[:, 2] - tcp * h)
    level_rows(position, False, tcp, h, z)
    assert same_bits(z, position[:, 2] - 0.0)


def test_steps_step0_does_not_take() -> None:
    circle = Crowd(2, constraint=0, path=Path.circle(4.0))
    assert step0(circle.model, circle.state.options, circle._moment(False),
                 circle.state.support) is None
    w = Walker(1.0, constraint=0)
    w.step(DT)
    # (an arc length that is not finite, past the options' own check: the stages refuse it)
    far = dataclasses.replace(w.state.options, start=np.array([np.inf]))
    assert step0(w.model, far, w._moment(False), w.state.support) is None
    # a crowd whose outputs go in its blocks (from Blocks.least bytes on) takes the pass
    pooled = Crowd(3, constraint=0)
    assert pooled._blocks is not None
    moment, st = pooled._moment(False), pooled.state
    assert step0(pooled.model, st.options, moment, st.support, pooled._blocks) is not None
    pooled._blocks.least = 0
    assert step0(pooled.model, st.options, moment, st.support, pooled._blocks) is None


def test_a_walker_at_constraint_0_steps_through_step0() -> None:
    w = Walker(1.3, constraint=0)
    first = w.step(DT)
    second = w.step(DT)
    assert first.positions.shape == (21, 3) and second.time == 2 * DT
    for f in fields(first):
        a, b = getattr(first, f.name), getattr(second, f.name)
        if isinstance(a, np.ndarray) and a.size > 1:
            assert not np.shares_memory(a, b), f.name


def test_records_built_without_init_hold_every_field() -> None:
    w = Walker(1.1, constraint=0)
    w.step(DT)
    for record, cls in ((w._last, LastPose), (w._last.pose, Pose), (w._moment(False), Moment)):
        assert type(record) is cls
        assert list(record.__dict__) and set(record.__dict__) == {f.name for f in fields(cls)}
    pose = w._last.pose
    values = {f.name: getattr(pose, f.name) for f in fields(Pose)}
    made = built(Pose, **values)
    assert all(getattr(made, k) is v for k, v in values.items())
    assert repr(made) == repr(Pose(**values))
    with pytest.raises(dataclasses.FrozenInstanceError):
        made.time = 0.0  # type: ignore[misc, assignment]
