"""From trajectories to joint rotations: the model's angles placed on the standard skeleton.

Mapping (docs/conventions.md gives the same in a table). Joint frames: x forward, y left,
z up at rest; angles in degrees in the paper's signs.

* Root ``Hips`` (the pelvis, Oc): Rz(torsion) Rx(-list) Ry(-tilt) in the body frame. The
  paper's negative torsion brings the left hip forward, its negative list raises the left side
  (the pelvis falls on the swinging side), its negative tilt is a forward tilt.
* ``Spine`` undoes the reference pelvis rotation so the trunk stays upright (what a style
  adds to the pelvis rotations carries the trunk); ``Chest`` turns by the
  thorax torsion (in opposition to the pelvis); ``Neck`` turns back so the head faces the
  walking direction.
* Arms: shoulder flexion Ry(-a) at ``*Arm``, elbow flexion Ry(-a) at ``*ForeArm``.
* Legs (:func:`coach_legs`, :func:`set_legs`): at ``*UpLeg``
  Rx(-/+ adduction) Ry(-hip flexion) Rz(+/- Op), where the adduction
  brings the feet to the step width lcR Tj and Op (3.2) opens the feet outward; knee flexion
  Ry(+a) at ``*Leg``; ankle flexion Ry(-a) at ``*Foot`` (dorsiflexion lifts the toes); toe
  flexion Ry(-a) at ``*ToeBase``.
* Translations (Appendix A) move Oc in the body frame: forward along x, lateral along y,
  vertical along z, each times Tj; Oc rests at Tc above the virtual floor.
"""

from __future__ import annotations

import ctypes
import math
import threading
import weakref
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, IntArray
from freewalk.model.rows import broadcast_shape, contiguous, rows_many, shape_of
from freewalk.model.skeleton import Skeleton, skeleton_rows
from freewalk.model.trajectories import (
    ControlTable,
    GaitCurves,
    Trajectories,
    packed,
    packed_array,
)


def hip_adduction(skeleton: Skeleton, lcr_width: FloatArray, sway: ArrayLike = 0.0
                  ) -> FloatArray:
    """Adduction (degrees, >= 0 brings the foot toward the midline) that puts the feet at the
    step width lcR Tj given the hip joint spacing. ``sway`` (Tj, from the primary adaptation)
    is how far outside its half-width a foot would strike with the plain adduction (negative:
    inside, as the body's sway and the pelvis torsion make it): the leg is adducted by as much
    more, or less, so the feet land lcR Tj apart."""
    half_gap = skeleton.hip_half_width - 0.5 * lcr_width * skeleton.leg_length + np.asarray(
        sway) * skeleton.leg_length
    # (the clip as the minimum of the maximum: the same values, without np.clip's dispatch,
    # 5-8 us of a walker's step)
    ratio = np.minimum(np.maximum(half_gap / skeleton.leg_length, -1.0), 1.0)
    return np.asarray(np.degrees(np.arcsin(ratio)))


def pack(traj: Trajectories) -> tuple[tuple[int, ...], FloatArray]:
    """The batch shape of ``traj`` and its trajectories as one (N, 19) array, in the column
    order of :mod:`freewalk.model.trajectories.kernel` (no copy when ``traj`` is packed already, as
    :func:`freewalk.model.trajectories.evaluate` and :func:`freewalk.model.personify.personify`
    return
    them)."""
    full = packed_array(traj)
    return full.shape[:-1], np.ascontiguousarray(full).reshape(-1, full.shape[-1])


def pelvis_rotation(traj: Trajectories) -> FloatArray:
    """The pelvis in the body frame: Rz(torsion) Rx(-list) Ry(-tilt), (..., 3, 3)."""
    import freewalk.model.pose_kernel as pose_kernel  # numba loads on first use

    shape, rows = pack(traj)
    out = np.empty((*shape, 3, 3))
    pose_kernel.pelvis_rows(rows, out.reshape(-1, 3, 3))
    return out


