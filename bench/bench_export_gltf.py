"""Time the .glb export of a 10-minute, 60 fps clip (36 000 frames).

Run: .venv/bin/python bench/bench_export_gltf.py [--minutes M] [--fps F]
Prints the seconds spent computing the clip and writing the file, and the file size. A one-second
clip and its file come first, so that the figures are the export's own and not the process's
first call (numba loading the cached kernels), which is printed beside them."""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from freewalk.io.gltf import write_glb
from freewalk.walking.clip import walk_clip
from freewalk.walking.schedule import Schedule


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--fps", type=float, default=60.0)
    args = ap.parse_args()
    w0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        write_glb(walk_clip(1.0, args.fps, vr=Schedule.constant(1.4)), Path(tmp) / "warm.glb")
    warm = time.perf_counter() - w0
    t0 = time.perf_counter()
    motion = walk_clip(60.0 * args.minutes, args.fps, vr=Schedule.constant(1.4))
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = write_glb(motion, Path(tmp) / "bench.glb")
        t2 = time.perf_counter()
        size = out.stat().st_size
    print(f"glb export: {motion.frames} frames ({args.minutes:g} min at {args.fps:g} fps): "
          f"clip {t1 - t0:.2f} s, write_glb {t2 - t1:.2f} s, "
          f"{size / 1e6:.1f} MB ({size / motion.frames:.0f} bytes/frame); the warm-up's 1 s clip "
          f"and file, the process's first: {warm:.2f} s")


if __name__ == "__main__":
    main()
