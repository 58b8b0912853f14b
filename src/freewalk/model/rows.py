"""The layout the compiled kernels take: a batch's array as rows, float64 and C-contiguous."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray

from freewalk.checks import FloatArray

_FLOAT64 = np.dtype(np.float64)

count_nonzero: Callable[[NDArray[Any]], int] = (
    np.core.multiarray.count_nonzero)  # type: ignore[attr-defined]
"""``np.count_nonzero`` of an array: NumPy's compiled function, without its Python wrapper
and dispatcher (nor ``ndarray.any``'s Python: one call, not three)."""


def as_rows(x: ArrayLike, shape: tuple[int, ...], tail: tuple[int, ...] = ()) -> FloatArray:
    """``x`` broadcast to ``(*shape, *tail)``, float64 and C-contiguous, as
    ``(prod(shape), *tail)`` rows: ``x`` itself or a view of it when it is already so (no
    copy, and no ``np.broadcast_to``: a step of one walker calls this a few dozen times)."""
    a = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else np.asarray(x, dtype=np.float64)
    full = (*shape, *tail)
    if a.shape != full or not a.flags.c_contiguous:
        a = np.ascontiguousarray(np.broadcast_to(a, full))
    elif shape[:1] and not shape[1:]:  # (one axis: len(shape) == 1, without len()'s call)
        return a
    return a.reshape(math.prod(shape), *tail)


def rows_many(shape: tuple[int, ...], *xs: tuple[ArrayLike, tuple[int, ...]]
              ) -> list[FloatArray]:
    """:func:`as_rows` ``(x, shape, tail)`` of each ``(x, tail)`` of ``xs``, in one call:
    with ``shape`` of one axis each ``x`` that is a float64 C-contiguous array of
    ``(*shape, *tail)`` already is itself, without :func:`as_rows`'s call (the prediction's
    pass of a step takes a dozen arrays this way)."""
    one = shape != () and not shape[1:]
    return [x if one and type(x) is np.ndarray and x.dtype is _FLOAT64
            and x.shape == (*shape, *tail) and x.flags.c_contiguous
            else as_rows(x, shape, tail) for x, tail in xs]


def rows_view(a: NDArray[Any], rows: int, tail: tuple[int, ...]) -> NDArray[Any]:
    """``a`` as (rows, *tail): a view when ``a`` is C-contiguous, else a contiguous copy (a
    caller that writes into it puts a copy back)."""
    if a.flags.c_contiguous:
        return a.reshape(rows, *tail)
    return np.ascontiguousarray(a).reshape(rows, *tail)


def shape_of(x: ArrayLike) -> tuple[int, ...]:
    """``np.shape(x)``, without its dispatch for an array (nor ``isinstance``'s call: a
    subclass takes NumPy's way, to the same shape)."""
    return x.shape if type(x) is np.ndarray else np.shape(x)


def broadcast_shape(*shapes: tuple[int, ...]) -> tuple[int, ...]:
    """``np.broadcast_shapes(*shapes)`` (a ``ValueError`` for shapes that do not broadcast),
    without NumPy's arrays built for it where every shape is ``()`` or one and the same (a
    step of a crowd or of one walker)."""
    out: tuple[int, ...] = ()
    for s in shapes:
        if s == out or not s:
            continue
        out = s if not out else np.broadcast_shapes(out, s)
    return out


def contiguous(x: ArrayLike, shape: tuple[int, ...], dtype: DTypeLike = None) -> NDArray[Any]:
    """``np.ascontiguousarray(np.broadcast_to(x, shape), dtype=dtype)``: ``x`` itself when it
    is already a C-contiguous array of that shape (and dtype), without NumPy's broadcast (a
    Walker's corrected step asks for about 60 of these)."""
    if type(x) is np.ndarray:
        if x.shape == shape and x.flags.c_contiguous and (dtype is None or x.dtype == dtype):
            return x
        if shape and x.ndim <= len(shape):
            # (a copy by assignment: the same values as NumPy's broadcast and copy, without
            # the broadcast's Python; shape () keeps NumPy's (1,) result)
            out = np.empty(shape, x.dtype if dtype is None else dtype)
            out[...] = x
            return out
    return np.ascontiguousarray(np.broadcast_to(x, shape), dtype=dtype)


def contiguous_rows(shape: tuple[int, ...], rows: tuple[int, ...], *xs: ArrayLike,
                    dtype: DTypeLike = None) -> list[NDArray[Any]]:
    """``contiguous(x, shape, dtype).reshape(rows)`` of each of ``xs``, in one call: each
    ``x`` that is already a C-contiguous array of that shape (and dtype) only reshaped (a
    view), without :func:`contiguous`'s call (a corrected step of one walker takes a few
    dozen arrays into the plan's kernels this way). Where ``rows`` is ``shape`` no reshape
    is made; a ``dtype`` given as a NumPy dtype is compared by identity first."""
    out = [x if type(x) is np.ndarray and x.shape == shape and x.flags.c_contiguous
           and (dtype is None or x.dtype is dtype or x.dtype == dtype)
           else contiguous(x, shape, dtype) for x in xs]
    return out if rows == shape else [x.reshape(rows) for x in out]
