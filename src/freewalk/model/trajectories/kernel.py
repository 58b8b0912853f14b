"""Compiled (numba) kernels of the trajectories (Boulic, Magnenat-Thalmann and Thalmann 1990,
3.4, 3.5, Appendices A and B), one sample at a time: the Appendix A formulas, the periodic
zero-slope Hermite curves through the Appendix B control points, and :func:`evaluate_rows`,
every trajectory of a batch in one pass. Each batch entry point runs its rows serially or
split between threads in blocks, each block with its own scratch
(:func:`freewalk.threads.run`, the same result either way).

:mod:`freewalk.model.trajectories` (``evaluate``), :mod:`freewalk.model.trajectories.body` and
:mod:`freewalk.model.trajectories.hermite` hold the names, the documentation and the typed entry
points, and import this module on first use (numba loads then). The formulas live only here
so that numba's on-disk cache, which follows this file, never serves a stale compiled copy.

Layout of :func:`evaluate_rows`'s output (N, 19), the columns in the order of
:data:`freewalk.model.trajectories.ALL_TRAJECTORIES`, each sided trajectory as (left, right):
vertical, lateral, forward, pelvis tilt, list and torsion, thorax torsion, then hip, knee,
ankle, toe, shoulder and elbow flexion.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.compiled import jit, parallel_jit
from freewalk.model.fk_kernel import borrowed
from freewalk.model.lanes import cos4, sin4
from freewalk.threads import run

TAU = 2.0 * math.pi
N_COLUMNS = 19
CURVE_COLUMNS = (6, 7, 9, 11, 13, 17)
"""Output column of each packed curve: thorax torsion, then the left side of hip, knee,
ankle, toe and elbow flexion (the right side is the next column)."""
SHOULDER_COLUMN = 15
PARALLEL_ROWS = 4096
"""Samples from which the parallel kernels here pay: a sample of every trajectory costs
about 0.2 us, so waking the second thread (tens of microseconds) is repaid only by a few
thousand samples; two threads were slower than one at 1,024 (docs/performance.md,
"Threads")."""


@jit
def cycle_fraction(x: float) -> float:
    """x modulo 1 as Python's ``x % 1.0`` gives it, as x - floor(x): for a finite x
    (|x| < 2^52) fmod(x, 1) = x - trunc(x) exactly, and Python's modulo of a negative x adds
    1 to it, one rounding of the same sum as x - (trunc(x) - 1); an integral x gives +0 both
    ways. The same bits without the call to libm's ``fmod`` that ``%`` compiles to (twelve
    of them in a row of the trajectories); ``floor`` is one instruction. An infinite or NaN
    x gives NaN."""
    return float(x - np.floor(x))


@jit
def vertical_angle(t: float) -> float:
    """The angle of the vertical translation's sine, 2 pi (2 t% - 0.35)."""
    return TAU * (2.0 * t - 0.35)


@jit
def vertical_of(sine: float, vr: float) -> float:
    """-Av + Av sin, Av = 0.015 VR, given the sine of :func:`vertical_angle`."""
    av = 0.015 * vr
    return -av + av * sine


@jit
def vertical_at(t: float, vr: float) -> float:
    """-Av + Av sin(2 pi (2 t% - 0.35)), Av = 0.015 VR."""
    return vertical_of(math.sin(vertical_angle(t)), vr)


@jit
def lateral_angle(t: float) -> float:
    """The angle of the lateral translation's sine, 2 pi (t% - 0.1)."""
    return TAU * (t - 0.1)


@jit
def lateral_of(sine: float, vr: float) -> float:
    """-Al sin, Al = -0.032 (VR >= 0.5), -0.128 (VR - VR^2) below, given the sine of
    :func:`lateral_angle`."""
    al = -0.032 if vr >= 0.5 else -0.128 * (vr - vr * vr)
    return -al * sine


@jit
def lateral_at(t: float, vr: float) -> float:
    """-Al sin(2 pi (t% - 0.1)), Al = -0.032 (VR >= 0.5), -0.128 (VR - VR^2) below."""
    return lateral_of(math.sin(lateral_angle(t)), vr)


@jit
def forward_angle(t: float, stance: float) -> float:
    """The angle of the forward translation's sine, 2 pi (2 t% + 2 a), a = 0.625 - Ds%."""
    return TAU * (2.0 * t + 2.0 * (0.625 - stance))


