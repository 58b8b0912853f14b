"""Carried legs: the leg angles of a fitted table moved the least they can so that the stance
leg carries the body by LcR with a still foot (``freewalk fit --carry-legs``).

Least squares (``scipy.optimize.least_squares``) of each VR knot's hip, knee and ankle values
(their times kept): the curves' residuals against the measured mean curves at a group's knot,
against the knot's own fitted curves elsewhere; plus the stance foot's consistency
(:mod:`freewalk.walking.consistency`): the ankle's mean drift over the mid-support
(:data:`STILL_WEIGHT`) and its variation (:data:`SHAPE_WEIGHT`).

Not used for the shipped ``calibrated`` table: it meets the drift target, but the corrected
walk then measures further from the data (docs/validation.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.fitting.points import ANGLE_DIGITS
from freewalk.model.trajectories.hermite import periodic_hermite
from freewalk.model.trajectories.table import ControlTable
from freewalk.walking.consistency import drift_samples

CARRIED = ("hip_flexion", "knee_flexion", "ankle_flexion")
"""The curves :func:`carry_legs` moves."""

STILL_WEIGHT = 40.0
"""Weight (degrees per unit) of the stance ankle's mean drift (a fraction of the body's
speed) against the angles' residuals in :func:`carry_legs`: a drift of 1 % weighs as much
as 0.4 deg on every sample of the curves."""
SHAPE_WEIGHT = 10.0
"""Weight (degrees per unit) of the drift's variation over the mid-support."""
OWN_CURVE_SAMPLES = 51
"""Samples over the cycle of a knot's own fitted curves, the target at the knots that are not
a measured group's (the grid of the shipped data: a step of 0.02)."""
DIFF_STEP = 1e-4
"""Relative step of the solver's finite differences (the drift is computed by sampling a
walk, not differentiated)."""
DRIFT_DIGITS = 4
"""Decimals of the reported drifts (fractions of the body's speed)."""

Measured = Mapping[float, tuple[FloatArray, dict[str, FloatArray]]]
"""VR of a group -> (cycle, {curve: measured target in the model's convention})."""


@dataclass(frozen=True, eq=False)
class _KnotProblem:
    """The carried-legs least squares at knot ``k``: the unknowns are the knot's angles of
    the :data:`CARRIED` curves, one after the other."""

    fitted: ControlTable
    k: int
    vr: float
    cycle: FloatArray
    targets: dict[str, FloatArray]
    times: dict[str, FloatArray]
    cuts: FloatArray

    @classmethod
    def build(cls, fitted: ControlTable, k: int, measured: Measured) -> _KnotProblem:
        vr = fitted.vr_knots[k]
        i, w = fitted.knot_weights(np.array([vr]))
        stance = fitted.laws.stance_fraction(fitted.laws.fc(np.array([vr])))
        times = {c: fitted.points(c, i, w, stance)[0][:, 0] for c in CARRIED}
        grid = np.linspace(0.0, 1.0, OWN_CURVE_SAMPLES)
        cycle, targets = measured.get(float(vr), (grid, {
            c: periodic_hermite(grid, times[c], fitted.curves[c].y[:, k]) for c in CARRIED}))
        cuts = np.cumsum([fitted.curves[c].y.shape[0] for c in CARRIED])[:-1]
        return cls(fitted, k, float(vr), cycle, targets, times, cuts)

    def split(self, y: FloatArray) -> list[FloatArray]:
        return np.split(y, self.cuts)

    def start(self) -> FloatArray:
        return np.concatenate([self.fitted.curves[c].y[:, self.k] for c in CARRIED])

    def with_y(self, y: FloatArray) -> ControlTable:
        """The fitted table with the knot's angles ``y``."""
        curves = dict(self.fitted.curves)
        for c, part in zip(CARRIED, self.split(y), strict=True):
            ys = curves[c].y.copy()
            ys[:, self.k] = part
            curves[c] = replace(curves[c], y=ys)
        return replace(self.fitted, curves=curves)

    def residuals(self, y: FloatArray) -> FloatArray:
        """The angles' errors, the weighted mean drift, the weighted drift's variation."""
        angles = np.concatenate([
            periodic_hermite(self.cycle, self.times[c], part) - self.targets[c]
            for c, part in zip(CARRIED, self.split(y), strict=True)])
        drift = drift_samples(self.with_y(y), self.vr)
        mean = float(np.mean(drift))
        return np.concatenate([angles, [STILL_WEIGHT * mean * np.sqrt(angles.size)],
                               SHAPE_WEIGHT * (drift - mean)])

    def report(self, y: FloatArray) -> dict[str, float]:
        """The drift and each curve's RMSE before and after."""
        n = self.cycle.size
        before, after = self.residuals(self.start()), self.residuals(y)
        entry = {
            "drift_before": round(float(np.mean(drift_samples(self.fitted, self.vr))),
                                  DRIFT_DIGITS),
            "drift_after": round(float(np.mean(drift_samples(self.with_y(y), self.vr))),
                                 DRIFT_DIGITS),
        }
        for m, c in enumerate(CARRIED):
            entry[f"{c}_rmse_before"] = _rms(before[m * n:(m + 1) * n])
            entry[f"{c}_rmse_after"] = _rms(after[m * n:(m + 1) * n])
        return entry


def _rms(r: FloatArray) -> float:
    return round(float(np.sqrt(np.mean(r * r))), ANGLE_DIGITS)


def carry_legs(table: dict[str, Any], fitted: ControlTable, measured: Measured) -> None:
    """Move the leg angles of every VR knot but 0 (in place, in ``table``, the JSON-ready
    dict of ``fitted``) the least they can so that the stance leg carries the body by LcR
    with a still foot on the floor (the module's least squares). ``measured``: VR ->
    (cycle, {curve: target}) of the measured groups. Records the drift and the RMSE at
    each group before and after in ``table["fit"]["carried_legs"]``."""
    from scipy.optimize import least_squares  # imported here: the CLI starts without scipy

    new_y = {c: fitted.curves[c].y.copy() for c in CARRIED}
    report: dict[str, dict[str, float]] = {}
    for k, vr in enumerate(fitted.vr_knots):
        if vr <= 0.0:
            continue
        problem = _KnotProblem.build(fitted, k, measured)
        y = least_squares(problem.residuals, problem.start(), diff_step=DIFF_STEP).x
        for c, part in zip(CARRIED, problem.split(y), strict=True):
            new_y[c][:, k] = part
        if float(vr) in measured:
            report[f"{vr:.4f}"] = problem.report(y)
    for curve, y_all in new_y.items():
        for j, point in enumerate(table["curves"][curve]):
            point["y"] = [round(float(v), ANGLE_DIGITS) for v in y_all[j]]
    table["fit"]["carried_legs"] = report
