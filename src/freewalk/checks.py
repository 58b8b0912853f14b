"""Input checks shared by the whole package: finite numbers inside a stated range, per-walker
arrays of the right shape, counts that are integers and flags that are booleans.

Types are checked at the call, before a value reaches the model: a ``bool`` is not a number
(``height=True`` is refused, not read as 1 m), a float is not a count (``n=2.5`` is refused,
not truncated to 2), a string is not a number even when it spells one. NumPy scalars of the
right kind (``np.float32(1.4)``, ``np.int64(3)``) are accepted like Python ones.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from freewalk.errors import ParameterError, ShapeError

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.intp]

HEIGHT_RANGE = (0.5, 2.5)
"""Allowed body heights H, metres."""


def as_numbers(name: str, value: Any) -> FloatArray:
    """``value`` as a float array, refusing what only looks like numbers: booleans, strings,
    None, objects and ragged sequences (each a :class:`ParameterError` naming ``name``)."""
    if isinstance(value, bool | np.bool_ | str | bytes) or value is None:
        raise ParameterError(name, value, "a number")
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ParameterError(name, value, "a number or a sequence of numbers") from exc
    if raw.dtype.kind not in "iuf":
        raise ParameterError(name, value, "a number or a sequence of numbers")
    try:
        return np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:  # pragma: no cover - numeric dtypes
        raise ParameterError(name, value, "a number") from exc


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
    """Return ``value`` as a float array after checking that every element is a finite
    number (not a bool or a string) in ``[low, high]`` (ends open where asked). Raises
    :class:`ParameterError` naming ``name``."""
    arr = as_numbers(name, value)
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


def per_walker(name: str, value: ArrayLike, n: int, low: float, high: float, *,
               unit: str = "", low_open: bool = False, high_open: bool = False) -> FloatArray:
    """A per-walker parameter: a number (the same for every walker) or a sequence of ``n``
    numbers, each checked as by :func:`check_range`. Returns a new (n,) float array.

    Anything else (an empty list, a (2,) list for three walkers, a nested list) raises a
    :class:`ParameterError` naming ``name`` and the expected shape."""
    arr = as_numbers(name, value)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape != (n,)):
        where = "one walker" if n == 1 else f"{n} walkers"
        plural = "s" if n > 1 else ""
        raise ShapeError(name, arr.shape, f"a number or a sequence of {n} number{plural}, "
                         f"shape ({n},), for {where}")
    arr = check_range(name, arr, low, high, unit=unit, low_open=low_open, high_open=high_open)
    return np.array(np.broadcast_to(arr, (n,)), dtype=np.float64)


def check_scalar(name: str, value: Any, low: float, high: float, *, unit: str = "") -> float:
    """One finite number in ``[low, high]`` (not an array, a bool or a string)."""
    arr = as_numbers(name, value)
    if arr.ndim != 0:
        raise ShapeError(name, arr.shape, "a single number")
    return float(check_range(name, arr, low, high, unit=unit))


def check_int(name: str, value: Any, low: int, high: int) -> int:
    """An integer count or seed in ``[low, high]``: a Python or NumPy integer, not a bool,
    not a float (``2.5`` and ``2.0`` are refused alike: a count is exact)."""
    allowed = f"an integer in [{low}, {high}]"
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ParameterError(name, value, allowed)
    if not low <= int(value) <= high:
        raise ParameterError(name, int(value), allowed)
    return int(value)


def check_flag(name: str, value: Any) -> bool:
    """A yes/no setting: ``True`` or ``False`` (or a NumPy bool), nothing else (the string
    ``"no"`` would be true)."""
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(name, value, "True or False")
    return bool(value)


def check_height(height: ArrayLike) -> FloatArray:
    """Body height H in metres, within :data:`HEIGHT_RANGE`."""
    return check_range("height", height, *HEIGHT_RANGE, unit="m")
