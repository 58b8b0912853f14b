"""The support analysis at constraints 3-5 in one compiled call
(:func:`freewalk.walking.analyse_kernel.reach_rows` through
:func:`freewalk.walking.supports.analyse`) against the passes it replaced, one after the other
(:func:`~freewalk.walking.supports._contacts`, ``late_unreachable``, ``_cut``, the retry and
``_active_support``, as ``analyse`` called them before), to the bit: analyses captured from
real walks (a Walker at C3 and at C5 on a bumpy ramp, a crowd's rows at C3, clips' chunks at
C3 and C5: frames as the batch axis) and those walks' inputs perturbed at random (NaN sites,
contacts, blocked feet, anchors far out of reach: every branch of the call)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

import freewalk.walking.correct as correct_module
import freewalk.walking.pipeline as pipeline_module
from freewalk.frozen import evolve
from freewalk.model.floor import LevelFloor, ramp_and_bumps
from freewalk.walking import supports as sup
from freewalk.walking.clip import walk_clip
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.ik import LegGeometry
from freewalk.walking.predict import Prediction
from freewalk.walking.supports import Supports, SupportState

Call = tuple[LegGeometry, Prediction, SupportState, int, bool]


def reference(geo: LegGeometry, pred: Prediction, state: SupportState, constraint: int,
              phases: bool) -> Supports:
    """``analyse`` at constraints 3-5 without phases as it was: its passes one by one."""
    sites = pred.sites_per_foot()
    in_support = np.asarray(pred.cycle.support, dtype=bool)
    depth, contact, start, done = sup._contacts(pred, state, sites, in_support, constraint,
                                              phases, with_support=False)
    blocked = np.zeros(contact.shape, dtype=bool)
    phase = pred.cycle.phase
    root, root_rot = pred.root, pred.local[..., 0, :, :]
    lost = sup.late_unreachable(geo, root, root_rot, pred.heights, done.anchors, contact, phase)
    cut = sup._cut(depth, lost)
    if np.count_nonzero(cut) or np.count_nonzero(state.blocked):
        begins = in_support & ~np.concatenate([state.in_support[None], in_support[:-1]])
        last_cut = sup.last_index(cut, np.where(state.blocked, -1, -3)[None].astype(int)[0])
        blocked = last_cut > sup.last_index(begins, -2)
        depth, contact, start, done = sup._contacts(pred, state, sites, in_support, constraint,
                                                  phases, False, (blocked, cut))
        lost = sup.late_unreachable(geo, root, root_rot, pred.heights, done.anchors, contact,
                                  phase)
    support = sup._active_support(depth, contact, lost, phases)
    carried = evolve(state, contact=contact[-1], anchors=done.anchors[-1],
                     heading=done.headings[-1], blocked=blocked[-1], in_support=in_support[-1],
                     start_time=done.start_time)
    return Supports(contact=contact, anchors=done.anchors, headings=done.headings,
                    support=support, since=done.since, roll_from=done.roll_from,
                    carried=carried)


def assert_same(got: Supports, want: Supports) -> None:
    for name in ("contact", "anchors", "headings", "support", "since", "roll_from"):
        assert_same_bits(getattr(got, name), getattr(want, name))
    for name in ("contact", "anchors", "heading", "blocked", "in_support", "start_time"):
        assert_same_bits(getattr(got.carried, name), getattr(want.carried, name))


def _captured(run: Any) -> list[Call]:
    """The analyses ``run()`` makes (their arguments)."""
    calls: list[Call] = []
    analyse = getattr(correct_module, "analyse")  # noqa: B009 (imported, not exported)

    def spy(*args: Any) -> Supports:
        calls.append(args)
        done: Supports = analyse(*args)
        return done

    setattr(correct_module, "analyse", spy)  # noqa: B010
    try:
        run()
    finally:
        setattr(correct_module, "analyse", analyse)  # noqa: B010
    return calls


def _walker(constraint: int, **kw: Any) -> None:
    w = Walker(1.2, constraint=constraint, seed=5, **kw)
    for k in range(150):
        if k == 70:
            w.set_vr(2.2)
        w.step(1 / 60)


def _crowd() -> None:
    n = 20
    cr = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=3, seed=3)
    for _ in range(80):
        cr.step(1 / 60)


WALKS = {
    "walker3": lambda: _walker(3),
    "walker4": lambda: _walker(4),
    "walker5": lambda: _walker(5, floor=ramp_and_bumps()),
    "crowd3": _crowd,
    "clip3": lambda: walk_clip(2.0, 60.0, constraint=3),
    "clip5": lambda: walk_clip(2.0, 60.0, constraint=5, floor=ramp_and_bumps()),
}
_CALLS: dict[str, list[Call]] = {}


def calls_of(walk: str) -> list[Call]:
    if walk not in _CALLS:
        _CALLS[walk] = _captured(WALKS[walk])
    return _CALLS[walk]


@pytest.mark.parametrize("walk", sorted(WALKS))
def test_real_walks(walk: str) -> None:
    calls = calls_of(walk)
    assert calls
    for geo, pred, state, constraint, phases in calls:
        assert constraint >= 3 and not phases
        assert_same(sup.analyse(geo, pred, state, constraint, phases),
                    reference(geo, pred, state, constraint, phases))


def _perturbed(call: Call, rng: np.random.Generator) -> Iterator[Call]:
    """Variants of a captured call: sites moved up and down (NaN among them), the support
    state's contacts, blocked flags and in-support flags drawn at random, anchors far off
    (out of reach) or NaN, the legs' t% drawn (NaN sites on a level floor: a world floor
    refuses them)."""
    geo, pred, state, constraint, phases = call
    for _ in range(6):
        sites = pred.sites + rng.normal(0.0, 0.02, pred.sites.shape)
        if isinstance(pred.floor, LevelFloor):  # (a world floor refuses NaN points)
            sites[rng.random(sites.shape) < 0.05] = np.nan
        feet = state.contact.shape
        anchors = state.anchors + rng.normal(0.0, 0.3, state.anchors.shape) * (
            rng.random((*feet, 1, 1)) < 0.5)
        anchors[rng.random(anchors.shape) < 0.03] = np.nan
        cycle = pred.cycle
        phase = np.where(rng.random(cycle.phase.shape) < 0.5, rng.random(cycle.phase.shape),
                         cycle.phase)
        support = np.where(rng.random(cycle.support.shape) < 0.3, ~cycle.support,
                           cycle.support)
        new_pred = evolve(pred, sites=sites, cycle=type(cycle)(
            phase, support, cycle.double_support, cycle.single_support))
        new_state = evolve(state, contact=rng.random(feet) < 0.5,
                           blocked=rng.random(feet) < 0.2, in_support=rng.random(feet) < 0.5,
                           anchors=anchors)
        yield geo, new_pred, new_state, constraint, phases


@pytest.mark.parametrize("walk", sorted(WALKS))
def test_random_inputs(walk: str) -> None:
    rng = np.random.default_rng(12)
    calls = calls_of(walk)
    for call in calls[:: max(1, len(calls) // 12)]:
        for geo, pred, state, constraint, phases in _perturbed(call, rng):
            assert_same(sup.analyse(geo, pred, state, constraint, phases),
                        reference(geo, pred, state, constraint, phases))


def test_every_branch_of_the_call() -> None:
    """The real walks and their perturbed inputs reach each of the call's ends: a contact
    starting (the anchors laid in Python), a foot cut or blocked (the flags taken again),
    and done."""
    import freewalk.walking.analyse_kernel as analyse_kernel

    seen = set()
    reach_rows = analyse_kernel.reach_rows

    def spy(*args: Any) -> int:
        went: int = reach_rows(*args)
        seen.add(went)
        return went

    setattr(analyse_kernel, "reach_rows", spy)  # noqa: B010
    try:
        rng = np.random.default_rng(3)
        for walk in ("walker3", "clip3", "crowd3"):
            for call in calls_of(walk)[::10]:
                sup.analyse(*call)
                for perturbed in _perturbed(call, rng):
                    sup.analyse(*perturbed)
    finally:
        setattr(analyse_kernel, "reach_rows", reach_rows)  # noqa: B010
    assert seen == {analyse_kernel.FLAGGED, analyse_kernel.CUT, analyse_kernel.DONE}


def test_correction_built_with_every_field() -> None:
    """``correct`` builds its record without the dataclass's ``__init__``: every field."""
    from dataclasses import fields

    from freewalk.walking.correct import Correction

    got: list[Correction] = []
    correct = getattr(pipeline_module, "correct")  # noqa: B009 (imported, not exported)

    def spy(*args: Any) -> Correction:
        done: Correction = correct(*args)
        got.append(done)
        return done

    setattr(pipeline_module, "correct", spy)  # noqa: B010
    try:
        w = Walker(1.2, constraint=3)
        for _ in range(3):
            w.step(1 / 60)
    finally:
        setattr(pipeline_module, "correct", correct)  # noqa: B010
    assert got and all(set(c.__dict__) == {f.name for f in fields(Correction)} for c in got)


