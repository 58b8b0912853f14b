"""The cardinal spline's cubic pieces: coefficients, points and derivatives (paper 5.1 D).

The paper models the desired path "using cardinal splines which have the advantages of
passing through the control points". Piece ``i`` joins control points ``P_i`` and ``P_i+1``
by a cubic Hermite curve ``C_i(t)``, ``t`` in [0, 1], whose end tangents are the cardinal
ones, ``m_i = (1 - c) (P_i+1 - P_i-1) / 2`` for the tension ``c`` with the uniform knots of
the classic spline. Non-uniform knots ``|P_j - P_j-1| ** alpha`` (Barry and Goldman's
Catmull-Rom) are offered for unevenly spaced points: ``alpha = 0.5`` (centripetal) cannot
make a cusp. Each piece is stored as its power-basis coefficients, so the sampler
(:mod:`freewalk.paths.sampling`) and the frames (:mod:`freewalk.paths.spline`) evaluate all
pieces at once with :func:`spline_point` and :func:`spline_derivative`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

DEFAULT_TENSION = 0.0
"""Default cardinal tension c: 0 is the Catmull-Rom spline, the cardinal spline whose tangent
at a control point is half the chord between its neighbours."""

TENSION_RANGE = (0.0, 1.0)
"""Allowed cardinal-spline tension c, the half-open interval [0, 1). 0 is Catmull-Rom. At
c = 1 the tangents vanish at every control point (the heading is undefined there); c < 0
overshoots the control points and makes loops and cusps likely, so both are refused."""

DEFAULT_ALPHA = 0.0
"""Default knot exponent alpha: 0 gives uniform knots, the classic cardinal spline."""

ALPHA_RANGE = (0.0, 1.0)
"""Allowed knot exponent alpha, the closed interval [0, 1]: 0 uniform, 0.5 centripetal,
1 chordal (knot spacing equal to the distance between the control points)."""


def cardinal_coefficients(
    pts: FloatArray, tension: float, alpha: float, closed: bool
) -> FloatArray:
    """Polynomial coefficients ``(pieces, 4, 3)`` with ``C_i(t) = sum_j coef[i, j] t**j``.

    ``pts`` are the (N, 3) control points. An open path gets the phantom end points
    ``2 P_0 - P_1`` and ``2 P_N-1 - P_N-2``, so its end tangents are ``(1 - c) (P_1 - P_0)``
    and ``(1 - c) (P_N-1 - P_N-2)``; a closed path wraps and has N pieces instead of N - 1.
    """
    if closed:
        prev = np.roll(pts, 1, axis=0)
        nxt = np.roll(pts, -1, axis=0)
    else:
        prev = np.concatenate([[2.0 * pts[0] - pts[1]], pts[:-1]])
        nxt = np.concatenate([pts[1:], [2.0 * pts[-1] - pts[-2]]])
    # Knot spacings |P_j - P_j-1|**alpha (all 1 for the uniform spline), and the tangent
    # dC/dtau at each point with respect to the knot parameter tau (Barry and Goldman's
    # non-uniform Catmull-Rom; (next - prev) / 2 when uniform), scaled by 1 - tension.
    dp = np.linalg.norm(pts - prev, axis=1) ** alpha
    dn = np.linalg.norm(nxt - pts, axis=1) ** alpha
    v = (pts - prev) / dp[:, None] - (nxt - prev) / (dp + dn)[:, None] + (nxt - pts) / dn[:, None]
    v *= 1.0 - tension
    n_pieces = len(pts) if closed else len(pts) - 1
    i0 = np.arange(n_pieces)
    i1 = (i0 + 1) % len(pts)
    h = dn[i0][:, None]  # the knot interval of piece i, from P_i to P_i+1
    p0, p1 = pts[i0], pts[i1]
    m0, m1 = h * v[i0], h * v[i1]
    coef = np.empty((n_pieces, 4, 3))
    coef[:, 0] = p0
    coef[:, 1] = m0
    coef[:, 2] = -3.0 * p0 - 2.0 * m0 + 3.0 * p1 - m1
    coef[:, 3] = 2.0 * p0 + m0 - 2.0 * p1 + m1
    return coef


def spline_point(coef: FloatArray, piece: IntArray, t: FloatArray) -> FloatArray:
    """``C(t)`` on the given pieces; ``piece`` and ``t`` of shape (...), result (..., 3)."""
    c = coef[piece]
    tt = t[..., None]
    return np.asarray(c[..., 0, :] + tt * (c[..., 1, :] + tt * (c[..., 2, :] + tt * c[..., 3, :])))


def spline_derivative(coef: FloatArray, piece: IntArray, t: FloatArray) -> FloatArray:
    """``dC/dt`` on the given pieces; ``piece`` and ``t`` of shape (...), result (..., 3)."""
    c = coef[piece]
    tt = t[..., None]
    return np.asarray(c[..., 1, :] + tt * (2.0 * c[..., 2, :] + 3.0 * tt * c[..., 3, :]))
