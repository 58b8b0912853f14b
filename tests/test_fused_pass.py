"""The prediction's fused compiled pass (5.1 A-D, issue 12) against its stages called one after
the other.

The stages (the trajectories' evaluation, personification with its noise, the coach legs,
the local rotations, forward kinematics and the support sites) are each checked against the
paper and measured data elsewhere; the fused pass composes their compiled row functions in
one loop over the walkers, so it must give what calling the stages in turn gives: here on
random walkers (heights, speeds, places in the cycle), every shipped style with its noise,
personification values changed per walker, and straight, circular and spline paths, on one
thread and split between two.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator

import numpy as np
import pytest

from freewalk import threads
from freewalk.checks import FloatArray
from freewalk.model.motor import LEG_FRACTION
from freewalk.model.personify import BUILTIN_STYLES, personify
from freewalk.model.pose import coach_legs, local_rotations
from freewalk.model.skeleton import forward_kinematics, site_positions
from freewalk.model.trajectories import evaluate
from freewalk.paths import Path
from freewalk.walking.crowd import Crowd
from freewalk.walking.options import WalkOptions
from freewalk.walking.predict import UNIT_SKELETON, Prediction, _ride, _turn, predict
from freewalk.walking.records import Moment, Personification, WalkerModel

TOL = 1e-12
THRESHOLDS = (("freewalk.model.fused_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.personify_kernel", "PARALLEL_ROWS"))
PATHS = {"line": Path.line(), "circle": Path.circle(3.0),
         "spline": Path.from_points([(0.0, 0.0), (4.0, 2.0), (8.0, -1.0), (12.0, 3.0)])}


@pytest.fixture(autouse=True)
def _restore() -> Iterator[None]:
    before = threads.get_threads()
    yield
    threads.set_threads(before)


def _stages(model: WalkerModel, options: WalkOptions, moment: Moment) -> dict[str, FloatArray]:
    """The prediction by its stages one after the other (the pipeline before the pass)."""
    h = model.heights
    gait, values, adapt = moment.gait, moment.person.values, moment.adapt
    reference = evaluate(model.table, moment.t_pct, gait.vr_shape, gait.stance_fraction)
    traj = personify(reference, values["alpha"], values["beta"], values["noise_amplitude"],
                     moment.noise_clock, model.seeds)
    from freewalk.walking.clock import cycle_state

    cycle = cycle_state(moment.t_pct, gait.stance_fraction)
    arc = options.start + moment.d_pers * LEG_FRACTION * h
    turn = _turn(options, moment, arc, cycle, h)
    q = coach_legs(UNIT_SKELETON, traj, gait.lcr_width, gait.foot_angle, adapt.sway, turn)
    local = local_rotations(UNIT_SKELETON, traj, gait.lcr_width, gait.foot_angle, reference,
                            legs=q)
    tj = UNIT_SKELETON.leg_length
    offset = h[..., None] * np.stack(
        [tj * traj["forward"], tj * traj["lateral"], adapt.tcp + tj * traj["vertical"]], axis=-1)
    if not options.public_path:
        offset[..., 2] -= adapt.tcp * h
    offset[..., 1] += options.lane
    frame = options.path.frame(arc)
    heading = np.stack([frame.forward, frame.left, frame.up], axis=-1)
    root = frame.position + np.einsum("...ij,...j->...i", heading, offset)
    if options.floor is not None and options.public_path:
        root = root + _ride(options.floor, frame)[..., None] * frame.up
    local[..., 0, :, :] = heading @ local[..., 0, :, :]
    rel, world = forward_kinematics(UNIT_SKELETON, local, np.zeros(3))
    sites = root[..., None, :] + h[..., None, None] * site_positions(UNIT_SKELETON, rel, world)
    positions = root[..., None, :] + h[..., None, None] * rel
    return {"q_coach": q, "local": local, "root": root, "rel": rel, "world": world,
            "sites": sites, "positions": positions}


def _crowd(style: str, path: str, seed: int) -> Crowd:
    rng = np.random.default_rng(seed)
    n = 40
    crowd = Crowd(n, vr=rng.uniform(0.0, 3.0, n), height=rng.uniform(0.6, 2.4, n),
                  lane=rng.uniform(-2.0, 2.0, n), start=rng.uniform(0.0, 5.0, n), style=style,
                  seed=seed, path=PATHS[path], public_path=bool(seed % 2))
    # personification values that differ per walker (4.2), and noise on a few trajectories
    crowd.set_personification("knee_flexion", alpha=[1.2, 0.8],
                              noise_amplitude=3.0, noise_smoothing=0.4)
    crowd.set_personification("pelvis_list", beta=2.5, noise_amplitude=1.5)
    target = crowd.state.person_target
    tables = dict(target.tables)
    tables["alpha"] = tables["alpha"] * rng.uniform(0.8, 1.2, tables["alpha"].shape)
    crowd.state.person_target = Personification(tables)
    crowd.response = 0.3
    crowd.set_vr(rng.uniform(0.0, 3.0, n))
    for dt in rng.uniform(0.005, 0.05, 12):
        crowd.step(float(dt))
    return crowd


@pytest.mark.parametrize("path", sorted(PATHS))
@pytest.mark.parametrize("style", BUILTIN_STYLES)
def test_the_fused_pass_is_its_stages_composed(style: str, path: str) -> None:
    crowd = _crowd(style, path, seed=len(style) + len(path))
    moment = crowd.moment()
    want = _stages(crowd.model, crowd.options, moment)
    for count in (1, 2) if threads.max_threads() >= 2 else (1,):
        threads.set_threads(count)
        got: Prediction = predict(crowd.model, crowd.options, moment)
        for name, value in want.items():
            assert np.abs(getattr(got, name) - value).max() <= TOL, (name, count)


def test_the_fused_pass_splits_between_threads_to_the_bit(monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    if threads.max_threads() < 2:
        pytest.skip("numba allows one thread on this machine")
    for module, name in THRESHOLDS:
        monkeypatch.setattr(importlib.import_module(module), name, 1)
    crowd = _crowd("tired", "spline", seed=3)
    moment = crowd.moment()
    threads.set_threads(1)
    one = predict(crowd.model, crowd.options, moment)
    threads.set_threads(2)
    two = predict(crowd.model, crowd.options, moment)
    for name in ("q_coach", "local", "root", "rel", "positions", "world", "sites"):
        assert np.array_equal(getattr(one, name), getattr(two, name))


def test_placing_a_unit_body_is_root_plus_height_times_its_points() -> None:
    from freewalk.model.skeleton import placed

    rng = np.random.default_rng(5)
    rel, root, h = rng.normal(size=(6, 5, 21, 3)), rng.normal(size=(6, 5, 3)), rng.uniform(
        0.5, 2.5, (6, 5))
    assert np.array_equal(placed(rel, root, h), root[..., None, :] + h[..., None, None] * rel)
    assert np.array_equal(placed(rel[0, 0], root[0, 0], 1.7), root[0, 0] + 1.7 * rel[0, 0])


OUTPUTS = ("q_coach", "local", "root", "positions", "world", "sites")
"""The prediction's arrays a pose is built of (all but the relative positions)."""


