"""Fit a control-point table (Appendix B) to measured gait curves.

The paper models each flexion trajectory as a zero-slope cubic Hermite curve through a few
control points placed at the curve's extremes, whose coordinates (t%, angle) vary with VR
(Appendix B; ranges A, B, C). :func:`fit_table` keeps exactly that structure and only
re-estimates the numbers from measured curves such as Schwartz et al. (2008):

* Knots. The fitted table has VR knots at 0, at the VR of every measured group and at
  VR_MAX = 3.0 (plus the base table's own knots, so that the curves that are not fitted --
  toe, elbow -- are carried over unchanged). Between knots every coordinate is linear in VR,
  as in the paper's ranges.
* Per group, for hip flexion (with the pelvis tilt offset P), knee flexion and ankle
  (dorsi)flexion: a least-squares fit of the points' t% and angle to the measured mean curve
  (:mod:`freewalk.fitting.points`). Several starts are tried: the base table's points at
  that VR (the paper's, for ``boulic1990``), the extremes found in the data, and the previous
  group's solution; the best is kept. Each point has a role (the same extreme at every VR,
  e.g. "knee: loading-response flexion") and a window of t%, and the points are kept in cycle
  order, so the points correspond from one knot to the next.
* Points are added only where the data demand it: the fit starts with the paper's points
  (:data:`PAPER_STRUCTURE`) and adds a candidate point (:data:`ADDABLE`) to a curve only when
  the paper's points leave, in some group, a residual above :data:`DEMAND_DEG` = 3 deg (the
  noise level of the data) and the point lowers it. On Schwartz 2008 this adds one ankle
  point (the second rocker, between the loading-response plantarflexion and the maximal
  dorsiflexion: without it the loading plantarflexion is missed by more than 3 deg); hip (3
  points) and knee (4 points) keep the paper's structure.
* The push-off plantarflexion stays tied to the support fraction, ``t = Ds% + offset``, as in
  the paper (its point at RDs); the offset is fitted (one value for all VR).
* VR = 0: every fitted curve flattens to the rest attitude (3.1 and Fig. 4: hip 0, knee
  slightly flexed 3 deg, ankle -3 deg), so the gait goes continuously to standing still.
* Above the fastest group up to VR_MAX each point follows the base table's trend (the paper's
  range C) from the last group; an added point keeps its relative place between its
  neighbours (the knots and rows: :mod:`freewalk.fitting.knots`).
* Temporal coefficients: Ds% = a + b fc (3.3, Ds = a Dc + b) fitted by least squares to the
  measured stance fractions (foot off) at the model's fc = sqrt(VR) / 1.346 of each group
  (:mod:`freewalk.fitting.laws`).
* Clinical pelvis tilt offset P (the anatomical pelvis frame) and, optionally, the amplitude
  scales of the Appendix A pelvis tilt / list / torsion and of the thorax torsion (3.5) are
  fitted to the measured pelvis angles and trunk rotation by linear least squares.
* Optionally, carried legs (:mod:`freewalk.fitting.carry`).

The command ``freewalk fit CURVES.csv -o table.json`` is :mod:`freewalk.fitting.command`; the
table's JSON format is :mod:`freewalk.model.trajectories.table`'s.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from freewalk.checks import FloatArray, check_range
from freewalk.errors import ParameterError, TableError
from freewalk.fitting.carry import carry_legs as carry_table_legs
from freewalk.fitting.knots import REST_ATTITUDE, Knots, leg_points, unfitted_curves
from freewalk.fitting.laws import LAW_DIGITS, BodyFit, fit_body, fit_spatial, fit_temporal
from freewalk.fitting.measured import GaitCurves
from freewalk.fitting.points import (
    ADDABLE,
    ANGLE_DIGITS,
    DEMAND_DEG,
    PAPER_STRUCTURE,
    T_DIGITS,
    CurveFit,
    LegFit,
    Role,
    base_start,
    data_start,
    fit_curve,
)
from freewalk.model.motor import VR_MAX, MotorLaws
from freewalk.model.trajectories.table import ControlTable, table_from_dict

FITTED_ANGLE = {
    "hip_flexion": "hip_flexion",
    "knee_flexion": "knee_flexion",
    "ankle_flexion": "ankle_dorsiflexion",
}
"""Table curve -> the measured clinical angle it is fitted to (clinical.py: same sign; the
hip adds P)."""

STANCE_RANGE = (0.5, 0.95)
"""Allowed support fractions Ds% (motor.MotorLaws clips to this range)."""

STEP_LENGTH_RANGE = (0.05, 2.0)
"""Accepted measured step lengths, leg lengths Tj (from a shuffle to a long run's step)."""

MIN_VR_SEPARATION = 0.02
"""Smallest VR between two measured groups, Tj/s: closer groups would make two knots whose
fitted points jump between them."""

MAX_SAMPLE_GAP = 0.1
"""Largest gap between samples of a measured curve, cycles (docs/formats.md)."""
SAMPLE_SLACK = 1e-9
"""Rounding slack, cycles, of the gap test."""

VR_DIGITS = 4
"""Decimals of the groups' VRs in the fit's report."""

# --------------------------------------------------------------------------------------------
# Checks of the input


def _check_groups(
    groups: Mapping[str, GaitCurves], group_vr: Mapping[str, float], roles_max: int
) -> list[str]:
    """Validate the measured groups and their VRs; return the group names sorted by VR."""
    if not groups:
        raise TableError("curves: no speed group to fit")
    missing = sorted(g for g in groups if g not in group_vr)
    if missing:
        raise ParameterError(
            "vr", missing, "a VR for every speed group (missing for the groups listed; "
            "give --vr GROUP=VR,...)"
        )
    for g, curves in groups.items():
        _check_group(g, curves, roles_max)
        check_range(f"vr[{g}]", group_vr[g], 0.0, VR_MAX, low_open=True, high_open=True,
                    unit="Tj/s")
    order = sorted(groups, key=lambda g: float(group_vr[g]))
    v = np.array([float(group_vr[g]) for g in order])
    if v.size > 1 and np.diff(v).min() < MIN_VR_SEPARATION:
        k = int(np.argmin(np.diff(v)))
        raise ParameterError(
            f"vr[{order[k + 1]}]", v[k + 1],
            f"VRs at least {MIN_VR_SEPARATION:g} apart (vr[{order[k]}]={v[k]:g})",
        )
    return order


def _check_group(g: str, curves: GaitCurves, roles_max: int) -> None:
    """One group: every fitted angle present, finite, on one cycle grid covering the cycle,
    with more samples than twice the points (each point has a time and an angle)."""
    for angle in FITTED_ANGLE.values():
        if angle not in curves.angles:
            raise TableError(f"curves: group {g!r} has no {angle!r} curve")
    for angle, (mean, sd) in curves.angles.items():
        if mean.shape != curves.cycle.shape or sd.shape != curves.cycle.shape:
            raise TableError(f"curves: {g}/{angle}: mean and sd must match the cycle grid")
        if not (np.isfinite(mean).all() and np.isfinite(sd).all()):
            raise TableError(f"curves: {g}/{angle}: values must be finite (got NaN/inf)")
    c = curves.cycle
    if not np.isfinite(c).all() or (np.diff(c) <= 0).any() or c[0] < 0 or c[-1] > 1:
        raise TableError(f"curves: group {g!r}: cycle must increase within [0, 1]")
    if c.size < 2 * roles_max + 1:
        raise TableError(
            f"curves: group {g!r} has {c.size} samples; the fit needs at least "
            f"{2 * roles_max + 1}"
        )
    if np.diff(np.concatenate([c, [c[0] + 1.0]])).max() > MAX_SAMPLE_GAP + SAMPLE_SLACK:
        raise TableError(
            f"curves: group {g!r}: samples must cover the whole cycle "
            f"(gaps <= {MAX_SAMPLE_GAP:g})"
        )


def _structure(structure: Mapping[str, Sequence[Role]] | None) -> dict[str, Sequence[Role]]:
    struct = dict(PAPER_STRUCTURE if structure is None else structure)
    for curve in struct:
        if curve not in FITTED_ANGLE:
            raise TableError(f"structure: cannot fit curve {curve!r}; fitted: "
                             f"{sorted(FITTED_ANGLE)}")
    return struct


# --------------------------------------------------------------------------------------------
# The walk motor's laws (3.2, 3.3)


def _spatial_law(base: MotorLaws, step_length: Mapping[str, float] | None,
                 group_vr: Mapping[str, float], order: Sequence[str]) -> MotorLaws:
    """3.2: the spatial law from the measured step lengths (the base's without them)."""
    if step_length is None:
        return base
    unknown = sorted(set(step_length) - set(order))
    if unknown:
        raise ParameterError("step_length", unknown, f"lengths for known groups {order}")
    for g, s in step_length.items():
        check_range(f"step_length[{g}]", s, *STEP_LENGTH_RANGE, unit="Tj")
    used = [g for g in order if g in step_length]
    if not used:
        return base
    return fit_spatial(np.array([float(group_vr[g]) for g in used]),
                       2.0 * np.array([float(step_length[g]) for g in used]), base)


def _measured_stance(stance: Mapping[str, float] | None, order: Sequence[str]
                     ) -> dict[str, float]:
    """The checked measured stance fractions by group (empty without them)."""
    if stance is None:
        return {}
    unknown = sorted(set(stance) - set(order))
    if unknown:
        raise ParameterError("stance", unknown, f"fractions for known groups {order}")
    for g, s in stance.items():
        check_range(f"stance[{g}]", s, *STANCE_RANGE)
    return {g: float(s) for g, s in stance.items()}


def _temporal_law(laws: MotorLaws, measured: Mapping[str, float],
                  group_vr: Mapping[str, float], order: Sequence[str]) -> MotorLaws:
    """3.3: the temporal coefficients from the measured stance fractions."""
    if not measured:
        return laws
    used = [g for g in order if g in measured]
    return fit_temporal(np.array([float(group_vr[g]) for g in used]),
                        np.array([measured[g] for g in used]), laws)


# --------------------------------------------------------------------------------------------
# The leg curves at the groups (Appendix B)


@dataclass(frozen=True)
class _Groups:
    """The measured groups in VR order, what every curve's fit reads."""

    order: list[str]
    vrs: FloatArray
    curves: list[GaitCurves]
    stances: FloatArray
    """The model's Ds% at each group's VR, by the fitted laws."""


def _fit_groups(
    base: ControlTable,
    curve: str,
    roles: Sequence[Role],
    data: _Groups,
    targets: Sequence[FloatArray],
    tied_offsets: Mapping[int, float] | None,
) -> list[CurveFit]:
    """Fit one curve at every group, slowest first; each group also starts from the
    previous group's solution (continuation keeps the points' roles consistent)."""
    fits: list[CurveFit] = []
    for k, c in enumerate(data.curves):
        stance = float(data.stances[k])
        starts = [
            base_start(base, curve, float(data.vrs[k]), stance, roles, c.cycle, targets[k]),
            data_start(c.cycle, targets[k], roles),
        ]
        if fits:
            starts.append((fits[-1].t, fits[-1].y))
        tied = None
        if tied_offsets is not None:
            tied = {j: stance + off for j, off in tied_offsets.items()}
        fits.append(fit_curve(c.cycle, targets[k], roles, starts, tied))
    return fits


def _fit_curve_groups(
    base: ControlTable, curve: str, roles: tuple[Role, ...], data: _Groups,
    targets: Sequence[FloatArray],
) -> LegFit:
    """Fit one curve at every group; points tied to the support fraction get one offset from
    Ds% for all VR (the mean over the free fits), then the groups are refitted with it."""
    fits = _fit_groups(base, curve, roles, data, targets, None)
    tied = {
        j: float(np.mean(np.array([f.t[j] for f in fits]) - data.stances))
        for j, r in enumerate(roles) if r.stance
    }
    if tied:
        fits = _fit_groups(base, curve, roles, data, targets, tied)
    return LegFit(roles, fits, tied, None)


def _worst(fits: Sequence[CurveFit]) -> float:
    return max(f.max_abs for f in fits)


def _fit_leg(base: ControlTable, curve: str, paper_roles: Sequence[Role], data: _Groups,
             p_offset: float, add_points: bool) -> LegFit:
    """One leg curve at every group with the given points; with ``add_points``, a candidate
    of :data:`ADDABLE` is kept where the points miss a feature (a residual above
    :data:`DEMAND_DEG`) and the candidate lowers the worst residual (Appendix B keeps the
    points at the extremes)."""
    shift = p_offset if curve == "hip_flexion" else 0.0
    targets = [c.angles[FITTED_ANGLE[curve]][0] - shift for c in data.curves]
    leg = _fit_curve_groups(base, curve, tuple(paper_roles), data, targets)
    if not add_points or _worst(leg.fits) <= DEMAND_DEG:
        return leg
    for pos, role in ADDABLE.get(curve, ()):
        trial = leg.roles[:pos] + (role,) + leg.roles[pos:]
        other = _fit_curve_groups(base, curve, trial, data, targets)
        worst, better = _worst(leg.fits), _worst(other.fits)
        if better < worst:
            why = (f"{role.name.replace(' (added)', '')}: with the paper's points the "
                   f"largest residual was {worst:.1f} deg (> {DEMAND_DEG:g}), "
                   f"with it {better:.1f} deg")
            leg = LegFit(other.roles, other.fits, other.tied, why)
    return leg


# --------------------------------------------------------------------------------------------
# The table


def _fit_report(data: _Groups, legs: Mapping[str, LegFit],
                measured_stance: Mapping[str, float]) -> dict[str, Any]:
    """The ``fit`` entry: per group its VR, the RMSE and largest residual of each fitted
    curve and the stance residual; the tied points' offsets; the points added."""
    stance = {
        g: {
            "measured": measured_stance[g],
            "model": round(float(data.stances[k]), T_DIGITS),
            "residual": round(float(data.stances[k]) - measured_stance[g], T_DIGITS),
        }
        for k, g in enumerate(data.order) if g in measured_stance
    }

    def per_group(k: int, value: str) -> dict[str, float]:
        return {FITTED_ANGLE[c]: round(getattr(leg.fits[k], value), ANGLE_DIGITS)
                for c, leg in legs.items()}

    return {
        "groups": {g: {"vr": round(float(data.vrs[k]), VR_DIGITS),
                       "rmse_deg": per_group(k, "rmse"),
                       **({"stance": stance[g]} if g in stance else {})}
                   for k, g in enumerate(data.order)},
        "stance_offsets": {f"{c}:{j}": round(off, T_DIGITS)
                           for c, leg in legs.items() for j, off in leg.tied.items()},
        "points_added": {c: leg.added for c, leg in legs.items() if leg.added is not None},
        "max_residual_deg": {g: per_group(k, "max_abs") for k, g in enumerate(data.order)},
    }


def _describe(legs: Mapping[str, LegFit], base: ControlTable) -> str:
    parts = []
    for curve, leg in legs.items():
        names = "; ".join(r.name for r in leg.roles)
        why = ("; the paper's points" if leg.added is None
               else f"; point added where the data demand it -- {leg.added}")
        parts.append(f"{curve}: {len(leg.roles)} points ({names}{why})")
    rest = ", ".join(f"{c.split('_')[0]} {v:g}" for c, v in REST_ATTITUDE.items())
    return (
        "Control points fitted by freewalk.fitting to measured mean curves: per speed group, least "
        "squares of the points' t% and angle, zero-slope Hermite through the curves' extremes "
        "(Appendix B). " + " | ".join(parts) + ". VR knots at 0, at each group's VR and at "
        f"{VR_MAX:.1f} (plus the base table's, {base.name}, so its toe and elbow curves are "
        f"unchanged); VR = 0 is the rest attitude ({rest} deg; 3.1, Fig. 4); above the "
        "fastest group each point follows the base table's trend (the paper's range C). "
        "Ds% = a + b fc fitted to the measured stance fractions (3.3); the clinical pelvis "
        "tilt offset P fitted to the mean measured pelvis tilt; the amplitudes of the pelvis "
        "tilt/list/torsion (Appendix A, body_scale) and of the thorax torsion scaled to the "
        "measured curves by least squares; toe, elbow and shoulder from the base table."
    )


def fit_table(
    groups: Mapping[str, GaitCurves],
    group_vr: Mapping[str, float],
    stance: Mapping[str, float] | None,
    *,
    name: str,
    base: ControlTable,
    structure: Mapping[str, Sequence[Role]] | None = None,
    scale_body: bool = True,
    description: str | None = None,
    source: str | None = None,
    step_length: Mapping[str, float] | None = None,
    carry_legs: bool = False,
) -> dict[str, Any]:
    """Fit a control-point table to measured gait curves (Appendix B structure, 3.3 timing).

    Parameters
    ----------
    groups : speed group -> measured curves (clinical conventions; must hold hip_flexion,
        knee_flexion, ankle_dorsiflexion; pelvis_tilt, pelvis_obliquity, pelvis_rotation and
        trunk_rotation are used when present).
    group_vr : speed group -> the model's VR of that group (a knot of the table).
    stance : speed group -> measured stance fraction (foot off), or None to keep the base
        table's temporal coefficients. Groups without a value are left out of that fit.
    name : the new table's name.
    base : the table the fit starts from and whose toe, elbow, shoulder (and, without data,
        pelvis/thorax) values it keeps -- normally ``boulic1990``.
    structure : control points per fitted curve, used as given. By default the paper's
        points (:data:`PAPER_STRUCTURE`), plus a candidate of :data:`ADDABLE` where the
        paper's points leave a residual above :data:`DEMAND_DEG` in some group.
    scale_body : also fit the pelvis tilt/list/torsion and thorax torsion amplitudes.
    step_length : speed group -> measured step length in leg lengths, or None to keep the
        base table's spatial law. Given, the law LcR = c VR^e (3.2) is fitted to twice them
        (:func:`fit_spatial`) before the temporal coefficients.
    carry_legs : then move the hip, knee and ankle angles the least they can, against the
        measured curves, so that the legs carry the body by LcR with a still stance foot
        (:func:`freewalk.fitting.carry.carry_legs`).

    Returns the JSON-ready table (``table.py`` layout), validated by ``table_from_dict``,
    with a ``fit`` entry recording the per-group RMSE and stance residuals."""
    struct = _structure(structure)
    data, laws, measured_stance = _groups_and_laws(
        groups, group_vr, stance, step_length, base, max(len(r) for r in struct.values()) + 1)
    bfit = fit_body(data.curves, data.vrs, base, data.stances, scale_body)
    p_offset = (base.pelvis_tilt_offset if bfit.pelvis_tilt_offset is None
                else bfit.pelvis_tilt_offset)
    legs = {curve: _fit_leg(base, curve, roles, data, p_offset, structure is None)
            for curve, roles in struct.items()}
    table = _table(name, base, data, laws, p_offset, legs, bfit, measured_stance)
    if description is not None:
        table["description"] = description
    if source is not None:
        table["source"] = source
    fitted = table_from_dict(json.loads(json.dumps(table)), f"fitted table {name!r}")
    if carry_legs:
        _carry(table, fitted, data, p_offset)
    return table


def _groups_and_laws(
    groups: Mapping[str, GaitCurves], group_vr: Mapping[str, float],
    stance: Mapping[str, float] | None, step_length: Mapping[str, float] | None,
    base: ControlTable, roles_max: int,
) -> tuple[_Groups, MotorLaws, dict[str, float]]:
    """The checked groups in VR order with the model's Ds% there, the fitted laws (3.2 from
    the step lengths, then 3.3 from the stance fractions) and the measured stance fractions."""
    order = _check_groups(groups, group_vr, roles_max)
    vrs = np.array([float(group_vr[g]) for g in order])
    laws = _spatial_law(base.laws, step_length, group_vr, order)
    measured_stance = _measured_stance(stance, order)
    laws = _temporal_law(laws, measured_stance, group_vr, order)
    data = _Groups(order, vrs, [groups[g] for g in order],
                   np.asarray(laws.stance_fraction(laws.fc(vrs)), dtype=np.float64))
    return data, laws, measured_stance


def _table(name: str, base: ControlTable, data: _Groups, laws: MotorLaws, p_offset: float,
           legs: Mapping[str, LegFit], bfit: BodyFit, measured_stance: Mapping[str, float]
           ) -> dict[str, Any]:
    """The JSON-ready table (the layout of :mod:`freewalk.model.trajectories.table`) with the
    fit's report."""
    knots = Knots.build(data.vrs, base, laws)
    vr_last = float(data.vrs[-1])
    curves, body_scale = unfitted_curves(
        base, bfit, knots, {c: leg_points(c, leg, base, vr_last, knots) for c, leg in legs.items()})
    table: dict[str, Any] = {
        "name": name,
        "description": _describe(legs, base),
        "source": f"freewalk.fitting.fit from the base table {base.name!r}",
        "vr_knots": [float(k) for k in knots.all],
        "temporal": {"ds_slope": round(laws.ds_slope, LAW_DIGITS),
                     "ds_offset": round(laws.ds_offset, LAW_DIGITS)},
        "spatial": {"lcr_coef": laws.lcr_coef, "lcr_exponent": laws.lcr_exponent},
        "clinical": {"pelvis_tilt_offset_deg": round(float(p_offset), ANGLE_DIGITS)},
        "shoulder_flexion": {"offset_deg": base.shoulder_offset,
                             "amplitude_per_vr": base.shoulder_amplitude_per_vr},
        "body_scale": body_scale,
        "curves": curves,
        "fit": _fit_report(data, legs, measured_stance),
    }
    if not body_scale:
        del table["body_scale"]
    return table


def _carry(table: dict[str, Any], fitted: ControlTable, data: _Groups, p_offset: float
           ) -> None:
    """Carried legs against the measured curves in the model's convention (the hip less P),
    then the table checked again."""
    measured = {float(v): (c.cycle, {
        "hip_flexion": c.angles["hip_flexion"][0] - p_offset,
        "knee_flexion": c.angles["knee_flexion"][0],
        "ankle_flexion": c.angles["ankle_dorsiflexion"][0]})
        for v, c in zip(data.vrs, data.curves, strict=True)}
    carry_table_legs(table, fitted, measured)
    table_from_dict(json.loads(json.dumps(table)), f"fitted table {table['name']!r}")