def test_prediction_built_with_every_field() -> None:
    """``predict`` builds its record (and the virtual floor) without the dataclasses'
    ``__init__``: every field, at each constraint and for a clip's chunk."""
    from dataclasses import fields

    from freewalk.walking.predict import predict

    got: list[Prediction] = []

    def spy(*args: Any, **kw: Any) -> Prediction:
        done = predict(*args, **kw)
        got.append(done)
        return done

    setattr(pipeline_module, "predict", spy)  # noqa: B010
    try:
        for c in (0, 3):
            w = Walker(1.2, constraint=c)
            for _ in range(3):
                w.step(1 / 60)
        walk_clip(0.2, 60.0, constraint=3)
        for public in (True, False):  # (a world floor: the ride kept, on either path)
            walk_clip(0.2, 60.0, constraint=5, floor=ramp_and_bumps(), public_path=public)
    finally:
        setattr(pipeline_module, "predict", predict)  # noqa: B010
    names = {f.name for f in fields(Prediction)}
    assert got and all(set(p.__dict__) == names for p in got)
    assert all(set(p.floor.__dict__) == {"z"} for p in got if isinstance(p.floor, LevelFloor))


def _coach_of(monkeypatch: pytest.MonkeyPatch, **settings: Any) -> Prediction:
    """The prediction of a 6 s clip at VR 1.0 (its one chunk, caught on its way to the
    correction)."""
    from freewalk.walking.predict import predict
    from freewalk.walking.schedule import parse_schedule

    got: list[Prediction] = []

    def spy(*args: Any, **kw: Any) -> Prediction:
        got.append(predict(*args, **kw))
        return got[-1]

    monkeypatch.setattr(pipeline_module, "predict", spy)
    walk_clip(6.0, 60.0, vr=parse_schedule(1.0), **settings)
    monkeypatch.undo()
    assert len(got) == 1
    return got[0]


