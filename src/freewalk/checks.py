"""Input checks shared by the whole package: finite numbers inside a stated range."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ParameterError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]

HEIGHT_RANGE = (0.5, 2.5)
"""Allowed body heights H, metres."""


def check_range(
    name: str,
    value: ArrayLike,
    low: float,
    high: float,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> FloatArray:
    """Return ``value`` as a float array after checking that every element is finite and in
    ``[low, high]`` (ends open where asked). Raises :class:`ParameterError` naming ``name``."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, "a number") from exc
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    allowed = f"a finite number in {lo}{low:g}, {high:g}{hi}" + (f" {unit}" if unit else "")
    finite = np.isfinite(arr)
    if not finite.all():
        raise ParameterError(name, arr[~finite].ravel()[0], allowed)
    below = arr <= low if low_open else arr < low
    above = arr >= high if high_open else arr > high
    bad = below | above
    if bad.any():
        raise ParameterError(name, arr[bad].ravel()[0], allowed)
    return arr


def check_height(height: ArrayLike) -> FloatArray:
    """Body height H in metres, within :data:`HEIGHT_RANGE`."""
    return check_range("height", height, *HEIGHT_RANGE, unit="m")