def local_rotations(
    skeleton: Skeleton,
    traj: Trajectories,
    lcr_width: FloatArray,
    foot_angle: FloatArray,
    trunk_reference: Trajectories | None = None,
    sway: ArrayLike = 0.0,
    turn: ArrayLike = 0.0,
    legs: FloatArray | None = None,
) -> FloatArray:
    """Joint rotations (..., 21, 3, 3); entry 0 is the pelvis in the body frame. The legs are
    the coach legs (:func:`coach_legs` of ``sway`` and ``turn``), or ``legs`` when given.

    The ``Spine`` undoes the pelvis rotation of ``trunk_reference`` (default: of ``traj``):
    given the reference (unpersonified) trajectories, the trunk stays upright through the
    reference pelvis motion and follows what a style adds to it (a forward lean, a limp's
    list). Compiled (:func:`freewalk.model.pose_kernel.local_rows`)."""
    import freewalk.model.pose_kernel as pose_kernel

    shape, rows = pack(traj)
    ref = rows if trunk_reference is None else _rows(pack(trunk_reference), shape, rows.shape)
    q = (coach_legs(skeleton, traj, lcr_width, foot_angle, sway, turn) if legs is None
         else np.asarray(legs, dtype=np.float64))
    q_rows = np.ascontiguousarray(np.broadcast_to(q, (*shape, 2, 7))).reshape(-1, 2, 7)
    out = np.empty((*shape, len(skeleton.joints), 3, 3))
    pose_kernel.local_rows(rows, ref, q_rows, out.reshape(-1, len(skeleton.joints), 3, 3))
    return out


def _rows(packed: tuple[tuple[int, ...], FloatArray], shape: tuple[int, ...],
          rows_shape: tuple[int, ...]) -> FloatArray:
    """A packed (N, 19) table broadcast to the batch ``shape`` of another."""
    own, rows = packed
    if own == shape:
        return rows
    full = np.broadcast_to(rows.reshape(*own, -1), (*shape, rows_shape[-1]))
    return np.ascontiguousarray(full).reshape(rows_shape)


LEG_JOINTS = ("UpLeg", "Leg", "Foot", "ToeBase")


def coach_legs(
    skeleton: Skeleton, traj: Trajectories, lcr_width: FloatArray, foot_angle: FloatArray,
    sway: ArrayLike = 0.0, turn: ArrayLike = 0.0,
) -> FloatArray:
    """The coach legs (5.1 C) as joint angles q (..., 2, 7), radians, in the order of
    :data:`freewalk.walking.ik.DOFS`: hip adduction (to the step width), hip flexion, hip rotation
    (the foot opening Op), knee, ankle and toe flexion, and foot inversion (0: the paper has
    no curve for it; the correction uses it).

    The hips carry the thighs through the pelvis list and torsion (freewalk's extension: the
    paper gives no hip adduction or rotation curve): the thigh keeps its frontal and
    transverse orientation in the body frame while the pelvis rocks and turns above it, and
    only its flexion is taken relative to the pelvis (as the clinical hip flexion is). So a
    supporting foot keeps its heading and stays flat instead of turning with the pelvis, and
    the hip adduction follows the pelvic obliquity as the measured one does (Schwartz 2008:
    stance hip adduction rises with the pelvis on the supporting side).

    The thigh in the body frame is Ry(-tilt) Rx(-s add) Ry(-hip flexion) Rz(s Op + turn);
    relative to the pelvis it is split as Rx(a) Ry(b) Rz(c)
    (:func:`freewalk.model.rotations.xyz_angles`) into adduction -s a, flexion -b and rotation s c
    (compiled: :func:`freewalk.model.pose_kernel.coach_rows`).

    ``turn`` (..., 2) radians is an extra yaw of each foot by its hip rotation, positive to
    the left: the anticipation of a turn (:mod:`freewalk.walking.turning`)."""
    import freewalk.model.pose_kernel as pose_kernel

    shape, rows = pack(traj)
    add = np.broadcast_to(np.asarray(hip_adduction(skeleton, lcr_width, sway),
                                     dtype=np.float64), shape)
    op = np.broadcast_to(np.asarray(foot_angle, dtype=np.float64), shape)
    yaw = np.broadcast_to(np.asarray(turn, dtype=np.float64), (*shape, 2))
    q = np.empty((*shape, 2, 7))
    pose_kernel.coach_rows(rows, np.ascontiguousarray(add).reshape(-1),
                           np.ascontiguousarray(op).reshape(-1),
                           np.ascontiguousarray(yaw).reshape(-1, 2), q.reshape(-1, 2, 7))
    return q


