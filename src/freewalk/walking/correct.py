"""The correction (4.3, 5.2): the legs that keep the supports (:mod:`freewalk.walking.supports`,
5.1 E) on the floor, with the coach (the prediction, :mod:`freewalk.walking.predict`) as the
secondary task.

Constraints (4.3), selectable 0-5:

0. none: the coach legs are the legs;
1. the feet on the floor are put at the floor's height (their coach's move lifted so that
   the point they pivot about is on it; they keep their coach's orientation and slide with
   it);
2. as 1, and the sole is tilted to the floor's slope and rolled level on it (a foot flat on
   the floor lies flat on it);
3. the foot on the floor pivots about points fixed in the world (no sliding), and does not
   spin about them (its heading is held while it bears weight, also on a single point): the
   default;
4. as 3, and the foot's whole orientation is fixed (flat when on its base): the same
   targets, the foot flat on its base when its coach's is;
5. as 3 on a world floor given as a height field: the rigid foot is turned about its pivot
   until no point is under the ground, it lands turned to the slope, and the body rides
   over the ground.

The correction is planned (:func:`_planned`): each foot's target is its coach foot moved
rigidly, continuous in time by construction, one solve (:mod:`freewalk.walking.ik`) of both legs
per frame towards their targets with the coach as the secondary task; the constraints and
the mandatory ranges are variants of those targets (:class:`Variant`). Everything is
vectorized: a chunk of frames of one walker (a clip) or one frame of many walkers (a crowd
step) runs the same code, with the plan carried between chunks in
:class:`~freewalk.walking.supports.SupportState`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.model.floor import Floor
from freewalk.model.motor import LEG_FRACTION
from freewalk.model.rotations import rotvec_matrices
from freewalk.walking.ik import DZ_LIMIT, LegGeometry, Tasks, solve
from freewalk.walking.predict import UNIT_SKELETON, Prediction
from freewalk.walking.supports import (
    Supports,
    SupportState,
    analyse,
    anchor_layout,
    heading_of,
    last_index,
)

LEG_GEOMETRY = LegGeometry.of(UNIT_SKELETON)
"""The legs of the standard skeleton as the correction's IK sees them."""


@dataclass(frozen=True)
class Correction:
    """The correction of a chunk (frames first): corrected legs and what the supports did."""

    q: FloatArray
    """(F, ..., 2, 7) leg angles, radians."""
    dz: FloatArray
    """(F, ...) pelvis vertical offset, metres."""
    contact: BoolArray
    """(F, ..., 2) foot in contact."""
    support: IntArray
    """(F, ..., 2) active support: 0 none, 1 heel, 2 base, 3 toe, 4 extremity."""
    residual: FloatArray
    """(F, ...) largest remaining constraint error, metres."""
    state: SupportState

def correct(pred: Prediction, state: SupportState, constraint: int, phases: bool = False,
            iterations: int = 6) -> Correction:
    """Supports (5.1 E) and correction (5.2) of a chunk of the prediction ``pred``, frames
    first (axis 0) then the batch: the legs that keep the supports on the floor, with the
    coach as the secondary task."""
    sup = analyse(LEG_GEOMETRY, pred, state, constraint, phases)
    if constraint == 0:
        batch = pred.root.shape[:-1]
        return Correction(q=pred.q_coach.copy(), dz=np.zeros(batch), contact=sup.contact,
                          support=sup.support, residual=np.zeros(batch),
                          state=replace(sup.carried, last_q=pred.q_coach[-1]))
    q, dz, residual, planned = _planned(
        LEG_GEOMETRY, pred, sup, state, iterations,
        Variant(hold=constraint >= 3, tilt=constraint != 1, uneven=constraint == 5,
                phases=phases))
    c = sup.carried
    return Correction(q=q, dz=dz, contact=sup.contact, support=sup.support, residual=residual,
                      state=replace(planned, contact=c.contact, anchors=c.anchors,
                                    heading=c.heading, blocked=c.blocked,
                                    in_support=c.in_support, start_time=c.start_time))


TASK_FIELDS = ("point", "point_w", "height", "height_w", "pitch", "pitch_w", "lateral", "yaw_w",
               "toe_yaw", "roll", "roll_w")
TASK_TRAILING = {"point": 3, "point_w": 2, "height": 2, "height_w": 2, "pitch": 1,
                 "pitch_w": 1, "lateral": 2, "yaw_w": 1, "toe_yaw": 1,
                 "roll": 1, "roll_w": 1}
"""Trailing (non-batch) axes of each field of :class:`~freewalk.walking.ik.Tasks`."""


def _rows(a: FloatArray, rows: IntArray, trailing: int) -> FloatArray:
    """The batch entries ``rows`` (of the flattened leading axes) of ``a``."""
    lead = a.shape[: a.ndim - trailing]
    return np.asarray(a.reshape(int(np.prod(lead)), *a.shape[a.ndim - trailing:])[rows])


def _put(a: FloatArray, rows: IntArray, values: FloatArray, trailing: int) -> None:
    """Write ``values`` into the batch entries ``rows`` of ``a`` (in place)."""
    lead = a.shape[: a.ndim - trailing]
    a.reshape(int(np.prod(lead)), *a.shape[a.ndim - trailing:])[rows] = values


# --- The planned correction (constraints 3-5 with support requests) -------------------------

