"""The frames solve of four walkers a register (``ik_kernel._frames_lanes``) against the
same solve one walker at a time (``ik_kernel._frames_block``, the row kernel): the legs, the
pelvis offsets, the misses and the angles' cosines and sines to the bit, on a crowd's own
solve calls (captured as the crowd walks) and on those calls made harder: a cold walker in a
block, every frame retried, the knees' range narrowed so that the held knees' solve runs."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk import threads
from freewalk.model.vectors import LANES
from freewalk.walking import ik_kernel
from freewalk.walking.crowd import Crowd

Call = tuple[int, list[Any]]
OUT = slice(16, 20)
"""The outputs among ``solve_frames_rows``' arguments after ``frames``: q, dz, miss, trig."""


@pytest.fixture(scope="module")
def calls() -> list[Call]:
    """Copies of the arguments of a crowd of 240's solve calls (C3, VR 0.3-2.5, some steps of
    1/24 s; from SOLVE_PARALLEL_ROWS walkers the crowd calls ``solve_frames_rows``, below it
    ``planned_solve_kernel.planned_solve``, the same ``_frames_block``), steps 3 to 40 (one
    frame each), and chunks of two and three frames made of consecutive calls' rows (frames
    first, the first call's start legs)."""
    saved: list[Call] = []
    original: Callable[..., None] = ik_kernel.solve_frames_rows
    kernel: Any = ik_kernel

    def grab(frames: int, *args: Any) -> None:
        saved.append((frames, [a.copy() if isinstance(a, np.ndarray) else a for a in args]))
        original(frames, *args)

    threads.set_threads(1)
    crowd = Crowd(240, vr=np.linspace(0.3, 2.5, 240), lane=np.arange(240) * 0.8, constraint=3,
                  seed=5)
    for k in range(40):
        if k == 3:
            kernel.solve_frames_rows = grab
        crowd.step(1 / 24 if k % 6 == 5 else 1 / 60)
    kernel.solve_frames_rows = original
    assert all(frames == 1 for frames, _ in saved)
    return saved + [_chunk(saved[10:12]), _chunk(saved[20:23])]


ROWS = (1, 2, 3, 4, 6, 7, 8, 9, 10, 11, 12, 16, 17, 18, 19)
"""The per-row arrays among ``solve_frames_rows``' arguments after ``frames``."""


def _chunk(calls: list[Call]) -> Call:
    """One call of ``calls``' frames in order."""
    args = [a.copy() if isinstance(a, np.ndarray) else a for a in calls[0][1]]
    for i in ROWS:
        args[i] = np.concatenate([c[1][i] for c in calls])
    return len(calls), args


def _fresh(args: list[Any]) -> list[Any]:
    return [a.copy() if isinstance(a, np.ndarray) else a for a in args]


def _by_walkers(frames: int, args: list[Any]) -> list[Any]:
    """The solve's outputs, each walker solved alone (the row kernel, ``_frames_block``)."""
    out = _fresh(args)
    rows: Any = ik_kernel._frames_block
    rows(0, out[5].shape[0], frames, *out, ik_kernel._scratch())
    return out[OUT]


def _in_lanes(frames: int, args: list[Any]) -> list[Any]:
    """The solve's outputs as the crowd's call makes them (four walkers a register)."""
    out = _fresh(args)
    ik_kernel.solve_frames_rows(frames, *out)
    return out[OUT]


def _same(frames: int, args: list[Any]) -> None:
    for got, want in zip(_in_lanes(frames, args), _by_walkers(frames, args), strict=True):
        assert_same_bits(got, want)


def _lane_walkers(args: list[Any]) -> int:
    """How many walkers the call solves in lanes (blocks of four with finite start legs)."""
    prev = args[5]
    b, count = 0, 0
    while b + LANES <= prev.shape[0]:
        if np.isfinite(prev[b:b + LANES]).all():
            count += LANES
            b += LANES
        else:
            b += 1
    return count


def test_crowd_calls_same_bits(calls: list[Call]) -> None:
    threads.set_threads(1)
    assert sum(_lane_walkers(args) for _, args in calls) > 200 * len(calls)
    for frames, args in calls:
        _same(frames, args)


