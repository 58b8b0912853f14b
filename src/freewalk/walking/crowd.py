"""Walkers in time (5.1 A-D): the walk motor, the clock, the trajectories, the path.

Model and state are apart: :class:`WalkerModel` holds what does not change while walking (the
control-point table, body heights, the path and how it is followed); :class:`WalkerState`
holds what evolves (time, t%, dR, the current gait). :class:`Crowd` steps any number of
walkers at once with the same vectorized code; :class:`Walker` is a crowd of one.

One step from t to t + dt (5.1):

* B. the walk motor gives the gait for the current entry points (with their priorities,
  4.1); t% and dR are integrated (trapezoid rule) from fc and VR, so a parameter changed
  between steps never makes the pose jump; the cycle state of each leg follows from Ds%.
* C. the trajectories are evaluated at t% (left) and t% + 0.5 (right).
* D. the covered distance dR Tj is projected on the path: with a *public* path the virtual
  floor follows it (the support stays on the path's floor), with a *private* path the average
  body coordinate system does (4.3). The path's tangent is x_body.
"""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import (
    HEIGHT_RANGE,
    BoolArray,
    FloatArray,
    IntArray,
    as_numbers,
    check_flag,
    check_int,
    check_scalar,
    per_walker,
)
from freewalk.errors import (
    FloorError,
    ParameterError,
    PathError,
    ShapeError,
    StyleError,
    TableError,
)
from freewalk.model.floor import Floor, LevelFloor
from freewalk.model.motor import (
    FC_MAX,
    LEG_FRACTION,
    VR_MAX,
    Gait,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
    gait_toward,
)
from freewalk.model.personify import Style, personify, style_arrays
from freewalk.model.pose import coach_legs, local_rotations, set_legs
from freewalk.model.skeleton import (
    JOINT_INDEX,
    Skeleton,
    forward_kinematics,
    make_skeleton,
    site_positions,
)
from freewalk.model.trajectories import (
    ALL_TRAJECTORIES,
    SIDED_TRAJECTORIES,
    ControlTable,
    evaluate,
    load_table,
)
from freewalk.paths import LinePath, Path
from freewalk.walking import batch
from freewalk.walking.adapt import Adaptation, primary_adaptation
from freewalk.walking.clock import cycle_state, trapezoid_step
from freewalk.walking.correct import SupportState, correct
from freewalk.walking.ik import LegGeometry
from freewalk.walking.turning import support_lead, turn_ahead

UNIT_SKELETON = make_skeleton(1.0)
"""The standard skeleton for H = 1 m: every length scales with the height."""
LEG_GEOMETRY = LegGeometry.of(UNIT_SKELETON)
LEG_CHAIN = tuple(JOINT_INDEX[side + name] for side in ("Left", "Right")
                  for name in ("UpLeg", "Leg", "Foot", "ToeBase"))


@dataclass(frozen=True)
class WalkerModel:
    """What does not change while walking (model data)."""

    table: ControlTable
    heights: FloatArray
    """(n,) body heights H, metres."""
    path: Path
    public_path: bool = True
    start: FloatArray = field(default_factory=lambda: np.zeros(1))
    """(n,) arc length, metres, at which each walker starts on the path."""
    lane: FloatArray = field(default_factory=lambda: np.zeros(1))
    """(n,) sideways offset from the path, metres, positive to the left."""
    seeds: IntArray = field(default_factory=lambda: np.zeros(1, dtype=np.intp))
    """(n,) noise seed of each walker (the style's seed plus the walker's index)."""
    constraint: int = 3
    """Support constraint of 4.3: 0 none, 1-5 (see freewalk.walking.correct); 3 plants the feet."""
    floor: Floor | None = None
    """World floor (a height field) for constraint 5; None is the plane of the path."""
    phases: bool = False
    """Supports from the walk motor's support states instead of the support requests."""

    @property
    def leg_lengths(self) -> FloatArray:
        """Tj = 0.53 H of each walker, metres."""
        return LEG_FRACTION * self.heights

    def skeleton(self, index: int = 0) -> Skeleton:
        """The skeleton of walker ``index``, scaled to its height."""
        return make_skeleton(float(self.heights[index]))


KINDS = ("alpha", "beta", "noise_amplitude", "noise_smoothing")


