"""Compiled (numba) passes of the pivot of each foot (:func:`freewalk.walking.plan._pivot`,
4.3: the support point fixed in the world), around the two NumPy calls whose bits the C
library's functions need not share (the logistic shares' ``np.tanh``, the hover's ``u ** 4``):

1. :func:`pivot_front`: the sole's slope (:func:`freewalk.walking.plan._sole_pitch`), the
   tilt and the untilted slope (:func:`freewalk.walking.plan._pivot_weights`), the level
   the coach's heel is held above, and the arguments of the two logistic functions' ``tanh``;
2. :func:`pivot_mid`: the logistic shares finished, the pivot
   (:func:`freewalk.walking.plan_kernel.pivot_rows`) and the hover's clipped argument
   (:func:`freewalk.walking.ramp_kernel.ramp_u`);
3. :func:`pivot_tail`: the hover rounded (:func:`freewalk.walking.ramp_kernel.ramp_out`),
   the landing's ease (``land_ease_rows``) and where each pivot is held (``held_rows``).

Session 18 (pivotlift): the hover's power is numba's ``math.pow(u, 4.0)``, which gives
NumPy's ``u ** 4`` bits here (both the C library's ``pow``; numba's own ``u ** 4`` does
not: it multiplies), so :func:`pivot_rest` takes the second and third passes in one call;
the ``tanh`` stays NumPy's (its own SIMD loop, not the C library's).

The operations of the NumPy expressions they replace, in their order (the same bits):
``sigmoid(x) = 0.5 * (1 + tanh(0.5 x))`` of ``(foot_z - untilted) / PIVOT_BAND`` and
``-(toe_z - untilted) / PIVOT_BAND``; ``untilted = slope - tilt``.

Array layouts (float64 unless said, C-contiguous unless said): (F, B, 2) per foot (frames,
walkers, feet), ``anchors`` (F, B, 2, 4, 3), ``foot_x`` and ``toe_x`` the coach's heel and
toes (F, B, 2, 3, any strides), ``args`` (2, F, B, 2): heel then extremity.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit
from freewalk.walking.plan_kernel import _norm, held_rows, land_ease_rows, pivot_rows
from freewalk.walking.ramp_kernel import ramp_out, ramp_u

TILT_NONE = 0
""":func:`pivot_front`'s ``tilt_mode``: the foot is not tilted (tilt 0)."""
TILT_SLOPE = 1
"""... tilted by the slope of its sole on the anchors (a level floor)."""
TILT_GIVEN = 2
"""... by ``tilt_in`` (on a height field: :func:`freewalk.walking.plan._slope_tilt`,
NumPy's)."""


@jit
def pivot_front(anchors: FloatArray, foot_x: FloatArray, toe_x: FloatArray, tilt_mode: int,
                tilt_in: FloatArray, uneven: bool, band: float, tilt: FloatArray,
                untilted: FloatArray, level: FloatArray, heel_z: FloatArray,
                args: FloatArray) -> None:
    """Per foot: the sine of the sole line's rise on the anchors (heel to extremity, its
    length at least 1e-9), ``tilt`` (by ``tilt_mode``), ``untilted = slope - tilt``,
    ``level`` (0 on an ``uneven`` floor, else ``untilted``), the coach's heel height
    ``heel_z``, and the logistic arguments ``args[0] = 0.5 ((heel_z - untilted) / band)``,
    ``args[1] = 0.5 (-(toe_z - untilted) / band)`` whose ``tanh`` the caller takes."""
    frames, walkers = tilt.shape[0], tilt.shape[1]
    for k in range(frames):
        for b in range(walkers):
            for s in range(2):
                d0 = anchors[k, b, s, 3, 0] - anchors[k, b, s, 0, 0]
                d1 = anchors[k, b, s, 3, 1] - anchors[k, b, s, 0, 1]
                d2 = anchors[k, b, s, 3, 2] - anchors[k, b, s, 0, 2]
                slope = d2 / max(_norm(d0, d1, d2), 1e-9)  # (as ``sole_pitch_rows``)
                if tilt_mode == TILT_SLOPE:
                    t = slope
                elif tilt_mode == TILT_GIVEN:
                    t = tilt_in[k, b, s]
                else:
                    t = 0.0
                u = slope - t
                tilt[k, b, s] = t
                untilted[k, b, s] = u
                level[k, b, s] = 0.0 if uneven else u
                z = foot_x[k, b, s, 2]
                heel_z[k, b, s] = z
                args[0, k, b, s] = 0.5 * ((z - u) / band)
                args[1, k, b, s] = 0.5 * (-(toe_x[k, b, s, 2] - u) / band)