@jit
def forward_of(sine: float, vr: float) -> float:
    """Aa sin, Aa = -0.021 (VR >= 0.5), -0.084 (VR - VR^2) below, given the sine of
    :func:`forward_angle`."""
    aa = -0.021 if vr >= 0.5 else -0.084 * (vr - vr * vr)
    return aa * sine


@jit
def forward_at(t: float, vr: float, stance: float) -> float:
    """Aa sin(2 pi (2 t% + 2 a)), a = 0.625 - Ds%, Aa = -0.021 (VR >= 0.5), -0.084 (VR -
    VR^2) below."""
    return forward_of(math.sin(forward_angle(t, stance)), vr)


@jit
def pelvis_tilt_angle(t: float) -> float:
    """The angle of the pelvis tilt's sine, 2 pi (2 t% - 0.1)."""
    return TAU * (2.0 * t - 0.1)


@jit
def pelvis_tilt_of(sine: float, vr: float) -> float:
    """-A1 + A1 sin, A1 = 2 (VR >= 0.5), 8 (VR - VR^2) below, given the sine of
    :func:`pelvis_tilt_angle`."""
    a1 = 2.0 if vr >= 0.5 else 8.0 * (vr - vr * vr)
    return -a1 + a1 * sine


@jit
def pelvis_tilt_at(t: float, vr: float) -> float:
    """-A1 + A1 sin(2 pi (2 t% - 0.1)), A1 = 2 (VR >= 0.5), 8 (VR - VR^2) below."""
    return pelvis_tilt_of(math.sin(pelvis_tilt_angle(t)), vr)


@jit
def _list_piece(tt: float) -> tuple[float, float, float, float]:
    """The pelvis list's piece at t% modulo 1 ``tt`` (:func:`pelvis_list_at`): its start,
    rate and the two signs c0, c1."""
    if tt < 0.15:
        return 0.0, 10.0 / 3.0, -1.0, 1.0
    if tt < 0.5:
        return 0.15, 10.0 / 7.0, -1.0, -1.0
    if tt < 0.65:
        return 0.5, 10.0 / 3.0, 1.0, -1.0
    return 0.65, 10.0 / 7.0, 1.0, 1.0


@jit
def pelvis_list_angle(t: float) -> float:
    """The angle of the pelvis list's cosine in its piece, 2 pi rate (t% - start), t% modulo
    1 (:func:`pelvis_list_at`)."""
    tt = cycle_fraction(t)
    start, rate, _, _ = _list_piece(tt)
    return TAU * rate * (tt - start)


@jit
def pelvis_list_of(cosine: float, t: float, vr: float) -> float:
    """c0 A2 + c1 A2 cos, A2 = 1.66 VR, given the cosine of :func:`pelvis_list_angle` (the
    piece's signs at ``t``)."""
    _, _, c0, c1 = _list_piece(cycle_fraction(t))
    return 1.66 * vr * (c0 + c1 * cosine)


@jit
def pelvis_list_at(t: float, vr: float) -> float:
    """Four pieces c0 A2 + c1 A2 cos(2 pi rate (t% - start)), A2 = 1.66 VR, t% modulo 1:
    [0, 0.15) -A2 + A2 cos(2 pi (t%/0.3)), [0.15, 0.5) -A2 - A2 cos(2 pi (t% - 0.15)/0.7),
    [0.5, 0.65) A2 - A2 cos(2 pi (t% - 0.5)/0.3), [0.65, 1) A2 + A2 cos(2 pi (t% - 0.65)/0.7)."""
    return pelvis_list_of(math.cos(pelvis_list_angle(t)), t, vr)


@jit
def cycle_angle(t: float) -> float:
    """2 pi t%, the angle of the pelvis torsion's and the shoulders' cosines."""
    return TAU * t


@jit
def pelvis_torsion_of(cosine: float, vr: float) -> float:
    """-A3 cos, A3 = 4 VR, given the cosine of :func:`cycle_angle`."""
    return -4.0 * vr * cosine


@jit
def pelvis_torsion_at(t: float, vr: float) -> float:
    """-A3 cos(2 pi t%), A3 = 4 VR."""
    return pelvis_torsion_of(math.cos(cycle_angle(t)), vr)


@jit
def shoulder_flexion_of(cosine: float, vr: float, offset: float, per_vr: float) -> float:
    """offset - as/2 - as cos, as = per_vr VR, given the cosine of :func:`cycle_angle`."""
    a = per_vr * vr
    return offset - 0.5 * a - a * cosine


