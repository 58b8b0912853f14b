"""Speed of the correction's inverse kinematics (5.2): the compiled kernel
(freewalk.walking.ik_kernel, behind freewalk.walking.ik.solve) against the batched NumPy
implementation it
replaced (tests/reference_ik.py, kept as the tests' second implementation).

Prints:

* the kernel's cold start in a fresh process: the first call's compile time with an empty
  numba cache, then the load time of a second process that finds the cache;
* solve time per row for batches of 1, 60, 480 and 10,000 rows, NumPy vs kernel (random
  legs and tasks like a correction's: both legs, every task row weighted, some legs off);
* the corrected / uncorrected clip cost (walk_clip with constraint 3 over constraint 0, VR
  1.4, 60 fps, 8 s and 60 s, best of 5 after a warm-up call; issue 10's target <= 1.5), with
  the kernel and, side by side, with the NumPy solve and forward kinematics put back;
* a stepped Walker(vr=1.4)'s step time, constraint 3 and 0, both ways;
* the crowd's solve alone: the arguments of one ``solve_frames_rows`` call captured in a step
  of ``Crowd(10_000, constraint=3)`` (2,000 with ``--quick``), then that call run again on
  one thread, best of 15 of CPU time.

``--quick`` skips the 10,000-row batch and the 60 s clip.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from freewalk.model.rotations import axis_rotation
from freewalk.threads import get_threads, set_threads
from freewalk.walking.clip import walk_clip
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.ik import LegGeometry, Tasks, solve
from freewalk.walking.schedule import parse_schedule

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_ik  # noqa: E402

COLD_START = """
import time
t0 = time.perf_counter()
import numpy as np
from freewalk.walking import ik
from freewalk.walking.correct import LEG_GEOMETRY
t1 = time.perf_counter()
z = np.zeros((1, 2, 4))
tasks = ik.Tasks(point=np.zeros((1, 2, 4, 3)), point_w=z, height=z, height_w=z,
                 pitch=np.zeros((1, 2)), pitch_w=np.zeros((1, 2)),
                 lateral=np.zeros((1, 2, 3)), yaw_w=np.zeros((1, 2)),
                 toe_yaw=np.zeros((1, 2)), roll=np.zeros((1, 2)), roll_w=np.zeros((1, 2)))
ik.solve(LEG_GEOMETRY, np.zeros((1, 3)), np.eye(3)[None], np.ones(1), np.zeros((1, 2, 7)),
         tasks, np.ones((1, 2)))
ik.leg_fk(LEG_GEOMETRY, np.zeros((1, 3)), np.eye(3)[None], np.zeros((1, 2, 7)), np.ones(1))
t2 = time.perf_counter()
print(f"{t1 - t0:.3f} {t2 - t1:.3f}")
"""


def cold_start() -> None:
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for label in ("compile (empty cache)", "load (cached)"):
            out = subprocess.run([sys.executable, "-c", COLD_START], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            print(f"cold start, {label:22s}: first solve + leg_fk {float(out[1]):6.2f} s "
                  f"(import freewalk.walking.ik {float(out[0]):.2f} s)")


def random_batch(n: int, rng: np.random.Generator) -> tuple[object, ...]:
    """Legs near a walk's and tasks a few centimetres away from them."""
    root = rng.normal(size=(n, 3)) * 0.05 + [0.0, 0.0, 0.9]
    root_rot = axis_rotation(2, rng.uniform(-3, 3, n)) @ axis_rotation(0, rng.uniform(
        -0.1, 0.1, n))
    h = rng.uniform(1.5, 1.9, n)
    q_coach = np.radians(rng.uniform(-20, 40, (n, 2, 7)))
    st = reference_ik.leg_fk(LEG_GEOMETRY, root, root_rot, q_coach, h)
    heading = rng.uniform(-np.pi, np.pi, (n, 2))
    tasks = Tasks(point=st.sites + rng.normal(size=(n, 2, 4, 3)) * 0.03,
                  point_w=rng.uniform(0, 1, (n, 2, 4)), height=np.zeros((n, 2, 4)),
                  height_w=np.zeros((n, 2, 4)), pitch=np.zeros((n, 2)),
                  pitch_w=rng.uniform(0, 1, (n, 2)),
                  lateral=np.stack([-np.sin(heading), np.cos(heading), np.zeros((n, 2))], -1),
                  yaw_w=rng.uniform(0, 1, (n, 2)), toe_yaw=rng.uniform(0, 1, (n, 2)),
                  roll=np.zeros((n, 2)), roll_w=rng.uniform(0, 1, (n, 2)))
    active = (rng.uniform(size=(n, 2)) < 0.7).astype(float)
    return root, root_rot, h, q_coach, tasks, active