ROLL_SPAN = 0.04
"""Half the width over which the roll of a foot on the floor follows its slope, metres."""
PIVOT_BAND = 0.1
"""Width (sine of the pitch) over which the point a landed foot pivots about passes from its
heel to its ball and from its ball to its toes' extremity."""
HEEL_HOLD = 0.03
"""Seconds over which a foot landed on its heel passes from pivoting about its heel alone to
the pitch's blend."""
LET_GO = 0.9
LET_GO_BAND = 0.05
"""A heel or ball further from its hip than LET_GO of its leg's full reach (to LET_GO +
LET_GO_BAND) hands its pivot on to the points ahead, late in the support."""
TOES_UP_MAX = 0.35
"""Largest turn (radians) of a swinging foot's toes up to clear the floor."""
PIVOT_WEIGHT = 4.0
"""Extra weight of the pivot's target in the correction's least squares."""
FLOOR_SOFTNESS = 0.0012
"""Width (metres) of the smooth maximum that keeps every target point above the floor."""
CLEAR_SOFTNESS = 0.0012
"""Width (metres) of the smooth maximum that lifts a swinging foot clear of the floor."""
HOVER_SOFTNESS = 0.00004
"""Width (metres) of the smooth maximum that holds a landed point on or above the floor."""
LAND_PHASE = 0.97
APPROACH = 0.3
TILT_SOFTNESS = 0.02
"""Width (sine of the pitch) over which the tilt onto a slope sets in (see _slope_tilt)."""
"""Part of the swing (up to LAND_PHASE) over which a swinging foot is turned to the slope
it will land on."""
"""The cycle phase (t%) by which a released foot is back on its coach: its planned landing."""
RELEASE_SPAN = 0.6
"""Part of the swing (from take-off to LAND_PHASE) over which a released foot returns to
its coach."""
MIN_RELEASE = 0.1
"""Shortest part of a cycle over which a released foot returns to its coach."""
REACH = 0.997
"""Fraction of a leg's length (hip to ankle) beyond which the pelvis is lowered."""
DZ_SOFTNESS = 0.008
"""Width (metres) of the smooth maximum over the legs' needs that plans the pelvis offset."""
DZ_PREFER_SOFTNESS = 0.006
"""Width (metres) of the smooth maximum of that and the preference below."""
LIFT_SPAN = 0.06
"""Part of the release over which a foot leaving the floor is lifted to SWING_LIFT."""
SWING_LIFT = 0.006
"""Clearance (metres) of a swinging foot's every point above the floor."""
RATE_SPAN = 0.1
"""Part of a cycle over which a released foot's take-off rate fades."""
STRETCH = 0.99
"""Fraction of a leg's length (hip to ankle) beyond which a foot on the floor rolls further
onto its toes."""
STRETCH_SOFTNESS = 0.01
"""Width (metres) of the smooth onset of that roll."""
FOLLOW_SPAN = 0.4
"""Part of the swing over which a swinging foot comes to follow the pelvis offset."""
PREFER = 1.0
RIDE = 0.7
"""On a height field (constraint 5): share of the coach feet's mean depth under the floor by
which the pelvis is expected to rise, so that a stretched leg rolls its foot onto its toes
to let it (the body rides over the ground)."""
PREFER_HIGH_SOFTNESS = 0.004
"""On a height field: width (metres) of the smooth maximum of the two ankles' vertical moves
that the pelvis prefers to follow (the higher foot: the one stepping up)."""

"""Share of the feet's mean depth under the floor (their coach's) the pelvis is expected to
rise by when a stretched leg's foot is rolled onto its toes."""
"""Share of that mean taken over the feet on the floor only (the rest over both feet)."""
"""Share of the feet's mean vertical move that the pelvis follows where the legs allow."""
DZ_TIME = 0.1
"""Time constant (seconds) of the filter the pelvis offset's preference goes through."""
DZ_RISE_TIME = 0.03
"""Time constant (seconds) of the filter the pelvis offset rises through."""
DZ_RISE_SOFTNESS = 0.0005
"""Width (metres) of the smooth minimum that keeps it below what the legs allow."""
LAND_EASE = 0.15
"""Seconds over which a landed foot comes down from its swing clearance, held in place."""
LAND_SOFTNESS = 0.003
"""Width (metres) of the smooth maximum of that descent and the coach's own height."""
FLATTEN = 1.0
"""Share of a sunk pivot's lift that turning the foot towards flat takes off its ankle."""
FLATTEN_SOFTNESS = 0.01
"""Width (metres) of the smooth onset of that lift."""
FLATTEN_RATE = 0.02
"""Lever (metres) below which the turn is damped (a pivot under the ankle)."""
FLATTEN_MAX = 0.15
FLATTEN_CLAMP = 0.5
"""Width (a share of the turn wanted) over which that turn is bounded by the way to flat."""
"""Largest turn (radians) towards flat."""
FLATTEN_PELVIS = 0.75
"""Share of the feet's mean lift the pelvis is expected to rise by (taken off the leg's
shortening)."""
ROLL_KEEP = 0.5
"""Share of its coach's roll a foot on the floor keeps (the rest levels it on the floor; its
support points lie on its long axis, so the roll does not lift them)."""
SHANK_FOLLOW = 0.4
"""Share of its shank's expected turn from the coach's that a foot on the floor pitches by."""
SHANK_KNEE = 0.2
"""Knee bend (radians) from which that pitch sets in, in full from twice as much."""
RETRY_RESIDUAL = 0.001
"""A frame whose feet on the floor miss their targets by more (metres) is solved again."""
RETRY_ITERATIONS = 6
"""Further iterations of that solve."""
REST_LEVER = 0.1
"""Lever (metres) that prices a turn of a foot on the floor against a lift of it: turning
is preferred (the pivot stays on its anchor)."""
REST_SOFTNESS = 0.00005
"""Width (metres) over which a point's violation of the floor sets in (a softplus)."""
REST_STIFFNESS = 2000.0
"""Stiffness of the penalty on a point under the floor (per metre: a point on the floor is
left 0.1-0.2 mm above it, a fix of 10 mm leaves 0.005 mm under)."""
REST_NEWTON = 12
"""Newton iterations of that fix."""
N_OFFSET = 7
"""A foot's offset from its coach: translation (3), rotation vector (3), roll (1)."""


def _softplus(x: FloatArray, width: float | FloatArray) -> FloatArray:
    return np.asarray(width * np.logaddexp(0.0, x / width))


def _sigmoid(x: FloatArray) -> FloatArray:
    return np.asarray(0.5 * (1.0 + np.tanh(0.5 * x)))


def _clearance(pts: FloatArray, ground: FloatArray, clear: FloatArray) -> FloatArray:
    """How far (...) to lift each foot (its points (..., 4, 3) over ``ground`` (..., 4)) so
    that its lowest point is ``clear`` (...) above the floor: a smooth maximum over the
    points, then a softplus, so the lift varies smoothly and the foot keeps its shape."""
    short = ground + clear[..., None] - pts[..., 2]
    top = short.max(axis=-1)
    soft = top + CLEAR_SOFTNESS * np.log(np.exp((short - top[..., None]) / CLEAR_SOFTNESS)
                                         .sum(axis=-1))
    return _softplus(soft, CLEAR_SOFTNESS)