@pytest.mark.parametrize("public", [True, False])
def test_the_ride_is_the_ground_the_coach_walks_on(public: bool,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """With a world floor the prediction keeps the height of the ground its coach walks on
    under the body (session 25; read by the plan's swing on a height field instead of
    averaging the floor again): on a public path the floor's mean the body rides on, on a
    private path, whose body does not ride the floor (4.3), the level TcP below the path. The
    same walk on the virtual floor (no world floor: 3.6, 4.3) is the second reading: its
    coach's feet stand on that floor as the field's coach's stand on the ride."""
    field = ramp_and_bumps()
    on_field = _coach_of(monkeypatch, constraint=5, floor=field, public_path=public)
    virtual = _coach_of(monkeypatch, constraint=3, public_path=public)
    assert isinstance(virtual.floor, LevelFloor) and virtual.ride is None
    assert on_field.ride is not None and on_field.floor is field
    ride = np.broadcast_to(on_field.ride, on_field.arc.shape)
    level = np.broadcast_to(virtual.floor.z, virtual.arc.shape)
    # (the clip walks to x = 5.6 m: 3.6 m up the ramp from x = 2 m, and over its bumps)
    assert on_field.frame.position[-1, 0] > 5.0
    if public:
        # the body rides up the ramp (over 0.3 m by the end), the coach's feet with it
        assert ride[-1] - ride[0] > 0.3
    else:
        # the body keeps to the path: its ground is the virtual floor's, TcP below it
        np.testing.assert_allclose(ride, level, rtol=0.0, atol=1e-12)
        assert float(np.max(level)) < -0.8
    # the coach's support sites above the ride are the virtual floor's coach's above its
    # floor, to the micrometre, frame by frame
    sole = on_field.sites[..., 2] - ride[:, None]
    np.testing.assert_allclose(sole, virtual.sites[..., 2] - level[:, None], rtol=0.0,
                               atol=1e-6)
    # ... and the coach stands on it: its lowest site 4-16 mm into it (its feet sink)
    lowest = np.min(sole, axis=-1)
    assert float(np.percentile(lowest, 5)) > -0.025 and float(np.percentile(lowest, 95)) < 0.0