@dataclass(frozen=True)
class Personification:
    """Personification values of a batch (4.2): ``values[kind][trajectory]`` is (...) for the
    scalar trajectories and (..., 2) for the sided ones; kinds are alpha, beta,
    noise_amplitude and noise_smoothing (seconds)."""

    values: dict[str, dict[str, FloatArray]]

    @staticmethod
    def from_style(style: Style, n: int | None = None) -> Personification:
        arrays = style_arrays(style)
        if n is not None:
            arrays = {k: {t: np.broadcast_to(v, (n, *v.shape)).copy() for t, v in d.items()}
                      for k, d in arrays.items()}
        return Personification(arrays)

    def toward(self, target: Personification, a: float) -> Personification:
        """A step of the first-order response towards ``target``."""
        return Personification({k: {t: v + a * (target.values[k][t] - v)
                                    for t, v in d.items()} for k, d in self.values.items()})

    def changed(self, kind: str, name: str, value: ArrayLike, index: ArrayLike | None = None
                ) -> Personification:
        """A copy with ``values[kind][name]`` set (for walkers ``index``, default all)."""
        new = {k: dict(d) for k, d in self.values.items()}
        arr = new[kind][name].copy()
        if index is None:
            arr[...] = value
        else:
            arr[np.asarray(index)] = value
        new[kind][name] = arr
        return Personification(new)


@dataclass
class WalkerState:
    """What evolves while walking (one entry per walker)."""

    time: float
    t_pct: FloatArray
    """Unwrapped relative time t% of the left leg, cycles (integral of fc)."""
    d_rel: FloatArray
    """Covered relative distance dR, leg lengths (integral of VR)."""
    d_pers: FloatArray
    """Covered personified distance dP, leg lengths (integral of VP, 4.3)."""
    vp: FloatArray
    """VP, the personified velocity at ``time``, Tj/s."""
    adapt: Adaptation
    """The primary adaptation at ``time`` (LcP ratio, TcP)."""
    person: Personification
    person_target: Personification
    noise_clock: dict[str, FloatArray]
    """Noise clock of each trajectory (..., sides): integral of dt / smoothing."""
    support: SupportState
    """The support analysis and correction carried from step to step (5.1 E, 5.2)."""
    gait: Gait
    """The walk motor's output at ``time``."""
    target: Gait
    """The gait the animator's last settings ask for; ``gait`` follows it (see Crowd)."""
    driven: str = "vr"
    """The last entry point the animator drove: vr, lcr, fc or lcr+fc (4.1)."""


