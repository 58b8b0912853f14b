"""One pass of the paper's functional diagram (Fig. 9): prediction then correction -> Pose.

:func:`pose_at` runs the prediction (:func:`freewalk.walking.predict.predict`, 5.1 A-D), the
support analysis and correction (:func:`freewalk.walking.correct.correct`, 5.1 E and 5.2),
puts the corrected legs on the skeleton and returns the :class:`~freewalk.walking.records.Pose`.
The batch axis is always first: the walkers of a crowd's step, or the frames of one walker's
chunk of a clip (``frames=True``), which the correction sees as its time axis.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.frozen import built, evolve
from freewalk.model.floor import LevelFloor
from freewalk.model.motor import LEG_FRACTION
from freewalk.model.personify import noise_table
from freewalk.model.pose import NO_CURVES, Blocks, outputs
from freewalk.model.rows import as_rows, contiguous, rows_view
from freewalk.model.skeleton import JOINT_INDEX, skeleton_rows
from freewalk.model.trajectories import packed
from freewalk.paths import LinePath
from freewalk.walking.correct import correct
from freewalk.walking.options import WalkOptions
from freewalk.walking.predict import UNIT_SKELETON, Prediction, Walkers, predict, step_adduction
from freewalk.walking.records import Moment, Pose, WalkerModel
from freewalk.walking.supports import FEET_JOINTS, LIFT, ROLL_EASE, SupportState, unlaid_step

LEG_CHAIN = tuple(JOINT_INDEX[side + name] for side in ("Left", "Right")
                  for name in ("UpLeg", "Leg", "Foot", "ToeBase"))
"""The joints whose world placement the correction changes."""
ITERATIONS = 6
"""Iterations of the correction's IK solve per step (5.2)."""
_FLOAT64 = np.dtype(np.float64)


def pose_at(model: WalkerModel, options: WalkOptions, moment: Moment,
            support: SupportState | None = None, walkers: Walkers | None = None,
            frames: bool = False, iterations: int = ITERATIONS,
            blocks: Blocks | None = None, dtype: np.dtype[Any] = _FLOAT64
            ) -> tuple[Pose, SupportState]:
    """Prediction then correction (5.1, 5.2) at ``moment``.

    The batch is either walkers (one frame: ``frames=False``) or the frames of one walker
    (``frames=True``, chronological, ``walkers`` selecting it). ``support`` carries the support
    analysis between calls; the new one is returned with the pose (constraint 0 lays no
    anchors: a walker switched from it to another constraint starts its support analysis
    afresh, :meth:`~freewalk.walking.supports.SupportState.restarted`).

    ``blocks``: where a crowd's step takes its large arrays (the crowd's own, kept from step to
    step: :class:`~freewalk.model.pose.Blocks`); a block is written again only once no array
    of its step is held, so a pose the caller keeps is never overwritten.

    A step of walkers at constraint 0 is one compiled call where :func:`step0` takes it (the
    same values). ``dtype`` float32 (a float32 crowd's step at constraint 0) stores the pose's
    joints, rotations, sites and coach legs as float32 (:func:`freewalk.model.pose.posed`);
    :func:`step0` does not take it."""
    if options.constraint == 0 and walkers is None and not frames and dtype is _FLOAT64:
        done = step0(model, options, moment, support, blocks)
        if done is not None:
            return done
    pred = predict(model, options, moment, walkers, frames, blocks, dtype)
    prev = support if support is not None else \
        SupportState.empty(() if frames else pred.arc.shape)
    if options.constraint != 0:
        # a walker coming from constraint 0 (which lays no anchors) starts its support
        # analysis afresh, as a new walker does
        prev = prev.restarted()
    if options.constraint == 0 and not frames:
        # (one frame of walkers whose legs are their coach's: its supports without a frame
        # axis, nor a correction's record)
        contact, active, state = unlaid_step(pred, prev, options.phases)
        residual = np.zeros(pred.arc.shape)
    else:
        corr = correct(pred if frames else _frames_first(pred), prev, options.constraint,
                       options.phases, iterations)
        # (each walker's or frame's own of the correction's arrays, in one comprehension:
        # the frame axis of one dropped for walkers; an array indexed as it is, without
        # asarray)
        own: list[Any] = [
            np.asarray(a) if frames else a[0] if type(a) is np.ndarray else np.asarray(a)[0]
            for a in (corr.contact, corr.support, corr.residual, corr.dz, corr.q, corr.trig)
            if a is not None]
        contact, active, residual = own[:3]
        state = corr.state
    local, root, rel, world, sites = pred.local, pred.root, pred.rel, pred.world, pred.sites
    positions = pred.positions
    if options.constraint != 0:
        dz, q, trig = own[3:]  # (the solve's trig: at constraint > 0)
        root = root + dz[..., None] * pred.frame.up
        # only the legs changed: recompute their joints
        assert rel is not None  # (kept with a correction: predict)
        # (a crowd's step: the corrected sites and joints in a block of its own too)
        batch, joints = rel.shape[:-2], rel.shape[-2]
        sites, positions = (np.empty((*batch, pred.sites.shape[-2], 3)),
                            np.empty((*batch, joints, 3))) if blocks is None or frames \
            else outputs(batch, ((pred.sites.shape[-2], 3), (joints, 3)), blocks)
        _legs_again(q, trig, local, rel, world, root, pred.heights, sites, positions)
    # (every field given, without the frozen dataclass's __init__: as :func:`step0`)
    pose = built(
        Pose, time=np.asarray(moment.time, dtype=np.float64),
        positions=positions,
        rotations=world, local=local, sites=sites, phase=pred.cycle.phase,
        support=pred.cycle.support, double_support=pred.cycle.double_support,
        gait=moment.gait, contact=contact.astype(bool),
        active_support=np.asarray(active, dtype=np.intp), residual=residual,
        coach=pred.q_coach, progress=pred.arc,
    )
    return pose, state


