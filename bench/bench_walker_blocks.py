"""One Walker's step (issue 12: mean under 150 us at constraint 0, 1 ms at constraint 3), timed
in blocks of CPU time so that a busy machine's interruptions fall in a few blocks and the best
and median block show the step's own cost: a ``Walker(vr=1.4)`` warmed by 100 steps, 15
blocks, one compiled thread.

    python bench/bench_walker_blocks.py [--constraint C] [--steps N] [--label TEXT]

Run it alternately on two trees (``PYTHONPATH=TREE/src``) to compare them on a shared machine.
"""

from __future__ import annotations

import argparse
import time

from freewalk import threads
from freewalk.walking.crowd import Walker

BLOCKS = 15


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--constraint", type=int, default=0, choices=range(6))
    ap.add_argument("--steps", type=int, default=500, help="steps a block (default 500)")
    ap.add_argument("--label", default="", help="printed first (e.g. the tree's name)")
    args = ap.parse_args()
    if args.steps < 1:
        ap.error(f"--steps must be at least 1, got {args.steps}")
    threads.set_threads(1)
    w = Walker(vr=1.4, constraint=args.constraint)
    for _ in range(100):
        w.step(1 / 60)
    blocks = []
    for _ in range(BLOCKS):
        t0 = time.process_time()
        for _ in range(args.steps):
            w.step(1 / 60)
        blocks.append((time.process_time() - t0) / args.steps)
    blocks.sort()
    print(f"{args.label} walker step constraint {args.constraint}: best block "
          f"{1e6 * blocks[0]:.1f} us, median {1e6 * blocks[BLOCKS // 2]:.1f} us "
          f"({BLOCKS} blocks of {args.steps} steps, CPU time, one thread)".strip())


if __name__ == "__main__":
    main()
