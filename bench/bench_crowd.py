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

Targets (issue 12, one core): constraint 0 crowd of 10,000 >= 2,000,000 walker-frames/s,
constraint 3 >= 300,000; Walker step mean < 150 us (constraint 0) and < 1 ms (3);
Crowd(10_000) < 0.5 s; state < 4 KB per walker.

Usage: ``python bench/bench_crowd.py [--quick] [--no-cold]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import subprocess
import sys
import time
from typing import Any

import numpy as np

DT = 1.0 / 60.0
TARGETS = {0: 2_000_000.0, 3: 300_000.0}


def machine() -> str:
    """CPU model, logical cores, Python, NumPy and numba versions."""
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        import numba

        nb = numba.__version__
        threads = numba.config.NUMBA_NUM_THREADS
    except ImportError:
        nb, threads = "absent", 0
    return (f"machine: {cpu}, {os.cpu_count()} logical cores, {platform.system()} "
            f"{platform.release()}; Python {platform.python_version()}, NumPy {np.__version__}, "
            f"numba {nb} ({threads} threads)")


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

    begin = time.perf_counter()
    c = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=constraint)
    for _ in range(3):
        c.step(DT)  # warm-up
    steps, start = 0, time.perf_counter()
    while True:
        c.step(DT)
        steps += 1
        elapsed = time.perf_counter() - start
        if elapsed > budget and steps >= 3:
            break
    per = elapsed / steps
    return n / per, 1000.0 * per, time.perf_counter() - begin


def walker_case(constraint: int, steps: int) -> tuple[float, float]:
    """(mean, 99th percentile) of one Walker's full step, microseconds."""
    from freewalk.walking.crowd import Walker

    w = Walker(vr=1.4, constraint=constraint)
    for _ in range(60):
        w.step(DT)
    times = np.empty(steps)
    for k in range(steps):
        t0 = time.perf_counter()
        w.step(DT)
        times[k] = time.perf_counter() - t0
    return 1e6 * float(times.mean()), 1e6 * float(np.percentile(times, 99))


def construction(n: int, repeats: int = 3) -> float:
    """Best of ``repeats`` wall times of Crowd(n), seconds (default constraint 3)."""
    from freewalk.walking.crowd import Crowd

    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8)
        best = min(best, time.perf_counter() - t0)
    return float(best)


COLD = ("import time; t0 = time.perf_counter(); from freewalk.walking.crowd import Walker; "
        "t1 = time.perf_counter(); w = Walker(vr=1.4); w.step(1 / 60); "
        "t2 = time.perf_counter(); print(f'{t1 - t0:.3f} {t2 - t1:.3f}')")


def cold_start() -> tuple[float, float]:
    """(import, first Walker and step) seconds in a fresh process (kernels cached on disk)."""
    out = subprocess.run([sys.executable, "-c", COLD], check=True, capture_output=True,
                         text=True).stdout.split()
    return float(out[0]), float(out[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip n = 100,000, shorter runs")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-start subprocess")
    args = ap.parse_args()
    print(machine())
    if not args.no_cold:
        cold_start()  # the first run fills the on-disk cache if it is empty
        imp, first = cold_start()
        print(f"cold start: import {1000 * imp:.0f} ms, Walker() + first step {1000 * first:.0f} "
              "ms (kernels cached on disk)")
    budget = 0.5 if args.quick else 1.5
    sizes = [1, 10, 100, 1_000, 10_000] + ([] if args.quick else [100_000])
    for constraint in (0, 3):
        whole = 0.0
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
    for constraint, target in ((0, 150.0), (3, 1000.0)):
        mean, p99 = walker_case(constraint, 300 if args.quick else 1000)
        ok = "ok" if mean < target else "MISSED"
        print(f"walker step constraint {constraint}: mean {mean:8.1f} us, p99 {p99:8.1f} us "
              f"[target mean < {target:.0f} us] {ok}")
    built = construction(10_000, 1 if args.quick else 3)
    print(f"Crowd(10_000) built in {built:.3f} s [target < 0.5 s] "
          f"{'ok' if built < 0.5 else 'MISSED'}")
    from freewalk.walking.crowd import Crowd

    c = Crowd(1_000)
    c.step(DT)
    per = (nbytes(c.model) + nbytes(c.state)) / c.n
    print(f"state: {per:,.0f} bytes per walker (model + state arrays, n = 1,000) "
          f"[target < 4 KB] {'ok' if per < 4096 else 'MISSED'}")


if __name__ == "__main__":
    main()
