"""Time the BVH export of a 10-minute clip at 60 fps (36000 frames).

Usage: python bench/bench_export_bvh.py [--minutes M] [--fps F] [--repeat N] [-o OUT.bvh] [--csv]

Prints the clip generation time and, separately, the time of ``write_bvh`` (Euler angles,
formatting and writing, best of N runs) and the file size (issue 3's target: under 5 s), then
the writer's parts, each best of N on the same frames in blocks of ``CHUNK_FRAMES``: the
change of basis and Euler angles (``AngleStream``), the text by the compiled formatter
(``format_rows``) and, for comparison, the same text by Python's ``%`` (the writer's way
before session 8; the two are checked equal). ``--csv`` also times ``write_csv`` of the clip.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import numpy.typing as npt

from freewalk.io.bvh import CHUNK_FRAMES, AngleStream, _depth_first, _file_rotations, write_bvh
from freewalk.io.fixed_text import format_rows
from freewalk.io.tables import write_csv
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.schedule import Schedule


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("-o", "--output", type=Path, default=None,
                    help="where to write (default: a temporary folder, removed afterwards)")
    ap.add_argument("--csv", action="store_true", help="also time write_csv of the clip")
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
    _parts(motion, args.repeat)
    if args.csv:
        with tempfile.TemporaryDirectory() as tmp:
            times = []
            for _ in range(max(1, args.repeat)):
                start = time.perf_counter()
                write_csv(motion, Path(tmp) / "bench.csv")
                times.append(time.perf_counter() - start)
            size = (Path(tmp) / "bench.csv").stat().st_size
        print(f"write_csv: {min(times):.3f} s best of {len(times)}, {size / 1e6:.1f} MB")


def _best(f: Callable[[], object], repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - start)
    return best, out


def _parts(motion: Motion, repeat: int) -> None:
    """The writer's parts on the clip's frames, block by block as write_bvh takes them."""
    ix = np.asarray(_depth_first(tuple(motion.skeleton.parents)))
    local, frames = motion.pose.local, motion.frames
    blocks = range(0, frames, CHUNK_FRAMES)

    def angles() -> list[npt.NDArray[np.float64]]:
        stream = AngleStream()
        return [stream.feed(_file_rotations(local[k:k + CHUNK_FRAMES], ix),
                            final=k + CHUNK_FRAMES >= frames)[0].reshape(-1, 3 * len(ix))
                for k in blocks]

    t_angles, rows = _best(angles, repeat)
    assert isinstance(rows, list)
    root = motion.pose.positions[:, ix[0]]
    values = [np.concatenate([root[k:k + CHUNK_FRAMES], r], axis=1) + 0.0
              for k, r in zip(blocks, rows, strict=True)]
    t_fmt, text = _best(lambda: [format_rows(v) for v in values], repeat)
    row = " ".join(["%.6f"] * values[0].shape[1]) + "\n"
    t_py, py_text = _best(lambda: [(row * v.shape[0]) % tuple(v.ravel().tolist())
                                   for v in values], repeat)
    assert text == py_text, "the compiled formatter differs from Python's %.6f"
    count = sum(v.size for v in values)
    print(f"  of which: change of basis and Euler angles (AngleStream) {t_angles:.3f} s; "
          f"text of {count:,} numbers by format_rows {t_fmt:.3f} s "
          f"(by Python's %.6f {t_py:.3f} s, the same characters)")


if __name__ == "__main__":
    main()