@dataclass(frozen=True)
class Pose:
    """A pose of a batch of walkers (leading axes ``...``: walkers, or frames of a clip)."""

    time: FloatArray
    positions: FloatArray
    """(..., 21, 3) world joint positions, metres."""
    rotations: FloatArray
    """(..., 21, 3, 3) world joint orientations."""
    local: FloatArray
    """(..., 21, 3, 3) joint rotations relative to the parent; entry 0 is the root's world
    orientation (as a BVH or glTF file stores them)."""
    sites: FloatArray
    """(..., 8, 3) world positions of the support sites (skeleton.SITE_NAMES)."""
    phase: FloatArray
    """(..., 2) t%l and t%r in [0, 1)."""
    support: BoolArray
    """(..., 2) True while the leg is in its support state."""
    double_support: BoolArray
    """(...) True in double support."""
    gait: Gait
    contact: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the foot is in contact (a support request holds it, 5.1 E)."""
    active_support: IntArray = field(default_factory=lambda: np.zeros(2, dtype=np.intp))
    """(..., 2) the active support: 0 none, 1 heel, 2 base, 3 toe, 4 extremity."""
    residual: FloatArray = field(default_factory=lambda: np.zeros(()))
    """(...) largest constraint error the correction could not remove, metres."""
    coach: FloatArray = field(default_factory=lambda: np.zeros((2, 7)))
    """(..., 2, 7) the coach legs (5.1 C), radians, before the correction."""
    progress: FloatArray = field(default_factory=lambda: np.zeros(()))
    """(...) distance along the path of the body's average position, metres (what an engine's
    root motion carries; :mod:`freewalk.io.placement` takes it out for in-place cycles)."""

    def take(self, index: int) -> Pose:
        """The pose of one walker of the batch."""
        return Pose(
            time=self.time,
            positions=self.positions[index],
            rotations=self.rotations[index],
            local=self.local[index],
            sites=self.sites[index],
            phase=self.phase[index],
            support=self.support[index],
            double_support=self.double_support[index],
            gait=self.gait.take(index),
            contact=self.contact[index],
            active_support=self.active_support[index],
            residual=np.asarray(self.residual)[index],
            coach=self.coach[index],
            progress=np.asarray(self.progress)[index],
        )




def pose_at(
    model: WalkerModel,
    time: ArrayLike,
    t_pct: FloatArray,
    d_pers: FloatArray,
    gait: Gait,
    person: Personification,
    noise_clock: dict[str, FloatArray],
    support: SupportState | None = None,
    walkers: int | slice | IntArray | None = None,
    frames: bool = False,
    iterations: int = 6,
    adapt: Adaptation | None = None,
) -> tuple[Pose, SupportState]:
    """Prediction then correction (5.1, 5.2) at relative time ``t_pct`` and personified
    distance ``d_pers``.

    The batch is either walkers (one frame: ``frames=False``) or the frames of one walker
    (``frames=True``, chronological, ``walkers`` selecting it). ``support`` carries the support
    analysis between calls; the new one is returned with the pose."""
    sel = slice(None) if walkers is None else walkers
    h = model.heights[sel]
    reference = evaluate(model.table, t_pct, gait.vr_shape, gait.stance_fraction)
    v = person.values
    traj = personify(reference, v["alpha"], v["beta"], v["noise_amplitude"], noise_clock,
                     model.seeds[sel])
    if adapt is None:
        adapt = primary_adaptation(UNIT_SKELETON, model.table, gait, v["alpha"], v["beta"])
    sway = adapt.sway
    state = cycle_state(t_pct, gait.stance_fraction)
    arc = model.start[sel] + d_pers * LEG_FRACTION * h
    if isinstance(model.path, LinePath):
        turn: FloatArray = np.zeros(state.phase.shape)
    else:
        # the feet anticipate the turn: each lands facing the heading of its mid-support
        stride = (gait.lcr * adapt.lcp_ratio * LEG_FRACTION * h)[..., None]
        turn = turn_ahead(model.path, arc,
                          support_lead(state.phase, gait.stance_fraction) * stride)
    q_coach = coach_legs(UNIT_SKELETON, traj, gait.lcr_width, gait.foot_angle, sway, turn)
    local = local_rotations(UNIT_SKELETON, traj, gait.lcr_width, gait.foot_angle, reference,
                            legs=q_coach)
    tj = UNIT_SKELETON.leg_length
    offset = h[..., None] * np.stack(
        [tj * traj["forward"], tj * traj["lateral"], adapt.tcp + tj * traj["vertical"]], axis=-1
    )
    if not model.public_path:
        offset[..., 2] -= adapt.tcp * h
    offset[..., 1] += model.lane[sel]
    frame = model.path.frame(arc)
    heading = np.stack([frame.forward, frame.left, frame.up], axis=-1)  # (..., 3, 3)
    root = frame.position + np.einsum("...ij,...j->...i", heading, offset)
    if model.floor is not None and model.public_path:
        # constraint 5: the body rides over the world floor, its height averaged over a
        # stride around the path point so that bumps move the feet, not the whole body
        around = frame.position[..., None, :] + np.linspace(-0.4, 0.4, 5)[:, None] * (
            frame.forward[..., None, :])
        root = root + np.mean(model.floor.height(around), axis=-1)[..., None] * frame.up
    local[..., 0, :, :] = heading @ local[..., 0, :, :]
    rel, world = forward_kinematics(UNIT_SKELETON, local, np.zeros(3))
    sites = root[..., None, :] + h[..., None, None] * site_positions(UNIT_SKELETON, rel, world)
    # Correction (5.2) on a chunk of frames: frames first, then the walkers.

    def lift(a: ArrayLike) -> FloatArray:
        return np.asarray(a) if frames else np.asarray(a)[None]

    feet = [JOINT_INDEX["LeftFoot"], JOINT_INDEX["RightFoot"]]
    floor = model.floor
    if floor is None:
        # the virtual floor (3.6, 4.3): under the path (public) or TcP below it (private)
        level = frame.position[..., 2] - (0.0 if model.public_path else adapt.tcp * h)
        floor = LevelFloor(lift(level))
    prev = support if support is not None else SupportState.empty(np.shape(h) if not frames
                                                                   else ())
    corr = correct(
        LEG_GEOMETRY, lift(np.broadcast_to(np.asarray(time, dtype=np.float64), np.shape(root)[:-1])
                           if frames else np.full(1, float(np.asarray(time)))),
        lift(root), lift(local[..., 0, :, :]), h, lift(q_coach),
        lift(sites.reshape(*sites.shape[:-2], 2, 4, 3)), lift(world[..., feet, :, :][..., 0]),
        lift(state.support).astype(bool), prev, model.constraint, floor, model.phases,
        iterations=iterations, phase=lift(state.phase),
        stance=lift(np.broadcast_to(gait.stance_fraction, np.shape(root)[:-1])),
        foot_y=lift(world[..., feet, :, :][..., 1]),
    )

    def unlift(a: ArrayLike) -> FloatArray:
        return np.asarray(a) if frames else np.asarray(a)[0]

    if model.constraint != 0:
        set_legs(local, unlift(corr.q))
        root = root + unlift(corr.dz)[..., None] * frame.up
        # only the legs changed: recompute their joints
        forward_kinematics(UNIT_SKELETON, local, np.zeros(3), (rel, world, LEG_CHAIN))
        sites = root[..., None, :] + h[..., None, None] * site_positions(UNIT_SKELETON, rel,
                                                                            world)
    positions = root[..., None, :] + h[..., None, None] * rel
    pose = Pose(
        time=np.asarray(time, dtype=np.float64),
        positions=positions,
        rotations=world,
        local=local,
        sites=sites,
        phase=state.phase,
        support=state.support,
        double_support=state.double_support,
        gait=gait,
        contact=unlift(corr.contact).astype(bool),
        active_support=unlift(corr.support).astype(np.intp),
        residual=unlift(corr.residual),
        coach=q_coach,
        progress=np.asarray(arc, dtype=np.float64),
    )
    return pose, corr.state


def _same_shape_and_style(g0: Gait, g1: Gait, p0: Personification, p1: Personification
                          ) -> bool:
    """Whether the primary adaptation of (g1, p1) is that of (g0, p0): it depends on the gait
    only through the free gait of its cycle length (VR shape) and on the style's alpha and
    beta."""
    if not np.array_equal(g0.vr_shape, g1.vr_shape):
        return False
    return all(np.array_equal(p0.values[k][t], p1.values[k][t])
               for k in ("alpha", "beta") for t in p1.values[k])


def adaptation(model: WalkerModel, gait: Gait, person: Personification) -> Adaptation:
    """The primary adaptation (4.3) of a batch; VP = VR * adaptation.lcp_ratio."""
    v = person.values
    return primary_adaptation(UNIT_SKELETON, model.table, gait, v["alpha"], v["beta"])


def noise_rates(person: Personification) -> dict[str, FloatArray]:
    """d tau / dt = 1 / smoothing of every trajectory's noise clock, (..., sides)."""
    out = {}
    for name in ALL_TRAJECTORIES:
        sm = person.values["noise_smoothing"][name]
        out[name] = 1.0 / (sm if name in SIDED_TRAJECTORIES else np.asarray(sm)[..., None])
    return out


