"""Prediction's supports and the correction (4.3, 5.1 E, 5.2): feet that stay planted.

Support requests (5.1 E). A support point of a foot (heel, base, toe, extremity) raises a
request when the coach puts it under the floor; its priority is the depth (the divergence).
Only the points the coach's own foot puts lowest request (those within ``LIFT`` of its deepest
point): a heel the coach raises, or toes its toe joint lifts, are not pulled back down when the
whole coach foot sinks. A foot is *in contact* from its first request until all its points are
back above the floor (by a small hysteresis). When a contact starts, the foot is
*anchored*: the four points of a flat foot are laid on the floor, turned to the foot's
heading, through the point that touched first. While the contact lasts, every requested
point is held at its anchor, so the foot rolls heel - base - toe - extremity over fixed
points and never slides. Optionally (``phases``) the contact follows the walk motor's support
state instead (the paper's "mandatory cycle range").

Constraints (4.3), selectable 0-5:

0. none: the coach legs are the legs;
1. the requested points stay at the floor's height;
2. as 1, and the support base (a foot flat on the floor) lies flat on it;
3. the requested points stay fixed in the world (no sliding), and the foot does not spin
   about them (its heading is held while it bears weight, also on a single point): the
   default;
4. as 3, and the foot's whole orientation is fixed (flat when on its base);
5. as 3 on a world floor given as a height field, the base conforming to it (its pitch is
   that of the line the rigid sole rests on).

The correction (:mod:`freewalk.ik`) moves the legs of the feet in contact; after a contact
ends the leg eases back to its coach over a part (``RELEASE_FRACTION``) of the swing.
Everything is vectorized:
a chunk of frames of one walker (a clip) or one frame of many walkers (a crowd step) runs the
same code, with the state carried between chunks in :class:`SupportState`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .checks import BoolArray, FloatArray, IntArray
from .floor import FlatFloor, Floor
from .ik import N_DOF, LegGeometry, Tasks, solve
from .skeleton import FOOT_LENGTH

LIFT = 0.006
"""A point within this height of the floor is held horizontally (it lands and lifts off
vertically), metres."""
GUARD_PASSES = 3
"""Passes of the no-penetration guard after the main correction."""
SWING_TRIGGER = 0.008
SWING_CLEARANCE = 0.012
"""A point of a swinging foot lower than SWING_TRIGGER above the floor is raised to
SWING_CLEARANCE (metres): the foot clears the ground, bumps included."""
LANDING_PHASE = 0.05
"""The last part of the cycle before a foot lands, where a foot held clear of the floor is
lifted straight up (see :func:`_finish`)."""
LANDING_DEPTH = 0.005
"""... unless its coach is this far under the floor or more (metres): a foot coming down on a
bump is lifted over it as before."""
EARLY_CONTACT = 0.0
RELEASE_MARGIN = 0.0
ROLL_SPAN = 0.04
"""Half the width over which the roll of a foot on the floor follows its slope, metres."""
ROLL_EASE = 0.15
"""Seconds over which a landed foot is rolled level on the floor (see :func:`correct`)."""
TOE_YAW_RISE = 0.05
"""Height of the coach's heel above its toe (metres) at which a foot on its toes holds the
heading of its toe segment (see :func:`_tasks`)."""
SMOOTHING = 0.025
"""Standard deviation (seconds) of the Gaussian that smooths a clip's correction over time."""
SMOOTHING_ITERATIONS = 2
SMOOTHING_TOLERANCE = 0.0005
"""A smoothed frame whose constraint error grows by more than this (metres) is not kept."""
REACH_MARGIN = 0.94
"""A point further from the hip than this fraction of the leg's full reach is out of reach."""
"""A contact ends at the latest this fraction of a cycle after the support state."""
"""A contact may start this fraction of a cycle before the leg's support state begins."""
RELEASE_FRACTION = 0.35
"""Part of the swing (balance) duration over which a leg that leaves the floor eases back to
its coach: long enough not to whip the foot forward, short enough to land where the coach
lands."""
HYSTERESIS = 0.002
"""A contact ends when every point of the foot is this far above the floor, metres."""
LAYOUT = np.array([-FOOT_LENGTH / 4.0, 0.0, FOOT_LENGTH / 2.0, 3.0 * FOOT_LENGTH / 4.0])
"""x of heel, base, toe and extremity along a flat foot (fractions of H; y = 0)."""
SUPPORT_NAMES = ("none", "heel", "base", "toe", "extremity")
SUPPORT_MODES = ("requests", "phases")
"""What puts a foot on the floor (5.1 E): support requests, or the walk motor's mandatory
support and balance ranges (``phases``)."""