STEP0_ROWS = 1024
"""Walkers below which :func:`step0` takes a step (the prediction's pass is serial there,
:data:`freewalk.model.fused_kernel.PARALLEL_ROWS`; its outputs separate arrays, below
:data:`freewalk.walking.crowd.CROWD_BLOCK_MIN`)."""
_BOOL = np.dtype(np.bool_)
_TJ = UNIT_SKELETON.leg_length
"""The unit skeleton's leg length (a property: read once)."""


def _rows_of(n: int, *xs: object) -> bool:
    """Whether each of ``xs`` is a C-contiguous float64 array of shape (n,)."""
    shape = (n,)
    for x in xs:
        if not (type(x) is np.ndarray and x.dtype is _FLOAT64 and x.shape == shape
                and x.flags.c_contiguous):
            return False
    return True


def _tables_of(n: int, *xs: FloatArray) -> bool:
    """Whether each of ``xs`` is a packed table the pass takes as its rows: C-contiguous
    float64 (1, C) or (n, C)."""
    for x in xs:
        if not (type(x) is np.ndarray and x.dtype is _FLOAT64 and x.ndim == 2
                and (x.shape[0] == 1 or x.shape[0] == n) and x.flags.c_contiguous):
            return False
    return True


def _carried_of(state: SupportState, n: int) -> bool:
    """Whether the support state's contacts (n, 2) bool, anchors (n, 2, 4, 3), headings and
    start times (n, 2) float64 are C-contiguous arrays of those shapes."""
    feet = (n, 2)
    for x, shape, dtype in ((state.contact, feet, _BOOL), (state.anchors, (n, 2, 4, 3),
                                                           _FLOAT64),
                            (state.heading, feet, _FLOAT64), (state.start_time, feet, _FLOAT64)):
        if not (type(x) is np.ndarray and x.dtype == dtype and x.shape == shape
                and x.flags.c_contiguous):
            return False
    return True


def _pass_floats() -> int:
    """Float64 values a walker of the prediction's pass writes out (the coach legs, the
    local and world rotations, the sites, the root and the joints:
    :func:`freewalk.model.pose.posed`'s outputs)."""
    parents, _, site_joint, _ = skeleton_rows(UNIT_SKELETON)
    joints, sites = parents.shape[0], site_joint.shape[0]
    return 2 * 7 + 2 * joints * 9 + sites * 3 + 3 + joints * 3


