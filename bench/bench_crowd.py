"""Issue 12's throughput bench: crowds stepping at 60 Hz, one Walker's step, building a crowd.

One line per case, after the machine's description:

* crowd of n (1, 10, 100, 1,000, 10,000, and 100,000 unless ``--quick``) at constraint 0
  (trajectories + forward kinematics) and 3 (planted feet): walker-frames per second and
  milliseconds per step, after a warm-up;
* one Walker's full step (``Walker.step``): mean and 99th percentile, constraint 0 and 3;
* ``Crowd(10_000)`` construction time (constraint 3, its start correction included);
* state bytes per walker (the arrays a crowd carries between steps: model and state);
* cold start: importing freewalk and the first step of a fresh process (numba loading its
  cached kernels), measured in a subprocess.

Every line of a run uses the thread count the first line prints (``--threads``, else
``FREEWALK_THREADS``, else every core numba allows; freewalk.threads). ``--kernels`` prints,
instead of the cases above, each compiled kernel's time per row on 1 thread and on every
thread, with its parallel threshold lifted so the parallel loop runs at every size (what
the thresholds are measured from), and forward kinematics and the trajectories' evaluation
in float32 against float64 on 10,000 rows.

Targets (issue 12, one core): constraint 0 crowd of 10,000 >= 2,000,000 walker-frames/s,
constraint 3 >= 300,000; Walker step mean < 150 us (constraint 0) and < 1 ms (3);
Crowd(10_000) < 0.5 s; state < 4 KB per walker; throughput linear in n (without ``--quick``: a
walker at n = 100,000 costs at most :data:`LINEAR` times its cost at n = 1,000).

``--cpu`` times with the process's CPU time instead of the wall clock: on a machine shared
with other processes (a load average above its cores) the wall clock counts the time the
bench waited for a core, the CPU time only what it computed. It is meant with
``--threads 1`` (with more threads it adds the threads' times up).

Usage: ``python bench/bench_crowd.py [--quick] [--no-cold] [--threads N] [--kernels]
[--cpu]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[Any]

DT = 1.0 / 60.0
TARGETS = {0: 2_000_000.0, 3: 300_000.0}
clock: Callable[[], float] = time.perf_counter
"""What the cases time with: the wall clock, or the process's CPU time (``--cpu``)."""


def machine() -> str:
    """CPU model, logical cores, Python, NumPy and numba versions, the threads used, and the
    load average (other processes share the machine)."""
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    import numba

    from freewalk import threads

    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return (f"machine: {cpu}, {os.cpu_count()} logical cores, {platform.system()} "
            f"{platform.release()}; Python {platform.python_version()}, NumPy {np.__version__}, "
            f"numba {numba.__version__}; "
            f"threads {threads.get_threads()} of {threads.max_threads()}; load average {load}")


def nbytes(obj: Any, seen: set[int] | None = None) -> int:
    """Bytes of the NumPy arrays reachable from ``obj`` (dataclasses, dicts, tuples, lists)."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return 0
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return int(obj.nbytes) if obj.base is None or id(obj.base) not in seen else 0
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return sum(nbytes(getattr(obj, f.name), seen) for f in dataclasses.fields(obj))
    if isinstance(obj, dict):
        return sum(nbytes(v, seen) for v in obj.values())
    if isinstance(obj, list | tuple):
        return sum(nbytes(v, seen) for v in obj)
    return 0


def crowd_case(n: int, constraint: int, budget: float) -> tuple[float, float, float]:
    """(walker-frames/s, ms per step, whole case's wall time in s) of a crowd of n stepping
    at 60 Hz."""
    from freewalk.walking.crowd import Crowd

    begin = clock()
    c = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=constraint)
    for _ in range(3):
        c.step(DT)  # warm-up
    steps, start = 0, clock()
    while True:
        c.step(DT)
        steps += 1
        elapsed = clock() - start
        if elapsed > budget and steps >= 3:
            break
    per = elapsed / steps
    return n / per, 1000.0 * per, clock() - begin


def walker_case(constraint: int, steps: int) -> tuple[float, float]:
    """(mean, 99th percentile) of one Walker's full step, microseconds."""
    from freewalk.walking.crowd import Walker

    w = Walker(vr=1.4, constraint=constraint)
    for _ in range(60):
        w.step(DT)
    times = np.empty(steps)
    for k in range(steps):
        t0 = clock()
        w.step(DT)
        times[k] = clock() - t0
    return 1e6 * float(times.mean()), 1e6 * float(np.percentile(times, 99))


def construction(n: int, repeats: int = 3) -> float:
    """Best of ``repeats`` wall times of Crowd(n), seconds (default constraint 3)."""
    from freewalk.walking.crowd import Crowd

    best = np.inf
    for _ in range(repeats):
        t0 = clock()
        Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8)
        best = min(best, clock() - t0)
    return float(best)