@dataclass(frozen=True)
class SupportState:
    """What the support analysis carries from one chunk of frames to the next, (..., 2)."""

    contact: BoolArray
    anchors: FloatArray
    """(..., 2, 4, 3) anchor points of each foot's four support points."""
    heading: FloatArray
    """(..., 2) anchored heading (yaw) of each foot, radians."""
    release_q: FloatArray
    """(..., 2, 7) correction (q - q_coach) when the last contact ended, radians."""
    release_time: FloatArray
    """(..., 2) time when the last contact ended, seconds."""
    last_q: FloatArray
    """(..., 2, 7) the corrected legs of the last frame (for the high-divergence mode)."""
    blocked: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) a foot that took off out of reach waits for its next support state."""
    in_support: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the walk motor's support state of the last frame."""
    start_time: FloatArray = field(default_factory=lambda: np.full(2, -np.inf))
    """(..., 2) time when the current (or last) contact began, seconds."""

    @staticmethod
    def empty(batch: tuple[int, ...]) -> SupportState:
        return SupportState(
            contact=np.zeros((*batch, 2), dtype=bool),
            anchors=np.zeros((*batch, 2, 4, 3)),
            heading=np.zeros((*batch, 2)),
            release_q=np.zeros((*batch, 2, N_DOF)),
            release_time=np.full((*batch, 2), -np.inf),
            last_q=np.full((*batch, 2, N_DOF), np.nan),
            blocked=np.zeros((*batch, 2), dtype=bool),
            in_support=np.ones((*batch, 2), dtype=bool),
            start_time=np.full((*batch, 2), -np.inf),
        )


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


def _heading(foot_x: FloatArray) -> FloatArray:
    return np.asarray(np.arctan2(foot_x[..., 1], foot_x[..., 0]))


def _anchor_layout(first: IntArray, point: FloatArray, heading: FloatArray, height: FloatArray,
                   floor: Floor) -> FloatArray:
    """The four anchor points (..., 4, 3) of a flat foot through ``point`` (..., 3), where
    ``first`` (...) is the support point that touched first."""
    lay = LAYOUT * np.asarray(height)[..., None]  # (..., 4)
    rel = lay - np.take_along_axis(lay, first[..., None], axis=-1)  # (..., 4)
    c, s = np.cos(heading)[..., None], np.sin(heading)[..., None]
    xy = point[..., None, :2] + np.stack([c * rel, s * rel], axis=-1)
    z = _rest_on(rel, floor.height(xy))
    # On a slope the rigid sole keeps its length: its points come closer horizontally by the
    # cosine of the sole's pitch. One refinement lays them again at those distances.
    span = rel[..., -1] - rel[..., 0]
    slope = (z[..., -1] - z[..., 0]) / np.where(np.abs(span) > 1e-9, span, 1.0)
    rel = rel / np.sqrt(1.0 + slope * slope)[..., None]
    xy = point[..., None, :2] + np.stack([c * rel, s * rel], axis=-1)
    z = _rest_on(rel, floor.height(xy))
    return np.concatenate([xy, z[..., None]], axis=-1)