@jit
def shoulder_flexion_at(t: float, vr: float, offset: float, per_vr: float) -> float:
    """offset - as/2 - as cos(2 pi t%), as = per_vr VR."""
    return shoulder_flexion_of(math.cos(cycle_angle(t)), vr, offset, per_vr)


@jit
def hermite_at(t: float, kt: FloatArray, ky: FloatArray, n: int) -> float:
    """The periodic curve through the first ``n`` control points (times ``kt``, values
    ``ky``, in cycle order) at relative time ``t`` (taken modulo 1): in the segment from
    point i to the next, with s its fraction of the segment, y[i] + (y[i+1] - y[i]) h2(s),
    h2(s) = (3 - 2 s) s^2 (:func:`freewalk.model.trajectories.hermite.h2`). The last point joins
    the first one of the next cycle. A point equal in time to the next one is counted past,
    so a segment of zero width is never selected; the floor on the width only guards the
    division."""
    t0 = kt[0]
    tt = t0 + cycle_fraction(t - t0)  # in [t0, t0 + 1)
    i = 0
    for j in range(1, n):
        if kt[j] <= tt:
            i += 1
    if i == n - 1:
        tb, yb = t0 + 1.0, ky[0]
    else:
        tb, yb = kt[i + 1], ky[i + 1]
    s = (tt - kt[i]) / max(tb - kt[i], 1e-12)
    return float(ky[i] + (yb - ky[i]) * ((3.0 - 2.0 * s) * s * s))


@jit
def _block(b: int, blocks: int, n: int) -> tuple[int, int]:
    """Rows [lo, hi) of block ``b`` when ``n`` rows are split into ``blocks`` blocks."""
    return b * n // blocks, (b + 1) * n // blocks


@jit
def _hermite_serial(t: FloatArray, kt: FloatArray, ky: FloatArray, out: FloatArray) -> None:
    for r in range(t.shape[0]):
        out[r] = hermite_at(t[r], kt[r], ky[r], kt.shape[1])


@parallel_jit
def _hermite_parallel(blocks: int, t: FloatArray, kt: FloatArray, ky: FloatArray,
                      out: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, t.shape[0])
        for r in range(lo, hi):
            out[r] = hermite_at(t[r], kt[r], ky[r], kt.shape[1])


def hermite_rows(t: FloatArray, kt: FloatArray, ky: FloatArray, out: FloatArray) -> None:
    """``out[r]`` = the curve through row r's control points ``kt[r]``, ``ky[r]`` at
    ``t[r]``."""
    run(_hermite_serial, _hermite_parallel, t.shape[0], PARALLEL_ROWS, t, kt, ky, out)


@jit
def knot_interval(knots: FloatArray, vr: float) -> tuple[int, float]:
    """Index i of the knot interval holding ``vr`` (clipped to the table) and the weight w
    of knot i + 1, in [0, 1]
    (:meth:`freewalk.model.trajectories.table.ControlTable.knot_weights`)."""
    k = knots.shape[0]
    i = 0
    for j in range(1, k - 1):
        if knots[j] <= vr:
            i = j
    w = (vr - knots[i]) / (knots[i + 1] - knots[i])
    return i, min(max(w, 0.0), 1.0)


@jit
def gait_row(knots: FloatArray, scale: FloatArray, curve_t: FloatArray, curve_y: FloatArray,
             curve_stance: FloatArray, points: IntArray, v: float, d: float, blend: FloatArray,
             kt: FloatArray, ky: FloatArray) -> None:
    """What one sample's trajectories take from its gait alone, VR ``v`` and support fraction
    ``d`` (Appendices A and B between the VR knots): ``blend`` (6,) the Appendix A amplitude
    scales, ``kt`` and ``ky`` (6, P) the control points of the six curves (``points[c]`` of
    curve c), interpolated linearly between the two knots around ``v`` (a point tied to the
    support fraction at ``d`` plus its offset). A walker whose gait holds keeps them from
    step to step (:class:`freewalk.model.trajectories.GaitCurves`).

    The table, packed (:func:`freewalk.model.trajectories.packed`): ``knots`` (K,) the VR
    knots, ``scale`` (6, K) the Appendix A amplitude scales, ``curve_t`` and ``curve_y``
    (6, P, K) the control points of thorax torsion, hip, knee, ankle, toe and elbow flexion at
    each knot (``points`` (6,) of them used), ``curve_stance`` (6, P) the offset from Ds% of a
    point tied to it (NaN for a fixed time)."""
    i, w = knot_interval(knots, v)
    for b in range(6):
        blend[b] = scale[b, i] + (scale[b, i + 1] - scale[b, i]) * w
    for c in range(curve_t.shape[0]):
        for j in range(points[c]):
            st = curve_stance[c, j]
            if math.isnan(st):
                kt[c, j] = curve_t[c, j, i] + (curve_t[c, j, i + 1] - curve_t[c, j, i]) * w
            else:
                kt[c, j] = d + st
            ky[c, j] = curve_y[c, j, i] + (curve_y[c, j, i + 1] - curve_y[c, j, i]) * w


