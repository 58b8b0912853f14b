"""Compiled (numba) kernels of the planned correction (:mod:`freewalk.walking.plan`, 4.3, 5.2):
the pivot of each foot on the floor (its heel / ball / extremity shares and where it is held,
:func:`freewalk.walking.plan._pivot`), the sole's slope, and a foot's points turned rigidly
(:func:`freewalk.walking.plan._rotated`); the helpers the other kernel modules of the plan
call (the turn towards flat: :mod:`freewalk.walking.turn_kernel`).

:mod:`freewalk.walking.plan` holds the typed entry points: it reads the floor's heights
(any :class:`~freewalk.model.floor.Floor`), broadcasts and flattens the arrays, and computes
in NumPy the few transcendental functions whose NumPy loops round differently from the C
library's that numba calls (``tanh``, ``arcsin``, ``arctan2``: NumPy's vectorized loops, the C
library's elsewhere), so that the plan is the same to the bit as the NumPy expressions it
replaces. These kernels do everything else, one row at a time, in the order of operations
of those expressions (a sum over three terms as NumPy's reductions add them, left to right;
a matrix times a vector as ``np.einsum`` adds its products: (first + last) + middle; a
rotation vector's matrix by the formulas of scipy's ``Rotation.from_rotvec(...).as_matrix()``,
:func:`freewalk.model.rotations.rotvec_matrices`).

Array layouts (float64 unless said, C-contiguous): a row is one foot of one frame of one
walker; ``(R, 3)`` points and vectors, ``(R, 4, 3)`` a foot's four support points (heel,
base, ball, extremity), ``(R,)`` scalars per foot.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit as _jit


@_jit
def _rotvec_matrix(w0: float, w1: float, w2: float
                   ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """The rotation matrix (row by row) of the rotation vector (w0, w1, w2): its unit
    quaternion (a Taylor series of sin(angle / 2) / angle below 1e-3 rad), then the matrix of
    the quaternion, by the formulas (and in the order) scipy's Rotation uses."""
    angle = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if angle <= 1e-3:
        angle2 = angle * angle
        scale = 0.5 - angle2 / 48 + angle2 * angle2 / 3840
    else:
        scale = math.sin(angle / 2) / angle
    x = scale * w0
    y = scale * w1
    z = scale * w2
    w = math.cos(angle / 2)
    x2 = x * x
    y2 = y * y
    z2 = z * z
    w2_ = w * w
    xy = x * y
    zw = z * w
    xz = x * z
    yw = y * w
    yz = y * z
    xw = x * w
    return (x2 - y2 - z2 + w2_, 2 * (xy - zw), 2 * (xz + yw),
            2 * (xy + zw), - x2 + y2 - z2 + w2_, 2 * (yz - xw),
            2 * (xz - yw), 2 * (yz + xw), - x2 - y2 + z2 + w2_)


@_jit
def _turn(m: tuple[float, float, float, float, float, float, float, float, float],
          d0: float, d1: float, d2: float) -> tuple[float, float, float]:
    """The matrix ``m`` (row by row) times (d0, d1, d2), its products added as ``np.einsum``
    adds them over three terms: (first + last) + middle."""
    return ((m[0] * d0 + m[2] * d2) + m[1] * d1,
            (m[3] * d0 + m[5] * d2) + m[4] * d1,
            (m[6] * d0 + m[8] * d2) + m[7] * d1)


@_jit
def rotated_rows(rot: FloatArray, a: FloatArray, p: FloatArray, c: FloatArray,
                 out: FloatArray) -> None:
    """Each row's point ``p`` turned by the rotation vector ``rot`` about ``c``, which goes
    to ``a``: out = a + R(rot) (p - c); all (R, 3)."""
    for r in range(rot.shape[0]):
        m = _rotvec_matrix(rot[r, 0], rot[r, 1], rot[r, 2])
        t0, t1, t2 = _turn(m, p[r, 0] - c[r, 0], p[r, 1] - c[r, 1], p[r, 2] - c[r, 2])
        out[r, 0] = a[r, 0] + t0
        out[r, 1] = a[r, 1] + t1
        out[r, 2] = a[r, 2] + t2



@_jit
def rotated_points_rows(rot: FloatArray, a: FloatArray, p: FloatArray, c: FloatArray,
                        out: FloatArray) -> None:
    """A foot's P points ``p`` (R, P, 3) turned by its rotation vector ``rot`` about ``c``,
    which goes to ``a`` (rot, a, c: (R, 3), one per foot): out = a + R(rot) (p - c) (R, P,
    3), the rotation's matrix computed once per foot (the same matrix, so the same bits, as
    :func:`rotated_rows` of each point)."""
    for r in range(rot.shape[0]):
        m = _rotvec_matrix(rot[r, 0], rot[r, 1], rot[r, 2])
        for i in range(p.shape[1]):
            t0, t1, t2 = _turn(m, p[r, i, 0] - c[r, 0], p[r, i, 1] - c[r, 1],
                               p[r, i, 2] - c[r, 2])
            out[r, i, 0] = a[r, 0] + t0
            out[r, i, 1] = a[r, 1] + t1
            out[r, i, 2] = a[r, 2] + t2

@_jit
def _smootherstep(u: float) -> float:
    """:func:`freewalk.walking.smooth.smootherstep` of one value."""
    return u * u * u * (10.0 + u * (6.0 * u - 15.0))


@_jit
def _unit(x: float) -> float:
    """x clipped to [0, 1]."""
    return min(max(x, 0.0), 1.0)


