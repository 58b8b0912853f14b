"""Typed errors. Every bad input raises a subclass of :class:`FreewalkError` (a ``ValueError``)
that names the parameter, the offending value and the allowed range, before any output is
written."""

from __future__ import annotations

from typing import Any


class FreewalkError(ValueError):
    """Base class of every error freewalk raises on bad input."""


class ParameterError(FreewalkError):
    """A numeric parameter is NaN, infinite or outside its allowed range."""

    def __init__(self, name: str, value: Any, allowed: str) -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"{name}={_show(value)} is not allowed: expected {allowed}")


class ShapeError(ParameterError):
    """A per-walker parameter has the wrong shape (an empty list, one value too many)."""

    def __init__(self, name: str, shape: tuple[int, ...], allowed: str) -> None:
        self.name = name
        self.value = shape
        self.allowed = allowed
        FreewalkError.__init__(self, f"{name} has shape {shape}: expected {allowed}")


class TableError(FreewalkError):
    """A control-point table or a curves file is malformed."""


class PathError(FreewalkError):
    """A path (control points, spline parameters) is malformed."""


class ScheduleError(FreewalkError):
    """A parameter schedule ``t0:v0,t1:v1,...`` is malformed."""


class OutputError(FreewalkError):
    """An output file cannot be written (unknown extension, unwritable place)."""


class StyleError(FreewalkError):
    """A personification style is malformed."""


class FloorError(FreewalkError):
    """A height field is malformed (NaN, holes, a grid that is not regular, too steep)."""


class TakeError(FreewalkError):
    """A take file (a recorded or keyed session, :mod:`freewalk.walking.take`) is malformed."""


class DatasetError(FreewalkError):
    """A dataset request is malformed (a SPEC field, the clip count, a scheduler that does not
    answer, an output folder holding another dataset) or a dataset folder is incomplete."""


def _show(value: Any) -> str:
    """A short rendering of an offending value: a number, the first bad element of an
    array with the array's shape, or (for anything else) a repr cut to 80 characters."""
    if isinstance(value, bool) or value is None or isinstance(value, str | bytes):
        return _short(repr(value))
    if isinstance(value, int):  # (a count or a seed, exactly)
        return str(value)
    try:
        import numpy as np

        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            return f"{float(arr):g}"
        if arr.size == 0:
            return f"[] (an empty array of shape {arr.shape})"
        bad = arr[~np.isfinite(arr)]
        first = bad[0] if bad.size else arr.ravel()[0]
        return f"{float(first):g} (in an array of shape {arr.shape})"
    except (TypeError, ValueError, OverflowError):
        return _short(repr(value))


def _short(text: str, limit: int = 80) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."