@jit
def sample_row(points: IntArray, shoulder: FloatArray, t: float, v: float, d: float,
               blend: FloatArray, kt: FloatArray, ky: FloatArray, row: FloatArray) -> None:
    """Every trajectory of one sample at left-leg time ``t`` into ``row`` (19 columns, see
    the module doc), from its gait's part (:func:`gait_row` at VR ``v`` and support fraction
    ``d``: ``blend``, ``kt``, ``ky``); the right leg is at t% + 0.5 (5.1 B). ``shoulder``
    (2,) is the shoulder's offset and amplitude per VR."""
    # the Appendix A sines and cosines four at a time (freewalk.model.lanes)
    sv, sl, sf, st = sin4(vertical_angle(t), lateral_angle(t), forward_angle(t, d),
                          pelvis_tilt_angle(t))
    # (2 pi t%: the pelvis torsion's and the left shoulder's; the right's at t% + 0.5)
    cl, ct, cr, _ = cos4(pelvis_list_angle(t), cycle_angle(t), cycle_angle(t + 0.5), 0.0)
    row[0] = vertical_of(sv, v)
    row[1] = lateral_of(sl, v)
    row[2] = forward_of(sf, v)
    row[3] = pelvis_tilt_of(st, v)
    row[4] = pelvis_list_of(cl, t, v)
    row[5] = pelvis_torsion_of(ct, v)
    for b in range(6):
        row[b] *= blend[b]
    for c in range(kt.shape[0]):
        m = points[c]
        col = CURVE_COLUMNS[c]
        row[col] = hermite_at(t, kt[c], ky[c], m)
        if c > 0:
            row[col + 1] = hermite_at(t + 0.5, kt[c], ky[c], m)
    row[SHOULDER_COLUMN] = shoulder_flexion_of(ct, v, shoulder[0], shoulder[1])
    row[SHOULDER_COLUMN + 1] = shoulder_flexion_of(cr, v, shoulder[0], shoulder[1])


@jit
def evaluate_row(knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                 curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                 shoulder: FloatArray, t: float, v: float, d: float, blend: FloatArray,
                 kt: FloatArray, ky: FloatArray, row: FloatArray) -> None:
    """Every trajectory of one sample at left-leg time ``t``, VR ``v`` and support fraction
    ``d`` into ``row``: :func:`gait_row` then :func:`sample_row`, with ``blend`` (6,),
    ``kt`` and ``ky`` (6, P) as scratch (the table as :func:`gait_row` takes it)."""
    gait_row(knots, scale, curve_t, curve_y, curve_stance, points, v, d, blend, kt, ky)
    sample_row(points, shoulder, t, v, d, blend, kt, ky, row)


@jit
def _evaluate_block(lo: int, hi: int, knots: FloatArray, scale: FloatArray,
                    curve_t: FloatArray, curve_y: FloatArray, curve_stance: FloatArray,
                    points: IntArray, shoulder: FloatArray, tl: FloatArray, vr: FloatArray,
                    ds: FloatArray, out: FloatArray) -> None:
    """Rows ``lo`` to ``hi`` of :func:`evaluate_rows`: row r at ``tl[r]``, ``vr[r]``,
    ``ds[r]`` (:func:`evaluate_row`)."""
    # one sample's part of its gait, reused
    _evaluate_rows(lo, hi, knots, scale, curve_t, curve_y, curve_stance, points, shoulder,
                   tl, vr, ds, out, np.empty(6), np.empty(curve_t.shape[:2]),
                   np.empty(curve_t.shape[:2]))


