"""Compiled (numba) pass of the turn towards flat (:func:`freewalk.walking.plan._turn_and_flatten`
with :func:`freewalk.walking.plan._flatten_limit` and :func:`freewalk.walking.plan._shank_follow`):
one call where session 17 made six kernel calls with NumPy's ``arctan2`` / ``sin`` / ``cos`` /
``arcsin`` / ``arccos`` and about twenty ufunc and row conversions between them (session 18:
numba's ``math.atan2``, ``asin``, ``acos``, ``sin`` and ``cos`` give NumPy's bits on this CPU,
checked on random arguments and by the bit-for-bit dump). Every value is the operations of
the kernels and NumPy expressions it replaced (:func:`freewalk.walking.plan_kernel.turn_rows`,
``flatten_rows``, ``shank_parts``, ``shank_knees``, ``shank_follow_rows``,
``sole_pitch_rows``), in their order, so the same bits.

One function stays NumPy's: the hyperbolic tangent that saturates the turn at its limit
(NumPy's SIMD ``tanh`` rounds differently from the C library's). It is needed only where the
turn passes 0.9 of its limit (a few frames in a hundred of a walk): :func:`turn_flatten`
finishes every other foot and says whether any needs it; the caller then takes ``np.tanh``
of the whole ``bend`` array (as before) and :func:`saturated_finish` finishes those feet.

Array layouts (float64 unless said, C-contiguous): frame k, walker b, side s: ``(F, B, 2)``
per foot, ``(F, B, 2, 3)`` vectors, ``(F, B, 2, P, 3)`` a foot's points (``sites``,
``anchors``: heel, base, ball, extremity; ``pivots``: the coach leg's joints, hip first, ankle
fifth), ``(F, B)`` per walker, ``(F, B, 2, 3, 1)`` the pivot's shares (heel, ball,
extremity), ``(F, B, 2, 7)`` the coach's joint angles (the knee fourth).
"""

from __future__ import annotations

import math

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit
from freewalk.walking.plan_kernel import (
    _clip_unit,
    _norm,
    _rotvec_matrix,
    _smooth_max,
    _smootherstep,
    _turn,
    _unit,
    slow_share,
)
from freewalk.walking.swing_lift_kernel import _softplus_of

WORK = 8
"""Values a foot keeps for :func:`saturated_finish` (``work``'s last axis): its rotation
vector before the flattening (3), its shank's share (3), the turn towards flat and its
limit."""


SOFTPLUS_TINY = -40.0
"""The argument below which :func:`softplus_of` is ``exp(a)``. NumPy's (and numba's)
``logaddexp(0, a)`` of an ``a`` < 0 is ``0 + log1p(exp(a))``; below -40, exp(a) < 4.3e-18 <
2^-54, where the C library's ``log1p(u)`` returns ``u`` itself (glibc; checked on this CPU:
2,000,000 arguments below -40, 0 differ; the first to differ is near -36.4): the same bits,
a zero of exp(-inf) included."""


@_jit
def softplus_of(a: float) -> float:
    """``np.logaddexp(0.0, a)`` of one value, to the bit, without its logarithm below
    :data:`SOFTPLUS_TINY` (there ``exp(a)``) and without either call above
    :func:`freewalk.walking.swing_lift_kernel._softplus_of`'s ``SOFTPLUS_LINEAR`` (there
    ``a``). A NaN takes the call. (Session 21: a quarter of a crowd's softplus arguments in
    :func:`turn_flatten` are beyond +-40, a third of the floor's in the targets.)"""
    if a < SOFTPLUS_TINY:
        return math.exp(a)
    return _softplus_of(a)


@_jit
def _softplus(x: float, width: float) -> float:
    """:func:`freewalk.walking.plan_kernel._softplus` (``width * logaddexp(0, x / width)``)
    to the bit, by :func:`softplus_of`."""
    return width * softplus_of(x / width)


