"""The correction's solve frame after frame, each frame from the legs the frame before ended
with (walking/ik.solve_frames, walking/correct._solve): every frame is the solve of
walking/ik.solve (checked against the NumPy reference in test_ik_kernel.py) from the frame
before, a walk's first frame the solve from the coach, and the motion that of the former
solve from the coach at every frame to a small fraction of a degree."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import freewalk.walking.correct as correct_module
from freewalk.checks import FloatArray
from freewalk.walking.clip import walk_clip
from freewalk.walking.correct import (
    COLD_ITERATIONS,
    RETRY_ITERATIONS,
    RETRY_RESIDUAL,
    WARM_ITERATIONS,
)
from freewalk.walking.ik import Tasks, leg_fk, solve, solve_frames
from freewalk.walking.schedule import Schedule


@pytest.fixture(scope="module")
def chunk() -> dict[str, Any]:
    """The arguments of the solve of a real clip's chunk (tired, VR 1.4, a circle, 3 s)."""
    seen: list[dict[str, Any]] = []
    # the name correct.py looks up (imported there from ik.py), spied on where it is used:
    # the solve of the tasks in the kernels' packing, its arguments read back as the Tasks
    # and contacts of :func:`solve_frames`
    real = correct_module.solve_packed_frames  # type: ignore[attr-defined]

    def spy(*args: Any, **kwargs: Any) -> Any:
        names = ("geo", "root", "root_rot", "height", "q_coach", "dz_start", "point",
                 "site_w", "lateral", "foot", "in_contact", "q_prev")
        got = {**dict(zip(names, args, strict=False)), **kwargs}
        site_w, foot = got.pop("site_w"), got.pop("foot")
        got["tasks"] = Tasks(
            point=got.pop("point"), point_w=site_w[..., 0], height=site_w[..., 1],
            height_w=site_w[..., 2], pitch=foot[..., 0], pitch_w=foot[..., 1],
            lateral=got.pop("lateral"), yaw_w=foot[..., 2], toe_yaw=foot[..., 3],
            roll=foot[..., 4], roll_w=foot[..., 5])
        got["contact"] = got.pop("in_contact") == 1.0
        got["active"] = np.ones(got["contact"].shape)
        got.pop("trig")
        seen.append(got)
        return real(*args, **kwargs)

    correct_module.solve_packed_frames = spy  # type: ignore[attr-defined]
    try:
        from freewalk.paths import Path

        walk_clip(3.0, 60, vr=Schedule.constant(1.4), style="tired", path=Path.circle(3.0))
    finally:
        correct_module.solve_packed_frames = real  # type: ignore[attr-defined]
    return seen[0]


def _frame(a: Any, k: int, frames: int) -> Any:
    arr = np.asarray(a)
    return arr[k:k + 1] if arr.ndim and arr.shape[0] == frames else arr


def _tasks(t: Tasks, k: int, frames: int) -> Tasks:
    return Tasks(*(_frame(getattr(t, f), k, frames) for f in Tasks.__dataclass_fields__))


def _miss(c: dict[str, Any], q: FloatArray, k: int, frames: int) -> float:
    """The feet in contact's largest distance from their point targets at frame k."""
    f = slice(k, k + 1)
    done = leg_fk(c["geo"], c["root"][f] + c["dz_start"][f, None] * np.array([0.0, 0.0, 1.0]),
                  c["root_rot"][f], q, np.broadcast_to(c["height"], (frames,))[f])
    miss = np.abs(done.sites - c["tasks"].point[f]).max(axis=(-1, -2))
    return float(np.max(np.where(c["contact"][f], miss, 0.0)))


def test_each_frame_is_the_solve_from_the_frame_before(chunk: dict[str, Any]) -> None:
    c = chunk
    frames = c["root"].shape[0]
    q, miss = solve_frames(c["geo"], c["root"], c["root_rot"], c["height"], c["q_coach"],
                           c["tasks"], c["active"], c["q_prev"], c["contact"],
                           iterations=WARM_ITERATIONS, cold_iterations=COLD_ITERATIONS,
                           retry_miss=RETRY_RESIDUAL, retry_iterations=RETRY_ITERATIONS,
                           dz_start=c["dz_start"])
    assert np.all(np.isnan(c["q_prev"]))  # (the walk's first chunk: no legs before)
    prev = None
    retried = 0
    for k in range(frames):
        args = (c["geo"], _frame(c["root"], k, frames), _frame(c["root_rot"], k, frames),
                _frame(np.broadcast_to(c["height"], (frames,)), k, frames),
                _frame(c["q_coach"], k, frames), _tasks(c["tasks"], k, frames),
                _frame(c["active"], k, frames))
        dz = _frame(c["dz_start"], k, frames)
        # the first frame from the coach, COLD_ITERATIONS; then from the frame before
        one = solve(*args, prev, iterations=COLD_ITERATIONS if prev is None else
                    WARM_ITERATIONS, allow_pelvis=False, dz_start=dz).q
        if _miss(c, one, k, frames) > RETRY_RESIDUAL:
            one = solve(*args, one, iterations=RETRY_ITERATIONS, allow_pelvis=False,
                        dz_start=dz).q
            retried += 1
        assert np.array_equal(one[0], q[k]), k
        assert miss[k] == _miss(c, one, k, frames)
        prev = one
    assert retried < frames // 10


