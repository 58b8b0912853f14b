"""Smooth functions of the planned correction: every switch of the plan is one of these, so
the targets vary continuously (C1 or better) in time.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray

LOWPASS_MAX_STEP = 0.1
"""Longest time step a low-pass filter integrates at once, seconds (a stalled stepper does
not make the filtered value jump)."""


_CLIP: np.ufunc = np.core.umath.clip  # type: ignore[attr-defined]  # (not in the stubs)
CLIP_UFUNC: np.ufunc = _CLIP
"""``np.clip``'s ufunc itself, for a caller that clips arrays in an expression without even
:func:`clip`'s call (its result an array for arrays)."""


def clip(x: FloatArray, lo: FloatArray | float, hi: FloatArray | float) -> FloatArray:
    """``np.clip(x, lo, hi)``: the same ufunc, without ``np.clip``'s Python (a step of one
    walker clips a dozen arrays of two feet)."""
    out = _CLIP(x, lo, hi)
    # (np.asarray of a ufunc's result: the array itself, without the call, where it is one;
    # the functions below alike)
    return out if type(out) is np.ndarray else np.asarray(out)


def length(v: FloatArray) -> FloatArray:
    """``np.linalg.norm(v, axis=-1)``: the same products and sum, without its Python."""
    out = np.sqrt(np.add.reduce(v * v, axis=-1))
    return out if type(out) is np.ndarray else np.asarray(out)


def softplus(x: FloatArray, width: float | FloatArray) -> FloatArray:
    """max(x, 0) rounded over ``width`` (width * log(1 + exp(x / width)))."""
    out = width * np.logaddexp(0.0, x / width)
    return out if type(out) is np.ndarray else np.asarray(out)


def smooth_ramp(x: FloatArray, width: float | FloatArray) -> FloatArray:
    """max(x, 0) rounded over [-width, width] (C3): exactly 0 below -width and x above
    width, its slope a smootherstep between (5/32 width where x = 0). Unlike a softplus,
    it has no tail: a value well below 0 gives 0 exactly, so the rounding can be as wide as
    the motion through it needs."""
    if type(width) is float and type(x) is np.ndarray and x.dtype == np.float64 \
            and x.flags.c_contiguous:
        # (the same operations compiled around NumPy's power: a step of one walker ramps two
        # small arrays, :mod:`freewalk.walking.ramp_kernel`)
        import freewalk.walking.ramp_kernel as ramp_kernel  # numba loads on first use

        flat = x.reshape(-1)
        u: FloatArray
        out: FloatArray
        u, out = np.empty((2, *flat.shape))  # (two rows of one array: one call)
        ramp_kernel.ramp_u(flat, width, u)
        ramp_kernel.ramp_out(flat, width, u, u ** 4, out)
        return out.reshape(x.shape)
    w = np.asarray(width, dtype=np.float64)
    u = clip((np.asarray(x) / w + 1.0) * 0.5, 0.0, 1.0)
    inside = 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))
    out = np.where(x >= w, x, inside)
    return out if type(out) is np.ndarray else np.asarray(out)


def sigmoid(x: FloatArray) -> FloatArray:
    """The logistic function, 0 to 1."""
    out = 0.5 * (1.0 + np.tanh(0.5 * x))
    return out if type(out) is np.ndarray else np.asarray(out)


def saturate(x: FloatArray, limit: FloatArray) -> FloatArray:
    """x, bent smoothly (C2) beyond 60 % of +-limit so that it never exceeds it."""
    knee = 0.9 * limit
    over = np.abs(x) - knee
    bent = knee + (limit - knee) * np.tanh(np.maximum(over, 0.0) / (limit - knee))
    out = np.where(over > 0.0, np.sign(x) * bent, x)
    return out if type(out) is np.ndarray else np.asarray(out)


def smooth_max(a: FloatArray, b: FloatArray, width: float) -> FloatArray:
    """max(a, b), rounded over ``width`` where they are close (by width / 2 where equal)."""
    d = a - b
    out = 0.5 * (a + b + np.sqrt(d * d + width * width))
    return out if type(out) is np.ndarray else np.asarray(out)