@_jit
def _arcsine(x: float) -> float:
    """``np.arcsin(np.clip(x, -1.0, 1.0))`` of one value, to the bit (NaN and -0.0 kept): a
    zero as it is, without the call (the arc sine of +-0 is +-0; a level floor's slopes are
    0)."""
    if x == 0.0:
        return x
    if x < -1.0:
        return math.asin(-1.0)
    if x > 1.0:
        return math.asin(1.0)
    return math.asin(x)


@_jit
def _sole_pitch(p: FloatArray) -> float:
    """The sine of the rise of a foot's sole line, heel to extremity (its points (4, 3)):
    :func:`freewalk.walking.plan_kernel.sole_pitch_rows` of one row."""
    d0 = p[3, 0] - p[0, 0]
    d1 = p[3, 1] - p[0, 1]
    d2 = p[3, 2] - p[0, 2]
    return float(d2 / max(_norm(d0, d1, d2), 1e-9))


@_jit
def _flatten_limit(stance: float, c: FloatArray) -> float:
    """The largest turn towards flat of a walker's feet (:func:`freewalk.walking.plan.
    _flatten_limit`): FLATTEN_MAX blended to FLATTEN_FAST_MAX by the smootherstep of the
    cycle frequency fc = (Ds% at rest - ``stance``) / Ds% per Hz across FLATTEN_FAST_FC."""
    fc = (c[6] - stance) / c[7]
    lo, hi = c[8], c[9]
    fast = _smootherstep(_clip_unit((fc - lo) / (hi - lo)))
    return float(c[10] - (c[10] - c[11]) * fast)


@_jit
def _shank_reach(x: float, z: float, ll: float, cap: float, cap_soft: float) -> float:
    """The length of a two-link leg (``ll`` its links' sum) whose ankle lies ``x`` forward
    and ``z`` up of its hip, capped short of straight (``cap``, ``cap_soft`` of ``ll``): the
    first part of ``shank_parts``."""
    d = max(math.hypot(x, z), 1e-6)
    return -_smooth_max(-d, -(cap * ll), cap_soft * ll)


@_jit
def _shank_angle(x: float, z: float, d: float, a1: float, a2: float) -> float:
    """The angle forward of down of the shank of that leg (thigh ``a1``, shank ``a2``, its
    reach ``d`` from :func:`_shank_reach`): the rest of ``shank_parts``, then
    ``shank_knees``, with the arc cosine and the arc tangents between them."""
    arg = min(max((a1 * a1 + d * d - a2 * a2) / (2.0 * a1 * d), -1.0), 1.0)
    th = math.atan2(x, -z) + math.acos(arg)
    return math.atan2(x - a1 * math.sin(th), -(z - -a1 * math.cos(th)))


@_jit
def _bounded(*xs: float) -> bool:
    """Whether each of ``xs`` is within 1e100 of 0 (finite, and its square and products
    with the others finite)."""
    inside = True
    for x in xs:  # (numba's loop over a tuple, no generator)
        inside = inside and abs(x) < 1e100
    return inside


