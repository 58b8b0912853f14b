"""Paths to walk along: cardinal splines, adaptive sampling and arc length (paper 4.3, 5.1 D).

The paper (5.1 D) projects the covered distance dP onto "the desired path": the path "is
modelled using cardinal splines which have the advantages of passing through the control
points. It is then transformed in a sequence of line segments using an adaptative sampling
algorithm (Koparkar and Mudur 1983). The incremental process for making correspondence
between the curvilinear abscissa with the distance dP is then trivial." The tangent gives the
forward direction x_body, and "an extra vector (normal to the forward direction) for the
vertical" places the body and the virtual floor on the path. Section 4.3 calls a path "a 3D
trajectory associated with a vector defining the vertical direction"; whether it is followed
by the body (a *private* path) or by the virtual floor (a *public* path) is the walker's
choice, not the path's.

This module provides

* :class:`Path`, the interface: :meth:`Path.frame` maps arc lengths ``s`` of any shape to the
  frame (position, forward, left, up) on the path, with no Python loop over the samples;
* three kinds of path: :meth:`Path.line` (the +x axis), :meth:`Path.circle` (exact, closed)
  and :meth:`Path.from_points` (a :class:`SplinePath`, a cardinal spline through control
  points, sampled adaptively into a polyline that carries arc length and spline parameter);
* :class:`PathCursor`, the incremental lookup of 5.1 D for walkers that advance
  monotonically: it keeps each walker's last polyline segment and steps from there;
* :func:`parse_path`, the command line's ``--path`` argument.

Conventions: metres; world frame right-handed with z up; the frame is (forward, left, up)
with ``left = up x forward``, an orthonormal right-handed triple; every path starts heading
along its first tangent (+x for the built-ins). Bad input raises
:class:`~freewalk.errors.PathError` naming the point, the index or the value at fault.
"""

from __future__ import annotations

import math
import pathlib
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from freewalk.errors import PathError
from freewalk.io.jsontext import read_json

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

__all__ = [
    "DEFAULT_TOLERANCE",
    "MAX_COORDINATE",
    "MIN_RADIUS",
    "TENSION_RANGE",
    "CirclePath",
    "LinePath",
    "Path",
    "PathCursor",
    "PathFrame",
    "SplinePath",
    "parse_path",
]

DEFAULT_TOLERANCE = 1e-3
"""Default sampling tolerance (metres): the polyline stays within 1 mm of the spline."""

TENSION_RANGE = (0.0, 1.0)
"""Allowed cardinal-spline tension c, the half-open interval [0, 1). 0 is Catmull-Rom. At
c = 1 the tangents vanish at every control point (the heading is undefined there); c < 0
overshoots the control points and makes loops and cusps likely, so both are refused."""

MIN_RADIUS = 0.5
"""Smallest circle radius, metres (as in the designer). A walker's stride is up to 2.33 leg
lengths (3 m for a 2.5 m body) and each foot stands lcR/2 (about 0.1 m) off the path: on a
tighter circle the feet cross the centre within a step and the constraints cannot hold."""

MAX_COORDINATE = 1e6
"""Largest |coordinate| of a control point and largest radius, metres: beyond it the spline's
arithmetic loses the millimetre the sampling tolerance promises."""

_MAX_DEPTH = 30
"""Deepest subdivision of one spline piece (a sub-interval of 2**-30 of the piece)."""

_MAX_VERTICES = 1_000_000
"""Largest polyline the sampler builds before refusing the tolerance as too small."""

_PARALLEL_SIN = 1e-2
"""Smallest sine of the angle between the up vector and the tangent (about 0.57 degrees)."""

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)  # type: ignore[no-untyped-call,unused-ignore]
"""Five-point Gauss-Legendre rule on [-1, 1], for the arc length of each polyline segment."""


class PathFrame(NamedTuple):
    """The frame on a path at arc lengths ``s`` of shape ``(...)`` (paper 5.1 D).

    Attributes
    ----------
    position : ndarray, shape (..., 3)
        World position of the point at arc length ``s``, metres.
    forward : ndarray, shape (..., 3)
        Unit tangent: the forward direction x_body.
    left : ndarray, shape (..., 3)
        Unit vector ``up x forward``.
    up : ndarray, shape (..., 3)
        Unit "vertical" of the path, orthogonal to ``forward``.
    """

    position: FloatArray
    forward: FloatArray
    left: FloatArray
    up: FloatArray

    @property
    def heading(self) -> FloatArray:
        """Heading (yaw) in radians, ``atan2(forward_y, forward_x)``, shape ``(...)``.

        Only the horizontal component of the tangent counts, so on a 3D path (a ramp, a
        staircase) this is the direction an upright walker faces; 0 is +x, positive turns
        left (counterclockwise seen from above).
        """
        return np.asarray(np.arctan2(self.forward[..., 1], self.forward[..., 0]))


