"""The planned correction's solve (walking/correct._solve) in one compiled call
(walking/planned_solve_kernel: a step's tasks and serial solve, ``planned_solve``; a chunk's
tasks, ``planned_tasks``) against what ``_solve`` did before: the roll, sine and cosine of the
heading in NumPy, ``ik_kernel.planned_tasks_rows`` and ``ik.solve_packed_frames``, to the bit
(NaN at the same places, the other values' int64 views equal): the solves captured from real
walks (a Walker at C3 and at C5 on the bumpy ramp, a crowd of 4 at C3, a clip's chunk at C3:
frames and no batch axis) and those inputs perturbed (NaN and random headings and rolls,
random contacts), by both of ``_solve``'s paths."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

import freewalk.walking.correct as correct_module
import freewalk.walking.ik_kernel as ik_kernel
from freewalk.frozen import evolve
from freewalk.model.floor import ramp_and_bumps
from freewalk.model.rows import contiguous, contiguous_rows
from freewalk.walking.clip import walk_clip
from freewalk.walking.correct import (
    COLD_ITERATIONS,
    HOLD_SWING_KNEE,
    RETRY_ITERATIONS,
    RETRY_RESIDUAL,
)
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.ik import LegState, solve_packed_frames
from freewalk.walking.plan import PIVOT_WEIGHT
from freewalk.walking.schedule import Schedule

Args = tuple[Any, ...]


def reference(geo: Any, pred: Any, planned: Any, contact: Any, coach: LegState, last_q: Any,
              iterations: int, warm: int) -> tuple[Any, Any, Any]:
    """``_solve`` as it was (session 18's start): NumPy's roll, ``np.sin`` and ``np.cos`` of
    the headings, the tasks' pass, then the frames' solve."""
    tg, dz = planned.targets, planned.dz
    feet = contact.shape
    n = math.prod(feet[:-1])
    site_w, foot, lat, in_contact = (np.empty((*feet, 4, 3)), np.empty((*feet, 6)),
                                     np.empty((*feet, 3)), np.empty(feet))
    roll, sin_h, cos_h = contiguous_rows(feet, (n, 2), coach.foot_y[..., 2] + tg.offset[..., 6],
                                         np.sin(tg.heading), np.cos(tg.heading))
    ik_kernel.planned_tasks_rows(
        contiguous(planned.weights[..., 0], (*feet, 3)).reshape(n, 2, 3),
        contiguous(contact, feet, np.bool_).reshape(n, 2),
        contiguous(tg.ground, (*feet, 4)).reshape(n, 2, 4), roll, sin_h, cos_h, PIVOT_WEIGHT,
        site_w.reshape(n, 2, 4, 3), foot.reshape(n, 2, 6), lat.reshape(n, 2, 3),
        in_contact.reshape(n, 2))
    trig = np.empty((*feet, 7, 2))
    q, miss = solve_packed_frames(
        geo, pred.root, pred.local[..., 0, :, :], pred.heights, pred.q_coach, dz,
        contiguous(tg.points, (*feet, 4, 3)), site_w, lat, foot, in_contact, last_q,
        iterations=min(warm, iterations),
        cold_iterations=max(COLD_ITERATIONS, iterations), retry_miss=RETRY_RESIDUAL,
        retry_iterations=RETRY_ITERATIONS, trig=trig, hold_swing_knee=HOLD_SWING_KNEE)
    return q, miss, trig


@pytest.fixture(scope="module")
def calls() -> dict[str, list[Args]]:
    """``_solve``'s arguments in real walks (every few steps of each)."""
    seen: dict[str, list[Args]] = {}
    real = correct_module._solve
    name, count = [""], [0]

    def spy(*args: Any) -> Any:
        count[0] += 1
        if count[0] % 7 == 1:
            seen.setdefault(name[0], []).append(args)
        return real(*args)

    makers: tuple[tuple[str, Callable[[], Crowd]], ...] = (
        ("walker C3", lambda: Walker(vr=1.4, constraint=3)),
        ("walker C5", lambda: Walker(vr=1.2, constraint=5, floor=ramp_and_bumps())),
        ("crowd C3", lambda: Crowd(4, vr=np.linspace(0.6, 2.2, 4), constraint=3)))
    correct_module._solve = spy  # type: ignore[assignment]
    try:
        for name[0], make in makers:
            count[0] = 0
            walker = make()
            for k in range(90):
                if k == 45:
                    walker.set_vr(2.0)
                walker.step(1 / 60)
        name[0], count[0] = "clip C3", 0
        walk_clip(1.0, 60, vr=Schedule.constant(1.6), constraint=3)
    finally:
        correct_module._solve = real
    return seen


def _same(args: Args) -> None:
    got, want = correct_module._solve(*args), reference(*args)
    for g, w in zip(got, want, strict=True):
        assert_same_bits(g, w)


def test_real_walks(calls: dict[str, list[Args]]) -> None:
    assert set(calls) == {"walker C3", "walker C5", "crowd C3", "clip C3"}
    for name, seen in calls.items():
        assert seen, name
        for args in seen:
            _same(args)
    clip = calls["clip C3"][0]
    assert clip[3].ndim == 2 and clip[3].shape[0] > 1  # (frames, no batch axis)


def _perturbed(args: Args, rng: np.random.Generator) -> Iterator[Args]:
    """``args`` with NaN and random headings and rolls, and random contacts."""
    geo, pred, planned, contact, coach, last_q, iterations, warm = args
    tg = planned.targets
    feet = contact.shape
    heading = rng.uniform(-7.0, 7.0, feet)
    heading[rng.random(feet) < 0.2] = np.nan
    offset = tg.offset.copy()
    offset[..., 6] = rng.normal(0.0, 0.3, feet)
    offset[..., 6][rng.random(feet) < 0.2] = np.nan
    frames = np.ascontiguousarray(np.stack([coach.foot_x, coach.toe_x, coach.foot_y], -2))
    frames[..., 2, 2] = np.where(rng.random(feet) < 0.2, np.nan, frames[..., 2, 2])
    coach2 = evolve(coach, foot_y=frames[..., 2, :])
    moved = evolve(planned, targets=evolve(tg, heading=heading, offset=offset))
    for c in (contact, rng.random(feet) < 0.5, np.ones(feet, bool), np.zeros(feet, bool)):
        yield geo, pred, moved, c, coach2, last_q, iterations, warm
        yield geo, pred, planned, c, coach2, last_q, iterations, warm


def test_perturbed(calls: dict[str, list[Args]]) -> None:
    rng = np.random.default_rng(18)
    for seen in calls.values():
        for args in seen[:3]:
            for a in _perturbed(args, rng):
                _same(a)


def test_chunk_path_of_a_step(calls: dict[str, list[Args]],
                              monkeypatch: pytest.MonkeyPatch) -> None:
    """A step of walkers the solve would split between threads takes the tasks' pass and
    the frames' solve (here every step, by a threshold of 1)."""
    monkeypatch.setattr(ik_kernel, "SOLVE_PARALLEL_ROWS", 1)
    rng = np.random.default_rng(5)
    for name in ("walker C3", "crowd C3"):
        for args in calls[name][:3]:
            _same(args)
            for a in _perturbed(args, rng):
                _same(a)
