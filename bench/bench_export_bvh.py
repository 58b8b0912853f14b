"""Time the BVH export of a 10-minute clip at 60 fps (36000 frames).

Usage: python bench/bench_export_bvh.py [--minutes M] [--fps F] [--repeat N] [-o OUT.bvh]

Prints the clip generation time and, separately, the time of ``write_bvh`` (Euler angles,
formatting and writing, best of N runs) and the file size. The target is under 5 s.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from freewalk.io.bvh import write_bvh
from freewalk.walking.clip import walk_clip
from freewalk.walking.schedule import Schedule


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("-o", "--output", type=Path, default=None,
                    help="where to write (default: a temporary folder, removed afterwards)")
    args = ap.parse_args()

    for constraint in (0, 3):
        start = time.perf_counter()
        motion = walk_clip(60.0 * args.minutes, args.fps, vr=Schedule.constant(1.4),
                           constraint=constraint)
        clip_s = time.perf_counter() - start
        print(f"clip: {motion.frames} frames ({args.minutes:g} min at {args.fps:g} fps) "
              f"generated in {clip_s:.3f} s with constraint {constraint}"
              + (" (no correction)" if constraint == 0 else " (planted feet, the default)"))

    with tempfile.TemporaryDirectory() as tmp:
        out = args.output if args.output is not None else Path(tmp) / "bench.bvh"
        times = []
        for _ in range(max(1, args.repeat)):
            start = time.perf_counter()
            write_bvh(motion, out)
            times.append(time.perf_counter() - start)
        size = out.stat().st_size
    print(f"write_bvh: {min(times):.3f} s best of {len(times)} "
          f"(runs: {', '.join(f'{t:.3f}' for t in times)}), "
          f"{size / 1e6:.1f} MB, {motion.frames / min(times):,.0f} frames/s")


if __name__ == "__main__":
    main()
