"""Correction by inverse kinematics (5.2), batched over any leading axes.

The unknowns are the two legs' joint angles q = (hip adduction, hip flexion, hip rotation,
knee flexion, ankle flexion, toe flexion, foot inversion) for the left and right leg, and,
"where allowed", a vertical offset dz of the pelvis (the paper keeps the pelvis out of the
correction; freewalk lets it drop a little when a leg cannot reach, with a strong damping so
the legs do the work). Foot inversion is freewalk's: without it the leg cannot rest a foot
flat on its sole when the knee's axis is tilted (a crouch on a tight turn).

Each iteration applies

    delta_q = J+ delta_x + (I - J+ J) z,

the pseudo-inverse solution of the main task (the support constraints) plus a secondary task z
projected on the main task's null space. J+ is the damped pseudo-inverse
(J^T W J + lambda^2 I)^-1 J^T W, stable near singularities (a straight knee); z is proportional
to the divergence from the coach legs (q_coach - q), so whatever the constraints leave free
keeps the personification. Joint limits are enforced after every iteration, and each step is
bounded (a trust region), so the knee never snaps through full extension.

The arithmetic (forward kinematics, task errors, Jacobian, the damped solve) is compiled by
numba, one batch row at a time, in :mod:`freewalk.walking.ik_kernel`
(:func:`solve_frames`: a chunk's frames in order, each from the frame before's legs); this
module holds the model's names and constants and flattens the batch for it.
tests/reference_ik.py is the same mathematics in batched NumPy, the second implementation the
tests compare against.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.frozen import built
from freewalk.model.motor import LEG_FRACTION
from freewalk.model.rows import contiguous
from freewalk.model.skeleton import JOINT_INDEX, Skeleton

DOFS = ("hip_adduction", "hip_flexion", "hip_rotation", "knee_flexion", "ankle_flexion",
        "toe_flexion", "foot_inversion")
N_DOF = len(DOFS)
LIMITS_DEG = np.array([(-25.0, 25.0), (-42.0, 120.0), (-40.0, 40.0), (0.5, 140.0),
                       (-50.0, 40.0), (-15.0, 70.0), (-10.0, 20.0)])
"""Joint limits, degrees, in the order of :data:`DOFS`. Hip flexion is in the model's
convention (the clinical angle minus the pelvis tilt offset P, about 12 deg): its -42 deg is
about 30 deg of clinical hip extension, the normal passive range. Foot inversion (the
subtalar joint, a roll about the foot's long axis; negative: eversion) has no curve in the
paper: the coach keeps it at 0 and the correction uses it to rest a foot flat on its sole."""
_FLOAT64 = np.dtype(np.float64)
SIDES = np.array([1.0, -1.0])
"""+1 left, -1 right."""
DOF_STIFFNESS = np.array([2.0, 1.0, 10.0, 1.0, 1.0, 10.0, 4.0])
"""Relative damping of each DOF in the damped pseudo-inverse."""
POLISH = 1
"""Last iterations of a solve that refine the main task only (see :func:`solve`): the last
one (two until session 20, when a warm frame's solve went from three iterations to two)."""
POLISH_DAMPING = 0.1
"""Damping of those iterations, relative to the others."""
DZ_LIMIT = 0.08
"""Largest pelvis drop or rise the correction may use, in leg lengths."""
STEP_LIMIT = 0.15
"""Largest change of a joint angle in one iteration, radians (the trust region)."""
DZ_STEP = 0.02
"""Largest change of the pelvis offset in one iteration, metres."""


@dataclass(frozen=True)
class LegGeometry:
    """Rest offsets of the leg chain for a unit-height body, (2 sides, 3) each."""

    hip: FloatArray
    knee: FloatArray
    ankle: FloatArray
    toe: FloatArray
    heel_site: FloatArray
    base_site: FloatArray
    extremity_site: FloatArray

    @staticmethod
    def of(unit: Skeleton) -> LegGeometry:
        j = JOINT_INDEX
        idx, offs = unit.site_offsets()
        off = unit.offsets

        def both(name: str) -> FloatArray:
            return np.stack([off[j["Left" + name]], off[j["Right" + name]]])

        return LegGeometry(
            hip=both("UpLeg"), knee=both("Leg"), ankle=both("Foot"), toe=both("ToeBase"),
            heel_site=np.stack([offs[0], offs[4]]), base_site=np.stack([offs[1], offs[5]]),
            extremity_site=np.stack([offs[3], offs[7]]),
        )

    @cached_property
    def packed(self) -> FloatArray:
        """(7, 2, 3) the offsets in the order of the fields, as the kernels take them."""
        return np.ascontiguousarray(np.stack(
            [self.hip, self.knee, self.ankle, self.toe, self.heel_site, self.base_site,
             self.extremity_site]), dtype=np.float64)

    @cached_property
    def thigh(self) -> FloatArray:
        """(2,) each thigh's length, hip to knee, for a unit-height body."""
        return np.asarray(np.linalg.norm(self.knee, axis=-1))

    @cached_property
    def shank(self) -> FloatArray:
        """(2,) each shank's length, knee to ankle, for a unit-height body."""
        return np.asarray(np.linalg.norm(self.ankle, axis=-1))

    @cached_property
    def leg(self) -> FloatArray:
        """(2,) each leg's full length, hip to ankle, for a unit-height body."""
        return np.asarray(self.thigh + self.shank)

    @cached_property
    def site_reach(self) -> FloatArray:
        """(2, 4) each leg's reach, hip to its heel, base, toe and extremity sites, for a
        unit-height body (the leg's length and the site's distance from the ankle)."""
        to_site = np.stack([self.heel_site, self.base_site, self.toe,
                            self.toe + self.extremity_site], axis=-2)  # (2, 4, 3)
        return np.asarray(self.leg[:, None] + np.linalg.norm(to_site, axis=-1))

    @cached_property
    def heel_ball_reach(self) -> FloatArray:
        """(2, 2) the same, to the heel and to the ball (the toe joint), C-contiguous."""
        to_site = np.stack([self.heel_site, self.toe], axis=-2)  # (2, 2, 3) from the ankle
        return np.ascontiguousarray(self.leg[:, None] + np.linalg.norm(to_site, axis=-1),
                                    dtype=np.float64)


@dataclass(frozen=True)
class LegState:
    """Forward kinematics of both legs: world positions (..., 2, 3) and frames."""

    sites: FloatArray
    """(..., 2, 4, 3): heel, base, toe, extremity of each foot."""
    foot_x: FloatArray
    """(..., 2, 3): the foot's long axis (parallel to the sole)."""
    toe_x: FloatArray
    """(..., 2, 3): the toe segment's long axis (toe to extremity)."""
    foot_y: FloatArray
    """(..., 2, 3): the foot's transverse axis (its vertical component: the foot's roll)."""
    axes: FloatArray
    """(..., 2, 7, 3): world rotation axis of each DOF (signed)."""
    pivots: FloatArray
    """(..., 2, 7, 3): world position of each DOF's joint."""


@dataclass(frozen=True)
class Tasks:
    """The main task (support constraints, 4.3) for a batch; weights 0 switch a row off.

    * ``point``: (..., 2, 4, 3) world targets of the support sites, ``point_w`` (..., 2, 4):
      the site is held at the target (constraints 3, 4, 5).
    * ``height``: (..., 2, 4) floor heights, ``height_w``: only the site's height is held
      (constraints 1, 2).
    * ``pitch``: (..., 2) target vertical component of the foot's long axis (0 = flat on a
      horizontal floor), ``pitch_w``.
    * ``lateral``: (..., 2, 3) a horizontal vector the foot's long axis must stay
      perpendicular to (fixed yaw, constraints 3, 4, 5), ``yaw_w``; ``toe_yaw`` (..., 2) in
      [0, 1] moves that axis from the foot's (0) to the toe segment's (1): a foot rolled onto
      its toes holds the heading of the part that is on the floor.
    * ``roll``: (..., 2) target vertical component of the foot's transverse axis (0: level
      across), ``roll_w``: a foot flat on the floor rests on its sole, not on its edge (its
      four support points lie on one line, so they leave the roll free).
    """

    point: FloatArray
    point_w: FloatArray
    height: FloatArray
    height_w: FloatArray
    pitch: FloatArray
    pitch_w: FloatArray
    lateral: FloatArray
    yaw_w: FloatArray
    toe_yaw: FloatArray
    roll: FloatArray
    roll_w: FloatArray


@dataclass(frozen=True)
class Solution:
    q: FloatArray
    """(..., 2, 7) corrected joint angles, radians."""
    dz: FloatArray
    """(...) pelvis vertical offset, metres."""
    residual: FloatArray
    """(...) largest remaining error of the main task, metres (or radians for orientation)."""




def _arrays(*values: tuple[ArrayLike, int]) -> tuple[tuple[int, ...], list[FloatArray]]:
    """The common batch shape of ``values`` (each an array and its number of trailing,
    per-row axes) and the values as float64 arrays."""
    # (np.asarray inlined: the array itself, without the call, where it is float64 already)
    arrays = [v if type(v) is np.ndarray and v.dtype is _FLOAT64
              else np.asarray(v, dtype=np.float64) for v, _ in values]
    leads = {a.shape[: a.ndim - t] for a, (_, t) in zip(arrays, values, strict=True)}
    batch = leads.pop() if len(leads) == 1 else np.broadcast_shapes(*leads)
    return batch, arrays


def _rows(a: FloatArray, batch: tuple[int, ...], trailing: int) -> FloatArray:
    """``a`` broadcast to ``batch`` leading axes and flattened to (N, *its trailing axes),
    C-contiguous (the one layout the kernels are compiled for)."""
    tail = a.shape[a.ndim - trailing:]
    if a.shape[: a.ndim - trailing] != batch:
        a = np.broadcast_to(a, (*batch, *tail))
    elif a.flags.c_contiguous:  # (as it is: no ascontiguousarray call)
        return a.reshape(-1, *tail) if a.size else a.reshape(math.prod(batch), *tail)
    return np.ascontiguousarray(a).reshape(math.prod(batch), *tail)


def _rotation_rows(a: FloatArray, batch: tuple[int, ...]) -> FloatArray:
    """Rotations ``a`` (*batch, 3, 3) as (N, 3, 3) rows: a view where each matrix is
    C-contiguous and the rows are at one stride (the pelvis of a pose's local rotations,
    ``local[..., 0, :, :]``: its (N, 3, 3) rows 21 matrices apart, which the kernels read
    where they are instead of a copy of 0.7 MB a step of 10,000 walkers), else (a broadcast
    or read-only array too) as :func:`_rows` gives them."""
    if a.shape[:-2] == batch and a.strides[-2:] == (24, 8) and a.flags.writeable:
        view = a.reshape(math.prod(batch), 3, 3)
        if np.may_share_memory(view, a):  # (a reshape that needed no copy)
            return view
    return _rows(a, batch, 2)


def leg_fk(geo: LegGeometry, root: FloatArray, root_rot: FloatArray, q: FloatArray,
           height: FloatArray) -> LegState:
    """Both legs from the pelvis (root position (..., 3), orientation (..., 3, 3)), joint
    angles q (..., 2, 7) radians and body height (...) metres; the leading axes broadcast."""
    import freewalk.walking.ik_kernel as ik_kernel  # numba loads on first use (a third of a second)

    batch, (p, r, a, h) = _arrays((root, 1), (root_rot, 2), (q, 2), (height, 0))
    n = math.prod(batch)
    sites = np.empty((*batch, 2, 4, 3))
    frames = np.empty((*batch, 2, 3, 3))
    axes = np.empty((*batch, 2, N_DOF, 3))
    pivots = np.empty((*batch, 2, N_DOF, 3))
    # (:func:`_rows`'s test inlined, as in :func:`_pack`)
    p_r, a_r, h_r = [x.reshape(n, *x.shape[x.ndim - k:])
                     if x.shape[:x.ndim - k] == batch and x.flags.c_contiguous
                     else _rows(x, batch, k) for x, k in ((p, 1), (a, 2), (h, 0))]
    ik_kernel.fk_rows(geo.packed, p_r, _rotation_rows(r, batch), a_r, h_r,
                      sites.reshape(n, 2, 4, 3),
                      frames.reshape(n, 2, 3, 3), axes.reshape(n, 2, N_DOF, 3),
                      pivots.reshape(n, 2, N_DOF, 3))
    # (every field given, without the frozen dataclass's __init__)
    return built(LegState, sites=sites, foot_x=frames[..., 0, :], toe_x=frames[..., 1, :],
                 foot_y=frames[..., 2, :], axes=axes, pivots=pivots)


def solve(
    geo: LegGeometry,
    root: FloatArray,
    root_rot: FloatArray,
    height: FloatArray,
    q_coach: FloatArray,
    tasks: Tasks,
    active: FloatArray,
    q_start: FloatArray | None = None,
    iterations: int = 8,
    damping: float = 0.02,
    attraction: float = 0.05,
    allow_pelvis: bool = True,
    dz_start: FloatArray | None = None,
) -> Solution:
    """Correct the legs of a batch towards the tasks (5.2).

    ``q_coach`` (..., 2, 7) radians are the coach legs; ``active`` (..., 2) is 1 for a leg
    under correction and 0 for a leg left to the coach. ``q_start`` is the first guess: the
    coach (the paper's low-divergence mode, the default) or the current legs (the
    high-divergence mode, with the same attraction towards the coach); ``dz_start`` the
    pelvis offset's (default 0). The leading axes of every argument broadcast.

    Each of the ``iterations`` applies delta_q = J+ e + (I - J+ J) z with the damped
    pseudo-inverse (damping ``damping`` times :data:`DOF_STIFFNESS` for the joints and 4
    times for the pelvis, which stays put without ``allow_pelvis``) and z = ``attraction``
    (q_coach - q); the last :data:`POLISH` iterations drop z and scale the damping by
    :data:`POLISH_DAMPING`. Every step is bounded by :data:`STEP_LIMIT` and :data:`DZ_STEP`,
    q by :data:`LIMITS_DEG` and dz by :data:`DZ_LIMIT` leg lengths. Returns the corrected
    angles, the pelvis offset and the residual.
    """
    import freewalk.walking.ik_kernel as ik_kernel

    batch, n, rows = _pack(root, root_rot, height, q_coach,
                           q_coach if q_start is None else q_start,
                           0.0 if dz_start is None else dz_start, active, tasks)
    params = _params(iterations, damping, attraction, allow_pelvis)
    q = np.empty((*batch, 2, N_DOF))
    dz = np.empty(batch)
    residual = np.empty(batch)
    p, r, h, qc, q0, dz0, on, point, site_w, lateral, foot = rows
    ik_kernel.solve_rows(geo.packed, p, r, h, qc, q0, dz0, on, point, site_w, lateral, foot,
                         _LIMITS_RAD, _STIFFNESS, params, q.reshape(n, 2, N_DOF),
                         dz.reshape(n), residual.reshape(n))
    return Solution(q=q, dz=dz, residual=residual)


def solve_frames(
    geo: LegGeometry,
    root: FloatArray,
    root_rot: FloatArray,
    height: FloatArray,
    q_coach: FloatArray,
    tasks: Tasks,
    active: FloatArray,
    q_prev: FloatArray,
    contact: ArrayLike,
    iterations: int,
    cold_iterations: int,
    retry_miss: float,
    retry_iterations: int,
    dz_start: FloatArray,
    damping: float = 0.02,
    attraction: float = 0.05,
    trig: FloatArray | None = None,
    hold_swing_knee: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """:func:`solve` for a chunk of frames (axis 0, then the batch of walkers), frame after
    frame, each frame from the legs the frame before ended with: ``q_prev`` (..., 2, 7)
    before the first frame (the last frame of the chunk before; NaN: from the coach, with
    ``cold_iterations``), the chunk's own frames after it, with ``iterations``. The pelvis
    offset is planned (``dz_start``, not free). A frame whose feet in ``contact`` (..., 2)
    end more than ``retry_miss`` metres from their point targets is solved again from there
    with ``retry_iterations``. With ``hold_swing_knee``, the knee of a leg not in ``contact``
    that an iteration's step would take past its limit is held at it and the rest of the
    step solved given it (:func:`freewalk.walking.ik_kernel._hold_knees`). Returns the legs
    (F, ..., 2, 7) and that miss (F, ...);
    ``trig`` (F, ..., 2, 7, 2), C-contiguous, where given, receives the cosine and sine of
    each of the legs' angles as their rotations take them (the solve's last forward
    kinematics computed them: :func:`freewalk.walking.ik_kernel.fk_row`), from which the
    pose's local rotations need no sine or cosine again
    (:func:`freewalk.model.pose_kernel.corrected_rows`)."""
    batch, n, rows = _pack(root, root_rot, height, q_coach, q_coach, dz_start, active, tasks)
    p, r, h, qc, _, dz0, on, point, site_w, lateral, foot = rows
    return _frames_solved(geo, batch, n, (p, r, h, qc, dz0, on, point, site_w, lateral, foot),
                          q_prev, _rows(np.asarray(contact, dtype=np.float64), batch, 1),
                          (iterations, damping, attraction, cold_iterations, retry_miss,
                           retry_iterations, hold_swing_knee), trig)


def solve_packed_frames(
    geo: LegGeometry,
    root: FloatArray,
    root_rot: FloatArray,
    height: FloatArray,
    q_coach: FloatArray,
    dz_start: FloatArray,
    point: FloatArray,
    site_w: FloatArray,
    lateral: FloatArray,
    foot: FloatArray,
    in_contact: FloatArray,
    q_prev: FloatArray,
    iterations: int,
    cold_iterations: int,
    retry_miss: float,
    retry_iterations: int,
    trig: FloatArray,
    damping: float = 0.02,
    attraction: float = 0.05,
    hold_swing_knee: bool = False,
) -> tuple[FloatArray, FloatArray]:
    """:func:`solve_frames` of every leg under correction (``active`` 1) with its tasks given
    as the kernels take them (:func:`_pack`'s packing, C-contiguous float64 of the chunk's
    batch (F, ...): ``point`` (..., 2, 4, 3), ``site_w`` (..., 2, 4, 3), ``lateral``
    (..., 2, 3), ``foot`` (..., 2, 6) and the contact ``in_contact`` (..., 2) as 1.0 or 0.0,
    :func:`freewalk.walking.ik_kernel.planned_tasks_rows`'s): the same solve without the
    tasks' packing (the planned correction's step: :func:`freewalk.walking.correct._solve`)."""
    batch, n, rows = _pack_legs(root, root_rot, height, q_coach, dz_start)
    p, r, h, qc, dz0 = rows
    on = np.empty((n, 2))
    on.fill(1.0)
    return _frames_solved(geo, batch, n, (p, r, h, qc, dz0, on, *[
        a.reshape(n, *a.shape[len(batch):]) for a in (point, site_w, lateral, foot)]),
        q_prev, in_contact.reshape(n, 2), (iterations, damping, attraction, cold_iterations,
                                           retry_miss, retry_iterations, hold_swing_knee),
        trig)


def _pack_legs(root: FloatArray, root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
               dz_start: FloatArray) -> tuple[tuple[int, ...], int, tuple[FloatArray, ...]]:
    """The batch shape, its row count and the legs' rows of a solve as the kernels take them
    (root, root_rot, height, q_coach, dz_start: :func:`_pack`'s first arrays, the start from
    the coach's)."""
    batch, arrays = _arrays((root, 1), (root_rot, 2), (height, 0), (q_coach, 2),
                            (dz_start, 0))
    n = math.prod(batch)
    return batch, n, tuple(
        _rotation_rows(a, batch) if i == 1
        else a.reshape(n, *a.shape[a.ndim - k:])
        if a.shape[:a.ndim - k] == batch and a.flags.c_contiguous else _rows(a, batch, k)
        for i, (a, k) in enumerate(zip(arrays, (1, 2, 0, 2, 0), strict=True)))


def _frames_solved(geo: LegGeometry, batch: tuple[int, ...], n: int,
                   rows: tuple[FloatArray, ...], q_prev: FloatArray, in_contact: FloatArray,
                   key: tuple[int, float, float, int, float, int, bool],
                   trig: FloatArray | None
                   ) -> tuple[FloatArray, FloatArray]:
    """:func:`solve_frames`' kernel call on the packed ``rows`` (root, root_rot, height,
    q_coach, dz_start, active, point, site_w, lateral, foot) of the ``batch`` (``n`` rows,
    frames first), the contact rows ``in_contact`` (N, 2) and the setting ``key``
    (iterations, damping, attraction, cold_iterations, retry_miss, retry_iterations,
    hold_swing_knee)."""
    import freewalk.walking.ik_kernel as ik_kernel

    frames = batch[0]
    walkers = n // frames if frames else math.prod(batch[1:])
    if type(q_prev) is not np.ndarray or q_prev.dtype is not _FLOAT64:
        q_prev = np.asarray(q_prev, dtype=np.float64)
    shape = (*batch[1:], 2, N_DOF)
    prev = (q_prev if q_prev.shape == shape and q_prev.flags.c_contiguous
            else contiguous(q_prev, shape)).reshape(walkers, 2, N_DOF)
    params = _frames_params(key)
    q = np.empty((*batch, 2, N_DOF))
    dz = np.empty(batch)
    miss = np.empty(batch)
    cs = np.empty((n, 2, N_DOF, 2)) if trig is None else trig.reshape(n, 2, N_DOF, 2)
    p, r, h, qc, dz0, on, point, site_w, lateral, foot = rows
    ik_kernel.solve_frames_rows(frames, geo.packed, p, r, h, qc, prev, dz0, on, point, site_w,
                                lateral, foot, in_contact, _LIMITS_RAD, _STIFFNESS, params,
                                q.reshape(n, 2, N_DOF), dz.reshape(n), miss.reshape(n), cs)
    return q, miss


_FRAMES_PARAMS: dict[tuple[int, float, float, int, float, int, bool], FloatArray] = {}
""":func:`solve_frames`' kernel parameters, per setting."""


def _frames_params(key: tuple[int, float, float, int, float, int, bool]) -> FloatArray:
    """:func:`solve_frames`' kernel parameters of the setting ``key`` (iterations, damping,
    attraction, cold_iterations, retry_miss, retry_iterations, hold_swing_knee), made once
    per setting (a step of one walker asks for it)."""
    params = _FRAMES_PARAMS.get(key)
    if params is None:
        (iterations, damping, attraction, cold_iterations, retry_miss, retry_iterations,
         hold) = key
        params = _FRAMES_PARAMS[key] = np.concatenate(
            [_params(iterations, damping, attraction, False),
             [cold_iterations, retry_miss, retry_iterations, 1.0 if hold else 0.0]])
    return params


def frames_setting(iterations: int, cold_iterations: int, retry_miss: float,
                   retry_iterations: int, hold_swing_knee: bool, damping: float = 0.02,
                   attraction: float = 0.05) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The joint limits (radians), the DOFs' stiffness and the kernel parameters of
    :func:`solve_packed_frames`' solve at that setting (its keywords), as
    :func:`freewalk.walking.ik_kernel.solve_frames_rows` takes them: for a caller that makes
    the frames' solve in its own kernel (:func:`freewalk.walking.correct._solve`)."""
    return _LIMITS_RAD, _STIFFNESS, _frames_params(
        (iterations, damping, attraction, cold_iterations, retry_miss, retry_iterations,
         hold_swing_knee))


def _params(iterations: int, damping: float, attraction: float, allow_pelvis: bool
            ) -> FloatArray:
    """The kernels' ``params`` (:func:`freewalk.walking.ik_kernel._solve_block`)."""
    return np.array([iterations, POLISH, POLISH_DAMPING, damping, attraction,
                     1.0 if allow_pelvis else 0.0, DZ_LIMIT * LEG_FRACTION, STEP_LIMIT,
                     DZ_STEP], dtype=np.float64)


def _pack(root: FloatArray, root_rot: FloatArray, height: FloatArray, q_coach: FloatArray,
          q_start: FloatArray, dz_start: FloatArray | float, active: FloatArray, t: Tasks
          ) -> tuple[tuple[int, ...], int, tuple[FloatArray, ...]]:
    """The batch shape, its row count and the solve's row arrays as the kernels take them:
    root, root_rot, height, q_coach, q_start, dz_start, active, point, site_w, lateral,
    foot."""
    batch, arrays = _arrays(
        (root, 1), (root_rot, 2), (height, 0), (q_coach, 2), (q_start, 2), (dz_start, 0),
        (active, 1), (t.point, 3), (t.lateral, 2), (t.point_w, 2), (t.height, 2),
        (t.height_w, 2), (t.pitch, 1), (t.pitch_w, 1), (t.yaw_w, 1), (t.toe_yaw, 1),
        (t.roll, 1), (t.roll_w, 1))
    n = math.prod(batch)
    site_w = np.empty((*batch, 2, 4, 3))  # the kernel's packing of the site rows' scalars
    for k in range(3):
        site_w[..., k] = arrays[9 + k]
    foot = np.empty((*batch, 2, 6))  # ... and of each foot's
    for k in range(6):
        foot[..., k] = arrays[12 + k]
    # (:func:`_rows`'s test inlined: an array of the batch's rows already, only reshaped)
    p, r, h, qc, q0, dz0, on, point, lateral = [
        _rotation_rows(a, batch) if i == 1
        else a.reshape(n, *a.shape[a.ndim - k:])
        if a.shape[:a.ndim - k] == batch and a.flags.c_contiguous else _rows(a, batch, k)
        for i, (a, k) in enumerate(zip(arrays[:9], _TRAILING, strict=True))]
    return batch, n, (p, r, h, qc, q0, dz0, on, point, site_w.reshape(n, 2, 4, 3), lateral,
                      foot.reshape(n, 2, 6))


_TRAILING = (1, 2, 0, 2, 2, 0, 1, 3, 2)
"""The trailing (per-row) axes of :func:`_pack`'s first nine arrays."""
_LIMITS_RAD = np.ascontiguousarray(np.radians(LIMITS_DEG))
_STIFFNESS = np.ascontiguousarray(DOF_STIFFNESS, dtype=np.float64)