def set_legs(rot: FloatArray, q: FloatArray) -> None:
    """Write the leg joints' local rotations (in place) from angles q (..., 2, 7), radians:
    UpLeg Rx(-s add) Ry(-flex) Rz(s rot), Leg Ry(knee), Foot Ry(-ankle) Rx(-s inversion),
    ToeBase Ry(-toe) (:func:`freewalk.model.pose_kernel.leg_rows`)."""
    import freewalk.model.pose_kernel as pose_kernel

    batch = rot.shape[:-3]
    joints = rot.shape[-3]
    flat = rot.reshape(-1, joints, 3, 3) if rot.flags.c_contiguous else np.ascontiguousarray(
        rot).reshape(-1, joints, 3, 3)
    # (q itself where it has the batch's shape already: a corrected step's legs)
    angles = contiguous(np.asarray(q, dtype=np.float64), (*batch, 2, 7)).reshape(-1, 2, 7)
    pose_kernel.leg_rows(angles, flat)
    if not rot.flags.c_contiguous:  # a copy was written: put it back
        rot[...] = flat.reshape(rot.shape)


def root_offset(skeleton: Skeleton, traj: Trajectories) -> FloatArray:
    """Position of Oc in the body frame relative to the average position on the virtual
    floor (..., 3), metres: Tj (forward, lateral, vertical) + (0, 0, Tc)."""
    tj = skeleton.leg_length
    return np.stack(
        [
            tj * traj["forward"],
            tj * traj["lateral"],
            skeleton.spine_height + tj * traj["vertical"],
        ],
        axis=-1,
    )


class Posed(NamedTuple):
    """The prediction's pass of a batch (leading axes ``...``, :func:`posed`). The
    trajectories it evaluates and personifies on the way are not kept (no caller reads them;
    :func:`freewalk.model.trajectories.evaluate` and :func:`freewalk.model.personify.personify`
    give them)."""

    q: FloatArray
    """(..., 2, 7) the coach legs, radians (5.1 C)."""
    local: FloatArray
    """(..., J, 3, 3) the joints' local rotations; entry 0 the pelvis turned to ``heading``."""
    rel: FloatArray | None
    """(..., J, 3) joint positions relative to the root (None: not kept, ``keep_rel``)."""
    world: FloatArray
    """(..., J, 3, 3) world joint orientations."""
    sites: FloatArray
    """(..., 8, 3) the support sites in the world."""
    root: FloatArray
    """(..., 3) the root in the world (5.1 D)."""
    positions: FloatArray
    """(..., J, 3) the joints in the world: root + H rel."""


_FLOAT64 = np.dtype(np.float64)
_NO_RISE, _NO_UP = np.zeros(1), np.zeros((1, 3))
"""The pass's rise and up without a world floor to ride (never read)."""
NO_CURVES = (False, np.full((1, 2), np.nan), np.zeros((1, 6)), np.zeros((1, 6, 1)),
             np.zeros((1, 6, 1)), np.full((1, 6), np.nan))
"""The pass's gait part when no rows are kept (never read: the pass takes its own scratch)."""


