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
from typing import TYPE_CHECKING

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.model.floor import Floor, LevelFloor
from freewalk.model.skeleton import FOOT_LENGTH
from freewalk.model.trajectories.hermite import h1
from freewalk.walking.ik import N_DOF, LegGeometry
from freewalk.walking.smooth import LOOKAHEAD_BINS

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
    swung: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the foot has left the floor at least once (its first contact had no swing
    before it)."""
    last_time: FloatArray = field(default_factory=lambda: np.full((), np.nan))
    """Time of the last frame, seconds (NaN: none yet)."""
    need_table: FloatArray = field(
        default_factory=lambda: np.full(LOOKAHEAD_BINS, np.nan))
    """(..., LOOKAHEAD_BINS) the legs' need for the pelvis over the last cycle, by t% (NaN:
    not yet; :func:`freewalk.walking.smooth.lookahead`)."""
    need_last: FloatArray = field(default_factory=lambda: np.full(2, np.nan))
    """(..., 2) the t% and that need of the last frame (NaN: none yet)."""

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
            swung=np.zeros((*batch, 2), dtype=bool),
            last_time=np.full((), np.nan),
            need_table=np.full((*batch, LOOKAHEAD_BINS), np.nan),
            need_last=np.full((*batch, 2), np.nan),
        )

    def laid(self) -> BoolArray:
        """(...) walkers whose feet in contact have anchors: False for a walker one of whose
        contacts began at constraint 0, which lays none (its coach is its pose)."""
        return np.asarray(~np.isnan(self.anchors).any(axis=(-1, -2, -3)))

    def restarted(self) -> SupportState:
        """The analysis started afresh, as a new walker's, for the walkers without anchors
        (:meth:`laid`; switched from constraint 0 to another): every per-walker entry that of
        :meth:`empty` (the time of the last frame too, when every walker starts afresh).
        Itself when every walker has its anchors."""
        keep = self.laid()
        if keep.all():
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
    return np.asarray(np.arctan2(foot_x[..., 1], foot_x[..., 0]))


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


def last_index(flags: BoolArray, initial: int) -> IntArray:
    """Running index of the last frame (axis 0) where ``flags`` held; ``initial`` before
    (in a chunk of one frame, 0 where they hold: a crowd's step runs no accumulation)."""
    idx = np.arange(flags.shape[0]).reshape((-1,) + (1,) * (flags.ndim - 1))
    marks = np.where(flags, idx, initial)
    if flags.shape[0] == 1:
        return np.asarray(marks)
    return np.asarray(np.maximum.accumulate(marks, axis=0))


def _contacts(on: BoolArray, off: BoolArray, state: SupportState, depth: FloatArray,
              sites: FloatArray, foot_x: FloatArray, h: FloatArray, fl: Floor,
              uneven: bool = False, lay: bool = True
              ) -> tuple[BoolArray, BoolArray, FloatArray, FloatArray]:
    """Contacts from the requests (a Schmitt trigger over the frames, carried between
    chunks) and the anchors laid when each begins (NaN without ``lay``: constraint 0, whose
    pose is its coach, uses none; :meth:`SupportState.restarted` starts such a walker's
    analysis afresh when its constraint changes)."""
    contact, start = _trigger(on, off, state.contact)
    # Anchors: laid when a contact starts, carried while it lasts. Only the feet whose
    # contact starts in a frame are laid (a few in a hundred of a crowd's feet at a step):
    # the others carry theirs.
    k_start = last_index(start, -1)
    use_new = k_start >= 0
    if not lay:
        return (contact, start, *_unlaid(start, use_new, state))
    rows = np.flatnonzero(start)
    new_anchor = np.zeros((*start.shape, 4, 3))
    heading = np.zeros(start.shape)
    if rows.size:
        laid, laid_heading = _lay(rows, start.shape, state, depth, sites, foot_x, h, fl,
                                  uneven)
        new_anchor.reshape(-1, 4, 3)[rows] = laid
        heading.reshape(-1)[rows] = laid_heading
    pick = np.maximum(k_start, 0)
    anchors = np.where(use_new[..., None, None], at_frames(new_anchor, pick[..., None, None]),
                       state.anchors[None])
    headings = np.where(use_new, at_frames(heading, pick), state.heading[None])
    return contact, start, anchors, headings


def _unlaid(start: BoolArray, use_new: BoolArray, state: SupportState
            ) -> tuple[FloatArray, FloatArray]:
    """The anchors (F, ..., 2, 4, 3) and headings (F, ..., 2) without laying any
    (constraint 0): NaN from a contact's start on, the carried ones before it. In a chunk of
    one frame whose starting feet have none already (a walk at constraint 0 since their last
    contact), the carried arrays themselves (no new array of a crowd's anchors a step)."""
    if start.shape[0] == 1:
        rows = np.flatnonzero(start)
        if np.isnan(state.anchors.reshape(-1, 12)[rows]).all() and \
                np.isnan(state.heading.reshape(-1)[rows]).all():
            return state.anchors[None], state.heading[None]
    return (np.where(use_new[..., None, None], np.nan, state.anchors[None]),
            np.where(use_new, np.nan, state.heading[None]))


def _trigger(on: BoolArray, off: BoolArray, carried: BoolArray) -> tuple[BoolArray, BoolArray]:
    """The contact (F, ..., 2) from a frame with ``on`` until one with ``off`` (which wins a
    frame with both), ``carried`` (..., 2) before the chunk, and the frames where a contact
    starts (compiled: :func:`freewalk.walking.supports_kernel.contact_rows`)."""
    from freewalk.walking import supports_kernel  # numba loads on first use

    frames = on.shape[0]
    contact = np.empty(on.shape, dtype=bool)
    start = np.empty(on.shape, dtype=bool)
    supports_kernel.contact_rows(
        np.ascontiguousarray(on).reshape(frames, -1), np.ascontiguousarray(off).reshape(frames, -1),
        np.ascontiguousarray(carried if carried.shape == on.shape[1:]
                             else np.broadcast_to(carried, on.shape[1:])).reshape(-1),
        contact.reshape(frames, -1), start.reshape(frames, -1))
    return contact, start


def at_frames(values: FloatArray, frames: IntArray) -> FloatArray:
    """``values`` (F, ...) at the frames ``frames`` (F, ...) of axis 0 (itself for a
    chunk of one frame, whose frames can only be 0)."""
    if values.shape[0] == 1:
        return values
    return np.asarray(np.take_along_axis(values, frames, axis=0))


def _lay(rows: IntArray, shape: tuple[int, ...], state: SupportState, depth: FloatArray,
         sites: FloatArray, foot_x: FloatArray, h: FloatArray, fl: Floor, uneven: bool
         ) -> tuple[FloatArray, FloatArray]:
    """The anchors (M, 4, 3) and headings (M,) of the feet whose contact starts, ``rows``
    of the flattened (F, ..., 2) frames and feet: the four points of a flat foot laid on the
    floor, turned to the foot's heading, through the point that touched first."""
    sites_m = sites.reshape(-1, 4, 3)[rows]
    foot_x_m = foot_x.reshape(-1, 3)[rows]
    first = np.argmax(depth.reshape(-1, 4)[rows], axis=-1)  # the deepest point touched first
    if uneven:
        # (on a height field the deepest point of the coach is where the ground rises, not
        # what lands: a foot landing toes up is laid through its heel, where it comes down)
        first = np.where(foot_x_m[..., 2] > 0.0, 0, first)
    point = np.take_along_axis(sites_m, first[..., None, None], axis=-2)[..., 0, :]
    heading = heading_of(foot_x_m)
    h_m = np.broadcast_to(np.asarray(h)[..., None], shape).reshape(-1)[rows]
    fl_m = _floor_rows(fl, shape, rows)
    laid = anchor_layout(first, point, heading, h_m, fl_m)
    per_frame = math.prod(shape[1:])
    # the walk's first frame (a walker without a corrected frame yet): its feet did not land,
    # they are where the coach has them (a foot rolling on its toes is not laid flat from its
    # deepest point)
    starting = np.isnan(np.asarray(state.last_q)).any(axis=-1).reshape(-1)
    frame0 = (rows < per_frame) & starting[rows % per_frame]
    if frame0.any():
        # (the points ahead of a deepest ball: a foot rolling on its toes)
        ahead = (np.arange(4) >= first[..., None]) & ((first >= 2) & frame0)[..., None]
        laid0 = sites_m.copy()
        laid0[..., 2] = fl_m.height(sites_m)
        laid = np.where(ahead[..., None], laid0, laid)
    return laid, heading


def _floor_rows(fl: Floor, shape: tuple[int, ...], rows: IntArray) -> Floor:
    """The floor under the entries ``rows`` of the flattened (F, ..., 2) frames and feet: a
    level floor's heights taken there (a world floor is the same everywhere)."""
    if isinstance(fl, LevelFloor):
        z = np.asarray(fl.z)
        return LevelFloor(np.broadcast_to(z.reshape(z.shape + (1,) * (len(shape) - z.ndim)),
                                          shape).reshape(-1)[rows])
    return fl


def _late(contact: BoolArray, phase: FloatArray) -> BoolArray:
    """Feet (..., 2) in contact past mid-support, where points may go out of reach."""
    early, late = LATE_SUPPORT
    return np.asarray(contact & (phase > early) & (phase < late))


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
    foot_x = pred.feet_axes(0)
    in_support = pred.cycle.support.astype(bool)
    phase = pred.cycle.phase
    depth = pred.floor.height(sites) - sites[..., 2]  # (F, ..., 2, 4)
    on, off = _requests(depth, in_support, phases)
    uneven = constraint == 5
    contact, start, anchors, headings = _contacts(on, off, state, depth, sites, foot_x,
                                                  pred.heights, pred.floor, uneven,
                                                  lay=constraint != 0)
    blocked = np.zeros_like(contact)
    lost = np.zeros(depth.shape, dtype=bool)
    if not phases and constraint >= 3:
        # A foot its leg can no longer reach late in the support (a stride longer than the
        # legs) takes off there, and no new contact starts before its next support state.
        # (Constraints 1 and 2 let the foot follow its coach horizontally: always in reach.)
        root, root_rot = pred.root, pred.local[..., 0, :, :]
        lost = late_unreachable(geo, root, root_rot, pred.heights, anchors, contact, phase)
        held = depth > -LIFT
        cut = ((held & ~lost).sum(axis=-1) == 0) & (held & lost).any(axis=-1)
        if cut.any() or state.blocked.any():
            begins = in_support & ~np.concatenate([state.in_support[None], in_support[:-1]])
            last_cut = last_index(cut, np.where(state.blocked, -1, -3)[None].astype(int)[0])
            blocked = last_cut > last_index(begins, -2)
            contact, start, anchors, headings = _contacts(
                on & ~blocked, off | cut, state, depth, sites, foot_x, pred.heights,
                pred.floor, uneven)
            lost = late_unreachable(geo, root, root_rot, pred.heights, anchors, contact,
                                    phase)
    support = _active_support(depth, contact, lost, phases)
    # A foot lands with its coach's roll and is rolled level on the floor over ROLL_EASE
    # seconds of contact (at once it would snap the ankle by up to 13 deg).
    tb = np.broadcast_to(pred.time.reshape((-1,) + (1,) * (contact.ndim - 1)), contact.shape)
    k_start = last_index(start, -1)
    t_start = np.where(k_start >= 0, at_frames(tb, np.maximum(k_start, 0)),
                       state.start_time[None])
    u_roll = np.clip((tb - t_start) / ROLL_EASE, 0.0, 1.0)
    roll_from = h1(u_roll) * pred.feet_axes(1)[..., 2]
    carried = replace(state, contact=contact[-1], anchors=anchors[-1], heading=headings[-1],
                      blocked=blocked[-1], in_support=in_support[-1], start_time=t_start[-1])
    return Supports(contact=contact, anchors=anchors, headings=headings,
                    support=support.astype(np.intp), since=tb - t_start,
                    roll_from=np.asarray(roll_from), carried=carried)


def _requests(depth: FloatArray, in_support: BoolArray, phases: bool
              ) -> tuple[BoolArray, BoolArray]:
    """When a contact may begin (``on``) and must end (``off``), (F, ..., 2).

    With support requests a contact begins while the leg is in its support state and a point
    of its foot is within LIFT of the floor (in mid-swing a point under the floor is only
    lifted, see :mod:`freewalk.walking.correct`); it lasts through the support state, the foot
    held in place even where its coach lifts it (it then hovers), and ends with it. With
    ``phases`` the contact is the support state."""
    if phases:
        return in_support, ~in_support
    near = depth > -LIFT
    # (any of the four points: three ORs, a quarter of numpy's reduction over an axis of 4)
    on = (near[..., 0] | near[..., 1] | near[..., 2] | near[..., 3]) & in_support
    return np.asarray(on), ~in_support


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
    from freewalk.walking import supports_kernel  # numba loads on first use

    out = np.empty(contact.shape, dtype=np.int64)
    supports_kernel.active_rows(
        np.ascontiguousarray(depth, dtype=np.float64).reshape(-1, 4),
        np.ascontiguousarray(contact).reshape(-1),
        np.ascontiguousarray(lost if lost.shape == depth.shape
                             else np.broadcast_to(lost, depth.shape)).reshape(-1, 4), phases,
        LIFT, out.reshape(-1))
    return out