COLD = ("import time; t0 = time.perf_counter(); from freewalk.walking.crowd import Walker; "
        "t1 = time.perf_counter(); w = Walker(vr=1.4); w.step(1 / 60); "
        "t2 = time.perf_counter(); print(f'{t1 - t0:.3f} {t2 - t1:.3f}')")


def cold_start() -> tuple[float, float]:
    """(import, first Walker and step) seconds in a fresh process (kernels cached on disk),
    with this run's thread count."""
    from freewalk import threads

    env = dict(os.environ, FREEWALK_THREADS=str(threads.get_threads()))
    out = subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True,
                         text=True, env=env).stdout.split()
    return float(out[0]), float(out[1])


def layer() -> str:
    """numba's threading layer, once a parallel kernel has started it."""
    import numba

    try:
        return f"numba threading layer: {numba.threading_layer()}"  # type: ignore[attr-defined]
    except ValueError:
        return "numba threading layer: not started (every kernel ran serially)"


def best_time(fn: Callable[[], object], reps: int, rounds: int = 5) -> float:
    """Best over ``rounds`` of the mean wall time of ``reps`` calls, seconds."""
    fn()
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        best = min(best, (time.perf_counter() - t0) / reps)
    return float(best)


def kernel_inputs(n: int, dtype: type = np.float64) -> dict[str, Callable[[], object]]:
    """One call of each compiled kernel on ``n`` rows of a crowd's data (the crowd's first
    pose, its trajectories and the correction's tasks of random legs), by name."""
    from freewalk.model import fk_kernel, pose_kernel, skeleton
    from freewalk.model.trajectories import kernel as trajectory_kernel
    from freewalk.model.trajectories import load_table, packed
    from freewalk.walking.correct import LEG_GEOMETRY
    from freewalk.walking.ik import N_DOF, Tasks, leg_fk, solve

    rng = np.random.default_rng(0)
    sk = skeleton.make_skeleton(1.8)
    parents = np.asarray(sk.parents, np.int64)
    offsets: FloatArray = np.ascontiguousarray(sk.offsets, dtype=dtype)
    traj = np.ascontiguousarray(rng.uniform(-20.0, 40.0, (n, 19)))
    local = np.empty((n, len(parents), 3, 3))
    pose_kernel.local_rows(traj, traj, np.zeros((n, 2, 7)), local)
    local = local.astype(dtype)
    root: FloatArray = rng.normal(size=(n, 3)).astype(dtype)
    pos: FloatArray = np.empty((n, len(parents), 3), dtype)
    rot: FloatArray = np.empty((n, len(parents), 3, 3), dtype)
    table: tuple[Any, ...] = tuple(a.astype(dtype) if a.dtype == np.float64 else a
                                   for a in packed(load_table()))
    knots, scale, curve_t, curve_y, curve_stance, points, shoulder = table
    tl: FloatArray = rng.uniform(0, 1, n).astype(dtype)
    vr: FloatArray = rng.uniform(0.3, 2.5, n).astype(dtype)
    ds: FloatArray = np.full(n, 0.6, dtype)
    out: FloatArray = np.empty((n, 19), dtype)
    calls: dict[str, Callable[[], object]] = {
        "forward kinematics": lambda: fk_kernel.fk_rows(parents, offsets, local, root, pos,
                                                        rot),
        "trajectories": lambda: trajectory_kernel.evaluate_rows(
            knots, scale, curve_t, curve_y, curve_stance, points, shoulder, tl, vr, ds, out),
    }
    if dtype is not np.float64:
        return calls
    q = np.radians(rng.uniform(-20, 40, (n, 2, N_DOF)))
    rr = np.broadcast_to(np.eye(3), (n, 3, 3))
    h = np.full(n, 1.8)
    sites = leg_fk(LEG_GEOMETRY, root, rr, q, h).sites
    tasks = Tasks(point=sites + rng.normal(size=(n, 2, 4, 3)) * 0.03,
                  point_w=np.ones((n, 2, 4)), height=np.zeros((n, 2, 4)),
                  height_w=np.zeros((n, 2, 4)), pitch=np.zeros((n, 2)),
                  pitch_w=np.ones((n, 2)), lateral=np.broadcast_to([0.0, 1.0, 0.0], (n, 2, 3)),
                  yaw_w=np.ones((n, 2)), toe_yaw=np.zeros((n, 2)), roll=np.zeros((n, 2)),
                  roll_w=np.ones((n, 2)))
    on = np.ones((n, 2))
    calls["local rotations"] = lambda: pose_kernel.local_rows(traj, traj, q, local)
    calls["IK solve (6 iterations)"] = lambda: solve(LEG_GEOMETRY, root, rr, h, q, tasks, on,
                                                     iterations=6)
    return calls


