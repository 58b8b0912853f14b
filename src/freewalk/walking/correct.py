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
4. as 3, and the foot's whole orientation is fixed while it bears weight on its base:
   laid flat on the floor at its anchored heading as its coach's comes flat, until its
   coach's heel rises (or its leg can no longer reach it flat);
5. as 3 on a world floor given as a height field: the rigid foot is turned about its pivot
   until no point is under the ground, it lands turned to the slope, and the body rides
   over the ground.

The correction is planned (:mod:`freewalk.walking.plan`): each foot's target is its coach
foot moved rigidly, continuous in time by construction, one solve (:mod:`freewalk.walking.ik`)
of both legs per frame towards their targets with the coach as the secondary task, each frame
from the legs the frame before ended with (the paper's high-divergence mode, 5.2: the
iterations start from the current legs, the coach still the secondary task; a walk's first
frame starts from the coach, its low-divergence mode); the
constraints and the mandatory ranges are variants of those targets
(:class:`~freewalk.walking.plan.Variant`). Everything is
vectorized: a chunk of frames of one walker (a clip) or one frame of many walkers (a crowd
step) runs the same code, with the plan carried between chunks in
:class:`~freewalk.walking.supports.SupportState`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.frozen import built, evolve
from freewalk.model.rows import contiguous, contiguous_rows
from freewalk.walking.ik import LegGeometry, LegState, frames_setting, solve_packed_frames
from freewalk.walking.plan import PIVOT_WEIGHT, Chunk, Plan, Variant, plan
from freewalk.walking.predict import UNIT_SKELETON, Prediction
from freewalk.walking.supports import SupportState, analyse

LEG_GEOMETRY = LegGeometry.of(UNIT_SKELETON)
"""The legs of the standard skeleton as the correction's IK sees them."""
RETRY_RESIDUAL = 0.001
"""A frame whose feet on the floor miss their targets by more (metres) is solved again."""
RETRY_ITERATIONS = 6
"""Further iterations of that solve."""
HOLD_SWING_KNEE = True
"""A swinging leg's knee that a step of the solve would take past its limit (straight) is
held at it and the rest of the step solved given it (:func:`freewalk.walking.ik.solve_frames`):
clipped after the step instead, a straight swinging knee missed its foot's targets by
10-30 mm in alternate frames."""
WARM_ITERATIONS = 2
"""Iterations of a frame's solve from the legs of the frame before (a step's or a clip
frame's) at frame steps up to :data:`WARM_FINE_STEP`: one with the coach as the secondary
task, one polishing the supports. (Session 20: three, two of them polishing, gave the same
walk at 60 fps within 0.005 of jitter x coach on the contact grid, and the solve is about a
third cheaper; docs/correction.md, "Session 20: two iterations a frame".)"""
WARM_ITERATIONS_COARSE = 3
"""The same at longer frame steps: between frames 1/30 s apart a leg taking off turns
further than two trust-region steps (:data:`freewalk.walking.ik.STEP_LIMIT`) reach, and two
iterations left the knee behind (default VR 2.5 at 30 fps: jitter x coach 1.05 -> 1.12)."""
WARM_FINE_STEP = 1.0 / 45.0
"""Largest frame step (seconds) of a chunk solved with :data:`WARM_ITERATIONS`."""
COLD_ITERATIONS = 12
"""Iterations of a solve from the coach, where there are no legs before (a walk's first
frame, a clip's or a stepped walker's alike)."""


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
    trig: FloatArray | None = None
    """(F, ..., 2, 7, 2) the cosine and sine of each angle of ``q`` as the legs' rotations
    take it (:func:`freewalk.walking.ik.solve_packed_frames`'s); None at constraint 0 (``q`` is the
    coach's)."""


