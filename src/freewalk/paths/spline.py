"""The spline path: a cardinal spline through control points, walked by arc length (5.1 D).

The paper's desired path "is modelled using cardinal splines which have the advantages of
passing through the control points. It is then transformed in a sequence of line segments
using an adaptative sampling algorithm". :class:`SplinePath` joins the pieces of
:mod:`freewalk.paths.cardinal`, the polyline of :mod:`freewalk.paths.sampling` and the up
vectors given at the control points (the path's "vertical", section 4.3) into the frames of
:class:`~freewalk.paths.PathFrame`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from freewalk.errors import PathError
from freewalk.paths.cardinal import (
    ALPHA_RANGE,
    DEFAULT_ALPHA,
    DEFAULT_TENSION,
    TENSION_RANGE,
    cardinal_coefficients,
    spline_derivative,
    spline_point,
)
from freewalk.paths.checks import (
    check_arc_length,
    check_closed,
    check_number,
    check_points,
    check_up,
    check_up_continuity,
    fmt_point,
)
from freewalk.paths.geometry import Path, PathFrame, modulo_length
from freewalk.paths.sampling import (
    DEFAULT_TOLERANCE,
    Polyline,
    advance,
    gauss_nodes,
    locate,
    sample_polyline,
    spline_parameter,
)

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

PARALLEL_SIN = 1e-2
"""Smallest sine of the angle between the up vector and the tangent (about 0.57 degrees):
closer to parallel, the frame's left axis ``up x forward`` is dominated by rounding."""