@pytest.mark.parametrize("count", [1, 2])
def test_without_correction_the_pass_keeps_no_relative_positions(
        count: int, monkeypatch: pytest.MonkeyPatch) -> None:
    if count > threads.max_threads():
        pytest.skip("numba allows one thread on this machine")
    for module, name in THRESHOLDS:  # (split between threads at any batch)
        monkeypatch.setattr(importlib.import_module(module), name, 1)
    from dataclasses import replace

    crowd = _crowd("tired", "spline", seed=11)
    moment = crowd.moment()
    want = _stages(crowd.model, crowd.options, moment)
    threads.set_threads(count)
    kept = predict(crowd.model, crowd.options, moment)
    bare = predict(crowd.model, replace(crowd.options, constraint=0), moment)
    assert kept.rel is not None and bare.rel is None
    for name in OUTPUTS:
        assert np.array_equal(getattr(bare, name), getattr(kept, name)), name
    # the joints placed from the relative positions the stages give: root + H rel
    h = crowd.model.heights[:, None, None]
    assert np.abs(bare.positions - (want["root"][:, None, :] + h * want["rel"])).max() <= TOL


def test_a_clips_pass_writes_one_allocation_from_a_huge_page(
        monkeypatch: pytest.MonkeyPatch) -> None:
    from freewalk.model import pose as pose_module
    from freewalk.model.pose import HUGE_PAGE
    from freewalk.walking.clip import _stream

    frames = 3000

    def clip() -> list[FloatArray]:
        stream = _stream(frames / 1000.0, 1000.0, None, None, None, {"constraint": 0}, frames)
        pose = next(iter(stream)).pose
        return [pose.coach, pose.local, pose.rotations, pose.sites, pose.positions]

    arrays = clip()
    base = arrays[0].base
    assert base is not None and all(a.base is base for a in arrays)
    spans = sorted((a.ctypes.data, a.ctypes.data + a.nbytes) for a in arrays)
    assert spans[0][0] % HUGE_PAGE == 0
    assert all(end <= start for (_, end), (start, _) in zip(spans, spans[1:], strict=False))
    assert all(a.flags.c_contiguous and a.flags.writeable for a in arrays)
    # the same bits as in separate arrays (a crowd's step)
    monkeypatch.setattr(pose_module, "outputs",
                        lambda shape, tails, blocks=None: tuple(np.empty((*shape, *t))
                                                                     for t in tails))
    apart = clip()
    assert all(a.base is None for a in apart)
    for got, want in zip(arrays, apart, strict=True):
        assert np.array_equal(got, want)


