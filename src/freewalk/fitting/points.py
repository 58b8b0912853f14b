"""The control points of a fitted curve: their roles (Appendix B) and their least-squares fit
to one measured mean curve at one speed group.

Each flexion trajectory of Appendix B is a zero-slope periodic Hermite curve through a few
control points placed at the curve's extremes. A :class:`Role` names one such point (the same
extreme at every VR) and bounds its t%; :func:`fit_curve` moves the points' t% and angle to
the data from several starts (:func:`data_start`, :func:`base_start`, the previous group's
solution) and keeps the best, the points in cycle order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.errors import TableError
from freewalk.fitting.measured import NOISE_DEG
from freewalk.model.trajectories.hermite import periodic_hermite
from freewalk.model.trajectories.table import ControlTable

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
    kind: Literal["max", "min", "any"]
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
"""The paper's control points of each fitted curve (Appendix B), in cycle order; the windows
are the t% ranges, cycles, over which each extreme moves in the paper's figures and in the
measured curves."""

ADDABLE: dict[str, tuple[tuple[int, Role], ...]] = {
    "knee_flexion": ((2, Role("pre-swing (added)", "any", (0.4, 0.7), None)),),
    "ankle_flexion": ((2, Role("second rocker (added)", "any", (0.1, 0.4), None)),),
}
"""Candidate points (insert position, role) that :func:`freewalk.fitting.fit.fit_table` adds
to a curve when the data demand them: when the paper's points leave a residual above
:data:`DEMAND_DEG`."""

DEMAND_DEG = NOISE_DEG
"""A residual larger than this anywhere in the cycle of some group is a feature the points
miss (degrees: the data's noise level)."""

# --------------------------------------------------------------------------------------------
# The least-squares problem

MIN_GAP = 0.02
"""Smallest t% between consecutive control points, cycles (no jump, no zero-width segment)."""
ACCEPT_GAP = 0.5 * MIN_GAP
"""Smallest t% between consecutive points of an accepted solution, cycles: the solver meets
the order constraint as a penalty, so a solution may fall short of :data:`MIN_GAP`; one
closer than half of it (after projection) is rejected."""
GAP_SLACK = 1e-12
"""Rounding slack, cycles, of the acceptance test."""
ORDER_WEIGHT = 1e3
"""Weight, degrees per cycle, of the penalties that keep the points in cycle order and within
one period: a thousand times an angle residual, so the solution keeps the order."""
ANGLE_BOUND_DEG = 180.0
"""Bound of a fitted control point's angle, degrees (a joint angle lies within +-180)."""
START_ANGLE_DEG = ANGLE_BOUND_DEG - 1.0
"""Starts' angles are clipped to +- this, degrees: inside the bounds, as the solver needs."""
START_MARGIN = 1e-9
"""Distance kept between a start and the bounds (the solver needs a strictly inner start)."""
T_SCALE = 0.05
"""Typical move of a point's t%, cycles (the solver's ``x_scale``)."""
Y_SCALE_DEG = 10.0
"""Typical move of a point's angle, degrees (the solver's ``x_scale``)."""


@dataclass(frozen=True)
class CurveFit:
    """Fitted control points of one curve at one VR and the fit's RMSE (degrees)."""

    t: FloatArray
    y: FloatArray
    rmse: float
    max_abs: float
    """Largest |model - data| over the cycle, degrees."""


@dataclass(frozen=True)
class LegFit:
    """One leg curve fitted at every group: its points' roles, the fits in VR order, the
    offsets from Ds% of the tied points, and why a point was added (None: none was)."""

    roles: tuple[Role, ...]
    fits: list[CurveFit]
    tied: dict[int, float]
    added: str | None



def project_order(t: FloatArray, fixed: BoolArray, gap: float) -> FloatArray:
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


@dataclass(frozen=True, eq=False)
class _CurveProblem:
    """The unknowns of one curve's fit: the free points' t% then every point's angle."""

    cycle: FloatArray
    values: FloatArray
    tied: dict[int, float]
    fixed: BoolArray
    free: IntArray
    lo_w: FloatArray
    hi_w: FloatArray

    @classmethod
    def build(cls, cycle: FloatArray, values: FloatArray, roles: Sequence[Role],
              tied: dict[int, float]) -> _CurveProblem:
        """The problem of ``roles`` (windows widened to hold the tied times)."""
        n = len(roles)
        fixed = np.array([j in tied for j in range(n)])
        lo_w = np.array([r.window[0] for r in roles])
        hi_w = np.array([r.window[1] for r in roles])
        for j, tj in tied.items():
            lo_w[j] = min(lo_w[j], tj)
            hi_w[j] = max(hi_w[j], tj)
        return cls(cycle, values, tied, fixed, np.flatnonzero(~fixed), lo_w, hi_w)

    def unpack(self, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        t = np.empty(self.fixed.size)
        t[self.free] = p[: self.free.size]
        for j, tj in self.tied.items():
            t[j] = tj
        return t, p[self.free.size :]

    def residuals(self, p: FloatArray) -> FloatArray:
        """The curve's errors at the samples, then the order and one-period penalties."""
        t, y = self.unpack(p)
        order = np.maximum(0.0, t[:-1] + MIN_GAP - t[1:])
        span = max(0.0, t[-1] - t[0] - 1.0 + MIN_GAP)
        return np.concatenate([periodic_hermite(self.cycle, t, y) - self.values,
                               ORDER_WEIGHT * order, [ORDER_WEIGHT * span]])

    def bounds(self) -> tuple[FloatArray, FloatArray]:
        n = self.fixed.size
        return (np.concatenate([self.lo_w[self.free], np.full(n, -ANGLE_BOUND_DEG)]),
                np.concatenate([self.hi_w[self.free], np.full(n, ANGLE_BOUND_DEG)]))

    def start(self, t0: FloatArray, y0: FloatArray) -> FloatArray:
        """A start (t, y) made feasible: inside the windows, in order, inside the bounds."""
        t_start = np.clip(np.asarray(t0, dtype=np.float64), self.lo_w, self.hi_w)
        for j, tj in self.tied.items():
            t_start[j] = tj
        t_start = np.clip(project_order(t_start, self.fixed, MIN_GAP), self.lo_w, self.hi_w)
        p0 = np.concatenate([t_start[self.free],
                             np.clip(y0, -START_ANGLE_DEG, START_ANGLE_DEG)])
        lower, upper = self.bounds()
        return np.asarray(np.clip(p0, lower + START_MARGIN, upper - START_MARGIN))

    def solve(self, t0: FloatArray, y0: FloatArray) -> CurveFit | None:
        """The local least-squares fit from one start, or None if its points end out of
        cycle order."""
        from scipy.optimize import least_squares  # imported here: the CLI starts without scipy

        n = self.fixed.size
        scale = np.concatenate([np.full(self.free.size, T_SCALE), np.full(n, Y_SCALE_DEG)])
        sol = least_squares(self.residuals, self.start(t0, y0), bounds=self.bounds(),
                            x_scale=scale)
        t, y = self.unpack(np.asarray(sol.x, dtype=np.float64))
        t = project_order(t, self.fixed, ACCEPT_GAP)
        if (np.diff(t) < ACCEPT_GAP - GAP_SLACK).any() or t[-1] - t[0] > 1.0 - ACCEPT_GAP:
            return None
        err = periodic_hermite(self.cycle, t, y) - self.values
        rmse = float(np.sqrt(np.mean(err**2)))
        return CurveFit(t=t, y=y.copy(), rmse=rmse, max_abs=float(np.abs(err).max()))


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
    problem = _CurveProblem.build(cycle, values, roles, dict(tied_t or {}))
    best: CurveFit | None = None
    for t0, y0 in starts:
        fit = problem.solve(t0, y0)
        if fit is not None and (best is None or fit.rmse < best.rmse):
            best = fit
    if best is None:
        raise TableError("fit: no start gave control points in cycle order")
    return best


# --------------------------------------------------------------------------------------------
# Starts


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


def base_start(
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
# Precision of the written table

T_DIGITS = 4
"""Decimals of a written t% or support-fraction offset (1e-4 cycle: a tenth of a
millisecond at one cycle per second)."""
ANGLE_DIGITS = 3
"""Decimals of a written angle, degrees (a thousandth of a degree, far below the data's
noise of about 3 deg)."""
SCALE_DIGITS = 4
"""Decimals of a written amplitude scale (``body_scale``)."""
EXACT_DIGITS = 9
"""Decimals of the base table's values carried over unchanged (exact to 1e-9)."""
