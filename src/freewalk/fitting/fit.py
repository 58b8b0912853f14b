"""Fit a control-point table (Appendix B) to measured gait curves.

The paper models each flexion trajectory as a zero-slope cubic Hermite curve through a few
control points placed at the curve's extremes, whose coordinates (t%, angle) vary with VR
(Appendix B; ranges A, B, C). :func:`fit_table` keeps exactly that structure and only
re-estimates the numbers from measured curves such as Schwartz et al. (2008):

* Knots. The fitted table has VR knots at 0, at the VR of every measured group and at 3.0
  (plus the base table's own knots, so that the curves that are not fitted -- toe, elbow --
  are carried over unchanged). Between knots every coordinate is linear in VR, as in the
  paper's ranges.
* Per group, for hip flexion (with the pelvis tilt offset P), knee flexion and ankle
  (dorsi)flexion: a least-squares fit (``scipy.optimize.least_squares``) of the points' t%
  and angle to the measured mean curve. Several starts are tried: the base table's points at
  that VR (the paper's, for ``boulic1990``), the extremes found in the data, and the previous
  group's solution; the best is kept. Each point has a role (the same extreme at every VR,
  e.g. "knee: loading-response flexion") and a window of t%, and the points are kept in cycle
  order, so the points correspond from one knot to the next.
* Points are added only where the data demand it: the fit starts with the paper's points
  (:data:`PAPER_STRUCTURE`) and adds a candidate point (:data:`ADDABLE`) to a curve only when
  the paper's points leave, in some group, a residual above :data:`DEMAND_DEG` = 3 deg (the
  noise level of the data) and the point lowers it. On Schwartz 2008 this adds one ankle
  point (the second rocker, between the loading-response plantarflexion and the maximal
  dorsiflexion: without it the loading plantarflexion is missed by more than 3 deg); hip (3 points)
  and knee (4 points) keep the paper's structure.
* The push-off plantarflexion stays tied to the support fraction, ``t = Ds% + offset``, as in
  the paper (its point at RDs); the offset is fitted (one value for all VR).
* VR = 0: every fitted curve flattens to the rest attitude (3.1 and Fig. 4: hip 0, knee
  slightly flexed 3 deg, ankle -3 deg), so the gait goes continuously to standing still.
* Above the fastest group up to 3.0 each point follows the base table's trend (the paper's
  range C) from the last group; an added point keeps its relative place between its
  neighbours.
* Temporal coefficients: Ds% = a + b fc (3.3, Ds = a Dc + b) fitted by least squares to the
  measured stance fractions (foot off) at the model's fc = sqrt(VR) / 1.346 of each group.
* Clinical pelvis tilt offset P (the anatomical pelvis frame) and, optionally, the amplitude
  scales of the Appendix A pelvis tilt / list / torsion and of the thorax torsion (3.5) are
  fitted to the measured pelvis angles and trunk rotation by linear least squares.

The command ``freewalk fit CURVES.csv -o table.json`` is :func:`add_fit_command` /
:func:`cmd_fit`.
"""

from __future__ import annotations

import argparse
import csv
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from freewalk.checks import FloatArray, check_height, check_range
from freewalk.errors import ParameterError, TableError
from freewalk.fitting.measured import (
    SPEED_GROUPS,
    GaitCurves,
    parse_curves,
    schwartz_spatiotemporal,
)
from freewalk.fitting.measured import group_vr as schwartz_group_vr
from freewalk.model.motor import VR_MAX, MotorLaws
from freewalk.model.trajectories import body
from freewalk.model.trajectories.hermite import periodic_hermite
from freewalk.model.trajectories.table import (
    CURVES,
    LCR_COEF_RANGE,
    LCR_EXPONENT_RANGE,
    ControlTable,
    load_table,
    table_from_dict,
)
from freewalk.walking.consistency import drift_samples

# --------------------------------------------------------------------------------------------
# Structure of the fitted curves


@dataclass(frozen=True)
class Role:
    """One control point of a fitted curve: the same extreme of the curve at every VR.

    Attributes
    ----------
    name : what the point is (shown in the table's description).
    kind : ``"max"``, ``"min"`` (an extreme of the data, used for the data start) or ``"any"``
        (a point whose start is the data's value in the middle of its window).
    window : allowed t% (may start below 0 or end above 1: the cycle is periodic).
    paper : index of the matching point in the base table's curve (its start and its trend
        above the last group), or None for a point the base table does not have.
    stance : the point's t% is tied to the support fraction, t% = Ds% + offset (Appendix B,
        the ankle point at RDs); the offset is fitted, one value for all VR.
    """

    name: str
    kind: str
    window: tuple[float, float]
    paper: int | None
    stance: bool = False


PAPER_STRUCTURE: dict[str, tuple[Role, ...]] = {
    "hip_flexion": (  # B.1, three points
        Role("flexion at heel strike (end of the loading plateau)", "max", (-0.15, 0.2), 0),
        Role("maximal extension (terminal stance)", "min", (0.35, 0.7), 1),
        Role("maximal flexion (terminal swing)", "max", (0.7, 0.98), 2),
    ),
    "knee_flexion": (  # B.2, four points
        Role("loading-response flexion", "max", (0.03, 0.3), 0),
        Role("mid-stance extension", "min", (0.2, 0.55), 1),
        Role("maximal flexion (swing)", "max", (0.6, 0.85), 2),
        Role("extension before heel strike", "min", (0.85, 1.05), 3),
    ),
    "ankle_flexion": (  # B.3, five points
        Role("heel strike", "any", (-0.1, 0.04), 0),
        Role("loading-response plantarflexion", "min", (0.0, 0.15), 1),
        Role("maximal dorsiflexion (stance)", "max", (0.3, 0.6), 2),
        Role("push-off plantarflexion (tied to Ds%)", "min", (0.5, 0.8), 3, stance=True),
        Role("swing dorsiflexion", "max", (0.7, 0.95), 4),
    ),
}
"""The paper's control points of each fitted curve (Appendix B), in cycle order."""