def ramp_max(a: FloatArray, b: FloatArray, width: float | FloatArray) -> FloatArray:
    """max(a, b), rounded where they are within ``width`` of each other (by 5/32 width
    where equal) and exact beyond (:func:`smooth_ramp`; :func:`smooth_max`'s rounding
    reaches further and lifts the maximum by width / 2 where they are equal)."""
    out = b + smooth_ramp((a if type(a) is np.ndarray else np.asarray(a)) - b, width)
    return out if type(out) is np.ndarray else np.asarray(out)


def smootherstep(u: FloatArray) -> FloatArray:
    """6 u^5 - 15 u^4 + 10 u^3, in Horner's order: 0 to 1 over [0, 1], its slope and
    curvature 0 at both ends. (A C-contiguous float64 array in one compiled pass, the same
    operations: :func:`freewalk.walking.smooth_kernel.smootherstep_rows`.)"""
    if type(u) is np.ndarray and u.dtype is _FLOAT64 and u.flags.c_contiguous:
        import freewalk.walking.smooth_kernel as smooth_kernel  # numba loads on first use

        done = np.empty(u.shape)
        smooth_kernel.smootherstep_rows(u.reshape(-1), done.reshape(-1))
        return done
    out = u * u * u * (10.0 + u * (6.0 * u - 15.0))
    return out if type(out) is np.ndarray else np.asarray(out)


def smootherstep_of(u: float) -> float:
    """:func:`smootherstep` of a float, as a float: its expression's operations in their
    order (one walker's band gates, :func:`freewalk.walking.plan._fast_share`)."""
    return u * u * u * (10.0 + u * (6.0 * u - 15.0))


def soft_clamp(x: FloatArray, lo: FloatArray, hi: FloatArray, width: float) -> FloatArray:
    """x clamped to [lo, hi], the corners rounded over ``width`` (exactly 0 where lo = hi = 0)."""
    out = x + softplus(lo - x, width) - softplus(x - hi, width)
    return out if type(out) is np.ndarray else np.asarray(out)