@_jit
def _shank_follow(hip: FloatArray, ankle: FloatArray, a0: float, a1_: float, a2_: float,
                  rise: float, heading: float, a1: float, a2: float, knee: float,
                  landed: float, on: bool, signless: bool, c: FloatArray
                  ) -> tuple[float, float, float]:
    """The rotation vector a foot on the floor adds, SHANK_FOLLOW of its shank's expected
    turn (the leg from the hip raised by ``rise`` to the turned ankle (a0, a1_, a2_) less the
    coach's, ``hip`` to ``ankle``) about the axis across it, on bent knees (the coach's
    ``knee`` angle), eased in (``landed``) on the floor (``on``):
    :func:`freewalk.walking.plan._shank_follow` of one foot; zero where SHANK_FOLLOW is.

    Where its weight ``bent`` is a zero (off the floor; on the floor, a knee straighter than
    SHANK_KNEE: 0.6 of a crowd's feet on the floor, session 21) the share is a zero (its
    sign the turn's) wherever the two angles are finite: with ``signless`` (the sum it joins
    takes no sign from a zero) such a foot gets +0.0 without its arc cosines and arc
    tangents, wherever every value they are made of is bounded (:func:`_bounded`) and the
    thigh and both legs' reaches exceed 1e-100 (the arc cosine's ratio not 0 / 0): the same
    sum, to the bit."""
    follow = c[15]
    if follow == 0.0:
        return 0.0, 0.0, 0.0
    f0, f1 = math.cos(heading), math.sin(heading)
    ll = a1 + a2
    cap, cap_soft, knee_at = c[12], c[13], c[14]
    v0, v1, v2 = a0 - hip[0], a1_ - hip[1], a2_ - (hip[2] + rise)
    x_moved, z_moved = v0 * f0 + v1 * f1, v2
    d_moved = _shank_reach(x_moved, z_moved, ll, cap, cap_soft)
    v0, v1, v2 = ankle[0] - hip[0], ankle[1] - hip[1], ankle[2] - hip[2]
    x_coach, z_coach = v0 * f0 + v1 * f1, v2
    d_coach = _shank_reach(x_coach, z_coach, ll, cap, cap_soft)
    bent = (_smootherstep(_unit((knee - knee_at) / knee_at)) * landed) * (1.0 if on else 0.0)
    if (signless and bent == 0.0 and d_moved > 1e-100 and d_coach > 1e-100 and abs(a1) > 1e-100
            and _bounded(x_moved, z_moved, d_moved, x_coach, z_coach, d_coach, a1, a2,
                         f0, f1, bent, follow)):
        return 0.0, 0.0, 0.0
    moved = _shank_angle(x_moved, z_moved, d_moved, a1, a2)
    coach = _shank_angle(x_coach, z_coach, d_coach, a1, a2)
    v = -(follow * bent * (moved - coach))
    return v * -f1, v * f0, v * 0.0


@_jit
def _negative_zero(x: float) -> bool:
    """Whether ``x`` is -0.0."""
    return x == 0.0 and math.copysign(1.0, x) < 0.0


@_jit
def _rise_lift(up: float, anchors: FloatArray, sites: FloatArray, since: float, on: bool,
               stance: float, c: FloatArray) -> float:
    """The lift of one foot that the pelvis's expected rise reads (:func:`turn_flatten`): the
    pivot's lift ``up`` of a foot landed on the floor; where the walk is slow (RISE_LOW of
    :func:`freewalk.walking.plan_kernel.slow_share` over RISE_LOW_FC, ``c[16:19]``), in the
    swing and over the landing's ease (LAND_EASE, ``c[5]``), its lowest point's lift (the
    largest of its points' ``anchors`` height less its own, ``sites`` (4, 3)), which goes on
    through the strike where the pivot's shares change in a frame (session 22). ``up`` itself
    where the gate is 0."""
    g = c[16] * slow_share(stance, c[6], c[7], c[17], c[18]) if c[16] > 0.0 else 0.0
    if not g > 0.0:
        return up
    low = anchors[0, 2] - sites[0, 2]
    for j in range(1, 4):
        d = anchors[j, 2] - sites[j, 2]
        if d > low:
            low = d
    landed = _smootherstep(_unit(since / c[5])) if on else 0.0
    return float(up + g * (1.0 - landed) * (low - up))


