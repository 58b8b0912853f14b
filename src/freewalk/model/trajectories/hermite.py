"""Periodic cubic Hermite curves with zero slope at every control point (Appendix B).

Between control points i-1 and i, with s = (t% - t%[i-1]) / (t%[i] - t%[i-1]):

    f = y[i-1] h1(s) + y[i] h2(s),   h1(s) = 2s^3 - 3s^2 + 1,  h2(s) = -2s^3 + 3s^2

so the curve passes through every point with a zero slope there (the points sit at the
curve's extremes) and the last point joins the first one of the next cycle.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray


def h1(s: FloatArray) -> FloatArray:
    """First Hermite basis function, 1 at s = 0 and 0 at s = 1, zero slope at both."""
    return (2.0 * s - 3.0) * s * s + 1.0


def h2(s: FloatArray) -> FloatArray:
    """Second Hermite basis function, h2 = 1 - h1."""
    return (3.0 - 2.0 * s) * s * s


def periodic_hermite(t: ArrayLike, knots_t: ArrayLike, knots_y: ArrayLike) -> FloatArray:
    """Evaluate the periodic zero-slope Hermite curve at relative times ``t``.

    Parameters
    ----------
    t : (...) array
        Relative time t%, any real value (taken modulo 1).
    knots_t, knots_y : (n, ...) arrays
        Control points in cycle order along the *first* axis, the rest broadcastable against
        ``t``; the times must be non-decreasing with ``knots_t[-1] - knots_t[0] <= 1``. Points
        with equal times make a segment of zero width, which is allowed.

    Returns
    -------
    (...) array of curve values (compiled: :func:`freewalk.model.trajectories.kernel.hermite_at`
    of each sample).
    """
    from freewalk.model.trajectories import kernel as trajectory_kernel  # numba loads on first use

    kt_in = np.asarray(knots_t, dtype=np.float64)
    ky_in = np.asarray(knots_y, dtype=np.float64)
    n = kt_in.shape[0]
    shape = np.broadcast_shapes(np.shape(t), kt_in.shape[1:], ky_in.shape[1:])
    size = math.prod(shape)

    def rows(k: FloatArray) -> FloatArray:
        """(size, n): each sample's control points, contiguous."""
        k = k.reshape(k.shape + (1,) * (len(shape) - (k.ndim - 1)))  # points axis stays first
        return np.ascontiguousarray(np.moveaxis(np.broadcast_to(k, (n, *shape)), 0, -1)
                                    ).reshape(size, n)

    tt = np.ascontiguousarray(np.broadcast_to(np.asarray(t, dtype=np.float64), shape))
    out = np.empty(shape)
    trajectory_kernel.hermite_rows(tt.reshape(size), rows(kt_in), rows(ky_in),
                                   out.reshape(size))
    return out
