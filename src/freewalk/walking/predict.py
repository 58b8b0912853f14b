"""The prediction (5.1 A-D): from where a batch is in its walk to the coach's pose.

In the order of the paper's functional diagram (Fig. 9): the trajectories at t% (3.4, 3.5,
Appendices A and B) -> personification (4.2) -> the primary adaptation (4.3, 5.1 C) -> the feet
turned ahead on a curved path -> the coach legs (5.1 C) -> the root on the path and on the
floor (5.1 D) -> forward kinematics of the standard skeleton (3.1). The result,
:class:`Prediction`, is what the correction (:mod:`freewalk.walking.correct`, 5.2) starts from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.frozen import built
from freewalk.model.floor import Floor, LevelFloor
from freewalk.model.motor import LEG_FRACTION, Gait
from freewalk.model.personify import noise_table
from freewalk.model.pose import CLIP_BLOCKS, Blocks, hip_adduction, posed
from freewalk.model.rows import broadcast_shape
from freewalk.model.skeleton import JOINT_INDEX, make_skeleton
from freewalk.model.trajectories import ControlTable
from freewalk.paths import LinePath, PathFrame
from freewalk.walking.adapt import Adaptation, primary_adaptation
from freewalk.walking.clock import CycleState, cycle_state
from freewalk.walking.options import WalkOptions
from freewalk.walking.records import Moment, Personification, WalkerModel
from freewalk.walking.turning import support_lead, turn_ahead

UNIT_SKELETON = make_skeleton(1.0)
"""The standard skeleton for H = 1 m: every length scales with the height."""
FEET = (JOINT_INDEX["LeftFoot"], JOINT_INDEX["RightFoot"])
FEET_SLICE = slice(FEET[0], FEET[1] + 1, FEET[1] - FEET[0])
"""The feet's joints as a slice (a view, not a copy, of the joint axis)."""
RIDE_SPAN = 0.4
"""Half the length, metres, of the stretch of path around the body over which a world floor's
height is averaged for the body to ride on (constraint 5): about half a stride, so that bumps
move the feet, not the whole body."""
RIDE_SAMPLES = 5
"""Points over that stretch."""

Walkers = int | slice | IntArray


@dataclass(frozen=True)
class Prediction:
    """The coach's pose of a batch (leading axes ``...``) and what the correction needs."""

    time: FloatArray
    """Seconds: (F,) for the frames of a clip's chunk, () for a crowd's step (its walkers
    share the time)."""
    heights: FloatArray
    """(...) body heights H, metres."""
    cycle: CycleState
    """(..., 2) each leg's t% and support state (5.1 B)."""
    stance: FloatArray
    """(...) the support state's share of the cycle."""
    q_coach: FloatArray
    """(..., 2, 7) the coach legs, radians (5.1 C)."""
    local: FloatArray
    """(..., 21, 3, 3) joint rotations; entry 0 is the root's world orientation."""
    root: FloatArray
    """(..., 3) world position of the root, metres."""
    rel: FloatArray | None
    """(..., 21, 3) joint positions relative to the root, for H = 1 m (None without
    correction, constraint 0: only the placed joints are read, and the pass keeps these in
    its scratch)."""
    positions: FloatArray
    """(..., 21, 3) world joint positions of the coach's pose, metres: root + H rel."""
    world: FloatArray
    """(..., 21, 3, 3) world joint orientations."""
    sites: FloatArray
    """(..., 8, 3) world support sites (skeleton.SITE_NAMES)."""
    frame: PathFrame
    """The path's frame at the body's arc length."""
    arc: FloatArray
    """(...) the body's arc length along the path, metres."""
    floor: Floor
    """The floor the supports stand on: the world floor, or the virtual floor (3.6, 4.3)."""
    ride: FloatArray | None
    """(...) with a world floor (constraint 5), the height of the ground the coach's feet
    walk on under the body: on a public path the floor's mean around the body, which the root
    is raised by (:func:`_ride`); on a private path, whose body does not ride the floor, the
    level TcP H below the path (4.3), as the virtual floor's. None without a world floor."""
    stride: FloatArray | None
    """(...) with a world floor (constraint 5), the length of a cycle along the path, LcP H
    metres (the paper's cycle length, 3.2: each foot's from take-off to its next landing on a
    straight path at a steady speed). None without a world floor."""
    riding: bool
    """The body rides the world floor (a public path on one): ``ride`` is the floor's mean
    about it (:func:`ride_at`), which a swinging foot reads again where the body will be."""

    def sites_per_foot(self) -> FloatArray:
        """(..., 2, 4, 3) the sites of each foot: heel, base, toe, extremity."""
        return self.sites.reshape(*self.sites.shape[:-2], 2, 4, 3)

    def feet_axes(self, axis: int) -> FloatArray:
        """(..., 2, 3) the feet's world ``axis`` (0: x, along the foot; 1: y, across)."""
        return np.asarray(self.world[..., FEET_SLICE, :, axis])