class Crowd:
    """``n`` walkers stepped together by one vectorized computation.

    Parameters
    ----------
    n : number of walkers.
    height : body height(s) H, metres, scalar or (n,), in [0.5, 2.5].
    vr : initial relative velocity VR, scalar or (n,), in [0, 3].
    model : control-point table: ``calibrated`` (default), ``boulic1990``, a JSON file, or a
        :class:`ControlTable`.
    path : a :class:`~freewalk.paths.Path` (default: the line along +x).
    public_path : the virtual floor follows the path (True, default) or the average body
        coordinate system does (False), 4.3.
    start, lane : per-walker start arc length and sideways offset, metres.
    style : a :class:`~freewalk.model.personify.Style`, a shipped style's name or a JSON file
        (4.2); its walk-motor settings, if any, replace ``vr``.
    constraint : the support constraint of 4.3, 0 (none) to 5; 3 (default) plants the feet.
    floor : a :class:`~freewalk.model.floor.Floor` height field for constraint 5.
    phases : supports from the walk motor's support states rather than support requests.
    seed : added to the style's seed for the noise (walker i uses seed + i).
    response : time constant, seconds, with which the gait follows a changed setting (the
        setters set a target; each step moves the motor's entry values towards it by the
        factor 1 - exp(-dt / response)). A slider dragged by an animator then never makes the
        pose jump; 0 applies a setting at once (the gait then changes between two steps).
    """

    def __init__(
        self,
        n: int,
        height: ArrayLike = 1.75,
        vr: ArrayLike = 1.0,
        model: str | ControlTable = "calibrated",
        path: Path | None = None,
        public_path: bool = True,
        start: ArrayLike = 0.0,
        lane: ArrayLike = 0.0,
        style: Style | str | None = None,
        seed: int = 0,
        constraint: int = 3,
        floor: Floor | None = None,
        phases: bool = False,
        response: float = 0.3,
    ) -> None:
        count = check_int("n", n, 1, MAX_WALKERS)
        check_constraint(constraint)
        self.response = response
        shape = (count,)
        table = _as_table(model)
        heights = per_walker("height", height, count, *HEIGHT_RANGE, unit="m")
        sty = _as_style(style)
        self.style = sty
        self.model = WalkerModel(
            table=table,
            heights=heights,
            path=_as_path(path),
            public_path=check_flag("public_path", public_path),
            start=per_walker("start", start, count, -1e9, 1e9, unit="m"),
            lane=per_walker("lane", lane, count, -1e6, 1e6, unit="m"),
            seeds=sty.seed + check_int("seed", seed, 0, 2**31) + np.arange(count),
            constraint=int(constraint),
            floor=_as_floor(floor),
            phases=check_flag("phases", phases),
        )
        gait = _style_gait(sty, per_walker("VR", vr, count, 0.0, VR_MAX, unit="Tj/s"), table)
        person = Personification.from_style(sty, count)
        start_adapt = adaptation(self.model, gait, person)
        self.state = WalkerState(
            time=0.0, t_pct=np.zeros(shape), d_rel=np.zeros(shape), d_pers=np.zeros(shape),
            vp=gait.vr * start_adapt.lcp_ratio, adapt=start_adapt, person=person,
            person_target=person,
            noise_clock={k: np.zeros_like(v) for k, v in noise_rates(person).items()},
            support=SupportState.empty(shape), gait=gait, target=gait,
        )
        # Initial correction (5.2): bring the start state onto the constraints.
        self._last = self._batch_pose(iterations=START_ITERATIONS)
        self._last_time, self._last_model = self.state.time, self.model

    @property
    def n(self) -> int:
        return int(self.model.heights.shape[0])

    @property
    def response(self) -> float:
        """Time constant of the response to a changed setting, seconds, in [0, 60]."""
        return self._response

    @response.setter
    def response(self, value: float) -> None:
        self._response = check_scalar("response", value, 0.0, MAX_RESPONSE, unit="s")

    # -- the walk motor's entry points (4.1), each may change at every step -------------------
    # Each setter takes a number (every walker) or a sequence of n numbers, checks it and the
    # gait it asks for (VR = LcR fc <= VR_MAX) at the call, and sets the target the gait then
    # follows (see _follow): a refused setting leaves the walker as it was.
    def _walkers(self, name: str, value: ArrayLike, low: float, high: float,
                 unit: str) -> FloatArray:
        return per_walker(name, value, self.n, low, high, unit=unit)

    def set_vr(self, vr: ArrayLike) -> None:
        """VR drives: LcR and Dc follow (free walking)."""
        v = self._walkers("VR", vr, 0.0, VR_MAX, "Tj/s")
        self.state.target = free_gait(v, self.model.table.laws)
        self.state.driven = "vr"

    def set_speed(self, speed_m_s: ArrayLike) -> None:
        """Walking speed in m/s: VR = speed / Tj (at most VR_MAX Tj/s, 3 Tj/s = about
        2.78 m/s for a 1.75 m body)."""
        s = self._walkers("speed", speed_m_s, 0.0, 15.0, "m/s")
        top = VR_MAX * self.model.leg_lengths
        if (s > top * (1.0 + 1e-12)).any():
            i = int(np.argmax(s > top * (1.0 + 1e-12)))
            raise ParameterError("speed", float(s[i]),
                                 f"a speed in [0, {float(top[i]):.3g}] m/s (VR <= {VR_MAX:g} "
                                 f"for a leg length of {float(self.model.leg_lengths[i]):.3g} m)")
        self.set_vr(np.minimum(s / self.model.leg_lengths, VR_MAX))

    def set_lcr(self, lcr: ArrayLike) -> None:
        """LcR alone: Dc is held, VR adjusted."""
        ln = self._walkers("LcR", lcr, 0.0, self.model.table.laws.lcr_max, "Tj")
        held = self.state.target.fc
        _check_vr("LcR", ln, ln, held)
        self.state.target = gait_from_lcr(ln, held, self.model.table.laws)
        self.state.driven = "lcr"

    def set_fc(self, fc: ArrayLike) -> None:
        """fc alone (0 freezes): LcR is held, VR adjusted."""
        f = self._walkers("fc", fc, 0.0, FC_MAX, "Hz")
        held = self.state.target.lcr
        _check_vr("fc", f, held, f)
        self.state.target = gait_from_fc(f, held, self.model.table.laws)
        self.state.driven = "fc"

    def set_dc(self, dc: ArrayLike) -> None:
        """Dc alone (inf freezes): LcR is held, VR adjusted."""
        d = as_numbers("Dc", dc)
        if d.ndim > 1 or (d.ndim == 1 and d.shape != (self.n,)):
            per_walker("Dc", d, self.n, 0.0, np.inf)  # raises the shape error
        self.set_fc(fc_from_dc(np.broadcast_to(d, (self.n,))))

    def set_lcr_fc(self, lcr: ArrayLike, fc: ArrayLike) -> None:
        """LcR and fc together: VR adjusted."""
        ln = self._walkers("LcR", lcr, 0.0, self.model.table.laws.lcr_max, "Tj")
        f = self._walkers("fc", fc, 0.0, FC_MAX, "Hz")
        _check_vr("LcR", ln, ln, f)
        self.state.target = gait_from_lcr_fc(ln, f, self.model.table.laws)
        self.state.driven = "lcr+fc"

    # -- personification (4.2), continuously modifiable -------------------------------------
    def set_style(self, style: Style | str) -> None:
        """Move every personification value (and the style's motor settings) to a style."""
        sty = _as_style(style)
        self.style = sty
        self.state.person_target = Personification.from_style(sty, self.n)
        if sty.motor:
            self.state.target = _style_gait(sty, self.state.target.vr, self.model.table)
            self.state.driven = "vr" if "vr" in sty.motor else "lcr+fc"

    def set_personification(self, name: str, *, alpha: ArrayLike | None = None,
                            beta: ArrayLike | None = None,
                            noise_amplitude: ArrayLike | None = None,
                            noise_smoothing: ArrayLike | None = None) -> None:
        """Change one trajectory's alpha, beta or noise (for sided trajectories a value or
        [left, right]); checked against the style bounds."""
        from freewalk.model.personify import style_from_dict

        if not isinstance(name, str) or name not in ALL_TRAJECTORIES:
            raise StyleError(f"personification: name={name!r} is not a trajectory; known: "
                             f"{list(ALL_TRAJECTORIES)}")
        entry: dict[str, object] = {}
        current = self.state.person_target.values
        where = f"personification: {name}"
        if alpha is not None:
            entry["alpha"] = _plain(f"{where}.alpha", alpha)
        if beta is not None:
            entry["beta"] = _plain(f"{where}.beta", beta)
        if noise_amplitude is not None or noise_smoothing is not None:
            amp = noise_amplitude if noise_amplitude is not None else current[
                "noise_amplitude"][name][0]
            sm = noise_smoothing if noise_smoothing is not None else current[
                "noise_smoothing"][name][0]
            entry["noise"] = {"amplitude": _plain(f"{where}.noise.amplitude", amp),
                              "smoothing": _plain(f"{where}.noise.smoothing", sm)}
        checked = style_from_dict({"trajectories": {name: entry}}, "personification")
        target = self.state.person_target
        for kind, store in (("alpha", checked.alpha), ("beta", checked.beta),
                            ("noise_amplitude", checked.noise_amplitude),
                            ("noise_smoothing", checked.noise_smoothing)):
            if name in store:
                val = store[name] if name in SIDED_TRAJECTORIES else store[name][0]
                target = target.changed(kind, name, val)
        self.state.person_target = target

    def set_constraint(self, constraint: int) -> None:
        """Switch the support constraint (0-5) from the next step on."""
        check_constraint(constraint)
        self.model = replace(self.model, constraint=int(constraint))

    def set_phases(self, phases: bool) -> None:
        """Supports from the walk motor's mandatory support and balance ranges (True) or
        from support requests (False, the default), from the next step on (5.1 E)."""
        self.model = replace(self.model, phases=check_flag("phases", phases))

    # -- time --------------------------------------------------------------------------------
    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        """Advance every walker by ``dt`` seconds and return their poses (5.1 A-D).

        ``gait`` (optional) is the gait at the end of the step, taken as is; by default the
        gait moves towards the setters' target (see ``response``). The rates are averaged
        over the step (trapezoid rule)."""
        check_scalar("dt", dt, 0.0, 10.0, unit="s")
        if gait is not None:
            gait = self._own_gait(gait)
        saved = replace(self.state)
        pose = self._advance(dt, gait)
        again = np.flatnonzero(np.asarray(pose.residual) > SUBSTEP_RESIDUAL)
        if dt > MIN_SUBSTEP and again.size:
            # 5.2: an adaptive time increment resolves corrections too large for one step;
            # only the walkers that need it take the step again, in two halves, so that a
            # walker moves as it would alone whatever crowd it is in
            pose = self._substep(saved, again, dt, gait, pose)
        self._last, self._last_time, self._last_model = pose, self.state.time, self.model
        return pose

    def _own_gait(self, gait: Gait) -> Gait:
        """A gait given to :meth:`step`, checked and broadcast to (n,) per walker."""
        if not isinstance(gait, Gait):
            raise ParameterError("gait", gait, "a freewalk.model.motor.Gait (free_gait(vr), ...)")
        try:
            return Gait(*(np.array(np.broadcast_to(np.asarray(getattr(gait, f.name),
                                                              dtype=np.float64), (self.n,)))
                          for f in fields(Gait)))
        except ValueError as exc:
            raise ShapeError("gait", np.shape(gait.vr),
                             f"a gait of one walker or of {self.n}") from exc

    def _substep(self, saved: WalkerState, walkers: IntArray, dt: float, gait: Gait | None,
                 pose: Pose) -> Pose:
        """Take the step from ``saved`` again in two halves for ``walkers`` only; returns the
        crowd's pose with theirs replaced (their state too)."""
        n = self.n
        part = copy.copy(self)
        part.model = batch.take(self.model, walkers, n)
        part.state = batch.take(saved, walkers, n)
        sub_gait = None if gait is None else batch.take(gait, walkers, n)
        part._advance(0.5 * dt, sub_gait)
        sub_pose = part._advance(0.5 * dt, sub_gait)
        self.state = batch.put(self.state, walkers, part.state, n)
        return batch.put(pose, walkers, sub_pose, n)

    def _advance(self, dt: float, gait: Gait | None) -> Pose:
        st = self.state
        before = st.gait
        after = gait if gait is not None else self._follow(before, st.target, dt)
        rates_before = noise_rates(st.person)
        person_before = st.person
        a = 1.0 if self.response == 0.0 else 1.0 - float(np.exp(-dt / self.response))
        st.person = st.person.toward(st.person_target, a) if dt > 0 else st.person
        rates_after = noise_rates(st.person)
        if not _same_shape_and_style(before, after, person_before, st.person):
            st.adapt = adaptation(self.model, after, st.person)
        vp_after = np.asarray(after.vr * st.adapt.lcp_ratio)
        st.t_pct = trapezoid_step(st.t_pct, before.fc, after.fc, dt)
        st.d_rel = trapezoid_step(st.d_rel, before.vr, after.vr, dt)
        st.d_pers = trapezoid_step(st.d_pers, st.vp, vp_after, dt)
        st.noise_clock = {k: trapezoid_step(v, rates_before[k], rates_after[k], dt)
                          for k, v in st.noise_clock.items()}
        st.vp = vp_after
        st.time += float(dt)
        st.gait = after
        return self._batch_pose()

    def _follow(self, gait: Gait, target: Gait, dt: float) -> Gait:
        """Move the motor's entry values a step towards the target (first-order response,
        :func:`freewalk.model.motor.gait_toward`): VR itself when the animator drives VR and the
        gait is free (it stays free), else LcR and fc, linearly, with fc limited to
        VR_MAX / LcR so that the gait on the way is always one the motor accepts."""
        if self.response == 0.0 or dt == 0.0:
            return target if dt > 0.0 or self.response == 0.0 else gait
        a = 1.0 - float(np.exp(-dt / self.response))
        return gait_toward(gait, target, a, self.model.table.laws,
                           by_vr=self.state.driven == "vr")

    def pose(self) -> Pose:
        """The poses at the current state, without advancing: the last step's poses, or, after
        a change of the model data (a path, a constraint, a place on the path), the poses
        computed again at the current state (the support analysis carried between steps is
        left as it was)."""
        if self._last_model is self.model and self._last_time == self.state.time:
            return self._last
        support = self.state.support
        pose = self._batch_pose()
        self.state.support = support
        return pose

    def _batch_pose(self, iterations: int = 6) -> Pose:
        st = self.state
        pose, st.support = pose_at(self.model, st.time, st.t_pct, st.d_pers, st.gait,
                                   st.person, st.noise_clock, st.support,
                                   iterations=iterations, adapt=st.adapt)
        return pose

    def with_path(self, path: Path, public: bool | None = None) -> None:
        """Follow another path from now on (the distance covered is kept)."""
        if not isinstance(path, Path):
            raise PathError(f"path={path!r}: expected a freewalk.paths.Path (Path.line(), "
                            "Path.circle(r), Path.from_points(...))")
        self.model = replace(
            self.model, path=path,
            public_path=self.model.public_path if public is None else check_flag(
                "public", public),
        )


