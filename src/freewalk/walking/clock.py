"""The model's clock (5.1 B): relative time t% as the integral of fc(t), the covered relative
distance dR as the integral of VR(t), and each leg's cycle state.

Integration is trapezoidal, so a parameter that changes between two steps changes the rates
smoothly and never the integrated values: no jump in t% or dR, hence none in any trajectory.
For free walking at unit acceleration VR(t) = t this gives t% = 0.495 VR^(3/2)
(the paper's analytic case; tests check it).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import BoolArray, FloatArray
from freewalk.model.rows import as_rows, broadcast_shape, shape_of


def cumulative(rates: ArrayLike, dt: float, start: ArrayLike = 0.0) -> FloatArray:
    """Trapezoidal running integral over the last axis (frames): out[..., 0] = start,
    out[..., k] = start + sum of the trapezoids up to frame k. The same rule as a crowd's
    step (:func:`advance`), applied to a whole clip at once."""
    r = np.asarray(rates, dtype=np.float64)
    steps = 0.5 * dt * (r[..., 1:] + r[..., :-1])
    out = np.empty_like(r)
    out[..., 0] = 0.0
    np.cumsum(steps, axis=-1, out=out[..., 1:])
    return np.asarray(out + np.asarray(start)[..., None])


class CycleState(NamedTuple):
    """Per-leg state from t%l, t%r and Ds% (5.1 B); arrays of the batch shape (..., 2) for
    (left, right) or (...) for the whole body."""

    phase: FloatArray
    """t%l, t%r in [0, 1)."""
    support: BoolArray
    """True while the leg is in its support state (t%leg < Ds%), False in balance."""
    double_support: BoolArray
    """(...) True while both legs support."""
    single_support: BoolArray
    """(...) True while exactly one leg supports."""


def cycle_state(t_left: ArrayLike, stance: ArrayLike) -> CycleState:
    """Cycle state of both legs: t%l = t% mod 1, t%r = (t% + 0.5) mod 1; a leg supports
    while its t% < Ds%, and balances (swings) after (compiled:
    :func:`freewalk.walking.clock_kernel.cycle_rows`; the arrays have the shape of ``t_left``
    and ``stance`` broadcast)."""
    import freewalk.walking.clock_kernel as clock_kernel  # numba loads on first use

    # (np.asarray inlined: the array itself where it is one of float64 already)
    t = t_left if type(t_left) is np.ndarray and t_left.dtype is _FLOAT64 \
        else np.asarray(t_left, dtype=np.float64)
    ds = stance if type(stance) is np.ndarray and stance.dtype is _FLOAT64 \
        else np.asarray(stance, dtype=np.float64)
    shape = broadcast_shape(t.shape, ds.shape)
    phase = np.empty((*shape, 2))
    support = np.empty((*shape, 2), dtype=bool)
    both = np.empty(shape, dtype=bool)
    single = np.empty(shape, dtype=bool)
    if shape[:1] and not shape[1:]:  # (one axis: the outputs are the kernel's rows already)
        clock_kernel.cycle_rows(as_rows(t, shape), as_rows(ds, shape), phase, support, both,
                                single)
    else:
        clock_kernel.cycle_rows(as_rows(t, shape), as_rows(ds, shape), phase.reshape(-1, 2),
                                support.reshape(-1, 2), both.reshape(-1), single.reshape(-1))
    return CycleState(phase=phase, support=support, double_support=both,
                      single_support=single)


_FLOAT64 = np.dtype(np.float64)


class Clocks(NamedTuple):
    """The integrals of a step (:func:`advance`), each of its walkers' shape."""

    t_pct: FloatArray
    d_rel: FloatArray
    d_pers: FloatArray
    noise_clock: FloatArray
    """(..., C) the noise clocks."""