def _rest_on(x: FloatArray, ground: FloatArray) -> FloatArray:
    """Heights (..., 4) of a rigid foot's points (along-foot positions ``x``) resting on
    uneven ground: the lowest straight line that no ground point rises above (the foot rocks
    onto the two points that carry it). On flat ground this is the ground itself."""
    best = np.full(ground.shape, np.inf)
    best_sum = np.full(ground.shape[:-1], np.inf)
    for i in range(4):
        for j in range(i + 1, 4):
            xi, xj = x[..., i : i + 1], x[..., j : j + 1]
            zi, zj = ground[..., i : i + 1], ground[..., j : j + 1]
            slope = (zj - zi) / np.where(np.abs(xj - xi) > 1e-9, xj - xi, 1.0)
            line = zi + slope * (x - xi)
            ok = (line >= ground - 1e-9).all(axis=-1) & (line.sum(axis=-1) < best_sum)
            best = np.where(ok[..., None], line, best)
            best_sum = np.where(ok, line.sum(axis=-1), best_sum)
    return np.asarray(np.where(np.isfinite(best), best, ground))


def _last_index(flags: BoolArray, initial: int) -> IntArray:
    """Running index of the last frame (axis 0) where ``flags`` held; ``initial`` before."""
    idx = np.arange(flags.shape[0]).reshape((-1,) + (1,) * (flags.ndim - 1))
    marks = np.where(flags, idx, initial)
    return np.asarray(np.maximum.accumulate(marks, axis=0))