MIN_SUBSTEP = 1.0 / 480.0
SUBSTEP_RESIDUAL = 0.005
"""A walker whose correction error stays above SUBSTEP_RESIDUAL (metres) after a step takes
that step again in two halves."""


START_ITERATIONS = 12
"""Iterations of the start's correction (a step's take 6). Measured on 2,000 walkers (VR 0-3,
H 0.5-2.5 m, lanes +-3 m, line and circle), against 40: at every constraint the same next
frames (the start's solution does not carry), a start pose within 0.15 mm, the residual the
same to 1 um (constraint 5: 0.17 mm instead of 0.03 on the plane; on the 10 % ramp with 3 cm
bumps, 500 walkers, the same 0.30 mm and a start within 0.18 mm)."""


MAX_WALKERS = 10_000_000
"""Largest crowd."""
MAX_RESPONSE = 60.0
"""Longest response time constant, seconds."""


def _check_vr(name: str, value: FloatArray, lcr: FloatArray, fc: FloatArray) -> None:
    """The gait a setter asks for must be one the motor accepts: VR = LcR fc <= VR_MAX."""
    vr = np.asarray(lcr * fc)
    over = vr > VR_MAX
    if over.any():
        i = int(np.argmax(over))
        raise ParameterError(
            name, float(value[i]),
            f"a value for which VR = LcR * fc <= {VR_MAX:g} Tj/s (here LcR={float(lcr[i]):g} "
            f"Tj and fc={float(fc[i]):g} Hz give VR={float(vr[i]):.4g})")


