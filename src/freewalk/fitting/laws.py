"""Linear fits of the fitted table: the walk motor's spatial (3.2) and temporal (3.3) laws,
the clinical pelvis tilt offset P and the amplitude scales of the Appendix A pelvis and of
the thorax torsion (3.5)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.fitting.measured import GaitCurves
from freewalk.model.motor import MotorLaws
from freewalk.model.trajectories import body
from freewalk.model.trajectories.hermite import periodic_hermite
from freewalk.model.trajectories.table import (
    DS_OFFSET_RANGE,
    DS_SLOPE_RANGE,
    LCR_COEF_RANGE,
    LCR_EXPONENT_RANGE,
    ControlTable,
)

MIN_SPREAD = 1e-6
"""Smallest spread of the abscissae (log VR, or fc in Hz) for a fitted slope: below it the
groups are one point, and only the intercept is fitted."""
LAW_DIGITS = 5
"""Decimals of the fitted spatial law's c and e."""
MIN_NORM = 1e-12
"""Squared norm, deg^2, below which a model shape is zero and its amplitude scale is 0."""


def fit_spatial(vrs: FloatArray, lcr: FloatArray, base: MotorLaws) -> MotorLaws:
    """The spatial law LcR = c VR^e (3.2; the paper's c = 1.346, e = 1/2) through measured
    relative cycle lengths (twice the dimensionless step length), by least squares on the
    logarithms (equal relative errors). With a single group only ``c`` is fitted and ``e``
    is the base's. Raises :class:`ParameterError` if the law leaves the tables' ranges."""
    x, y = np.log(vrs), np.log(lcr)
    if vrs.size >= 2 and np.ptp(x) > MIN_SPREAD:
        e, log_c = np.polyfit(x, y, 1)
    else:
        e = base.lcr_exponent
        log_c = float(np.mean(y - e * x))
    c = float(np.exp(log_c))
    if not (LCR_COEF_RANGE[0] <= c <= LCR_COEF_RANGE[1]
            and LCR_EXPONENT_RANGE[0] <= e <= LCR_EXPONENT_RANGE[1]):
        raise ParameterError(
            "step_length", (lcr / 2.0).tolist(),
            f"step lengths giving LcR = c VR^e with c in {list(LCR_COEF_RANGE)} and e in "
            f"{list(LCR_EXPONENT_RANGE)} (the fit gives c={c:.3f}, e={e:.3f})")
    return replace(base, lcr_coef=round(c, LAW_DIGITS),
                   lcr_exponent=round(float(e), LAW_DIGITS))


def fit_temporal(vrs: FloatArray, stance: FloatArray, base: MotorLaws) -> MotorLaws:
    """Least-squares Ds% = a + b fc (3.3: Ds = a Dc + b) through measured stance fractions,
    fc that of free walking by the base's spatial law.

    With a single group only ``a`` is fitted and ``b`` is the base's. Raises
    :class:`ParameterError` if the result leaves the table's allowed ranges."""
    fc = base.fc(vrs)
    if vrs.size >= 2 and np.ptp(fc) > MIN_SPREAD:
        design = np.column_stack([np.ones_like(fc), fc])
        a, b = np.linalg.lstsq(design, stance, rcond=None)[0]
    else:
        b = base.ds_offset
        a = float(np.mean(stance - b * fc))
    if not (DS_SLOPE_RANGE[0] <= a <= DS_SLOPE_RANGE[1]
            and DS_OFFSET_RANGE[0] <= b <= DS_OFFSET_RANGE[1]):
        raise ParameterError(
            "stance", stance.tolist(),
            f"stance fractions giving Ds% = a + b fc with a in [{DS_SLOPE_RANGE[0]:g}, "
            f"{DS_SLOPE_RANGE[1]:g}] and b in [{DS_OFFSET_RANGE[0]:g}, {DS_OFFSET_RANGE[1]:g}] "
            f"(the fit gives a={a:.3f}, b={b:.3f})",
        )
    return replace(base, ds_slope=float(a), ds_offset=float(b))


