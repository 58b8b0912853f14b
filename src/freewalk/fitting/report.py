"""Gait-report figures: the model's curves over the cycle on the measured normal band, like a
clinical gait report (mean +- 1 SD of the nearest Schwartz 2008 speed group)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from freewalk.checks import FloatArray
from freewalk.fitting.clinical import CYCLE_POINTS, clinical_cycle
from freewalk.fitting.measured import (
    REFERENCE_HEIGHT,
    GaitCurves,
    nearest_group,
    schwartz_curves,
)
from freewalk.io.atomic import atomic_output
from freewalk.model.trajectories import ControlTable

PANELS: tuple[tuple[str, str | None, str, str], ...] = (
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


GRID = (2, 5)
"""Rows and columns of panels (one per entry of :data:`PANELS`)."""
FIGURE_SIZE_IN = (17, 7)
"""Figure width and height, inches: ten panels readable on a screen."""
DPI = 90
"""Resolution of the PNG, dots per inch (1530 x 630 pixels)."""
COLOURS = ("#c0392b", "#2c3e50", "#16a085")
"""Line colours of the compared tables, in turn."""


def gait_report(
    tables: list[ControlTable], vr: float, output: str | Path, height: float = REFERENCE_HEIGHT
) -> Path:
    """Draw the report for one or more tables at ``vr`` and write it (PNG, atomically)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    group = nearest_group(vr, height)
    data = schwartz_curves()[group]
    cycles = [clinical_cycle(t, vr, height, points=CYCLE_POINTS) for t in tables]
    fig, axes = plt.subplots(*GRID, figsize=FIGURE_SIZE_IN, constrained_layout=True)
    stance = 100.0 * float(tables[0].laws.stance_fraction(tables[0].laws.fc(vr)))
    for ax, panel in zip(axes.ravel(), PANELS, strict=True):
        _panel(ax, panel, data, tables, cycles, stance)
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(
        f"freewalk gait report: VR = {vr:.2f} (H = {height:.2f} m); band: Schwartz 2008 "
        f"'{data.group}' group; vertical line: foot off"
    )
    out = Path(output)
    with atomic_output(out) as tmp:
        fig.savefig(tmp, dpi=DPI, format="png")
    plt.close(fig)
    return out


def _panel(ax: Any, panel: tuple[str, str | None, str, str], data: GaitCurves,
           tables: list[ControlTable], cycles: list[dict[str, FloatArray]], stance: float
           ) -> None:
    """One panel: the measured band (mean +- 1 SD) where the data has the angle, each
    table's curve, the foot-off line at ``stance`` (% of the cycle)."""
    column, measured, title, legend = panel
    if measured is not None and measured in data.angles:
        mean, sd = data.angles[measured]
        pct = 100.0 * data.cycle
        ax.fill_between(pct, mean - sd, mean + sd, color="0.82", label=f"{data.group} +-1 SD")
        ax.plot(pct, mean, color="0.55", lw=1, ls="--")
    for k, (table, cyc) in enumerate(zip(tables, cycles, strict=True)):
        ax.plot(100.0 * cyc["cycle"], cyc[column], color=COLOURS[k % len(COLOURS)], lw=2,
                label=table.name)
    ax.axvline(stance, color="0.3", lw=0.8)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_title(title)
    ax.set_xlim(0, 100)
    ax.set_xlabel("% gait cycle")
    ax.set_ylabel(f"deg ({legend})")
