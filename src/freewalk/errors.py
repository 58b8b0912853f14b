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


def _show(value: Any) -> str:
    try:
        import numpy as np

        arr = np.asarray(value, dtype=float)
        if arr.ndim == 0:
            return f"{float(arr):g}"
        bad = arr[~np.isfinite(arr)]
        first = bad[0] if bad.size else arr.ravel()[0]
        return f"{float(first):g} (in an array of shape {arr.shape})"
    except (TypeError, ValueError):
        return repr(value)