@jit
def _evaluate_rows(lo: int, hi: int, knots: FloatArray, scale: FloatArray,
                   curve_t: FloatArray, curve_y: FloatArray, curve_stance: FloatArray,
                   points: IntArray, shoulder: FloatArray, tl: FloatArray, vr: FloatArray,
                   ds: FloatArray, out: FloatArray, blend: FloatArray, kt: FloatArray,
                   ky: FloatArray) -> None:
    """:func:`_evaluate_block` with its scratch ``blend`` (6,), ``kt`` and ``ky`` (6, P), every
    array borrowed (:func:`freewalk.model.fk_kernel.borrowed`: no reference counted a row)."""
    knots, scale, curve_t, curve_y = borrowed(knots), borrowed(scale), borrowed(
        curve_t), borrowed(curve_y)
    curve_stance, points, shoulder = borrowed(curve_stance), borrowed(points), borrowed(
        shoulder)
    out, blend, kt, ky = borrowed(out), borrowed(blend), borrowed(kt), borrowed(ky)
    for r in range(lo, hi):
        evaluate_row(knots, scale, curve_t, curve_y, curve_stance, points, shoulder, tl[r],
                     vr[r], ds[r], blend, kt, ky, out[r])


@jit
def _evaluate_serial(knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                     curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                     shoulder: FloatArray, tl: FloatArray, vr: FloatArray, ds: FloatArray,
                     out: FloatArray) -> None:
    _evaluate_block(0, tl.shape[0], knots, scale, curve_t, curve_y, curve_stance, points,
                    shoulder, tl, vr, ds, out)


@parallel_jit
def _evaluate_parallel(blocks: int, knots: FloatArray, scale: FloatArray,
                       curve_t: FloatArray, curve_y: FloatArray, curve_stance: FloatArray,
                       points: IntArray, shoulder: FloatArray, tl: FloatArray, vr: FloatArray,
                       ds: FloatArray, out: FloatArray) -> None:
    n = tl.shape[0]
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, n)
        _evaluate_block(lo, hi, knots, scale, curve_t, curve_y, curve_stance, points,
                        shoulder, tl, vr, ds, out)


def evaluate_rows(knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                  curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                  shoulder: FloatArray, tl: FloatArray, vr: FloatArray, ds: FloatArray,
                  out: FloatArray) -> None:
    """Every trajectory of every row into ``out`` (N, 19) (:func:`_evaluate_block`)."""
    run(_evaluate_serial, _evaluate_parallel, tl.shape[0], PARALLEL_ROWS, knots, scale,
        curve_t, curve_y, curve_stance, points, shoulder, tl, vr, ds, out)


BODY_FORMULAS = ("vertical", "lateral", "forward", "pelvis_tilt", "pelvis_list",
                 "pelvis_torsion", "shoulder_flexion")
"""The formulas :func:`body_rows` applies, by index."""


@jit
def _body_at(which: int, r: int, t: FloatArray, vr: FloatArray, extra: FloatArray,
             out: FloatArray) -> None:
    """``out[r]`` = formula ``which`` (:data:`BODY_FORMULAS`) at ``t[r]``, ``vr[r]``."""
    tr, v = t[r], vr[r]
    if which == 0:
        out[r] = vertical_at(tr, v)
    elif which == 1:
        out[r] = lateral_at(tr, v)
    elif which == 2:
        out[r] = forward_at(tr, v, extra[r, 0])
    elif which == 3:
        out[r] = pelvis_tilt_at(tr, v)
    elif which == 4:
        out[r] = pelvis_list_at(tr, v)
    elif which == 5:
        out[r] = pelvis_torsion_at(tr, v)
    else:
        out[r] = shoulder_flexion_at(tr, v, extra[r, 0], extra[r, 1])


@jit
def _body_serial(which: int, t: FloatArray, vr: FloatArray, extra: FloatArray,
                 out: FloatArray) -> None:
    for r in range(t.shape[0]):
        _body_at(which, r, t, vr, extra, out)


@parallel_jit
def _body_parallel(blocks: int, which: int, t: FloatArray, vr: FloatArray,
                   extra: FloatArray, out: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, t.shape[0])
        for r in range(lo, hi):
            _body_at(which, r, t, vr, extra, out)


def body_rows(which: int, t: FloatArray, vr: FloatArray, extra: FloatArray,
              out: FloatArray) -> None:
    """``out[r]`` = formula ``which`` (:data:`BODY_FORMULAS`) at ``t[r]``, ``vr[r]``;
    ``extra`` (N, 2) holds the forward offset's Ds% (column 0) and the shoulder's offset and
    amplitude per VR."""
    run(_body_serial, _body_parallel, t.shape[0], PARALLEL_ROWS, which, t, vr, extra, out)