def correct(pred: Prediction, state: SupportState, constraint: int, phases: bool = False,
            iterations: int = 6) -> Correction:
    """Supports (5.1 E) and correction (5.2) of a chunk of the prediction ``pred``, frames
    first (axis 0) then the batch: the legs that keep the supports on the floor, with the
    coach as the secondary task (delta q = J+ e + (I - J+ J) z)."""
    sup = analyse(LEG_GEOMETRY, pred, state, constraint, phases)
    if constraint == 0:  # the legs are the coach's: q is the prediction's own array, not a copy
        batch = pred.root.shape[:-1]
        return Correction(q=pred.q_coach, dz=np.zeros(batch), contact=sup.contact,
                          support=sup.support, residual=np.zeros(batch),
                          state=evolve(sup.carried, last_q=pred.q_coach[-1]))
    variant = _variant(constraint, phases)
    chunk = Chunk.of(LEG_GEOMETRY, pred, sup, state, variant)
    planned = plan(chunk)
    q, residual, trig = _solve(LEG_GEOMETRY, pred, planned, sup.contact, chunk.st,
                               state.last_q, iterations, warm_iterations(chunk.steps, phases))
    c = sup.carried
    # (every field given, without the frozen dataclass's __init__)
    return built(Correction, q=q, dz=planned.dz, contact=sup.contact, support=sup.support,
                 residual=residual,
                 state=evolve(planned.state, contact=c.contact, anchors=c.anchors,
                              heading=c.heading, blocked=c.blocked, in_support=c.in_support,
                              start_time=c.start_time, last_q=q[-1]), trig=trig)


_VARIANTS: dict[tuple[int, bool], Variant] = {}


def _variant(constraint: int, phases: bool) -> Variant:
    """The plan's :class:`~freewalk.walking.plan.Variant` of a constraint (records made once:
    they are frozen)."""
    v = _VARIANTS.get((constraint, phases))
    if v is None:
        v = _VARIANTS[constraint, phases] = Variant(
            hold=constraint >= 3, tilt=constraint != 1, uneven=constraint == 5, phases=phases,
            flat=constraint == 4)
    return v


def warm_iterations(steps: FloatArray, phases: bool = False) -> int:
    """Iterations of a warm-started frame's solve in a chunk whose frame steps (seconds) are
    ``steps`` (F,): :data:`WARM_ITERATIONS`, or :data:`WARM_ITERATIONS_COARSE` where a step is
    longer than :data:`WARM_FINE_STEP` or with the mandatory support ranges (``phases``, 5.1
    E's option: a foot is put on the floor for its whole support state wherever its coach
    is, and with two iterations limp_left's first landing at VR 1.0 stayed 1.1 mm above it)."""
    frames = steps.shape[0]
    # (one frame, a step's: its own step, without the reduction's Python)
    fine = frames == 0 or (float(steps[0]) if frames == 1 else float(np.max(steps))) \
        <= WARM_FINE_STEP
    return WARM_ITERATIONS if fine and not phases else WARM_ITERATIONS_COARSE