def per_row(fn: Callable[..., object], geo: LegGeometry, args: tuple[object, ...],
            n: int) -> float:
    fn(geo, *args)
    reps = max(3, min(300, 20_000 // n))
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(max(1, reps // 3)):
            fn(geo, *args)
        best = min(best, (time.perf_counter() - start) / max(1, reps // 3))
    return float(best / n)


def solve_rows(quick: bool) -> None:
    rng = np.random.default_rng(0)
    for n in (1, 60, 480) if quick else (1, 60, 480, 10_000):
        args = random_batch(n, rng)
        t_np = per_row(reference_ik.solve, LEG_GEOMETRY, args, n)
        t_k = per_row(solve, LEG_GEOMETRY, args, n)
        print(f"solve, {n:6d} rows: numpy {1e6 * t_np:8.1f} us/row, kernel "
              f"{1e6 * t_k:6.2f} us/row ({t_np / t_k:6.1f}x)")


@contextmanager
def numpy_ik() -> Iterator[None]:
    """The compiled IK's solve and leg_fk replaced by the NumPy reference's in every module
    that binds them (the IK itself, the plan and the correction)."""
    import freewalk.walking.plan

    modules = (freewalk.walking.ik, freewalk.walking.plan, freewalk.walking.correct)
    names = ("solve", "leg_fk")
    saved = [(m, n, getattr(m, n)) for m in modules for n in names if hasattr(m, n)]
    for m, n, _ in saved:
        setattr(m, n, getattr(reference_ik, n))
    try:
        yield
    finally:
        for m, n, f in saved:
            setattr(m, n, f)


def clip_times(duration: float) -> tuple[float, float]:
    """Best of 5 of walk_clip with constraint 0 and with constraint 3, run alternately so
    that a load from elsewhere on the machine weighs on both alike."""
    best = [np.inf, np.inf]
    for _ in range(5):
        for k, constraint in enumerate((0, 3)):
            start = time.perf_counter()
            walk_clip(duration, 60, vr=parse_schedule(1.4), constraint=constraint)
            best[k] = min(best[k], time.perf_counter() - start)
    return float(best[0]), float(best[1])


def step_time(constraint: int) -> float:
    w = Walker(vr=1.4, constraint=constraint)
    for _ in range(10):
        w.step(1 / 60)
    start = time.perf_counter()
    for _ in range(120):
        w.step(1 / 60)
    return (time.perf_counter() - start) / 120


def clips_and_walker(quick: bool) -> None:
    for label, ctx in (("numpy ", numpy_ik), ("kernel", None)):
        with ctx() if ctx else _nothing():
            walk_clip(2.0, 60, vr=parse_schedule(1.4), constraint=3)  # warm-up
            for duration in (8.0,) if quick else (8.0, 60.0):
                off, on = clip_times(duration)
                print(f"clip {duration:4.0f} s, {label}: constraint 0 {off:6.3f} s, "
                      f"constraint 3 {on:6.3f} s, cost x {on / off:5.2f} (target 1.5)")
            on, off = step_time(3), step_time(0)
            print(f"walker step, {label}: constraint 3 {1e3 * on:6.2f} ms, constraint 0 "
                  f"{1e3 * off:6.2f} ms")


def crowd_solve(quick: bool) -> None:
    from freewalk.walking import ik_kernel

    n = 2_000 if quick else 10_000
    captured: list[tuple[object, ...]] = []
    original = ik_kernel.solve_frames_rows

    def capture(*args: object) -> None:
        captured.append(tuple(a.copy() if isinstance(a, np.ndarray) else a for a in args))
        original(*args)  # type: ignore[arg-type]

    crowd = Crowd(n, constraint=3)
    crowd.step(1 / 60)
    ik_kernel.solve_frames_rows = capture  # type: ignore[assignment]
    try:
        for _ in range(3):
            crowd.step(1 / 60)
    finally:
        ik_kernel.solve_frames_rows = original
    args = captured[-1]
    best = np.inf
    before = get_threads()
    set_threads(1)
    try:
        for _ in range(15):
            start = time.process_time()
            original(*args)  # type: ignore[arg-type]
            best = min(best, time.process_time() - start)
    finally:
        set_threads(before)
    print(f"crowd solve alone, n = {n:,}, constraint 3, one thread: {1e3 * best:7.2f} ms "
          f"({1e6 * best / n:5.2f} us a walker)")


@contextmanager
def _nothing() -> Iterator[None]:
    yield


if __name__ == "__main__":
    quick = "--quick" in sys.argv
    cold_start()
    solve_rows(quick)
    clips_and_walker(quick)
    crowd_solve(quick)
