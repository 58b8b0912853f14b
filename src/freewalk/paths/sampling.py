"""The spline sampled into a polyline that carries arc length, and lookups on it (paper 5.1 D).

The paper turns the cardinal spline "in a sequence of line segments using an adaptative
sampling algorithm (Koparkar and Mudur 1983)", after which "the incremental process for
making correspondence between the curvilinear abscissa with the distance dP is then
trivial". This module does both halves:

* :func:`sample_polyline` subdivides every piece recursively at the middle of its parameter
  interval (:func:`adaptive_sample`) until each sub-interval is within the tolerance of its
  chord and advances along it, and returns a :class:`Polyline` holding at each vertex its
  cumulative arc length (the spline's own, by Gauss-Legendre quadrature) and its spline
  parameter;
* :func:`locate` and :func:`advance` find the segment holding an arc length, by binary search
  or by stepping from the previous segment (the incremental process), and
  :func:`spline_parameter` maps an arc length inside a segment to the spline parameter.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from freewalk.errors import PathError
from freewalk.paths.cardinal import spline_derivative, spline_point
from freewalk.paths.checks import fmt_point

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

DEFAULT_TOLERANCE = 1e-3
"""Default sampling tolerance (metres): the polyline stays within 1 mm of the spline."""

MAX_DEPTH = 30
"""Deepest subdivision of one spline piece (a sub-interval of 2**-30 of the piece)."""

MAX_VERTICES = 1_000_000
"""Largest polyline the sampler builds before refusing the tolerance as too small."""

GAUSS_POINTS = 5
"""Nodes of the Gauss-Legendre rule for each segment's arc length. The rule is exact for
polynomials of degree 9; the speed |C'(t)| of a cubic over a sub-interval this flat is
smooth, so five nodes give the length far below the sampling tolerance."""

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(GAUSS_POINTS)  # type: ignore[no-untyped-call,unused-ignore]
"""The Gauss-Legendre nodes and weights on [-1, 1]."""

MONOTONE_LIMIT = 9.0
"""Fritsch and Carlson's (1980) sufficient condition for a monotone cubic Hermite: with end
slopes a and b relative to the secant, ``a**2 + b**2 <= 9``. A segment beyond it uses the
linear map from arc length to spline parameter instead (see :func:`spline_parameter`)."""

CURSOR_STEPS = 4
"""Segments :func:`advance` steps from the previous ones before it falls back to a binary
search. At the default tolerance the segments are centimetres to decimetres long and a
walker advances centimetres per frame, so a few steps find it; a jump or a wrap around a
closed path is found by the binary search."""


class Segments(NamedTuple):
    """Parameter intervals of the spline, one per polyline segment, in path order."""

    piece: IntArray
    """Spline piece of each segment."""
    t0: FloatArray
    """Local parameter of the piece at the start of each segment, in [0, 1)."""
    t1: FloatArray
    """Local parameter at the end of each segment, in (0, 1]."""


class Polyline(NamedTuple):
    """The sampled spline: M vertices, M - 1 segments (for a closed path the last vertex
    repeats the first)."""

    segments: Segments
    """The spline interval of each segment."""
    vertices: FloatArray
    """Vertex positions (M, 3), metres; exactly the control points where ``t0 = 0``."""
    arc: FloatArray
    """Cumulative arc length (M,) at each vertex, metres, from 0 to the path's length."""
    params: FloatArray
    """Global spline parameter ``u = piece + t`` (M,) at each vertex."""
    slope0: FloatArray
    """Slope of the map from segment fraction to parameter fraction at each segment's start."""
    slope1: FloatArray
    """The same slope at each segment's end."""


def sample_polyline(coef: FloatArray, pts: FloatArray, closed: bool, tol: float) -> Polyline:
    """Sample the spline ``coef`` through control points ``pts`` within ``tol`` metres.

    Raises
    ------
    PathError
        If the spline has a cusp, or ``tol`` is too small for the path's size (see
        :func:`adaptive_sample`).
    """
    seg = adaptive_sample(coef, tol, len(pts))
    piece, t0 = seg.piece, seg.t0
    vert = np.empty((len(piece) + 1, 3))
    vert[:-1] = spline_point(coef, piece, t0)
    vert[-1] = pts[0] if closed else pts[-1]
    is_point = t0 == 0.0
    vert[:-1][is_point] = pts[piece[is_point]]  # exactly through the control points
    seg_len = segment_lengths(coef, seg)
    slope0, slope1 = _arc_slopes(coef, seg, seg_len)
    return Polyline(
        segments=seg,
        vertices=vert,
        arc=np.concatenate([[0.0], np.cumsum(seg_len)]),
        params=np.concatenate([piece + t0, [float(coef.shape[0])]]),
        slope0=slope0,
        slope1=slope1,
    )


def gauss_nodes(seg: Segments) -> FloatArray:
    """The Gauss-Legendre nodes of every segment's interval, shape (segments, GAUSS_POINTS)."""
    half = 0.5 * (seg.t1 - seg.t0)
    return np.asarray((0.5 * (seg.t0 + seg.t1))[:, None] + half[:, None] * _GAUSS_X[None, :])