THRESHOLDS = (("freewalk.model.fused_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.personify_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.fk_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.pose_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.trajectories.kernel", "PARALLEL_ROWS"),
              ("freewalk.walking.ik_kernel", "SOLVE_PARALLEL_ROWS"),
              ("freewalk.walking.ik_kernel", "FK_PARALLEL_ROWS"))


def kernel_cases(sizes: list[int]) -> None:
    """Each kernel's microseconds per row on one thread and on every thread (thresholds
    lifted), then float32 against float64."""
    import importlib

    from freewalk import threads

    for module, name in THRESHOLDS:
        setattr(importlib.import_module(module), name, 1)
    top = threads.max_threads()
    for n in sizes:
        calls = kernel_inputs(n)
        reps = max(3, min(2000, 20_000 // n))
        for what, call in calls.items():
            times = []
            for count in (1, top):
                threads.set_threads(count)
                times.append(best_time(call, reps if "IK" not in what else max(1, reps // 20)))
            print(f"kernel {what:<24} n={n:>6,}: 1 thread {1e6 * times[0] / n:8.3f} us/row, "
                  f"{top} threads {1e6 * times[1] / n:8.3f} us/row "
                  f"({times[0] / times[1]:.2f}x)")
    n = 10_000
    for count in (1, top):
        threads.set_threads(count)
        wide, narrow = kernel_inputs(n), kernel_inputs(n, np.float32)
        for what in narrow:
            t64, t32 = best_time(wide[what], 20), best_time(narrow[what], 20)
            print(f"kernel {what:<24} n={n:>6,} {count} thread(s): float64 {1e3 * t64:7.3f} ms, "
                  f"float32 {1e3 * t32:7.3f} ms ({t64 / t32:.2f}x)")


LINEAR = 1.3
"""Largest cost a walker at n = 100,000 may have, as a multiple of its cost at n = 1,000, for
the throughput to count as linear in n (issue 12). Not 1.0: at n = 1,000 a step's outputs
(3.7 MB) fit in this machine's L2 cache (4 MB) and from n = 10,000 on they do not, which
costs up to 20 % a walker (measured, docs/performance.md "Session 11"); fresh memory mapped
every step made it 3.6 times (session 10)."""


def linearity(constraint: int, per_walker: dict[int, float]) -> str:
    """The line judging throughput linear in n: the cost a walker at n = 100,000 against
    n = 1,000 and n = 10,000 (``per_walker``: ms a walker a step, by n)."""
    big = per_walker[100_000]
    over = big / per_walker[1_000]
    tens = f", {big / per_walker[10_000]:.2f}x n = 10,000's" if 10_000 in per_walker else ""
    ok = "ok" if over <= LINEAR else "MISSED"
    return (f"crowd constraint {constraint}: a walker at n = 100,000 costs {over:.2f}x its cost "
            f"at n = 1,000{tens} [target: linear, <= {LINEAR:g}x] {ok}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip n = 100,000, shorter runs")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-start subprocess")
    ap.add_argument("--threads", type=int, default=None,
                    help="CPU threads of the compiled kernels (default: FREEWALK_THREADS, "
                    "else all)")
    ap.add_argument("--kernels", action="store_true",
                    help="only the kernels' serial and parallel times, and float32")
    ap.add_argument("--cpu", action="store_true",
                    help="time with the process's CPU time (for --threads 1 on a busy machine)")
    args = ap.parse_args()
    global clock
    if args.cpu:
        clock = time.process_time
    from freewalk import threads

    if args.threads is not None:
        threads.set_threads(args.threads)
    print(machine() + ("; timed with the process's CPU time" if args.cpu else ""))
    if args.kernels:
        kernel_cases([1, 4, 16, 64, 128, 256, 1024, 10_000])
        print(layer())
        return
    if not args.no_cold:
        cold_start()  # the first run fills the on-disk cache if it is empty
        imp, first = cold_start()
        print(f"cold start: import {1000 * imp:.0f} ms, Walker() + first step {1000 * first:.0f} "
              "ms (kernels cached on disk)")
    budget = 0.5 if args.quick else 1.5
    sizes = [1, 10, 100, 1_000, 10_000] + ([] if args.quick else [100_000])
    for constraint in (0, 3):
        whole = 0.0
        per_walker: dict[int, float] = {}
        for n in sizes:
            if n == 100_000 and 10.0 * whole > 60.0:
                print(f"crowd n={n:>7,} constraint {constraint}: skipped (about "
                      f"{10 * whole:.0f} s from n = 10,000, more than a minute)")
                continue
            rate, ms, whole = crowd_case(n, constraint, budget)
            note = ""
            if n == 10_000:
                ok = "ok" if rate >= TARGETS[constraint] else "MISSED"
                note = f" [target >= {TARGETS[constraint]:,.0f}] {ok}"
            print(f"crowd n={n:>7,} constraint {constraint}: {rate:>12,.0f} walker-frames/s, "
                  f"{ms:9.3f} ms per step{note}")
            per_walker[n] = ms / n
        if 1_000 in per_walker and 100_000 in per_walker:
            print(linearity(constraint, per_walker))
    for constraint, target in ((0, 150.0), (3, 1000.0)):
        mean, p99 = walker_case(constraint, 300 if args.quick else 1000)
        ok = "ok" if mean < target else "MISSED"
        print(f"walker step constraint {constraint}: mean {mean:8.1f} us, p99 {p99:8.1f} us "
              f"[target mean < {target:.0f} us] {ok}")
    built = construction(10_000, 3)  # (best of 3 with --quick too: one build swings 0.45-0.7 s)
    print(f"Crowd(10_000) built in {built:.3f} s, best of 3 [target < 0.5 s] "
          f"{'ok' if built < 0.5 else 'MISSED'}")
    from freewalk.walking.crowd import Crowd

    c = Crowd(1_000)
    c.step(DT)
    per = (nbytes(c.model) + nbytes(c.state)) / c.n
    print(f"state: {per:,.0f} bytes per walker (model + state arrays, n = 1,000) "
          f"[target < 4 KB] {'ok' if per < 4096 else 'MISSED'}")
    print(layer())


if __name__ == "__main__":
    main()
