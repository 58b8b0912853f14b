"""Time the whole command ``freewalk walk --duration 600 --fps 60 -o x.bvh`` (issue 12's
"10 minutes at 60 fps with planted feet, to BVH: under 1.5 s"), process start to exit.

Usage: python bench/bench_bvh_command.py [--rounds N] [--threads 1,2] [--before SRC_DIR]
       [--duration S] [--fps F] [--bytecode cached|source] [--terminal]

Each round runs the command once per thread count (``FREEWALK_THREADS``) under
``/usr/bin/time`` (wall, user, system seconds and the peak resident set), with this tree's
``src`` and, with ``--before``, another tree's ``src`` (a worktree of main, with its own
numba cache) right after it, so that both see the same load. A first unrecorded run of each
warms the numba caches. Prints one line per run, then the best of each (tree, threads), the
load average before and after, and whether every file of a tree has the same md5 as the
first tree's (the bytes must not change).

``--bytecode``: ``cached`` (the default) runs the command as an installed package runs, its
modules' bytecode (``.pyc``) compiled once and read by every run after: the child's
``PYTHONDONTWRITEBYTECODE`` is dropped and ``PYTHONPYCACHEPREFIX`` points at a folder of
this bench's own per tree (the trees' sources and their numba caches are left as they are).
``source`` keeps the caller's environment: with ``PYTHONDONTWRITEBYTECODE`` set (as on this
project's machines) and no ``.pyc`` in a source tree, every run compiles freewalk's ~60
modules from source again (about 0.1 s, which an install never pays).

``--terminal``: the command's stderr is a pseudo-terminal (its output drained), so the
progress bar is drawn as at a user's terminal; without it stderr is a pipe, where freewalk
draws no bar and does not import rich. ``/usr/bin/time`` writes its figures to a file.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pty
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

HERE = Path(__file__).resolve().parents[1] / "src"


def _run(src: Path, threads: int, out: Path, duration: float, fps: float,
         pycache: Path | None = None, terminal: bool = False
         ) -> tuple[float, float, float, int]:
    env = {**os.environ, "PYTHONPATH": str(src), "FREEWALK_THREADS": str(threads)}
    if pycache is not None:  # --bytecode cached (module docstring)
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    times = out.with_suffix(".time")
    cmd = ["/usr/bin/time", "-o", str(times), "-f", "%e %U %S %M", sys.executable, "-m",
           "freewalk", "walk", "--duration", f"{duration:g}", "--fps", f"{fps:g}", "-o",
           str(out)]
    if terminal:  # --terminal: stderr on a pseudo-terminal, drained (rich's bar drawn)
        env.setdefault("TERM", "xterm")
        master, slave = pty.openpty()
        drain = threading.Thread(target=_drain, args=(master,))
        drain.start()
        r = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=slave, text=True,
                           check=False)
        os.close(slave)
        drain.join()
        os.close(master)
    else:
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if r.returncode != 0:
        raise SystemExit(f"{src}: the command failed: {(r.stderr or '').strip()[-500:]}")
    wall, user, system, rss = times.read_text().strip().splitlines()[-1].split()
    return float(wall), float(user), float(system), int(rss)


def _drain(fd: int) -> None:
    """Read a pseudo-terminal's output until its last writer has closed it."""
    while True:
        try:
            if not os.read(fd, 65536):
                return
        except OSError:  # (EIO: no writer left)
            return


def _load() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--threads", default="1,2", help="thread counts, comma-separated")
    ap.add_argument("--before", type=Path, default=None,
                    help="the src folder of a tree to compare with (e.g. a worktree of main)")
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--bytecode", choices=("cached", "source"), default="cached",
                    help="modules' bytecode cached as an install has it, or compiled from "
                         "source in every run (module docstring)")
    ap.add_argument("--terminal", action="store_true",
                    help="the command's stderr on a pseudo-terminal: the progress bar drawn, "
                         "as at a terminal (without it stderr is a pipe: no bar, no rich)")
    args = ap.parse_args()
    threads = [int(t) for t in args.threads.split(",")]
    trees = [("this", HERE)] + ([("before", args.before.resolve())] if args.before else [])
    results: dict[tuple[str, int], list[tuple[float, float, float, int]]] = {}
    digests: dict[str, set[str]] = {name: set() for name, _ in trees}
    print(f"load average before: {_load()}; bytecode: {args.bytecode}; stderr: "
          f"{'a terminal' if args.terminal else 'a pipe'}")
    with tempfile.TemporaryDirectory() as tmp:
        pycache = {name: Path(tmp) / f"pycache-{name}" if args.bytecode == "cached" else None
                   for name, _ in trees}
        for name, src in trees:  # warm the numba caches (and the bytecode), unrecorded
            for t in threads:
                _run(src, t, Path(tmp) / "warm.bvh", args.duration, args.fps, pycache[name],
                     args.terminal)
        for k in range(args.rounds):
            for t in threads:
                for name, src in trees:
                    out = Path(tmp) / f"{name}.bvh"
                    res = _run(src, t, out, args.duration, args.fps, pycache[name],
                               args.terminal)
                    digests[name].add(hashlib.md5(out.read_bytes()).hexdigest())
                    results.setdefault((name, t), []).append(res)
                    print(f"round {k + 1} {name:6s} threads {t}: wall {res[0]:.2f} s, user "
                          f"{res[1]:.2f} s, system {res[2]:.2f} s, {res[3] / 1024:.0f} MB")
    print(f"load average after: {_load()}")
    for (name, t), runs in results.items():
        wall = min(r[0] for r in runs)
        user = min(r[1] for r in runs)
        rss = max(r[3] for r in runs)
        print(f"best {name:6s} threads {t}: wall {wall:.2f} s, user {user:.2f} s, "
              f"peak {rss / 1024:.0f} MB ({len(runs)} runs)")
    first = digests[trees[0][0]]
    for name, found in digests.items():
        same = found == first and len(found) == 1
        verdict = "the same bytes in every run" if same else f"DIFFERENT bytes: {found}"
        print(f"{name}: {verdict} (md5 {', '.join(sorted(found))})")


if __name__ == "__main__":
    main()
