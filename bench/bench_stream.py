"""Streaming exports: wall time and peak resident memory of ``freewalk walk`` against the
clip's duration, per format.

Each case runs ``freewalk walk --duration D --constraint C -o walk.FORMAT`` in a subprocess
and reads its peak resident set (``ru_maxrss`` from ``os.wait4``, the child's own), then
checks that the file is whole (frame count, read back). A clip is computed and written chunk
by chunk, so the peak should not grow with D.

    python bench/bench_stream.py                 # 60, 600, 3600 s, every format, constraint 0,
                                                 # and 600 s with planted feet (constraint 3)
    python bench/bench_stream.py --quick         # 60 and 600 s
    python bench/bench_stream.py --day bvh       # also the issue's figure: 86400 s to .bvh
    python bench/bench_stream.py --day bvh --day-constraint 3
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

import numpy as np
import pygltflib

FORMATS = ("bvh", "csv", "npz", "glb")
FPS = 60


def freewalk() -> list[str]:
    exe = Path(sys.executable).with_name("freewalk")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "freewalk.cli"]


def run(duration: float, fmt: str, constraint: int, folder: Path) -> dict[str, object]:
    out = folder / f"walk.{fmt}"
    cmd = [*freewalk(), "walk", "--duration", f"{duration:g}", "--constraint", str(constraint),
           "-o", str(out)]
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    err = proc.stderr.read().decode() if proc.stderr else ""
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {err.strip().splitlines()[-1:]}")
    frames = round(duration * FPS)
    ok = check(out, fmt, frames)
    size = out.stat().st_size
    out.unlink()
    return {"wall": wall, "rss_mb": usage.ru_maxrss / 1024, "file_mb": size / 1e6,
            "frames": frames, "valid": ok}


def check(path: Path, fmt: str, frames: int) -> str:
    """Whether the file holds ``frames`` whole frames, read back without freewalk."""
    if fmt == "bvh":
        with path.open() as fh:
            for line in fh:
                if line.startswith("Frames:"):
                    declared = int(line.split()[1])
                    next(fh)
                    break
            rows = [len(r.split()) for r in fh]
        good = declared == frames == len(rows) and set(rows) == {3 + 3 * 21}
    elif fmt == "csv":
        with path.open() as fh:
            lines = sum(1 for _ in fh)
        good = lines == 1 + 21 * frames
    elif fmt == "npz":
        with np.load(path) as z:
            pos = z["positions"]
            good = pos.shape == (frames, 21, 3) and z["times"].shape == (frames,)
            good = good and bool(np.isfinite(pos[-1000:]).all())
        with zipfile.ZipFile(path) as zf:
            good = good and zf.testzip() is None
    else:
        doc = pygltflib.GLTF2.load_binary(str(path))
        counts = {doc.accessors[s.output].count for s in doc.animations[0].samplers}
        good = counts == {frames} and doc.buffers[0].byteLength == len(doc.binary_blob())
    return "valid" if good else "INVALID"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if "model name" in line)
    except (OSError, StopIteration):
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="60 and 600 s only")
    ap.add_argument("--formats", default=",".join(FORMATS))
    ap.add_argument("--day", choices=FORMATS, help="also run 86400 s to this format")
    ap.add_argument("--day-constraint", type=int, default=0)
    args = ap.parse_args()
    durations = (60.0, 600.0) if args.quick else (60.0, 600.0, 3600.0)
    cases = [(d, f, 0) for f in args.formats.split(",") for d in durations]
    cases += [(600.0, "bvh", 3)]
    if not args.quick:
        cases += [(3600.0, "bvh", 3)]
    if args.day:
        cases.append((86400.0, args.day, args.day_constraint))
    print(f"# {machine()}; {FPS} fps")
    print(f"{'format':>6} {'duration s':>10} {'constraint':>10} {'frames':>9} {'wall s':>8} "
          f"{'peak RSS MB':>11} {'file MB':>8}  file")
    with tempfile.TemporaryDirectory(dir=".") as tmp:
        for duration, fmt, constraint in cases:
            r = run(duration, fmt, constraint, Path(tmp))
            print(f"{fmt:>6} {duration:>10g} {constraint:>10} {r['frames']:>9} "
                  f"{r['wall']:>8.1f} {r['rss_mb']:>11.0f} {r['file_mb']:>8.1f}  {r['valid']}",
                  flush=True)


if __name__ == "__main__":
    main()
