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
  neighbours.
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
from freewalk.fitting.laws import LAW_DIGITS, BodyFit, fit_body, fit_spatial, fit_temporal
from freewalk.fitting.measured import GaitCurves
from freewalk.fitting.points import (
    ADDABLE,
    ANGLE_DIGITS,
    DEMAND_DEG,
    EXACT_DIGITS,
    MIN_GAP,
    PAPER_STRUCTURE,
    SCALE_DIGITS,
    T_DIGITS,
    CurveFit,
    Role,
    base_start,
    data_start,
    fit_curve,
    project_order,
)
from freewalk.model.motor import VR_MAX, MotorLaws
from freewalk.model.trajectories.table import CURVES, ControlTable, table_from_dict

MEASURED_ANGLE = {
    "hip_flexion": "hip_flexion",
    "knee_flexion": "knee_flexion",
    "ankle_flexion": "ankle_dorsiflexion",
}
"""Table curve -> measured clinical angle (clinical.py: same sign; the hip adds P)."""

REST_ATTITUDE = {"hip_flexion": 0.0, "knee_flexion": 3.0, "ankle_flexion": -3.0}
"""The immobile attitude at VR = 0 (3.1, Fig. 4: the knee slightly flexed), degrees."""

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

KNOT_MERGE = 1e-6
"""Knots closer than this, Tj/s, are one knot (a group's VR on a base table's knot)."""

FLAT_NEIGHBOURS_DEG = 1e-6
"""Below this angle between an added point's neighbours, degrees, the point keeps its
offset from them above the last group instead of its relative place."""

VR_DIGITS = 4
"""Decimals of the groups' VRs in the fit's report."""

LOW_FRACTIONS = np.array([0.1, 0.25, 0.45, 0.7])
"""Knots below the slowest measured group, as fractions of its VR."""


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
    for angle in MEASURED_ANGLE.values():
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
        if curve not in MEASURED_ANGLE:
            raise TableError(f"structure: cannot fit curve {curve!r}; fitted: "
                             f"{sorted(MEASURED_ANGLE)}")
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
# Knots


@dataclass(frozen=True)
class _Knots:
    """The fitted table's VR knots: ``fit`` = 0, the groups, ``top``; ``low`` between 0 and
    the slowest group; ``all`` the table's (those and the base's)."""

    fit: FloatArray
    low: FloatArray
    all: FloatArray
    top: float
    stance_zero: float
    """Ds% at VR = 0 and at ``top``, by the fitted laws."""
    stance_top: float

    @classmethod
    def build(cls, vrs: FloatArray, base: ControlTable, laws: MotorLaws) -> _Knots:
        top = max(VR_MAX, float(base.vr_knots[-1]))
        fit_knots = np.concatenate([[0.0], vrs, [top]])
        # Below the slowest group the angles go to rest like the stride does, as sqrt(VR)
        # (the paper's LcR = 1.346 sqrt(VR)), not linearly: knots in between carry that law.
        low = float(vrs[0]) * LOW_FRACTIONS
        knots = np.unique(np.concatenate([fit_knots, base.vr_knots, low]))
        knots = knots[np.concatenate([[True], np.diff(knots) > KNOT_MERGE])]
        return cls(fit_knots, low, knots, top,
                   float(laws.stance_fraction(laws.fc(np.array(0.0)))),
                   float(laws.stance_fraction(laws.fc(np.array(top)))))


def _interp_rows(x_from: FloatArray, rows: FloatArray, x_to: FloatArray) -> FloatArray:
    """Linear interpolation of each row of ``rows`` (n, len(x_from)) to ``x_to``."""
    return np.array([np.interp(x_to, x_from, r) for r in np.atleast_2d(rows)])


# --------------------------------------------------------------------------------------------
# The leg curves (Appendix B)


@dataclass(frozen=True)
class _Groups:
    """The measured groups in VR order, what every curve's fit reads."""

    order: list[str]
    vrs: FloatArray
    curves: list[GaitCurves]
    stances: FloatArray
    """The model's Ds% at each group's VR, by the fitted laws."""


@dataclass(frozen=True)
class _LegFit:
    """One leg curve fitted at every group: its points' roles, the fits in VR order, the
    offsets from Ds% of the tied points, and why a point was added (None: none was)."""

    roles: tuple[Role, ...]
    fits: list[CurveFit]
    tied: dict[int, float]
    added: str | None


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
) -> _LegFit:
    """Fit one curve at every group; points tied to the support fraction get one offset from
    Ds% for all VR (the mean over the free fits), then the groups are refitted with it."""
    fits = _fit_groups(base, curve, roles, data, targets, None)
    tied = {
        j: float(np.mean(np.array([f.t[j] for f in fits]) - data.stances))
        for j, r in enumerate(roles) if r.stance
    }
    if tied:
        fits = _fit_groups(base, curve, roles, data, targets, tied)
    return _LegFit(roles, fits, tied, None)


def _worst(fits: Sequence[CurveFit]) -> float:
    return max(f.max_abs for f in fits)


