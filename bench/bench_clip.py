"""Clips side by side with another commit's tree (issue 12's clip targets, issue 10's cost).

Each case runs in a fresh subprocess per tree, with ``PYTHONPATH`` at that tree's ``src`` and
the kernels' threads set (``FREEWALK_THREADS`` and ``NUMBA_NUM_THREADS``; one by default, issue
12's "one core"), the trees alternated round by round; each figure is the best of the rounds
(wall time, with the process's CPU time beside it, and the ratios by both: on a machine
shared with other work the CPU time's are the steadier). Printed: the machine and its load, one line
per case and tree, and the ratios of this tree to the other.

* ``clip 10 s at 1000 Hz``: ``walk_clip(10, 1000, vr=1.4)`` without correction (constraint 0)
  and with it (constraint 3), after a warm-up clip (the kernels loaded). Issue 12: at least
  20x and 5x the speed of commit 8563f84. The line ``..., the first of its size`` is the
  uncorrected clip's first run in each process (its memory new to the process; the best of
  those runs).
* ``clip 60 s at 60 fps``: the same at 60 fps, and the corrected clip's cost over the
  uncorrected one's (issue 10: at most 1.5).
* ``--bvh``: ``freewalk walk --duration 600 --fps 60 -o walk.bvh`` (constraint 3, the default),
  the whole command's wall time from process start (issue 12: under 1.5 s).

    git worktree add /work/wt-clip-8563 8563f84        # once: the tree to compare with
    python bench/bench_clip.py --against /work/wt-clip-8563 --bvh
    python bench/bench_clip.py                          # this tree only
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

FIRST = ", the first of its size"
"""The first case's first run in its process (a clip's memory fresh from the kernel: no
earlier clip of its size freed whose memory the library or the C library could reuse)."""

CHILD = r"""
import json, sys, time
try:
    from freewalk.walking.clip import walk_clip
    from freewalk.walking.schedule import Schedule
except ImportError:  # (a tree from before the walking/ package: 8563f84)
    from freewalk.motion import walk_clip
    from freewalk.schedule import Schedule
cases = json.loads(sys.argv[1])
for constraint in (0, 3):  # loads numba and the kernels
    walk_clip(1.0, 1000, vr=Schedule.constant(1.4), constraint=constraint)
out = {}
for k in range(2):
    for name, duration, fps, constraint in cases:
        start, cpu = time.perf_counter(), time.process_time()
        walk_clip(duration, fps, vr=Schedule.constant(1.4), constraint=constraint)
        wall, cpu = time.perf_counter() - start, time.process_time() - cpu
        if name not in out or wall < out[name][0]:
            out[name] = (wall, cpu)
        if k == 0 and name == cases[0][0]:  # (no memory of a clip of its size freed yet)
            out[name + FIRST] = (wall, cpu)
print(json.dumps(out))
"""

CASES = (
    ("clip 10 s at 1000 Hz, constraint 0", 10.0, 1000.0, 0),
    ("clip 10 s at 1000 Hz, constraint 3", 10.0, 1000.0, 3),
    ("clip 60 s at 60 fps, constraint 0", 60.0, 60.0, 0),
    ("clip 60 s at 60 fps, constraint 3", 60.0, 60.0, 3),
)
TREES = "ABCDE"
BASE = "8563f84"
"""The commit issue 12's clip targets are measured against."""
BVH = "10 min at 60 fps to BVH, constraint 3 (whole command)"


def environment(tree: Path, threads: int) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree / "src")
    env["FREEWALK_THREADS"] = str(threads)
    env["NUMBA_NUM_THREADS"] = str(threads)
    return env


def clips(tree: Path, threads: int) -> dict[str, tuple[float, float]]:
    spec = json.dumps([list(c) for c in CASES])
    done = subprocess.run([sys.executable, "-c", f"FIRST = {FIRST!r}\n" + CHILD, spec],
                          env=environment(tree, threads),
                          capture_output=True, text=True, check=True)
    return {k: (float(v[0]), float(v[1])) for k, v in json.loads(done.stdout).items()}