@_jit
def turn_flatten(headings: FloatArray, coach_heading: FloatArray, sites: FloatArray,
                 untilted: FloatArray, tilt: FloatArray, lateral: FloatArray,
                 held: FloatArray, at: FloatArray, weights: FloatArray, pivots: FloatArray,
                 anchors: FloatArray, stance: FloatArray, heights: FloatArray,
                 q_coach: FloatArray, since: FloatArray, contact: BoolArray,
                 thigh: FloatArray, shank: FloatArray, c: FloatArray, rot: FloatArray,
                 up: FloatArray, bend: FloatArray, work: FloatArray) -> bool:
    """The foot on the floor turned to its anchored heading and the sole's slope, turned
    towards flat as far as its sunk pivot asks, and its shank's share added
    (:func:`freewalk.walking.plan._turn_and_flatten`): the rotation vectors ``rot`` and the
    pivot's lift ``up``, finished for every foot whose turn towards flat stays within 0.9 of
    its limit. True where some foot passes it: its hyperbolic tangent's argument is in
    ``bend`` (every foot's), what it needs in ``work`` (F, B, 2, :data:`WORK`), for
    :func:`saturated_finish`.

    Per frame and walker, both feet (the pelvis's expected rise is the mean of their
    lifts): the heading's turn ``atan2(sin d, cos d)`` of d = ``headings - coach_heading``
    about the vertical and the tilt ``asin(clip(tilt))`` about ``lateral``, the ankle turned
    so about the pivot ``at`` held at ``held``, the pivot's lift (its anchors' height by the
    ``weights`` less its coach's), the way to flat (the coach sole's pitch's arc sine less the
    ``untilted`` slope's), the turn towards flat bounded by the leg's shortening and rounded
    to it, saturated at the walker's limit (from its ``stance``), eased in over LAND_EASE of
    a contact (``since``, ``contact``), and the shank's share (legs of ``thigh`` and ``shank``
    (2,) times ``heights``, the coach's knee ``q_coach[..., 3]``). ``c``: -FLATTEN,
    FLATTEN_RATE ** 2, FLATTEN_SOFTNESS, FLATTEN_PELVIS, FLATTEN_CLAMP, LAND_EASE, Ds% at
    rest, Ds% per Hz, FLATTEN_FAST_FC (2), FLATTEN_MAX, FLATTEN_FAST_MAX, SHANK_CAP,
    SHANK_CAP_SOFTNESS, SHANK_KNEE, SHANK_FOLLOW, RISE_LOW, RISE_LOW_FC[0] and its band (the
    pelvis's rise read from each foot's :func:`_rise_lift`)."""
    neg_flatten, rate_sq, soft, pelvis, clamp, land_ease = c[0], c[1], c[2], c[3], c[4], c[5]
    saturated = False
    for k in range(headings.shape[0]):
        for b in range(headings.shape[1]):
            for s in range(2):
                d = headings[k, b, s] - coach_heading[k, b, s]
                t = math.atan2(math.sin(d), math.cos(d))
                a = _arcsine(tilt[k, b, s])
                lat = lateral[k, b, s]
                r0 = t * 0.0 - a * lat[0]
                r1 = t * 0.0 - a * lat[1]
                r2 = t * 1.0 - a * lat[2]
                rot[k, b, s, 0] = r0
                rot[k, b, s, 1] = r1
                rot[k, b, s, 2] = r2
                p, q = pivots[k, b, s, 4], at[k, b, s]
                t0, t1, t2 = _turn(_rotvec_matrix(r0, r1, r2), p[0] - q[0], p[1] - q[1],
                                   p[2] - q[2])
                h = held[k, b, s]
                # (the turned ankle, kept in ``work`` until the second foot's lift is known)
                work[k, b, s, 0] = h[0] + t0
                work[k, b, s, 1] = h[1] + t1
                work[k, b, s, 2] = h[2] + t2
                w = weights[k, b, s]
                up[k, b, s] = (w[0, 0] * anchors[k, b, s, 0, 2] + w[1, 0] * anchors[k, b, s, 2, 2]
                               + w[2, 0] * anchors[k, b, s, 3, 2]) - q[2]
                # (the lift the pelvis's expected rise reads: ``work``'s slot 6 until the turn
                # is known, :func:`_rise_lift`)
                work[k, b, s, 6] = _rise_lift(up[k, b, s], anchors[k, b, s], sites[k, b, s],
                                              since[k, b, s], contact[k, b, s], stance[k, b], c)
            rise = pelvis * ((_softplus(work[k, b, 0, 6], soft)
                              + _softplus(work[k, b, 1, 6], soft)) / 2.0)
            limit = _flatten_limit(stance[k, b], c)
            knee = 0.9 * limit
            for s in range(2):
                lat, h, hp = lateral[k, b, s], held[k, b, s], pivots[k, b, s, 0]
                ank = pivots[k, b, s, 4]
                a0, a1_, a2_ = work[k, b, s, 0], work[k, b, s, 1], work[k, b, s, 2]
                rate_z = lat[0] * (a1_ - h[1]) - lat[1] * (a0 - h[0])
                short = (_norm(ank[0] - hp[0], ank[1] - hp[1], ank[2] - hp[2])
                         - _norm(a0 - hp[0], a1_ - hp[1], a2_ - hp[2]))
                short = short - rise
                u = up[k, b, s]
                lift = _softplus(-_smooth_max(-u, -short, soft), soft)
                heel = 1.0 - weights[k, b, s, 0, 0]
                want = neg_flatten * lift * rate_z / (rate_z * rate_z + rate_sq) * (heel * heel)
                safe = want if abs(want) > 1e-9 else 1e-9
                to_flat = _arcsine(_sole_pitch(sites[k, b, s])) - _arcsine(untilted[k, b, s])
                x = to_flat / safe
                beta = want * (_softplus(x, clamp) - _softplus(x - 1.0, clamp))
                over = abs(beta) - knee
                bend[k, b, s] = max(over, 0.0) / (limit - knee)
                landed = _smootherstep(_unit(since[k, b, s] / land_ease))
                on = contact[k, b, s]
                wk = work[k, b, s]
                wk[0], wk[1], wk[2] = rot[k, b, s, 0], rot[k, b, s, 1], rot[k, b, s, 2]
                wk[6], wk[7] = beta, limit
                v = beta * landed * (1.0 if on else 0.0)
                s0, s1, s2 = wk[0] + v * lat[0], wk[1] + v * lat[1], wk[2] + v * lat[2]
                # (the shank's share is added last: a zero changes the sum only at -0.0)
                signless = not (over > 0.0 or _negative_zero(s0) or _negative_zero(s1)
                                or _negative_zero(s2))
                e0, e1, e2 = _shank_follow(hp, ank, a0, a1_, a2_, rise, headings[k, b, s],
                                           thigh[s] * heights[k, b], shank[s] * heights[k, b],
                                           q_coach[k, b, s, 3], landed, on, signless, c)
                wk[3], wk[4], wk[5] = e0, e1, e2
                if over > 0.0:
                    saturated = True
                    continue
                rot[k, b, s, 0] = s0 + e0
                rot[k, b, s, 1] = s1 + e1
                rot[k, b, s, 2] = s2 + e2
    return saturated