@_jit
def _softplus(x: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.softplus` of one value."""
    return float(width * np.logaddexp(0.0, x / width))


@_jit
def _smooth_ramp(x: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.smooth_ramp` of one value: max(x, 0) rounded (C3) over
    [-width, width], exactly 0 below (its fourth power as two products)."""
    if x >= width:
        return x
    u = _unit((x / width + 1.0) * 0.5)
    u2 = u * u
    return 2.0 * width * (u2 * u2) * (2.5 + u * (u - 3.0))


@_jit
def _smooth_max(a: float, b: float, width: float) -> float:
    """:func:`freewalk.walking.smooth.smooth_max` of one pair."""
    d = a - b
    return 0.5 * (a + b + math.sqrt(d * d + width * width))


@_jit
def _norm(x: float, y: float, z: float) -> float:
    """The length of (x, y, z), its squares added as NumPy's ``norm`` adds them."""
    return math.sqrt(x * x + y * y + z * z)


PIVOT_SITES = (0, 2, 3)
"""The support points a foot pivots about: heel, ball, extremity."""


@_jit
def pivot_rows(anchors: FloatArray, sites: FloatArray, heel_z: FloatArray,
               sig_heel: FloatArray, sig_ext: FloatArray, level: FloatArray,
               since: FloatArray, phase: FloatArray, stance: FloatArray,
               heights: FloatArray, reach_base: FloatArray, pivots: FloatArray,
               ground_sites: FloatArray, ground_anc: FloatArray, contact: BoolArray,
               last_contact: BoolArray, last_swung: BoolArray, consts: FloatArray,
               strike: FloatArray, weights: FloatArray, at: FloatArray, above: FloatArray,
               swung: BoolArray, slow: FloatArray, stretch_w: FloatArray, low_share: float,
               low: FloatArray) -> None:
    """The pivot's shares and the point on the coach foot (:func:`freewalk.walking.plan._pivot`).

    Per frame k, walker b and foot s: the heel's and the extremity's logistic shares
    (``sig_heel``, ``sig_ext``, computed by NumPy), the heel held alone over the first
    ``heel_hold`` s of a contact while the coach's heel is above ``level``, the hand-over to
    the points ahead late in the support of a heel or ball out of its leg's reach
    (``reach_base`` (2 feet, 2 points): the leg's and the point's lengths, times the
    height); the foot has swung (off the floor in some frame since the walk began: a contact
    left, or a walk that began with the foot in its swing); how far the pivot
    points stand above the floor or the landing's descent (``above``, a smooth maximum, to be
    rounded by the caller), the descent taking land_ease seconds, and the slowest walks
    (:func:`slow_share` of the support's share ``stance`` (F, B, 2)) longer ones: land_ease +
    slow_less_fast times the share (exactly land_ease where the share is 0). Frames in order
    per walker. ``consts``: heel_hold, let_go_phase, let_go_phase_band, let_go, let_go_band,
    land_ease, swing_lift, land_softness, then the gate's Ds% at fc = 0, its loss per Hz,
    its band's start and width, slow_less_fast
    (:data:`freewalk.walking.plan.LAND_EASE_SLOW`) and the strike's pitch from which the
    stretch's gate is held back in full (:data:`freewalk.walking.plan.STRETCH_HEEL_PITCH`; 0:
    never). Out also the share ``slow`` (F, B, 2) and the shares the stretch reads,
    ``stretch_w`` (F, B, 2, 3): the pivot's, but where the coach struck the floor toes up
    (``strike``, its pitch then, radians) in a slow walk, the heel's hold handed over no
    faster than the pivot comes down, ``1 - (1 - heel) g`` with ``g = 1 - share c (1 -
    sqrt(smootherstep(since / ease)))``, ``c = smootherstep(clip(strike / pitch, 0, 1))``
    (session 21: the stretch's gate ``(1 - heel)^2`` opened in the two frames of
    HEEL_HOLD). A foot landing below its pivot (its
    lowest point under the pivot's shares' mean of its points, the coach's toes down) is held
    up further by ``low_share`` (:data:`freewalk.walking.plan.LAND_LOW`) of that depth at its
    strike, times the slowest walks' share (the longer descent's gate), eased out with the
    descent: the swing held its lowest point at the clearance, the
    descent holds the pivot there. ``low`` (B, 2): that lift at each foot's last strike,
    carried in and out (:attr:`freewalk.walking.supports.SupportState.land_low`).

    Layouts: ``anchors``, ``sites`` (F, B, 2, 4, 3); ``pivots`` the coach legs' joints (F,
    B, 2, 7, 3), the hip first; ``ground_sites``, ``ground_anc`` the floor under the coach's
    and the anchors' points (F, B, 2, 4); ``heights`` (F, B); ``last_contact``,
    ``last_swung`` (B, 2) carried from the chunk before; per foot (F, B, 2) the rest; out
    ``weights``, ``at``, ``above`` (heel, ball, extremity: F, B, 2, 3) and ``swung`` (F, B,
    2)."""
    heel_hold, lg_phase, lg_phase_band, let_go, let_go_band = (
        consts[0], consts[1], consts[2], consts[3], consts[4])
    land_ease, swing_lift, land_softness = consts[5], consts[6], consts[7]
    at_rest, per_fc, slow_lo, slow_band, slow_less_fast = (
        consts[8], consts[9], consts[10], consts[11], consts[12])
    strike_pitch = consts[13]
    frames, walkers = contact.shape[0], contact.shape[1]
    for b in range(walkers):
        for s in range(2):
            acc = False
            lift = low[b, s]
            for k in range(frames):
                before = last_contact[b, s] if k == 0 else contact[k - 1, b, s]
                acc = acc or not contact[k, b, s]
                sw = last_swung[b, s] or acc
                swung[k, b, s] = sw
                w_heel = sig_heel[k, b, s]
                w_ext = (1.0 - w_heel) * sig_ext[k, b, s]
                on_heel = (1.0 - _smootherstep(_unit(since[k, b, s] / heel_hold))) * (
                    1.0 if heel_z[k, b, s] > level[k, b, s] else 0.0)
                w_ext = w_ext * (1.0 - on_heel)
                w_heel = w_heel + (1.0 - w_heel) * on_heel
                late = _smootherstep(_unit((phase[k, b, s] - lg_phase) / lg_phase_band))
                h = heights[k, b]
                i = 0
                far = (anchors[k, b, s, i, 0] - pivots[k, b, s, 0, 0],
                       anchors[k, b, s, i, 1] - pivots[k, b, s, 0, 1],
                       anchors[k, b, s, i, 2] - pivots[k, b, s, 0, 2])
                far0 = _norm(far[0], far[1], far[2]) / (reach_base[s, 0] * h)
                i = 2
                far = (anchors[k, b, s, i, 0] - pivots[k, b, s, 0, 0],
                       anchors[k, b, s, i, 1] - pivots[k, b, s, 0, 1],
                       anchors[k, b, s, i, 2] - pivots[k, b, s, 0, 2])
                far1 = _norm(far[0], far[1], far[2]) / (reach_base[s, 1] * h)
                keep0 = 1.0 - late * _smootherstep(_unit((far0 - let_go) / let_go_band))
                keep1 = 1.0 - late * _smootherstep(_unit((far1 - let_go) / let_go_band))
                w_ball = 1.0 - w_heel - w_ext
                w_ball, w_heel = w_ball + w_heel * (1.0 - keep0), w_heel * keep0
                w_ext, w_ball = w_ext + w_ball * (1.0 - keep1), w_ball * keep1
                weights[k, b, s, 0] = w_heel
                weights[k, b, s, 1] = w_ball
                weights[k, b, s, 2] = w_ext
                share = slow_share(stance[k, b, s], at_rest, per_fc, slow_lo, slow_band)
                if contact[k, b, s] and not before:
                    lift = low_share * share * _below_pivot(
                        sites[k, b, s], ground_sites[k, b, s], w_heel, w_ball, w_ext) \
                        if sw else 0.0
                ease = land_ease + slow_less_fast * share
                slow[k, b, s] = share
                stretch_w[k, b, s, 0] = _stretch_heel(w_heel, share, strike[k, b, s],
                                                      strike_pitch, since[k, b, s], ease)
                stretch_w[k, b, s, 1] = w_ball
                stretch_w[k, b, s, 2] = w_ext
                landed = _smootherstep(_unit(since[k, b, s] / ease))
                down = (swing_lift if sw else 0.0) * (1.0 - landed)
                width = land_softness * down / swing_lift
                held_up = down + lift * (1.0 - landed) if lift != 0.0 and contact[k, b, s] \
                    else down
                for j in range(3):
                    p = PIVOT_SITES[j]
                    gap = sites[k, b, s, p, 2] - ground_sites[k, b, s, p]
                    raised = anchors[k, b, s, p, 2] - ground_anc[k, b, s, p]
                    above[k, b, s, j] = _smooth_max(gap, held_up - raised, width)
                for c in range(3):
                    at[k, b, s, c] = (w_heel * sites[k, b, s, 0, c] + w_ball * sites[k, b, s, 2, c]
                                      + w_ext * sites[k, b, s, 3, c])
            low[b, s] = lift


@_jit
def _below_pivot(sites: FloatArray, ground: FloatArray, w_heel: float, w_ball: float,
                 w_ext: float) -> float:
    """How far (metres, 0 or more) a foot's lowest support point (``sites`` (4, 3), over
    the floor's heights ``ground`` (4,)) lies below its pivot: the shares' mean of its heel's,
    ball's and extremity's heights (:data:`PIVOT_SITES`)."""
    g0 = sites[0, 2] - ground[0]
    g1 = sites[1, 2] - ground[1]
    g2 = sites[2, 2] - ground[2]
    g3 = sites[3, 2] - ground[3]
    pivot = w_heel * g0 + w_ball * g2 + w_ext * g3
    depth = pivot - min(min(g0, g1), min(g2, g3))
    return depth if depth > 0.0 else 0.0


@_jit
def _stretch_heel(heel: float, share: float, strike: float, pitch: float, since: float,
                  ease: float) -> float:
    """The heel's share the stretch's gate reads (:func:`pivot_rows`): ``heel`` itself where
    the gate does not hold it back (a fast walk, ``share`` 0; a foot that struck the floor
    flat or toes down, ``strike`` <= 0; ``pitch`` 0), else ``1 - (1 - heel) g``, ``g`` rising
    from 0 at the strike to 1 by ``ease`` seconds as the square root of a smootherstep (the
    gate, a square, then opens as a smootherstep of the time), in part ``share`` and by the
    strike's pitch."""
    if share == 0.0 or pitch <= 0.0 or strike <= 0.0:
        return heel
    c = _smootherstep(_unit(strike / pitch))
    g = 1.0 - share * c * (1.0 - math.sqrt(_smootherstep(_unit(since / ease))))
    return heel if g == 1.0 else 1.0 - (1.0 - heel) * g


@_jit
def held_rows(anchors: FloatArray, sites: FloatArray, hover: FloatArray, weights: FloatArray,
              ease: FloatArray, lift: bool, consts: FloatArray, slow_consts: FloatArray,
              slow: FloatArray, held: FloatArray) -> None:
    """Where each pivot is held (F, B, 2, 3): its anchors (heel, ball, extremity), raised by
    ``hover`` (F, B, 2, 3) with ``lift``, weighted by the pivot's shares (F, B, 2, 3). With
    ``lift``, a landed foot coming down (``ease`` (F, B, 2)) is raised further by the heel's
    lift beyond the shares' mean of the points' lifts (a point's lift: its held height less
    its coach's, ``sites`` (F, B, 2, 4, 3)), rounded to 0 below over ``consts[1]``
    (LAND_HEEL_ROUNDING), in part ``consts[0]`` (LAND_HEEL); in a slow walk (the share
    ``slow`` (F, B, 2), :func:`slow_share`) the part and the rounding move by
    ``slow_consts[1]`` and ``slow_consts[2]`` times it (LAND_HEEL_SLOW,
    LAND_HEEL_ROUNDING_SLOW less the fast ones) (:func:`freewalk.walking.plan._pivot`)."""
    share_fast, rounding_fast = consts[0], consts[1]
    share_more, rounding_more = slow_consts[1], slow_consts[2]
    frames, walkers = weights.shape[0], weights.shape[1]
    for k in range(frames):
        for b in range(walkers):
            for s in range(2):
                for c in range(3):
                    t = 0.0
                    for j in range(3):
                        v = anchors[k, b, s, PIVOT_SITES[j], c]
                        if lift and c == 2:
                            v = v + hover[k, b, s, j]
                        t = weights[k, b, s, j] * v if j == 0 else t + weights[k, b, s, j] * v
                    held[k, b, s, c] = t
                part = slow[k, b, s]
                share = share_fast + share_more * part
                rounding = rounding_fast + rounding_more * part
                e = share * ease[k, b, s]
                if lift and e != 0.0:
                    w = weights[k, b, s]
                    up0 = (anchors[k, b, s, 0, 2] + hover[k, b, s, 0]) - sites[k, b, s, 0, 2]
                    up1 = (anchors[k, b, s, 2, 2] + hover[k, b, s, 1]) - sites[k, b, s, 2, 2]
                    up2 = (anchors[k, b, s, 3, 2] + hover[k, b, s, 2]) - sites[k, b, s, 3, 2]
                    mean = (w[0] * up0 + w[1] * up1) + w[2] * up2
                    held[k, b, s, 2] = held[k, b, s, 2] + e * _smooth_ramp(up0 - mean, rounding)


@_jit
def _clip_unit(x: float) -> float:
    """``np.clip(x, 0.0, 1.0)`` of one value, to the bit: NaN kept (:func:`_unit` gives 0
    for a NaN), -0.0 clipped to 0.0 as NumPy's clip does."""
    if x <= 0.0:
        return 0.0
    if x > 1.0:
        return 1.0
    return x


@_jit
def slow_share(stance: float, at_rest: float, per_fc: float, lo: float, band: float) -> float:
    """How slow a walk is for a gate by cycle frequency (3.3): fc read from the support's
    share ``stance`` (Ds% = at_rest - per_fc fc), then ``1 - smootherstep(clip((fc - lo) /
    band, 0, 1))``: 1 below ``lo`` Hz, 0 from ``lo + band`` (the stretch onset's width,
    :func:`freewalk.walking.plan._stretch_softness`, and the toes' lift at take-off,
    :data:`freewalk.walking.plan.LEAVE_TOES_SLOW`)."""
    fc = (at_rest - stance) / per_fc
    return 1.0 - _smootherstep(_clip_unit((fc - lo) / band))


@_jit
def release_share(stance: float, consts: FloatArray) -> float:
    """How much of the slow walks' longer release a walk takes
    (:data:`freewalk.walking.plan.RELEASE_SLOW_FC`): 1 between two bands of cycle frequency,
    0 above the upper and below the lower, :func:`slow_share` of the support's share
    ``stance`` over the upper band times 1 - :func:`slow_share` over the lower; the gate's
    constants at ``consts[4:10]``: Ds% at fc = 0, its loss per Hz, the upper band's start
    and width, the lower's (``consts[10]`` and on, the slow values less the fast, are the
    caller's). The span's share of the swing is then ``RELEASE_SPAN + (RELEASE_SPAN_SLOW -
    RELEASE_SPAN) release_share`` (exactly RELEASE_SPAN outside the bands), as two of
    :func:`freewalk.walking.plan._slow_band`'s gates give it."""
    at_rest, per_fc = consts[4], consts[5]
    return (slow_share(stance, at_rest, per_fc, consts[6], consts[7])
            * (1.0 - slow_share(stance, at_rest, per_fc, consts[8], consts[9])))


@_jit
def land_ease_rows(contact: BoolArray, swung: BoolArray, since: FloatArray,
                   consts: FloatArray, longer: float, slow: FloatArray, out: FloatArray
                   ) -> None:
    """How far a landed foot is still coming down (R,) (:func:`freewalk.walking.plan._pivot`):
    ``(1 - landed) * smootherstep(clip(since / onset, 0, 1))`` where the foot is in
    ``contact`` after a swing (``swung``), else 0; ``landed`` is
    ``smootherstep(clip(since / LAND_EASE, 0, 1))`` (:attr:`freewalk.walking.plan.Chunk.landed`),
    ``since`` the seconds since the contact began. ``consts``: LAND_EASE, the onset
    (LAND_HEEL_TIME; HEEL_HOLD for a foot laid flat); ``longer``: how much longer LAND_EASE
    is in the slowest walks, times their share ``slow`` (R,) (:func:`slow_share`;
    LAND_EASE_SLOW less LAND_EASE, the pivot's own descent, :func:`pivot_rows`; 0 for a foot
    laid flat). The NumPy expression's operations, in its order (the same bits)."""
    land_ease, hold = consts[0], consts[1]
    for r in range(since.shape[0]):
        if contact[r] and swung[r]:
            landed = _smootherstep(_clip_unit(since[r] / (land_ease + longer * slow[r])))
            out[r] = (1.0 - landed) * _smootherstep(_clip_unit(since[r] / hold))
        else:
            out[r] = 0.0


@_jit
def stretch_rows(rot_s: FloatArray, held: FloatArray, at: FloatArray, ankle: FloatArray,
                 ball: FloatArray, tip: FloatArray, hip_up: FloatArray, hip: FloatArray,
                 lateral: FloatArray, full: FloatArray, weights: FloatArray, soft: FloatArray,
                 least: FloatArray, consts: FloatArray, d_s: FloatArray, rot: FloatArray
                 ) -> None:
    """A leg that runs out of length late in the support rolls its foot further onto its
    toes (:func:`freewalk.walking.plan._stretch`), one foot a row: the foot turned by
    ``rot_s`` about its pivot ``at`` held at ``held``; the pitch about ``lateral`` that
    brings its ankle back within STRETCH of the leg (its length ``full``, from ``hip_up``,
    the hip raised as the pelvis is expected to be; the coach's reach from ``hip``), about
    the ball or the extremity (the pivot's shares ``weights``: heel, ball, extremity), or
    ``least`` (R,) where that is more ((0,) for none), the excess over the limit a softplus
    ``soft`` (R,) metres wide; out the ball's move ``d_s`` (from the coach's ``ball``) and the
    rotation vector ``rot``. (R, 3) points and vectors, (R,) ``full`` and ``soft``, (R, 3)
    ``weights``; ``consts``: STRETCH, STRETCH_ROUNDING, STRETCH_MIN_RATE, STRETCH_MAX_PITCH."""
    stretch, rounding = consts[0], consts[1]
    min_rate, max_pitch = consts[2], consts[3]
    for r in range(rot_s.shape[0]):
        m = _rotvec_matrix(rot_s[r, 0], rot_s[r, 1], rot_s[r, 2])
        t0, t1, t2 = _turn(m, ankle[r, 0] - at[r, 0], ankle[r, 1] - at[r, 1],
                           ankle[r, 2] - at[r, 2])
        k0, k1, k2 = held[r, 0] + t0, held[r, 1] + t1, held[r, 2] + t2
        a0, a1, a2 = k0 - hip_up[r, 0], k1 - hip_up[r, 1], k2 - hip_up[r, 2]
        dist = _norm(a0, a1, a2)
        e0, e1, e2 = k0 - held[r, 0], k1 - held[r, 1], k2 - held[r, 2]
        l0, l1, l2 = lateral[r, 0], lateral[r, 1], lateral[r, 2]
        c0 = l1 * e2 - l2 * e1
        c1 = l2 * e0 - l0 * e2
        c2 = l0 * e1 - l1 * e0
        rate_b = (a0 / dist * c0 + a1 / dist * c1) + a2 / dist * c2
        reach = _norm(ankle[r, 0] - hip[r, 0], ankle[r, 1] - hip[r, 1], ankle[r, 2] - hip[r, 2])
        excess = _softplus(dist - _smooth_max(stretch * full[r], reach, rounding), soft[r])
        heel = 1.0 - weights[r, 0]
        pitch = (min(max(excess / max(-rate_b, min_rate * full[r]), 0.0), max_pitch)
                 * (heel * heel))
        if least.shape[0] > 0:
            pitch = max(pitch, least[r])
        u0, u1, u2 = _turn(m, ball[r, 0] - at[r, 0], ball[r, 1] - at[r, 1],
                           ball[r, 2] - at[r, 2])
        b0, b1, b2 = held[r, 0] + u0, held[r, 1] + u1, held[r, 2] + u2
        v0, v1, v2 = _turn(m, tip[r, 0] - at[r, 0], tip[r, 1] - at[r, 1], tip[r, 2] - at[r, 2])
        p0, p1, p2 = held[r, 0] + v0, held[r, 1] + v1, held[r, 2] + v2
        share = weights[r, 2] / max(weights[r, 1] + weights[r, 2], 1e-9)
        o0, o1, o2 = b0 + share * (p0 - b0), b1 + share * (p1 - b1), b2 + share * (p2 - b2)
        w0, w1, w2 = pitch * l0, pitch * l1, pitch * l2
        n = _rotvec_matrix(w0, w1, w2)
        s0, s1, s2 = _turn(n, b0 - o0, b1 - o1, b2 - o2)
        d_s[r, 0] = (o0 + s0) - ball[r, 0]
        d_s[r, 1] = (o1 + s1) - ball[r, 1]
        d_s[r, 2] = (o2 + s2) - ball[r, 2]
        rot[r, 0] = rot_s[r, 0] + w0
        rot[r, 1] = rot_s[r, 1] + w1
        rot[r, 2] = rot_s[r, 2] + w2


@_jit
def release_rows(off_s: FloatArray, phase: FloatArray, stance: FloatArray,
                 contact: BoolArray, last_offset: FloatArray, last_phase: FloatArray,
                 last_contact: BoolArray, release_offset: FloatArray, release_rate: FloatArray,
                 release_phase: FloatArray, consts: FloatArray, r_off: FloatArray,
                 r_rate: FloatArray, r_phase: FloatArray, progress: FloatArray,
                 seen: BoolArray) -> None:
    """The take-off of each foot (:func:`freewalk.walking.plan._release`): per frame k,
    walker b and foot s, the move ``off_s`` (F, B, 2, 7) at the foot's last frame in contact
    up to k, its rate per cycle then (from the frame before, ``last_offset`` and
    ``last_phase``, (B, 2, 7) and (B, 2), carried from the chunk before with
    ``last_contact``; 0 where the frame before was not in contact or the phase did not
    advance by a little under MAX_RATE_STEP), its phase ``r_phase`` (the carried release's
    before a contact in this chunk: ``release_offset``, ``release_rate``,
    ``release_phase``), how far the fading has come (``progress``, 0 at take-off to 1) and
    whether a contact was ``seen`` in the chunk, over the release's span: RELEASE_SPAN of
    the swing, the slow walks' longer (:func:`release_share`, of the walker's support's share
    ``stance`` (F, B) in frame k). ``consts``: MAX_RATE_STEP, RELEASE_SPAN, LAND_PHASE,
    MIN_RELEASE, then the gate's six (:func:`release_share`) and RELEASE_SPAN_SLOW -
    RELEASE_SPAN. Phases as fractions of a
    cycle, modulo 1 as NumPy's ``np.mod``."""
    max_step, land, min_span = consts[0], consts[2], consts[3]
    frames, walkers = contact.shape[0], contact.shape[1]
    for b in range(walkers):
        for s in range(2):
            on = False
            ph = release_phase[b, s]
            for k in range(frames):
                if contact[k, b, s]:
                    before = last_contact[b, s] if k == 0 else contact[k - 1, b, s]
                    prev_phase = last_phase[b, s] if k == 0 else phase[k - 1, b, s]
                    dphi = (phase[k, b, s] - prev_phase) % 1.0
                    ok = before and dphi > 1e-6 and dphi < max_step
                    for c in range(7):
                        prev = last_offset[b, s, c] if k == 0 else off_s[k - 1, b, s, c]
                        r_off[k, b, s, c] = off_s[k, b, s, c]
                        r_rate[k, b, s, c] = (off_s[k, b, s, c] - prev) / dphi if ok else 0.0
                    ph = phase[k, b, s]
                    on = True
                else:
                    for c in range(7):
                        if k == 0:
                            r_off[k, b, s, c] = release_offset[b, s, c]
                            r_rate[k, b, s, c] = release_rate[b, s, c]
                        else:
                            r_off[k, b, s, c] = r_off[k - 1, b, s, c]
                            r_rate[k, b, s, c] = r_rate[k - 1, b, s, c]
                r_phase[k, b, s] = ph
                seen[k, b, s] = on
                share = consts[1] + consts[10] * release_share(stance[k, b], consts)
                span = max(share * (land - ph), min_span)
                u = min(max(((phase[k, b, s] - ph) % 1.0) / span, 0.0), 1.0)
                progress[k, b, s] = 1.0 if ph < 0.0 else u


@_jit
def sole_pitch_rows(points: FloatArray, out: FloatArray) -> None:
    """The sine of the rise of each foot's sole line, heel to extremity (its points (R, 4,
    3)): out (R,)."""
    for r in range(points.shape[0]):
        d0 = points[r, 3, 0] - points[r, 0, 0]
        d1 = points[r, 3, 1] - points[r, 0, 1]
        d2 = points[r, 3, 2] - points[r, 0, 2]
        out[r] = d2 / max(_norm(d0, d1, d2), 1e-9)


@_jit
def clearance_parts(points: FloatArray, ground: FloatArray, clear: FloatArray, width: float,
                    scaled: FloatArray, top: FloatArray) -> None:
    """The first half of :func:`freewalk.walking.plan._clearance`: how far each of a foot's
    P points (R, P, 3) is short of ``clear`` (R,) above the floor (``ground`` (R, P)), the
    largest shortfall ``top`` (R,), and each shortfall less it over ``width``, ``scaled``
    (R, P), whose exponentials the caller takes (NumPy's, as the planner's expression did)."""
    n = points.shape[1]
    for r in range(points.shape[0]):
        t = 0.0
        for i in range(n):
            short = ground[r, i] + clear[r] - points[r, i, 2]
            scaled[r, i] = short
            t = short if i == 0 else max(t, short)
        top[r] = t
        for i in range(n):
            scaled[r, i] = (scaled[r, i] - t) / width


@_jit
def sum_rows(x: FloatArray, out: FloatArray) -> None:
    """Each row's sum of ``x`` (R, P), into ``out`` (R,): left to right, as
    ``np.add.reduce(x, axis=-1)`` adds fewer than 8 terms (a foot's P = 2 or 4 points'
    exponentials in :func:`freewalk.walking.plan._clearance`; NumPy's pairwise sum takes
    blocks from 8 on)."""
    for r in range(x.shape[0]):
        s = x[r, 0]
        for i in range(1, x.shape[1]):
            s += x[r, i]
        out[r] = s


@_jit
def clearance_rows(top: FloatArray, log_sum: FloatArray, width: float, out: FloatArray) -> None:
    """The second half: the smooth maximum of the shortfalls (``top`` plus ``width`` times
    ``log_sum``, the logarithm of the sum of the exponentials), then its softplus: out (R,)."""
    for r in range(top.shape[0]):
        out[r] = _softplus(top[r] + width * log_sum[r], width)


@_jit
def lateral_rows(headings: FloatArray, out: FloatArray) -> None:
    """The horizontal axis across a foot at each of ``headings`` (R,), pointing left: out
    (R, 3)."""
    for r in range(headings.shape[0]):
        out[r, 0] = -math.sin(headings[r])
        out[r, 1] = math.cos(headings[r])
        out[r, 2] = 0.0


@_jit
def rest_step(x: FloatArray, deficit: FloatArray, r: FloatArray, t: FloatArray,
              first: bool, consts: FloatArray, lam: FloatArray, th: FloatArray,
              arg: FloatArray) -> None:
    """One Newton step of :func:`freewalk.walking.plan._rest_fix` (unless ``first``: the
    start), then the next step's residuals.

    Each foot's fix (lift ``lam``, pitch ``th``, (R,)) minimises lam^2 + (lever th)^2 plus
    a stiff penalty on the softplus of each point's violation r = deficit - lam - th x (R,
    P): the step reads the residuals ``r`` and the hyperbolic tangents ``t`` of ``arg`` =
    r / (2 width) (taken by the caller in NumPy, the logistic's), updates ``lam`` and
    ``th``, and writes the new ``r`` and ``arg``. ``consts``: REST_SOFTNESS (width),
    REST_STIFFNESS, REST_LEVER ** 2."""
    w, stiff, lever_sq = consts[0], consts[1], consts[2]
    n = x.shape[1]
    for m in range(x.shape[0]):
        if not first:
            g_l, g_t, h_ll, h_lt, h_tt = 0.0, 0.0, 0.0, 0.0, 0.0
            for i in range(n):
                sp = _softplus(r[m, i], w)
                d1 = 0.5 * (1.0 + t[m, i])
                d2 = d1 * (1.0 - d1) / w
                k = stiff * (d1 * d1 + sp * d2)
                xi = x[m, i]
                if i == 0:
                    g_l, g_t = sp * d1, sp * d1 * xi
                    h_ll, h_lt, h_tt = k, k * xi, k * xi * xi
                else:
                    g_l += sp * d1
                    g_t += sp * d1 * xi
                    h_ll += k
                    h_lt += k * xi
                    h_tt += k * xi * xi
            g_l = lam[m] - stiff * g_l
            g_t = lever_sq * th[m] - stiff * g_t
            h_ll = 1.0 + h_ll
            h_tt = lever_sq + h_tt
            det = h_ll * h_tt - h_lt * h_lt
            lam[m] = lam[m] - (h_tt * g_l - h_lt * g_t) / det
            th[m] = th[m] - (h_ll * g_t - h_lt * g_l) / det
        for i in range(n):
            v = deficit[m, i] - lam[m] - th[m] * x[m, i]
            r[m, i] = v
            arg[m, i] = 0.5 * (v / w)


@_jit
def _matrix_rotvec(m: tuple[float, float, float, float, float, float, float, float, float]
                   ) -> tuple[float, float, float]:
    """The rotation vector of the rotation matrix ``m`` (row by row), by the formulas (and in
    the order) of scipy's ``Rotation.from_matrix(...).as_rotvec()`` for a matrix that passes
    its orthogonality check (a product of rotation matrices): the quaternion from the
    largest of the diagonal and the trace, normalised, then the canonical rotation vector (a
    Taylor series of angle / sin(angle / 2) below 1e-3 rad)."""
    d0, d1, d2 = m[0], m[4], m[8]
    d3 = m[0] + m[4] + m[8]
    choice, best = 0, d0
    if d1 > best:
        choice, best = 1, d1
    if d2 > best:
        choice, best = 2, d2
    if d3 > best:
        choice = 3
    q = [0.0, 0.0, 0.0, 0.0]
    if choice != 3:
        i = choice
        j = (i + 1) % 3
        k = (j + 1) % 3
        q[i] = 1 - d3 + 2 * m[4 * i]
        q[j] = m[3 * j + i] + m[3 * i + j]
        q[k] = m[3 * k + i] + m[3 * i + k]
        q[3] = m[3 * k + j] - m[3 * j + k]
    else:
        q[0] = m[7] - m[5]
        q[1] = m[2] - m[6]
        q[2] = m[3] - m[1]
        q[3] = 1 + d3
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    x, y, z, w = q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm
    if (w < 0 or (w == 0 and x < 0) or (w == 0 and x == 0 and y < 0)
            or (w == 0 and x == 0 and y == 0 and z < 0)):
        x, y, z, w = x * -1.0, y * -1.0, z * -1.0, w * -1.0
    angle = 2 * math.atan2(math.sqrt(x * x + y * y + z * z), w)
    if angle <= 1e-3:
        angle2 = angle * angle
        scale = 2 + angle2 / 12 + 7 * angle2 * angle2 / 2880
    else:
        scale = angle / math.sin(angle / 2)
    return scale * x, scale * y, scale * z


@_jit
def compose_rows(first: FloatArray, then: FloatArray, out: FloatArray) -> None:
    """The rotation vector (R, 3) of the rotation ``then`` followed by ``first`` (rotation
    vectors (R, 3)): R(first) R(then), the matrix product's terms added left to right (as
    ``np.einsum`` adds them for a product of matrices), back to a rotation vector as scipy
    does (:func:`_matrix_rotvec`)."""
    for r in range(first.shape[0]):
        a = _rotvec_matrix(first[r, 0], first[r, 1], first[r, 2])
        b = _rotvec_matrix(then[r, 0], then[r, 1], then[r, 2])
        c = (a[0] * b[0] + a[1] * b[3] + a[2] * b[6], a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
             a[0] * b[2] + a[1] * b[5] + a[2] * b[8], a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
             a[3] * b[1] + a[4] * b[4] + a[5] * b[7], a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
             a[6] * b[0] + a[7] * b[3] + a[8] * b[6], a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
             a[6] * b[2] + a[7] * b[5] + a[8] * b[8])
        v = _matrix_rotvec(c)
        out[r, 0] = v[0]
        out[r, 1] = v[1]
        out[r, 2] = v[2]


@_jit
def _minimum(a: float, b: float) -> float:
    """``np.minimum`` of two values: the first if it is lower or NaN, else the second."""
    return a if (a < b or math.isnan(a)) else b


@_jit
def heel_pivot_rows(points: FloatArray, out: FloatArray) -> None:
    """The point a foot's toes are turned up about (:func:`freewalk.walking.plan._targets`):
    its heel (``points`` (R, 4, 3), any strides), lowered to its toe's or extremity's height
    where one is lower; ``out`` (R, 3)."""
    for r in range(points.shape[0]):
        out[r, 0] = points[r, 0, 0]
        out[r, 1] = points[r, 0, 1]
        out[r, 2] = _minimum(points[r, 0, 2], _minimum(points[r, 2, 2], points[r, 3, 2]))


@_jit
def _maximum(a: float, b: float) -> float:
    """``np.maximum`` of two values, to the bit: the first if it is higher or NaN, else the
    second (a NaN second too; of two equal values the second, so of 0.0 and -0.0 the
    second's zero, as NumPy's loops, SIMD and scalar, all take it)."""
    return a if (a > b or math.isnan(a)) else b


@_jit
def pelvis_need_rows(hip: FloatArray, ankle: FloatArray, ankle_t: FloatArray,
                     full: FloatArray, raised: FloatArray, heights: FloatArray, uneven: bool,
                     unclear: bool, consts: FloatArray, need: FloatArray, pref: FloatArray,
                     limit: FloatArray) -> None:
    """The legs' need and the feet's preference of the pelvis offset
    (:func:`freewalk.walking.plan._pelvis`), one foot a row (the two feet of a walker's frame
    in consecutive rows 2 w and 2 w + 1, ``w`` its row of the walkers' frames).

    Per foot: its reach, the smooth maximum (REACH_ROUNDING) of REACH of its leg's ``full``
    length (R,) and the coach's hip-ankle distance (``hip``, ``ankle`` (R, 3)); the height
    its hip must stand above the ankle's target ``ankle_t`` (R, 3) to reach it (at least
    MIN_RISE of the reach) and so the drop ``need`` (R,) the leg needs. Per walker's frame
    (W,): the preference's input ``pref``, -PREFER times the mean (``uneven``: the smooth
    maximum, PREFER_HIGH_SOFTNESS) of the ankles' vertical moves (less ``raised`` (R,), the
    clearance's lift, where ``unclear``), and the offset's ``limit``, DZ_LIMIT of the leg's
    share of ``heights`` (W,). ``consts``: REACH, REACH_ROUNDING, MIN_RISE,
    PREFER_HIGH_SOFTNESS, -PREFER, DZ_LIMIT * LEG_FRACTION. The NumPy expressions'
    operations, in their order (the same bits): sums of squares left to right, ``(x) ** 2``
    as NumPy's square, ``np.maximum``'s NaN."""
    reach_share, reach_w, min_rise = consts[0], consts[1], consts[2]
    high_w, neg_prefer, share = consts[3], consts[4], consts[5]
    for w in range(heights.shape[0]):
        m0 = 0.0
        for s in range(2):
            r = 2 * w + s
            h0 = ankle[r, 0] - hip[r, 0]
            h1 = ankle[r, 1] - hip[r, 1]
            h2 = ankle[r, 2] - hip[r, 2]
            reach = _smooth_max(reach_share * full[r], math.sqrt(h0 * h0 + h1 * h1 + h2 * h2),
                                reach_w)
            f0 = ankle_t[r, 0] - hip[r, 0]
            f1 = ankle_t[r, 1] - hip[r, 1]
            flat = math.sqrt(f0 * f0 + f1 * f1)
            low = min_rise * reach
            rise = math.sqrt(_maximum(reach * reach - flat * flat, low * low))
            need[r] = hip[r, 2] - (ankle_t[r, 2] + rise)
            move = ankle_t[r, 2] - ankle[r, 2]
            if unclear:
                move = move - raised[r]
            if s == 0:
                m0 = move
            elif uneven:
                pref[w] = neg_prefer * _smooth_max(m0, move, high_w)
            else:
                pref[w] = neg_prefer * ((m0 + move) / 2.0)
        limit[w] = share * heights[w]


@_jit
def _sign(x: float) -> float:
    """``np.sign`` of one value: 1, -1, 0 (of either zero) or NaN."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0 if x == 0.0 else x


@_jit
def saturate_args(a: FloatArray, b: FloatArray, limit: FloatArray, arg: FloatArray) -> None:
    """The first half of :func:`freewalk.walking.smooth.saturate` of ``a`` and of ``b``
    (W,), both bent beyond 90 % of +-``limit`` (W,): how far each is beyond the knee over
    the rest of the way, ``arg`` (2, W), whose hyperbolic tangents the caller takes (NumPy's:
    :func:`freewalk.walking.plan._pelvis`'s two saturations)."""
    for w in range(limit.shape[0]):
        knee = 0.9 * limit[w]
        arg[0, w] = _maximum(abs(a[w]) - knee, 0.0) / (limit[w] - knee)
        arg[1, w] = _maximum(abs(b[w]) - knee, 0.0) / (limit[w] - knee)


@_jit
def _neg_bent(x: float, lim: float, t: float) -> float:
    """-saturate(x, lim) of one value, the tangent ``t`` of its :func:`saturate_args`."""
    knee = 0.9 * lim
    if abs(x) - knee > 0.0:
        return -(_sign(x) * (knee + (lim - knee) * t))
    return -x


@_jit
def neg_saturated_rows(a: FloatArray, b: FloatArray, limit: FloatArray, t: FloatArray,
                       out: FloatArray) -> None:
    """The second half: ``-saturate(a, limit)`` and ``-saturate(b, limit)`` (out (2, W)),
    from the tangents ``t`` (2, W) of :func:`saturate_args`: x itself where it is within the
    knee (a NaN too), else its sign times the knee plus the rest of the way times the
    tangent; negated. The NumPy expression's operations, in its order (the same bits)."""
    for w in range(limit.shape[0]):
        out[0, w] = _neg_bent(a[w], limit[w], t[0, w])
        out[1, w] = _neg_bent(b[w], limit[w], t[1, w])


@_jit
def smooth_ease_rows(dz: FloatArray, smoothed: FloatArray, times: FloatArray,
                     since: FloatArray, ease_time: float, out: FloatArray) -> None:
    """The pelvis offset's smoothing eased in (:func:`freewalk.walking.plan._pelvis_smoothed`):
    per frame k (``times`` (F,)) and walker w, ``dz + ease (smoothed - dz)`` (F, W), the ease
    a smootherstep of the seconds since the walk began over ``ease_time`` (DZ_SMOOTH_EASE),
    clipped to [0, 1] as ``np.clip``; ``since`` (W,) the walk's start (or (1,): one for
    every walker), NaN replaced in place by the chunk's first time (a walk's first chunk).
    The NumPy expression's operations, in its order (the same bits)."""
    one = since.shape[0] != dz.shape[1]
    for j in range(since.shape[0]):
        if math.isnan(since[j]):
            since[j] = times[0]
    for w in range(dz.shape[1]):
        s0 = since[0 if one else w]
        for k in range(times.shape[0]):
            ease = _smootherstep(_clip_unit((times[k] - s0) / ease_time))
            out[k, w] = dz[k, w] + ease * (smoothed[k, w] - dz[k, w])