def _saturate(x: FloatArray, limit: FloatArray) -> FloatArray:
    """x, bent smoothly (C2) beyond 60 % of +-limit so that it never exceeds it."""
    knee = 0.9 * limit
    over = np.abs(x) - knee
    bent = knee + (limit - knee) * np.tanh(np.maximum(over, 0.0) / (limit - knee))
    return np.asarray(np.where(over > 0.0, np.sign(x) * bent, x))


def _smooth_max(a: FloatArray, b: FloatArray, width: float) -> FloatArray:
    """max(a, b), rounded over ``width`` where they are close (by width / 2 where equal)."""
    d = a - b
    return np.asarray(0.5 * (a + b + np.sqrt(d * d + width * width)))


def _unit_clamp(x: FloatArray, width: float) -> FloatArray:
    """x clamped to [0, 1], the corners rounded over ``width`` (a difference of softplus)."""
    return np.asarray(_softplus(x, width) - _softplus(x - 1.0, width))


def _smootherstep(u: FloatArray) -> FloatArray:
    return np.asarray(u * u * u * (10.0 + u * (6.0 * u - 15.0)))


def _lowpass(x: FloatArray, times: FloatArray, carried: FloatArray, last_time: FloatArray,
             tau: float, below: bool = False) -> tuple[FloatArray, FloatArray]:
    """x (F, ...) through a critically damped second-order low-pass filter of time constant
    ``tau`` over the frames, from the carried (value, rate) (..., 2) at ``last_time`` (NaN:
    start at rest on the first value). With ``below`` the filtered value never exceeds x (a
    smooth minimum of the two, fed back): x falling is followed at once, x rising with the
    filter's lag. Returns the filtered values and the new carry."""
    if below and tau <= 0.0:
        return x, carried
    w = 1.0 / tau
    y = np.where(np.isfinite(carried[..., 0]), carried[..., 0], x[0])
    v = np.where(np.isfinite(carried[..., 1]), carried[..., 1], 0.0)
    t_last = float(np.asarray(last_time).reshape(-1)[0])
    t_prev = t_last if np.isfinite(t_last) else float(np.asarray(times).reshape(-1)[0])
    out = np.empty_like(x)
    for k in range(x.shape[0]):
        t_k = float(np.asarray(times[k]).reshape(-1)[0])
        dt = min(max(t_k - t_prev, 0.0), 0.1)
        t_prev = t_k
        # exact for a constant input over the step (stable for any dt)
        e = y - x[k]
        decay = np.exp(-w * dt)
        free = x[k] + (e + (v + w * e) * dt) * decay
        v_free = (v - (v + w * e) * w * dt) * decay
        if below:
            new = -_smooth_max(-free, -x[k], DZ_RISE_SOFTNESS)
            v = np.where(dt > 0.0, v_free + (new - free) / max(dt, 1e-9), v_free)
            y = new
        else:
            y, v = free, v_free
        out[k] = y
    return out, np.stack([y, v], axis=-1)


def _contact_miss(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, h: FloatArray,
                  q: FloatArray, dz: FloatArray, pts: FloatArray, contact: BoolArray
                  ) -> FloatArray:
    """How far (F, ...) the feet on the floor are from their targets ``pts``, metres (a
    swinging foot's target is a preference: the swing may fall short of it without a foot
    slipping)."""
    from freewalk.walking.ik import leg_fk

    done = leg_fk(geo, root + dz[..., None] * np.array([0.0, 0.0, 1.0]), root_rot, q, h)
    miss = np.abs(done.sites - pts).max(axis=(-1, -2))  # (F, ..., 2)
    return np.asarray(np.max(np.where(contact, miss, 0.0), axis=-1))


