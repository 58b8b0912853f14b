"""Draw a stick figure of each shipped style (side and front views at four moments of a cycle)
into docs/images/style_<name>.png."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from freewalk.model.personify import BUILTIN_STYLES, load_style  # noqa: E402
from freewalk.model.skeleton import PARENTS  # noqa: E402
from freewalk.walking.crowd import Walker  # noqa: E402

OUT = Path(__file__).resolve().parents[1] / "docs" / "images"


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name in BUILTIN_STYLES:
        style = load_style(name)
        w = Walker(style=style, response=0.0)
        for _ in range(120):  # settle into the gait
            w.step(1 / 60)
        dc = float(w.state.gait.dc[0])
        poses = []
        for _quarter in range(4):
            for _ in range(max(1, int(round(dc / 4 * 60)))):
                p = w.step(1 / 60)
            poses.append(p.positions)
        fig, axes = plt.subplots(1, 2, figsize=(9, 4.2), gridspec_kw={"width_ratios": [3, 1]})
        for k, pos in enumerate(poses):
            pos = pos - np.array([pos[0, 0], pos[0, 1], 0.0])
            for ax, (a, b), shift in ((axes[0], (0, 2), 0.9 * k), (axes[1], (1, 2), 0.0)):
                for j, parent in enumerate(PARENTS):
                    if parent >= 0:
                        left = "Left" in _name(j)
                        ax.plot([pos[parent, a] + shift, pos[j, a] + shift],
                                [pos[parent, b], pos[j, b]],
                                color="#c0392b" if left else "#2c3e50", lw=2.2,
                                alpha=1.0 if ax is axes[0] or k == 0 else 0.25)
        for ax, title in ((axes[0], "side, four moments of a cycle"), (axes[1], "front")):
            ax.axhline(0.0, color="0.5", lw=1)
            ax.set_aspect("equal")
            ax.set_title(title, fontsize=9)
            ax.set_xticks([])
            ax.set_ylim(-0.05, 1.9)
        fig.suptitle(f"style '{name}' (VR {float(w.state.gait.vr[0]):.2f}): {style.description}",
                     fontsize=8, wrap=True)
        fig.savefig(OUT / f"style_{name}.png", dpi=80)
        plt.close(fig)
        print(OUT / f"style_{name}.png")


def _name(j: int) -> str:
    from freewalk.model.skeleton import JOINTS

    return JOINTS[j]


if __name__ == "__main__":
    main()
