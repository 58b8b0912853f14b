"""Parts of a batch of walkers: the records of a crowd (state, model data, poses) cut to some
of its walkers and put back.

Every per-walker array of these records has the walker axis first, so a part of the crowd is
the same records with those arrays indexed. A crowd uses this to take a step again in two
halves for the walkers that need it (5.2's adaptive time increment) without changing the
others: each walker moves exactly as it would alone.
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

import numpy as np

from freewalk.checks import IntArray

T = TypeVar("T")


def _opaque(obj: object) -> bool:
    """Objects shared by the whole batch: tables, paths, floors, styles (not cut)."""
    from freewalk.model.floor import Floor
    from freewalk.model.personify import Style
    from freewalk.model.trajectories import ControlTable
    from freewalk.paths import Path

    return isinstance(obj, ControlTable | Path | Floor | Style)


def take(obj: T, index: IntArray, n: int) -> T:
    """``obj`` with every array whose first axis has length ``n`` (the walkers) indexed by
    ``index``; dataclasses, named tuples and dicts are taken field by field."""
    out: T = _map(obj, n, lambda a: a[index])
    return out


def put(obj: T, index: IntArray, part: T, n: int) -> T:
    """A copy of ``obj`` whose walkers ``index`` are those of ``part`` (a :func:`take` of
    the same records)."""

    def merge(a: np.ndarray[Any, Any], b: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
        out = np.array(a, copy=True)
        out[index] = b
        return out

    out: T = _zip(obj, part, n, merge)
    return out


def _map(obj: Any, n: int, fn: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return fn(obj) if obj.ndim >= 1 and obj.shape[0] == n else obj
    if isinstance(obj, dict):
        return {k: _map(v, n, fn) for k, v in obj.items()}
    if _opaque(obj):
        return obj
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return type(obj)(*(_map(v, n, fn) for v in obj))
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.replace(obj, **{f.name: _map(getattr(obj, f.name), n, fn)
                                           for f in dataclasses.fields(obj) if f.init})
    return obj


def _zip(obj: Any, part: Any, n: int, fn: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return fn(obj, part) if obj.ndim >= 1 and obj.shape[0] == n else obj
    if isinstance(obj, dict):
        return {k: _zip(v, part[k], n, fn) for k, v in obj.items()}
    if _opaque(obj):
        return obj
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return type(obj)(*(_zip(a, b, n, fn) for a, b in zip(obj, part, strict=True)))
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return dataclasses.replace(obj, **{
            f.name: _zip(getattr(obj, f.name), getattr(part, f.name), n, fn)
            for f in dataclasses.fields(obj) if f.init})
    return obj
