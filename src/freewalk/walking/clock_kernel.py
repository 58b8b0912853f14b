"""Compiled (numba) rows of the model's clock (5.1 B, :mod:`freewalk.walking.clock`): one step
of the trapezoidal integration of t% (of fc), dR (of VR), dP (of VP) and the noise clocks (of
1 / smoothing) per walker, and each leg's cycle state from t% and Ds%.
:mod:`freewalk.walking.clock` holds the documentation and the typed entry points and imports
this module on first use.

Layouts (float64, C-contiguous; N rows): the integrals and their rates at both ends of the
step (N,); the noise clocks and their rates (N, C) or (1, C) (one shared by every row).
"""

from __future__ import annotations

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit


@jit
def trapezoid(value: float, rate_before: float, rate_after: float, dt: float) -> float:
    """One integration step: value + dt (rate_before + rate_after) / 2."""
    return value + 0.5 * dt * (rate_before + rate_after)


@jit
def advance_rows(dt: float, t: FloatArray, fc0: FloatArray, fc1: FloatArray,
                 d_rel: FloatArray, vr0: FloatArray, vr1: FloatArray, d_pers: FloatArray,
                 vp0: FloatArray, vp1: FloatArray, noise: FloatArray, rate0: FloatArray,
                 rate1: FloatArray, t_out: FloatArray, rel_out: FloatArray,
                 pers_out: FloatArray, noise_out: FloatArray) -> None:
    """Every row's step of ``dt`` seconds (:func:`trapezoid`): t% by fc, dR by VR, dP by VP,
    and each noise clock by its rate, the rates before (``...0``) and after (``...1``)."""
    for r in range(t.shape[0]):
        t_out[r] = trapezoid(t[r], fc0[r], fc1[r], dt)
        rel_out[r] = trapezoid(d_rel[r], vr0[r], vr1[r], dt)
        pers_out[r] = trapezoid(d_pers[r], vp0[r], vp1[r], dt)
    # a table of one row is every row's (r % 1 = 0; else r % N = r): no division a row
    each_a, each_b, each_c = noise.shape[0] > 1, rate0.shape[0] > 1, rate1.shape[0] > 1
    for r in range(noise_out.shape[0]):
        a, b, c = r if each_a else 0, r if each_b else 0, r if each_c else 0
        for k in range(noise_out.shape[1]):
            noise_out[r, k] = trapezoid(noise[a, k], rate0[b, k], rate1[c, k], dt)


@jit
def cycle_rows(t: FloatArray, stance: FloatArray, phase: FloatArray, support: BoolArray,
               double: BoolArray, single: BoolArray) -> None:
    """Each row's cycle state: t%l = t% mod 1, t%r = (t% + 0.5) mod 1 into ``phase`` (N, 2);
    a leg supports while its t% < Ds% ``stance`` (N,), ``support`` (N, 2); both legs
    (``double``, N) or exactly one (``single``)."""
    for r in range(t.shape[0]):
        left = t[r] % 1.0
        right = (t[r] + 0.5) % 1.0
        phase[r, 0] = left
        phase[r, 1] = right
        on_left = left < stance[r]
        on_right = right < stance[r]
        support[r, 0] = on_left
        support[r, 1] = on_right
        double[r] = on_left and on_right
        single[r] = on_left != on_right