def test_a_clips_block_is_kept_for_the_next_clip_only_once_none_of_its_arrays_is_left(
        ) -> None:
    from freewalk.walking.clip import walk_clip

    def clip(seconds: float) -> FloatArray:
        return walk_clip(seconds, 500.0, constraint=0).pose.local

    def span(a: FloatArray) -> tuple[int, int]:
        block = np.asarray(a.base)  # (the whole block: one flat array)
        assert block.ndim == 1 and np.shares_memory(block, a)
        return block.ctypes.data, block.ctypes.data + block.nbytes

    first = clip(2.0)
    lo, hi = span(first)
    held = first[:10].copy()
    view = first[3:7]  # (a view of one field keeps the block)
    del first
    other = clip(2.0)
    assert not lo <= other.ctypes.data < hi
    assert np.array_equal(view, held[3:7])  # (untouched by the clip computed since)
    del view
    again = clip(1.0)  # a shorter clip: the block freed is large enough
    assert lo <= again.ctypes.data < hi
    assert np.array_equal(again[:10], held)  # the same frames, the same bits
    del other, again


UPLEGS = (13, 17)
"""The UpLeg joints (:data:`freewalk.model.skeleton.JOINTS`): the pass keeps the coach's
thighs relative to the pelvis there, the stages build them again from the angles."""


def _plain_crowd() -> Crowd:
    """A crowd of 41 (ten blocks of four rows and one row alone) of the neutral style,
    personification untouched: the pelvis angles are the reference's, so a row alone takes
    the Spine as the pelvis transposed."""
    rng = np.random.default_rng(2)
    crowd = Crowd(41, vr=rng.uniform(0.0, 3.0, 41), height=rng.uniform(0.6, 2.4, 41),
                  start=rng.uniform(0.0, 5.0, 41), path=PATHS["spline"], seed=2)
    for dt in rng.uniform(0.005, 0.05, 6):
        crowd.step(float(dt))
    return crowd


@pytest.mark.parametrize("which", ["personified", "plain"])
def test_the_pass_of_four_walkers_a_vector_changes_no_bit(which: str) -> None:
    # the pass computes the coach legs and local rotations of four rows at once, each
    # number a vector of the four walkers (pose_kernel.pose_quad, session 24); the stages
    # (coach_row, local_row) compute each row alone, their sines and cosines in four-lane
    # calls of their own: each lane is its own walker's operations, so the same bits
    crowd = _crowd("tired", "circle", seed=7) if which == "personified" else _plain_crowd()
    moment = crowd.moment()
    want = _stages(crowd.model, crowd.options, moment)
    threads.set_threads(1)
    got = predict(crowd.model, crowd.options, moment)
    assert np.array_equal(got.q_coach, want["q_coach"])
    others = [j for j in range(1, got.local.shape[-3]) if j not in UPLEGS]
    assert np.array_equal(got.local[..., others, :, :], want["local"][..., others, :, :])
    # the kept thighs: the same rotation to rounding; the pelvis turned to the heading
    for j in (0, *UPLEGS):
        assert np.abs(got.local[..., j, :, :] - want["local"][..., j, :, :]).max() <= 1e-15