def correct(
    geo: LegGeometry,
    times: FloatArray,
    root: FloatArray,
    root_rot: FloatArray,
    height: FloatArray,
    q_coach: FloatArray,
    sites: FloatArray,
    foot_x: FloatArray,
    in_support: BoolArray,
    state: SupportState,
    constraint: int,
    floor: Floor | None = None,
    phases: bool = False,
    iterations: int = 6,
    phase: FloatArray | None = None,
    stance: FloatArray | None = None,
    swing_time: FloatArray | None = None,
    foot_y: FloatArray | None = None,
) -> Correction:
    """Supports and correction for a chunk of frames (axis 0) of a batch (axes 1..).

    ``root``/``root_rot`` are the predicted pelvis, ``q_coach`` (F, ..., 2, 7) the coach legs
    (radians), ``sites`` (F, ..., 2, 4, 3) and ``foot_x`` (F, ..., 2, 3) their support points
    and foot axes, ``in_support`` (F, ..., 2) the walk motor's support states, ``foot_y``
    (F, ..., 2, 3) the coach feet's transverse axes (their roll; level if not given)."""
    fl = floor if floor is not None else FlatFloor()
    if phase is None:
        phase = np.where(in_support, 0.0, 0.5)
    if stance is None:
        stance = np.full(in_support.shape[:-1], 0.6)
    h = np.broadcast_to(np.asarray(height, dtype=np.float64), root.shape[:-1])
    ground = fl.height(sites)  # (F, ..., 2, 4)
    depth = ground - sites[..., 2]
    if phases:
        on = in_support
        off = ~in_support
    else:
        # A contact may begin while the leg is in its support state, or just before it (an
        # early heel strike); in mid-swing a point under the floor only gets lifted (below).
        near = depth > -LIFT
        early = phase > 1.0 - EARLY_CONTACT  # only the heel or the base may land early
        on = ((near & in_support[..., None]).any(axis=-1)
              | ((near[..., :2]).any(axis=-1) & early))
        # ... and a contact ends when the foot lifts off, or at the latest a little after the
        # leg's support state is over (so a coach that drags its toe still swings)
        late = ~in_support & (phase - stance[..., None] > RELEASE_MARGIN) & ~early
        off = (depth < -(LIFT + HYSTERESIS)).all(axis=-1) | late
    contact, start, anchors, headings = _contacts(on, off, state, depth, sites, foot_x, h, fl)
    if not phases and constraint != 0:
        # A foot its leg can no longer reach late in the support (a stride longer than the
        # legs) takes off there, and no new contact starts before its next support state.
        lost = late_unreachable(geo, root, root_rot, h, anchors, contact, phase)
        held = depth > -LIFT
        cut = (held & ~lost).sum(axis=-1) == 0
        cut &= (held & lost).any(axis=-1)
        if cut.any() or state.blocked.any():
            begins = in_support & ~np.concatenate([state.in_support[None], in_support[:-1]])
            last_cut = _last_index(cut, np.where(state.blocked, -1, -3)[None].astype(int)[0])
            last_begin = _last_index(begins, -2)
            blocked = last_cut > last_begin
            contact, start, anchors, headings = _contacts(
                on & ~blocked, off | cut, state, depth, sites, foot_x, h, fl)
            lost = late_unreachable(geo, root, root_rot, h, anchors, contact, phase)
        else:
            blocked = np.zeros_like(contact)
    else:
        blocked = np.zeros_like(contact)

    # Which points are requested now (their priority: the depth). A requested point above
    # the floor is held at its anchor horizontally and follows its coach down or up.
    # With ``phases`` (a mandatory support range), a foot in its support state is on the
    # floor however high its coach holds it: the coach foot is lowered onto the floor.
    lowered = np.maximum(-depth.max(axis=-1, keepdims=True), 0.0) if phases else 0.0
    requested = (depth + lowered > -LIFT) & contact[..., None]
    # ... and only the points the coach's own foot puts lowest: a point the coach lifts by
    # more than LIFT above its foot's deepest point (a heel rising, toes raised by the toe
    # joint) is not pulled down, however deep the whole coach foot sinks
    requested &= depth > depth.max(axis=-1, keepdims=True) - LIFT
    if not phases and constraint != 0:
        # points out of reach late in the support let go (the foot rolls onto the others)
        requested &= ~lost
    hover = np.maximum(-depth - lowered, 0.0)
    flat = requested[..., 1] | (requested[..., 0] & requested[..., 2:].any(axis=-1))
    deepest = 1 + np.argmax(np.where(requested, depth, -np.inf), axis=-1)
    support = np.where(contact, np.where(flat, 2, deepest), 0)  # a flat foot is on its base

    laid = anchors  # the anchors on the floor, carried to the next chunk
    anchors = anchors.copy()
    anchors[..., 2] += hover
    # A foot lands with its coach's roll and is rolled level on the floor over ROLL_EASE
    # seconds of contact (at once it would snap the ankle by up to 13 deg).
    tb = np.broadcast_to(times.reshape((-1,) + (1,) * (contact.ndim - 1)), contact.shape)
    k_start = _last_index(start, -1)
    t_start = np.where(k_start >= 0, np.take_along_axis(tb, np.maximum(k_start, 0), axis=0),
                       state.start_time[None])
    u_roll = np.clip((tb - t_start) / ROLL_EASE, 0.0, 1.0)
    coach_roll = foot_y[..., 2] if foot_y is not None else np.zeros(contact.shape)
    roll_from = (1.0 - u_roll * u_roll * (3.0 - 2.0 * u_roll)) * coach_roll
    tasks = _tasks(constraint, anchors, headings, requested, flat, sites, fl, hover, roll_from)
    if constraint == 0:
        q = q_coach.copy()
        dz = np.zeros(root.shape[:-1])
        residual = np.zeros(root.shape[:-1])
    else:
        q_start = None
        if np.isfinite(state.last_q).all() and q_coach.shape[0] == 1:
            # 5.2: a large divergence between the current legs and the coach starts from the
            # current legs (with the attraction towards the coach); a small one from the coach.
            diverged = np.abs(state.last_q - q_coach[0]).max(axis=(-1, -2)) > np.radians(20.0)
            q_start = np.where(diverged[..., None, None], state.last_q, q_coach[0])[None]
        active = contact.astype(np.float64)
        sol = solve(geo, root, root_rot, h, q_coach, tasks, active, q_start,
                    iterations=iterations)
        q, dz, residual = sol.q, sol.dz, sol.residual
        if q.shape[0] > 2 and times.shape[0] == q.shape[0]:
            q, dz, residual = _smooth(geo, times, root, root_rot, h, q_coach, q, dz,
                                      residual, tasks, active)
    if swing_time is None:
        swing_time = np.full(root.shape[:-1], 0.4)
    out = _finish(geo, times, root, root_rot, h, q_coach, q, dz, residual, contact, support,
                  laid, headings, requested, flat, sites, fl, state, constraint, hover,
                  np.broadcast_to(swing_time, root.shape[:-1]), phase, roll_from, tb)
    return replace(out, state=replace(out.state, anchors=laid[-1], blocked=blocked[-1],
                                      in_support=in_support[-1], start_time=t_start[-1]))