def advance(dt: float, t_pct: FloatArray, fc: tuple[FloatArray, FloatArray],
            d_rel: FloatArray, vr: tuple[FloatArray, FloatArray], d_pers: FloatArray,
            vp: tuple[FloatArray, FloatArray], noise_clock: FloatArray,
            noise_rate: tuple[FloatArray, FloatArray]) -> Clocks:
    """One step of ``dt`` seconds of a crowd's clocks (5.1 B): t% by fc, dR by VR, dP by VP and
    the noise clocks by their rates, each rate given (before, after) the step; every value is
    value + dt (rate before + rate after) / 2, in one compiled pass
    (:func:`freewalk.walking.clock_kernel.advance_rows`). New arrays: the inputs are left as
    they were (a step taken again from them, in halves, starts from the same clocks)."""
    values = (t_pct, fc[0], fc[1], d_rel, vr[0], vr[1], d_pers, vp[0], vp[1])
    shape = shape_of(t_pct)
    for x in values:
        if type(x) is not np.ndarray or x.shape != shape or x.dtype is not _FLOAT64 \
                or not x.flags.c_contiguous:
            break
    else:
        # (every value the kernel's row already, as a crowd's step has them: no broadcast,
        # no conversion; their shape the rows' when it is one axis)
        if len(shape) == 1:
            return _advanced(dt, values, shape, noise_clock, noise_rate)
    shape = broadcast_shape(*[shape_of(x) for x in values])
    return _advanced(dt, tuple(as_rows(x, shape) for x in values), shape, noise_clock,
                     noise_rate)


def _advanced(dt: float, values: tuple[FloatArray, ...], shape: tuple[int, ...],
              noise_clock: FloatArray, noise_rate: tuple[FloatArray, FloatArray]) -> Clocks:
    """:func:`advance` of the values as the kernel's rows (N,) of the batch ``shape``."""
    import freewalk.walking.clock_kernel as clock_kernel  # numba loads on first use

    noise_shape = broadcast_shape(shape_of(noise_clock), shape_of(noise_rate[0]),
                                  shape_of(noise_rate[1]))
    columns = noise_shape[-1]
    out = Clocks(np.empty(shape), np.empty(shape), np.empty(shape), np.empty(noise_shape))
    total = math.prod(noise_shape[:-1])
    # (each table that is the kernel's already, (1, C) or (N, C) as a Walker's and a crowd's
    # are, itself: no _table call)
    tables = [x if type(x) is np.ndarray and x.dtype is _FLOAT64 and x.flags.c_contiguous
              and x.ndim == 2 and x.shape[-1] == columns and x.shape[0] in (1, total)
              else _table(x, noise_shape) for x in (noise_clock, *noise_rate)]
    t, fc0, fc1, rel, vr0, vr1, pers, vp0, vp1 = values
    clock_kernel.advance_rows(
        float(dt), t, fc0, fc1, rel, vr0, vr1, pers, vp0, vp1, *tables,
        *_flat(out, shape, noise_shape, columns))
    return out


def _table(x: FloatArray, noise_shape: tuple[int, ...]) -> FloatArray:
    """A noise clock or rate table as the kernel's rows: (1, C) for a table shared by every
    row of the batch ``noise_shape`` (..., C), else (N, C)."""
    columns = noise_shape[-1]
    total = math.prod(noise_shape[:-1])
    a = x if type(x) is np.ndarray and x.dtype is _FLOAT64 and x.flags.c_contiguous \
        else np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim == 2 and a.shape[-1] == columns and a.shape[0] in (1, total):
        return a
    if a.ndim and a.shape[-1] == columns and a.size // columns in (1, total):
        return a.reshape(-1, columns)
    return as_rows(a, noise_shape).reshape(-1, columns)


def _flat(out: Clocks, shape: tuple[int, ...], noise_shape: tuple[int, ...], columns: int
          ) -> tuple[FloatArray, ...]:
    """The new clocks as the kernel's rows: (N,) and (N, C), each array itself where it has
    that shape already (a crowd's step: no reshape's call)."""
    if shape[:1] and not shape[1:] and noise_shape[1:] and not noise_shape[2:]:
        return out
    return (out.t_pct.reshape(-1), out.d_rel.reshape(-1), out.d_pers.reshape(-1),
            out.noise_clock.reshape(-1, columns))