def _solve(geo: LegGeometry, pred: Prediction, planned: Plan, contact: BoolArray,
           coach: LegState, last_q: FloatArray, iterations: int, warm: int
           ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One solve of both legs per frame towards the planned targets (the IK of 5.2, the coach
    as the secondary task; the pelvis offset planned, not free), frame after frame, each from
    the legs the frame before ended with (``last_q``, the chunk before's last, for the first:
    ``warm`` (:func:`warm_iterations`), at most ``iterations``; from the coach where there is
    none:
    COLD_ITERATIONS, at least ``iterations``); a frame its feet on the floor miss by more
    than RETRY_RESIDUAL is solved again from there (the trust region can take more
    iterations than the budget, where a pivot hands over), RETRY_ITERATIONS more; a
    swinging leg's knee is held at its limit where a step would pass it (HOLD_SWING_KNEE): no weight
    switches, no guard passes, the same frame by frame whether stepped or in a clip.
    Returns the legs (F, ..., 2, 7), how far the feet on the floor are from their targets
    (F, ...), metres (a swinging foot's target is a preference: the swing may fall short of
    it without a foot slipping), and the cosines and sines of the legs' angles
    (:attr:`Correction.trig`)."""
    import freewalk.walking.planned_solve_kernel as planned_solve_kernel  # numba loads on first use

    tg, dz = planned.targets, planned.dz
    feet = contact.shape
    frames, walkers = feet[0], math.prod(feet[1:-1])
    # (the chunk's arrays as the kernels' (F, B, ...) rows: a Walker's and a Crowd's are so
    # already, one batch axis, without a reshape's call)
    rows = (frames, walkers, 2)
    weights, = contiguous_rows((*feet, 3, 1), (*rows, 3, 1), planned.weights, dtype=_F64)
    in_floor, = contiguous_rows(feet, rows, contact, dtype=_BOOL)
    ground, offset = contiguous_rows((*feet, 4), (*rows, 4), tg.ground, dtype=_F64) + \
        contiguous_rows((*feet, 7), (*rows, 7), tg.offset, dtype=_F64)
    heading, = contiguous_rows(feet, rows, tg.heading, dtype=_F64)
    foot_y = coach.foot_y if coach.foot_y.shape == (*rows, 3) else \
        coach.foot_y.reshape(*rows, 3)
    warm = warm if iterations > warm else iterations  # (min, max
    cold = COLD_ITERATIONS if iterations < COLD_ITERATIONS else iterations  # without calls)
    trig = np.empty((*feet, 7, 2))
    if frames == 1 and walkers < _serial_rows():
        # (a step of a Walker or a small crowd: the tasks and the serial solve in one call)
        root, height, dz_rows = contiguous_rows(
            (*feet[:-1], 3), (*rows[:-1], 3), pred.root, dtype=_F64) + contiguous_rows(
            feet[:-1], rows[:-1], pred.heights, dz, dtype=_F64)
        q_coach, = contiguous_rows((*feet, 7), (*rows, 7), pred.q_coach, dtype=_F64)
        local = pred.local
        joints = local.shape[-3]
        local, = contiguous_rows((*feet[:-1], joints, 3, 3), (*rows[:-1], joints, 3, 3),
                                 local, dtype=_F64)
        point, = contiguous_rows((*feet, 4, 3), (*rows, 4, 3), tg.points, dtype=_F64)
        prev, = contiguous_rows((*feet[1:-1], 2, 7), (walkers, 2, 7), last_q, dtype=_F64)
        q_sol, miss = np.empty((*feet, 7)), np.empty(feet[:-1])
        planned_solve_kernel.planned_solve(
            weights, in_floor, ground, foot_y, offset, heading, PIVOT_WEIGHT, geo.packed,
            root, local, height, q_coach, prev, dz_rows, point, *frames_setting(
                warm, cold, RETRY_RESIDUAL, RETRY_ITERATIONS, HOLD_SWING_KNEE),
            q_sol if q_sol.shape == (*rows, 7) else q_sol.reshape(*rows, 7),
            miss if miss.shape == rows[:-1] else miss.reshape(rows[:-1]),
            trig if trig.shape == (*rows, 7, 2) else trig.reshape(*rows, 7, 2))
        return q_sol, miss, trig
    # (the tasks written in the solve's packing in one compiled pass: the point targets'
    # weights, the floor under them, the roll, the lateral axis of the foot's heading (the
    # coach's turned by the move), the contact; no task for the pitch, the yaw or the toes)
    site_w, foot, lat, in_contact = (np.empty((*feet, 4, 3)), np.empty((*feet, 6)),
                                     np.empty((*feet, 3)), np.empty(feet))
    n = frames * walkers
    planned_solve_kernel.planned_tasks(
        weights, in_floor, ground, foot_y, offset, heading, PIVOT_WEIGHT,
        site_w.reshape(n, 2, 4, 3), foot.reshape(n, 2, 6), lat.reshape(n, 2, 3),
        in_contact.reshape(n, 2))
    q_sol, miss = solve_packed_frames(
        geo, pred.root, pred.local[..., 0, :, :], pred.heights, pred.q_coach, dz,
        contiguous(tg.points, (*feet, 4, 3)), site_w, lat, foot, in_contact, last_q,
        iterations=warm, cold_iterations=cold, retry_miss=RETRY_RESIDUAL,
        retry_iterations=RETRY_ITERATIONS, trig=trig, hold_swing_knee=HOLD_SWING_KNEE)
    return q_sol, miss, trig


_F64 = np.dtype(np.float64)
_BOOL = np.dtype(np.bool_)


def _serial_rows() -> int:
    """Walkers below which the frames' solve runs serially
    (:data:`freewalk.walking.ik_kernel.SOLVE_PARALLEL_ROWS`, read at the call: tests set it)."""
    import freewalk.walking.ik_kernel as ik_kernel

    return ik_kernel.SOLVE_PARALLEL_ROWS

