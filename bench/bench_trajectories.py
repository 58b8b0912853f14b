"""Issue target: evaluating all trajectories for 1 million (VR, t%) samples in under 1 s on one
core. Prints the best and median of several runs for both tables, and the first (cold) run."""

from __future__ import annotations

import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from freewalk.model.trajectories import evaluate, load_table  # noqa: E402

N = 1_000_000


def main() -> None:
    rng = np.random.default_rng(0)
    t = rng.random(N)
    vr = rng.random(N) * 3.0
    for name in ("calibrated", "boulic1990"):
        table = load_table(name)
        runs = []
        for _ in range(7):
            start = time.perf_counter()
            out = evaluate(table, t, vr)
            runs.append(time.perf_counter() - start)
        assert out["knee_flexion"].shape == (N, 2)
        print(
            f"trajectories {name}: 1e6 (VR, t%) samples, all {len(out)} trajectories "
            f"(both sides): cold {runs[0]:.3f} s, best {min(runs):.3f} s, "
            f"median {statistics.median(runs):.3f} s  [target < 1 s]"
        )


if __name__ == "__main__":
    main()
