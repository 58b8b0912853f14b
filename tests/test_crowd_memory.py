"""A crowd's step takes its large arrays from memory the crowd keeps (issue 12: throughput
linear to 100,000 walkers), and a pose a caller keeps is never overwritten by a later step.

The expectations are independent of the pool: a pose held is compared with a copy taken when
it was returned; the motion with the crowd's memory is compared with the same crowd stepped
with separate fresh arrays (``_blocks = None``: main's path); the reuse is observed as the
process's minor page faults per step and the address of the step's memory.
"""

from __future__ import annotations

import dataclasses
import gc
from typing import Any

import numpy as np
import pytest

from freewalk.model.pose import Blocks
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.records import Pose

DT = 1.0 / 60.0


def _arrays(pose: Pose) -> dict[str, np.ndarray[Any, Any]]:
    values = {f.name: getattr(pose, f.name) for f in dataclasses.fields(pose)}
    return {k: v for k, v in values.items() if isinstance(v, np.ndarray)}


def _copy(pose: Pose) -> dict[str, np.ndarray[Any, Any]]:
    return {k: v.copy() for k, v in _arrays(pose).items()}


def _same(pose: Pose, held: dict[str, np.ndarray[Any, Any]]) -> bool:
    now = _arrays(pose)
    return now.keys() == held.keys() and all(np.array_equal(now[k], held[k]) for k in held)


MOTION_TOL = 1e-9
"""The largest difference, in any array of a pose (metres, radians), allowed between the
same motion computed in the crowd's blocks and in fresh arrays.

On this machine the two are the same bits, also with every allocation poisoned (glibc's
``perturb`` without its tcache, NaN or 1e30 in NumPy's empty arrays and in each block taken),
with the fresh arrays at each of the eight 8-byte offsets modulo 64, on 1, 4 or 8 threads, and
after the suite's first 13 files. CI's machine (stop 23, same code) found them different at
the first step after a gait change: vectorised library loops on another CPU can round in the
last bit by the memory's alignment, which a pool changes. A pool's own defects (a stale or an
overwritten array) move a joint by millimetres, a million times this bound."""


def _largest_difference(pose: Pose, held: dict[str, np.ndarray[Any, Any]]
                        ) -> tuple[str, float]:
    """The array of ``pose`` farthest from its ``held`` copy, and how far (inf where the
    shapes or the set of arrays differ, where one is NaN and the other not, or where an
    array of integers or flags differs at all)."""
    now = _arrays(pose)
    if now.keys() != held.keys():
        return "fields", np.inf
    worst = ("", 0.0)
    for k, want in held.items():
        got = now[k]
        if got.dtype.kind != "f":
            if not np.array_equal(got, want):
                return k, np.inf
            continue
        if got.shape != want.shape or not np.array_equal(np.isnan(got), np.isnan(want)):
            return k, np.inf
        d = float(np.nanmax(np.abs(got - want), initial=0.0))
        if d > worst[1]:
            worst = (k, d)
    return worst


def _crowd(n: int, constraint: int) -> Crowd:
    """A crowd taking its steps' arrays from its blocks at any size (from 4,000 walkers on
    by default: CROWD_BLOCK_MIN)."""
    crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8,
                  constraint=constraint, seed=3)
    assert crowd._blocks is not None
    crowd._blocks.least = 0
    return crowd


@pytest.mark.parametrize("constraint", [0, 3])
def test_a_pose_kept_across_later_steps_is_unchanged(constraint: int) -> None:
    crowd = _crowd(50, constraint)
    kept = [crowd.step(DT) for _ in range(3)]
    held = [_copy(p) for p in kept]
    view = kept[1].positions[10:20]  # (a view alone keeps its step's memory)
    view_held = view.copy()
    del kept[1]
    for _ in range(30):
        crowd.step(DT)  # (dropped: their memory is taken again)
    assert _same(kept[0], held[0]) and _same(kept[1], held[2])
    assert np.array_equal(view, view_held)


@pytest.mark.parametrize("constraint", [0, 3])
def test_the_motion_is_the_same_as_with_fresh_arrays(constraint: int) -> None:
    pooled, fresh = _crowd(50, constraint), _crowd(50, constraint)
    fresh._blocks = None  # (separate arrays every step)
    for k in range(120):
        if k == 60:
            pooled.set_vr(1.1)  # (a gait change on the way)
            fresh.set_vr(1.1)
        got, want = pooled.step(DT), fresh.step(DT)
        name, diff = _largest_difference(got, _copy(want))
        assert diff <= MOTION_TOL, (k, name, diff)
        assert np.abs(pooled.state.t_pct - fresh.state.t_pct).max() <= MOTION_TOL, k


def test_every_pose_kept_takes_fresh_memory() -> None:
    crowd = _crowd(50, 3)
    poses = [crowd.step(DT) for _ in range(12)]
    starts = {p.local.ctypes.data for p in poses}
    assert len(starts) == len(poses)  # no two steps share memory while both are held
    assert crowd._blocks is not None and crowd._blocks.kept() == 0