HUGE_PAGE = 2 << 20
"""Bytes of a transparent huge page (x86-64, arm64 with 4 KB pages)."""


KEEP_MAX = 128 << 20
"""Bytes of the largest block kept for the next clip (:data:`CLIP_BLOCKS`; a clip computed as
one chunk, :data:`freewalk.walking.clip.WHOLE_CLIP_CHUNKS` chunks of 4,096 frames, takes
67 MB)."""


class Blocks:
    """Float64 blocks kept from one computation to the next, each given again only once no
    array of it is left (:func:`outputs` takes its arrays from one).

    A library may not set its caller's C library to keep freed memory: glibc returns any
    freed array of more than its largest mmap threshold (32 MB) to the kernel, and the next
    one's first writes pay a page fault and the zeroing of every page (a clip's 40 MB: 3-5 ms
    of a 20 ms clip; a crowd of 100,000's step, 350 MB of outputs: about 240 ms of 430). It
    keeps its own: a block whose arrays are all gone comes back here (its views are of a
    ctypes buffer over the block, whose end, the last view gone, gives it back), and
    :meth:`take` gives the smallest kept block large enough, its pages written already.

    So an array the caller still holds is never written again: a caller who keeps every
    result gets fresh memory each time, one who drops them (a game loop, a clip's chunks
    written out) gets the same blocks back. ``keep`` is how many freed blocks are kept: the
    largest (``largest``: a clip's, whose chunks differ in length) or the last freed (a
    crowd's, whose steps take blocks of two sizes, the pass's and the corrected arrays', two
    of each taking turns: the last freed are those its next steps take); ``limit`` the
    largest block kept, bytes (None: any). Kept blocks live as long as this object: the
    module's :data:`CLIP_BLOCKS` for clips, a crowd's own for its steps
    (:class:`freewalk.walking.crowd.Crowd`: released with it; a block still in use when its
    owner is gone is simply freed at its end)."""

    def __init__(self, keep: int = 1, limit: int | None = None, largest: bool = False,
                 least: int = 0) -> None:
        self.keep = keep
        self.limit = limit
        self.largest = largest
        self.least = least
        """Bytes below which :func:`outputs` takes separate arrays instead of a block."""
        self._free: list[FloatArray] = []
        self._lock = threading.Lock()

    def __reduce__(self) -> tuple[type[Blocks], tuple[int, int | None, bool, int]]:
        """A copy (a crowd's, deep or pickled) keeps no block: its own memory from its
        first step on."""
        return Blocks, (self.keep, self.limit, self.largest, self.least)

    def take(self, count: int) -> FloatArray:
        """A float64 array of ``count`` elements or more: the smallest kept block large
        enough, else a new one; either way given back (:meth:`give`) once no view of it is
        left."""
        with self._lock:
            fits = [i for i, b in enumerate(self._free) if b.size >= count]
            block = self._free.pop(min(fits, key=lambda i: self._free[i].size)) if fits \
                else None
        if block is None:
            block = np.empty(count)
        owner = (ctypes.c_char * block.nbytes).from_address(block.ctypes.data)
        weakref.finalize(owner, _give_back, weakref.ref(self), block)
        out: FloatArray = np.frombuffer(memoryview(owner).cast("B"), dtype=np.float64)
        return out

    def give(self, block: FloatArray) -> None:
        """Keep ``block`` (none of its views left) unless it is above ``limit``; beyond
        ``keep`` blocks the smallest (``largest``) or the one freed first is let go."""
        if self.limit is not None and block.nbytes > self.limit:
            return
        with self._lock:
            self._free.append(block)
            if len(self._free) > self.keep:  # (by index: == on arrays compares elements)
                self._free.pop(min(range(len(self._free)), key=lambda i: self._free[i].size)
                               if self.largest else 0)

    def kept(self) -> int:
        """Bytes held in the blocks kept (none of them in use)."""
        with self._lock:
            return sum(b.nbytes for b in self._free)