def _as_table(model: object) -> ControlTable:
    if isinstance(model, ControlTable):
        return model
    if isinstance(model, str | os.PathLike):
        return load_table(model)
    raise TableError(f"model={model!r}: expected a built-in table name, a JSON file or a "
                     "ControlTable")


def _as_path(path: object) -> Path:
    if path is None:
        return Path.line()
    if isinstance(path, Path):
        return path
    raise PathError(f"path={path!r}: expected a freewalk.paths.Path (Path.line(), "
                    "Path.circle(r), Path.from_points(...)); parse_path('line') reads a spec")


def _as_floor(floor: object) -> Floor | None:
    if floor is None or isinstance(floor, Floor):
        return floor
    raise FloorError(f"floor={floor!r}: expected a freewalk.model.floor.Floor (GridFloor, "
                     "load_floor(file), ...) or None")


def check_constraint(constraint: int) -> None:
    """The support constraints are 0 (none) to 5 (4.3)."""
    if isinstance(constraint, bool) or not isinstance(constraint, int | np.integer) or not (
        0 <= int(constraint) <= 5
    ):
        from freewalk.errors import ParameterError

        raise ParameterError("constraint", constraint, "an integer from 0 (none) to 5")


def _as_style(style: object) -> Style:
    if style is None:
        return Style()
    if isinstance(style, Style):
        return style
    if not isinstance(style, str | os.PathLike):
        raise StyleError(f"style={style!r}: expected a Style, a shipped style name or a JSON "
                         "file")
    from freewalk.model.personify import load_style

    return load_style(style)


