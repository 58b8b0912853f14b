"""Compiled (numba) parts of :func:`freewalk.walking.smooth.smooth_ramp` for an array and one
width: the arithmetic before and after its fourth power, which stays NumPy's (``u ** 4``, the
same power function as the NumPy expression; on a machine with SVML it is not the C library's,
so a compiled power would not give the same bits).

The same operations, in the same order, as the NumPy expression: ``u = clip((x / w + 1) / 2,
0, 1)`` with NumPy's clip (a NaN stays NaN), then ``x`` where ``x >= w`` and
``2 w u^4 (2.5 + u (u - 3))`` elsewhere. A step of one walker ramps two small arrays: the
NumPy expression is a dozen ufunc calls of about a microsecond each, these two calls and the
power about three.

Array layouts (float64, C-contiguous, flat): ``x``, ``u``, ``p`` (the power) and ``out`` (N,).
"""

from __future__ import annotations

from freewalk.checks import FloatArray
from freewalk.compiled import jit


@jit
def ramp_u(x: FloatArray, width: float, u: FloatArray) -> None:
    """``u`` = clip((x / width + 1) * 0.5, 0, 1), as NumPy's clip of float64 takes it (the
    maximum then the minimum, each keeping a NaN of its first operand)."""
    for i in range(x.shape[0]):
        v = (x[i] / width + 1.0) * 0.5
        if v == v:  # (a NaN stays NaN)
            v = v if v > 0.0 else 0.0
            v = v if v < 1.0 else 1.0
        u[i] = v


@jit
def ramp_out(x: FloatArray, width: float, u: FloatArray, p: FloatArray, out: FloatArray
             ) -> None:
    """``out`` = x where x >= width, else 2 width p (2.5 + u (u - 3)), ``p`` = u ** 4."""
    twice = 2.0 * width
    for i in range(x.shape[0]):
        xi = x[i]
        if xi >= width:
            out[i] = xi
        else:
            ui = u[i]
            out[i] = twice * p[i] * (2.5 + ui * (ui - 3.0))
