"""Issue 12: the corrected step's tail, the legs put on the skeleton after the solve (5.2).

Times, on one thread and the process's CPU time, best of ``--repeat`` alternated runs at
each size (``--rows``, default 10,000 rows: a crowd of 10,000's step), two ways to the same
bits:

* ``passes``: the kernels' passes one after the other, as a corrected step made them before
  issue 12's fused pass: the legs' local rotations from q (``set_legs``), the leg chain's
  forward kinematics update, the sites of the result, then the sites and the joints placed
  (``placed`` twice);
* ``fused``: :func:`freewalk.walking.pipeline._legs_again`, one pass over the rows
  (:func:`freewalk.model.pose_kernel.corrected_rows`), given the cosines and sines of the
  legs' angles (a step's solve computes them in its last forward kinematics and hands them
  on: their stores are the solve's, not timed here).

The inputs are a pose of random leg angles within the joints' limits (inversion included)
on random pelvis orientations. Each run checks that both give the same bits.

Usage: ``python bench/bench_corrected_legs.py [--rows N ...] [--repeat K]``.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np

from freewalk import threads
from freewalk.checks import FloatArray
from freewalk.model.pose import set_legs
from freewalk.model.rotations import axis_rotation
from freewalk.model.skeleton import forward_kinematics, placed, site_positions
from freewalk.walking import pipeline
from freewalk.walking.ik import LIMITS_DEG
from freewalk.walking.predict import UNIT_SKELETON

Arrays = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
               FloatArray]
SIGNS = np.array([[-1.0, -1.0, 1.0, 1.0, -1.0, -1.0, -1.0],
                  [1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0]])
"""The sign of each leg angle as its rotation takes it (-s add, -flex, s rot, knee, -ankle,
-toe, -s inversion; s = +1 left, -1 right)."""


def inputs(n: int, seed: int = 0) -> Arrays:
    """q (n, 2, 7), local (n, 21, 3, 3), rel (n, 21, 3), world (n, 21, 3, 3), root (n, 3),
    heights (n,) and the cosines and sines of q's angles (n, 2, 7, 2), the C library's."""
    rng = np.random.default_rng(seed)
    lim = np.radians(LIMITS_DEG)
    q = rng.uniform(lim[:, 0], lim[:, 1], size=(n, 2, 7))
    local = np.broadcast_to(np.eye(3), (n, 21, 3, 3)).copy()
    local[:, 0] = axis_rotation(2, rng.uniform(-np.pi, np.pi, n)) @ axis_rotation(
        0, rng.uniform(-0.1, 0.1, n))
    set_legs(local, rng.uniform(lim[:, 0], lim[:, 1], size=(n, 2, 7)))
    rel, world = forward_kinematics(UNIT_SKELETON, local, np.zeros(3))
    root = rng.uniform(-50.0, 50.0, (n, 3))
    heights = rng.uniform(1.5, 1.95, n)
    angles = (q * SIGNS).tolist()
    trig = np.array([[[(math.cos(a), math.sin(a)) for a in leg] for leg in row]
                     for row in angles])
    return q, local, rel, world, root, heights, trig


def passes(q: FloatArray, local: FloatArray, rel: FloatArray, world: FloatArray,
           root: FloatArray, heights: FloatArray, trig: FloatArray
           ) -> tuple[FloatArray, FloatArray]:
    """The passes one after the other (the module docstring; ``trig`` unused)."""
    set_legs(local, q)
    forward_kinematics(UNIT_SKELETON, local, np.zeros(3), (rel, world, pipeline._LEG_CHAIN_ROWS))
    sites = placed(site_positions(UNIT_SKELETON, rel, world), root, heights)
    return sites, placed(rel, root, heights)


def fused(q: FloatArray, local: FloatArray, rel: FloatArray, world: FloatArray,
          root: FloatArray, heights: FloatArray, trig: FloatArray
          ) -> tuple[FloatArray, FloatArray]:
    """The one pass (:func:`freewalk.walking.pipeline._legs_again`)."""
    sites = np.empty((*rel.shape[:-2], 8, 3))
    positions = np.empty(rel.shape)
    pipeline._legs_again(q, trig, local, rel, world, root, heights, sites, positions)
    return sites, positions


def timed(f: Callable[..., tuple[FloatArray, FloatArray]], args: Arrays, loops: int
          ) -> float:
    """Milliseconds per call of ``f`` (CPU time, the mean of ``loops`` calls)."""
    t = time.process_time()
    for _ in range(loops):
        f(*args)
    return (time.process_time() - t) / loops * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="+", default=[10_000])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    threads.set_threads(1)
    for n in args.rows:
        a, b = inputs(n), inputs(n)
        one, two = passes(*a), fused(*b)
        assert all(np.array_equal(x, y) for x, y in zip(a + one, b + two, strict=True))
        loops = max(1, 200_000 // n)
        best = {"passes": np.inf, "fused": np.inf}
        for _ in range(args.repeat):
            best["passes"] = min(best["passes"], timed(passes, a, loops))
            best["fused"] = min(best["fused"], timed(fused, b, loops))
        print(f"rows {n:>7,}: passes {best['passes']:.3f} ms, fused {best['fused']:.3f} ms "
              f"({best['passes'] / best['fused']:.2f}x), same bits")


if __name__ == "__main__":
    main()