def _finish(geo: LegGeometry, times: FloatArray, root: FloatArray, root_rot: FloatArray,
            h: FloatArray, q_coach: FloatArray, q: FloatArray, dz: FloatArray,
            residual: FloatArray, contact: BoolArray, support: IntArray, anchors: FloatArray,
            headings: FloatArray, requested: BoolArray, flat: BoolArray, sites: FloatArray,
            fl: Floor, state: SupportState, constraint: int, hover: FloatArray,
            swing_time: FloatArray, phase: FloatArray, roll_from: FloatArray,
            tb: FloatArray) -> Correction:
    """Blend the released legs back to their coach, then lift any point still under the
    floor (a second, warm-started correction: no penetration in contact or in swing)."""
    # A leg that left the floor eases back to its coach: the correction of its last contact
    # frame fades out with a smoothstep over RELEASE_FRACTION of the swing.
    dq = np.where(contact[..., None], q - q_coach, 0.0)
    k_last = _last_index(contact, -1)
    seen = k_last >= 0
    pick = np.maximum(k_last, 0)
    rel_q = np.where(seen[..., None], np.take_along_axis(dq, pick[..., None], axis=0),
                     state.release_q[None])
    rel_t = np.where(seen, np.take_along_axis(tb, pick, axis=0), state.release_time[None])
    ease = np.clip(RELEASE_FRACTION * swing_time, 0.1, 0.6)[..., None]
    u = np.clip((tb - rel_t) / ease, 0.0, 1.0)
    w = 1.0 - u * u * (3.0 - 2.0 * u)
    q = np.where(contact[..., None], q, q_coach + w[..., None] * rel_q)
    # A foot coming in to land (t% -> 1) that is held clear of the floor is lifted straight
    # up: a height task alone lets a nearly straight leg carry the foot forward as it lifts
    # it (by 4-10 cm when the pelvis is lowered for the other leg), and the landing then
    # pulled it back onto its anchor in one frame. The horizontal hold fades in over the
    # last LANDING_PHASE of the cycle, and out where the coach's foot is under the floor.
    u_land = np.clip((phase - 1.0 + LANDING_PHASE) / LANDING_PHASE, 0.0, 1.0)
    coach_gap = sites[..., 2] - fl.height(sites)
    landing_w = ((u_land * u_land * (3.0 - 2.0 * u_land))[..., None]
                 * np.clip(1.0 + coach_gap / LANDING_DEPTH, 0.0, 1.0))
    if constraint != 0:
        pushed = np.zeros_like(requested)
        swing_under = np.zeros_like(requested)
        swing_xy = np.full((*requested.shape, 2), np.nan)
        for _ in range(GUARD_PASSES):
            after = _sites_after(geo, root, root_rot, h, q, dz)
            gap = after[..., 2] - fl.height(after)
            # a foot in contact: no point under the floor; a swinging foot: clear it by LIFT
            under = np.where(contact[..., None], gap < -0.0003, gap < SWING_TRIGGER)
            if not under.any():
                break
            # a point of a foot in contact pushed under the floor is held on it at full
            # weight; a point of a swinging foot is lifted clear, wherever it is
            pushed |= under & contact[..., None]
            # a swinging foot is lifted by its lowest point only (lifting all its points
            # would flatten the foot by swinging the knee)
            lowest = np.argmin(gap, axis=-1)
            only = np.zeros_like(under)
            np.put_along_axis(only, lowest[..., None], True, axis=-1)
            swing_under |= under & only & ~contact[..., None]
            hov = np.where(pushed, 0.0, hover)
            held = anchors.copy()
            held[..., 2] += hov
            lifted = _tasks(constraint, held, headings, requested | pushed, flat, sites, fl,
                            hov, roll_from)
            # (coming in to land: straight up, from where the first pass found it)
            new = swing_under & np.isnan(swing_xy[..., 0])
            swing_xy[new] = after[..., :2][new]
            lift_to = fl.height(after) + SWING_CLEARANCE
            clear = np.concatenate([swing_xy, lift_to[..., None]], axis=-1)
            lifted = replace(lifted,
                             point=np.where(swing_under[..., None], clear, lifted.point),
                             point_w=np.where(swing_under, landing_w, lifted.point_w),
                             height=np.where(swing_under, lift_to, lifted.height),
                             height_w=np.maximum(lifted.height_w, swing_under.astype(float)))
            active = (contact | (pushed | swing_under).any(axis=-1)).astype(np.float64)
            # only the frames (or walkers) with a point to lift are solved again
            rows = np.flatnonzero(under.any(axis=(-1, -2)).ravel())
            q, dz, new_residual = _solve_rows(geo, root, root_rot, h, q, q, dz, residual,
                                              lifted, active, rows, 4)
            residual = np.maximum(residual, new_residual)
            rel_q = np.where(contact[..., None], q - q_coach, rel_q)
    new_state = SupportState(
        contact=contact[-1],
        anchors=anchors[-1],
        heading=headings[-1],
        release_q=rel_q[-1],
        release_time=rel_t[-1],
        last_q=q[-1],
    )
    return Correction(q=q, dz=dz, contact=contact, support=support.astype(np.intp),
                      residual=residual, state=new_state)