class Path(ABC):
    """A path to walk along, parametrised by its arc length ``s`` in metres (paper 5.1 D).

    Use the constructors :meth:`line`, :meth:`circle` and :meth:`from_points`, or
    :func:`parse_path`. Every path maps arc lengths of any shape to a :class:`PathFrame`.

    An open path of finite length ``L`` continues straight beyond its ends: for ``s > L`` the
    position is ``end + (s - L) * forward(L)`` and for ``s < 0`` it is
    ``start + s * forward(0)`` (backwards along the initial tangent); the frame there is the
    frame at the end, resp. the start. A closed path wraps: ``s`` is taken modulo its length.
    """

    @property
    @abstractmethod
    def length(self) -> float:
        """Arc length of the path in metres (``inf`` for :meth:`line`)."""

    @property
    @abstractmethod
    def closed(self) -> bool:
        """Whether the path is a loop (arc length wraps modulo :attr:`length`)."""

    @abstractmethod
    def frame(self, s: ArrayLike) -> PathFrame:
        """Frame on the path at arc lengths ``s``.

        Parameters
        ----------
        s : array_like, shape (...)
            Arc lengths along the path, metres; any finite value (see the class docstring
            for values beyond the ends of an open path).

        Returns
        -------
        PathFrame
            ``position, forward, left, up``, each of shape ``(..., 3)``.

        Raises
        ------
        PathError
            If ``s`` holds NaN or infinity.
        """

    def position(self, s: ArrayLike) -> FloatArray:
        """Position at arc lengths ``s`` (shape ``(...)``), shape ``(..., 3)``."""
        return self.frame(s).position

    def heading(self, s: ArrayLike) -> FloatArray:
        """Heading (yaw, radians) at arc lengths ``s``; see :attr:`PathFrame.heading`."""
        return self.frame(s).heading

    def wrap(self, s: ArrayLike) -> FloatArray:
        """Arc lengths ``s`` reduced to ``[0, length)`` on a closed path, unchanged otherwise."""
        arr = _check_s(s)
        if self.closed:
            return _wrapped(np.mod(arr, self.length), self.length)
        return arr

    def cursor(self) -> PathCursor:
        """A new :class:`PathCursor` on this path (incremental lookup, paper 5.1 D)."""
        return PathCursor(self)

    # -- constructors ------------------------------------------------------------------------

    @staticmethod
    def line() -> LinePath:
        """The straight path along +x from the origin: ``position(s) = (s, 0, 0)``, infinite."""
        return LinePath()

    @staticmethod
    def circle(radius: float) -> CirclePath:
        """A circle of ``radius`` metres, evaluated exactly.

        It starts at the origin heading +x and turns left (counterclockwise seen from above)
        about the centre ``(0, radius, 0)``; it is closed, so arc length wraps modulo
        ``2 pi radius``.

        Raises
        ------
        PathError
            If ``radius`` is not a finite number in [:data:`MIN_RADIUS`,
            :data:`MAX_COORDINATE`].
        """
        return CirclePath(radius)

    @staticmethod
    def from_points(
        points: ArrayLike,
        tension: float = 0.0,
        up: ArrayLike | None = None,
        closed: bool = False,
        tolerance: float = DEFAULT_TOLERANCE,
        *,
        alpha: float = 0.0,
    ) -> SplinePath:
        """A cardinal spline through control points, sampled adaptively (paper 5.1 D).

        See :class:`SplinePath` for the parameters.
        """
        return SplinePath(points, tension, up, closed, tolerance, alpha=alpha)


class LinePath(Path):
    """The straight, infinite path along +x from the origin; the frame is the world frame."""

    @property
    def length(self) -> float:
        return math.inf

    @property
    def closed(self) -> bool:
        return False

    def frame(self, s: ArrayLike) -> PathFrame:
        arr = _check_s(s)
        pos = np.zeros((*arr.shape, 3))
        pos[..., 0] = arr
        return PathFrame(
            pos, _const(arr.shape, 1, 0, 0), _const(arr.shape, 0, 1, 0), _const(arr.shape, 0, 0, 1)
        )

    def __repr__(self) -> str:
        return "Path.line()"