class SplinePath(Path):
    """A 3D cardinal spline through control points, sampled into a polyline (paper 5.1 D).

    Piece ``i`` joins control points ``P_i`` and ``P_i+1`` by a cubic Hermite curve of local
    parameter ``t`` in [0, 1]; the global spline parameter is ``u = i + t``. The tangent at
    ``P_i`` is the cardinal one, ``m_i = (1 - c) (P_i+1 - P_i-1) / 2`` for the tension ``c``
    (``c = 0``: Catmull-Rom) with the default uniform parametrisation ``alpha = 0``. An open
    path gets phantom end points ``2 P_0 - P_1`` and ``2 P_N-1 - P_N-2``, so its end tangents
    are ``(1 - c) (P_1 - P_0)`` and ``(1 - c) (P_N-1 - P_N-2)``; a closed path wraps.

    Sampling (after Koparkar and Mudur 1983) subdivides each piece recursively at the middle
    of its parameter interval until, on every sub-interval, (a) the distance between the curve
    and the chord at the same parameter fraction is at most ``tolerance`` and (b) the curve
    advances monotonically along the chord. Both are tested on the Bezier control points of
    the sub-curve, whose convex hull bounds the curve and its derivative, so they hold for the
    whole sub-interval and not just at samples: every spline point lies within ``tolerance``
    of the polyline (and conversely), and the tangent never vanishes. The polyline passes
    through every control point and stores at each vertex its cumulative arc length
    (:attr:`arc`, the spline's own arc length, integrated by Gauss-Legendre quadrature on each
    segment) and its spline parameter (:attr:`params`).

    :meth:`frame` finds the segment holding ``s`` (binary search, or the incremental
    :class:`~freewalk.paths.PathCursor`), interpolates the spline parameter in arc length (a
    cubic Hermite with the exact slopes ``du/ds = 1 / |C'(u)|`` at the vertices, so the
    parametrisation is C1 and of unit speed at every vertex) and evaluates the spline there:
    the position is the spline point (within ``tolerance`` of the polyline) and ``forward``
    is the exact unit tangent, so the heading turns smoothly instead of in steps at the
    vertices. The up vectors given at the control points are interpolated linearly in ``u``,
    then re-orthogonalised against the tangent (Gram-Schmidt): ``up`` is the unit component
    of the interpolated vector normal to ``forward``, and ``left = up x forward``.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Control points, metres; 2D points get z = 0. At least two distinct points (three for
        a closed path), no two consecutive ones equal. On a closed path a last point equal
        to the first one is dropped (the loop closes by itself).
    tension : float, optional
        Cardinal tension ``c`` in [0, 1), see :data:`~freewalk.paths.TENSION_RANGE`; default
        0 (Catmull-Rom). Higher tension pulls the curve towards the control polygon.
    up : array_like, shape (3,) or (N, 3), optional
        The path's vertical at each control point (or one vector for all), any length > 0;
        default +z. It must never be parallel to the tangent (see :data:`PARALLEL_SIN`).
    closed : bool, optional
        Whether the path loops back from the last point to the first (``s`` wraps).
    tolerance : float, optional
        Sampling tolerance in metres, > 0; default
        :data:`~freewalk.paths.DEFAULT_TOLERANCE` (1 mm).
    alpha : float, keyword-only, optional
        Knot parametrisation exponent in [0, 1]: 0 uniform (the classic cardinal spline,
        default), 0.5 centripetal, 1 chordal. With unevenly spaced control points a uniform
        spline can stop and turn back (a cusp), which is refused; the centripetal one cannot.

    Raises
    ------
    PathError
        On any malformed input (the message names the point index or the value), if the
        spline has a cusp (its tangent vanishes), if an up vector is parallel to the tangent,
        or if ``tolerance`` is too small for the path's size.

    Attributes
    ----------
    points : ndarray, shape (N, 3)
        The control points (read-only).
    ups : ndarray, shape (N, 3)
        The unit up vectors given at the control points (before re-orthogonalisation).
    vertices : ndarray, shape (M, 3)
        The sampled polyline; for a closed path the last vertex repeats the first.
    arc : ndarray, shape (M,)
        Cumulative arc length at each vertex, ``arc[0] = 0`` and ``arc[-1] = length``.
    params : ndarray, shape (M,)
        Spline parameter ``u`` at each vertex, from 0 to the number of pieces; control point
        ``i`` is at ``u = i``.
    """

    def __init__(
        self,
        points: ArrayLike,
        tension: float = DEFAULT_TENSION,
        up: ArrayLike | None = None,
        closed: bool = False,
        tolerance: float = DEFAULT_TOLERANCE,
        *,
        alpha: float = DEFAULT_ALPHA,
    ) -> None:
        self._closed = check_closed(closed)
        self.tension, self.tolerance, self.alpha = _check_options(tension, tolerance, alpha)
        pts, drop_last = check_points(points, self._closed)
        ups = check_up(up, len(pts) + int(drop_last))
        if drop_last:
            ups = ups[:-1]
        self.points = _frozen(pts)
        self.ups = _frozen(ups)
        self._coef = cardinal_coefficients(pts, self.tension, self.alpha, self._closed)
        # Up vectors at both ends of each piece (the closed path's last piece ends at point 0).
        self._up_ends = np.concatenate([ups, ups[:1]]) if self._closed else ups
        check_up_continuity(self._up_ends, self._closed)
        self._polyline = sample_polyline(self._coef, pts, self._closed, self.tolerance)
        self.vertices = _frozen(self._polyline.vertices)
        self.arc = _frozen(self._polyline.arc)
        self.params = _frozen(self._polyline.params)
        self._length = float(self.arc[-1])
        self._check_up_tangent(*_up_check_sites(self._polyline, self.n_pieces))

    # -- Path interface ----------------------------------------------------------------------

    @property
    def length(self) -> float:
        return self._length

    @property
    def closed(self) -> bool:
        return self._closed

    @property
    def n_pieces(self) -> int:
        """Number of spline pieces (N - 1 for an open path, N for a closed one)."""
        return int(self._coef.shape[0])

    def frame(self, s: ArrayLike) -> PathFrame:
        sc, excess = self._reduce(check_arc_length(s))
        return self._frame_at(sc, excess, locate(self.arc, sc))

    def evaluate(self, u: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """The spline itself at global parameters ``u`` (shape ``(...)``, in [0, n_pieces]).

        Returns
        -------
        position, derivative : ndarray, shape (..., 3)
            ``C(u)`` and ``dC/du``.

        Raises
        ------
        PathError
            If some ``u`` is not finite or lies outside [0, n_pieces].
        """
        arr = np.asarray(u, dtype=np.float64)
        bad = ~np.isfinite(arr) | (arr < 0.0) | (arr > self.n_pieces)
        if bad.any():
            raise PathError(
                f"spline parameter u={float(arr[bad].ravel()[0]):g} is not "
                f"allowed: expected a number in [0, {self.n_pieces}]"
            )
        piece = np.minimum(np.floor(arr).astype(np.intp), self.n_pieces - 1)
        t = arr - piece
        return spline_point(self._coef, piece, t), spline_derivative(self._coef, piece, t)

    def __repr__(self) -> str:
        return (
            f"SplinePath({len(self.points)} points, tension={self.tension:g}, "
            f"closed={self._closed}, length={self._length:.6g} m, "
            f"{len(self.vertices)} vertices)"
        )

    # -- frames ------------------------------------------------------------------------------

    def _frame_near(
        self, s: ArrayLike, segments: IntArray | None
    ) -> tuple[PathFrame, IntArray | None]:
        """The cursor's frame: step from the walkers' previous ``segments`` when they match
        the shape of ``s``, else locate by binary search."""
        sc, excess = self._reduce(check_arc_length(s))
        if segments is None or segments.shape != sc.shape:
            k = locate(self.arc, sc)
        else:
            k = advance(self.arc, sc, segments)
        return self._frame_at(sc, excess, k), k

    def _reduce(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Arc length inside [0, length] and the excess beyond the ends (0 when closed)."""
        if self._closed:
            sc = modulo_length(s, self._length)
            return sc, np.zeros_like(sc)
        sc = np.clip(s, 0.0, self._length)
        return sc, s - sc

    def _frame_at(self, sc: FloatArray, excess: FloatArray, k: IntArray) -> PathFrame:
        """Frame at arc lengths ``sc`` inside segments ``k``, moved ``excess`` beyond an end.

        The position and the unit tangent are the spline's at the parameter
        :func:`~freewalk.paths.sampling.spline_parameter` gives; ``up`` is the interpolated
        up vector made orthogonal to the tangent (Gram-Schmidt).
        """
        piece, t = spline_parameter(self._polyline, k, sc)
        pos = spline_point(self._coef, piece, t)
        der = spline_derivative(self._coef, piece, t)
        fwd = der / np.linalg.norm(der, axis=-1, keepdims=True)
        up = self._up_raw(piece, t)
        up = up - np.sum(up * fwd, axis=-1, keepdims=True) * fwd
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        left = np.cross(up, fwd)
        pos = pos + excess[..., None] * fwd
        return PathFrame(pos, fwd, left, up)

    def _up_raw(self, piece: IntArray, t: FloatArray) -> FloatArray:
        """Up vectors interpolated linearly in the parameter (not yet orthogonalised)."""
        tt = t[..., None]
        return np.asarray((1.0 - tt) * self._up_ends[piece] + tt * self._up_ends[piece + 1])

    def _check_up_tangent(self, piece: IntArray, t: FloatArray) -> None:
        """Refuse an up vector within :data:`PARALLEL_SIN` of the tangent at ``(piece, t)``."""
        up = self._up_raw(piece, t)
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        der = spline_derivative(self._coef, piece, t)
        fwd = der / np.linalg.norm(der, axis=-1, keepdims=True)
        sin = np.linalg.norm(np.cross(up, fwd), axis=-1)
        bad = sin < PARALLEL_SIN
        if bad.any():
            j = int(np.argmax(bad))
            i = int(piece[j])
            where = fmt_point(spline_point(self._coef, piece[j : j + 1], t[j : j + 1])[0])
            n = len(self.points)
            raise PathError(
                f"the up vector is parallel to the path's tangent (angle "
                f"{math.degrees(math.asin(min(1.0, float(sin[j])))):.3g} deg) at spline "
                f"parameter u={i + float(t[j]):.6g}, between control points {i} and "
                f"{(i + 1) % n}, at {where}: the frame's left axis is undefined there; give "
                "up vectors that are not along the path (the default up is +z, so a 3D path "
                "must not run vertically)"
            )


def _check_options(tension: Any, tolerance: Any, alpha: Any) -> tuple[float, float, float]:
    """The spline's tension, tolerance (metres) and knot exponent, checked in that order."""
    t_lo, t_hi = TENSION_RANGE
    a_lo, a_hi = ALPHA_RANGE
    checked_tension = check_number(
        "tension",
        tension,
        f"a finite number in [{t_lo:g}, {t_hi:g}) (0 = Catmull-Rom)",
        lambda v: t_lo <= v < t_hi,
    )
    checked_tolerance = check_number(
        "tolerance", tolerance, "a finite number > 0 (metres)", lambda v: v > 0.0
    )
    checked_alpha = check_number(
        "alpha",
        alpha,
        f"a finite number in [{a_lo:g}, {a_hi:g}] (0 uniform, 0.5 centripetal, 1 chordal)",
        lambda v: a_lo <= v <= a_hi,
    )
    return checked_tension, checked_tolerance, checked_alpha


def _up_check_sites(poly: Polyline, n_pieces: int) -> tuple[IntArray, FloatArray]:
    """Where the up vector is checked against the tangent: pieces and local parameters.

    Every vertex (the start of each segment and the end of the last one) and the
    Gauss-Legendre nodes of every segment, so that a tangent turning towards the up vector
    between two vertices is caught too.
    """
    seg = poly.segments
    nodes = gauss_nodes(seg)
    piece = np.concatenate([seg.piece, [n_pieces - 1], seg.piece.repeat(nodes.shape[1])])
    t = np.concatenate([seg.t0, [1.0], nodes.ravel()])
    return piece.astype(np.intp), t


def _frozen(arr: FloatArray) -> FloatArray:
    """A read-only float copy of ``arr``."""
    out = np.array(arr, dtype=np.float64)
    out.flags.writeable = False
    return out
