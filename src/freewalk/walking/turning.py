"""Feet that anticipate a turn (freewalk's extension of 5.1 D, for the coach legs of 5.1 C).

On a curved path the body frame keeps turning while a foot is planted. A coach whose foot
turns with the body would twist the planted foot on the floor, and the correction (5.2) would
have to hold it by rotating the hip through the whole support. People instead set the foot
down already facing the direction the body will have in the middle of that support, and
swing it round to the next one in the air.

So the coach's hip rotation gets an extra yaw per leg, psi = heading(s + lead) - heading(s):
the change of the path's heading between the body's arc length s and the arc length it will
reach at the leg's next mid-support. In support the lead falls linearly to zero at
mid-support and on to minus half a support (the foot's heading stays fixed in the world
while the body turns under it); in the swing it rises back along a cubic Hermite curve with
the same slope at both ends, so psi and its rate are continuous. The lead is a fraction of a
cycle times the stride (no division by the cadence: a frozen walker keeps its feet). On a
straight path psi is zero.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.paths import Path


def support_lead(phase: FloatArray, stance: ArrayLike) -> FloatArray:
    """Cycles (..., 2) from a leg at ``phase`` (t% of the leg, (..., 2)) to its coming
    mid-support (negative after mid-support, down to -Ds%/2 at the end of the support);
    ``stance`` is Ds% (...)."""
    ds = np.asarray(stance, dtype=np.float64)[..., None]
    half = 0.5 * ds
    in_support = phase < ds
    # swing: cubic Hermite from -half to +half over u in [0, 1], slopes -(1 - Ds) in u
    u = np.clip((phase - ds) / np.maximum(1.0 - ds, 1e-6), 0.0, 1.0)
    slope = -(1.0 - ds)
    u2, u3 = u * u, u * u * u
    swing = ((2 * u3 - 3 * u2 + 1) * -half + (u3 - 2 * u2 + u) * slope
             + (-2 * u3 + 3 * u2) * half + (u3 - u2) * slope)
    return np.asarray(np.where(in_support, half - phase, swing))


def turn_ahead(path: Path, arc: FloatArray, lead_m: FloatArray) -> FloatArray:
    """Signed change of the path's heading (radians, about the path's up, positive to the
    left) from arc length ``arc`` (...) to ``arc + lead_m`` (..., 2)."""
    now = path.frame(arc)
    ahead = path.frame(np.asarray(arc)[..., None] + lead_m)
    f0 = now.forward[..., None, :]
    f1 = ahead.forward
    up = now.up[..., None, :]
    cross = np.cross(f0, f1)
    return np.asarray(np.arctan2(np.sum(cross * up, axis=-1), np.sum(f0 * f1, axis=-1)))
