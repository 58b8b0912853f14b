"""Run the benchmarks under bench/ and write their printed figures into docs/benchmarks.md
(generated, not typed: rerun after a change that touches speed or contact).

``python scripts/make_benchmarks.py`` runs every bench; ``python scripts/make_benchmarks.py
bench_crowd.py bench_ik.py`` runs only those and keeps every other section of the file as it
is (the sections written by hand, such as the suite's time, are always kept). Each generated
section says when and on which commit it was run, and the load average at its start: the
machine is shared, so a figure is that moment's."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = ROOT / "docs" / "benchmarks.md"
BENCHES = (
    ("bench_trajectories.py", "Trajectories: 1 million (VR, t%) samples (issue 2: < 1 s)"),
    ("bench_walker.py", "Walker: mean speed, VR ramp, clip time, crowds (issue 3)"),
    ("bench_export_bvh.py", "BVH export of 10 minutes at 60 fps (issue 3: < 5 s)"),
    ("bench_export_gltf.py", "glTF export of 10 minutes at 60 fps"),
    ("bench_contact.py", "Foot contact and smoothness of the correction (issues 4 and 10)"),
    ("bench_ik.py", "The compiled IK solve and the corrected clip's cost (issues 10 and 12)"),
    ("bench_crowd.py", "Crowds and one Walker's step (issue 12; docs/performance.md)"),
)
HEAD = ("# Benchmarks\n\nWritten by `scripts/make_benchmarks.py` ({machine}, {cores} cores, "
        "Python {python}). Each generated section is the bench's own output, verbatim, with "
        "the day, the commit and the load average of its run; sections can be run again one by "
        "one, so their days differ.\n")


def sections(text: str) -> tuple[str, dict[str, str]]:
    """The file's text before its first ``## `` heading, and each section's text by title."""
    head, *rest = ("\n" + text).split("\n## ")
    return head.strip("\n"), {part.split("\n", 1)[0]: "## " + part.rstrip("\n") + "\n"
                              for part in rest}


def commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run(script: str, title: str) -> str:
    """One bench's section: its title, command, the run's day, commit and load, its output."""
    load = os.getloadavg()[0]
    print(f"running {script} ...", flush=True)
    out = subprocess.run([sys.executable, str(ROOT / "bench" / script)], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return (f"## {title}\n\n`python bench/{script}` (run on {datetime.date.today()}, commit "
            f"{commit()}, load average {load:.1f} at its start)\n\n```\n{out.rstrip()}\n```\n")


def main(argv: list[str]) -> None:
    names = {script for script, _ in BENCHES}
    unknown = [a for a in argv if a not in names]
    if unknown:
        sys.exit(f"make_benchmarks: unknown bench {', '.join(unknown)}; one of "
                 f"{', '.join(sorted(names))}")
    chosen = set(argv) or names
    _, old = sections(TARGET.read_text()) if TARGET.exists() else ("", {})
    new = {title: run(script, title) for script, title in BENCHES if script in chosen}
    ordered = [title for _, title in BENCHES]
    # the benches' sections in their order, then every other section as it was
    body = [new.get(t) or old.get(t, "") for t in ordered] + [
        text for t, text in old.items() if t not in ordered]
    head = HEAD.format(machine=platform.machine(), cores=os.cpu_count(),
                       python=platform.python_version())
    tmp = TARGET.with_suffix(".md.part")
    tmp.write_text("\n".join([head, *[b for b in body if b]]))
    tmp.replace(TARGET)
    print(TARGET)


if __name__ == "__main__":
    main(sys.argv[1:])