_FLOAT64 = np.dtype(np.float64)


def predict(model: WalkerModel, options: WalkOptions, moment: Moment,
            walkers: Walkers | None = None, frames: bool = False,
            blocks: Blocks | None = None, dtype: np.dtype[Any] = _FLOAT64) -> Prediction:
    """The coach's pose at ``moment`` (5.1 A-D) for the walkers ``walkers`` of the model
    (all by default; one walker's index for a clip, whose batch axis is then its frames:
    ``frames``, its pass's outputs in one allocation, :func:`freewalk.model.pose.outputs`;
    a crowd's step in one of the crowd's ``blocks``, :func:`freewalk.model.pose.posed`, its
    outputs float32 for ``dtype`` float32)."""
    # (the walkers' rows of an array: every walker's, without a view, where walkers is None;
    # inlined, a step of one walker made four calls of a local function for it)
    every = walkers is None
    h = model.heights if every else model.heights[walkers]
    gait, person = moment.gait, moment.person
    adapt = moment.adapt
    cycle = cycle_state(moment.t_pct, gait.stance_fraction)
    arc = (options.start if every else options.start[walkers]) \
        + moment.d_pers * LEG_FRACTION * h
    turn = _turn(options, moment, arc, cycle, h)
    frame, heading = options.path.oriented(arc)
    alpha, beta = person.packed("alpha"), person.packed("beta")
    shape = broadcast_shape(*[x.shape if type(x) is np.ndarray else np.shape(x)
                              for x in (moment.t_pct, gait.vr_shape)],
                            heading.shape[:-2], alpha.shape[:-1])
    noise, noisy = noise_table(person.packed("noise_amplitude") if person.noisy else None,
                               moment.noise_clock, model.seeds if every else model.seeds[walkers],
                               shape)
    # the world floor's height under the body, which it rides on (constraint 5)
    rise = _ride(options.floor, frame) if options.floor is not None and options.public_path \
        else None
    # 5.1 A-D in one compiled pass: trajectories, personification, coach legs, local
    # rotations with the pelvis on the path's heading, forward kinematics, sites, the root on
    # the path and the joints and sites placed on it
    done = posed(UNIT_SKELETON, model.table, moment.t_pct, gait.vr_shape, gait.stance_fraction,
                 alpha, beta, noise, noisy, gait.lcr_width, gait.foot_angle, adapt.sway, turn,
                 heading, h, adapt.tcp, options.lane if every else options.lane[walkers],
                 not options.public_path,
                 frame.position, frame.up, rise, moment.curves if walkers is None else None,
                 keep_rel=options.constraint != 0, blocks=CLIP_BLOCKS if frames else blocks,
                 adduction=None if walkers is not None else step_adduction(gait, adapt),
                 dtype=dtype)
    q_coach, local, rel, world = done.q, done.local, done.rel, done.world
    root, sites = done.root, done.sites
    floor: Floor
    if options.floor is not None:
        floor = options.floor
    else:
        # the virtual floor (3.6, 4.3): under the path (public) or TcP below it (private)
        floor = built(LevelFloor, z=frame.position[..., 2] - (0.0 if options.public_path
                                                              else adapt.tcp * h))
    arc = arc if type(arc) is np.ndarray and arc.dtype is _FLOAT64 \
        else np.asarray(arc, dtype=np.float64)
    stance = gait.stance_fraction
    # (every field given, without the frozen dataclass's __init__: 17 fields set one by one)
    return built(
        Prediction, time=np.asarray(moment.time, dtype=np.float64),
        heights=h if type(h) is np.ndarray and h.shape == arc.shape else _shaped(h, arc.shape),
        cycle=cycle, stance=stance if type(stance) is np.ndarray and stance.shape == arc.shape
        else _shaped(stance, arc.shape), q_coach=q_coach,
        local=local, root=root, rel=rel, positions=done.positions, world=world, sites=sites,
        frame=frame, arc=arc, floor=floor,
        ride=rise if rise is not None or options.floor is None
        else frame.position[..., 2] - adapt.tcp * h, riding=rise is not None,
        stride=None if options.floor is None else _stride(moment, h))


