"""Draw docs/images/correction_smooth.png: over two strides of the default gait at VR 1.4 on
a line, the left toe's height, horizontal speed and acceleration, and the left knee angle's
rate, corrected (constraint 3) against the coach (constraint 0).

``--save FILE.npz`` writes the curves of the installed freewalk instead of drawing;
``--before FILE.npz`` overlays curves saved so by another version (for the figure in
docs/correction.md: the planned correction before its smoothing round, commit 66d1e07), named
in the legend by ``--before-label TEXT``."""

from __future__ import annotations

import sys

import numpy as np
import numpy.typing as npt

from freewalk.model.skeleton import JOINT_INDEX
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.metrics import _leg_angles
from freewalk.walking.schedule import parse_schedule

FPS = 60
START, STRIDES = 2.0, 2


def curves(m: Motion, legs: npt.NDArray[np.float64] | None = None
           ) -> dict[str, npt.NDArray[np.float64]]:
    toe = m.positions[:, JOINT_INDEX["LeftToeBase"]]
    vel = np.gradient(toe, axis=0) * FPS
    acc = np.gradient(vel, axis=0) * FPS
    knee = np.degrees(_leg_angles(m)[:, 0, 3] if legs is None else legs[:, 0, 3])
    return {"t": m.times, "height": toe[:, 2] * 100.0,
            "speed": np.linalg.norm(vel[:, :2], axis=-1),
            "acc": np.linalg.norm(acc, axis=-1), "knee_rate": np.gradient(knee) * FPS,
            "contact": m.pose.contact[:, 0].astype(float)}


def main() -> None:
    kw = {"vr": parse_schedule(1.4)}
    m = walk_clip(6.0, FPS, constraint=3, **kw)  # type: ignore[arg-type]
    coach = walk_clip(6.0, FPS, constraint=0, **kw)  # type: ignore[arg-type]
    corr = curves(m)
    if "--save" in sys.argv:
        np.savez(sys.argv[sys.argv.index("--save") + 1], **corr)
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = curves(coach, coach.pose.coach)
    before = (dict(np.load(sys.argv[sys.argv.index("--before") + 1]))
              if "--before" in sys.argv else None)
    before_label = (sys.argv[sys.argv.index("--before-label") + 1]
                    if "--before-label" in sys.argv else "planned correction before smoothing")
    stride = 1.0 / float(m.pose.gait.fc[0])
    keep = (base["t"] >= START) & (base["t"] <= START + STRIDES * stride)
    rows = (("height", "toe height (cm)"), ("speed", "toe horizontal speed (m/s)"),
            ("acc", "toe acceleration (m/s²)"), ("knee_rate", "knee flexion rate (deg/s)"))
    fig, axes = plt.subplots(len(rows), 1, figsize=(9, 10), sharex=True)
    for ax, (key, label) in zip(axes, rows, strict=True):
        t = base["t"][keep]
        ax.plot(t, base[key][keep], color="tab:blue", lw=2.0, label="coach (constraint 0)")
        if before is not None:
            ax.plot(t, before[key][keep], color="tab:gray", lw=1.0,
                    label=before_label)
        ax.plot(t, corr[key][keep], color="tab:orange", lw=1.4,
                label="planned correction (constraint 3)")
        ax.fill_between(t, 0, 1, where=corr["contact"][keep] > 0, color="0.9",
                        transform=ax.get_xaxis_transform(), zorder=0)
        ax.set_ylabel(label)
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time (s); shaded: left foot in contact")
    fig.suptitle("Default gait, VR 1.4, line: left toe and knee over two strides")
    fig.tight_layout()
    fig.savefig("docs/images/correction_smooth.png", dpi=80)


if __name__ == "__main__":
    main()
