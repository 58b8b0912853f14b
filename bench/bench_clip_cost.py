"""Where a corrected clip's CPU time goes (issue 10's cost: a corrected clip at most 1.5x the
uncorrected one), stage by stage, against the same clip at constraint 0.

Each stage below is a module attribute wrapped with a CPU-time timer (one compiled thread);
a stage's exclusive time is its own less the timed stages it calls. Clips of the given
durations (seconds at 60 fps, default line) are walked at constraints 0 and 3, the run of
least total CPU time of ``--repeat`` kept per clip. With several durations a straight line
(fixed ms per clip + us per frame) is fitted to each stage's exclusive time over the clips
that are one chunk (up to ``WHOLE_CLIP_CHUNKS * CHUNK_FRAMES`` frames).

    python bench/bench_clip_cost.py 8 --vr 0.6 --repeat 20       # the grid's default line
    python bench/bench_clip_cost.py 600 --vr 1.4 --repeat 2      # bench_contact's long clip
    python bench/bench_clip_cost.py 1 2 4 8 16 32 64 --repeat 15  # fixed and per-frame costs

A function called from a compiled kernel is not seen; a module's own calls of a wrapped
attribute are (looked up at each call).
"""

from __future__ import annotations

import argparse
import importlib
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from freewalk import threads

STAGES = (
    ("freewalk.walking.clip:adaptation", "clip: adaptation (5.1 C)"),
    ("freewalk.walking.clip:_into_clip", "clip: chunk copied into the clip"),
    ("freewalk.walking.clip:pose_at", "pose_at (rest)"),
    ("freewalk.walking.pipeline:predict", "prediction (5.1 B-D)"),
    ("freewalk.walking.pipeline:correct", "correct (rest)"),
    ("freewalk.walking.correct:analyse", "support analysis (5.1 E)"),
    ("freewalk.walking.correct:Chunk.of", "plan: Chunk.of"),
    ("freewalk.walking.correct:plan", "plan (rest)"),
    ("freewalk.walking.plan:_pivot", "plan: _pivot"),
    ("freewalk.walking.plan:_landing_glide", "plan: _landing_glide"),
    ("freewalk.walking.plan:_stance_offset", "plan: _stance_offset"),
    ("freewalk.walking.plan:_toes_roll", "plan: _toes_roll"),
    ("freewalk.walking.plan:_release", "plan: _release"),
    ("freewalk.walking.plan:_swing_offset", "plan: _swing_offset"),
    ("freewalk.walking.plan:_land_lowest", "plan: _land_lowest"),
    ("freewalk.walking.plan:_targets", "plan: _targets"),
    ("freewalk.walking.plan:_pelvis", "plan: _pelvis"),
    ("freewalk.walking.plan:_landed_pitch", "plan: _landed_pitch"),
    ("freewalk.walking.plan:_swing_lift", "plan: _swing_lift"),
    ("freewalk.walking.plan:_landing_match", "plan: _landing_match"),
    ("freewalk.walking.correct:_solve", "solve (rest)"),
    ("freewalk.walking.planned_solve_kernel:planned_tasks", "solve: tasks"),
    ("freewalk.walking.correct:solve_packed_frames", "solve: frames (5.2 IK)"),
    ("freewalk.walking.pipeline:_legs_again", "legs again (FK, sites)"),
)
"""(module:attribute, label) of the timed stages; ``Class.method`` names a class's."""
GLUE = "walk_clip (rest)"


class Timers:
    """Inclusive and exclusive CPU time and calls per stage label (nested calls subtract)."""

    def __init__(self) -> None:
        self.incl: dict[str, float] = {}
        self.excl: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._children: list[float] = []

    def clear(self) -> None:
        self.incl.clear()
        self.excl.clear()
        self.calls.clear()

    def wrap(self, spec: str, label: str) -> None:
        """Wrap ``module:attribute`` (or ``module:Class.method``) with this timer."""
        module_name, name = spec.split(":")
        owner: Any = importlib.import_module(module_name)
        *outer, attr = name.split(".")
        for part in outer:
            owner = getattr(owner, part)
        original: Callable[..., Any] = getattr(owner, attr)

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            self._children.append(0.0)
            start = time.process_time()
            try:
                return original(*args, **kwargs)
            finally:
                spent = time.process_time() - start
                inner = self._children.pop()
                self.incl[label] = self.incl.get(label, 0.0) + spent
                self.excl[label] = self.excl.get(label, 0.0) + spent - inner
                self.calls[label] = self.calls.get(label, 0) + 1
                if self._children:
                    self._children[-1] += spent

        setattr(owner, attr, wrapper)