def _give_back(pool: weakref.ref[Blocks], block: FloatArray) -> None:
    """A block's last view is gone: back to its pool if that still exists."""
    owner = pool()
    if owner is not None:
        owner.give(block)


_NARROW_NONE = Blocks(keep=0, least=1 << 62)
"""No block: :func:`outputs` of separate arrays (a float32 pass without a crowd's blocks)."""


CLIP_BLOCKS = Blocks(keep=1, limit=KEEP_MAX, largest=True)
"""The block kept for the next clip's chunk (at most one, the largest freed, up to
:data:`KEEP_MAX`: held by the library for the process's life, so capped)."""


def outputs(shape: tuple[int, ...], tails: tuple[tuple[int, ...], ...],
            blocks: Blocks = CLIP_BLOCKS, dtype: np.dtype[Any] = _FLOAT64
            ) -> tuple[FloatArray, ...]:
    """Arrays of ``(*shape, *tail)`` for each of ``tails`` (float64, or ``dtype``: a float32
    crowd's, :func:`posed`), views of one block of
    ``blocks`` starting at a huge page's boundary (a clip's chunk: :data:`CLIP_BLOCKS`; a
    crowd's step: the crowd's own, :func:`posed`).

    The first write to fresh memory costs its page faults and the kernel's zeroing of each
    page: 4.4 KB a frame of a clip's poses, 44 MB for 10 s at 1000 Hz, about 8 ms of the
    pass's 18 in separate arrays, where those under 4 MB (the sites, the coach legs, the root)
    take a fault a 4 KB page. In one allocation (NumPy advises huge pages for any of 4 MB or
    more) every page written is a huge one, the block's first 2 MB boundary on (the pages
    before it and the slack after the arrays, up to 4 MB, are never touched, so never
    backed): 22 faults instead of about 2,700, the zeroing alone left (measured: 3.4 ms
    instead of 6.0 for the same bytes written once at a stride of 4 KB). The arrays share the
    block: a view of one keeps all of it (a clip's fields are kept together). The block is
    :meth:`Blocks.take`'s: one of an earlier clip (or step) whose arrays are all gone, where
    there is one large enough, its pages written already (no zeroing at all). Arrays of
    fewer than ``blocks.least`` bytes in all are separate ones (a small crowd's step, a
    Walker's: see :data:`freewalk.walking.crowd.CROWD_BLOCK_MIN`)."""
    # (the total by products in loops first, without math.prod's two calls a tail: a
    # Walker's step takes separate arrays)
    n = 1
    for d in shape:
        n *= d
    total = 0
    for t in tails:
        size = n
        for d in t:
            size *= d
        total += size
    size_of = dtype.itemsize
    if size_of * total < blocks.least:
        return tuple([np.empty((*shape, *t), dtype=dtype) for t in tails])
    sizes = [math.prod(shape) * math.prod(t) for t in tails]
    doubles = blocks.take(-(-total * size_of // 8) + 2 * HUGE_PAGE // 8)
    block = doubles if dtype is _FLOAT64 else doubles.view(dtype)
    at = (-block.ctypes.data % HUGE_PAGE) // size_of
    out = []
    for size, tail in zip(sizes, tails, strict=True):
        out.append(block[at:at + size].reshape(*shape, *tail))
        at += size
    return tuple(out)


def posed(skeleton: Skeleton, table: ControlTable, t: ArrayLike, vr: ArrayLike,
          stance: ArrayLike, alpha: FloatArray, beta: FloatArray, noise: FloatArray,
          noisy: IntArray, lcr_width: ArrayLike, foot_angle: ArrayLike, sway: ArrayLike,
          turn: ArrayLike, heading: FloatArray, height: ArrayLike, tcp: ArrayLike,
          lane: ArrayLike, private: bool, position: FloatArray, up: FloatArray,
          rise: ArrayLike | None = None, curves: GaitCurves | None = None,
          keep_rel: bool = True, adduction: FloatArray | None = None,
          blocks: Blocks | None = None, dtype: np.dtype[Any] = _FLOAT64) -> Posed:
    """The prediction's pass (5.1 A-D) in one compiled kernel over the batch
    (:mod:`freewalk.model.fused_kernel`): the trajectories at left-leg time ``t`` (t%), VR
    ``vr`` (the gait's VR shape) and Ds% ``stance`` (:func:`freewalk.model.trajectories.evaluate`),
    personified by the packed tables ``alpha``, ``beta`` and ``noise`` with its column flags
    ``noisy`` (:func:`freewalk.model.personify.personify`,
    :func:`freewalk.model.personify.noise_table`), the coach legs of ``lcr_width``,
    ``foot_angle``, ``sway`` and ``turn`` (:func:`coach_legs`), the local rotations with the
    trunk on the reference pelvis (:func:`local_rotations`) and the pelvis turned by
    ``heading`` (..., 3, 3), then forward kinematics from the origin
    (:func:`freewalk.model.skeleton.forward_kinematics`) and the support sites
    (:func:`freewalk.model.skeleton.site_positions`), and the root on the path (5.1 D:
    :func:`freewalk.model.fused_kernel.root_row`; bodies of ``height`` metres, TcP ``tcp``,
    ``lane`` metres to the left, ``private`` or public, the path's frame at ``position``
    (..., 3) turned by ``heading``, raised by ``rise`` metres along ``up`` (..., 3) where a
    world floor carries the body) with the joints and sites placed on it
    (:func:`freewalk.model.skeleton.placed`). The same values as those functions called one
    after the other.

    ``curves`` (a crowd's, one row per batch row) keeps what the trajectories take from each
    row's gait between calls (:class:`~freewalk.model.trajectories.GaitCurves`); without
    it (or when it is not of this table and batch) the pass computes that part once for each
    run of rows at the same gait. The same values either way.

    ``blocks`` puts the outputs (and ``rel``) in one block of that pool (:func:`outputs`:
    :data:`CLIP_BLOCKS` for a clip's chunk, whose arrays are written once and kept; a crowd's
    own for its step, whose poses the caller dropped: it writes the memory of an earlier
    step's, never that of a pose still held); without it they are separate arrays. Without
    ``keep_rel`` the joints' positions relative to the root stay in the pass's scratch
    (``Posed.rel`` is None: where only the placed joints are read, as without correction).

    ``adduction``: :func:`hip_adduction` of ``lcr_width`` and ``sway`` where the caller
    holds it already (a crowd's step at an unchanged gait); computed here without it.

    ``dtype`` float32 (a float32 crowd's step, :class:`freewalk.walking.crowd.Crowd`'s
    ``precision``) stores the coach legs, the local rotations, the world orientations, the
    sites and the placed joints as float32, half the bytes: the trajectories, the coach legs
    and the local rotations are computed in float64 as always; each joint's rotation is its
    parent's as stored times its local rotation in float32 arithmetic, and so is each site's
    offset turned by its joint's orientation (the skeleton's offsets rounded to float32;
    docs/performance.md "Session 23"); the root and the relative positions are kept in
    float64 (so a joint's error is its own rounding, not the root's: within 0.5 mm up to 16
    km from the origin, see docs/performance.md "Session 22")."""
    import freewalk.model.fused_kernel as fused_kernel  # numba loads on first use
    from freewalk.model.personify import table_rows

    # (np.asarray and shape_of inlined in comprehensions: one call each, not one an array)
    heading, a, b, nz, yaw = [
        x if type(x) is np.ndarray and x.dtype is _FLOAT64 else np.asarray(x, dtype=np.float64)
        for x in (heading, alpha, beta, noise, turn)]
    shape = broadcast_shape(
        heading.shape[:-2], a.shape[:-1], b.shape[:-1], nz.shape[:-1], yaw.shape[:-1],
        position.shape[:-1], up.shape[:-1],
        *[x.shape if type(x) is np.ndarray else np.shape(x) for x in (
            t, vr, stance, lcr_width, foot_angle, sway, height, tcp, lane)],
        () if rise is None else shape_of(rise))
    n = math.prod(shape)

    parents, offsets, site_joint, site_offsets = skeleton_rows(skeleton)
    if dtype is not _FLOAT64:  # (the sites' products in float32: fk_kernel.site_at's types)
        site_offsets = site_offsets.astype(dtype)
    joints = parents.shape[0]
    tails = ((2, 7), (joints, 3, 3), (joints, 3, 3), (site_joint.shape[0], 3), (3,),
             (joints, 3))
    # (without keep_rel, rel is one row of scratch, see freewalk.model.fused_kernel)
    rel_shape = (*shape, joints, 3) if keep_rel else (1, joints, 3)
    if dtype is not _FLOAT64:  # (the root and rel stay float64: the narrow ones alone)
        q, local, world, sites, positions = outputs(
            shape, tails[:4] + tails[5:], blocks or _NARROW_NONE, dtype)
        root, rel = np.empty((*shape, 3)), np.empty(rel_shape)
    elif blocks is not None:
        q, local, world, sites, root, positions, *kept = outputs(
            shape, tails + (((joints, 3),) if keep_rel else ()), blocks)
        rel = kept[0] if keep_rel else np.empty(rel_shape)
    else:  # (separate arrays: a part of a crowd's step taken again in halves)
        q, local, world, sites, root, positions = (np.empty((*shape, *t)) for t in tails)
        rel = np.empty(rel_shape)
    gait = NO_CURVES if curves is None or not curves.fits(table, n) else (
        True, curves.key, curves.blend, curves.t, curves.y, curves.trig)
    sh = shape
    (t_rows, vr_rows, stance_rows, add_rows, angle_rows, yaw_rows, heading_rows, height_rows,
     tcp_rows, lane_rows, position_rows, *raised) = rows_many(
        sh, (t, ()), (vr, ()), (stance, ()),
        (hip_adduction(skeleton, np.asarray(lcr_width), sway) if adduction is None
         else adduction, ()), (foot_angle, ()), (yaw, (2,)), (heading, (3, 3)), (height, ()),
        (tcp, ()), (lane, ()), (position, (3,)),
        *(() if rise is None else ((rise, ()), (up, (3,)))))
    # (a batch of one axis: its outputs are the kernel's rows already, no reshape's call)
    one = sh[:1] and not sh[1:]
    fused_kernel.pass_rows(
        n, *packed(table), t_rows, vr_rows, stance_rows, *gait,
        # (a table that is its rows already, (1, 19) or (N, 19) as a Walker's and a crowd's
        # are, itself: no table_rows call, whose rows are the same values)
        *[x if x.ndim == 2 and (x.shape[0] == 1 or x.shape[0] == n) and x.flags.c_contiguous
          else table_rows(x, sh) for x in (a, b, nz)], noisy, add_rows, angle_rows,
        yaw_rows, heading_rows, parents, offsets, site_joint, site_offsets, height_rows,
        skeleton.leg_length, tcp_rows, lane_rows, private, position_rows, rise is not None,
        *(raised or (_NO_RISE, _NO_UP)),
        *((q, local, rel, world, sites, root, positions) if one else (
            q.reshape(n, 2, 7), local.reshape(n, joints, 3, 3), rel.reshape(-1, joints, 3),
            world.reshape(n, joints, 3, 3), sites.reshape(n, -1, 3), root.reshape(n, 3),
            positions.reshape(n, joints, 3))))
    return Posed(q, local, rel if keep_rel else None, world, sites, root, positions)