_held_adduction: tuple[FloatArray, FloatArray, FloatArray] | None = None
"""The last crowd step's gait step width, primary adaptation sway and hip adduction."""


def step_adduction(gait: Gait, adapt: Adaptation) -> FloatArray:
    """:func:`~freewalk.model.pose.hip_adduction` of a crowd's step: the last step's where
    its gait's step width and its adaptation's sway are the same arrays (a walk at a gait
    that holds: its records are replaced, never written, when the gait or the style moves),
    else computed (and held for the next step)."""
    global _held_adduction
    held = _held_adduction
    if held is not None and held[0] is gait.lcr_width and held[1] is adapt.sway:
        return held[2]
    out = hip_adduction(UNIT_SKELETON, np.asarray(gait.lcr_width), adapt.sway)
    _held_adduction = (gait.lcr_width, adapt.sway, out)
    return out


def _shaped(a: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    """``a`` broadcast to ``shape`` (itself when it has that shape: a step of one walker
    skips numpy's broadcasting checks)."""
    if isinstance(a, np.ndarray) and a.shape == shape:
        return a
    return np.broadcast_to(a, shape)


def adaptation(table: ControlTable, gait: Gait, person: Personification) -> Adaptation:
    """The primary adaptation (4.3, 5.1 C) of a batch; VP = VR * adaptation.lcp_ratio."""
    v = person.values
    return primary_adaptation(UNIT_SKELETON, table, gait, v["alpha"], v["beta"])


def _stride(moment: Moment, h: FloatArray) -> FloatArray:
    """(...) the cycle length LcP H, metres: LcR (3.2) by the primary adaptation's LcP / LcP_ref
    (4.3), in leg lengths (LEG_FRACTION H)."""
    return np.asarray(moment.gait.lcr * moment.adapt.lcp_ratio * LEG_FRACTION * h)


def _turn(options: WalkOptions, moment: Moment, arc: FloatArray, cycle: CycleState,
          h: FloatArray) -> FloatArray:
    """(..., 2) how far each foot turns ahead of the body on a curved path: it lands facing
    the heading of its mid-support (:mod:`freewalk.walking.turning`)."""
    if isinstance(options.path, LinePath):
        return np.zeros(cycle.phase.shape)
    lead = support_lead(cycle.phase, moment.gait.stance_fraction)
    return turn_ahead(options.path, arc, lead * _stride(moment, h)[..., None])


def _ride(floor: Floor, frame: PathFrame) -> FloatArray:
    """(...) the world floor's height under the body for constraint 5: averaged over
    +-RIDE_SPAN of path around it."""
    return ride_at(floor, frame.position, frame.forward)


def ride_at(floor: Floor, position: FloatArray, forward: FloatArray) -> FloatArray:
    """(...) the world floor's height averaged over +-RIDE_SPAN along ``forward`` (..., 3)
    around ``position`` (..., 3): the ground the body rides on (:func:`_ride`), or the same
    mean ground anywhere else (a swinging foot's, constraint 5)."""
    return np.asarray(np.mean(floor.height(ride_points(position, forward)), axis=-1))


def ride_points(position: FloatArray, forward: FloatArray) -> FloatArray:
    """(..., RIDE_SAMPLES, 3) the points :func:`ride_at` averages the floor's height over."""
    return np.asarray(position[..., None, :] + np.linspace(-RIDE_SPAN, RIDE_SPAN, RIDE_SAMPLES)[
        :, None] * forward[..., None, :])