def measured(timers: Timers, seconds: float, vr: float, constraint: int, repeat: int
             ) -> tuple[float, dict[str, float], dict[str, int]]:
    """The least total CPU time of ``repeat`` clips and that run's exclusive stage times
    (the clip's own glue under :data:`GLUE`) and calls."""
    from freewalk.walking.clip import walk_clip
    from freewalk.walking.schedule import parse_schedule

    best: tuple[float, dict[str, float], dict[str, int]] | None = None
    for _ in range(repeat):
        timers.clear()
        start = time.process_time()
        walk_clip(seconds, 60, vr=parse_schedule(vr), constraint=constraint)
        total = time.process_time() - start
        if best is None or total < best[0]:
            stages = dict(timers.excl)
            stages[GLUE] = total - sum(stages.values())
            best = (total, stages, dict(timers.calls))
    assert best is not None
    return best


def table(seconds: float, frames: int, constraint: int,
          run: tuple[float, dict[str, float], dict[str, int]]) -> None:
    total, stages, calls = run
    print(f"\n{seconds:g} s ({frames} frames) C{constraint}: {total * 1e3:.2f} ms = "
          f"{total / frames * 1e6:.2f} us/frame   (load {os.getloadavg()[0]:.1f})")
    print(f"  {'stage':34s} {'calls':>5s} {'ms':>8s} {'us/frame':>9s}")
    for label, spent in stages.items():
        print(f"  {label:34s} {calls.get(label, 1):5d} {spent * 1e3:8.3f} "
              f"{spent / frames * 1e6:9.3f}")


def fitted(frames: list[int], runs: list[dict[int, Any]]) -> None:
    """Fixed ms per clip and us per frame of each stage, least squares over the clips."""
    f = np.asarray(frames, dtype=float)
    design = np.stack([np.ones_like(f), f], axis=1)
    for c in (0, 3):
        labels = list(runs[-1][c][1])
        print(f"\nC{c} fitted over {frames} frames: {'stage':34s} {'fixed ms':>8s} "
              f"{'us/frame':>8s}")
        for label in [*labels, "TOTAL"]:
            y = np.array([r[c][0] if label == "TOTAL" else r[c][1].get(label, 0.0)
                          for r in runs])
            (fixed, per), *_ = np.linalg.lstsq(design, y, rcond=None)
            print(f"  {label:34s} {fixed * 1e3:8.3f} {per * 1e6:8.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seconds", nargs="+", type=float, help="clip durations, seconds")
    ap.add_argument("--vr", type=float, default=0.6)
    ap.add_argument("--repeat", type=int, default=10, help="clips per case, least kept")
    args = ap.parse_args()
    threads.set_threads(1)
    from freewalk.walking.clip import CHUNK_FRAMES, WHOLE_CLIP_CHUNKS, walk_clip
    from freewalk.walking.schedule import parse_schedule

    timers = Timers()
    for spec, label in STAGES:
        timers.wrap(spec, label)
    # warm-up: the first correction loads numba and the compiled kernels (not a clip's cost)
    walk_clip(0.5, 60, vr=parse_schedule(1.0), constraint=3)
    frames, runs = [], []
    for seconds in args.seconds:
        n = max(1, int(round(seconds * 60)))
        run = {c: measured(timers, seconds, args.vr, c, args.repeat) for c in (0, 3)}
        for c in (0, 3):
            table(seconds, n, c, run[c])
        print(f"  cost x {run[3][0] / run[0][0]:.2f} [target <= 1.5]; the correction "
              f"{(run[3][0] - run[0][0]) / n * 1e6:.2f} us/frame, its budget "
              f"{0.5 * run[0][0] / n * 1e6:.2f}")
        if n <= WHOLE_CLIP_CHUNKS * CHUNK_FRAMES:
            frames.append(n)
            runs.append(run)
    if len(frames) > 2:
        fitted(frames, runs)


if __name__ == "__main__":
    main()