def test_cold_walker_and_retries_same_bits(calls: list[Call]) -> None:
    threads.set_threads(1)
    frames, args = calls[-1]
    args = _fresh(args)
    args[5][5] = np.nan  # walker 5 starts from the coach: walkers 4 to 7 go one by one
    params = args[15].copy()
    params[10] = 0.0  # every frame with a foot in contact is retried
    args[15] = params
    # walkers 4 and 5 alone (their blocks hold walker 5), 6 to 237 in lanes, 238 and 239 alone
    assert _lane_walkers(args) == args[5].shape[0] - 4
    _same(frames, args)
    contact = args[12] > 0
    assert contact.any()


def test_held_knees_same_bits(calls: list[Call]) -> None:
    threads.set_threads(1)
    frames, args = calls[-1]
    args = _fresh(args)
    limits = args[13].copy()
    knee = np.median(args[5][:, :, ik_kernel.KNEE])
    limits[ik_kernel.KNEE] = (knee - 0.02, knee + 0.02)  # most knees' steps leave the range
    args[13] = limits
    swing = (args[12] == 0).sum()
    assert swing > 0 and args[15][12] != 0.0  # knees of swinging legs are held
    _same(frames, args)
    # the held knees' solve did run: without the hold the same call ends elsewhere
    free = _fresh(args)
    free[15] = args[15].copy()
    free[15][12] = 0.0
    assert not np.array_equal(_in_lanes(frames, args)[0], _in_lanes(frames, free)[0])


WALKER_AXIS0 = 12
"""``planned_solve``'s one argument whose walkers are its first axis (``q_prev`` (B, 2, 7));
the others' are their second (F, B, ...), but for the shared settings below."""
SETTINGS = (6, 7, 15, 16, 17)
"""``planned_solve``'s arguments shared by every walker: the pivot's weight, the legs'
geometry, the limits, the stiffness and the solve's parameters."""
PLANNED_OUT = slice(18, 21)
"""``planned_solve``'s outputs: q, miss, trig."""


@pytest.fixture(scope="module")
def small_calls() -> list[list[Any]]:
    """Copies of the arguments of a crowd of 13's ``planned_solve`` calls (C3, VR 0.3-2.5,
    below SOLVE_PARALLEL_ROWS walkers: the tasks and the solve in one call), steps 3 to 30."""
    from freewalk.walking import planned_solve_kernel

    saved: list[list[Any]] = []
    module: Any = planned_solve_kernel
    original: Callable[..., None] = module.planned_solve

    def grab(*args: Any) -> None:
        saved.append([a.copy() if isinstance(a, np.ndarray) else a for a in args])
        original(*args)

    threads.set_threads(1)
    crowd = Crowd(13, vr=np.linspace(0.3, 2.5, 13), lane=np.arange(13) * 0.8, constraint=3,
                  seed=7)
    for k in range(30):
        if k == 3:
            module.planned_solve = grab
        crowd.step(1 / 60)
    module.planned_solve = original
    return saved


def _walker_of(args: list[Any], b: int) -> list[Any]:
    """``planned_solve``'s arguments of walker ``b`` alone (a crowd of one, C-contiguous)."""
    out = []
    for i, a in enumerate(args):
        if i in SETTINGS or not isinstance(a, np.ndarray):
            out.append(a)
        elif i == WALKER_AXIS0:
            out.append(np.ascontiguousarray(a[b:b + 1]))
        else:
            out.append(np.ascontiguousarray(a[:, b:b + 1]))
    return out


def test_small_crowd_solve_in_lanes_same_bits(small_calls: list[list[Any]]) -> None:
    """A crowd below SOLVE_PARALLEL_ROWS solves its walkers four a register (session 25:
    13 walkers, three blocks of four in lanes and one alone) with the bits of each walker
    solved alone, as a Walker is (one walker: the row block)."""
    from freewalk.walking import planned_solve_kernel

    threads.set_threads(1)
    assert len(small_calls) == 27
    walkers = small_calls[0][1].shape[1]
    assert walkers == 13 and walkers < ik_kernel.SOLVE_PARALLEL_ROWS
    for args in small_calls:
        crowd = _fresh(args)
        planned_solve_kernel.planned_solve(*crowd)
        for b in range(walkers):
            alone = _walker_of(args, b)
            planned_solve_kernel.planned_solve(*alone)
            for got, want in zip(crowd[PLANNED_OUT], alone[PLANNED_OUT], strict=True):
                assert_same_bits(got[:, b:b + 1], want)