@dataclass(frozen=True)
class BodyFit:
    """Pelvis tilt offset P (None: keep the base's) and amplitude scales per group."""

    pelvis_tilt_offset: float | None
    scales: dict[str, FloatArray]  # trajectory -> (groups,)


def _scale_fit(model: FloatArray, measured: FloatArray) -> float:
    """Least-squares s >= 0 of measured ~ s * model."""
    den = float(np.dot(model, model))
    return 0.0 if den < MIN_NORM else max(0.0, float(np.dot(model, measured)) / den)


PELVIS_SCALES: tuple[tuple[str, str, Callable[[FloatArray, FloatArray], FloatArray]], ...] = (
    ("pelvis_list", "pelvis_obliquity", body.pelvis_list),
    ("pelvis_torsion", "pelvis_rotation", body.pelvis_torsion),
)
"""(Appendix A trajectory, measured angle = -s * trajectory, the trajectory's function)."""


def fit_body(
    groups: Sequence[GaitCurves],
    vrs: FloatArray,
    base: ControlTable,
    stances: FloatArray,
    scale_body: bool,
) -> BodyFit:
    """P and the amplitude scales (Appendix A pelvis, 3.5 thorax) from the measured angles.

    The clinical mapping (clinical.py) is linear in both: pelvis_tilt = P - s * tilt(t, VR),
    pelvis_obliquity = -s * list, pelvis_rotation = -s * torsion, thorax_rotation = -s *
    thorax torsion (compared with trunk_rotation). Each scale s is the least-squares
    amplitude of the model's shape against the measured curve (for the tilt, of their
    zero-mean parts); P is then the least-squares offset, one value for all groups, so it
    matches the mean measured pelvis tilt."""
    p_offset: float | None = None
    scales: dict[str, FloatArray] = {}
    if all("pelvis_tilt" in g.angles for g in groups):
        p_offset, s_tilt = _fit_pelvis_tilt(groups, vrs, scale_body)
        if scale_body:
            scales["pelvis_tilt"] = s_tilt
    if not scale_body:
        return BodyFit(p_offset, scales)
    for traj, angle, func in PELVIS_SCALES:
        if all(angle in g.angles for g in groups):
            scales[traj] = np.array([
                _scale_fit(-func(g.cycle, np.full_like(g.cycle, vrs[k])), g.angles[angle][0])
                for k, g in enumerate(groups)
            ])
    if all("trunk_rotation" in g.angles for g in groups):
        scales["thorax_torsion"] = _fit_thorax_scale(groups, vrs, base, stances)
    return BodyFit(p_offset, scales)


def _fit_pelvis_tilt(groups: Sequence[GaitCurves], vrs: FloatArray, scale_body: bool
                     ) -> tuple[float, FloatArray]:
    """P and the tilt's scale per group (1 without ``scale_body``): the amplitude from the
    zero-mean parts (the offset is P's), then P from the means."""
    s_tilt, p_groups = [], []
    for k, g in enumerate(groups):
        model = -body.pelvis_tilt(g.cycle, np.full_like(g.cycle, vrs[k]))
        measured = g.angles["pelvis_tilt"][0]
        s = 1.0
        if scale_body:
            s = _scale_fit(model - model.mean(), measured - measured.mean())
        s_tilt.append(s)
        p_groups.append(float(np.mean(measured - s * model)))
    return float(np.mean(p_groups)), np.array(s_tilt)


def _fit_thorax_scale(groups: Sequence[GaitCurves], vrs: FloatArray, base: ControlTable,
                      stances: FloatArray) -> FloatArray:
    """The scale per group of the base table's thorax torsion against -trunk_rotation."""
    vals = []
    for k, g in enumerate(groups):
        i, w = base.knot_weights(np.array([vrs[k]]))
        kt, ky = base.points("thorax_torsion", i, w, np.array([stances[k]]))
        model = -periodic_hermite(g.cycle, kt[:, 0], ky[:, 0])
        vals.append(_scale_fit(model, g.angles["trunk_rotation"][0]))
    return np.array(vals)
