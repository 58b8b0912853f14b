"""The supports (5.1 E): which foot is on the floor, where it is anchored, which of its points
carry it.

Support requests. A support point of a foot (heel, base, toe, extremity) raises a request when
the coach puts it under the floor; its priority is the depth (the divergence). Only the points
the coach's own foot puts lowest request (those within ``LIFT`` of its deepest point): a heel
the coach raises, or toes its toe joint lifts, are not pulled back down when the whole coach
foot sinks. A foot is *in contact* from its first request until its support state ends (or its
leg can no longer reach it, late in the support). When a contact starts, the foot is
*anchored*: the four points of a flat foot are laid on the floor, turned to the foot's heading,
through the point that touched first (on a height field, through the heel of a foot landing
toes up; the rigid sole rests on the two points that carry it). Optionally (``phases``) the
contact follows the walk motor's support state instead (the paper's "mandatory cycle range").

Everything works on a chunk of frames (axis 0) of a batch; what links a chunk to the next is
carried in :class:`SupportState`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.frozen import built, evolve
from freewalk.model import steady_math
from freewalk.model.floor import Floor, LevelFloor
from freewalk.model.rows import as_rows, broadcast_shape, count_nonzero, shape_of
from freewalk.model.skeleton import FOOT_LENGTH, JOINT_INDEX
from freewalk.walking.ik import N_DOF, LegGeometry
from freewalk.walking.smooth import LOOKAHEAD_BINS

LIFT_BINS = 40
"""Bins over a cycle of each foot's table of its swing's lift (``SupportState.lift_table``;
:func:`freewalk.walking.plan._ahead`): 0.025 of a cycle, 1.7 frames at VR 1.4 and 60 fps.
(The pelvis's table's 100 made the state 4.8 KB a walker, issue 12's bound being 4 KB: now
3.8 KB; with 40 the six clips of docs/correction.md "Session 12" have 1.454 times their
coach's jitter, with 100 1.446.)"""

if TYPE_CHECKING:
    from freewalk.walking.predict import Prediction

LIFT = 0.006
"""A point within this height of the floor is held horizontally (it lands and lifts off
vertically), metres."""
REACH_MARGIN = 0.94
"""A point further from the hip than this fraction of the leg's full reach is out of reach
(late in the support: the foot takes off there)."""
LATE_SUPPORT = (0.4, 0.9)
"""The part of a leg's cycle (t%, from its heel strike) past mid-support and before its toe
leaves, where a point of a long stride may go out of the leg's reach."""
LAYOUT = np.array([-FOOT_LENGTH / 4.0, 0.0, FOOT_LENGTH / 2.0, 3.0 * FOOT_LENGTH / 4.0])
"""x of heel, base, toe and extremity along a flat foot (fractions of H; y = 0)."""
SUPPORT_NAMES = ("none", "heel", "base", "toe", "extremity")
SUPPORT_MODES = ("requests", "phases")
"""What puts a foot on the floor (5.1 E): support requests, or the walk motor's mandatory
support and balance ranges (``phases``)."""
ROLL_EASE = 0.15
"""Seconds over which a landed foot is rolled level on the floor (see :func:`correct`)."""
FEET_JOINTS = (JOINT_INDEX["LeftFoot"], JOINT_INDEX["RightFoot"])
"""The feet's joints (whose world y axis gives a foot's roll)."""

@dataclass(frozen=True)
class SupportState:
    """What the support analysis carries from one chunk of frames to the next, (..., 2)."""

    contact: BoolArray
    anchors: FloatArray
    """(..., 2, 4, 3) anchor points of each foot's four support points."""
    heading: FloatArray
    """(..., 2) anchored heading (yaw) of each foot, radians."""
    last_q: FloatArray
    """(..., 2, 7) the corrected legs of the last frame."""
    blocked: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) a foot that took off out of reach waits for its next support state."""
    in_support: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the walk motor's support state of the last frame."""
    start_time: FloatArray = field(default_factory=lambda: np.full(2, -np.inf))
    """(..., 2) time when the current (or last) contact began, seconds."""
    last_offset: FloatArray = field(default_factory=lambda: np.zeros((2, 7)))
    """(..., 2, 7) the planned offset of each foot from its coach in the last frame."""
    last_phase: FloatArray = field(default_factory=lambda: np.zeros(2))
    """(..., 2) t% of each leg in the last frame."""
    release_offset: FloatArray = field(default_factory=lambda: np.zeros((2, 7)))
    """(..., 2, 7) the offset when the last contact ended (it fades out over the swing)."""
    release_rate: FloatArray = field(default_factory=lambda: np.zeros((2, 7)))
    """(..., 2, 7) its rate of change then, per cycle."""
    release_phase: FloatArray = field(default_factory=lambda: np.full(2, -1.0))
    """(..., 2) t% when the last contact ended (-1: no contact yet)."""
    swing_lift: FloatArray = field(default_factory=lambda: np.zeros(2))
    """(..., 2) how far a swinging foot was lifted with the pelvis in its last frame of swing."""
    dz_filter: FloatArray = field(default_factory=lambda: np.full(2, np.nan))
    """(..., 2) the pelvis offset's preferred value and rate, filtered (NaN: not yet)."""
    dz_rise: FloatArray = field(default_factory=lambda: np.full(2, np.nan))
    """(..., 2) the pelvis offset and its rate after its rise filter (NaN: not yet)."""
    dz_smooth: FloatArray = field(default_factory=lambda: np.full(2, np.nan))
    """(..., 2) the pelvis offset and its rate after the low-pass it goes through last,
    before its bounds (:func:`freewalk.walking.plan._pelvis_smoothed`; NaN: not yet)."""
    dz_smooth_since: FloatArray = field(default_factory=lambda: np.full((), np.nan))
    """(...) the time that low-pass started at, seconds (it comes in from then; NaN: not
    yet)."""
    toes_up: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    """(..., 2, 2) each swinging foot's toes' lift (negated) and its rate after the filter
    that lets it go (:func:`freewalk.walking.plan._toes_up`; NaN: not yet)."""
    stretch_hold: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    """(..., 2, 2) each foot's stretch roll (negated) and its rate after the filter that lets
    it go in the loading response (:func:`freewalk.walking.stance_parts_kernel.held_stage`; NaN: not
    yet)."""
    slap: FloatArray = field(default_factory=lambda: np.full((2, 4), np.nan))
    """(..., 2, 4) each foot's pitch offset that lags its coach's slap at the strike and its
    rate (the filter's carry), then its coach's pitch in the last two frames
    (:func:`freewalk.walking.stance_parts_kernel.slap_stage`; NaN: not yet)."""
    strike_pitch: FloatArray = field(default_factory=lambda: np.zeros(2, dtype=np.float32))
    """(..., 2) each foot's coach's pitch in the first frame of its current (or last) contact,
    float32 (:func:`freewalk.walking.plan._strike_pitch`: constraint 4's hand-over, the slow
    walks' stretch gate)."""
    glide: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan, dtype=np.float32))
    """(..., 2, 2) each landed foot's glide velocity (horizontal, m/s; float32, as land_low
    and strike_pitch: the state's 4,096 bytes a walker), from its current contact's first
    frame after the strike (:func:`freewalk.walking.plan._landing_glide`; NaN: not measured
    yet)."""
    landing_turn: FloatArray = field(default_factory=lambda: np.zeros(2))
    """(..., 2) each foot's stretched leg's roll at the strike of its current (or last)
    contact, as it is eased in (:func:`freewalk.walking.stance_parts_kernel.landing_stage`)."""
    land_low: FloatArray = field(default_factory=lambda: np.zeros(2, dtype=np.float32))
    """(..., 2) how far each foot's landing descent is held up further for its lowest point
    below its pivot at the strike of its current (or last) contact, float32
    (:data:`freewalk.walking.plan.LAND_LOW`)."""
    flat_filter: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    """(..., 2, 2) constraint 4: each foot's lay-flat share and its rate after its filter
    (:func:`freewalk.walking.plan._flat_let_go`; NaN: not yet)."""
    swung: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the foot has been off the floor at least once: it left a contact, or the walk
    began with it in its swing (a foot standing when the walk began has no swing before its
    first contact: that contact is no landing)."""
    last_time: FloatArray = field(default_factory=lambda: np.full((), np.nan))
    """Time of the last frame, seconds (NaN: none yet)."""
    need_table: FloatArray = field(
        default_factory=lambda: np.full(LOOKAHEAD_BINS, np.nan))
    """(..., LOOKAHEAD_BINS) the legs' need for the pelvis over the last cycle, by t% (NaN:
    not yet; :func:`freewalk.walking.smooth.lookahead`)."""
    need_last: FloatArray = field(default_factory=lambda: np.full(2, np.nan))
    """(..., 2) the t% and that need of the last frame (NaN: none yet)."""
    lift_table: FloatArray = field(
        default_factory=lambda: np.full((2, LIFT_BINS), np.nan))
    """(..., 2, LIFT_BINS) each foot's need of a whole lift (its clearance) in its last
    swing, by its t% (NaN: not yet; :func:`freewalk.walking.plan._ahead`)."""
    lift_last: FloatArray = field(default_factory=lambda: np.full((2, 2), np.nan))
    """(..., 2, 2) each foot's t% and that need in the last frame (NaN: none yet)."""

    @staticmethod
    def empty(batch: tuple[int, ...]) -> SupportState:
        return SupportState(
            contact=np.zeros((*batch, 2), dtype=bool),
            anchors=np.zeros((*batch, 2, 4, 3)),
            heading=np.zeros((*batch, 2)),
            last_q=np.full((*batch, 2, N_DOF), np.nan),
            blocked=np.zeros((*batch, 2), dtype=bool),
            in_support=np.ones((*batch, 2), dtype=bool),
            start_time=np.full((*batch, 2), -np.inf),
            last_offset=np.zeros((*batch, 2, 7)),
            last_phase=np.zeros((*batch, 2)),
            release_offset=np.zeros((*batch, 2, 7)),
            release_rate=np.zeros((*batch, 2, 7)),
            release_phase=np.full((*batch, 2), -1.0),
            swing_lift=np.zeros((*batch, 2)),
            dz_filter=np.full((*batch, 2), np.nan),
            dz_rise=np.full((*batch, 2), np.nan),
            dz_smooth=np.full((*batch, 2), np.nan),
            dz_smooth_since=np.full(batch, np.nan),
            toes_up=np.full((*batch, 2, 2), np.nan),
            stretch_hold=np.full((*batch, 2, 2), np.nan),
            slap=np.full((*batch, 2, 4), np.nan),
            strike_pitch=np.zeros((*batch, 2), dtype=np.float32),
            glide=np.full((*batch, 2, 2), np.nan, dtype=np.float32),
            landing_turn=np.zeros((*batch, 2)),
            land_low=np.zeros((*batch, 2), dtype=np.float32),
            flat_filter=np.full((*batch, 2, 2), np.nan),
            swung=np.zeros((*batch, 2), dtype=bool),
            last_time=np.full((), np.nan),
            need_table=np.full((*batch, LOOKAHEAD_BINS), np.nan),
            need_last=np.full((*batch, 2), np.nan),
            lift_table=np.full((*batch, 2, LIFT_BINS), np.nan),
            lift_last=np.full((*batch, 2, 2), np.nan),
        )

    def laid(self) -> BoolArray:
        """(...) walkers whose feet in contact have anchors: False for a walker one of whose
        contacts began at constraint 0, which lays none (its coach is its pose)."""
        # (compiled, :func:`freewalk.walking.supports_kernel.laid_rows`: every corrected step
        # asks, and a NaN test and a reduction over the anchors cost a crowd a millisecond)
        import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

        anchors = self.anchors if type(self.anchors) is np.ndarray \
            and self.anchors.dtype is _FLOAT64 else np.asarray(self.anchors, dtype=np.float64)
        shape = anchors.shape[:-3]
        out = np.empty(shape, dtype=bool)
        supports_kernel.laid_rows(anchors.reshape(math.prod(shape), -1), out.reshape(-1))
        return out

    def restarted(self) -> SupportState:
        """The analysis started afresh, as a new walker's, for the walkers without anchors
        (:meth:`laid`; switched from constraint 0 to another): every per-walker entry that of
        :meth:`empty` (the time of the last frame too, when every walker starts afresh).
        Itself when every walker has its anchors."""
        keep = self.laid()
        if count_nonzero(keep) == keep.size:  # (keep.all(), without its Python)
            return self
        fresh = SupportState.empty(keep.shape)
        changes = {}
        for f in fields(self):
            old, new = np.asarray(getattr(self, f.name)), np.asarray(getattr(fresh, f.name))
            if f.name == "last_time":
                changes[f.name] = new if not keep.any() else old
                continue
            mask = keep.reshape(keep.shape + (1,) * (old.ndim - keep.ndim))
            changes[f.name] = np.where(mask, old, new)
        return replace(self, **changes)