ADDABLE: dict[str, tuple[tuple[int, Role], ...]] = {
    "knee_flexion": ((2, Role("pre-swing (added)", "any", (0.4, 0.7), None)),),
    "ankle_flexion": ((2, Role("second rocker (added)", "any", (0.1, 0.4), None)),),
}
"""Candidate points (insert position, role) that :func:`fit_table` adds to a curve when the
data demand them: when the paper's points leave a residual above :data:`DEMAND_DEG`."""

DEMAND_DEG = 3.0
"""A residual larger than this anywhere in the cycle of some group is a feature the points
miss (the data's README: treat differences below about 3 deg as noise)."""

MEASURED_ANGLE = {
    "hip_flexion": "hip_flexion",
    "knee_flexion": "knee_flexion",
    "ankle_flexion": "ankle_dorsiflexion",
}
"""Table curve -> measured clinical angle (clinical.py: same sign; the hip adds P)."""

REST_ATTITUDE = {"hip_flexion": 0.0, "knee_flexion": 3.0, "ankle_flexion": -3.0}
"""The immobile attitude at VR = 0 (3.1, Fig. 4: the knee slightly flexed), degrees."""

MIN_GAP = 0.02
"""Smallest t% between consecutive control points (no jump, no zero-width segment)."""

STANCE_RANGE = (0.5, 0.95)
"""Allowed support fractions Ds% (motor.MotorLaws clips to this range)."""


# --------------------------------------------------------------------------------------------
# One curve, one group


@dataclass(frozen=True)
class CurveFit:
    """Fitted control points of one curve at one VR and the fit's RMSE (degrees)."""

    t: FloatArray
    y: FloatArray
    rmse: float
    max_abs: float
    """Largest |model - data| over the cycle, degrees."""


def hermite_values(cycle: FloatArray, t: FloatArray, y: FloatArray) -> FloatArray:
    """The zero-slope periodic Hermite curve (Appendix B) through (t, y) at ``cycle``."""
    return periodic_hermite(cycle, t, y)


def _project_order(t: FloatArray, fixed: FloatArray, gap: float) -> FloatArray:
    """Push free points forward (or, after a fixed point, keep them behind the next one) so
    that consecutive times differ by at least ``gap``."""
    out = t.copy()
    for j in range(1, out.size):
        if not fixed[j] and out[j] < out[j - 1] + gap:
            out[j] = out[j - 1] + gap
    for j in range(out.size - 2, -1, -1):
        if not fixed[j] and out[j] > out[j + 1] - gap:
            out[j] = out[j + 1] - gap
    return out


def fit_curve(
    cycle: FloatArray,
    values: FloatArray,
    roles: Sequence[Role],
    starts: Sequence[tuple[FloatArray, FloatArray]],
    tied_t: Mapping[int, float] | None = None,
) -> CurveFit:
    """Least-squares control points (t%, y) of one zero-slope Hermite curve (Appendix B).

    Parameters
    ----------
    cycle, values : (samples,) the measured curve.
    roles : the points, in cycle order (windows bound each t%).
    starts : initial (t, y) guesses, each (points,); the best local fit is kept.
    tied_t : point index -> fixed t% (the points tied to the support fraction).

    The points stay in cycle order, at least :data:`MIN_GAP` apart, within one period."""
    from scipy.optimize import least_squares  # imported here: the CLI starts without scipy

    n = len(roles)
    tied = dict(tied_t or {})
    fixed = np.array([j in tied for j in range(n)])
    free = np.flatnonzero(~fixed)
    lo_w = np.array([r.window[0] for r in roles])
    hi_w = np.array([r.window[1] for r in roles])
    for j, tj in tied.items():
        lo_w[j] = min(lo_w[j], tj)
        hi_w[j] = max(hi_w[j], tj)

    def unpack(p: FloatArray) -> tuple[FloatArray, FloatArray]:
        t = np.empty(n)
        t[free] = p[: free.size]
        for j, tj in tied.items():
            t[j] = tj
        return t, p[free.size :]

    def residuals(p: FloatArray) -> FloatArray:
        t, y = unpack(p)
        order = np.maximum(0.0, t[:-1] + MIN_GAP - t[1:])
        span = max(0.0, t[-1] - t[0] - 1.0 + MIN_GAP)
        return np.concatenate([hermite_values(cycle, t, y) - values, 1e3 * order, [1e3 * span]])

    lower = np.concatenate([lo_w[free], np.full(n, -180.0)])
    upper = np.concatenate([hi_w[free], np.full(n, 180.0)])
    scale = np.concatenate([np.full(free.size, 0.05), np.full(n, 10.0)])
    best: CurveFit | None = None
    for t0, y0 in starts:
        t_start = np.clip(np.asarray(t0, dtype=np.float64), lo_w, hi_w)
        for j, tj in tied.items():
            t_start[j] = tj
        t_start = np.clip(_project_order(t_start, fixed, MIN_GAP), lo_w, hi_w)
        p0 = np.concatenate([t_start[free], np.clip(y0, -179.0, 179.0)])
        p0 = np.clip(p0, lower + 1e-9, upper - 1e-9)
        sol = least_squares(residuals, p0, bounds=(lower, upper), x_scale=scale)
        t, y = unpack(np.asarray(sol.x, dtype=np.float64))
        t = _project_order(t, fixed, 0.5 * MIN_GAP)
        if (np.diff(t) < 0.5 * MIN_GAP - 1e-12).any() or t[-1] - t[0] > 1.0 - 0.5 * MIN_GAP:
            continue
        err = hermite_values(cycle, t, y) - values
        rmse = float(np.sqrt(np.mean(err**2)))
        if best is None or rmse < best.rmse:
            best = CurveFit(t=t, y=y.copy(), rmse=rmse, max_abs=float(np.abs(err).max()))
    if best is None:
        raise TableError("fit: no start gave control points in cycle order")
    return best