def _style_gait(style: Style, vr: ArrayLike, table: ControlTable) -> Gait:
    """The gait a style asks for (its motor settings), else the free gait at ``vr``."""
    m = style.motor
    v = np.asarray(vr, dtype=np.float64)
    if "vr" in m:
        return free_gait(np.full(v.shape, m["vr"]), table.laws)
    if "lcr" in m or "fc" in m:
        base = free_gait(v, table.laws)
        lcr = np.full(v.shape, m["lcr"]) if "lcr" in m else base.lcr
        fc = np.full(v.shape, m["fc"]) if "fc" in m else base.fc
        return gait_from_lcr_fc(lcr, fc, table.laws)
    return free_gait(v.copy(), table.laws)


def _plain(where: str, value: ArrayLike) -> float | list[float]:
    """A personification value as a style holds it: a number or a list of numbers (the
    style's checks then give the allowed count and range)."""
    try:
        arr = as_numbers(where, value)
    except ParameterError as exc:
        raise StyleError(f"{where}: expected a number or [left, right], got "
                         f"{_show_value(value)}") from exc
    if arr.ndim > 1:
        raise StyleError(f"{where}: expected a number or [left, right], got an array of shape "
                         f"{arr.shape}")
    return float(arr) if arr.ndim == 0 else [float(x) for x in arr]


def _show_value(value: object, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Walker(Crowd):
    """One walker: a :class:`Crowd` of one, whose :meth:`step` returns its own pose
    (positions (21, 3))."""

    def __init__(
        self,
        height: float = 1.75,
        vr: float = 1.0,
        model: str | ControlTable = "calibrated",
        path: Path | None = None,
        public_path: bool = True,
        style: Style | str | None = None,
        seed: int = 0,
        constraint: int = 3,
        floor: Floor | None = None,
        phases: bool = False,
        response: float = 0.3,
    ) -> None:
        super().__init__(1, height=height, vr=vr, model=model, path=path,
                         public_path=public_path, style=style, seed=seed,
                         constraint=constraint, floor=floor, phases=phases, response=response)

    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        return super().step(dt, gait).take(0)

    def pose(self) -> Pose:
        return super().pose().take(0)
