"""A crowd's step and its fresh memory (issue 12: throughput linear in n to 100,000).

For each n and constraint, one line: the step's time (best and median of ``--steps`` steps,
one thread, the process's CPU time: the kernel's zeroing of fresh pages is counted, as the
system time it is), the median minor page faults a step, after a warm-up, and the process's
peak resident memory so far (the cases run in order); the caller
drops every pose (a game loop). Runs on any tree (no import of what it measures), so that a
before-tree and this one can be run alternately in the same minutes:

    PYTHONPATH=TREE/src python bench/bench_crowd_memory.py [--n 10000 100000]
        [--constraint 0 3] [--steps 10]

Linear throughput: the step at n = 100,000 within about 1.2x of ten times the step at 10,000.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

DT = 1.0 / 60.0


def case(n: int, constraint: int, steps: int) -> str:
    from freewalk.walking.crowd import Crowd

    crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8,
                  constraint=constraint)
    for _ in range(3):
        crowd.step(DT)
    times, faults = [], []
    for _ in range(steps):
        f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
        t0 = time.process_time()
        crowd.step(DT)
        times.append(time.process_time() - t0)
        faults.append(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0)
    ms = np.asarray(times) * 1e3
    return (f"n={n:>7,} C{constraint}  best {ms.min():8.1f} ms  median {np.median(ms):8.1f} ms"
            f"  faults/step {int(np.median(faults)):6d}  peak RSS so far "
            f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:6.0f} MB")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--constraint", type=int, nargs="+", default=[0, 3])
    ap.add_argument("--steps", type=int, default=10)
    args = ap.parse_args()
    from freewalk import threads

    threads.set_threads(1)
    print(f"load {os.getloadavg()[0]:.2f}  one thread, CPU time")
    for n in args.n:
        for k in args.constraint:
            print(case(n, k, args.steps), flush=True)


if __name__ == "__main__":
    main()
