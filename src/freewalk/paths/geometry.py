"""A path as a map from arc length to a frame: the interface, the line, the circle, the cursor.

Section 4.3 of the paper calls a path "a 3D trajectory associated with a vector defining the
vertical direction", and 5.1 D projects the walker's covered distance dP onto it: the
curvilinear abscissa (arc length ``s``) gives a point, the tangent gives the forward
direction x_body and "an extra vector (normal to the forward direction) for the vertical"
completes the frame that places the body (a *private* path) or the virtual floor (a *public*
path). This module holds what every path shares:

* :class:`PathFrame`, the frame (position, forward, left, up) at arc lengths of any shape;
* :class:`Path`, the interface and its constructors :meth:`Path.line`, :meth:`Path.circle`
  and :meth:`Path.from_points` (the cardinal spline of :mod:`freewalk.paths.spline`);
* :class:`LinePath` and :class:`CirclePath`, the two exact paths;
* :class:`PathCursor`, the incremental arc-length lookup of 5.1 D.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from freewalk.errors import PathError
from freewalk.paths.cardinal import DEFAULT_ALPHA, DEFAULT_TENSION
from freewalk.paths.checks import MAX_COORDINATE, check_arc_length
from freewalk.paths.sampling import DEFAULT_TOLERANCE

if TYPE_CHECKING:
    from freewalk.paths.spline import SplinePath

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

MIN_RADIUS = 0.5
"""Smallest circle radius, metres (as in the designer). A walker's stride is up to
:data:`~freewalk.model.motor.LCR_MAX` (about 2.33) leg lengths, 3 m for a 2.5 m body, and
each foot stands lcR/2 (about 0.1 m) off the path: on a tighter circle the feet cross the
centre within a step and the constraints cannot hold."""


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
    :func:`~freewalk.paths.parse_path`. Every path maps arc lengths of any shape to a
    :class:`PathFrame`.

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

    def oriented(self, s: ArrayLike) -> tuple[PathFrame, FloatArray]:
        """The frame at arc lengths ``s`` (:meth:`frame`) and its rotation (..., 3, 3) from
        the path's frame to the world, whose columns are forward, left and up."""
        f = self.frame(s)
        return f, np.stack([f.forward, f.left, f.up], axis=-1)

    def position(self, s: ArrayLike) -> FloatArray:
        """Position at arc lengths ``s`` (shape ``(...)``), shape ``(..., 3)``."""
        return self.frame(s).position

    def heading(self, s: ArrayLike) -> FloatArray:
        """Heading (yaw, radians) at arc lengths ``s``; see :attr:`PathFrame.heading`."""
        return self.frame(s).heading

    def wrap(self, s: ArrayLike) -> FloatArray:
        """Arc lengths ``s`` reduced to ``[0, length)`` on a closed path, unchanged otherwise."""
        arr = check_arc_length(s)
        if self.closed:
            return modulo_length(arr, self.length)
        return arr

    def cursor(self) -> PathCursor:
        """A new :class:`PathCursor` on this path (incremental lookup, paper 5.1 D)."""
        return PathCursor(self)

    def _frame_near(
        self, s: ArrayLike, segments: IntArray | None
    ) -> tuple[PathFrame, IntArray | None]:
        """Frame at ``s`` for a :class:`PathCursor`, given the walkers' previous segments.

        Returns the frame and the segments to remember. An exact path has no segments: it
        returns :meth:`frame` and None; a sampled one (:class:`~freewalk.paths.SplinePath`)
        overrides this to step from ``segments``.
        """
        return self.frame(s), None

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
            :data:`~freewalk.paths.MAX_COORDINATE`].
        """
        return CirclePath(radius)

    @staticmethod
    def from_points(
        points: ArrayLike,
        tension: float = DEFAULT_TENSION,
        up: ArrayLike | None = None,
        closed: bool = False,
        tolerance: float = DEFAULT_TOLERANCE,
        *,
        alpha: float = DEFAULT_ALPHA,
    ) -> SplinePath:
        """A cardinal spline through control points, sampled adaptively (paper 5.1 D).

        See :class:`~freewalk.paths.SplinePath` for the parameters.
        """
        # The spline module builds on this one (SplinePath is a Path), so it is imported
        # when a spline is made rather than when this module loads.
        from freewalk.paths.spline import SplinePath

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
        return self.oriented(s)[0]

    def oriented(self, s: ArrayLike) -> tuple[PathFrame, FloatArray]:
        """The point (s, 0, 0) and the world frame (compiled:
        :func:`freewalk.paths.frame_kernel.line_row`)."""
        return _closed_form(0, 1.0, 1.0, s)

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
        return self.oriented(s)[0]

    def oriented(self, s: ArrayLike) -> tuple[PathFrame, FloatArray]:
        """The class docstring's closed form (compiled:
        :func:`freewalk.paths.frame_kernel.circle_row`)."""
        return _closed_form(1, self.radius, self.length, s)

    def __repr__(self) -> str:
        return f"Path.circle({self.radius:g})"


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
        frame, self._k = self.path._frame_near(s, self._k)
        return frame


def modulo_length(s: FloatArray, length: float) -> FloatArray:
    """Arc lengths ``s`` modulo ``length``, in ``[0, length)``.

    ``np.mod(s, L)`` can round up to ``L`` itself for a tiny negative ``s``; that is brought
    back to 0, the same point of the loop.
    """
    sc = np.mod(s, length)
    return np.asarray(np.where(sc >= length, 0.0, sc))


_FLOAT64 = np.dtype(np.float64)


def _closed_form(kind: int, radius: float, length: float, s: ArrayLike
                 ) -> tuple[PathFrame, FloatArray]:
    """The frame and its rotation (:meth:`Path.oriented`) of a line (``kind`` 0) or a circle
    (1) of ``radius`` and circumference ``length``, compiled
    (:func:`freewalk.paths.frame_kernel.frame_rows`)."""
    import freewalk.paths.frame_kernel as frame_kernel  # numba loads on first use

    if type(s) is np.ndarray and s.dtype is _FLOAT64 and s.shape == (1,) \
            and s.flags.c_contiguous and math.isfinite(s[0]):
        # (one walker's arc length, checked without NumPy's isfinite and all: the kernel's
        # row and the outputs' shape already)
        position, heading = np.empty((1, 3)), np.empty((1, 3, 3))
        frame_kernel.frame_rows(kind, radius, length, s, position, heading)
    else:
        arr = check_arc_length(s)
        position = np.empty((*arr.shape, 3))
        heading = np.empty((*arr.shape, 3, 3))
        frame_kernel.frame_rows(kind, radius, length, np.ascontiguousarray(arr).reshape(-1),
                                position.reshape(-1, 3), heading.reshape(-1, 3, 3))
    return PathFrame(position, heading[..., 0], heading[..., 1], heading[..., 2]), heading
