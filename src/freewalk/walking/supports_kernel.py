"""Compiled (numba) kernels of the support analysis (5.1 E, :mod:`freewalk.walking.supports`),
one foot at a time over the frames of a chunk: the support points' depths under the floor,
the support requests and the contact as a Schmitt trigger of them (:func:`flags_rows`); the
anchors and headings carried while a contact lasts, the time since it began, the coach's roll
still to be eased out of a landed foot and the active support (:func:`carry_rows`).
:mod:`freewalk.walking.supports` holds the rules' documentation, lays the anchors of the
feet whose contact starts between the two passes (on any floor) and imports this module on
first use.

Layouts (C-contiguous; F frames, B walkers of the batch, M = 2 B feet, R = F M rows of
frames and feet, row ``r = k M + m`` for frame k and foot m; float64 unless said): ``sites``
(R, 4, 3) the support points (heel, base, toe, extremity); ``level`` (F B,) a level floor's
height under each walker of each frame, or ``ground`` (R, 4) the floor's height under each
point; ``in_support`` (R,) bool; ``depth`` (R, 4) the floor's height minus the point's;
``on``, ``off``, ``contact``, ``start`` (F, M) or (R,) bool; ``carried`` (M,) bool;
``lost`` (R, 4) bool; ``anchors`` (R, 4, 3) and (M, 4, 3); ``world`` (F B, 21, 3, 3) the
joints' world orientations; ``time`` (F,).
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.compiled import jit

NO_LOST = np.zeros((1, 4), dtype=np.bool_)
"""No point lost (:func:`active_support`'s ``lost`` where none is given)."""


@jit
def trigger(c: bool, on: bool, off: bool) -> bool:
    """One frame of the contact's Schmitt trigger: off (which wins a frame with both) ends
    it, on begins it, else it stays ``c``."""
    if off:
        return False
    if on:
        return True
    return c


@jit
def contact_rows(on: BoolArray, off: BoolArray, carried: BoolArray, contact: BoolArray,
                 start: BoolArray) -> None:
    """``contact`` (F, M): a foot is in contact from a frame with ``on`` until a frame with
    ``off`` (``off`` wins in a frame with both), ``carried`` before the chunk; ``start``
    (F, M): the frames where a contact begins."""
    for m in range(on.shape[1]):
        c = carried[m]
        for k in range(on.shape[0]):
            before = c
            c = trigger(c, on[k, m], off[k, m])
            contact[k, m] = c
            start[k, m] = c and not before


@jit
def active_support(depth: FloatArray, r: int, lost: BoolArray, lr: int, phases: bool,
                   lift: float) -> int:
    """The active support of the foot in contact of row ``r`` of ``depth``: 2 (base) for a
    flat foot (its base requested, or its heel with its toe or extremity), else 1 + the
    deepest requested point (1 heel when none is). A point is requested when it is within
    ``lift`` of the floor (of its foot lowered onto the floor with ``phases``) and of its
    foot's deepest point, and not lost (row ``lr`` of ``lost``; none when ``lr`` < 0)."""
    deepest = depth[r, 0]
    for p in range(1, 4):
        deepest = max(deepest, depth[r, p])
    lowered = max(-deepest, 0.0) if phases else 0.0
    req0 = req1 = req2 = req3 = False
    best = -math.inf
    first = 0
    for p in range(4):
        d = depth[r, p]
        asked = d + lowered > -lift and d > deepest - lift and not (lr >= 0 and lost[lr, p])
        if asked and d > best:
            best = d
            first = p
        if p == 0:
            req0 = asked
        elif p == 1:
            req1 = asked
        elif p == 2:
            req2 = asked
        else:
            req3 = asked
    return 2 if req1 or (req0 and (req2 or req3)) else 1 + first


@jit
def active_rows(depth: FloatArray, contact: BoolArray, lost: BoolArray, phases: bool,
                lift: float, out: IntArray) -> None:
    """``out`` (R,) the active support of each foot (:func:`active_support`), 0 out of
    contact (:data:`freewalk.walking.supports.LIFT` is ``lift``)."""
    for r in range(depth.shape[0]):
        out[r] = active_support(depth, r, lost, r, phases, lift) if contact[r] else 0


@jit
def foot_depth(sites: FloatArray, r: int, is_level: bool, level: FloatArray,
               ground: FloatArray, lift: float, depth: FloatArray, d: int) -> bool:
    """The depths of row ``r``'s four points under the floor (``level`` under the row's
    walker when ``is_level``, else ``ground`` under each point) into row ``d`` of ``depth``;
    whether one is within ``lift`` of the floor (a support request's condition)."""
    near = False
    for p in range(4):
        g = level[r // 2] if is_level else ground[r, p]
        x = g - sites[r, p, 2]
        depth[d, p] = x
        near = near or x > -lift
    return near


@jit
def flags_rows(sites: FloatArray, is_level: bool, level: FloatArray, ground: FloatArray,
               in_support: BoolArray, phases: bool, lift: float, retry: bool,
               blocked: BoolArray, cut: BoolArray, carried: BoolArray, depth: FloatArray,
               contact: BoolArray, start: BoolArray) -> None:
    """Each row's ``depth`` (:func:`foot_depth`), the support requests and the contact
    (:func:`trigger`, ``carried`` before the chunk) and the frames where it starts
    (``start``). A contact may begin in the leg's support state when a point is within
    ``lift`` of the floor (in its support state with ``phases``) and ends with it; with
    ``retry`` a ``blocked`` foot begins none and a ``cut`` one ends there."""
    feet = carried.shape[0]
    frames = sites.shape[0] // feet if feet else 0
    for m in range(feet):
        c = carried[m]
        for k in range(frames):
            r = k * feet + m
            near = foot_depth(sites, r, is_level, level, ground, lift, depth, r)
            on = in_support[r] if phases else near and in_support[r]
            off = not in_support[r]
            if retry:
                on = on and not blocked[r]
                off = off or cut[r]
            before = c
            c = trigger(c, on, off)
            contact[r] = c
            start[r] = c and not before


@jit
def put_anchors(r: int, a: int, from_laid: bool, laid: FloatArray, laid_heading: FloatArray,
                anchors0: FloatArray, heading0: FloatArray, anchors: FloatArray,
                headings: FloatArray) -> None:
    """Row ``r``'s anchors and heading: NaN for ``a`` < 0, else row ``a`` of ``laid`` (with
    ``from_laid``) or of the carried ``anchors0``."""
    if a < 0:
        headings[r] = math.nan
        for p in range(4):
            for i in range(3):
                anchors[r, p, i] = math.nan
    elif from_laid:
        headings[r] = laid_heading[a]
        for p in range(4):
            for i in range(3):
                anchors[r, p, i] = laid[a, p, i]
    else:
        headings[r] = heading0[a]
        for p in range(4):
            for i in range(3):
                anchors[r, p, i] = anchors0[a, p, i]


@jit
def laid_none(anchors0: FloatArray, heading0: FloatArray, m: int) -> bool:
    """Whether foot ``m`` carries no anchors and no heading (NaN)."""
    if not math.isnan(heading0[m]):
        return False
    for p in range(4):
        for i in range(3):
            if not math.isnan(anchors0[m, p, i]):
                return False
    return True


@jit
def eased_roll(since: float, ease: float, world: FloatArray, w: int, joint: int) -> float:
    """The coach's roll (the height of the foot ``joint``'s y axis in row ``w`` of
    ``world``) still to be taken out ``since`` seconds into a contact: eased out over
    ``ease`` seconds by :func:`ease_h1`."""
    u = min(max(since / ease, 0.0), 1.0)
    roll: float = world[w, joint, 2, 1]
    return ease_h1(u) * roll


@jit
def ease_h1(s: float) -> float:
    """The first Hermite basis function (:func:`freewalk.model.trajectories.hermite.h1`):
    1 at s = 0, 0 at s = 1, zero slope at both."""
    return (2.0 * s - 3.0) * s * s + 1.0


@jit
def carry_rows(start: BoolArray, contact: BoolArray, lay: bool, laid: FloatArray,
               laid_heading: FloatArray, anchors0: FloatArray, heading0: FloatArray,
               start_time0: FloatArray, time: FloatArray, world: FloatArray, left: int,
               right: int, ease: float, depth: FloatArray, with_support: bool, phases: bool,
               lift: float, anchors: FloatArray, headings: FloatArray, since: FloatArray,
               roll_from: FloatArray, support: IntArray, start_time: FloatArray) -> bool:
    """Each row's anchors and heading: those ``laid`` at the frame its contact starts (NaN
    without ``lay``), carried while it lasts (``anchors0``, ``heading0`` before the chunk);
    ``since`` its start (``start_time0`` before the chunk; the last into ``start_time``); the
    coach's roll (the foot's y axis's height in ``world``, joints ``left``, ``right``) still
    to be taken out, eased over ``ease`` seconds of contact by :func:`ease_h1`; with
    ``with_support`` the active support (:func:`active_rows` without lost points).

    Returns whether ``anchors`` and ``headings`` were written: not for a chunk of one frame
    without ``lay`` whose starting feet carry none already (NaN): they are then the carried
    ones, and the caller takes those (a crowd's step writes no array of its anchors)."""
    feet = start_time0.shape[0]
    frames = time.shape[0]
    write = lay or frames > 1
    if not write:
        for m in range(feet):
            if start[m] and not laid_none(anchors0, heading0, m):
                write = True
    for m in range(feet):
        t0 = start_time0[m]
        a = m  # the row of the anchors carried: -1 NaN, else (source row, from laid)
        from_laid = False
        for k in range(frames):
            r = k * feet + m
            if start[r]:
                t0 = time[k]
                a = r if lay else -1
                from_laid = lay
            if write:
                put_anchors(r, a, from_laid, laid, laid_heading, anchors0, heading0, anchors,
                            headings)
            since[r] = time[k] - t0
            roll_from[r] = eased_roll(since[r], ease, world, r // 2,
                                      left if m % 2 == 0 else right)
            if with_support:
                support[r] = active_support(depth, r, NO_LOST, -1, phases, lift) \
                    if contact[r] else 0
        start_time[m] = t0
    return write


@jit
def unlaid_rows(sites: FloatArray, is_level: bool, level: FloatArray, ground: FloatArray,
                in_support: BoolArray, phases: bool, lift: float, carried: BoolArray,
                anchors0: FloatArray, heading0: FloatArray, start_time0: FloatArray,
                time: FloatArray, world: FloatArray, left: int, right: int, ease: float,
                contact: BoolArray, anchors: FloatArray, headings: FloatArray,
                since: FloatArray, roll_from: FloatArray, support: IntArray,
                start_time: FloatArray) -> bool:
    """:func:`flags_rows` then :func:`carry_rows` (with the active support) in one pass,
    without laying anchors (constraint 0: NaN from a contact's start on) and without a
    retry: each row's contact, anchors, heading, time since its contact began, roll still
    to be eased out (0 once eased out, where :func:`carry_rows` gives the roll times 0, a
    zero of its sign) and active support, and each foot's last start time. Returns whether
    ``anchors`` and ``headings`` were written (as :func:`carry_rows`: not in a chunk of one
    frame whose starting feet carry NaN already). ``since`` and ``roll_from`` of no rows
    (a step's, which reads neither: :func:`freewalk.walking.supports.unlaid_step`) leave
    them out, and with them the joints' orientations they read."""
    feet = carried.shape[0]
    frames = time.shape[0]
    write = frames > 1
    rolls = since.shape[0] > 0
    depth = np.empty((1, 4))
    for m in range(feet):
        c = carried[m]
        t0 = start_time0[m]
        a = m
        for k in range(frames):
            r = k * feet + m
            near = foot_depth(sites, r, is_level, level, ground, lift, depth, 0)
            on = in_support[r] if phases else near and in_support[r]
            before = c
            c = trigger(c, on, not in_support[r])
            contact[r] = c
            if c and not before:
                t0 = time[k]
                a = -1
                if not write and not laid_none(anchors0, heading0, m):
                    # (one frame: the feet before this one are as they were carried)
                    write = True
                    for q in range(m):
                        put_anchors(q, q, False, anchors0, heading0, anchors0, heading0,
                                    anchors, headings)
            if write:
                put_anchors(r, a, False, anchors0, heading0, anchors0, heading0, anchors,
                            headings)
            if rolls:
                since[r] = time[k] - t0
                # (eased out: nothing left to take out, 0, and the foot's orientation, out
                # of cache in a crowd, not read; the roll is unused at constraint 0 but
                # reported)
                roll_from[r] = 0.0 if since[r] >= ease else \
                    eased_roll(since[r], ease, world, r // 2, left if m % 2 == 0 else right)
            support[r] = active_support(depth, 0, NO_LOST, -1, phases, lift) if c else 0
        start_time[m] = t0
    return write


@jit
def unreachable_rows(root: FloatArray, rot: FloatArray, hip: FloatArray, h: FloatArray,
                     anchors: FloatArray, contact: BoolArray, phase: FloatArray,
                     early: float, late: float, reach: FloatArray, margin: float,
                     out: BoolArray) -> None:
    """Points out of their leg's reach late in the support
    (:func:`freewalk.walking.supports.late_unreachable`), one walker of one frame a row:
    ``root`` (B, 3) and ``rot`` (B, 3, 3) the pelvis's place and orientation (any strides),
    ``hip`` (2, 3) the hips in the pelvis and ``reach`` (2, 4) each point's full reach
    (fractions of H), ``h`` (B,) the heights, ``anchors`` (B, 2, 4, 3), ``contact`` and
    ``phase`` (B, 2); ``out`` (B, 2, 4): in contact with ``early`` < t% < ``late`` and
    further from the hip than ``margin`` times the reach. The same operations as the NumPy
    expressions they replace: the hip's matrix product as ``np.einsum`` adds its three
    products ((first + last) + middle), the squared distance as ``np.add.reduce``, left to
    right."""
    for b in range(root.shape[0]):
        hb = h[b]
        for s in range(2):
            on = contact[b, s] and phase[b, s] > early and phase[b, s] < late
            if not on:
                for p in range(4):
                    out[b, s, p] = False
                continue
            x0, x1, x2 = hip[s, 0], hip[s, 1], hip[s, 2]
            c0 = root[b, 0] + ((rot[b, 0, 0] * x0 + rot[b, 0, 2] * x2) + rot[b, 0, 1] * x1) * hb
            c1 = root[b, 1] + ((rot[b, 1, 0] * x0 + rot[b, 1, 2] * x2) + rot[b, 1, 1] * x1) * hb
            c2 = root[b, 2] + ((rot[b, 2, 0] * x0 + rot[b, 2, 2] * x2) + rot[b, 2, 1] * x1) * hb
            for p in range(4):
                d0 = anchors[b, s, p, 0] - c0
                d1 = anchors[b, s, p, 1] - c1
                d2 = anchors[b, s, p, 2] - c2
                dist = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
                out[b, s, p] = dist > margin * (reach[s, p] * hb)


@jit
def laid_rows(anchors: FloatArray, out: BoolArray) -> None:
    """Walkers whose anchors (B, K: both feet's points' coordinates, flattened) are all
    numbers (:meth:`freewalk.walking.supports.SupportState.laid`): ``out`` (B,) False where
    one is NaN, stopping at the first."""
    for b in range(anchors.shape[0]):
        ok = True
        for k in range(anchors.shape[1]):
            if math.isnan(anchors[b, k]):
                ok = False
                break
        out[b] = ok


@jit
def cut_rows(depth: FloatArray, lost: BoolArray, lift: float, out: BoolArray) -> None:
    """Feet (R,) whose points held on the floor (``depth`` (R, 4) above -``lift``) are all
    out of reach (``lost`` (R, 4)), at least one: the foot takes off
    (:func:`freewalk.walking.supports.analyse`)."""
    for r in range(depth.shape[0]):
        kept = False
        gone = False
        for p in range(4):
            if depth[r, p] > -lift:
                if lost[r, p]:
                    gone = True
                else:
                    kept = True
        out[r] = gone and not kept
