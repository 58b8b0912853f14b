"""Gait-report figures: the model's curves over the cycle on the measured normal band, like a
clinical gait report (mean +- 1 SD of the nearest Schwartz 2008 speed group)."""

from __future__ import annotations

from pathlib import Path

from freewalk.fitting.clinical import clinical_cycle
from freewalk.fitting.measured import nearest_group, schwartz_curves
from freewalk.io.atomic import atomic_output
from freewalk.model.trajectories import ControlTable

PANELS = (
    ("pelvis_tilt", "pelvis_tilt", "Pelvic tilt", "post / ant"),
    ("pelvis_obliquity", "pelvis_obliquity", "Pelvic obliquity", "down / up"),
    ("pelvis_rotation", "pelvis_rotation", "Pelvic rotation", "ext / int"),
    ("hip_flexion", "hip_flexion", "Hip flexion", "ext / flex"),
    ("knee_flexion", "knee_flexion", "Knee flexion", "ext / flex"),
    ("ankle_dorsiflexion", "ankle_dorsiflexion", "Ankle dorsiflexion", "plan / dors"),
    ("foot_progression", "foot_progression", "Foot progression", "ext / int"),
    ("thorax_rotation", "trunk_rotation", "Thorax rotation", "back / fwd"),
    ("shoulder_flexion", None, "Shoulder flexion", "ext / flex"),
    ("elbow_flexion", None, "Elbow flexion", "ext / flex"),
)
"""(model column, measured angle or None, title, sign legend)."""


def gait_report(
    tables: list[ControlTable], vr: float, output: str | Path, height: float = 1.75
) -> Path:
    """Draw the report for one or more tables at ``vr`` and write it (PNG, atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    group = nearest_group(vr, height)
    data = schwartz_curves()[group]
    cycles = [clinical_cycle(t, vr, height, points=101) for t in tables]
    fig, axes = plt.subplots(2, 5, figsize=(17, 7), constrained_layout=True)
    colours = ["#c0392b", "#2c3e50", "#16a085"]
    for ax, (column, measured, title, legend) in zip(axes.ravel(), PANELS, strict=True):
        if measured is not None and measured in data.angles:
            mean, sd = data.angles[measured]
            pct = 100.0 * data.cycle
            ax.fill_between(pct, mean - sd, mean + sd, color="0.82", label=f"{group} +-1 SD")
            ax.plot(pct, mean, color="0.55", lw=1, ls="--")
        for k, (table, cyc) in enumerate(zip(tables, cycles, strict=True)):
            ax.plot(100.0 * cyc["cycle"], cyc[column], color=colours[k % 3], lw=2,
                    label=table.name)
        stance = 100.0 * float(tables[0].laws.stance_fraction(tables[0].laws.fc(vr)))
        ax.axvline(stance, color="0.3", lw=0.8)
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_title(title)
        ax.set_xlim(0, 100)
        ax.set_xlabel("% gait cycle")
        ax.set_ylabel(f"deg ({legend})")
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(
        f"freewalk gait report: VR = {vr:.2f} (H = {height:.2f} m); band: Schwartz 2008 "
        f"'{group}' group; vertical line: foot off"
    )
    out = Path(output)
    with atomic_output(out) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    return out