def _hermite(u: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The quintic Hermite bases from (value 1, slope 0) and (0, 1) at u = 0 to rest (value,
    slope and curvature 0) at u = 1; zero curvature at u = 0 too."""
    u2 = u * u
    u3 = u2 * u
    h0 = 1.0 - 10.0 * u3 + 15.0 * u3 * u - 6.0 * u3 * u2
    h1 = u - 6.0 * u3 + 8.0 * u3 * u - 3.0 * u3 * u2
    return h0, h1


def _sole_pitch(sites: FloatArray) -> FloatArray:
    """The sine of the rise of a foot's sole line, heel to extremity (its points (..., 4, 3))."""
    sole = sites[..., 3, :] - sites[..., 0, :]
    return np.asarray(sole[..., 2] / np.maximum(np.linalg.norm(sole, axis=-1), 1e-9))


def _soft_clamp(x: FloatArray, lo: FloatArray, hi: FloatArray, width: float) -> FloatArray:
    """x clamped to [lo, hi], the corners rounded over ``width`` (exactly 0 where lo = hi = 0)."""
    return np.asarray(x + _softplus(lo - x, width) - _softplus(x - hi, width))


def _slope_tilt(slope: FloatArray, pitch: FloatArray) -> FloatArray:
    """How far (the sine of the angle) to tilt a coach foot of ``pitch`` (the sine of its
    long axis's rise) onto a floor of ``slope``: by the slope where its coach's foot lies
    between level and the slope (it lies on the floor) or pitches away from the slope's side
    (a heel rising on a rise: relative to the floor), not at all where it pitches beyond the
    slope (a heel striking a rise keeps its coach's pitch; tilted by the slope as well, it
    landed dorsiflexed by the slope more than its coach)."""
    lo, hi = np.minimum(slope, 0.0), np.maximum(slope, 0.0)
    return np.asarray(slope - _soft_clamp(pitch, lo, hi, TILT_SOFTNESS))


def _approach(sites: FloatArray, ball: FloatArray, foot_x: FloatArray,
              phase: FloatArray, r_phase: FloatArray, h: FloatArray, fl: Floor) -> FloatArray:
    """The offset (..., 7) that tilts a swinging foot, about its heel, onto the slope of the
    floor it is coming down on (the sole's pitch of anchors laid through its heel, as far as
    :func:`_slope_tilt` tilts a foot on the floor), eased in over the last APPROACH of its
    swing: it lands already tilted. Zero on flat ground."""
    heading = heading_of(foot_x)
    laid = anchor_layout(np.zeros(heading.shape, dtype=np.intp), sites[..., 0, :], heading,
                          h[..., None], fl)
    sole = laid[..., 3, :] - laid[..., 0, :]
    slope = sole[..., 2] / np.maximum(np.linalg.norm(sole, axis=-1), 1e-9)
    whole = np.clip(np.mod(phase - r_phase, 1.0) / np.maximum(LAND_PHASE - r_phase, 0.05),
                    0.0, 1.0)
    ease = np.where(r_phase < 0.0, 0.0,
                    _smootherstep(np.clip((whole - 1.0 + APPROACH) / APPROACH, 0.0, 1.0)))
    lateral = np.stack([-np.sin(heading), np.cos(heading), np.zeros_like(heading)], -1)
    tilt = _slope_tilt(slope, _sole_pitch(sites))
    rot = -(ease * np.arcsin(np.clip(tilt, -1.0, 1.0)))[..., None] * lateral
    arm = sites[..., 0, :] - ball
    shift = arm - np.einsum("...ij,...j->...i", rotvec_matrices(rot), arm)
    return np.concatenate([shift, rot, np.zeros((*heading.shape, 1))], axis=-1)


def _rest_fix(x: FloatArray, deficit: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The smallest rigid fix (lift L, pitch theta) (...) of a foot's points (..., 4) at
    signed distances ``x`` ahead of its pivot, so that each rises by L + theta x to cover
    its ``deficit`` (how far it is under the floor): min L^2 + (REST_LEVER
    theta)^2, the constraints by a stiff penalty on a softplus of their violation (so the fix
    varies smoothly as points come and go), by Newton's method (the problem is convex)."""
    lam = np.zeros(deficit.shape[:-1])
    th = np.zeros(deficit.shape[:-1])
    w = REST_SOFTNESS
    for _ in range(int(REST_NEWTON)):
        r = deficit - lam[..., None] - th[..., None] * x
        sp = _softplus(r, w)
        d1 = _sigmoid(r / w)
        d2 = d1 * (1.0 - d1) / w
        k = REST_STIFFNESS * (d1 * d1 + sp * d2)
        g_l = lam - REST_STIFFNESS * np.sum(sp * d1, axis=-1)
        g_t = REST_LEVER ** 2 * th - REST_STIFFNESS * np.sum(sp * d1 * x, axis=-1)
        h_ll = 1.0 + np.sum(k, axis=-1)
        h_lt = np.sum(k * x, axis=-1)
        h_tt = REST_LEVER ** 2 + np.sum(k * x * x, axis=-1)
        det = h_ll * h_tt - h_lt * h_lt
        lam = lam - (h_tt * g_l - h_lt * g_t) / det
        th = th - (h_ll * g_t - h_lt * g_l) / det
    return lam, th


def _rest_rigid(sites: FloatArray, ball: FloatArray, pivot: FloatArray, d_s: FloatArray,
                rot_s: FloatArray, headings: FloatArray, fl: Floor, contact: BoolArray
                ) -> tuple[FloatArray, FloatArray]:
    """The rigid move (``d_s`` of the ball, rotation vector ``rot_s``) of each foot on the
    floor, turned about the image of its ``pivot`` by a pitch (and lifted by what turning
    cannot do, see :func:`_rest_fix`) so that none of its points is under the floor: on a
    bump the sole rests on the points that carry it, the foot keeps its shape (per-point
    maxima would bend it, and the legs could not follow). Two rounds (the ground is read
    again where the first one moved the points)."""
    from scipy.spatial.transform import Rotation

    fwd = np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    lateral = np.stack([-np.sin(headings), np.cos(headings), np.zeros_like(headings)], -1)
    on = contact.astype(np.float64)
    for _ in range(2):
        rs = rotvec_matrices(rot_s)
        pts = (ball + d_s)[..., None, :] + np.einsum("...ij,...kj->...ki", rs,
                                                      sites - ball[..., None, :])
        piv = ball + d_s + np.einsum("...ij,...j->...i", rs, pivot - ball)
        x = np.sum((pts - piv[..., None, :])[..., :2] * fwd[..., None, :], axis=-1)
        deficit = fl.height(pts) - pts[..., 2]
        lam, th = _rest_fix(x, deficit)
        lam, th = lam * on, th * on

        fix = rotvec_matrices(-th[..., None] * lateral)
        moved = piv + np.einsum("...ij,...j->...i", fix, ball + d_s - piv)
        moved[..., 2] += lam
        d_s = moved - ball
        both = np.einsum("...ij,...jk->...ik", fix, rs)
        rot_s = np.asarray(Rotation.from_matrix(both.reshape(-1, 3, 3)).as_rotvec()
                           ).reshape(rot_s.shape)
    return d_s, rot_s


@dataclass(frozen=True)
class Variant:
    """What a constraint (and the support mode) asks of the planned targets."""

    hold: bool = True
    """The foot on the floor is held on its anchors, at its anchored heading (constraints
    3-5); else it follows its coach horizontally, only its height is corrected (1, 2)."""
    tilt: bool = True
    """The foot on the floor is tilted to the sole's slope and rolled level on it (all but
    constraint 1, which keeps its coach's orientation)."""
    uneven: bool = False
    """The floor is a height field (constraint 5): the rigid foot rests on the points that
    carry it, turns to the slope it lands on, and the body rides over the ground."""
    phases: bool = False
    """The walk motor's support states are mandatory (5.1 E): a foot in its support state
    is on the floor from its first frame, however high its coach holds it."""


def _planned(geo: LegGeometry, pred: Prediction, sup: Supports, state: SupportState,
             iterations: int, variant: Variant) -> tuple[FloatArray, FloatArray, FloatArray,
                                                         SupportState]:
    """The correction as a plan, continuous in time by construction.

    Each foot's target is its coach foot moved rigidly. On the floor, the move keeps the
    point the foot pivots about on its anchor (heel, ball or toes' extremity, blended
    smoothly by the coach foot's pitch) and turns the foot to its anchored heading (and the
    sole's slope); in the swing, the move made at take-off fades out along a quintic over
    the swing (from the take-off's offset and rate to rest), so the foot comes down where
    and when its coach does. Every target point stays above the floor by a smooth maximum.
    The pelvis offset is planned from the targets (the drop each leg needs to reach its
    ankle's target, smoothly combined, rising through a filter), not left free per frame.
    One solve of the whole targets (again, from there, for the frames it left more than
    RETRY_RESIDUAL off): no weight switches, no guard passes. The constraints are variants
    of these targets (see :class:`Variant`)."""
    from freewalk.walking.ik import leg_fk

    times, root, root_rot, h = pred.time, pred.root, pred.local[..., 0, :, :], pred.heights
    q_coach, phase, fl = pred.q_coach, pred.cycle.phase, pred.floor
    in_support = pred.cycle.support.astype(bool)
    contact, anchors, headings = sup.contact, sup.anchors, sup.headings
    roll_from, since = sup.roll_from, sup.since
    uneven = variant.uneven
    st = leg_fk(geo, root, root_rot, q_coach, h)
    sites = st.sites  # (F, ..., 2, 4, 3)
    if not variant.hold:
        # (constraints 1 and 2: the foot's anchors are its coach's points on the floor, at
        # every frame, its heading its coach's: only the heights are corrected)
        anchors = sites.copy()
        anchors[..., 2] = fl.height(sites)
        headings = heading_of(st.foot_x)
    ankle = st.pivots[..., 4, :]  # (F, ..., 2, 3)
    hip = st.pivots[..., 0, :]
    # the pivot: heel while the coach's toes are up, then the ball, then the extremity
    # (the coach's pitch is the target's pitch on the floor: the target is the coach foot
    # tilted by the sole's slope, below)
    sole = anchors[..., 3, :] - anchors[..., 0, :]
    slope = sole[..., 2] / np.maximum(np.linalg.norm(sole, axis=-1), 1e-9)
    tilt = slope if variant.tilt else np.zeros_like(slope)
    if uneven and variant.tilt:
        # (on a height field, a heel striking a rise keeps its coach's pitch: see
        # _slope_tilt)
        tilt = _slope_tilt(slope, _sole_pitch(sites))
    untilted = slope - tilt  # (the slope the coach's pitch is read against)
    w_heel = _sigmoid((st.foot_x[..., 2] - untilted) / PIVOT_BAND)
    w_ext = (1.0 - w_heel) * _sigmoid(-(st.toe_x[..., 2] - untilted) / PIVOT_BAND)
    # (a foot that lands on its heel pivots about it alone as it lands: the logistic hands
    # over to the ball over HEEL_HOLD of its contact)
    on_heel = (1.0 - _smootherstep(np.clip(since / HEEL_HOLD, 0.0, 1.0))) * (
        st.foot_x[..., 2] > (0.0 if uneven else untilted))
    w_ext = w_ext * (1.0 - on_heel)
    w_heel = w_heel + (1.0 - w_heel) * on_heel
    # ... and, late in the support, a heel or ball its leg can no longer reach hands the
    # pivot on to the points ahead (the foot rolls onto them), smoothly with the distance
    to_site = np.stack([geo.heel_site, geo.toe], axis=-2)  # (2, 2, 3) from the ankle
    leg = (np.linalg.norm(geo.knee, axis=-1) + np.linalg.norm(geo.ankle, axis=-1))[:, None]
    reach_p = (leg + np.linalg.norm(to_site, axis=-1)) * h[..., None, None]
    far = np.linalg.norm(anchors[..., [0, 2], :] - hip[..., None, :], axis=-1) / reach_p
    late = _smootherstep(np.clip((phase - 0.3) / 0.1, 0.0, 1.0))[..., None]
    keep = 1.0 - late * _smootherstep(np.clip((far - LET_GO) / LET_GO_BAND, 0.0, 1.0))
    w_ball = 1.0 - w_heel - w_ext
    w_ball, w_heel = w_ball + w_heel * (1.0 - keep[..., 0]), w_heel * keep[..., 0]
    w_ext, w_ball = w_ext + w_ball * (1.0 - keep[..., 1]), w_ball * keep[..., 1]
    wp = np.stack([w_heel, w_ball, w_ext], axis=-1)[..., None]  # (F, ..., 2, 3, 1)
    piv = sites[..., [0, 2, 3], :]
    gap = piv[..., 2] - fl.height(piv)
    held = anchors[..., [0, 2, 3], :].copy()
    # (a landed point comes down from the swing's clearance over LAND_EASE, held in place)
    # (not the first contact of a walk: that one has no swing before it)
    prev_c = np.concatenate([state.contact[None], contact[:-1]], axis=0)
    swung = state.swung[None] | np.logical_or.accumulate(prev_c & ~contact, axis=0)
    down = np.where(swung, SWING_LIFT, 0.0) * (
        1.0 - _smootherstep(np.clip(since / LAND_EASE, 0.0, 1.0)))
    # (measured from the floor: on a height field an anchor may stand above it, where the
    # rigid sole rests on other points)
    raised = anchors[..., [0, 2, 3], 2] - fl.height(anchors[..., [0, 2, 3], :])
    above = _smooth_max(gap, down[..., None] - raised,
                        LAND_SOFTNESS * down[..., None] / SWING_LIFT)
    if not variant.phases:
        # (a mandatory support range puts the foot on the floor at once, in every frame)
        held[..., 2] += _softplus(above, HOVER_SOFTNESS)
    c = np.sum(wp * piv, axis=-2)
    a = np.sum(wp * held, axis=-2)
    # turned to the anchored heading, and tilted to the sole's slope
    coach_heading = np.arctan2(st.foot_x[..., 1], st.foot_x[..., 0])
    turn = np.angle(np.exp(1j * (headings - coach_heading)))
    lateral = np.stack([-np.sin(headings), np.cos(headings), np.zeros_like(headings)], -1)
    rot_s = turn[..., None] * np.array([0.0, 0.0, 1.0]) - np.arcsin(
        np.clip(tilt, -1.0, 1.0))[..., None] * lateral
    ball = sites[..., 2, :]
    # a coach foot sunk into the floor is turned towards lying flat about its pivot (as far
    # as the floor requires to bring its ankle down by FLATTEN of the pivot's lift, never past
    # flat), rather than lifted whole: the ankle turns, the leg keeps its coach's bend
    coach_sole = sites[..., 3, :] - sites[..., 0, :]
    to_flat = np.arcsin(np.clip(coach_sole[..., 2] / np.maximum(
        np.linalg.norm(coach_sole, axis=-1), 1e-9), -1.0, 1.0)) - np.arcsin(
        np.clip(untilted, -1.0, 1.0))
    rs0 = rotvec_matrices(rot_s)
    ank0 = a + np.einsum("...ij,...j->...i", rs0, ankle - c)
    rate_z = np.cross(lateral, ank0 - a)[..., 2]
    # (and never further than the leg is shortened: a leg stretched to its anchor keeps its
    # ankle up)
    short = np.linalg.norm(ankle - hip, axis=-1) - np.linalg.norm(ank0 - hip, axis=-1)
    up = np.sum(wp[..., 0] * anchors[..., [0, 2, 3], 2], axis=-1) - c[..., 2]
    # (less the pelvis's expected rise: the mean of the feet's lifts)
    # (over both feet, on the floor or not: a foot leaving the floor is still that deep)
    short = short - FLATTEN_PELVIS * np.mean(_softplus(up, FLATTEN_SOFTNESS), axis=-1)[..., None]
    lift = _softplus(-_smooth_max(-up, -short, FLATTEN_SOFTNESS),
                     FLATTEN_SOFTNESS)
    want = -FLATTEN * lift * rate_z / (rate_z * rate_z + FLATTEN_RATE ** 2) * (
        1.0 - w_heel) ** 2
    # (bent smoothly to flat, and smoothly to nothing where the coach's foot is already past
    # flat: a hard stop there would jerk the ankle twice in every support, as the coach's
    # foot pitch crosses flat)
    safe = np.where(np.abs(want) > 1e-9, want, 1e-9)
    beta = want * _unit_clamp(to_flat / safe, FLATTEN_CLAMP)
    # (eased in over LAND_EASE of a contact, as the landed foot comes down)
    beta = _saturate(beta, np.full(beta.shape, FLATTEN_MAX)) * _smootherstep(
        np.clip(since / LAND_EASE, 0.0, 1.0)) * contact
    rot_s = rot_s + beta[..., None] * lateral
    if SHANK_FOLLOW != 0.0:
        # a foot on the floor pitches with a share of its shank's expected turn from the
        # coach's (a two-link leg from the hip, raised as the pelvis is expected to be, to
        # the ankle's target), so that its ankle keeps nearer its coach's angle
        rise_p = FLATTEN_PELVIS * np.mean(_softplus(up, FLATTEN_SOFTNESS), axis=-1)[..., None]
        hip_t = hip.copy()
        hip_t[..., 2] += rise_p
        l1 = np.linalg.norm(geo.knee, axis=-1) * h[..., None]
        l2 = np.linalg.norm(geo.ankle, axis=-1) * h[..., None]
        fwd = np.stack([np.cos(headings), np.sin(headings)], axis=-1)

        def shank(hp: FloatArray, ak: FloatArray) -> FloatArray:
            v = ak - hp
            x = np.sum(v[..., :2] * fwd, axis=-1)
            z = v[..., 2]
            d = np.maximum(np.hypot(x, z), 1e-6)
            alpha = np.arccos(np.clip((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0))
            th = np.arctan2(x, -z) + alpha  # the thigh's angle forward of down
            kx, kz = l1 * np.sin(th), -l1 * np.cos(th)
            return np.asarray(np.arctan2(x - kx, -(z - kz)))

        turn_s = shank(hip_t, ank0) - shank(hip, ankle)
        # (on bent knees only: near straight, the two-link estimate is ill-conditioned)
        # (eased in over LAND_EASE of a contact, as the flattening)
        bent = _smootherstep(np.clip((q_coach[..., 3] - SHANK_KNEE) / SHANK_KNEE, 0.0, 1.0)) * (
            _smootherstep(np.clip(since / LAND_EASE, 0.0, 1.0)) * contact)
        rot_s = rot_s - (SHANK_FOLLOW * bent * turn_s)[..., None] * lateral
    # a leg that runs out of length late in the support rolls its foot further onto its
    # toes: a pitch about the pivot that brings the ankle back within STRETCH of the leg
    full = (np.linalg.norm(geo.knee, axis=-1) + np.linalg.norm(geo.ankle, axis=-1)) * h[
        ..., None]
    rs = rotvec_matrices(rot_s)
    ank = a + np.einsum("...ij,...j->...i", rs, ankle - c)
    # (from the hip raised as the pelvis is expected to be where the floor stands above the
    # coach's feet: the trailing foot rolls onto its toes so that the body can ride up)
    hip_up = hip.copy()
    if uneven:
        sunk = _clearance(sites, fl.height(sites), np.zeros(contact.shape))
        hip_up[..., 2] += RIDE * np.mean(sunk, axis=-1)[..., None]
    arm = ank - hip_up
    dist = np.linalg.norm(arm, axis=-1)
    rate_b = np.sum(arm / dist[..., None] * np.cross(lateral, ank - a), axis=-1)
    excess = _softplus(dist - _smooth_max(STRETCH * full, np.linalg.norm(ankle - hip, axis=-1),
                                          0.002), STRETCH_SOFTNESS)
    pitch_more = np.clip(excess / np.maximum(-rate_b, 0.02 * full), 0.0, 0.6) * (
        1.0 - w_heel) ** 2
    # (about the ball of the foot, the toes' extremity staying on the floor by the toe joint,
    # or about the extremity once the foot has rolled onto it)
    ball_t = a + np.einsum("...ij,...j->...i", rs, ball - c)
    tip_t = a + np.einsum("...ij,...j->...i", rs, sites[..., 3, :] - c)
    share = (w_ext / np.maximum(w_ball + w_ext, 1e-9))[..., None]
    about = ball_t + share * (tip_t - ball_t)
    more = rotvec_matrices(pitch_more[..., None] * lateral)
    d_s = about + np.einsum("...ij,...j->...i", more, ball_t - about) - ball
    rot_s = rot_s + pitch_more[..., None] * lateral
    # the roll: the coach's at landing, eased to the floor's across the foot
    centre = 0.5 * (anchors[..., 0, :2] + anchors[..., 3, :2])
    across = 0.5 * (fl.height(centre + ROLL_SPAN * lateral[..., :2])
                    - fl.height(centre - ROLL_SPAN * lateral[..., :2])) / ROLL_SPAN
    roll_s = across / np.sqrt(1.0 + across * across) + roll_from
    roll_s = roll_s + ROLL_KEEP * (st.foot_y[..., 2] - roll_s)
    if not variant.tilt:
        roll_s = st.foot_y[..., 2]  # (constraint 1: the coach's roll)
    # on uneven ground the rigid foot is turned about its pivot (and lifted where turning
    # cannot do it) until no point is under the floor: it rests on the points that carry it
    if variant.phases:
        # (a mandatory support range: the foot in its support state stands on the floor, its
        # lowest point on it, however its coach holds it: a foot its leg rolls or turns
        # about a pivot between its points is set down on them)
        pts_s = (ball + d_s)[..., None, :] + np.einsum(
            "...ij,...kj->...ki", rotvec_matrices(rot_s), sites - ball[..., None, :])
        low = np.min(pts_s[..., 2] - fl.height(pts_s), axis=-1)
        d_s = d_s.copy()
        d_s[..., 2] -= np.where(contact, np.maximum(low, 0.0), 0.0)
    if uneven:
        d_s, rot_s = _rest_rigid(sites, ball, c, d_s, rot_s, headings, fl, contact)
    off_s = np.concatenate([d_s, rot_s, (roll_s - st.foot_y[..., 2])[..., None]], axis=-1)
    # the offset's rate per cycle at each frame in contact (from the frame before)
    prev_off = np.concatenate([state.last_offset[None], off_s[:-1]], axis=0)
    prev_phase = np.concatenate([state.last_phase[None], phase[:-1]], axis=0)
    prev_contact = np.concatenate([state.contact[None], contact[:-1]], axis=0)
    dphi = np.mod(phase - prev_phase, 1.0)
    ok = prev_contact & contact & (dphi > 1e-6) & (dphi < 0.2)
    rate = np.where(ok[..., None], (off_s - prev_off) / np.where(ok, dphi, 1.0)[..., None],
                    0.0)
    # released: from the last frame in contact
    k_last = last_index(contact, -1)
    seen = k_last >= 0
    pick = np.maximum(k_last, 0)
    r_off = np.where(seen[..., None], np.take_along_axis(off_s, pick[..., None], axis=0),
                     state.release_offset[None])
    r_rate = np.where(seen[..., None], np.take_along_axis(rate, pick[..., None], axis=0),
                      state.release_rate[None])
    r_phase = np.where(seen, np.take_along_axis(phase, pick, axis=0), state.release_phase[None])
    span = np.maximum(RELEASE_SPAN * (LAND_PHASE - r_phase), MIN_RELEASE)
    u = np.clip(np.mod(phase - r_phase, 1.0) / span, 0.0, 1.0)
    u = np.where(r_phase < 0.0, 1.0, u)
    h0, h1 = _hermite(u)
    # (and leaves at the rate it had: a short-lived term of the take-off's rate, so that a
    # held point does not start at the coach's speed)
    # (its rate fades smoothly over RATE_SPAN of a cycle, so that the foot gathers its
    # coach's speed over that time, as the take-off's offset fades)
    ur = np.clip(u * span / RATE_SPAN, 0.0, 1.0)
    gone = RATE_SPAN * (ur - ur ** 4 * (2.5 + ur * (ur - 3.0)))  # the integral of 1 - s(ur)
    off_w = h0[..., None] * (r_off + gone[..., None] * r_rate)
    # (coming in to land on a slope, the foot takes on the slope it will land on, turned
    # about its heel, as it does on the floor: the landing does not tilt it in one frame)
    if uneven:
        off_w = off_w + _approach(sites, ball, st.foot_x, phase, r_phase, h, fl)
    off = np.where(contact[..., None], off_s, off_w)
    # the targets: the coach foot moved by the offset (about its ball in the swing, about the
    # pivot on the floor: the same move)
    rot = rotvec_matrices(off[..., 3:6])
    base = ball + off[..., :3]
    pts = base[..., None, :] + np.einsum("...ij,...kj->...ki", rot, sites - ball[..., None, :])
    # released: a foot leaving the floor is lifted to clear it by SWING_LIFT over LIFT_SPAN
    # of its release (before the rate it left with has faded)
    lam_z = _smootherstep(np.clip(u / LIFT_SPAN, 0.0, 1.0))
    # (no contact yet: the coach, cleared only while the walk motor swings the leg)
    never = ~seen & (state.release_phase[None] < 0.0) & in_support
    ankle_t = base + np.einsum("...ij,...j->...i", rot, ankle - ball)
    heading_c = np.arctan2(st.foot_x[..., 1], st.foot_x[..., 0]) + off[..., 5]
    ground = fl.height(pts)
    # (a foot on the floor rests on it: a sharper maximum)
    soft_floor = np.where(contact, HOVER_SOFTNESS, FLOOR_SOFTNESS)[..., None]
    clear = np.where(contact | never, 0.0, SWING_LIFT * lam_z)
    # (toes lower than that are lifted first by turning the foot up about its heel, as an
    # ankle dorsiflexing, then the whole foot by what its lowest point still needs: a
    # smooth maximum over its points, so the foot keeps its shape)
    swinging = ~(contact | never)
    toes_up = np.where(swinging, _clearance(pts[..., 2:, :], ground[..., 2:], clear), 0.0)
    # (about the point under the heel at the toes' height: the toes rise straight up, not
    # forward, when the foot is steep, as it leaves the floor)
    heel_p = pts[..., 0, :].copy()
    heel_p[..., 2] = np.minimum(heel_p[..., 2], pts[..., 2:, 2].min(axis=-1))
    arm_t = np.maximum(np.linalg.norm((pts[..., 3, :] - heel_p)[..., :2], axis=-1), 1e-3)
    tilt = rotvec_matrices(-np.clip(toes_up / arm_t, 0.0, TOES_UP_MAX)[..., None]
                      * np.stack([-np.sin(heading_c), np.cos(heading_c),
                                  np.zeros_like(heading_c)], axis=-1))
    pts = heel_p[..., None, :] + np.einsum("...ij,...kj->...ki", tilt,
                                           pts - heel_p[..., None, :])
    ankle_t = heel_p + np.einsum("...ij,...j->...i", tilt, ankle_t - heel_p)
    ground = fl.height(pts)
    raise_by = np.where(swinging, _clearance(pts, ground, clear), 0.0)
    pts[..., 2] += raise_by[..., None]
    pts[..., 2] = ground + _softplus(pts[..., 2] - ground, soft_floor)
    ankle_t[..., 2] += raise_by
    # the pelvis: lowered by what the legs need to reach their ankles' targets
    # (the leg may be as straight as its coach's: a coach walking on nearly straight knees
    # keeps them)
    reach = _smooth_max(REACH * full, np.linalg.norm(ankle - hip, axis=-1), 0.002)
    flat = np.linalg.norm((ankle_t - hip)[..., :2], axis=-1)
    rise = np.sqrt(np.maximum(reach * reach - flat * flat, (0.3 * reach) ** 2))
    need = hip[..., 2] - (ankle_t[..., 2] + rise)  # (F, ..., 2)
    # ... and otherwise raised or lowered with the feet (the mean of the ankles' vertical
    # moves), so that the legs keep their coach's bend
    # (a preference, so followed through a critically damped low-pass filter: it never
    # shakes the upper body)
    # (on a height field, the higher of the two: the pelvis rises with a foot stepping up,
    # the other leg's foot rolls onto its toes to let it, see RIDE)
    move = ankle_t[..., 2] - ankle[..., 2]
    moves = (_smooth_max(move[..., 0], move[..., 1], PREFER_HIGH_SOFTNESS) if uneven
             else np.mean(move, axis=-1))
    prefer, dz_filter = _lowpass(-PREFER * moves, times, state.dz_filter, state.last_time,
                                 DZ_TIME)

    soft = _smooth_max(_smooth_max(need[..., 0], need[..., 1], DZ_SOFTNESS), prefer,
                       DZ_PREFER_SOFTNESS)
    limit = DZ_LIMIT * LEG_FRACTION * h
    dz = -_saturate(soft, limit)
    # (the pelvis rises through a filter, never above what the legs allow: released by a
    # leg that takes off, it rises over DZ_RISE_TIME instead of within a few frames)
    dz, dz_rise = _lowpass(dz, times, state.dz_rise, state.last_time, DZ_RISE_TIME,
                           below=True)
    # a swinging foot follows the pelvis offset in mid-swing (its leg keeps its coach's
    # bend), not at take-off or landing, and never below the floor
    whole = np.clip(np.mod(phase - r_phase, 1.0) / np.maximum(LAND_PHASE - r_phase, 0.05),
                    0.0, 1.0)
    follow = np.where(contact | (r_phase < 0.0), 0.0,
                      _smootherstep(np.clip(whole / FOLLOW_SPAN, 0.0, 1.0)))
    swing_lift = follow * dz[..., None]
    if uneven:
        # (less what the clearance already lifted it by: a foot lifted over a bump does not
        # rise again with the pelvis, the pelvis rises to spare its leg)
        swing_lift = swing_lift - raise_by
    # ... and a foot that lands so lifted comes down onto its anchor over LAND_EASE (held
    # in place): the lift of its last frame in the swing, fading
    k_swing = last_index(~contact, -1)
    landed_lift = np.where(k_swing >= 0,
                           np.take_along_axis(swing_lift, np.maximum(k_swing, 0), axis=0),
                           state.swing_lift[None])
    ease = 1.0 - _smootherstep(np.clip(since / LAND_EASE, 0.0, 1.0))
    if variant.phases:
        ease = np.zeros_like(ease)  # (a mandatory support range: on the floor at once)
    lifted = np.where(contact, np.maximum(landed_lift, 0.0) * ease, swing_lift)
    pts[..., 2] += lifted[..., None]
    # (lowered with the pelvis, a swinging foot still clears the floor)
    pts[..., 2] += np.where(contact | never, 0.0, _clearance(pts, ground, clear))[..., None]
    pts[..., 2] = ground + _softplus(pts[..., 2] - ground, soft_floor)
    zero = np.zeros(contact.shape)
    heading_now = np.arctan2(st.foot_x[..., 1], st.foot_x[..., 0]) + off[..., 5]
    lat = np.stack([-np.sin(heading_now), np.cos(heading_now), zero], axis=-1)
    ones = np.ones(contact.shape)
    # (the point a foot on the floor pivots about counts most where not all can be met)
    point_w = np.ones(pts.shape[:-1])
    point_w[..., [0, 2, 3]] += PIVOT_WEIGHT * wp[..., 0] * contact[..., None]
    tasks = Tasks(point=pts, point_w=point_w, height=ground,
                  height_w=np.zeros(pts.shape[:-1]), pitch=zero, pitch_w=zero, lateral=lat,
                  yaw_w=zero, toe_yaw=zero, roll=st.foot_y[..., 2] + off[..., 6], roll_w=ones)
    sol = solve(geo, root, root_rot, h, q_coach, tasks, ones, None, iterations=iterations,
                allow_pelvis=False, dz_start=dz)
    q_sol = sol.q
    residual = _contact_miss(geo, root, root_rot, h, q_sol, dz, pts, contact)
    # a frame whose feet on the floor the solve left further than RETRY_RESIDUAL from their
    # targets (the trust region can take more iterations than the budget, where a pivot
    # hands over) is solved again from there, RETRY_ITERATIONS more: a tolerance on top of
    # the fixed count, frame by frame (so a stepped walker does the same)
    rows = np.flatnonzero(residual.ravel() > RETRY_RESIDUAL)
    if rows.size:
        again = solve(geo, _rows(root, rows, 1), _rows(root_rot, rows, 2),
                      _rows(np.broadcast_to(h, residual.shape), rows, 0),
                      _rows(q_coach, rows, 2),
                      Tasks(*(_rows(np.asarray(getattr(tasks, f)), rows, TASK_TRAILING[f])
                              for f in TASK_FIELDS)),
                      _rows(ones, rows, 1), _rows(q_sol, rows, 2),
                      iterations=RETRY_ITERATIONS, allow_pelvis=False,
                      dz_start=_rows(dz, rows, 0))
        q_sol = q_sol.copy()
        _put(q_sol, rows, again.q, 2)
        residual = _contact_miss(geo, root, root_rot, h, q_sol, dz, pts, contact)
    new = replace(state, swing_lift=np.where(contact[-1], landed_lift[-1], swing_lift[-1]),
                  dz_filter=dz_filter, dz_rise=dz_rise,
                  last_time=np.asarray(times[-1], dtype=float), swung=swung[-1],
                  last_offset=off_s[-1], last_phase=phase[-1], release_offset=r_off[-1],
                  release_rate=r_rate[-1], release_phase=r_phase[-1], last_q=q_sol[-1])
    return q_sol, dz, np.asarray(residual), new