def heading_of(foot_x: FloatArray) -> FloatArray:
    """The heading (...) of feet whose long axes are ``foot_x`` (..., 3), radians."""
    return steady_math.arctan2(foot_x[..., 1], foot_x[..., 0])


def anchor_layout(first: IntArray, point: FloatArray, heading: FloatArray, height: FloatArray,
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
    if _flat(x, ground):
        # (every foot's four heights the same: the first pair's line is the lowest, and each
        # later pair's has the same sum, which never replaces it; the same line as the loop's
        # first, without the five others: a step where a foot lands lays its anchors twice)
        out = np.empty(ground.shape)
        out[...] = _pair_line(x, ground, 0, 1)
        return out
    best = np.full(ground.shape, np.inf)
    best_sum = np.full(ground.shape[:-1], np.inf)
    for i in range(4):
        for j in range(i + 1, 4):
            line = _pair_line(x, ground, i, j)
            ok = (line >= ground - 1e-9).all(axis=-1) & (line.sum(axis=-1) < best_sum)
            best = np.where(ok[..., None], line, best)
            best_sum = np.where(ok, line.sum(axis=-1), best_sum)
    return np.asarray(np.where(np.isfinite(best), best, ground))


def _pair_line(x: FloatArray, ground: FloatArray, i: int, j: int) -> FloatArray:
    """The heights (..., 4) at ``x`` of the straight line through the ground under points
    ``i`` and ``j`` (:func:`_rest_on`)."""
    xi, xj = x[..., i : i + 1], x[..., j : j + 1]
    zi, zj = ground[..., i : i + 1], ground[..., j : j + 1]
    slope = (zj - zi) / np.where(np.abs(xj - xi) > 1e-9, xj - xi, 1.0)
    return np.asarray(zi + slope * (x - xi))


def _flat(x: FloatArray, ground: FloatArray) -> bool:
    """Whether every foot's ground heights (..., 4) are one and the same finite value and
    its points ``x`` finite, with the shapes :func:`_rest_on`'s loop keeps."""
    return bool(x.shape == ground.shape and not np.count_nonzero(ground != ground[..., :1])
                and np.isfinite(ground).all() and np.isfinite(x).all())


def last_index(flags: BoolArray, initial: int) -> IntArray:
    """Running index of the last frame (axis 0) where ``flags`` held; ``initial`` before
    (in a chunk of one frame, 0 where they hold: a crowd's step runs no accumulation)."""
    idx = np.arange(flags.shape[0]).reshape((-1,) + (1,) * (flags.ndim - 1))
    marks = np.where(flags, idx, initial)
    if flags.shape[0] == 1:
        return np.asarray(marks)
    return np.asarray(np.maximum.accumulate(marks, axis=0))


def _bool_rows(a: BoolArray, shape: tuple[int, ...]) -> BoolArray:
    """``a`` as a C-contiguous bool array of ``shape`` flattened (a view when it is one)."""
    b = a if type(a) is np.ndarray and a.dtype == np.bool_ else np.asarray(a, dtype=bool)
    if b.shape != shape or not b.flags.c_contiguous:
        b = np.ascontiguousarray(np.broadcast_to(b, shape))
    return b.reshape(-1)


def _float_rows(a: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    """``a`` as C-contiguous float64 of ``shape`` (a view when it is one)."""
    b = a if type(a) is np.ndarray and a.dtype is _FLOAT64 else np.asarray(a, np.float64)
    if b.shape != shape or not b.flags.c_contiguous:
        b = np.ascontiguousarray(np.broadcast_to(b, shape))
    return b


_FLOAT64 = np.dtype(np.float64)
_FLOAT32 = np.dtype(np.float32)


def _one_time(time: FloatArray) -> FloatArray:
    """The time () of a batch's one frame as the kernel's (1,) frame times: a view of a
    float64 array, without ``np.broadcast_to``'s Python (:func:`_float_rows` otherwise)."""
    if type(time) is np.ndarray and time.dtype is _FLOAT64 and time.shape == ():
        return time.reshape(1)
    return _float_rows(time, (1,))


NO_FLAGS = np.zeros(1, dtype=bool)
"""The blocked and cut flags of a first pass (:func:`_flags`'s ``retry`` not given)."""
NO_GROUND = np.zeros((1, 4))
"""The ground heights of a level floor's pass (the kernel reads its level instead)."""
NO_LEVEL = np.zeros(1)
"""The level of a floor that is not level (the kernel reads the ground instead)."""


def _floor_under(floor: Floor, sites: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The floor under the support points ``sites`` (F, ..., 2, 4, 3) as the kernels take
    it: a level floor's heights per walker of each frame (F ...,) and NO_GROUND, or
    NO_LEVEL and the ground's height under each point (F ... 2, 4)."""
    shape = sites.shape[:-2]
    if isinstance(floor, LevelFloor):
        # (leading axes first, as LevelFloor.height broadcasts them)
        z = np.asarray(floor.z)
        if z.ndim != len(shape) - 1:
            z = z.reshape(z.shape + (1,) * (len(shape) - 1 - z.ndim))
        return as_rows(z, shape[:-1]), NO_GROUND
    return NO_LEVEL, as_rows(floor.height(sites), shape, (4,))


def _site_rows(sites: FloatArray, narrow: bool = False) -> FloatArray:
    """The support points (..., 4, 3) as the kernels' (M, 4, 3) C-contiguous float64 rows
    (without np.ascontiguousarray's call where they are so already); with ``narrow``
    C-contiguous float32 rows as they are too (a float32 crowd's sites, for
    :func:`_unlaid`'s kernel, which reads them widened: the same values, no 1.9 MB copy of
    10,000 walkers' a step)."""
    if not ((sites.dtype is _FLOAT64 or (narrow and sites.dtype is _FLOAT32))
            and sites.flags.c_contiguous):
        sites = np.ascontiguousarray(sites, dtype=np.float64)
    return sites if sites.ndim == 3 else sites.reshape(-1, 4, 3)


def _carried_rows(state: SupportState, feet: tuple[int, ...]
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The anchors (M, 4, 3), headings (M,) and start times (M,) carried into a chunk, for
    the feet (..., 2) of its batch flattened."""
    return (_float_rows(state.anchors, (*feet, 4, 3)).reshape(-1, 4, 3),
            _float_rows(state.heading, feet).reshape(-1),
            _float_rows(state.start_time, feet).reshape(-1))


def _flags(floor: Floor, sites: FloatArray, in_support: BoolArray, carried: BoolArray,
           phases: bool, retry: tuple[BoolArray, BoolArray] | None = None
           ) -> tuple[FloatArray, BoolArray, BoolArray]:
    """The depths (F, ..., 2, 4) of the support points under the floor, the contacts
    (F, ..., 2) and the frames where one starts: the support requests through a Schmitt
    trigger over the frames (carried between chunks, compiled:
    :func:`freewalk.walking.supports_kernel.flags_rows`).

    With support requests a contact begins while the leg is in its support state and a point
    of its foot is within LIFT of the floor (in mid-swing a point under the floor is only
    lifted, see :mod:`freewalk.walking.correct`); it lasts through the support state, the
    foot held in place even where its coach lifts it (it then hovers), and ends with it (a
    frame with both ends it). With ``phases`` the contact is the support state. ``retry``
    (blocked, cut): a blocked foot begins no contact, a cut one ends there."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    shape = sites.shape[:-2]  # (F, ..., 2)
    depth = np.empty((*shape, 4))
    contact = np.empty(shape, dtype=bool)
    start = np.empty(shape, dtype=bool)
    level, ground = _floor_under(floor, sites)
    blocked, cut = (NO_FLAGS, NO_FLAGS) if retry is None else \
        (_bool_rows(retry[0], shape), _bool_rows(retry[1], shape))
    supports_kernel.flags_rows(
        _site_rows(sites),
        ground is NO_GROUND, level, ground, _bool_rows(in_support, shape), phases,
        LIFT, retry is not None, blocked, cut, _bool_rows(carried, shape[1:]),
        depth.reshape(-1, 4), contact.reshape(-1), start.reshape(-1))
    return depth, contact, start


class Carried(NamedTuple):
    """What :func:`_carry` gives: (F, ..., 2) but the anchors (F, ..., 2, 4, 3) and the start
    times (..., 2) of the last frame."""

    anchors: FloatArray
    headings: FloatArray
    since: FloatArray
    roll_from: FloatArray
    support: IntArray
    start_time: FloatArray


_NO_ROWS = np.empty(0)
"""The times since contact and the rolls :func:`_unlaid` leaves out (never written)."""


def _empty_carried(shape: tuple[int, ...], feet: tuple[int, ...]) -> Carried:
    """The outputs :func:`_carry` and :func:`_unlaid` fill, for a chunk of ``shape``
    (F, ..., 2) (or one frame without its axis) of the ``feet`` (..., 2)."""
    return Carried(np.empty((*shape, 4, 3)), np.empty(shape), np.empty(shape), np.empty(shape),
                   np.empty(shape, dtype=np.intp), np.empty(feet))


def _carry(pred: Prediction, state: SupportState, depth: FloatArray, contact: BoolArray,
           start: BoolArray, laid: tuple[FloatArray, FloatArray] | None, with_support: bool,
           phases: bool) -> Carried:
    """The anchors and headings (``laid`` at the frames where a contact starts, NaN without:
    constraint 0, whose pose is its coach, lays none, and
    :meth:`SupportState.restarted` starts such a walker's analysis afresh when its
    constraint changes), carried while the contact lasts; the seconds since it began; the
    coach's roll still to be taken out of a landed foot: it lands with it and is rolled level
    on the floor over ROLL_EASE seconds of contact (at once it would snap the ankle by up to
    13 deg), by the first Hermite basis function; with ``with_support`` the active support
    (:func:`_active_support` without lost points). Compiled:
    :func:`freewalk.walking.supports_kernel.carry_rows`. In a chunk of one frame without
    ``laid`` whose starting feet carry no anchors already (a walk at constraint 0 since
    their last contact), the anchors and headings are the carried arrays themselves (no new
    array of a crowd's anchors a step)."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    shape = contact.shape  # (F, ..., 2)
    anchors0, heading0, start_time0 = _carried_rows(state, shape[1:])
    anchors, headings, since, roll_from, support, start_time = _empty_carried(
        shape, shape[1:])
    left, right = FEET_JOINTS
    new_anchor, new_heading = (anchors, headings) if laid is None else laid
    wrote = supports_kernel.carry_rows(
        start.reshape(-1), contact.reshape(-1), laid is not None, new_anchor.reshape(-1, 4, 3),
        new_heading.reshape(-1), anchors0, heading0, start_time0,
        _float_rows(pred.time, shape[:1]), _joint_rows(pred.world), left, right, ROLL_EASE,
        depth.reshape(-1, 4), with_support, phases, LIFT, anchors.reshape(-1, 4, 3),
        headings.reshape(-1), since.reshape(-1), roll_from.reshape(-1), support.reshape(-1),
        start_time.reshape(-1))
    if not wrote:
        anchors, headings = state.anchors[None], state.heading[None]
    return Carried(anchors, headings, since, roll_from, support, start_time)


def _unlaid(pred: Prediction, state: SupportState, sites: FloatArray, in_support: BoolArray,
            phases: bool, shape: tuple[int, ...], frames: bool = True, rolls: bool = True
            ) -> tuple[BoolArray, Carried]:
    """The contacts and what :func:`_carry` gives, without laying anchors (constraint 0)
    and without lost points: :func:`_flags` and :func:`_carry` in one compiled pass
    (:func:`freewalk.walking.supports_kernel.unlaid_rows`). ``shape`` is the outputs':
    (F, ..., 2) for a chunk, or the batch's (..., 2) for one frame of it without its axis
    (not ``frames``: :func:`unlaid_step`; the same rows); the start times are the feet's
    (..., 2) either way. Without ``rolls`` the times since contact and the rolls still to
    be eased out are not computed (:func:`unlaid_step` reads neither): of no rows."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    feet = shape[1:] if frames else shape  # (..., 2)
    level, ground = _floor_under(pred.floor, sites)
    anchors0, heading0, start_time0 = _carried_rows(state, feet)
    contact = np.empty(shape, dtype=bool)
    anchors, headings, since, roll_from, support, start_time = _empty_carried(shape, feet)
    if not rolls:
        since = roll_from = _NO_ROWS
    world = pred.world
    left, right = FEET_JOINTS
    wrote = supports_kernel.unlaid_rows(
        _site_rows(sites, True), ground is NO_GROUND, level, ground,
        _bool_rows(in_support, shape),
        phases, LIFT, _bool_rows(state.contact, feet), anchors0, heading0, start_time0,
        _float_rows(pred.time, shape[:1]) if frames else _one_time(pred.time),
        world if world.ndim == 4 and world.flags.c_contiguous else np.ascontiguousarray(
            world).reshape(-1, *world.shape[-3:]), left, right, ROLL_EASE,
        contact.reshape(-1), anchors.reshape(-1, 4, 3), headings.reshape(-1),
        since.reshape(-1), roll_from.reshape(-1), support.reshape(-1), start_time.reshape(-1))
    if not wrote:
        anchors, headings = anchors0.reshape(anchors.shape), heading0.reshape(headings.shape)
    return contact, Carried(anchors, headings, since, roll_from, support, start_time)


def unlaid_step(pred: Prediction, state: SupportState, phases: bool
                ) -> tuple[BoolArray, IntArray, SupportState]:
    """The support analysis (5.1 E) of one frame of a batch at constraint 0 (a crowd's
    step: ``pred`` without a frame axis, whose legs are its coach's): the contacts (..., 2),
    the active supports (..., 2) and the state carried to the next step (its legs the
    coach's), the same as :func:`analyse` of that frame with a frame axis of one put first,
    without that axis's views."""
    in_support = pred.cycle.support
    contact, done = _unlaid(pred, state, pred.sites_per_foot(), in_support, phases,
                            in_support.shape, frames=False, rolls=False)
    carried = evolve(state, contact=contact, anchors=done.anchors, heading=done.headings,
                     blocked=np.zeros(contact.shape, dtype=bool), in_support=in_support,
                     start_time=done.start_time, last_q=pred.q_coach)
    return contact, done.support, carried


def _contacts(pred: Prediction, state: SupportState, sites: FloatArray,
              in_support: BoolArray, constraint: int, phases: bool, with_support: bool,
              retry: tuple[BoolArray, BoolArray] | None = None
              ) -> tuple[FloatArray, BoolArray, BoolArray, Carried]:
    """The depths, contacts and their starts (:func:`_flags`), the anchors laid where a
    contact begins (constraints 1-5: :func:`_lay`) and what is carried while it lasts
    (:func:`_carry`)."""
    depth, contact, start = _flags(pred.floor, sites, in_support, state.contact, phases, retry)
    laid = None if constraint == 0 else _laid(pred, state, depth, sites, start,
                                              constraint == 5)
    return depth, contact, start, _carry(pred, state, depth, contact, start, laid,
                                         with_support, phases)


def _laid(pred: Prediction, state: SupportState, depth: FloatArray, sites: FloatArray,
          start: BoolArray, uneven: bool) -> tuple[FloatArray, FloatArray]:
    """The anchors (F, ..., 2, 4, 3) and headings (F, ..., 2) laid for the feet whose contact
    starts (:func:`_lay`; a few in a hundred of a crowd's feet at a step), zero elsewhere
    (what :func:`_carry` takes at those frames)."""
    rows = np.flatnonzero(start)
    new_anchor = np.zeros((*start.shape, 4, 3))
    heading = np.zeros(start.shape)
    if rows.size:
        laid_m, heading_m = _lay(rows, start.shape, state, depth, sites, pred.feet_axes(0),
                                 pred.heights, pred.floor, uneven)
        new_anchor.reshape(-1, 4, 3)[rows] = laid_m
        heading.reshape(-1)[rows] = heading_m
    return new_anchor, heading


def _lay(rows: IntArray, shape: tuple[int, ...], state: SupportState, depth: FloatArray,
         sites: FloatArray, foot_x: FloatArray, h: FloatArray, fl: Floor, uneven: bool
         ) -> tuple[FloatArray, FloatArray]:
    """The anchors (M, 4, 3) and headings (M,) of the feet whose contact starts, ``rows``
    of the flattened (F, ..., 2) frames and feet: the four points of a flat foot laid on the
    floor, turned to the foot's heading, through the point that touched first."""
    sites_m = sites.reshape(-1, 4, 3)[rows]
    # (the coach's foot axes are a view into its world rotations: gathered where they are,
    # not flattened into a copy of every foot's first)
    at = np.unravel_index(rows, shape)
    foot_x_m = foot_x[at]
    first = np.argmax(depth.reshape(-1, 4)[rows], axis=-1)  # the deepest point touched first
    if uneven:
        # (on a height field the deepest point of the coach is where the ground rises, not
        # what lands: a foot landing toes up is laid through its heel, where it comes down)
        first = np.where(foot_x_m[..., 2] > 0.0, 0, first)
    point = np.take_along_axis(sites_m, first[..., None, None], axis=-2)[..., 0, :]
    heading = heading_of(foot_x_m)
    h_m = np.broadcast_to(np.asarray(h)[..., None], shape)[at]
    fl_m = _floor_rows(fl, shape, at)
    laid = anchor_layout(first, point, heading, h_m, fl_m)
    per_frame = math.prod(shape[1:])
    # the walk's first frame (a walker without a corrected frame yet): its feet did not land,
    # they are where the coach has them (a foot rolling on its toes is not laid flat from its
    # deepest point)
    # (read at the feet laid only: a few in a hundred of a crowd's)
    last_q = np.asarray(state.last_q)
    starting = np.isnan(last_q.reshape(-1, last_q.shape[-1])[rows % per_frame]).any(axis=-1)
    frame0 = (rows < per_frame) & starting
    if frame0.any():
        # (the points ahead of a deepest ball: a foot rolling on its toes)
        ahead = (np.arange(4) >= first[..., None]) & ((first >= 2) & frame0)[..., None]
        laid0 = sites_m.copy()
        laid0[..., 2] = fl_m.height(sites_m)
        laid = np.where(ahead[..., None], laid0, laid)
    return laid, heading


def _floor_rows(fl: Floor, shape: tuple[int, ...], at: tuple[IntArray, ...]) -> Floor:
    """The floor under the entries ``at`` (the index arrays of some of the (F, ..., 2) frames
    and feet): a level floor's heights taken there (a world floor is the same everywhere)."""
    if isinstance(fl, LevelFloor):
        z = np.asarray(fl.z)
        return LevelFloor(np.broadcast_to(z.reshape(z.shape + (1,) * (len(shape) - z.ndim)),
                                          shape)[at])
    return fl


def late_unreachable(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, h: FloatArray,
                     anchors: FloatArray, contact: BoolArray, phase: FloatArray) -> BoolArray:
    """Points (..., 2, 4) of feet in contact past mid-support (t% within LATE_SUPPORT) that
    their leg can no longer reach: further from the hip (``root`` (..., 3) plus ``root_rot``
    (..., 3, 3) times the leg's hip, of the height ``h`` (...)) than REACH_MARGIN of the
    point's full reach. Compiled: :func:`freewalk.walking.supports_kernel.unreachable_rows`
    (reading the pelvis's orientation where it lies, any strides)."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    lead = broadcast_shape(root.shape[:-1], root_rot.shape[:-2], shape_of(h),
                           anchors.shape[:-3], contact.shape[:-1], phase.shape[:-1])
    out = np.empty((*lead, 2, 4), dtype=bool)
    early, late = LATE_SUPPORT
    hip, reach = _leg_rows(geo)
    supports_kernel.unreachable_rows(
        _lead_rows(root, lead, (3,)), _lead_rows(root_rot, lead, (3, 3)), hip,
        _lead_rows(h, lead, ()), _lead_rows(anchors, lead, (2, 4, 3)),
        _lead_rows(contact, lead, (2,), np.bool_), _lead_rows(phase, lead, (2,)),
        early, late, reach, REACH_MARGIN,
        out.reshape(-1, 2, 4))
    return out


def _lead_rows(a: NDArray[Any], lead: tuple[int, ...], tail: tuple[int, ...],
               dtype: type = np.float64) -> NDArray[Any]:
    """``a`` broadcast to ``(*lead, *tail)`` as rows ``(-1, *tail)`` of ``dtype`` (a view
    where it is one already)."""
    # (np.asarray inlined: the array itself, without the call, where it is one of the
    # dtype already; a step of one walker reads seven of these)
    if type(a) is not np.ndarray or a.dtype != dtype:
        a = np.asarray(a, dtype=dtype)
    full = (*lead, *tail)
    return (a if a.shape == full else np.broadcast_to(a, full)).reshape(-1, *tail)


def _leg_rows(geo: LegGeometry) -> tuple[FloatArray, FloatArray]:
    """The hips in the pelvis (2, 3) and each support point's full reach (2, 4) of ``geo``
    as the kernels take them: C-contiguous float64."""
    hip, reach = geo.hip, geo.site_reach  # (C-contiguous float64 already, as a rule)
    if not (hip.dtype is _FLOAT64 and hip.flags.c_contiguous):
        hip = np.ascontiguousarray(hip, dtype=np.float64)
    if not (reach.dtype is _FLOAT64 and reach.flags.c_contiguous):
        reach = np.ascontiguousarray(reach, dtype=np.float64)
    return hip, reach


def _joint_rows(a: FloatArray) -> FloatArray:
    """Per-joint matrices (..., J, 3, 3) as the kernels' (B, J, 3, 3) C-contiguous rows."""
    return (a if a.flags.c_contiguous else np.ascontiguousarray(a)).reshape(-1, *a.shape[-3:])


@dataclass(frozen=True)
class Supports:
    """The support analysis of a chunk (frames first, 5.1 E)."""

    contact: BoolArray
    """(F, ..., 2) foot in contact."""
    anchors: FloatArray
    """(F, ..., 2, 4, 3) each foot's anchored support points."""
    headings: FloatArray
    """(F, ..., 2) each foot's anchored heading, radians."""
    support: IntArray
    """(F, ..., 2) active support: 0 none, 1 heel, 2 base, 3 toe, 4 extremity."""
    since: FloatArray
    """(F, ..., 2) seconds since the current (or last) contact began."""
    roll_from: FloatArray
    """(F, ..., 2) the coach's roll still to be taken out of a landed foot, radians."""
    carried: SupportState
    """The analysis's part of the state carried to the next chunk."""



def analyse(geo: LegGeometry, pred: Prediction, state: SupportState, constraint: int,
            phases: bool) -> Supports:
    """Support requests, contacts and anchors (5.1 E) of a chunk of the prediction ``pred``
    (frames first)."""
    sites = pred.sites_per_foot()
    in_support = pred.cycle.support
    if type(in_support) is not np.ndarray or in_support.dtype != np.bool_:
        in_support = np.asarray(in_support, dtype=bool)
    # points out of reach late in the support (constraints 3-5 without phases)
    reach = not phases and constraint >= 3
    blocked: BoolArray | None = None
    if constraint == 0:
        contact, done = _unlaid(pred, state, sites, in_support, phases,
                                sites.shape[:-2])
        support = done.support
    elif not reach:
        depth, contact, start, done = _contacts(pred, state, sites, in_support, constraint,
                                                phases, with_support=True)
        support = done.support
    else:
        # A foot its leg can no longer reach late in the support (a stride longer than the
        # legs) takes off there, and no new contact starts before its next support state.
        # (Constraints 1 and 2 let the foot follow its coach horizontally: always in reach.)
        # The passes in one compiled call as far as no anchor is laid and no foot cut
        # (:func:`_reach_passes`); the rest here, as far as it went.
        depth, contact, start, done, lost, cut, flagged, finished = _reach_passes(
            geo, pred, state, sites, in_support, phases)
        phase = pred.cycle.phase
        root, root_rot = pred.root, pred.local[..., 0, :, :]
        if flagged:  # (a contact starts: its anchors laid, then the passes after)
            laid = _laid(pred, state, depth, sites, start, constraint == 5)
            done = _carry(pred, state, depth, contact, start, laid, False, phases)
            lost = late_unreachable(geo, root, root_rot, pred.heights, done.anchors, contact,
                                    phase)
            cut = _cut(depth, lost)
        if finished:
            support = done.support
        else:
            if count_nonzero(cut) or count_nonzero(state.blocked):
                begins = in_support & ~np.concatenate([state.in_support[None],
                                                       in_support[:-1]])
                last_cut = last_index(cut, np.where(state.blocked, -1, -3)[None].astype(int)[0])
                blocked = last_cut > last_index(begins, -2)
                depth, contact, start, done = _contacts(pred, state, sites, in_support,
                                                        constraint, phases, False,
                                                        (blocked, cut))
                lost = late_unreachable(geo, root, root_rot, pred.heights, done.anchors,
                                        contact, phase)
            support = _active_support(depth, contact, lost, phases)
    if blocked is None:
        blocked = np.zeros(contact.shape, dtype=bool)
    carried = evolve(state, contact=contact[-1], anchors=done.anchors[-1],
                     heading=done.headings[-1], blocked=blocked[-1], in_support=in_support[-1],
                     start_time=done.start_time)
    # (every field given, without the frozen dataclass's __init__)
    return built(Supports, contact=contact, anchors=done.anchors, headings=done.headings,
                 support=support, since=done.since, roll_from=done.roll_from,
                 carried=carried)


def _reach_passes(geo: LegGeometry, pred: Prediction, state: SupportState, sites: FloatArray,
                  in_support: BoolArray, phases: bool
                  ) -> tuple[FloatArray, BoolArray, BoolArray, Carried, BoolArray, BoolArray,
                             bool, bool]:
    """:func:`analyse`'s passes at constraints 3-5 without phases in one compiled call
    (:func:`freewalk.walking.analyse_kernel.reach_rows`), on the rows :func:`_flags`,
    :func:`_carry` (its anchors laid, none starting), :func:`late_unreachable`, :func:`_cut`
    and :func:`_active_support` take: the depths, contacts and starts (F, ..., 2), what
    :func:`_carry` gives, the points lost (F, ..., 2, 4), the feet cut (F, ..., 2), and how
    far it went: whether only the depths, contacts and starts were written (a contact
    starts: its anchors are laid in Python), and whether everything was, the active support
    too (else a foot is cut or blocked: the flags are taken again)."""
    import freewalk.walking.analyse_kernel as analyse_kernel  # numba loads on first use

    shape = sites.shape[:-2]  # (F, ..., 2)
    feet, lead = shape[1:], shape[:-1]
    depth = np.empty((*shape, 4))
    contact = np.empty(shape, dtype=bool)
    start = np.empty(shape, dtype=bool)
    lost = np.empty((*lead, 2, 4), dtype=bool)
    cut = np.empty(shape, dtype=bool)
    level, ground = _floor_under(pred.floor, sites)
    anchors0, heading0, start_time0 = _carried_rows(state, feet)
    done = _empty_carried(shape, feet)
    left, right = FEET_JOINTS
    early, late = LATE_SUPPORT
    hip, reach = _leg_rows(geo)
    went: int = analyse_kernel.reach_rows(
        _site_rows(sites), ground is NO_GROUND, level, ground, _bool_rows(in_support, shape),
        phases, LIFT, _bool_rows(state.contact, feet), anchors0, heading0, start_time0,
        _float_rows(pred.time, shape[:1]), _joint_rows(pred.world), left, right, ROLL_EASE,
        _lead_rows(pred.root, lead, (3,)), _joint_rows(pred.local), hip,
        _lead_rows(pred.heights, lead, ()), _lead_rows(pred.cycle.phase, lead, (2,)), early,
        late, reach, REACH_MARGIN, _bool_rows(state.blocked, feet), depth.reshape(-1, 4),
        contact.reshape(-1), start.reshape(-1), done.anchors.reshape(-1, 4, 3),
        done.headings.reshape(-1), done.since.reshape(-1), done.roll_from.reshape(-1),
        lost.reshape(-1, 2, 4), cut.reshape(-1), done.support.reshape(-1),
        done.start_time.reshape(-1))
    return (depth, contact, start, done, lost, cut, went == analyse_kernel.FLAGGED,
            went == analyse_kernel.DONE)


def _cut(depth: FloatArray, lost: BoolArray) -> BoolArray:
    """Feet (...) whose points held on the floor (``depth`` (..., 4) above -LIFT) are all
    out of reach (``lost``), at least one: they take off (compiled, one foot a row:
    :func:`freewalk.walking.supports_kernel.cut_rows`; every step at constraints 3-5)."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    out = np.empty(depth.shape[:-1], dtype=bool)
    if type(depth) is not np.ndarray or depth.dtype is not _FLOAT64:
        depth = np.asarray(depth, dtype=np.float64)
    if lost.shape != depth.shape:
        lost = np.broadcast_to(lost, depth.shape)
    supports_kernel.cut_rows(depth.reshape(-1, 4), lost.reshape(-1, 4), LIFT, out.reshape(-1))
    return out


def _active_support(depth: FloatArray, contact: BoolArray, lost: BoolArray, phases: bool
                    ) -> IntArray:
    """Which points are requested now, as the active support (F, ..., 2): their priority is
    the depth; a flat foot is on its base.

    A requested point above the floor is held at its anchor horizontally and follows its coach
    down or up. With ``phases`` (a mandatory support range) a foot in its support state is on
    the floor however high its coach holds it: the coach foot is lowered onto the floor. Only
    the points the coach's own foot puts lowest are requested: a point the coach lifts by more
    than LIFT above its foot's deepest point (a heel rising, toes raised by the toe joint) is
    not pulled down, however deep the whole coach foot sinks; points out of reach late in the
    support let go (the foot rolls onto the others). Compiled:
    :func:`freewalk.walking.supports_kernel.active_rows`."""
    import freewalk.walking.supports_kernel as supports_kernel  # numba loads on first use

    out = np.empty(contact.shape, dtype=np.intp)
    # (np.ascontiguousarray inlined: the arrays themselves where they are so already)
    if not (depth.dtype is _FLOAT64 and depth.flags.c_contiguous):
        depth = np.ascontiguousarray(depth, dtype=np.float64)
    if not contact.flags.c_contiguous:
        contact = np.ascontiguousarray(contact)
    if lost.shape != depth.shape:
        lost = np.broadcast_to(lost, depth.shape)
    if not lost.flags.c_contiguous:
        lost = np.ascontiguousarray(lost)
    supports_kernel.active_rows(depth.reshape(-1, 4), contact.reshape(-1),
                                lost.reshape(-1, 4), phases, LIFT, out.reshape(-1))
    return out