_PASS_BYTES = 8 * _pass_floats()
"""Bytes of a walker's pass outputs: a crowd takes them from its blocks from
``Blocks.least`` on (:func:`freewalk.model.pose.outputs`), which :func:`step0` leaves to
the pass."""


def step0(model: WalkerModel, options: WalkOptions, moment: Moment,
          support: SupportState | None, blocks: Blocks | None = None
          ) -> tuple[Pose, SupportState] | None:
    """:func:`pose_at` of one frame of every walker at constraint 0 in one compiled call
    (:func:`freewalk.walking.step0_kernel.step0_rows`: the cycle state, the arc length and
    the path's frame, the prediction's pass, the virtual floor and
    :func:`~freewalk.walking.supports.unlaid_step`'s support analysis): the same pose and
    support state, bit for bit, without the glue between those stages. None where the step
    is not one it takes (a path other than the straight line, a world floor, a batch of
    :data:`STEP0_ROWS` or more, one whose outputs would be in a block of ``blocks``, arrays
    not in the kernel's layout, an arc length that is not finite): :func:`pose_at` then
    takes the stages one by one."""
    h = model.heights
    n = h.shape[0]
    gait, person, adapt = moment.gait, moment.person, moment.adapt
    if n >= STEP0_ROWS or type(options.path) is not LinePath or options.floor is not None \
            or (blocks is not None and _PASS_BYTES * n >= blocks.least):
        return None
    prev = support if support is not None else SupportState.empty((n,))
    alpha, beta = person.packed("alpha"), person.packed("beta")
    noise, noisy = noise_table(person.packed("noise_amplitude") if person.noisy else None,
                               moment.noise_clock, model.seeds, (n,))
    adduction = step_adduction(gait, adapt)
    if not (_rows_of(n, moment.t_pct, gait.vr_shape, gait.stance_fraction, moment.d_pers,
                     options.start, h, adduction, gait.foot_angle, adapt.tcp, options.lane)
            and _tables_of(n, alpha, beta, noise) and _carried_of(prev, n)):
        return None
    import freewalk.walking.step0_kernel as step0_kernel  # numba loads on first use

    table = model.table
    curves = moment.curves
    kept: tuple[bool, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray] = \
        NO_CURVES if curves is None or not curves.fits(table, n) else (
            True, curves.key, curves.blend, curves.t, curves.y, curves.trig)
    parents, offsets, site_joint, site_offsets = skeleton_rows(UNIT_SKELETON)
    left, right = FEET_JOINTS
    (finite, wrote, phase, in_support, both, arc, q, local, world, sites, positions, contact,
     anchors, headings, active, start_time) = step0_kernel.step0_rows(
        moment.t_pct, gait.vr_shape, gait.stance_fraction, moment.d_pers, options.start,
        LEG_FRACTION, *packed(table), *kept, alpha, beta, noise, noisy, adduction,
        gait.foot_angle, np.zeros((n, 2)), parents, offsets, site_joint, site_offsets, h,
        _TJ, adapt.tcp, options.lane, not options.public_path, options.phases, LIFT,
        prev.contact, prev.anchors, prev.heading, prev.start_time, float(moment.time), left,
        right, ROLL_EASE)
    if not finite:
        return None
    pose = built(
        Pose, time=np.asarray(moment.time, dtype=np.float64), positions=positions,
        rotations=world, local=local, sites=sites, phase=phase, support=in_support,
        double_support=both,
        gait=gait, contact=contact.astype(bool), active_support=active,
        residual=np.zeros(arc.shape), coach=q, progress=arc)
    state = evolve(prev, contact=contact, anchors=anchors if wrote else prev.anchors,
                   heading=headings if wrote else prev.heading,
                   blocked=np.zeros(contact.shape, dtype=bool), in_support=in_support,
                   start_time=start_time, last_q=q)
    return pose, state


_LEG_CHAIN_ROWS = np.asarray(LEG_CHAIN, dtype=np.int64)
"""The leg chain's joints as the FK update takes them (converted once)."""


def _rows_as(xs: tuple[tuple[FloatArray, tuple[int, ...]], ...], n: int) -> bool:
    """Whether each array of ``xs`` is a C-contiguous float64 array of shape ``(n, *tail)``
    (its tail given with it)."""
    for x, tail in xs:
        if not (type(x) is np.ndarray and x.dtype is _FLOAT64 and x.shape == (n, *tail)
                and x.flags.c_contiguous):
            return False
    return True


