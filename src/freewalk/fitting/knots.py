"""The fitted table's VR knots and its curves' rows at every knot (Appendix B: every
coordinate linear in VR between knots).

From the points fitted at the measured groups (:mod:`freewalk.fitting.points`) to a table:

* VR = 0, the rest attitude (3.1, Fig. 4; :data:`REST_ATTITUDE`), the gait going continuously
  to standing still; between 0 and the slowest group the angles grow from rest as sqrt(VR),
  like the stride (the paper's LcR = 1.346 sqrt(VR)), on knots at :data:`LOW_FRACTIONS` of
  the slowest group's VR.
* Above the fastest group up to VR_MAX = 3.0 each point follows the base table's trend (the
  paper's range C); an added point keeps its relative place between its neighbours; the
  hip's range grows like the stride.
* The curves that are not fitted (toe, elbow) are the base table's, exactly (its knots are
  among the table's); the thorax torsion is the base's scaled per group (3.5).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.fitting.laws import BodyFit
from freewalk.fitting.points import (
    ANGLE_DIGITS,
    EXACT_DIGITS,
    MIN_GAP,
    SCALE_DIGITS,
    T_DIGITS,
    CurveFit,
    LegFit,
    Role,
    project_order,
)
from freewalk.model.motor import VR_MAX, MotorLaws
from freewalk.model.trajectories.table import CURVES, ControlTable

REST_ATTITUDE = {"hip_flexion": 0.0, "knee_flexion": 3.0, "ankle_flexion": -3.0}
"""The immobile attitude at VR = 0 (3.1, Fig. 4: the knee slightly flexed), degrees."""

LOW_FRACTIONS = np.array([0.1, 0.25, 0.45, 0.7])
"""Knots below the slowest measured group, as fractions of its VR."""

KNOT_MERGE = 1e-6
"""Knots closer than this, Tj/s, are one knot (a group's VR on a base table's knot)."""

FLAT_NEIGHBOURS_DEG = 1e-6
"""Below this angle between an added point's neighbours, degrees, the point keeps its
offset from them above the last group instead of its relative place."""


@dataclass(frozen=True)
class Knots:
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
    def build(cls, vrs: FloatArray, base: ControlTable, laws: MotorLaws) -> Knots:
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


def interp_rows(x_from: FloatArray, rows: FloatArray, x_to: FloatArray) -> FloatArray:
    """Linear interpolation of each row of ``rows`` (n, len(x_from)) to ``x_to``."""
    return np.array([np.interp(x_to, x_from, r) for r in np.atleast_2d(rows)])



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


def _fit_knot_rows(curve: str, leg: LegFit, base: ControlTable, vr_last: float,
                   knots: Knots) -> tuple[FloatArray, FloatArray]:
    """The points' (t, y) at ``knots.fit`` (points, 0 + groups + top): rest at 0, the fits,
    the extrapolation at the top; tied times by Ds% at the end knots."""
    fits, roles, tied = leg.fits, leg.roles, leg.tied
    t_top, y_top = _extrapolate(fits[-1], roles, base, curve, vr_last, knots.top)
    if curve == "hip_flexion":
        # Beyond the data the hip's range grows like the stride, as sqrt(VR) (it does so
        # across the measured groups), so that the legs keep up with LcR.
        y_last = fits[-1].y
        mid = 0.5 * (y_last.max() + y_last.min())
        y_top = mid + (y_last - mid) * np.sqrt(knots.top / vr_last)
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


def leg_points(curve: str, leg: LegFit, base: ControlTable, vr_last: float,
               knots: Knots) -> list[dict[str, Any]]:
    """The curve's JSON points at every knot of the table (``vr_last``: the fastest
    group's VR). Between 0 and the slowest group
    the angles grow from rest as sqrt(VR) (the ``low`` knots), the times stay the slowest
    group's."""
    t_rows, y_rows = _fit_knot_rows(curve, leg, base, vr_last, knots)
    low = knots.low
    rest = np.full(len(leg.roles), REST_ATTITUDE[curve])
    grow = np.sqrt(LOW_FRACTIONS)
    curve_knots = np.concatenate([[0.0], low, knots.fit[1:]])
    t_rows = np.column_stack([t_rows[:, :1], np.repeat(t_rows[:, 1:2], low.size, axis=1),
                              t_rows[:, 1:]])
    y_low = rest[:, None] + (y_rows[:, 1:2] - rest[:, None]) * grow[None, :]
    y_rows = np.column_stack([y_rows[:, :1], y_low, y_rows[:, 1:]])
    t_all = interp_rows(curve_knots, t_rows, knots.all)
    y_all = interp_rows(curve_knots, y_rows, knots.all)
    pts: list[dict[str, Any]] = []
    for j, r in enumerate(leg.roles):
        t_spec: Any = (
            {"stance": round(leg.tied[j], T_DIGITS)} if r.stance
            else [round(float(v), T_DIGITS) for v in t_all[j]]
        )
        pts.append({"t": t_spec, "y": [round(float(v), ANGLE_DIGITS) for v in y_all[j]]})
    return pts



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


def _scaled_thorax(base: ControlTable, scale: FloatArray, knots: Knots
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


def unfitted_curves(base: ControlTable, bfit: BodyFit, knots: Knots,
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