@pytest.mark.parametrize("constraint", [0, 3])
def test_a_crowd_whose_poses_are_dropped_writes_the_same_memory(constraint: int) -> None:
    # 20,000 walkers: the pass's arrays are 30 MB each, as large as glibc's largest mmap
    # threshold (main: fresh ones mapped, faulted in and zeroed at most steps)
    crowd = _crowd(20_000, constraint)
    pool = crowd._blocks
    assert pool is not None
    for _ in range(3):
        crowd.step(DT)
    starts = set()
    for _ in range(6):
        # the blocks kept before the step (allocated all along: fresh memory cannot be there)
        kept = [(b.ctypes.data, b.ctypes.data + b.nbytes) for b in pool._free]
        pose = crowd.step(DT)
        for a in (pose.local, pose.rotations, pose.positions, pose.sites):
            assert any(lo <= a.ctypes.data and a.ctypes.data + a.nbytes <= hi
                       for lo, hi in kept)
        starts.add(pose.local.ctypes.data)
        del pose
    assert len(starts) <= 2  # two blocks taking turns (the last pose is held by the crowd)


def test_a_crowds_memory_goes_with_the_crowd() -> None:
    crowd = _crowd(50, 0)
    crowd.step(DT)
    pose = crowd.step(DT)
    pool = crowd._blocks
    assert pool is not None and pool.kept() > 0  # (the first step's pose, dropped)
    held = _copy(pose)
    ref = __import__("weakref").ref(pool)
    del crowd, pool
    gc.collect()
    assert ref() is None  # released with the crowd, though one of its poses is alive
    assert _same(pose, held)
    del pose  # (its block has no pool to go back to: simply freed)
    gc.collect()


@pytest.mark.parametrize("largest", [False, True])
def test_blocks_give_a_block_again_only_once_no_view_of_it_is_left(largest: bool) -> None:
    pool = Blocks(keep=2, largest=largest)
    first = pool.take(1000)
    view = first[100:200]
    del first
    assert pool.kept() == 0  # (a view keeps it)
    second = pool.take(1000)
    assert not np.shares_memory(second, view)
    del view
    assert pool.kept() >= 1000 * 8
    third = pool.take(500)  # the smallest kept block large enough
    assert pool.kept() == 0 and third.size >= 1000
    del second, third
    assert pool.kept() == 2 * 1000 * 8
    big = pool.take(5000)  # none large enough: a new one
    assert pool.kept() == 2 * 1000 * 8 and big.size == 5000
    del big


@pytest.mark.parametrize(("largest", "left"), [(False, 1000 + 2000), (True, 5000 + 2000)])
def test_blocks_beyond_keep_let_the_smallest_or_the_first_freed_go(largest: bool,
                                                                   left: int) -> None:
    pool = Blocks(keep=2, largest=largest)
    a, b, c = pool.take(5000), pool.take(1000), pool.take(2000)
    del a, b
    assert pool.kept() == 6000 * 8
    del c  # three freed, two kept: the two largest, or the two last freed
    assert pool.kept() == left * 8


def test_a_crowds_blocks_have_no_cap_but_the_clips_keeps_its_own() -> None:
    from freewalk.model.pose import CLIP_BLOCKS, KEEP_MAX

    assert CLIP_BLOCKS.limit == KEEP_MAX
    pool = Blocks(keep=1)
    block = pool.take(KEEP_MAX // 8 + 1)  # (never written: no page of it is backed)
    del block
    assert pool.kept() > KEEP_MAX
    capped = Blocks(keep=1, limit=KEEP_MAX)
    block = capped.take(KEEP_MAX // 8 + 1)
    del block
    assert capped.kept() == 0


@pytest.mark.parametrize("constraint", [0, 3])
def test_a_walker_and_a_small_crowd_take_separate_arrays(constraint: int) -> None:
    # (a block costs a Walker's step 15 us: taken only from CROWD_BLOCK_MIN bytes on)
    for crowd in (Walker(1.2, constraint=constraint), Crowd(500, constraint=constraint)):
        poses = [crowd.step(DT) for _ in range(4)]
        del poses
        assert crowd._blocks is not None and crowd._blocks.kept() == 0  # none given back


def test_a_walker_steps_and_poses_as_with_fresh_arrays() -> None:
    pooled, fresh = Walker(1.2, constraint=3, seed=5), Walker(1.2, constraint=3, seed=5)
    assert pooled._blocks is not None
    pooled._blocks.least = 0
    fresh._blocks = None
    for _ in range(40):
        got = pooled.step(DT)
        assert _largest_difference(got, _copy(fresh.step(DT)))[1] <= MOTION_TOL
        assert _same(pooled.pose(), _copy(got))  # (the designer's read after a step)
    pooled.set_constraint(0)
    fresh.set_constraint(0)
    # (computed again at the new setting)
    assert _largest_difference(pooled.pose(), _copy(fresh.pose()))[1] <= MOTION_TOL


def test_a_walker_carries_less_than_4_kb_between_steps() -> None:
    # issue 12's bound on the state: the arrays a crowd carries from step to step (its model
    # and its state, counted as bench/bench_crowd.py counts them) stay under 4 KB a walker at
    # the default constraint. Session 12's swing table at the pelvis table's 100 bins a cycle
    # made them 4,803 bytes; at supports.LIFT_BINS (40), 3,843
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "bench_crowd", Path(__file__).parent.parent / "bench" / "bench_crowd.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    crowd = Crowd(1_000, constraint=3)
    crowd.step(1 / 60)
    assert (bench.nbytes(crowd.model) + bench.nbytes(crowd.state)) / crowd.n < 4096