class CirclePath(Path):
    """A horizontal circle, exact (no sampling): see :meth:`Path.circle`.

    ``position(s) = (R sin(s/R), R (1 - cos(s/R)), 0)``,
    ``forward = (cos(s/R), sin(s/R), 0)``, ``left = (-sin(s/R), cos(s/R), 0)`` (towards the
    centre) and ``up = +z``.
    """

    def __init__(self, radius: float) -> None:
        try:
            r = float(radius)
        except (TypeError, ValueError, OverflowError) as exc:
            raise PathError(
                f"radius={radius!r} is not a number: expected a finite number in "
                f"[{MIN_RADIUS:g}, {MAX_COORDINATE:g}] (metres)"
            ) from exc
        if isinstance(radius, bool):
            raise PathError(f"radius={radius!r} is not a number (metres)")
        if not (math.isfinite(r) and MIN_RADIUS <= r <= MAX_COORDINATE):
            raise PathError(f"radius={r:g} is not allowed: expected a finite number in "
                            f"[{MIN_RADIUS:g}, {MAX_COORDINATE:g}] (metres)")
        self.radius = r

    @property
    def length(self) -> float:
        return 2.0 * math.pi * self.radius

    @property
    def closed(self) -> bool:
        return True

    def frame(self, s: ArrayLike) -> PathFrame:
        arr = _check_s(s)
        r = self.radius
        theta = np.mod(arr, self.length) / r
        c, sn = np.cos(theta), np.sin(theta)
        zero = np.zeros_like(theta)
        pos = np.stack([r * sn, r * (1.0 - c), zero], axis=-1)
        fwd = np.stack([c, sn, zero], axis=-1)
        left = np.stack([-sn, c, zero], axis=-1)
        return PathFrame(pos, fwd, left, _const(arr.shape, 0, 0, 1))

    def __repr__(self) -> str:
        return f"Path.circle({self.radius:g})"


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
    :class:`PathCursor`), interpolates the spline parameter in arc length (a cubic Hermite
    with the exact slopes ``du/ds = 1 / |C'(u)|`` at the vertices, so the parametrisation is
    C1 and of unit speed at every vertex) and evaluates the spline there: the position is the
    spline point (within ``tolerance`` of the polyline) and ``forward`` is the exact unit
    tangent, so the heading turns smoothly instead of in steps at the vertices. The up vectors
    given at the control points are interpolated linearly in ``u``, then re-orthogonalised
    against the tangent (Gram-Schmidt): ``up`` is the unit component of the interpolated
    vector normal to ``forward``, and ``left = up x forward``.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Control points, metres; 2D points get z = 0. At least two distinct points (three for
        a closed path), no two consecutive ones equal. On a closed path a last point equal
        to the first one is dropped (the loop closes by itself).
    tension : float, optional
        Cardinal tension ``c`` in [0, 1), see :data:`TENSION_RANGE`; default 0 (Catmull-Rom).
        Higher tension pulls the curve towards the control polygon.
    up : array_like, shape (3,) or (N, 3), optional
        The path's vertical at each control point (or one vector for all), any length > 0;
        default +z. It must never be parallel to the tangent.
    closed : bool, optional
        Whether the path loops back from the last point to the first (``s`` wraps).
    tolerance : float, optional
        Sampling tolerance in metres, > 0; default :data:`DEFAULT_TOLERANCE` (1 mm).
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
        tension: float = 0.0,
        up: ArrayLike | None = None,
        closed: bool = False,
        tolerance: float = DEFAULT_TOLERANCE,
        *,
        alpha: float = 0.0,
    ) -> None:
        if not isinstance(closed, bool | np.bool_):
            raise PathError(f"closed={closed!r} is not allowed: expected True or False")
        self._closed = bool(closed)
        self.tension = _check_scalar(
            "tension",
            tension,
            "a finite number in [0, 1) (0 = Catmull-Rom)",
            lambda v: 0.0 <= v < 1.0,
        )
        self.tolerance = _check_scalar(
            "tolerance", tolerance, "a finite number > 0 (metres)", lambda v: v > 0.0
        )
        self.alpha = _check_scalar(
            "alpha",
            alpha,
            "a finite number in [0, 1] (0 uniform, 0.5 centripetal, 1 chordal)",
            lambda v: 0.0 <= v <= 1.0,
        )
        pts, drop_last = _check_points(points, self._closed)
        ups = _check_up(up, len(pts) + int(drop_last))
        if drop_last:
            ups = ups[:-1]
        self.points = _frozen(pts)
        self.ups = _frozen(ups)
        self._coef = _cardinal_coefficients(pts, self.tension, self.alpha, self._closed)
        n_pieces = self._coef.shape[0]
        # Up vectors at both ends of each piece (the closed path's last piece ends at point 0).
        self._up_ends = np.concatenate([ups, ups[:1]]) if self._closed else ups
        _check_up_continuity(self._up_ends, self._closed)

        piece, t0, t1 = _adaptive_sample(self._coef, self.tolerance, len(pts))
        self._seg_piece = piece
        self._seg_t0 = t0
        self._seg_t1 = t1
        vert = np.empty((len(piece) + 1, 3))
        vert[:-1] = _eval(self._coef, piece, t0)
        vert[-1] = pts[0] if self._closed else pts[-1]
        is_point = t0 == 0.0
        vert[:-1][is_point] = pts[piece[is_point]]  # exactly through the control points
        # Arc length of each segment: Gauss-Legendre quadrature of |C'(t)| over [t0, t1].
        half = 0.5 * (t1 - t0)
        nodes = (0.5 * (t0 + t1))[:, None] + half[:, None] * _GAUSS_X[None, :]
        speed_der = _deriv(self._coef, np.broadcast_to(piece[:, None], nodes.shape), nodes)
        speed = np.linalg.norm(speed_der, axis=-1)
        seg_len = half * (speed @ _GAUSS_W)
        arc = np.concatenate([[0.0], np.cumsum(seg_len)])
        if not np.all(np.diff(arc) > 0.0):  # pragma: no cover - excluded by the sampler
            raise PathError("the sampled path has a segment of zero length")
        # Slopes of the inverse map t(s) at the vertices, dt/ds = 1 / |C'(t)|, normalised by the
        # segment's dt/ds: within a segment t is a cubic Hermite function of s (a C1 arc-length
        # parametrisation, unit speed at every vertex), or linear where that cubic might not be
        # monotone (Fritsch and Carlson's condition a^2 + b^2 <= 9).
        secant = (t1 - t0) / seg_len
        slope0 = 1.0 / (np.linalg.norm(_deriv(self._coef, piece, t0), axis=1) * secant)
        slope1 = 1.0 / (np.linalg.norm(_deriv(self._coef, piece, t1), axis=1) * secant)
        linear = slope0**2 + slope1**2 > 9.0
        self._slope0 = np.where(linear, 1.0, slope0)
        self._slope1 = np.where(linear, 1.0, slope1)
        self.vertices = _frozen(vert)
        self.arc = _frozen(arc)
        self.params = _frozen(np.concatenate([piece + t0, [float(n_pieces)]]))
        self._length = float(arc[-1])

        # The up vector must not be parallel to the tangent: check at the vertices and at
        # the quadrature nodes of every segment.
        check_piece = np.concatenate([piece, [n_pieces - 1], piece.repeat(nodes.shape[1])])
        check_t = np.concatenate([t0, [1.0], nodes.ravel()])
        check_der = np.concatenate(
            [
                _deriv(self._coef, piece, t0),
                _deriv(self._coef, np.array([n_pieces - 1]), np.array([1.0])),
                speed_der.reshape(-1, 3),
            ]
        )
        self._check_up_tangent(check_piece, check_t, check_der)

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
        sc, excess = self._reduce(_check_s(s))
        return self._frame_at(sc, excess, self._locate(sc))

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
        return _eval(self._coef, piece, t), _deriv(self._coef, piece, t)

    def __repr__(self) -> str:
        return (
            f"SplinePath({len(self.points)} points, tension={self.tension:g}, "
            f"closed={self._closed}, length={self._length:.6g} m, "
            f"{len(self.vertices)} vertices)"
        )

    # -- internals shared with PathCursor ----------------------------------------------------

    def _reduce(self, s: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Arc length inside [0, length] and the excess beyond the ends (0 when closed)."""
        if self._closed:
            sc = np.mod(s, self._length)
            return _wrapped(sc, self._length), np.zeros_like(sc)
        sc = np.clip(s, 0.0, self._length)
        return sc, s - sc

    def _locate(self, sc: FloatArray) -> IntArray:
        """Index k of the segment with ``arc[k] <= sc < arc[k+1]`` (the last one at the end)."""
        k = np.searchsorted(self.arc, sc, side="right") - 1
        return np.clip(k, 0, len(self.arc) - 2).astype(np.intp)

    def _advance(self, sc: FloatArray, k: IntArray, max_steps: int = 4) -> IntArray:
        """Same result as :meth:`_locate`, stepping from the previous segments ``k``."""
        arc = self.arc
        last = len(arc) - 2
        k = k.copy()
        for _ in range(max_steps):
            fwd = (k < last) & (sc >= arc[k + 1])
            back = (k > 0) & (sc < arc[k])
            if not (fwd.any() or back.any()):
                return k
            k += fwd.astype(np.intp) - back.astype(np.intp)
        far = ((k < last) & (sc >= arc[k + 1])) | ((k > 0) & (sc < arc[k]))
        if far.any():
            k[far] = self._locate(sc[far])
        return k

    def _frame_at(self, sc: FloatArray, excess: FloatArray, k: IntArray) -> PathFrame:
        arc = self.arc
        frac = (sc - arc[k]) / (arc[k + 1] - arc[k])
        piece = self._seg_piece[k]
        t0 = self._seg_t0[k]
        # Cubic Hermite t(s): h01(f) + a h10(f) + b h11(f), with f the fraction of the segment.
        f2 = frac * frac
        f3 = f2 * frac
        shape = (
            -2.0 * f3
            + 3.0 * f2
            + self._slope0[k] * (f3 - 2.0 * f2 + frac)
            + self._slope1[k] * (f3 - f2)
        )
        t = t0 + shape * (self._seg_t1[k] - t0)
        pos = _eval(self._coef, piece, t)
        der = _deriv(self._coef, piece, t)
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

    def _check_up_tangent(self, piece: IntArray, t: FloatArray, der: FloatArray) -> None:
        up = self._up_raw(piece, t)
        up = up / np.linalg.norm(up, axis=-1, keepdims=True)
        fwd = der / np.linalg.norm(der, axis=-1, keepdims=True)
        sin = np.linalg.norm(np.cross(up, fwd), axis=-1)
        bad = sin < _PARALLEL_SIN
        if bad.any():
            j = int(np.argmax(bad))
            i = int(piece[j])
            where = _fmt(_eval(self._coef, piece[j : j + 1], t[j : j + 1])[0])
            n = len(self.points)
            raise PathError(
                f"the up vector is parallel to the path's tangent (angle "
                f"{math.degrees(math.asin(min(1.0, float(sin[j])))):.3g} deg) at spline "
                f"parameter u={i + float(t[j]):.6g}, between control points {i} and "
                f"{(i + 1) % n}, at {where}: the frame's left axis is undefined there; give "
                "up vectors that are not along the path (the default up is +z, so a 3D path "
                "must not run vertically)"
            )


class PathCursor:
    """Incremental arc-length lookup for walkers that advance along a path (paper 5.1 D).

    The paper notes that "the incremental process for making correspondence between the
    curvilinear abscissa with the distance dP is then trivial". The cursor keeps, for each
    walker, the polyline segment found at the previous call and steps forward (or back) from
    it, which costs O(1) per walker when the walkers move by a few segments per call; a walker
    that jumps further, or wraps around a closed path, is found again by binary search. The
    result is identical to :meth:`Path.frame`.

    The shape of ``s`` is fixed by the first call (e.g. ``(walkers,)``); a call with another
    shape starts again from a binary search. On :meth:`Path.line` and :meth:`Path.circle`,
    which are exact, the cursor simply calls :meth:`Path.frame`.

    Examples
    --------
    >>> path = Path.from_points([[0, 0], [2, 0], [3, 1], [3, 3]])
    >>> cursor = path.cursor()
    >>> s = np.zeros(3)
    >>> for _ in range(10):
    ...     s = s + np.array([0.1, 0.2, 0.3])
    ...     frame = cursor.frame(s)
    >>> bool(np.array_equal(frame.position, path.frame(s).position))
    True
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        self._k: IntArray | None = None

    @property
    def segments(self) -> IntArray | None:
        """Each walker's current polyline segment index (None before the first call)."""
        return None if self._k is None else self._k.copy()

    def reset(self) -> None:
        """Forget the walkers' segments; the next call starts from a binary search."""
        self._k = None

    def frame(self, s: ArrayLike) -> PathFrame:
        """Frame at arc lengths ``s``, shape ``(...)``; same as :meth:`Path.frame`."""
        path = self.path
        if not isinstance(path, SplinePath):
            return path.frame(s)
        sc, excess = path._reduce(_check_s(s))
        if self._k is None or self._k.shape != sc.shape:
            k = path._locate(sc)
        else:
            k = path._advance(sc, self._k)
        self._k = k
        return path._frame_at(sc, excess, k)


# -- the command line's --path -----------------------------------------------------------------

_JSON_KEYS = ("points", "tension", "up", "closed", "tolerance", "alpha")


def parse_path(spec: str) -> Path:
    """Build a path from the command line's ``--path`` argument.

    Parameters
    ----------
    spec : str
        ``line`` (:meth:`Path.line`); ``circle:RADIUS`` (:meth:`Path.circle`, metres); or the
        name of a file: a ``.csv`` with one control point per row, ``x,y`` or ``x,y,z``
        (an optional header line first; blank lines and lines starting with ``#`` are
        skipped), or a ``.json`` holding either a list of ``[x, y]`` / ``[x, y, z]`` points
        or an object ``{"points": [...], "tension": t, "up": [[ux, uy, uz], ...],
        "closed": bool, "tolerance": metres, "alpha": a}`` where only ``points`` is
        required. Files give a :class:`SplinePath` (see there for the defaults).

    Raises
    ------
    PathError
        For an unknown spec, a missing or malformed file, or malformed points.
    """
    if not isinstance(spec, str):
        raise PathError(f"path spec {spec!r}: expected 'line', 'circle:RADIUS' or a file name")
    text = spec.strip()
    low = text.lower()
    if low == "line":
        return Path.line()
    if low == "circle" or low.startswith("circle:"):
        radius = text.partition(":")[2].strip()
        if not radius:
            raise PathError(
                f"path spec {spec!r} has no radius: expected circle:RADIUS (metres, > 0)"
            )
        try:
            value = float(radius)
        except ValueError as exc:
            raise PathError(
                f"circle radius {radius!r} is not a number: expected circle:RADIUS (metres, > 0)"
            ) from exc
        return Path.circle(value)
    if low.endswith((".csv", ".json")):
        file = pathlib.Path(text)
        if not file.is_file():
            raise PathError(f"path file {text!r} does not exist")
        try:
            content = file.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise PathError(f"path file {text!r} cannot be read: {exc}") from exc
        try:
            if low.endswith(".csv"):
                return Path.from_points(_csv_points(content))
            return _json_path(content)
        except PathError as exc:
            raise PathError(f"path file {text!r}: {exc}") from exc
    raise PathError(
        f"unknown path spec {spec!r}: expected 'line', 'circle:RADIUS', or a "
        ".csv or .json file of control points"
    )


def _csv_points(content: str) -> list[list[float]]:
    rows: list[list[float]] = []
    seen_first = False
    for lineno, line in enumerate(content.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = [f.strip() for f in stripped.split(",")]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not seen_first:  # the header line
                seen_first = True
                continue
            raise PathError(f"line {lineno} is not a row of numbers: {stripped!r}") from None
        seen_first = True
        if len(values) not in (2, 3):
            raise PathError(f"line {lineno} has {len(values)} values: expected x,y or x,y,z")
        if rows and len(values) != len(rows[0]):
            raise PathError(
                f"line {lineno} has {len(values)} values but the rows before it have {len(rows[0])}"
            )
        rows.append(values)
    if not rows:
        raise PathError("no control points (expected rows x,y or x,y,z)")
    return rows


def _json_path(content: str) -> SplinePath:
    data: Any = read_json(content, "path JSON", PathError)
    if isinstance(data, list):
        return Path.from_points(_json_array(data, "points"))
    if not isinstance(data, dict):
        raise PathError("expected a list of points or an object with a 'points' key")
    unknown = sorted(set(data) - set(_JSON_KEYS))
    if unknown:
        raise PathError(
            f"unknown key(s) {', '.join(map(repr, unknown))}: expected "
            f"{', '.join(map(repr, _JSON_KEYS))}"
        )
    if "points" not in data:
        raise PathError("the object has no 'points' key")
    closed = data.get("closed", False)
    if not isinstance(closed, bool):
        raise PathError(f"'closed' must be true or false, not {closed!r}")
    numbers: dict[str, float] = {}
    for key, default in (("tension", 0.0), ("tolerance", DEFAULT_TOLERANCE), ("alpha", 0.0)):
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise PathError(f"{key!r} must be a number, not {value!r}")
        numbers[key] = float(value)
    up = data.get("up")
    return Path.from_points(
        _json_array(data["points"], "points"),
        tension=numbers["tension"],
        up=None if up is None else _json_array(up, "up"),
        closed=closed,
        tolerance=numbers["tolerance"],
        alpha=numbers["alpha"],
    )


def _json_array(value: Any, name: str) -> FloatArray:
    def numeric(v: Any) -> bool:
        return not isinstance(v, bool) and isinstance(v, int | float)

    if not isinstance(value, list):
        raise PathError(f"{name!r} must be a list, not {type(value).__name__}")
    if name == "up" and value and all(numeric(v) for v in value):
        return np.asarray(value, dtype=np.float64)  # one up vector for every point
    for i, row in enumerate(value):
        if not (isinstance(row, list) and all(numeric(v) for v in row)):
            raise PathError(f"{name} entry {i} is not a list of numbers: {row!r}")
    try:
        return np.asarray(value, dtype=np.float64)
    except ValueError as exc:
        raise PathError(f"{name!r} rows have different lengths") from exc


# -- spline machinery --------------------------------------------------------------------------


def _cardinal_coefficients(
    pts: FloatArray, tension: float, alpha: float, closed: bool
) -> FloatArray:
    """Polynomial coefficients ``(pieces, 4, 3)`` with ``C_i(t) = sum_j coef[i, j] t**j``."""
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


def _eval(coef: FloatArray, piece: IntArray, t: FloatArray) -> FloatArray:
    """``C(t)`` on the given pieces; ``piece`` and ``t`` of shape (...), result (..., 3)."""
    c = coef[piece]
    tt = t[..., None]
    return np.asarray(c[..., 0, :] + tt * (c[..., 1, :] + tt * (c[..., 2, :] + tt * c[..., 3, :])))


def _deriv(coef: FloatArray, piece: IntArray, t: FloatArray) -> FloatArray:
    """``dC/dt`` on the given pieces; result (..., 3)."""
    c = coef[piece]
    tt = t[..., None]
    return np.asarray(c[..., 1, :] + tt * (2.0 * c[..., 2, :] + 3.0 * tt * c[..., 3, :]))


def _adaptive_sample(
    coef: FloatArray, tol: float, n_points: int
) -> tuple[IntArray, FloatArray, FloatArray]:
    """Recursive midpoint subdivision of every piece, breadth first over all pieces at once.

    A sub-interval [ta, tb] of width w is accepted when the Bezier control points of the
    sub-curve, ``B0 = C(ta)``, ``B1 = B0 + w C'(ta) / 3``, ``B2 = B3 - w C'(tb) / 3`` and
    ``B3 = C(tb)``, satisfy, with the chord ``d = B3 - B0``:

    * ``max(|B1 - B0 - d/3|, |B2 - B0 - 2d/3|) <= tol``: these are the control points of
      ``C(t) - L(t)``, with ``L`` the chord at the same parameter, so the curve stays within
      ``tol`` of the chord; and
    * ``(B1 - B0).d``, ``(B2 - B1).d`` and ``(B3 - B2).d`` all > 0: these span the hull of
      ``C'`` on the interval, so the curve advances along the chord and ``C'`` never vanishes.

    Returns the accepted intervals sorted along the path: piece index, ta, tb.
    """
    n_pieces = coef.shape[0]
    # Estimate first: on a small interval of width w the tested deviation is about
    # w^2 |C''| / 6, and |C''| (linear in t) is largest at an end of the piece.
    curv = np.maximum(
        np.linalg.norm(2.0 * coef[:, 2], axis=1),
        np.linalg.norm(2.0 * coef[:, 2] + 6.0 * coef[:, 3], axis=1),
    )
    estimate = float(np.sum(np.ceil(np.sqrt(curv / (6.0 * tol)))))
    if estimate > _MAX_VERTICES:
        raise PathError(
            f"tolerance={tol:g} is too small for this path: sampling would need "
            f"about {estimate:.3g} segments (at most {_MAX_VERTICES:g}); use a "
            "larger tolerance"
        )
    piece = np.arange(n_pieces, dtype=np.intp)
    ta = np.zeros(n_pieces)
    tb = np.ones(n_pieces)
    done_piece: list[IntArray] = []
    done_ta: list[FloatArray] = []
    done_tb: list[FloatArray] = []
    n_done = 0
    for depth in range(_MAX_DEPTH + 1):
        a, b = _eval(coef, piece, ta), _eval(coef, piece, tb)
        da, db = _deriv(coef, piece, ta), _deriv(coef, piece, tb)
        w = (tb - ta)[:, None]
        d = b - a
        dev = (
            np.maximum(np.linalg.norm(w * da - d, axis=1), np.linalg.norm(w * db - d, axis=1)) / 3.0
        )
        mono = (
            (np.sum(da * d, axis=1) > 0.0)
            & (np.sum((d - w * (da + db) / 3.0) * d, axis=1) > 0.0)
            & (np.sum(db * d, axis=1) > 0.0)
        )
        ok = (dev <= tol) & mono
        done_piece.append(piece[ok])
        done_ta.append(ta[ok])
        done_tb.append(tb[ok])
        n_done += int(ok.sum())
        if ok.all():
            break
        bad = ~ok
        if depth == _MAX_DEPTH or n_done + 2 * int(bad.sum()) > _MAX_VERTICES:
            j = int(np.argmax(bad))
            i = int(piece[j])
            where = _fmt(a[j])
            if not mono[j]:
                raise PathError(
                    f"the spline stops and turns back (a cusp: its tangent vanishes) in piece "
                    f"{i}, between control points {i} and {(i + 1) % n_points}, near {where}; "
                    "space the control points more evenly, raise the tension, or use "
                    "alpha=0.5 (centripetal)"
                )
            raise PathError(
                f"tolerance={tol:g} is too small for this path (near {where}, piece {i}): "
                "sampling would need more than "
                f"{_MAX_VERTICES if depth < _MAX_DEPTH else 2**_MAX_DEPTH} segments; "
                "use a larger tolerance"
            )
        mid = 0.5 * (ta[bad] + tb[bad])
        piece = np.concatenate([piece[bad], piece[bad]])
        ta, tb = np.concatenate([ta[bad], mid]), np.concatenate([mid, tb[bad]])
    all_piece = np.concatenate(done_piece)
    all_ta = np.concatenate(done_ta)
    all_tb = np.concatenate(done_tb)
    order = np.lexsort((all_ta, all_piece))
    return all_piece[order], all_ta[order], all_tb[order]


# -- input checks ------------------------------------------------------------------------------


def _check_s(s: ArrayLike) -> FloatArray:
    try:
        arr = np.asarray(s, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PathError(f"arc length s={s!r} is not a number or an array of numbers") from exc
    finite = np.isfinite(arr)
    if not finite.all():
        where = np.argwhere(~finite)[0]
        at = f" at index {tuple(int(i) for i in where)}" if arr.ndim else ""
        raise PathError(
            f"arc length s={float(arr[~finite].ravel()[0]):g}{at} is not allowed: "
            "expected finite numbers (metres)"
        )
    return arr


def _check_scalar(name: str, value: Any, allowed: str, test: Callable[[float], bool]) -> float:
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise PathError(f"{name}={value!r} is not a number: expected {allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PathError(f"{name}={value!r} is not a number: expected {allowed}") from exc
    if not (math.isfinite(v) and test(v)):
        raise PathError(f"{name}={v:g} is not allowed: expected {allowed}")
    return v


def _check_points(points: ArrayLike, closed: bool) -> tuple[FloatArray, bool]:
    """Control points as (N, 3); also whether a closing repeat of the first point was dropped."""
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PathError(f"points must be an (N, 2) or (N, 3) array of numbers: {exc}") from exc
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise PathError(f"points must be an (N, 2) or (N, 3) array; got shape {pts.shape}")
    if pts.shape[1] == 2:
        pts = np.concatenate([pts, np.zeros((len(pts), 1))], axis=1)
    finite = np.isfinite(pts).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise PathError(f"point {i} has a non-finite coordinate: {_fmt(pts[i])}")
    inside = (np.abs(pts) <= MAX_COORDINATE).all(axis=1)
    if not inside.all():
        i = int(np.argmin(inside))
        raise PathError(f"point {i} = {_fmt(pts[i])} is too far: coordinates must be within "
                        f"+-{MAX_COORDINATE:g} m")
    need = 3 if closed else 2
    kind = "a closed" if closed else "an open"
    if len(pts) < 2:
        raise PathError(f"{kind} path needs at least {need} distinct points; got {len(pts)}")
    if np.all(pts == pts[0]):
        raise PathError(
            f"{kind} path needs at least {need} distinct points; all {len(pts)} "
            f"points are {_fmt(pts[0])}"
        )
    drop_last = closed and bool(np.all(pts[-1] == pts[0]))
    if drop_last:
        pts = pts[:-1]
    same = np.all(pts[1:] == pts[:-1], axis=1)
    if same.any():
        i = int(np.argmax(same))
        raise PathError(
            f"points {i} and {i + 1} are equal ({_fmt(pts[i])}): consecutive "
            "control points must be distinct"
        )
    if closed and len(pts) < 3:
        raise PathError(f"a closed path needs at least 3 distinct points; got {len(pts)}")
    return pts, drop_last


def _check_up(up: ArrayLike | None, n: int) -> FloatArray:
    """Up vectors, one per control point, normalised."""
    if up is None:
        return np.tile([0.0, 0.0, 1.0], (n, 1))
    try:
        arr = np.asarray(up, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PathError(f"up must be a 3-vector or an (N, 3) array of numbers: {exc}") from exc
    if arr.shape == (3,):
        arr = np.tile(arr, (n, 1))
    elif arr.shape != (n, 3):
        raise PathError(
            f"up must be a 3-vector or an array of shape ({n}, 3), one per control "
            f"point; got shape {arr.shape}"
        )
    finite = np.isfinite(arr).all(axis=1)
    if not finite.all():
        i = int(np.argmin(finite))
        raise PathError(f"up vector {i} has a non-finite coordinate: {_fmt(arr[i])}")
    norm = np.linalg.norm(arr, axis=1)
    if not (norm > 0.0).all():
        i = int(np.argmin(norm > 0.0))
        raise PathError(f"up vector {i} is zero: expected a non-zero vector")
    return np.asarray(arr / norm[:, None])


def _check_up_continuity(up_ends: FloatArray, closed: bool) -> None:
    n = len(up_ends) - 1 if closed else len(up_ends)
    mid = np.linalg.norm(up_ends[1:] + up_ends[:-1], axis=1)
    bad = mid < 1e-9
    if bad.any():
        i = int(np.argmax(bad))
        raise PathError(
            f"up vectors {i} and {(i + 1) % n} are opposite: their interpolation "
            "passes through zero"
        )


def _wrapped(sc: FloatArray, length: float) -> FloatArray:
    """``np.mod(s, L)`` can round up to ``L`` itself; bring that back to 0."""
    return np.asarray(np.where(sc >= length, 0.0, sc))


def _const(shape: tuple[int, ...], x: float, y: float, z: float) -> FloatArray:
    return np.broadcast_to(np.array([x, y, z]), (*shape, 3)).copy()


def _frozen(arr: FloatArray) -> FloatArray:
    out = np.array(arr, dtype=np.float64)
    out.flags.writeable = False
    return out


def _fmt(p: FloatArray) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in p) + ")"