def _fit_leg(base: ControlTable, curve: str, paper_roles: Sequence[Role], data: _Groups,
             p_offset: float, add_points: bool) -> _LegFit:
    """One leg curve at every group with the given points; with ``add_points``, a candidate
    of :data:`ADDABLE` is kept where the points miss a feature (a residual above
    :data:`DEMAND_DEG`) and the candidate lowers the worst residual (Appendix B keeps the
    points at the extremes)."""
    shift = p_offset if curve == "hip_flexion" else 0.0
    targets = [c.angles[MEASURED_ANGLE[curve]][0] - shift for c in data.curves]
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
            leg = _LegFit(other.roles, other.fits, other.tied, why)
    return leg


def _base_coords(base: ControlTable, name: str, vr: float) -> tuple[FloatArray, FloatArray]:
    i, w = base.knot_weights(np.array([vr]))
    st = base.laws.stance_fraction(base.laws.fc(np.array([vr])))
    t, y = base.points(name, i, w, st)
    return t[:, 0], y[:, 0]


def _extrapolate(
    last: CurveFit,
    roles: Sequence[Role],
    base: ControlTable,
    name: str,
    vr_last: float,
    vr_top: float,
) -> tuple[FloatArray, FloatArray]:
    """Points at ``vr_top`` from the ``last`` group's: the base table's trend (the paper's
    range C); an added point keeps its relative position between its neighbours."""
    bt0, by0 = _base_coords(base, name, vr_last)
    bt1, by1 = _base_coords(base, name, vr_top)
    t = last.t.copy()
    y = last.y.copy()
    known = [r.paper is not None and r.paper < bt0.size for r in roles]
    for j, r in enumerate(roles):
        if known[j] and r.paper is not None:
            t[j] += bt1[r.paper] - bt0[r.paper]
            y[j] += by1[r.paper] - by0[r.paper]
    for j in range(len(roles)):
        if not known[j]:
            t[j], y[j] = _between_neighbours(last, t, y, j)
    lo = np.array([r.window[0] for r in roles])
    hi = np.array([r.window[1] for r in roles])
    return np.clip(t, lo, hi), y


def _between_neighbours(last: CurveFit, t: FloatArray, y: FloatArray, j: int
                        ) -> tuple[float, float]:
    """Point ``j`` at the same relative place between its moved neighbours (``t``, ``y``) as
    in ``last`` (periodic: the neighbours of the end points are across the cycle)."""
    n = last.t.size
    a, b = (j - 1) % n, (j + 1) % n
    ta, tb = last.t[a] - (j == 0), last.t[b] + (j == n - 1)
    ft = (last.t[j] - ta) / (tb - ta)
    dy = last.y[b] - last.y[a]
    ty_a, ty_b = t[a] - (j == 0), t[b] + (j == n - 1)
    t_j = ty_a + ft * (ty_b - ty_a)
    if abs(dy) > FLAT_NEIGHBOURS_DEG:
        return t_j, y[a] + (last.y[j] - last.y[a]) / dy * (y[b] - y[a])
    return t_j, y[a] + last.y[j] - last.y[a]


def _fit_knot_rows(curve: str, leg: _LegFit, base: ControlTable, data: _Groups,
                   knots: _Knots) -> tuple[FloatArray, FloatArray]:
    """The points' (t, y) at ``knots.fit`` (points, 0 + groups + top): rest at 0, the fits,
    the extrapolation at the top; tied times by Ds% at the end knots."""
    fits, roles, tied = leg.fits, leg.roles, leg.tied
    t_top, y_top = _extrapolate(fits[-1], roles, base, curve, float(data.vrs[-1]), knots.top)
    if curve == "hip_flexion":
        # Beyond the data the hip's range grows like the stride, as sqrt(VR) (it does so
        # across the measured groups), so that the legs keep up with LcR.
        y_last = fits[-1].y
        mid = 0.5 * (y_last.max() + y_last.min())
        y_top = mid + (y_last - mid) * np.sqrt(knots.top / float(data.vrs[-1]))
    t_rows = np.column_stack([fits[0].t, *[f.t for f in fits], t_top])
    y_rows = np.column_stack(
        [np.full(len(roles), REST_ATTITUDE[curve]), *[f.y for f in fits], y_top])
    for j in sorted(tied):  # the tied points' times at the end knots
        t_rows[j, 0] = knots.stance_zero + tied[j]
        t_rows[j, -1] = knots.stance_top + tied[j]
    fixed = np.array([r.stance for r in roles])
    t_rows[:, 0] = project_order(t_rows[:, 0], fixed, MIN_GAP)
    t_rows[:, -1] = project_order(t_rows[:, -1], fixed, MIN_GAP)
    return t_rows, y_rows


