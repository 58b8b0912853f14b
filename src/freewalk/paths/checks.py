"""Checks of what a path accepts: arc lengths, numbers, control points and up vectors.

Every path in this package validates its input here before it builds anything, and every
check raises :class:`~freewalk.errors.PathError` naming the parameter, the point index or the
value at fault and the range allowed. The functions are the package's own; users meet them
only through the messages of :mod:`freewalk.paths.geometry`, :mod:`freewalk.paths.spline`
and :mod:`freewalk.paths.parsing`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from freewalk.errors import PathError

FloatArray = NDArray[np.float64]

MAX_COORDINATE = 1e6
"""Largest |coordinate| of a control point and largest radius, metres: beyond it the spline's
arithmetic loses the millimetre the sampling tolerance promises."""

OPPOSITE_UP = 1e-9
"""Two consecutive unit up vectors are opposite when the norm of their sum is below this
(dimensionless): their linear interpolation along the piece then passes through zero, where
the path's vertical is undefined."""


def check_arc_length(s: ArrayLike) -> FloatArray:
    """Arc lengths ``s`` (metres, any shape) as a float array; NaN and infinity are refused."""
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


def check_number(name: str, value: Any, allowed: str, test: Callable[[float], bool]) -> float:
    """``value`` as a finite float passing ``test``; ``allowed`` describes the range."""
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise PathError(f"{name}={value!r} is not a number: expected {allowed}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise PathError(f"{name}={value!r} is not a number: expected {allowed}") from exc
    if not (math.isfinite(v) and test(v)):
        raise PathError(f"{name}={v:g} is not allowed: expected {allowed}")
    return v


def check_closed(closed: Any) -> bool:
    """The ``closed`` flag of a spline path: a bool (Python's or numpy's), nothing else."""
    if not isinstance(closed, bool | np.bool_):
        raise PathError(f"closed={closed!r} is not allowed: expected True or False")
    return bool(closed)


def check_points(points: ArrayLike, closed: bool) -> tuple[FloatArray, bool]:
    """Control points as (N, 3); also whether a closing repeat of the first point was dropped.

    2D points get z = 0. The coordinates must be finite and within :data:`MAX_COORDINATE`;
    an open path needs two distinct points, a closed one three, and no two consecutive
    points may be equal (the piece between them would have no tangent).
    """
    pts = _coordinates(points)
    need = 3 if closed else 2
    kind = "a closed" if closed else "an open"
    if len(pts) < 2:
        raise PathError(f"{kind} path needs at least {need} distinct points; got {len(pts)}")
    if np.all(pts == pts[0]):
        raise PathError(
            f"{kind} path needs at least {need} distinct points; all {len(pts)} "
            f"points are {fmt_point(pts[0])}"
        )
    drop_last = closed and bool(np.all(pts[-1] == pts[0]))
    if drop_last:
        pts = pts[:-1]
    same = np.all(pts[1:] == pts[:-1], axis=1)
    if same.any():
        i = int(np.argmax(same))
        raise PathError(
            f"points {i} and {i + 1} are equal ({fmt_point(pts[i])}): consecutive "
            "control points must be distinct"
        )
    if closed and len(pts) < 3:
        raise PathError(f"a closed path needs at least 3 distinct points; got {len(pts)}")
    return pts, drop_last


def _coordinates(points: ArrayLike) -> FloatArray:
    """Points as an (N, 3) array of finite coordinates within :data:`MAX_COORDINATE`."""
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
        raise PathError(f"point {i} has a non-finite coordinate: {fmt_point(pts[i])}")
    inside = (np.abs(pts) <= MAX_COORDINATE).all(axis=1)
    if not inside.all():
        i = int(np.argmin(inside))
        raise PathError(f"point {i} = {fmt_point(pts[i])} is too far: coordinates must be "
                        f"within +-{MAX_COORDINATE:g} m")
    return pts


def check_up(up: ArrayLike | None, n: int) -> FloatArray:
    """Up vectors, one per control point (``n`` of them), normalised; default +z."""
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
        raise PathError(f"up vector {i} has a non-finite coordinate: {fmt_point(arr[i])}")
    norm = np.linalg.norm(arr, axis=1)
    if not (norm > 0.0).all():
        i = int(np.argmin(norm > 0.0))
        raise PathError(f"up vector {i} is zero: expected a non-zero vector")
    return np.asarray(arr / norm[:, None])


def check_up_continuity(up_ends: FloatArray, closed: bool) -> None:
    """Refuse consecutive up vectors that are opposite (see :data:`OPPOSITE_UP`).

    ``up_ends`` holds the unit up vector at each control point, the first one repeated at
    the end on a closed path (the up vectors at both ends of every piece).
    """
    n = len(up_ends) - 1 if closed else len(up_ends)
    mid = np.linalg.norm(up_ends[1:] + up_ends[:-1], axis=1)
    bad = mid < OPPOSITE_UP
    if bad.any():
        i = int(np.argmax(bad))
        raise PathError(
            f"up vectors {i} and {(i + 1) % n} are opposite: their interpolation "
            "passes through zero"
        )


def fmt_point(p: FloatArray) -> str:
    """A point or vector for a message, ``(x, y, z)`` with ``%g`` coordinates."""
    return "(" + ", ".join(f"{float(v):g}" for v in p) + ")"