def bvh(tree: Path, threads: int, folder: Path) -> tuple[float, float]:
    out = folder / "walk.bvh"
    start = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "freewalk.cli", "walk", "--duration", "600",
                             "--fps", "60", "-o", str(out)], env=environment(tree, threads),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        err = proc.stderr.read().decode() if proc.stderr else ""
        raise SystemExit(f"freewalk walk failed in {tree}: {err.strip()[-300:]}")
    with out.open() as fh:
        frames = next(int(line.split()[1]) for line in fh if line.startswith("Frames:"))
    if frames != 36000:
        raise SystemExit(f"{tree}: {frames} frames written, not 36000")
    out.unlink()
    return wall, usage.ru_utime + usage.ru_stime


def describe(tree: Path) -> str:
    head = subprocess.run(["git", "-C", str(tree), "log", "-1", "--format=%h"],
                          capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(tree), "status", "--porcelain", "--", "src"],
                           capture_output=True, text=True).stdout.strip()
    return f"{tree} ({head}{' + changes' if dirty else ''})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--against", type=Path, action="append", default=[],
                    help="another commit's tree (a git worktree); may be given again")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--bvh", action="store_true", help="also the 10-minute BVH command")
    args = ap.parse_args()
    trees = [HERE] + [t.resolve() for t in args.against]
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} logical "
          f"cores, {platform.system()} {platform.release()}; Python {platform.python_version()}"
          f"; threads {args.threads}; load average {os.getloadavg()[0]:.2f} at the start")
    for i, tree in enumerate(trees):
        print(f"tree {TREES[i]}: {describe(tree)}")
    best: dict[tuple[int, str], tuple[float, float]] = {}

    def keep(i: int, name: str, figure: tuple[float, float]) -> None:
        if (i, name) not in best or figure[0] < best[i, name][0]:
            best[i, name] = figure

    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            for i, tree in enumerate(trees):
                for name, figure in clips(tree, args.threads).items():
                    keep(i, name, figure)
                if args.bvh:
                    keep(i, BVH, bvh(tree, args.threads, Path(tmp)))
    names = [CASES[0][0], CASES[0][0] + FIRST] + [c[0] for c in CASES[1:]] + (
        [BVH] if args.bvh else [])
    for name in names:
        for i in range(len(trees)):
            wall, cpu = best[i, name]
            print(f"{name:60s} tree {TREES[i]}: {wall:7.3f} s (CPU {cpu:7.3f} s)")
        for i in range(1, len(trees)):
            print(f"{'':60s} A is {best[i, name][0] / best[0, name][0]:5.2f}x {TREES[i]}'s "
                  f"speed (CPU time: {best[i, name][1] / best[0, name][1]:5.2f}x)")
    for i in range(len(trees)):
        for fps in ("1000 Hz", "60 fps"):
            stem = f"clip {'10 s' if fps == '1000 Hz' else '60 s'} at {fps}, constraint"
            c3, c0 = best[i, f"{stem} 3"], best[i, f"{stem} 0"]
            print(f"tree {TREES[i]}: corrected clip's cost x at {fps}: {c3[0] / c0[0]:5.2f} "
                  f"(CPU time: {c3[1] / c0[1]:5.2f}) [issue 10: <= 1.5]")
    for i in range(1, len(trees)):
        if not describe(trees[i]).split("(")[-1].startswith(BASE):
            continue
        for c, want in ((0, 20.0), (3, 5.0)):
            name = f"clip 10 s at 1000 Hz, constraint {c}"
            gain = best[i, name][0] / best[0, name][0]
            print(f"issue 12, clip constraint {c}: {gain:5.2f}x tree "
                  f"{TREES[i]} (CPU time: {best[i, name][1] / best[0, name][1]:5.2f}x) "
                  f"[target >= {want:g}x] {'ok' if gain >= want else 'MISSED'}")
    if args.bvh:
        wall = best[0, BVH][0]
        print(f"issue 12, 10 min to BVH: {wall:.2f} s [target < 1.5 s] "
              f"{'ok' if wall < 1.5 else 'MISSED'}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