def _leg_points(curve: str, leg: _LegFit, base: ControlTable, data: _Groups,
                knots: _Knots) -> list[dict[str, Any]]:
    """The curve's JSON points at every knot of the table. Between 0 and the slowest group
    the angles grow from rest as sqrt(VR) (the ``low`` knots), the times stay the slowest
    group's."""
    t_rows, y_rows = _fit_knot_rows(curve, leg, base, data, knots)
    low = knots.low
    rest = np.full(len(leg.roles), REST_ATTITUDE[curve])
    grow = np.sqrt(LOW_FRACTIONS)
    curve_knots = np.concatenate([[0.0], low, knots.fit[1:]])
    t_rows = np.column_stack([t_rows[:, :1], np.repeat(t_rows[:, 1:2], low.size, axis=1),
                              t_rows[:, 1:]])
    y_low = rest[:, None] + (y_rows[:, 1:2] - rest[:, None]) * grow[None, :]
    y_rows = np.column_stack([y_rows[:, :1], y_low, y_rows[:, 1:]])
    t_all = _interp_rows(curve_knots, t_rows, knots.all)
    y_all = _interp_rows(curve_knots, y_rows, knots.all)
    pts: list[dict[str, Any]] = []
    for j, r in enumerate(leg.roles):
        t_spec: Any = (
            {"stance": round(leg.tied[j], T_DIGITS)} if r.stance
            else [round(float(v), T_DIGITS) for v in t_all[j]]
        )
        pts.append({"t": t_spec, "y": [round(float(v), ANGLE_DIGITS) for v in y_all[j]]})
    return pts


# --------------------------------------------------------------------------------------------
# The curves and scales carried over from the base table


def _resample_curve(base: ControlTable, curve: str, knots: FloatArray) -> list[dict[str, Any]]:
    """The base table's curve at ``knots`` (exact where ``knots`` holds the base's knots)."""
    c = base.curves[curve]
    pts: list[dict[str, Any]] = []
    for j in range(c.y.shape[0]):
        y = np.interp(knots, base.vr_knots, c.y[j])
        t_spec: Any
        if np.isnan(c.stance[j]):
            t_spec = [round(float(v), EXACT_DIGITS)
                      for v in np.interp(knots, base.vr_knots, c.t[j])]
        else:
            t_spec = {"stance": float(c.stance[j])}
        pts.append({"t": t_spec, "y": [round(float(v), EXACT_DIGITS) for v in y]})
    return pts


def _scaled_thorax(base: ControlTable, scale: FloatArray, knots: _Knots
                   ) -> list[dict[str, Any]]:
    """The base's thorax torsion (3.5) scaled per fit knot by ``scale`` (fit knots,)."""
    thorax = _resample_curve(base, "thorax_torsion", knots.fit)
    for p in thorax:
        y = np.asarray(p["y"], dtype=np.float64) * scale
        p["y"] = [round(float(v), ANGLE_DIGITS) for v in np.interp(knots.all, knots.fit, y)]
        if not isinstance(p["t"], dict):
            p["t"] = [round(float(v), T_DIGITS)
                      for v in np.interp(knots.all, knots.fit, p["t"])]
    return thorax


def _unfitted_curves(base: ControlTable, bfit: BodyFit, knots: _Knots,
                     fitted: Mapping[str, list[dict[str, Any]]]
                     ) -> tuple[dict[str, list[dict[str, Any]]], dict[str, list[float]]]:
    """Every curve in :data:`CURVES` order (those not fitted carried over from the base,
    exactly: its knots are among ours; the thorax scaled) and the ``body_scale`` rows (the
    fitted scales, then the base's not refitted)."""
    out = {c: fitted[c] if c in fitted else _resample_curve(base, c, knots.all) for c in CURVES}
    scale_rows = {k: np.concatenate([[v[0]], v, [v[-1]]]) for k, v in bfit.scales.items()}
    if "thorax_torsion" in scale_rows:
        out["thorax_torsion"] = _scaled_thorax(base, scale_rows.pop("thorax_torsion"), knots)
    body_scale = {
        k: [round(float(v), SCALE_DIGITS) for v in np.interp(knots.all, knots.fit, row)]
        for k, row in scale_rows.items()
    }
    for k, row in base.body_scale.items():
        if k not in body_scale:
            body_scale[k] = [round(float(v), SCALE_DIGITS)
                             for v in np.interp(knots.all, base.vr_knots, row)]
    return out, body_scale


# --------------------------------------------------------------------------------------------
# The table


def _fit_report(data: _Groups, legs: Mapping[str, _LegFit],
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
        return {MEASURED_ANGLE[c]: round(getattr(leg.fits[k], value), ANGLE_DIGITS)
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


def _describe(legs: Mapping[str, _LegFit], base: ControlTable) -> str:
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
           legs: Mapping[str, _LegFit], bfit: BodyFit, measured_stance: Mapping[str, float]
           ) -> dict[str, Any]:
    """The JSON-ready table (the layout of :mod:`freewalk.model.trajectories.table`) with the
    fit's report."""
    knots = _Knots.build(data.vrs, base, laws)
    curves, body_scale = _unfitted_curves(
        base, bfit, knots, {c: _leg_points(c, leg, base, data, knots) for c, leg in legs.items()})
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
