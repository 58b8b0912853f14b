"""The layout the compiled kernels take: a batch's array as rows, float64 and C-contiguous."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray


def as_rows(x: ArrayLike, shape: tuple[int, ...], tail: tuple[int, ...] = ()) -> FloatArray:
    """``x`` broadcast to ``(*shape, *tail)``, float64 and C-contiguous, as
    ``(prod(shape), *tail)`` rows: a view of ``x`` when it is already so (no copy, and no
    ``np.broadcast_to``: a step of one walker calls this a few dozen times)."""
    a = np.asarray(x, dtype=np.float64)
    full = (*shape, *tail)
    if a.shape != full or not a.flags.c_contiguous:
        a = np.ascontiguousarray(np.broadcast_to(a, full))
    return a.reshape(math.prod(shape), *tail)


def shape_of(x: ArrayLike) -> tuple[int, ...]:
    """``np.shape(x)``, without its dispatch for an array."""
    return x.shape if isinstance(x, np.ndarray) else np.shape(x)