def test_the_motion_is_the_solve_from_the_coach_at_every_frame(chunk: dict[str, Any]) -> None:
    # every frame solved from the coach until it has converged (40 iterations; the former
    # solve's 6 are within 0.01 deg of it): a frame that warm-starts from the legs before
    # ends within a quarter of a degree of it (mean 0.02), its feet on the floor as close.
    # (With 3 warm iterations the largest difference was 0.04 deg; with session 20's 2 it is
    # 0.22 deg, mean 0.011, in the secondary task's directions: the feet miss as little.)
    c = chunk
    q, miss = solve_frames(c["geo"], c["root"], c["root_rot"], c["height"], c["q_coach"],
                           c["tasks"], c["active"], c["q_prev"], c["contact"],
                           iterations=WARM_ITERATIONS, cold_iterations=COLD_ITERATIONS,
                           retry_miss=RETRY_RESIDUAL, retry_iterations=RETRY_ITERATIONS,
                           dz_start=c["dz_start"])
    cold = solve(c["geo"], c["root"], c["root_rot"], c["height"], c["q_coach"], c["tasks"],
                 c["active"], None, iterations=40, allow_pelvis=False,
                 dz_start=c["dz_start"]).q
    off = np.degrees(np.abs(q - cold))
    assert off.max() < 0.25
    assert off.mean() < 0.02
    frames = c["root"].shape[0]
    cold_miss = np.array([_miss(c, cold[k:k + 1], k, frames) for k in range(frames)])
    assert np.max(miss) <= max(np.max(cold_miss), RETRY_RESIDUAL) + 1e-5
    assert np.mean(miss) <= np.mean(cold_miss) + 1e-5


def test_a_chunk_split_in_two_is_the_chunk(chunk: dict[str, Any]) -> None:
    # (the second part starts from the first part's last legs: what a clip's next chunk and
    # a stepped walker's next step do)
    c = chunk
    frames = c["root"].shape[0]
    kw: dict[str, Any] = dict(iterations=WARM_ITERATIONS, cold_iterations=COLD_ITERATIONS,
                              retry_miss=RETRY_RESIDUAL, retry_iterations=RETRY_ITERATIONS)

    def part(sl: slice, q_prev: FloatArray) -> tuple[FloatArray, FloatArray]:
        def cut(a: Any) -> Any:
            arr = np.asarray(a)
            return arr[sl] if arr.ndim and arr.shape[0] == frames else arr

        return solve_frames(c["geo"], cut(c["root"]), cut(c["root_rot"]), cut(c["height"]),
                            cut(c["q_coach"]), Tasks(*(cut(getattr(c["tasks"], f))
                                                       for f in Tasks.__dataclass_fields__)),
                            cut(c["active"]), q_prev, cut(c["contact"]),
                            dz_start=cut(c["dz_start"]), **kw)

    whole, _ = part(slice(None), c["q_prev"])
    first, _ = part(slice(0, 70), c["q_prev"])
    second, _ = part(slice(70, None), first[-1])
    assert np.array_equal(np.concatenate([first, second]), whole)


@pytest.mark.parametrize("fps", [60.0, 30.0])
def test_the_warm_solve_has_the_iterations_its_frame_step_needs(
        fps: float, monkeypatch: pytest.MonkeyPatch) -> None:
    # (session 20) a walk whose warm-started frames get the iterations correct.warm_iterations
    # gives their frame step shakes no more than the same walk solved with 6 (converged:
    # the former solve's count): 2 at 60 fps, 3 at 30 fps, where 2 leave the knee of a leg
    # taking off behind (default VR 2.5 at 30 fps: +7 % of jitter)
    from freewalk.walking.metrics import smoothness_measures

    assert correct_module.warm_iterations(np.full(4, 1.0 / fps)) == (2 if fps > 45 else 3)

    def walk(iterations: int | None) -> float:
        if iterations is not None:
            monkeypatch.setattr(correct_module, "WARM_ITERATIONS", iterations)
            monkeypatch.setattr(correct_module, "WARM_ITERATIONS_COARSE", iterations)
        kw: dict[str, Any] = dict(vr=Schedule.constant(2.5))
        coach = walk_clip(4.0, fps, constraint=0, **kw)
        return smoothness_measures(walk_clip(4.0, fps, **kw), coach).jitter_ratio

    ruled, converged = walk(None), walk(6)
    assert ruled <= converged * 1.01
    if fps < 45:
        assert walk(2) > converged * 1.03  # (what the rule is for)