def data_start(
    cycle: FloatArray, values: FloatArray, roles: Sequence[Role]
) -> tuple[FloatArray, FloatArray]:
    """Initial points at the extremes the data shows inside each role's window."""
    xx = np.concatenate([cycle - 1.0, cycle, cycle + 1.0])
    yy = np.concatenate([values, values, values])
    t0, y0 = [], []
    for r in roles:
        inside = (xx >= r.window[0]) & (xx <= r.window[1])
        xs, ys = xx[inside], yy[inside]
        if xs.size == 0:
            mid = 0.5 * (r.window[0] + r.window[1])
            t0.append(mid)
            y0.append(float(np.interp(np.mod(mid, 1.0), cycle, values)))
            continue
        k = {"max": int(np.argmax(ys)), "min": int(np.argmin(ys))}.get(r.kind, xs.size // 2)
        t0.append(float(xs[k]))
        y0.append(float(ys[k]))
    return np.array(t0), np.array(y0)


def _base_start(
    base: ControlTable,
    name: str,
    vr: float,
    stance: float,
    roles: Sequence[Role],
    cycle: FloatArray,
    values: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """The base table's points at ``vr`` as a start; added points sit halfway between their
    neighbours, at the data's value there."""
    i, w = base.knot_weights(np.array([vr]))
    bt, by = base.points(name, i, w, np.array([stance]))
    bt, by = bt[:, 0], by[:, 0]
    t = np.full(len(roles), np.nan)
    y = np.full(len(roles), np.nan)
    for j, r in enumerate(roles):
        if r.paper is not None and r.paper < bt.size:
            t[j], y[j] = bt[r.paper], by[r.paper]
    for j, r in enumerate(roles):
        if np.isnan(t[j]):
            prev = t[j - 1] if j > 0 and not np.isnan(t[j - 1]) else r.window[0]
            nxt = t[j + 1] if j + 1 < len(roles) and not np.isnan(t[j + 1]) else r.window[1]
            t[j] = 0.5 * (prev + nxt)
            y[j] = float(np.interp(np.mod(t[j], 1.0), cycle, values))
    return t, y


# --------------------------------------------------------------------------------------------
# Linear fits: temporal coefficients, pelvis tilt offset, amplitude scales


def fit_spatial(vrs: FloatArray, lcr: FloatArray, base: MotorLaws) -> MotorLaws:
    """The spatial law LcR = c VR^e (3.2; the paper's c = 1.346, e = 1/2) through measured
    relative cycle lengths (twice the dimensionless step length), by least squares on the
    logarithms (equal relative errors). With a single group only ``c`` is fitted and ``e``
    is the base's. Raises :class:`ParameterError` if the law leaves the tables' ranges."""
    x, y = np.log(vrs), np.log(lcr)
    if vrs.size >= 2 and np.ptp(x) > 1e-6:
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
    return replace(base, lcr_coef=round(c, 5), lcr_exponent=round(float(e), 5))


def fit_temporal(vrs: FloatArray, stance: FloatArray, base: MotorLaws) -> MotorLaws:
    """Least-squares Ds% = a + b fc (3.3: Ds = a Dc + b) through measured stance fractions,
    fc that of free walking by the base's spatial law.

    With a single group only ``a`` is fitted and ``b`` is the base's. Raises
    :class:`ParameterError` if the result leaves the table's allowed ranges."""
    fc = base.fc(vrs)
    if vrs.size >= 2 and np.ptp(fc) > 1e-6:
        design = np.column_stack([np.ones_like(fc), fc])
        a, b = np.linalg.lstsq(design, stance, rcond=None)[0]
    else:
        b = base.ds_offset
        a = float(np.mean(stance - b * fc))
    if not (0.5 <= a <= 1.0 and -1.0 <= b <= 1.0):
        raise ParameterError(
            "stance", stance.tolist(),
            f"stance fractions giving Ds% = a + b fc with a in [0.5, 1] and b in [-1, 1] "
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
    return 0.0 if den < 1e-12 else max(0.0, float(np.dot(model, measured)) / den)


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
        # The amplitude from the zero-mean part (the offset is P's), then P from the means.
        s_tilt, p_groups = [], []
        for k, g in enumerate(groups):
            model = -body.pelvis_tilt(g.cycle, np.full_like(g.cycle, vrs[k]))
            measured = g.angles["pelvis_tilt"][0]
            s = 1.0
            if scale_body:
                s = _scale_fit(model - model.mean(), measured - measured.mean())
            s_tilt.append(s)
            p_groups.append(float(np.mean(measured - s * model)))
        p_offset = float(np.mean(p_groups))
        if scale_body:
            scales["pelvis_tilt"] = np.array(s_tilt)
    if not scale_body:
        return BodyFit(p_offset, scales)
    pairs = (
        ("pelvis_list", "pelvis_obliquity", body.pelvis_list),
        ("pelvis_torsion", "pelvis_rotation", body.pelvis_torsion),
    )
    for traj, angle, func in pairs:
        if all(angle in g.angles for g in groups):
            scales[traj] = np.array([
                _scale_fit(-func(g.cycle, np.full_like(g.cycle, vrs[k])), g.angles[angle][0])
                for k, g in enumerate(groups)
            ])
    if all("trunk_rotation" in g.angles for g in groups):
        vals = []
        for k, g in enumerate(groups):
            i, w = base.knot_weights(np.array([vrs[k]]))
            kt, ky = base.points("thorax_torsion", i, w, np.array([stances[k]]))
            model = -hermite_values(g.cycle, kt[:, 0], ky[:, 0])
            vals.append(_scale_fit(model, g.angles["trunk_rotation"][0]))
        scales["thorax_torsion"] = np.array(vals)
    return BodyFit(p_offset, scales)


# --------------------------------------------------------------------------------------------
# The whole table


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
        if np.diff(np.concatenate([c, [c[0] + 1.0]])).max() > 0.1 + 1e-9:
            raise TableError(
                f"curves: group {g!r}: samples must cover the whole cycle (gaps <= 0.1)"
            )
        check_range(f"vr[{g}]", group_vr[g], 0.0, VR_MAX, low_open=True, high_open=True,
                    unit="Tj/s")
    order = sorted(groups, key=lambda g: float(group_vr[g]))
    v = np.array([float(group_vr[g]) for g in order])
    if v.size > 1 and np.diff(v).min() < 0.02:
        k = int(np.argmin(np.diff(v)))
        raise ParameterError(
            f"vr[{order[k + 1]}]", v[k + 1],
            f"VRs at least 0.02 apart (vr[{order[k]}]={v[k]:g})",
        )
    return order


def _interp_rows(x_from: FloatArray, rows: FloatArray, x_to: FloatArray) -> FloatArray:
    """Linear interpolation of each row of ``rows`` (n, len(x_from)) to ``x_to``."""
    return np.array([np.interp(x_to, x_from, r) for r in np.atleast_2d(rows)])


def _base_coords(
    base: ControlTable, name: str, vr: float
) -> tuple[FloatArray, FloatArray]:
    i, w = base.knot_weights(np.array([vr]))
    st = base.laws.stance_fraction(base.laws.fc(np.array([vr])))
    t, y = base.points(name, i, w, st)
    return t[:, 0], y[:, 0]


def _extrapolate(
    fits: list[CurveFit],
    roles: Sequence[Role],
    base: ControlTable,
    name: str,
    vr_last: float,
    vr_top: float,
) -> tuple[FloatArray, FloatArray]:
    """Points at ``vr_top``: the base table's trend (the paper's range C) from the last
    group; an added point keeps its relative position between its neighbours."""
    last = fits[-1]
    n = len(roles)
    bt0, by0 = _base_coords(base, name, vr_last)
    bt1, by1 = _base_coords(base, name, vr_top)
    t = last.t.copy()
    y = last.y.copy()
    for j, r in enumerate(roles):
        if r.paper is not None and r.paper < bt0.size:
            t[j] += bt1[r.paper] - bt0[r.paper]
            y[j] += by1[r.paper] - by0[r.paper]
    for j, r in enumerate(roles):
        if r.paper is None or r.paper >= bt0.size:
            a, b = (j - 1) % n, (j + 1) % n
            ta, tb = last.t[a] - (j == 0), last.t[b] + (j == n - 1)
            ft = (last.t[j] - ta) / (tb - ta)
            dy = last.y[b] - last.y[a]
            ty_a, ty_b = t[a] - (j == 0), t[b] + (j == n - 1)
            t[j] = ty_a + ft * (ty_b - ty_a)
            if abs(dy) > 1e-6:
                y[j] = y[a] + (last.y[j] - last.y[a]) / dy * (y[b] - y[a])
            else:
                y[j] = y[a] + last.y[j] - last.y[a]
    lo = np.array([r.window[0] for r in roles])
    hi = np.array([r.window[1] for r in roles])
    return np.clip(t, lo, hi), y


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
    carry_legs : then move the hip and knee angles the least they can, against the measured
        curves, so that the legs carry the body by LcR with a still stance foot (the fit's
        consistency term, :func:`_carry_legs`).

    Returns
    -------
    The JSON-ready table (``table.py`` layout), already validated by ``table_from_dict``,
    with a ``fit`` entry recording the per-group RMSE and stance residuals.
    """
    struct = dict(PAPER_STRUCTURE if structure is None else structure)
    for curve in struct:
        if curve not in MEASURED_ANGLE:
            raise TableError(f"structure: cannot fit curve {curve!r}; fitted: "
                             f"{sorted(MEASURED_ANGLE)}")
    order = _check_groups(groups, group_vr, max(len(r) for r in struct.values()) + 1)
    vrs = np.array([float(group_vr[g]) for g in order])
    curves = [groups[g] for g in order]

    # 3.2: the spatial law from the measured step lengths.
    laws = base.laws
    if step_length is not None:
        unknown = sorted(set(step_length) - set(groups))
        if unknown:
            raise ParameterError("step_length", unknown, f"lengths for known groups {order}")
        for g, s in step_length.items():
            check_range(f"step_length[{g}]", s, 0.05, 2.0, unit="Tj")
        used = [g for g in order if g in step_length]
        if used:
            laws = fit_spatial(np.array([float(group_vr[g]) for g in used]),
                               2.0 * np.array([float(step_length[g]) for g in used]), laws)

    # 3.3: temporal coefficients from the measured stance fractions.
    measured_stance: dict[str, float] = {}
    if stance is not None:
        unknown = sorted(set(stance) - set(groups))
        if unknown:
            raise ParameterError("stance", unknown, f"fractions for known groups {order}")
        for g, s in stance.items():
            check_range(f"stance[{g}]", s, *STANCE_RANGE)
            measured_stance[g] = float(s)
    if measured_stance:
        used = [g for g in order if g in measured_stance]
        temporal = fit_temporal(
            np.array([float(group_vr[g]) for g in used]),
            np.array([measured_stance[g] for g in used]),
            laws,
        )
    else:
        temporal = laws
    model_stance = np.asarray(temporal.stance_fraction(temporal.fc(vrs)), dtype=np.float64)

    # Appendix A / 3.5: P and amplitude scales.
    bfit = fit_body(curves, vrs, base, model_stance, scale_body)
    p_offset = base.pelvis_tilt_offset if bfit.pelvis_tilt_offset is None else (
        bfit.pelvis_tilt_offset)

    # Knots: 0, the groups, the top; plus the base's knots (for the curves carried over).
    top = max(VR_MAX, float(base.vr_knots[-1]))
    fit_knots = np.concatenate([[0.0], vrs, [top]])
    # Below the slowest group the angles go to rest like the stride does, as sqrt(VR)
    # (the paper's LcR = 1.346 sqrt(VR)), not linearly: knots in between carry that law.
    low = float(vrs[0]) * LOW_FRACTIONS
    knots = np.unique(np.concatenate([fit_knots, base.vr_knots, low]))
    knots = knots[np.concatenate([[True], np.diff(knots) > 1e-6])]
    stance_top = float(temporal.stance_fraction(temporal.fc(np.array(top))))
    stance_zero = float(temporal.stance_fraction(temporal.fc(np.array(0.0))))

    out_curves: dict[str, list[dict[str, Any]]] = {}
    rmse: dict[str, dict[str, float]] = {g: {} for g in order}
    max_abs: dict[str, dict[str, float]] = {g: {} for g in order}
    offsets: dict[str, float] = {}
    added: dict[str, str] = {}
    used_structure: dict[str, tuple[Role, ...]] = {}
    for curve, paper_roles in struct.items():
        angle = MEASURED_ANGLE[curve]
        shift = p_offset if curve == "hip_flexion" else 0.0
        targets = [c.angles[angle][0] - shift for c in curves]
        roles = tuple(paper_roles)
        fits, tied = _fit_curve_groups(base, curve, roles, curves, targets, vrs, model_stance)
        worst = max(f.max_abs for f in fits)
        if structure is None and worst > DEMAND_DEG:
            # The paper's points miss a feature: try the candidate points (Appendix B keeps
            # the points at the extremes; an added one must lower the worst residual).
            for pos, role in ADDABLE.get(curve, ()):
                trial = roles[:pos] + (role,) + roles[pos:]
                f2, t2 = _fit_curve_groups(base, curve, trial, curves, targets, vrs,
                                           model_stance)
                w2 = max(f.max_abs for f in f2)
                if w2 < worst:
                    added[curve] = (
                        f"{role.name.replace(' (added)', '')}: with the paper's points the "
                        f"largest residual was {worst:.1f} deg (> {DEMAND_DEG:g}), "
                        f"with it {w2:.1f} deg"
                    )
                    roles, fits, tied, worst = trial, f2, t2, w2
        for j, off in tied.items():
            offsets[f"{curve}:{j}"] = off
        for g, f in zip(order, fits, strict=True):
            rmse[g][angle] = f.rmse
            max_abs[g][angle] = f.max_abs
        tied_idx = sorted(tied)
        t_top, y_top = _extrapolate(fits, roles, base, curve, float(vrs[-1]), top)
        if curve == "hip_flexion":
            # Beyond the data the hip's range grows like the stride, as sqrt(VR) (it does so
            # across the measured groups), so that the legs keep up with LcR.
            y_last = fits[-1].y
            mid = 0.5 * (y_last.max() + y_last.min())
            y_top = mid + (y_last - mid) * np.sqrt(top / float(vrs[-1]))
        t_rows = np.column_stack([fits[0].t, *[f.t for f in fits], t_top])
        y_rows = np.column_stack(
            [np.full(len(roles), REST_ATTITUDE[curve]), *[f.y for f in fits], y_top])
        for j in tied_idx:  # the tied points' times at the end knots
            t_rows[j, 0] = stance_zero + tied[j]
            t_rows[j, -1] = stance_top + tied[j]
        fixed = np.array([r.stance for r in roles])
        t_rows[:, 0] = _project_order(t_rows[:, 0], fixed, MIN_GAP)
        t_rows[:, -1] = _project_order(t_rows[:, -1], fixed, MIN_GAP)
        rest = np.full(len(roles), REST_ATTITUDE[curve])
        grow = np.sqrt(LOW_FRACTIONS)
        curve_knots = np.concatenate([[0.0], low, fit_knots[1:]])
        t_rows = np.column_stack([t_rows[:, :1], np.repeat(t_rows[:, 1:2], low.size, axis=1),
                                  t_rows[:, 1:]])
        y_low = rest[:, None] + (y_rows[:, 1:2] - rest[:, None]) * grow[None, :]
        y_rows = np.column_stack([y_rows[:, :1], y_low, y_rows[:, 1:]])
        t_all = _interp_rows(curve_knots, t_rows, knots)
        y_all = _interp_rows(curve_knots, y_rows, knots)
        pts: list[dict[str, Any]] = []
        for j, r in enumerate(roles):
            t_spec: Any = (
                {"stance": round(tied[j], 4)} if r.stance
                else [round(float(v), 4) for v in t_all[j]]
            )
            pts.append({"t": t_spec, "y": [round(float(v), 3) for v in y_all[j]]})
        out_curves[curve] = pts
        used_structure[curve] = roles

    # Curves carried over from the base (exactly: its knots are among ours), and the thorax.
    for curve in CURVES:
        if curve in out_curves:
            continue
        out_curves[curve] = _resample_curve(base, curve, knots)
    scale_rows = {k: np.concatenate([[v[0]], v, [v[-1]]]) for k, v in bfit.scales.items()}
    if "thorax_torsion" in scale_rows:
        s_fit = scale_rows.pop("thorax_torsion")  # (fit knots,)
        thorax = _resample_curve(base, "thorax_torsion", fit_knots)
        for p in thorax:
            y = np.asarray(p["y"], dtype=np.float64) * s_fit
            p["y"] = [round(float(v), 3) for v in np.interp(knots, fit_knots, y)]
            if not isinstance(p["t"], dict):
                p["t"] = [round(float(v), 4) for v in np.interp(knots, fit_knots, p["t"])]
        out_curves["thorax_torsion"] = thorax
    body_scale = {
        k: [round(float(v), 4) for v in np.interp(knots, fit_knots, row)]
        for k, row in scale_rows.items()
    }
    for k, row in base.body_scale.items():  # base scales not refitted are carried over
        if k not in body_scale:
            body_scale[k] = [round(float(v), 4) for v in np.interp(knots, base.vr_knots, row)]

    stance_report = {
        g: {
            "measured": measured_stance[g],
            "model": round(float(model_stance[k]), 4),
            "residual": round(float(model_stance[k]) - measured_stance[g], 4),
        }
        for k, g in enumerate(order) if g in measured_stance
    }
    if description is None:
        description = _describe(used_structure, added, base)
    if source is None:
        source = f"freewalk.fitting.fit from the base table {base.name!r}"
    table: dict[str, Any] = {
        "name": name,
        "description": description,
        "source": source,
        "vr_knots": [float(k) for k in knots],
        "temporal": {"ds_slope": round(temporal.ds_slope, 5),
                     "ds_offset": round(temporal.ds_offset, 5)},
        "spatial": {"lcr_coef": temporal.lcr_coef, "lcr_exponent": temporal.lcr_exponent},
        "clinical": {"pelvis_tilt_offset_deg": round(float(p_offset), 3)},
        "shoulder_flexion": {"offset_deg": base.shoulder_offset,
                             "amplitude_per_vr": base.shoulder_amplitude_per_vr},
        "body_scale": body_scale,
        "curves": {c: out_curves[c] for c in CURVES},
        "fit": {
            "groups": {g: {"vr": round(float(vrs[k]), 4),
                           "rmse_deg": {a: round(v, 3) for a, v in rmse[g].items()},
                           **({"stance": stance_report[g]} if g in stance_report else {})}
                       for k, g in enumerate(order)},
            "stance_offsets": {k: round(v, 4) for k, v in offsets.items()},
            "points_added": added,
            "max_residual_deg": {g: {a: round(v, 3) for a, v in max_abs[g].items()}
                                 for g in order},
        },
    }
    if not body_scale:
        del table["body_scale"]
    fitted = table_from_dict(json.loads(json.dumps(table)), f"fitted table {name!r}")
    if carry_legs:
        measured = {float(v): (c.cycle, {
            "hip_flexion": c.angles["hip_flexion"][0] - p_offset,
            "knee_flexion": c.angles["knee_flexion"][0],
            "ankle_flexion": c.angles["ankle_dorsiflexion"][0]})
            for v, c in zip(vrs, curves, strict=True)}
        _carry_legs(table, fitted, measured)
        table_from_dict(json.loads(json.dumps(table)), f"fitted table {name!r}")
    return table


def _rms(r: FloatArray) -> float:
    return round(float(np.sqrt(np.mean(r * r))), 3)


STILL_WEIGHT = 40.0
"""Weight (degrees per unit) of the stance ankle's mean drift (a fraction of the body's
speed) against the angles' residuals in :func:`_carry_legs`: a drift of 1 % weighs as much
as 0.4 deg on every sample of the curves."""
SHAPE_WEIGHT = 10.0
"""Weight (degrees per unit) of the drift's variation over the mid-support."""


CARRIED = ("hip_flexion", "knee_flexion", "ankle_flexion")
"""The curves :func:`_carry_legs` moves."""


def _carry_legs(table: dict[str, Any], fitted: ControlTable,
                measured: Mapping[float, tuple[FloatArray, dict[str, FloatArray]]]) -> None:
    """Move the leg angles of every VR knot (in place, in ``table``) the least they can so
    that the stance leg carries the body by LcR with a still foot on the floor.

    Least squares (``scipy.optimize.least_squares``) of each knot's hip, knee and ankle
    values (their times kept): the curves' residuals against the measured mean curves at a
    group's knot (``measured``: VR -> (cycle, {curve: target in the model's convention})),
    against the knot's own fitted curves elsewhere; plus the stance foot's consistency
    (:mod:`freewalk.walking.consistency`): the ankle's mean drift over the mid-support
    (:data:`STILL_WEIGHT`) and its variation (:data:`SHAPE_WEIGHT`). Records the drift and
    the RMSE at each group before and after in ``fit.carried_legs``.

    Not used for the shipped ``calibrated`` table: it meets the drift target, but the
    corrected walk then measures further from the data (docs/validation.md)."""
    from scipy.optimize import least_squares

    sizes = [fitted.curves[c].y.shape[0] for c in CARRIED]
    cuts = np.cumsum(sizes)[:-1]
    new_y = {c: fitted.curves[c].y.copy() for c in CARRIED}
    grid = np.linspace(0.0, 1.0, 51)
    report: dict[str, dict[str, float]] = {}
    for k, vr in enumerate(fitted.vr_knots):
        if vr <= 0.0:
            continue
        i, w = fitted.knot_weights(np.array([vr]))
        stance = fitted.laws.stance_fraction(fitted.laws.fc(np.array([vr])))
        times = {c: fitted.points(c, i, w, stance)[0][:, 0] for c in CARRIED}
        cycle, targets = measured.get(float(vr), (grid, {
            c: hermite_values(grid, times[c], fitted.curves[c].y[:, k]) for c in CARRIED}))

        def with_y(y: FloatArray, k: int = k) -> ControlTable:
            curves = dict(fitted.curves)
            for c, part in zip(CARRIED, np.split(y, cuts), strict=True):
                ys = curves[c].y.copy()
                ys[:, k] = part
                curves[c] = replace(curves[c], y=ys)
            return replace(fitted, curves=curves)

        def residuals(y: FloatArray, vr: float = float(vr), cycle: FloatArray = cycle,
                      targets: dict[str, FloatArray] = targets,
                      times: dict[str, FloatArray] = times) -> FloatArray:
            angles = np.concatenate([hermite_values(cycle, times[c], part) - targets[c]
                                     for c, part in zip(CARRIED, np.split(y, cuts),
                                                        strict=True)])
            drift = drift_samples(with_y(y), vr)
            mean = float(np.mean(drift))
            return np.concatenate([angles, [STILL_WEIGHT * mean * np.sqrt(angles.size)],
                                   SHAPE_WEIGHT * (drift - mean)])

        start = np.concatenate([fitted.curves[c].y[:, k] for c in CARRIED])
        y = least_squares(residuals, start, diff_step=1e-4).x
        for c, part in zip(CARRIED, np.split(y, cuts), strict=True):
            new_y[c][:, k] = part
        if float(vr) in measured:
            n = cycle.size
            before, after = residuals(start), residuals(y)
            entry = {"drift_before": round(float(np.mean(drift_samples(fitted, float(vr)))), 4),
                     "drift_after": round(float(np.mean(drift_samples(with_y(y), float(vr)))),
                                          4)}
            for m, c in enumerate(CARRIED):
                entry[f"{c}_rmse_before"] = _rms(before[m * n:(m + 1) * n])
                entry[f"{c}_rmse_after"] = _rms(after[m * n:(m + 1) * n])
            report[f"{vr:.4f}"] = entry
    for curve, y_all in new_y.items():
        for j, point in enumerate(table["curves"][curve]):
            point["y"] = [round(float(v), 3) for v in y_all[j]]
    table["fit"]["carried_legs"] = report


def _fit_curve_groups(
    base: ControlTable,
    curve: str,
    roles: Sequence[Role],
    curves: Sequence[GaitCurves],
    targets: Sequence[FloatArray],
    vrs: FloatArray,
    stances: FloatArray,
) -> tuple[list[CurveFit], dict[int, float]]:
    """Fit one curve at every group; points tied to the support fraction get one offset from
    Ds% for all VR (the mean over the free fits), then the groups are refitted with it."""
    fits = _fit_groups(base, curve, roles, curves, targets, vrs, stances, None)
    tied = {
        j: float(np.mean(np.array([f.t[j] for f in fits]) - stances))
        for j, r in enumerate(roles) if r.stance
    }
    if tied:
        fits = _fit_groups(base, curve, roles, curves, targets, vrs, stances, tied)
    return fits, tied


def _fit_groups(
    base: ControlTable,
    curve: str,
    roles: Sequence[Role],
    curves: Sequence[GaitCurves],
    targets: Sequence[FloatArray],
    vrs: FloatArray,
    stances: FloatArray,
    tied_offsets: Mapping[int, float] | None,
) -> list[CurveFit]:
    """Fit one curve at every group, slowest first; each group also starts from the
    previous group's solution (continuation keeps the points' roles consistent)."""
    fits: list[CurveFit] = []
    for k, c in enumerate(curves):
        starts = [
            _base_start(base, curve, float(vrs[k]), float(stances[k]), roles, c.cycle,
                        targets[k]),
            data_start(c.cycle, targets[k], roles),
        ]
        if fits:
            starts.append((fits[-1].t, fits[-1].y))
        tied = None
        if tied_offsets is not None:
            tied = {j: float(stances[k]) + off for j, off in tied_offsets.items()}
        fits.append(fit_curve(c.cycle, targets[k], roles, starts, tied))
    return fits


LOW_FRACTIONS = np.array([0.1, 0.25, 0.45, 0.7])
"""Knots below the slowest measured group, as fractions of its VR."""


def _resample_curve(base: ControlTable, curve: str, knots: FloatArray) -> list[dict[str, Any]]:
    """The base table's curve at ``knots`` (exact where ``knots`` holds the base's knots)."""
    c = base.curves[curve]
    pts: list[dict[str, Any]] = []
    for j in range(c.y.shape[0]):
        y = np.interp(knots, base.vr_knots, c.y[j])
        t_spec: Any
        if np.isnan(c.stance[j]):
            t_spec = [round(float(v), 9) for v in np.interp(knots, base.vr_knots, c.t[j])]
        else:
            t_spec = {"stance": float(c.stance[j])}
        pts.append({"t": t_spec, "y": [round(float(v), 9) for v in y]})
    return pts


def _describe(
    struct: Mapping[str, Sequence[Role]], added: Mapping[str, str], base: ControlTable
) -> str:
    parts = []
    for curve, roles in struct.items():
        names = "; ".join(r.name for r in roles)
        why = f"; point added where the data demand it -- {added[curve]}" if curve in added else (
            "; the paper's points")
        parts.append(f"{curve}: {len(roles)} points ({names}{why})")
    return (
        "Control points fitted by freewalk.fitting to measured mean curves: per speed group, least "
        "squares of the points' t% and angle, zero-slope Hermite through the curves' extremes "
        "(Appendix B). " + " | ".join(parts) + ". VR knots at 0, at each group's VR and at 3.0 "
        f"(plus the base table's, {base.name}, so its toe and elbow curves are unchanged); "
        "VR = 0 is the rest attitude (hip 0, knee 3, ankle -3 deg; 3.1, Fig. 4); above the "
        "fastest group each point follows the base table's trend (the paper's range C). "
        "Ds% = a + b fc fitted to the measured stance fractions (3.3); the clinical pelvis "
        "tilt offset P fitted to the mean measured pelvis tilt; the amplitudes of the pelvis "
        "tilt/list/torsion (Appendix A, body_scale) and of the thorax torsion scaled to the "
        "measured curves by least squares; toe, elbow and shoulder from the base table."
    )


def table_json(table: Mapping[str, Any]) -> str:
    """The table as JSON text laid out like the shipped tables: one line per control point."""
    lines = ["{"]
    items = list(table.items())
    for k, (key, value) in enumerate(items):
        end = "," if k < len(items) - 1 else ""
        if key == "curves" and isinstance(value, Mapping):
            lines.append('  "curves": {')
            names = list(value)
            for m, curve in enumerate(names):
                lines.append(f"    {json.dumps(curve)}: [")
                pts = value[curve]
                for j, pt in enumerate(pts):
                    sep = "," if j < len(pts) - 1 else ""
                    lines.append(f"      {json.dumps(pt)}{sep}")
                lines.append("    ]" + ("," if m < len(names) - 1 else ""))
            lines.append("  }" + end)
        elif key in ("body_scale", "fit") and isinstance(value, Mapping):
            lines.append(f"  {json.dumps(key)}: {{")
            sub = list(value.items())
            for m, (k2, v2) in enumerate(sub):
                sep = "," if m < len(sub) - 1 else ""
                lines.append(f"    {json.dumps(k2)}: {json.dumps(v2)}{sep}")
            lines.append("  }" + end)
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}{end}")
    lines.append("}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------------------------
# Command line: freewalk fit CURVES.csv -o table.json


def parse_assignments(text: str | None, option: str) -> dict[str, float]:
    """Parse ``GROUP=VALUE,GROUP=VALUE`` (the --vr and --stance options)."""
    out: dict[str, float] = {}
    if text is None:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        group, sep, value = item.partition("=")
        if not sep or not group.strip():
            raise ParameterError(option, item, "GROUP=NUMBER items separated by commas")
        try:
            out[group.strip()] = float(value)
        except ValueError as exc:
            raise ParameterError(f"{option} {group.strip()}", value, "a number") from exc
    return out


MAX_CURVES_BYTES = 64 * 2**20
"""Largest curves CSV read (the shipped Schwartz 2008 file is 0.2 MB)."""

CURVES_COLUMNS = "speed_group, angle, cycle, mean_deg, sd_deg"


def read_curves_file(path: str | Path) -> dict[str, GaitCurves]:
    """Read the curves CSV of ``freewalk fit`` (format in docs/formats.md).

    Raises :class:`TableError` naming the file for a missing, unreadable, oversized, binary
    or non-UTF-8 file, for text the CSV reader cannot split (a field over its limit), and
    for every malformed row (:func:`freewalk.fitting.measured.parse_curves`)."""
    p = Path(path)
    name = f"curves={str(path)!r}"
    expected = f"expected a CSV text file with columns {CURVES_COLUMNS}"
    if not p.is_file():
        raise TableError(f"{name}: no such file")
    try:
        size = p.stat().st_size
        if size > MAX_CURVES_BYTES:
            raise TableError(f"{name}: {size} bytes, more than {MAX_CURVES_BYTES} ({expected})")
        data = p.read_bytes()
    except OSError as exc:
        raise TableError(f"{name}: cannot be read ({exc.strerror or exc})") from exc
    if b"\0" in data:
        raise TableError(f"{name}: a binary file (NUL bytes); {expected}")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TableError(f"{name}: not UTF-8 text (byte {exc.start}); {expected}") from exc
    try:
        return parse_curves(text, str(p))
    except csv.Error as exc:
        raise TableError(f"{name}: not a CSV file ({exc}); {expected}") from exc


def add_fit_command(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``freewalk fit`` on an argparse subparsers object (handler in ``func``)."""
    p = subparsers.add_parser(
        "fit", help="fit a control-point table to measured gait curves (Appendix B), JSON"
    )
    p.add_argument("curves", help=f"CSV with columns {CURVES_COLUMNS} (docs/formats.md)")
    p.add_argument("-o", "--output", required=True, help="FILE.json")
    p.add_argument("--vr", help="GROUP=VR,... (default for the Schwartz 2008 group names: "
                   "from the shipped spatio-temporal data at --height)")
    p.add_argument("--stance", help="GROUP=FRACTION,... measured stance fractions (default "
                   "for the Schwartz group names: the shipped foot-off fractions)")
    p.add_argument("--step-length", help="GROUP=LENGTH,... measured step lengths in leg "
                   "lengths, to fit the spatial law LcR = c VR^e (3.2); 'measured': the shipped "
                   "Schwartz 2008 ones for its group names (default: keep the base's law)")
    p.add_argument("--carry-legs", action="store_true",
                   help="move the hip, knee and ankle angles the least they can so that the "
                   "uncorrected stance foot stays still (freewalk.walking.consistency)")
    p.add_argument("--height", type=float, default=1.75,
                   help="body height H, m, for the default VRs (0.5..2.5)")
    p.add_argument("--name", help="name of the fitted table (default: the output's stem)")
    p.add_argument("--base", default="boulic1990",
                   help="table to start from and to keep the unfitted curves of")
    p.set_defaults(func=cmd_fit)


def cmd_fit(args: argparse.Namespace) -> int:
    """``freewalk fit``: validate every input, fit, write the table atomically."""
    from freewalk.io.atomic import atomic_output, check_output

    height = float(check_height(args.height))
    out = check_output(args.output, (".json",))
    groups = read_curves_file(args.curves)
    vr = parse_assignments(args.vr, "--vr")
    stance = parse_assignments(args.stance, "--stance")
    measured = args.step_length == "measured"
    steps = {} if measured else parse_assignments(args.step_length, "--step-length")
    known = set(SPEED_GROUPS)
    schwartz_vr = schwartz_group_vr(height)
    foot_off = schwartz_spatiotemporal().get("foot_off_fraction", {})
    measured_steps = schwartz_spatiotemporal().get("step_length_dimensionless", {})
    for g in groups:
        if g not in vr and g in known:
            vr[g] = schwartz_vr[g]
        if args.stance is None and g in known and g in foot_off:
            stance[g] = foot_off[g]
        if measured and g in known and g in measured_steps:
            steps[g] = measured_steps[g]
    for g in list(vr):
        if g not in groups:
            raise ParameterError(f"--vr {g}", vr[g], f"a group of the CSV: {sorted(groups)}")
    missing = sorted(g for g in groups if g not in vr)
    if missing:
        raise ParameterError(
            "--vr", ",".join(missing),
            "a VR for every group of the CSV; missing for " + ", ".join(missing),
        )
    base = load_table(args.base)
    table = fit_table(
        groups, vr, stance or None, name=args.name or Path(out).stem, base=base,
        source=f"freewalk fit {Path(args.curves).name} (base {base.name})",
        step_length=steps or None, carry_legs=args.carry_legs,
    )
    text = table_json(table)
    with atomic_output(out) as tmp:
        tmp.write_text(text)
    for g, info in table["fit"]["groups"].items():
        errs = ", ".join(f"{a} {v:.2f}" for a, v in info["rmse_deg"].items())
        print(f"{g}: VR {info['vr']:.3f}, RMSE deg: {errs}")
    print(out)
    return 0