def _legs_again(q: FloatArray, trig: FloatArray, local: FloatArray, rel: FloatArray,
                world: FloatArray, root: FloatArray, heights: FloatArray, sites: FloatArray,
                positions: FloatArray) -> None:
    """The corrected legs put on the skeleton in one pass over the rows
    (:func:`freewalk.model.pose_kernel.corrected_rows`): their local rotations from the
    corrected angles ``q`` (..., 2, 7) and the cosines and sines of those angles ``trig``
    (..., 2, 7, 2: the solve's, :attr:`~freewalk.walking.correct.Correction.trig`) written
    into ``local`` (as :func:`~freewalk.model.pose.set_legs` from ``q`` alone), the leg
    chain's joints of ``rel`` and ``world`` recomputed in place from them for H = 1 m (as
    :func:`~freewalk.model.skeleton.forward_kinematics`'s update), the support sites placed
    on the body of ``heights`` at ``root`` into ``sites`` (as
    :func:`~freewalk.model.skeleton.site_positions` then
    :func:`~freewalk.model.skeleton.placed`) and every joint placed into ``positions`` (as
    :func:`~freewalk.model.skeleton.placed` of ``rel``): the same bits as those calls one
    after the other. ``sites`` and ``positions`` are C-contiguous; an array of the others
    that is not is written through a contiguous copy."""
    import freewalk.model.pose_kernel as pose_kernel  # numba loads on first use

    parents, offsets, site_joint, site_offsets = skeleton_rows(UNIT_SKELETON)
    batch, joints = rel.shape[:-2], rel.shape[-2]
    if batch[:1] and not batch[1:] and _rows_as(
            ((q, (2, 7)), (trig, (2, 7, 2)), (local, (joints, 3, 3)), (rel, (joints, 3)),
             (world, (joints, 3, 3)), (root, (3,)), (heights, ())), batch[0]):
        # (a batch of one axis whose arrays are the kernel's rows already: a Walker's step,
        # a crowd's; sites and positions are always so)
        pose_kernel.corrected_rows(q, trig, local, parents, offsets, _LEG_CHAIN_ROWS,
                                   site_joint, site_offsets, root, heights, rel, world, sites,
                                   positions)
        return
    n = math.prod(batch)
    flat = [rows_view(a, n, a.shape[len(batch):]) for a in (local, rel, world)]
    pose_kernel.corrected_rows(
        contiguous(np.asarray(q, dtype=np.float64), (*batch, 2, 7)).reshape(n, 2, 7),
        contiguous(np.asarray(trig, dtype=np.float64), (*batch, 2, 7, 2)).reshape(n, 2, 7, 2),
        flat[0], parents, offsets, _LEG_CHAIN_ROWS, site_joint, site_offsets,
        as_rows(root, batch, (3,)), as_rows(heights, batch), flat[1], flat[2],
        sites.reshape(n, len(site_joint), 3), positions.reshape(n, joints, 3))
    for a, f in zip((local, rel, world), flat, strict=True):
        if not a.flags.c_contiguous:  # a copy was written: put it back
            a[...] = f.reshape(a.shape)


def _frames_first(pred: Prediction) -> Prediction:
    """The prediction of one frame of a batch of walkers with a frame axis of one put first
    (the correction's time axis)."""
    floor = pred.floor
    if isinstance(floor, LevelFloor):
        floor = built(LevelFloor, z=np.asarray(floor.z)[None])
    c = pred.cycle
    return evolve(
        pred, time=np.asarray(pred.time).reshape(1), heights=pred.heights[None],
        cycle=type(c)(c.phase[None], c.support[None], c.double_support[None],
                      c.single_support[None]),
        stance=pred.stance[None], q_coach=pred.q_coach[None], local=pred.local[None],
        root=pred.root[None], rel=None if pred.rel is None else pred.rel[None],
        positions=pred.positions[None],
        world=pred.world[None], sites=pred.sites[None], arc=pred.arc[None], floor=floor,
        ride=None if pred.ride is None else pred.ride[None],
        stride=None if pred.stride is None else pred.stride[None])
