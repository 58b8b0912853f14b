"""Compare a control-point table with measured gait curves (Schwartz et al. 2008 by default).

One implementation for the tests, ``scripts/make_validation.py`` (docs/validation.md) and
the fit's reports. The model's left-leg cycle in clinical conventions
(:mod:`freewalk.fitting.clinical`)
is sampled on the data's cycle grid at each speed group's VR (the model's relative velocity,
3.1) and compared by RMSE and Pearson correlation; the model's support fraction Ds% (3.3) is
compared with the measured foot-off fraction.

Targets (for the ``calibrated`` table): RMSE <= 3 deg for hip flexion, knee flexion and ankle
dorsiflexion (Appendix B curves) in every speed group, and the stance fraction within 0.02.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from freewalk.checks import FloatArray
from freewalk.fitting.clinical import clinical_cycle
from freewalk.fitting.measured import (
    NOISE_DEG,
    REFERENCE_HEIGHT,
    GaitCurves,
    group_vr,
    schwartz_curves,
    schwartz_spatiotemporal,
)
from freewalk.model.motor import free_gait
from freewalk.model.trajectories import ControlTable

TARGET_ANGLES = ("hip_flexion", "knee_flexion", "ankle_dorsiflexion")
"""Model columns with a target (the Appendix B leg curves)."""

INFO_ANGLES = (
    "pelvis_tilt",
    "pelvis_obliquity",
    "pelvis_rotation",
    "hip_adduction",
    "hip_rotation",
    "foot_progression",
    "thorax_rotation",
)
"""Model columns compared for information only."""

MEASURED_ANGLE = {"thorax_rotation": "trunk_rotation"}
"""Model column -> measured angle where the names differ (else the same name)."""

RMSE_TARGET_DEG = NOISE_DEG
"""Largest RMSE of a target curve in any group, degrees (the data's noise level)."""
STANCE_TARGET = 0.02
"""Largest |model - measured| stance fraction, of a cycle (the SD of the measured foot-off
fractions, 0.02 in four of the five groups)."""

FINE_POINTS = 1001
"""Samples of the model's cycle interpolated to a data grid that is not uniform (a step of
0.1 % of the cycle)."""
GRID_TOLERANCE = 1e-9
"""Largest difference, cycles, between a data grid and a uniform one taken as the same."""
CONSTANT_NORM = 1e-12
"""Product of the curves' squared norms, deg^4, below which one is constant (r is NaN)."""


@dataclass(frozen=True)
class CurveComparison:
    """One model column against one measured mean curve."""

    group: str
    vr: float
    column: str
    measured: str
    rmse: float
    r: float
    """Pearson correlation (NaN when a curve is constant)."""


@dataclass(frozen=True)
class StanceComparison:
    """The model's support fraction Ds% against the measured foot-off fraction."""

    group: str
    vr: float
    model: float
    measured: float

    @property
    def residual(self) -> float:
        return self.model - self.measured


def rmse(a: FloatArray, b: FloatArray) -> float:
    """Root-mean-square difference."""
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def pearson(a: FloatArray, b: FloatArray) -> float:
    """Pearson correlation coefficient, NaN if either curve is constant."""
    da = np.asarray(a) - np.mean(a)
    db = np.asarray(b) - np.mean(b)
    den = float(np.sqrt(np.dot(da, da) * np.dot(db, db)))
    return float(np.dot(da, db)) / den if den > CONSTANT_NORM else float("nan")


def model_cycle(
    table: ControlTable, vr: float, cycle: FloatArray, height: float = REFERENCE_HEIGHT
) -> dict[str, FloatArray]:
    """The model's clinical cycle (clinical.py) at ``vr`` sampled at the data's ``cycle``."""
    n = cycle.size
    if n >= 2 and np.allclose(cycle, np.linspace(0.0, 1.0, n), atol=GRID_TOLERANCE):
        return clinical_cycle(table, vr, height, points=n)
    fine = clinical_cycle(table, vr, height, points=FINE_POINTS)
    return {k: np.interp(cycle, fine["cycle"], v) for k, v in fine.items()}


def compare_curves(
    table: ControlTable,
    groups: Mapping[str, GaitCurves] | None = None,
    vrs: Mapping[str, float] | None = None,
    columns: Sequence[str] = TARGET_ANGLES + INFO_ANGLES,
    height: float = REFERENCE_HEIGHT,
) -> dict[str, dict[str, CurveComparison]]:
    """``group -> column -> comparison`` of ``table`` with measured curves.

    By default the shipped Schwartz 2008 groups at their VR for a body of ``height``
    (:func:`freewalk.fitting.measured.group_vr`). Columns whose measured angle a group lacks are
    skipped."""
    data = schwartz_curves() if groups is None else groups
    at = group_vr(height) if vrs is None else vrs
    out: dict[str, dict[str, CurveComparison]] = {}
    for g, curves in data.items():
        vr = float(at[g])
        cyc = model_cycle(table, vr, curves.cycle, height)
        out[g] = {}
        for col in columns:
            angle = MEASURED_ANGLE.get(col, col)
            if angle not in curves.angles:
                continue
            mean = curves.angles[angle][0]
            out[g][col] = CurveComparison(
                group=g, vr=vr, column=col, measured=angle,
                rmse=rmse(cyc[col], mean), r=pearson(cyc[col], mean),
            )
    return out


def compare_stance(
    table: ControlTable,
    measured: Mapping[str, float] | None = None,
    vrs: Mapping[str, float] | None = None,
    height: float = REFERENCE_HEIGHT,
) -> dict[str, StanceComparison]:
    """``group -> comparison`` of the model's Ds% (3.3, free gait at the group's VR) with the
    measured stance fraction (by default the shipped foot-off fractions)."""
    st = schwartz_spatiotemporal()["foot_off_fraction"] if measured is None else measured
    at = group_vr(height) if vrs is None else vrs
    return {
        g: StanceComparison(
            group=g, vr=float(at[g]),
            model=float(free_gait(float(at[g]), table.laws).stance_fraction),
            measured=float(s),
        )
        for g, s in st.items()
        if g in at
    }


@dataclass(frozen=True)
class TargetCheck:
    """Whether a table meets the calibration targets."""

    worst_rmse: dict[str, float]
    """Target column -> the largest RMSE over the groups."""
    worst_stance: float
    """Largest |model - measured| stance fraction."""

    @property
    def met(self) -> dict[str, bool]:
        out = {c: v <= RMSE_TARGET_DEG for c, v in self.worst_rmse.items()}
        out["stance_fraction"] = self.worst_stance <= STANCE_TARGET
        return out

    @property
    def all_met(self) -> bool:
        return all(self.met.values())


def check_targets(
    curves: Mapping[str, Mapping[str, CurveComparison]],
    stance: Mapping[str, StanceComparison],
) -> TargetCheck:
    """The targets against comparisons from :func:`compare_curves` and
    :func:`compare_stance`."""
    worst = {
        c: max(cmp[c].rmse for cmp in curves.values() if c in cmp)
        for c in TARGET_ANGLES
        if any(c in cmp for cmp in curves.values())
    }
    ws = max((abs(s.residual) for s in stance.values()), default=float("nan"))
    return TargetCheck(worst_rmse=worst, worst_stance=ws)
