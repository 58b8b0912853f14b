"""Periodic cubic Hermite curves with zero slope at every control point (Appendix B).

Between control points i-1 and i, with s = (t% - t%[i-1]) / (t%[i] - t%[i-1]):

    f = y[i-1] h1(s) + y[i] h2(s),   h1(s) = 2s^3 - 3s^2 + 1,  h2(s) = -2s^3 + 3s^2

so the curve passes through every point with a zero slope there (the points sit at the
curve's extremes) and the last point joins the first one of the next cycle.
"""

from __future__ import annotations

import numpy as np

from ..checks import FloatArray


def h1(s: FloatArray) -> FloatArray:
    """First Hermite basis function, 1 at s = 0 and 0 at s = 1, zero slope at both."""
    return (2.0 * s - 3.0) * s * s + 1.0


def h2(s: FloatArray) -> FloatArray:
    """Second Hermite basis function, h2 = 1 - h1."""
    return (3.0 - 2.0 * s) * s * s


def periodic_hermite(t: FloatArray, knots_t: FloatArray, knots_y: FloatArray) -> FloatArray:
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
    (...) array of curve values.

    Notes
    -----
    The loop runs over the few control points, never over samples.
    """
    n = knots_t.shape[0]
    shape = np.broadcast_shapes(np.shape(t), knots_t.shape[1:], knots_y.shape[1:])
    size = int(np.prod(shape))

    def spread(k: FloatArray) -> FloatArray:
        k = k.reshape(k.shape + (1,) * (len(shape) - (k.ndim - 1)))  # points axis stays first
        return np.broadcast_to(k, (n, *shape)).reshape(n, size)

    kt, ky = spread(knots_t), spread(knots_y)
    t0 = kt[0]
    tt = t0 + np.mod(np.broadcast_to(t, shape).reshape(size) - t0, 1.0)  # [t0, t0 + 1)
    idx = np.zeros(size, dtype=np.intp)
    for j in range(1, n):
        idx += kt[j] <= tt
    flat = idx * size + np.arange(size)  # gather through flat indices: the fastest in numpy
    ta = np.take(kt, flat)
    ya = np.take(ky, flat)
    last = idx == n - 1  # the last point joins the first one of the next cycle
    flat += np.where(last, -(n - 1) * size, size)
    width = np.take(kt, flat) + last - ta
    yb = np.take(ky, flat)
    # Segments of zero width are never selected (a point equal in time to the next one is
    # counted past); the floor only guards the division.
    s = (tt - ta) / np.maximum(width, 1e-12)
    return np.asarray(ya + (yb - ya) * h2(s)).reshape(shape)
