"""docs/images/crowd_throughput.png: walker-frames per second against the crowd size n, before
and after the compiled prediction, the compiled kernels on one thread and on two, and after
session 10 on one thread, constraint 0 and 3, with issue 12's targets.

The figures are the bench's own output (``python bench/bench_crowd.py``) as docs/performance.md
quotes it: the ``crowd n=`` lines of its fenced blocks under the headings of :data:`RUNS`.

Usage: ``python scripts/make_performance_plot.py [docs/performance.md] [out.png]``.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
LINE = re.compile(r"crowd n=\s*([\d,]+) constraint (\d):\s+([\d,]+) walker-frames/s")
TARGETS = {0: 2_000_000, 3: 300_000}
RUNS = (("Before", ":", "o"), ("After", "--", "o"), ("One thread", "-", "o"),
        ("Two threads", "-.", "o"), ("Session 10, one thread", "-", "s"),
        ("Session 11, one thread", "-", "^"))
"""The document's headings whose bench blocks are drawn, each one's line style and marker."""


def runs(text: str) -> dict[str, dict[int, list[tuple[int, float]]]]:
    """{heading of :data:`RUNS`: {constraint: [(n, walker-frames/s), ...]}} from the
    document."""
    out: dict[str, dict[int, list[tuple[int, float]]]] = {}
    for part in re.split(r"^#+ ", text, flags=re.M):
        title = part.split("\n", 1)[0].strip()
        key = next((k for k, _, _ in RUNS if title.startswith(k)), None)
        if key is None or key in out:
            continue
        found: dict[int, list[tuple[int, float]]] = {}
        for m in LINE.finditer(part):
            n, c, rate = int(m[1].replace(",", "")), int(m[2]), float(m[3].replace(",", ""))
            found.setdefault(c, []).append((n, rate))
        if found:
            out[key] = found
    return out


def main() -> None:
    doc = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "performance.md"
    png = Path(sys.argv[2]) if len(sys.argv) > 2 else ROOT / "docs" / "images" / (
        "crowd_throughput.png")
    data = runs(doc.read_text())
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=110)
    colours = {0: "tab:blue", 3: "tab:orange"}
    for key, style, marker in RUNS:
        for c, points in sorted(data.get(key, {}).items()):
            n, rate = zip(*sorted(points), strict=True)
            ax.plot(n, rate, style, marker=marker, color=colours[c],
                    label=f"{key.lower()}, constraint {c}")
    for c, target in TARGETS.items():
        ax.axhline(target, color=colours[c], lw=0.8, ls="--")
        ax.annotate(f"target, constraint {c} (n = 10,000)", (1.2, target), fontsize=8,
                    color=colours[c], va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("walkers in the crowd, n")
    ax.set_ylabel("walker-frames per second (60 Hz steps)")
    ax.set_title("Crowd throughput, one process on a shared 2-core machine")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