@jit
def pivot_mid(anchors: FloatArray, sites: FloatArray, heel_z: FloatArray, args: FloatArray,
              level: FloatArray, since: FloatArray, phase: FloatArray, stance: FloatArray,
              heights: FloatArray, reach_base: FloatArray, pivots: FloatArray,
              ground_sites: FloatArray, ground_anc: FloatArray, contact: BoolArray,
              last_contact: BoolArray, last_swung: BoolArray, consts: FloatArray,
              strike: FloatArray, ramp: bool, width: float, weights: FloatArray,
              at: FloatArray, above: FloatArray, swung: BoolArray, slow: FloatArray,
              stretch_w: FloatArray, u: FloatArray, low_share: float, low: FloatArray
              ) -> None:
    """The logistic shares from their ``tanh`` (``args``, in place: ``0.5 (1 + t)``), then
    :func:`freewalk.walking.plan_kernel.pivot_rows` (its arguments and outputs, the landing's
    lift below the pivot ``low_share`` and its carry ``low`` last), then, with
    ``ramp``, the hover's clipped argument ``u`` of ``above`` over ``width``
    (:func:`freewalk.walking.ramp_kernel.ramp_u`; flat rows)."""
    flat = args.reshape(-1)
    for i in range(flat.shape[0]):
        flat[i] = 0.5 * (1.0 + flat[i])
    pivot_rows(anchors, sites, heel_z, args[0], args[1], level, since, phase, stance, heights,
               reach_base, pivots, ground_sites, ground_anc, contact, last_contact,
               last_swung, consts, strike, weights, at, above, swung, slow, stretch_w,
               low_share, low)
    if ramp:
        ramp_u(above.reshape(-1), width, u)


@jit
def pivot_tail(anchors: FloatArray, sites: FloatArray, above: FloatArray, u: FloatArray,
               power: FloatArray, ramp: bool, width: float, weights: FloatArray,
               contact: BoolArray, swung: BoolArray, since: FloatArray, slow: FloatArray,
               ease_consts: FloatArray, held_consts: FloatArray, slow_consts: FloatArray,
               hover: FloatArray, ease: FloatArray, held: FloatArray) -> None:
    """The hover (F, B, 2, 3): with ``ramp``, ``smooth_ramp(above, width)`` from ``u`` and
    its fourth ``power`` (:func:`freewalk.walking.ramp_kernel.ramp_out`), else 0 (a mandatory
    support range: the foot on the floor at once); the landing's ease (F, B, 2,
    ``land_ease_rows``) and where each pivot is held (``held_rows``, raised by the hover
    with ``ramp``)."""
    if ramp:
        ramp_out(above.reshape(-1), width, u, power, hover.reshape(-1))
    else:
        hover[...] = 0.0
    land_ease_rows(contact.reshape(-1), swung.reshape(-1), since.reshape(-1), ease_consts,
                   slow_consts[0], slow.reshape(-1), ease.reshape(-1))
    held_rows(anchors, sites, hover, weights, ease, ramp, held_consts, slow_consts, slow, held)


@jit
def pivot_rest(anchors: FloatArray, sites: FloatArray, heel_z: FloatArray, args: FloatArray,
               level: FloatArray, since: FloatArray, phase: FloatArray, stance: FloatArray,
               heights: FloatArray, reach_base: FloatArray, pivots: FloatArray,
               ground_sites: FloatArray, ground_anc: FloatArray, contact: BoolArray,
               last_contact: BoolArray, last_swung: BoolArray, consts: FloatArray,
               strike: FloatArray, ramp: bool, width: float, ease_consts: FloatArray,
               held_consts: FloatArray, slow_consts: FloatArray, weights: FloatArray,
               at: FloatArray, swung: BoolArray, held: FloatArray, stretch_w: FloatArray,
               low_share: float, low: FloatArray) -> None:
    """:func:`pivot_mid`, the hover's fourth power of its argument (``math.pow(u, 4.0)``,
    NumPy's ``u ** 4``, where the pivot is under the ramp's ``width``: elsewhere the ramp is
    its height itself) with ``ramp``, then :func:`pivot_tail`: from the ``tanh`` of the
    logistic shares' arguments (``args``) to where each pivot is ``held`` (F, B, 2, 3), in
    one call. The pivot's height ``above`` its floor, the hover and its argument, the
    landing's ease, the slow walks' share: scratch arrays of the call; the stretch's shares
    ``stretch_w`` out (:func:`freewalk.walking.plan_kernel.pivot_rows`). ``low_share``,
    ``low``: as :func:`pivot_mid`'s (``low`` carried in and out)."""
    above, hover = np.empty(at.shape), np.empty(at.shape)
    size = at.size
    u, power = np.empty(size), np.empty(size)
    ease, slow = np.empty(swung.shape), np.empty(swung.shape)
    pivot_mid(anchors, sites, heel_z, args, level, since, phase, stance, heights, reach_base,
              pivots, ground_sites, ground_anc, contact, last_contact, last_swung, consts,
              strike, ramp, width, weights, at, above, swung, slow, stretch_w, u, low_share,
              low)
    if ramp:
        flat_above = above.reshape(-1)
        for i in range(size):
            # (the power only where :func:`freewalk.walking.ramp_kernel.ramp_out` reads it,
            # under the ramp's width (a NaN too): 58 % of a crowd's pivots are above it)
            if not flat_above[i] >= width:
                power[i] = math.pow(u[i], 4.0)
    pivot_tail(anchors, sites, above, u, power, ramp, width, weights, contact, swung, since,
               slow, ease_consts, held_consts, slow_consts, hover, ease, held)