@_jit
def saturated_finish(bent: FloatArray, work: FloatArray, since: FloatArray,
                     contact: BoolArray, lateral: FloatArray, c: FloatArray,
                     rot: FloatArray) -> None:
    """The feet :func:`turn_flatten` left: where the turn towards flat passes 0.9 of its
    limit, the turn saturated at the limit (``bent``: NumPy's ``tanh`` of ``bend``), eased in
    over LAND_EASE of a contact, added to the rotation vector about ``lateral``, then the
    shank's share (``work``'s values): :func:`freewalk.walking.plan_kernel.flatten_rows` and
    the sum after it. ``c`` as :func:`turn_flatten` takes it."""
    land_ease = c[5]
    for k in range(bent.shape[0]):
        for b in range(bent.shape[1]):
            for s in range(2):
                wk = work[k, b, s]
                x, limit = wk[6], wk[7]
                knee = 0.9 * limit
                if not abs(x) - knee > 0.0:
                    continue
                bent_x = knee + (limit - knee) * bent[k, b, s]
                sat = bent_x if x > 0.0 else -bent_x
                landed = _smootherstep(_unit(since[k, b, s] / land_ease))
                v = sat * landed * (1.0 if contact[k, b, s] else 0.0)
                lat = lateral[k, b, s]
                rot[k, b, s, 0] = (wk[0] + v * lat[0]) + wk[3]
                rot[k, b, s, 1] = (wk[1] + v * lat[1]) + wk[4]
                rot[k, b, s, 2] = (wk[2] + v * lat[2]) + wk[5]