def segment_lengths(coef: FloatArray, seg: Segments) -> FloatArray:
    """Arc length of each segment: Gauss-Legendre quadrature of ``|C'(t)|`` over [t0, t1].

    Each length is positive: :func:`adaptive_sample` accepts an interval only where ``C'``
    has a positive component along the chord throughout.
    """
    nodes = gauss_nodes(seg)
    der = spline_derivative(coef, np.broadcast_to(seg.piece[:, None], nodes.shape), nodes)
    speed = np.linalg.norm(der, axis=-1)
    return np.asarray(0.5 * (seg.t1 - seg.t0) * (speed @ _GAUSS_W))


def _arc_slopes(
    coef: FloatArray, seg: Segments, seg_len: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Slopes of the inverse map t(s) at each segment's ends, relative to its secant.

    At a vertex ``dt/ds = 1 / |C'(t)|``; divided by the segment's ``dt/ds`` it is the slope
    of the cubic Hermite of :func:`spline_parameter`, which makes the parametrisation C1 and
    of unit speed at every vertex. Where that cubic might not be monotone (beyond
    :data:`MONOTONE_LIMIT`) both slopes are 1: t is linear in s on that segment.
    """
    secant = (seg.t1 - seg.t0) / seg_len
    slope0 = 1.0 / (np.linalg.norm(spline_derivative(coef, seg.piece, seg.t0), axis=1) * secant)
    slope1 = 1.0 / (np.linalg.norm(spline_derivative(coef, seg.piece, seg.t1), axis=1) * secant)
    linear = slope0**2 + slope1**2 > MONOTONE_LIMIT
    return np.where(linear, 1.0, slope0), np.where(linear, 1.0, slope1)


# -- arc length on the polyline ----------------------------------------------------------------


def locate(arc: FloatArray, sc: FloatArray) -> IntArray:
    """Index k of the segment with ``arc[k] <= sc < arc[k+1]`` (the last one at the end)."""
    k = np.searchsorted(arc, sc, side="right") - 1
    return np.clip(k, 0, len(arc) - 2).astype(np.intp)


def advance(arc: FloatArray, sc: FloatArray, k: IntArray) -> IntArray:
    """Same result as :func:`locate`, stepping from the previous segments ``k``.

    Up to :data:`CURSOR_STEPS` steps forward or back; the arc lengths still outside their
    segment after that are located by binary search.
    """
    last = len(arc) - 2
    k = k.copy()
    for _ in range(CURSOR_STEPS):
        fwd = (k < last) & (sc >= arc[k + 1])
        back = (k > 0) & (sc < arc[k])
        if not (fwd.any() or back.any()):
            return k
        k += fwd.astype(np.intp) - back.astype(np.intp)
    far = ((k < last) & (sc >= arc[k + 1])) | ((k > 0) & (sc < arc[k]))
    if far.any():
        k[far] = locate(arc, sc[far])
    return k


def spline_parameter(
    poly: Polyline, k: IntArray, sc: FloatArray
) -> tuple[IntArray, FloatArray]:
    """Spline piece and local parameter ``t`` at arc lengths ``sc`` inside segments ``k``.

    Within a segment ``t`` is the cubic Hermite of the segment fraction
    ``f = (s - arc[k]) / (arc[k+1] - arc[k])``: ``h01(f) + a h10(f) + b h11(f)`` with the
    slopes ``a, b`` of :func:`_arc_slopes`, scaled onto [t0, t1].
    """
    arc = poly.arc
    frac = (sc - arc[k]) / (arc[k + 1] - arc[k])
    seg = poly.segments
    t0 = seg.t0[k]
    f2 = frac * frac
    f3 = f2 * frac
    shape = (
        -2.0 * f3
        + 3.0 * f2
        + poly.slope0[k] * (f3 - 2.0 * f2 + frac)
        + poly.slope1[k] * (f3 - f2)
    )
    return seg.piece[k], t0 + shape * (seg.t1[k] - t0)


# -- the adaptive sampling ---------------------------------------------------------------------


class _Test(NamedTuple):
    """The acceptance test of a batch of sub-intervals (see :func:`adaptive_sample`)."""

    accepted: NDArray[np.bool_]
    monotone: NDArray[np.bool_]
    start: FloatArray
    """``C(ta)`` of each sub-interval, to say where a refused one is."""


def adaptive_sample(coef: FloatArray, tol: float, n_points: int) -> Segments:
    """Recursive midpoint subdivision of every piece, breadth first over all pieces at once.

    A sub-interval [ta, tb] of width w is accepted when the Bezier control points of the
    sub-curve, ``B0 = C(ta)``, ``B1 = B0 + w C'(ta) / 3``, ``B2 = B3 - w C'(tb) / 3`` and
    ``B3 = C(tb)``, satisfy, with the chord ``d = B3 - B0``:

    * ``max(|B1 - B0 - d/3|, |B2 - B0 - 2d/3|) <= tol``: these are the control points of
      ``C(t) - L(t)``, with ``L`` the chord at the same parameter, so the curve stays within
      ``tol`` of the chord; and
    * ``(B1 - B0).d``, ``(B2 - B1).d`` and ``(B3 - B2).d`` all > 0: these span the hull of
      ``C'`` on the interval, so the curve advances along the chord and ``C'`` never vanishes.

    Both hold on the whole sub-interval, not only at samples, because the convex hull of the
    Bezier control points bounds the curve and its derivative. ``n_points`` (the number of
    control points) names the points around a refused piece.

    Returns the accepted intervals sorted along the path.

    Raises
    ------
    PathError
        If a piece has a cusp (it never passes the monotonicity test), or if the polyline
        would exceed :data:`MAX_VERTICES` segments or :data:`MAX_DEPTH` subdivisions.
    """
    _check_estimate(coef, tol)
    n_pieces = coef.shape[0]
    piece = np.arange(n_pieces, dtype=np.intp)
    ta = np.zeros(n_pieces)
    tb = np.ones(n_pieces)
    done: list[Segments] = []
    n_done = 0
    for depth in range(MAX_DEPTH + 1):
        test = _test(coef, piece, ta, tb, tol)
        ok = test.accepted
        done.append(Segments(piece[ok], ta[ok], tb[ok]))
        n_done += int(ok.sum())
        if ok.all():
            break
        bad = ~ok
        if depth == MAX_DEPTH or n_done + 2 * int(bad.sum()) > MAX_VERTICES:
            raise _refusal(test, piece, bad, depth, tol, n_points)
        mid = 0.5 * (ta[bad] + tb[bad])
        piece = np.concatenate([piece[bad], piece[bad]])
        ta, tb = np.concatenate([ta[bad], mid]), np.concatenate([mid, tb[bad]])
    return _in_path_order(done)


def _check_estimate(coef: FloatArray, tol: float) -> None:
    """Refuse a tolerance whose polyline would clearly exceed :data:`MAX_VERTICES`.

    On a small interval of width w the tested deviation is about ``w**2 |C''| / 6``, and
    ``|C''|`` (linear in t) is largest at an end of the piece, so a piece needs about
    ``sqrt(|C''| / (6 tol))`` segments. Refusing before subdividing saves the work.
    """
    curv = np.maximum(
        np.linalg.norm(2.0 * coef[:, 2], axis=1),
        np.linalg.norm(2.0 * coef[:, 2] + 6.0 * coef[:, 3], axis=1),
    )
    estimate = float(np.sum(np.ceil(np.sqrt(curv / (6.0 * tol)))))
    if estimate > MAX_VERTICES:
        raise PathError(
            f"tolerance={tol:g} is too small for this path: sampling would need "
            f"about {estimate:.3g} segments (at most {MAX_VERTICES:g}); use a "
            "larger tolerance"
        )


def _test(
    coef: FloatArray, piece: IntArray, ta: FloatArray, tb: FloatArray, tol: float
) -> _Test:
    """The deviation and monotonicity tests of :func:`adaptive_sample` on each interval."""
    a, b = spline_point(coef, piece, ta), spline_point(coef, piece, tb)
    da, db = spline_derivative(coef, piece, ta), spline_derivative(coef, piece, tb)
    w = (tb - ta)[:, None]
    d = b - a
    dev = np.maximum(np.linalg.norm(w * da - d, axis=1), np.linalg.norm(w * db - d, axis=1)) / 3.0
    mono = (
        (np.sum(da * d, axis=1) > 0.0)
        & (np.sum((d - w * (da + db) / 3.0) * d, axis=1) > 0.0)
        & (np.sum(db * d, axis=1) > 0.0)
    )
    return _Test((dev <= tol) & mono, mono, a)


def _refusal(
    test: _Test, piece: IntArray, bad: NDArray[np.bool_], depth: int, tol: float, n_points: int
) -> PathError:
    """The error for the first refused interval: a cusp, or a tolerance too small."""
    j = int(np.argmax(bad))
    i = int(piece[j])
    where = fmt_point(test.start[j])
    if not test.monotone[j]:
        return PathError(
            f"the spline stops and turns back (a cusp: its tangent vanishes) in piece "
            f"{i}, between control points {i} and {(i + 1) % n_points}, near {where}; "
            "space the control points more evenly, raise the tension, or use "
            "alpha=0.5 (centripetal)"
        )
    return PathError(
        f"tolerance={tol:g} is too small for this path (near {where}, piece {i}): "
        "sampling would need more than "
        f"{MAX_VERTICES if depth < MAX_DEPTH else 2**MAX_DEPTH} segments; "
        "use a larger tolerance"
    )


def _in_path_order(done: list[Segments]) -> Segments:
    """The accepted intervals of every depth, sorted by piece, then by start parameter."""
    piece = np.concatenate([s.piece for s in done])
    ta = np.concatenate([s.t0 for s in done])
    tb = np.concatenate([s.t1 for s in done])
    order = np.lexsort((ta, piece))
    return Segments(piece[order], ta[order], tb[order])