TASK_FIELDS = ("point", "point_w", "height", "height_w", "pitch", "pitch_w", "lateral", "yaw_w",
               "toe_yaw", "roll", "roll_w")
TASK_TRAILING = {"point": 3, "point_w": 2, "height": 2, "height_w": 2, "pitch": 1,
                 "pitch_w": 1, "lateral": 2, "yaw_w": 1, "toe_yaw": 1,
                 "roll": 1, "roll_w": 1}
"""Trailing (non-batch) axes of each field of :class:`~freewalk.ik.Tasks`."""


def _smooth(geo: LegGeometry, times: FloatArray, root: FloatArray, root_rot: FloatArray,
            h: FloatArray, q_coach: FloatArray, q: FloatArray, dz: FloatArray,
            residual: FloatArray, tasks: Tasks, active: FloatArray
            ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A clip's correction (q - q_coach and the pelvis offset) low-pass filtered over its
    frames, then put back on the constraints by a short solve from there (the polish: the
    smallest change that meets the main task). Points joining or leaving the task change
    the solution within a frame; spreading that change over the neighbouring free frames
    halves most jumps between frames. A frame the smoothed start makes worse (constraint
    error up by more than SMOOTHING_TOLERANCE) keeps its own solution. Frame by frame
    stepping (the designer, crowds) has no next frames and is not smoothed."""
    from scipy.ndimage import gaussian_filter1d

    dt = float(np.median(np.diff(times)))
    if not dt > 0.0:
        return q, dz, residual
    sigma = SMOOTHING / dt
    dq = gaussian_filter1d(q - q_coach, sigma, axis=0, mode="nearest")
    dz_s = gaussian_filter1d(dz, sigma, axis=0, mode="nearest")
    sol = solve(geo, root, root_rot, h, q_coach, tasks, active, q_coach + dq,
                iterations=SMOOTHING_ITERATIONS, dz_start=dz_s)
    keep = sol.residual <= residual + SMOOTHING_TOLERANCE
    return (np.where(keep[..., None, None], sol.q, q), np.where(keep, sol.dz, dz),
            np.where(keep, sol.residual, residual))


def _solve_rows(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, h: FloatArray,
                q_coach: FloatArray, q: FloatArray, dz: FloatArray, residual: FloatArray,
                tasks: Tasks, active: FloatArray, rows: IntArray, iterations: int
                ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Solve ``tasks`` again, warm-started from ``q``, for the batch entries ``rows`` only;
    returns copies of q, dz and the residual with those entries replaced."""
    sol = solve(geo, _rows(root, rows, 1), _rows(root_rot, rows, 2), _rows(h, rows, 0),
                _rows(q_coach, rows, 2),
                Tasks(*(_rows(np.asarray(getattr(tasks, f)), rows, TASK_TRAILING[f])
                        for f in TASK_FIELDS)),
                _rows(active, rows, 1), _rows(q, rows, 2), iterations=iterations)
    q, dz, residual = q.copy(), dz.copy(), residual.copy()
    _put(q, rows, sol.q, 2)
    _put(dz, rows, sol.dz, 0)
    _put(residual, rows, sol.residual, 0)
    return q, dz, residual


def _rows(a: FloatArray, rows: IntArray, trailing: int) -> FloatArray:
    """The batch entries ``rows`` (of the flattened leading axes) of ``a``."""
    lead = a.shape[: a.ndim - trailing]
    return np.asarray(a.reshape(int(np.prod(lead)), *a.shape[a.ndim - trailing:])[rows])


def _put(a: FloatArray, rows: IntArray, values: FloatArray, trailing: int) -> None:
    """Write ``values`` into the batch entries ``rows`` of ``a`` (in place)."""
    lead = a.shape[: a.ndim - trailing]
    a.reshape(int(np.prod(lead)), *a.shape[a.ndim - trailing:])[rows] = values


def _contacts(on: BoolArray, off: BoolArray, state: SupportState, depth: FloatArray,
              sites: FloatArray, foot_x: FloatArray, h: FloatArray, fl: Floor
              ) -> tuple[BoolArray, BoolArray, FloatArray, FloatArray]:
    """Contacts from the requests (a Schmitt trigger over the frames, carried between
    chunks) and the anchors laid when each begins."""
    carried = state.contact[None]
    last_on = _last_index(on, -1)
    last_off = _last_index(off, -1)
    last_on = np.where((last_on < 0) & carried, -1, np.where(last_on < 0, -3, last_on))
    last_off = np.where((last_off < 0) & ~carried, -2, np.where(last_off < 0, -4, last_off))
    contact = last_on > last_off
    before = np.concatenate([carried, contact[:-1]], axis=0)
    start = contact & ~before
    # Anchors: laid when a contact starts, carried while it lasts.
    first = np.argmax(depth, axis=-1)  # the deepest point touched first
    point = np.take_along_axis(sites, first[..., None, None], axis=-2)[..., 0, :]
    heading = _heading(foot_x)
    new_anchor = _anchor_layout(first, point, heading, h[..., None], fl)
    k_start = _last_index(start, -1)
    use_new = k_start >= 0
    pick = np.maximum(k_start, 0)
    anchors = np.where(use_new[..., None, None],
                       np.take_along_axis(new_anchor, pick[..., None, None], axis=0),
                       state.anchors[None])
    headings = np.where(use_new, np.take_along_axis(heading, pick, axis=0), state.heading[None])
    return contact, start, anchors, headings


def _late(contact: BoolArray, phase: FloatArray) -> BoolArray:
    """Feet (..., 2) in contact past mid-support, where points may go out of reach."""
    return np.asarray(contact & (phase > 0.4) & (phase < 0.9))


def late_unreachable(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, h: FloatArray,
                     anchors: FloatArray, contact: BoolArray, phase: FloatArray) -> BoolArray:
    """Points (..., 2, 4) of feet past mid-support that their leg can no longer reach."""
    hip = root[..., None, :] + np.einsum("...ij,sj->...si", root_rot, geo.hip) * h[
        ..., None, None]
    reach = (np.linalg.norm(geo.knee, axis=-1) + np.linalg.norm(geo.ankle, axis=-1))[:, None]
    to_site = np.stack([geo.heel_site, geo.base_site, geo.toe,
                        geo.toe + geo.extremity_site], axis=-2)  # (2, 4, 3) from the ankle
    reach = (reach + np.linalg.norm(to_site, axis=-1)) * h[..., None, None]  # (..., 2, 4)
    dist = np.linalg.norm(anchors - hip[..., None, :], axis=-1)
    return np.asarray((dist > REACH_MARGIN * reach) & _late(contact, phase)[..., None])


def _sites_after(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, h: FloatArray,
                 q: FloatArray, dz: FloatArray) -> FloatArray:
    from .ik import leg_fk

    st = leg_fk(geo, root + dz[..., None] * np.array([0.0, 0.0, 1.0]), root_rot, q, h)
    return st.sites


def _tasks(constraint: int, anchors: FloatArray, headings: FloatArray, requested: BoolArray,
           flat: BoolArray, sites: FloatArray, fl: Floor, hover: FloatArray,
           roll_from: FloatArray) -> Tasks:
    """The main task of each constraint (see the module docstring). A point's weight fades
    in and out over the LIFT band above the floor, so points join and leave the task
    without a jump."""
    fade = np.clip(1.0 - hover / LIFT, 0.0, 1.0)
    req = requested * (0.05 + 0.95 * fade * fade * (3.0 - 2.0 * fade))
    zero2 = np.zeros(requested.shape[:-1])
    point_w = req if constraint >= 3 else np.zeros_like(req)
    height_w = req if constraint in (1, 2) else np.zeros_like(req)
    heights = fl.height(sites) + hover
    # foot pitch: the sole as the anchors lay it (the floor's slope along the anchored
    # heading; on uneven ground the line the rigid sole rests on)
    c, s = np.cos(headings), np.sin(headings)
    sole = anchors[..., 3, :] - anchors[..., 0, :]
    sole[..., 2] -= hover[..., 3] - hover[..., 0]
    pitch = sole[..., 2] / np.maximum(np.linalg.norm(sole, axis=-1), 1e-9)
    pitch_w = flat.astype(np.float64) if constraint in (2, 4, 5) else zero2
    lateral = np.stack([-s, c, np.zeros_like(c)], axis=-1)
    yaw_w = requested.any(axis=-1).astype(np.float64) if constraint >= 3 else zero2
    # a foot rolled onto its toes holds the heading of its toe segment, so that the
    # extremity comes down on its anchor, not beside it (the toe segment of a pitched foot
    # with any roll turns away from the foot's long axis); the held axis turns from the
    # foot's to the toe segment's as the coach's heel rises above its toe, so the foot does
    # not twist when its heel leaves the floor
    rise = np.clip((sites[..., 0, 2] - sites[..., 2, 2]) / TOE_YAW_RISE, 0.0, 1.0)
    toe_yaw = np.where(requested[..., 2:].any(axis=-1), rise * rise * (3.0 - 2.0 * rise), 0.0)
    # a foot on the floor rests on its sole: level across, or across the floor's slope
    # under it (the foot inversion, the subtalar joint, rolls it without moving its
    # points); on its heel or its toes too (a heel is round, the ball of the foot wide)
    centre = 0.5 * (anchors[..., 0, :2] + anchors[..., 3, :2])
    across = 0.5 * (fl.height(centre + ROLL_SPAN * lateral[..., :2])
                    - fl.height(centre - ROLL_SPAN * lateral[..., :2])) / ROLL_SPAN
    roll = across / np.sqrt(1.0 + across * across) + roll_from
    roll_w = requested.any(axis=-1).astype(np.float64) if constraint >= 2 else zero2
    return Tasks(point=anchors, point_w=point_w, height=heights, height_w=height_w,
                 pitch=pitch, pitch_w=pitch_w, lateral=lateral, yaw_w=yaw_w, toe_yaw=toe_yaw,
                 roll=roll, roll_w=roll_w)