def hermite_basis(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The quintic Hermite bases from (value 1, slope 0) and (0, 1) at u = 0 to rest (value,
    slope and curvature 0) at u = 1; zero curvature at u = 0 too. (A C-contiguous float64
    array in one compiled pass, the same operations:
    :func:`freewalk.walking.smooth_kernel.hermite_rows`.)"""
    if type(u) is np.ndarray and u.dtype is _FLOAT64 and u.flags.c_contiguous:
        import freewalk.walking.smooth_kernel as smooth_kernel  # numba loads on first use

        both = np.empty((2, *u.shape))  # (two rows of one array: one call)
        rows = both.reshape(2, -1)
        smooth_kernel.hermite_rows(u.reshape(-1), rows[0], rows[1])
        return both[0], both[1]  # (of a 0-d array, scalars: as its NumPy expressions)
    u2 = u * u
    u3 = u2 * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    h1 = u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2
    return h0, h1


def lowpass(x: FloatArray, times: FloatArray, carried: FloatArray, last_time: FloatArray,
             tau: float | FloatArray, below: float | None = None, *,
             steps: FloatArray | None = None, restart: BoolArray | None = None
             ) -> tuple[FloatArray, FloatArray]:
    """x (F, ...) through a critically damped second-order low-pass filter of time constant
    ``tau`` over the frames, from the carried (value, rate) (..., 2) at ``last_time`` (NaN:
    start at rest on the first value). With ``below`` (a softness) the filter's value never
    exceeds x (a smooth minimum of the two, rounded over ``below``, fed back): x falling is
    followed at once, x rising with the filter's lag. Each step integrates the filter exactly
    for the input held over it, at most LOWPASS_MAX_STEP long. Returns the filtered values
    and the new carry. ``steps``: the frames' :func:`time_steps`, when the caller has them.
    ``restart`` (F, ...): frames at which the filter rests on x (its value x, exactly), the
    frame after each starting from rest on its own x (as after a NaN carry; a chunk that
    ends on one carries NaN on).
    ``tau`` an array (F, ...): a time constant per frame and row
    (:func:`freewalk.walking.smooth_kernel.lowpass_timed_rows`; session 25, the toes' lift of
    the slowest walks, :func:`freewalk.walking.plan._toes_up_time`).
    (The recursion over the frames is compiled:
    :func:`freewalk.walking.smooth_kernel.lowpass_rows`.)"""
    if below is not None and not isinstance(tau, np.ndarray) and tau <= 0.0:
        return x, carried
    import freewalk.walking.smooth_kernel as smooth_kernel  # numba loads on first use

    # (np.asarray and np.ascontiguousarray inlined, here and below: the array itself where
    # it is one already, without the calls; a step of one walker runs five of these filters)
    xs = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else np.asarray(x, np.float64)
    frames, batch = xs.shape[0], xs.shape[1:]
    rows = xs.reshape(frames, -1)
    if not rows.flags.c_contiguous:
        rows = np.ascontiguousarray(rows)
    # (a copy: the kernel writes the new carry into it, from NaN at rest on the first input)
    # (``_rows_of(carried, (*batch, 2), copy=True)`` inlined where it has that shape already)
    if type(carried) is np.ndarray and carried.dtype is _FLOAT64 \
            and carried.shape == (*batch, 2):
        carry = carried.reshape(-1, 2).copy()
    else:
        carry = _rows_of(carried, (*batch, 2), copy=True).reshape(-1, 2)
    dt = time_steps(times, frames, last_time) if steps is None else steps
    out = np.empty(rows.shape)
    if restart is None:
        again = _NO_RESTART
    elif type(restart) is np.ndarray and restart.shape == xs.shape \
            and restart.flags.c_contiguous:
        again = restart.reshape(frames, -1)
    else:
        again = np.ascontiguousarray(np.broadcast_to(restart, xs.shape)).reshape(frames, -1)
    soft = 0.0 if below is None else float(below)
    if isinstance(tau, np.ndarray):
        taus = np.ascontiguousarray(np.broadcast_to(tau, xs.shape), np.float64)
        smooth_kernel.lowpass_timed_rows(rows, dt, taus.reshape(frames, -1), soft,
                                         below is not None, again, carry, out)
    else:
        w = 1.0 / tau
        smooth_kernel.lowpass_rows(rows, dt, np.exp(-w * dt), w, soft, below is not None,
                                   again, carry, out)
    return out.reshape(xs.shape), carry.reshape(*batch, 2)


_FLOAT64 = np.dtype(np.float64)
_NO_RESTART = np.zeros((0, 0), dtype=bool)
"""No frame at which a filter rests (:func:`lowpass`'s ``restart`` None)."""


def _rows_of(x: FloatArray, shape: tuple[int, ...], copy: bool = False) -> FloatArray:
    """``x`` broadcast to ``shape``, float64 and C-contiguous (a copy with ``copy``): ``x``
    itself, or the copy by assignment, when it has that shape, without NumPy's broadcast."""
    a = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else np.asarray(x, np.float64)
    if a.shape != shape:
        return np.array(np.broadcast_to(a, shape))
    if copy or not a.flags.c_contiguous:
        return a.copy()
    return a


def time_steps(times: FloatArray, frames: int, last_time: FloatArray) -> FloatArray:
    """The frames' time steps (F,) from ``last_time`` (NaN: the first frame's step is 0),
    clipped to [0, LOWPASS_MAX_STEP] (``times`` (F, ...) alike across the batch)."""
    t = np.asarray(times, dtype=np.float64).reshape(frames, -1)[:, 0]
    t_last = float(np.asarray(last_time).reshape(-1)[0])
    start = t_last if math.isfinite(t_last) or not frames else float(t[0])
    if frames == 1:
        # (one frame, a step's: its step within the clip's bounds is itself, without the
        # ufuncs; a step at a bound, or NaN, takes them)
        one = float(t[0]) - start
        if 0.0 < one < LOWPASS_MAX_STEP:
            return np.array([one])
    dt = np.empty(frames)
    if frames:
        dt[0] = t[0] - start
        np.subtract(t[1:], t[:-1], out=dt[1:])
    np.maximum(dt, 0.0, out=dt)
    return np.minimum(dt, LOWPASS_MAX_STEP, out=dt)


LOOKAHEAD_BINS = 100
"""Bins over a cycle of the table of the legs' needs that :func:`lookahead` reads ahead."""


def lookahead(need: FloatArray, prefer: FloatArray, phase: FloatArray, times: FloatArray,
              table: FloatArray, last: FloatArray, last_time: FloatArray,
              tau: float | FloatArray,
              below: float, prefer_width: float, horizon: float, *,
              steps: FloatArray | None = None, bins: int = LOOKAHEAD_BINS
              ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The pelvis's planned drop (F, ...) read ahead of the frames, causally: the legs' need
    ``need`` (F, ...) of the coming ``horizon`` seconds as it was at the same t% (``phase``,
    (F, ...)) of the cycle before (a table (..., LOOKAHEAD_BINS) carried with ``last``
    (..., 2), the t% and need of the last frame), each joined with the frame's ``prefer`` by
    a rounded maximum, then negated and run backwards in time through the filter of
    :func:`lowpass` with ``below`` (time constant ``tau``, one or (F, ...) the frame's and
    row's): never above the frame's own
    negated join, and lowered ahead of a coming need as a filter that follows falls at once
    would have been, coming back from it. Returns it with the new table and ``last``. (The
    recursion is compiled: :func:`freewalk.walking.smooth_kernel.lookahead_rows`; ``steps``
    as :func:`lowpass` takes them; ``bins``: the table's over a cycle.)"""
    import freewalk.walking.smooth_kernel as smooth_kernel  # numba loads on first use

    ns = need if type(need) is np.ndarray and need.dtype is _FLOAT64 \
        else np.asarray(need, np.float64)
    frames, batch = ns.shape[0], ns.shape[1:]
    rows = ns.reshape(frames, -1)
    if not rows.flags.c_contiguous:
        rows = np.ascontiguousarray(rows)
    # (``_rows_of`` inlined where the array is so already: only its reshape's call)
    pref, ph = [x.reshape(frames, -1) if type(x) is np.ndarray and x.dtype is _FLOAT64
                and x.shape == ns.shape and x.flags.c_contiguous
                else _rows_of(x, ns.shape).reshape(frames, -1) for x in (prefer, phase)]
    # (the table is written into a new array as the kernel copies each row of the carried
    # one, and the last frame is updated in a copy: never the carried arrays)
    carried = table.reshape(-1, bins) if type(table) is np.ndarray \
        and table.dtype is _FLOAT64 and table.shape == (*batch, bins) \
        and table.flags.c_contiguous else _rows_of(table, (*batch, bins)).reshape(-1, bins)
    tab = np.empty(carried.shape)
    if type(last) is np.ndarray and last.dtype is _FLOAT64 and last.shape == (*batch, 2):
        lst = last.reshape(-1, 2).copy()
    else:
        lst = _rows_of(last, (*batch, 2), copy=True).reshape(-1, 2)
    dt = time_steps(times, frames, last_time) if steps is None else steps
    out = np.empty(rows.shape)
    w = np.empty(rows.shape)
    np.divide(1.0, tau if isinstance(tau, float) else _rows_of(tau, ns.shape).reshape(rows.shape),
              out=w)
    smooth_kernel.lookahead_rows(rows, pref, ph, dt, w,
                                 float(below), float(prefer_width), float(horizon), carried,
                                 tab, lst, out)
    return (out.reshape(ns.shape), tab.reshape(*batch, bins),
            lst.reshape(*batch, 2))
