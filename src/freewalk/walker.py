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

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike

from .checks import BoolArray, FloatArray, check_height, check_range
from .clock import cycle_state, trapezoid_step
from .motor import (
    LEG_FRACTION,
    SPINE_FRACTION,
    Gait,
    check_fc,
    check_lcr,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
)
from .path import Path
from .pose import local_rotations, root_offset
from .skeleton import Skeleton, forward_kinematics, make_skeleton, site_positions
from .trajectories import ControlTable, evaluate, load_table

UNIT_SKELETON = make_skeleton(1.0)
"""The standard skeleton for H = 1 m: every length scales with the height."""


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

    @property
    def leg_lengths(self) -> FloatArray:
        """Tj = 0.53 H of each walker, metres."""
        return LEG_FRACTION * self.heights

    def skeleton(self, index: int = 0) -> Skeleton:
        """The skeleton of walker ``index``, scaled to its height."""
        return make_skeleton(float(self.heights[index]))


@dataclass
class WalkerState:
    """What evolves while walking (one entry per walker)."""

    time: float
    t_pct: FloatArray
    """Unwrapped relative time t% of the left leg, cycles (integral of fc)."""
    d_rel: FloatArray
    """Covered relative distance dR, leg lengths (integral of VR)."""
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

    def take(self, index: int) -> Pose:
        """The pose of one walker of the batch."""
        g = self.gait
        return Pose(
            time=self.time,
            positions=self.positions[index],
            rotations=self.rotations[index],
            local=self.local[index],
            sites=self.sites[index],
            phase=self.phase[index],
            support=self.support[index],
            double_support=self.double_support[index],
            gait=Gait(*(np.asarray(getattr(g, f))[index] for f in _GAIT_FIELDS)),
        )


_GAIT_FIELDS = ("vr", "vr_shape", "lcr", "fc", "stance_fraction", "lcr_width", "foot_angle")


def pose_at(
    model: WalkerModel,
    time: ArrayLike,
    t_pct: FloatArray,
    d_rel: FloatArray,
    gait: Gait,
    heights: FloatArray,
    start: FloatArray,
    lane: FloatArray,
) -> Pose:
    """The pose at relative time ``t_pct`` and covered distance ``d_rel`` (5.1 C, D) for a
    batch of any shape; ``heights``, ``start`` and ``lane`` broadcast against it."""
    traj = evaluate(model.table, t_pct, gait.vr_shape, gait.stance_fraction)
    local = local_rotations(UNIT_SKELETON, traj, gait.lcr_width, gait.foot_angle)
    h = np.asarray(heights, dtype=np.float64)
    offset = h[..., None] * root_offset(UNIT_SKELETON, traj)
    if not model.public_path:
        offset[..., 2] -= SPINE_FRACTION * h
    offset[..., 1] += lane
    frame = model.path.frame(start + d_rel * LEG_FRACTION * h)
    heading = np.stack([frame.forward, frame.left, frame.up], axis=-1)  # (..., 3, 3)
    root = frame.position + np.einsum("...ij,...j->...i", heading, offset)
    local[..., 0, :, :] = heading @ local[..., 0, :, :]
    rel, world = forward_kinematics(UNIT_SKELETON, local, np.zeros(3))
    positions = root[..., None, :] + h[..., None, None] * rel
    sites = root[..., None, :] + h[..., None, None] * site_positions(UNIT_SKELETON, rel, world)
    state = cycle_state(t_pct, gait.stance_fraction)
    return Pose(
        time=np.asarray(time, dtype=np.float64),
        positions=positions,
        rotations=world,
        local=local,
        sites=sites,
        phase=state.phase,
        support=state.support,
        double_support=state.double_support,
        gait=gait,
    )


class Crowd:
    """``n`` walkers stepped together by one vectorized computation.

    Parameters
    ----------
    n : number of walkers.
    height : body height(s) H, metres, scalar or (n,), in [0.5, 2.5].
    vr : initial relative velocity VR, scalar or (n,), in [0, 3].
    model : control-point table: ``calibrated`` (default), ``boulic1990``, a JSON file, or a
        :class:`ControlTable`.
    path : a :class:`~freewalk.path.Path` (default: the line along +x).
    public_path : the virtual floor follows the path (True, default) or the average body
        coordinate system does (False), 4.3.
    start, lane : per-walker start arc length and sideways offset, metres.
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
        response: float = 0.3,
    ) -> None:
        count = int(check_range("n", n, 1, 10_000_000))
        self.response = float(check_range("response", response, 0.0, 60.0, unit="s"))
        shape = (count,)
        table = model if isinstance(model, ControlTable) else load_table(model)
        heights = np.broadcast_to(check_height(height), shape).copy()
        self.model = WalkerModel(
            table=table,
            heights=heights,
            path=path if path is not None else Path.line(),
            public_path=public_path,
            start=np.broadcast_to(check_range("start", start, -1e9, 1e9), shape).copy(),
            lane=np.broadcast_to(check_range("lane", lane, -1e6, 1e6), shape).copy(),
        )
        gait = free_gait(np.broadcast_to(np.asarray(vr, dtype=np.float64), shape).copy(),
                         table.temporal)
        self.state = WalkerState(
            time=0.0, t_pct=np.zeros(shape), d_rel=np.zeros(shape), gait=gait, target=gait
        )

    @property
    def n(self) -> int:
        return int(self.model.heights.shape[0])

    # -- the walk motor's entry points (4.1), each may change at every step -------------------
    def set_vr(self, vr: ArrayLike) -> None:
        """VR drives: LcR and Dc follow (free walking)."""
        v = np.broadcast_to(np.asarray(vr, dtype=np.float64), (self.n,))
        self.state.target = free_gait(v, self.model.table.temporal)
        self.state.driven = "vr"

    def set_speed(self, speed_m_s: ArrayLike) -> None:
        """Walking speed in m/s: VR = speed / Tj."""
        s = check_range("speed", speed_m_s, 0.0, 15.0, unit="m/s")
        self.set_vr(s / self.model.leg_lengths)

    def set_lcr(self, lcr: ArrayLike) -> None:
        """LcR alone: Dc is held, VR adjusted."""
        self.state.target = gait_from_lcr(
            check_lcr(lcr), self.state.target.fc, self.model.table.temporal
        )
        self.state.driven = "lcr"

    def set_fc(self, fc: ArrayLike) -> None:
        """fc alone (0 freezes): LcR is held, VR adjusted."""
        self.state.target = gait_from_fc(check_fc(fc), self.state.target.lcr,
                                         self.model.table.temporal)
        self.state.driven = "fc"

    def set_dc(self, dc: ArrayLike) -> None:
        """Dc alone (inf freezes): LcR is held, VR adjusted."""
        self.set_fc(fc_from_dc(dc))

    def set_lcr_fc(self, lcr: ArrayLike, fc: ArrayLike) -> None:
        """LcR and fc together: VR adjusted."""
        self.state.target = gait_from_lcr_fc(check_lcr(lcr), check_fc(fc),
                                             self.model.table.temporal)
        self.state.driven = "lcr+fc"

    # -- time --------------------------------------------------------------------------------
    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        """Advance every walker by ``dt`` seconds and return their poses (5.1 A-D).

        ``gait`` (optional) is the gait at the end of the step, taken as is; by default the
        gait moves towards the setters' target (see ``response``). The rates are averaged
        over the step (trapezoid rule)."""
        check_range("dt", dt, 0.0, 10.0, unit="s")
        st = self.state
        before = st.gait
        after = gait if gait is not None else self._follow(before, st.target, dt)
        st.t_pct = trapezoid_step(st.t_pct, before.fc, after.fc, dt)
        st.d_rel = trapezoid_step(st.d_rel, before.vr, after.vr, dt)
        st.time += float(dt)
        st.gait = after
        return self._batch_pose()

    def _follow(self, gait: Gait, target: Gait, dt: float) -> Gait:
        """Move the motor's entry values a step towards the target (first-order response):
        VR itself when the animator drives VR (the gait stays free), else LcR and fc."""
        if self.response == 0.0 or dt == 0.0:
            return target if dt > 0.0 or self.response == 0.0 else gait
        a = 1.0 - np.exp(-dt / self.response)
        temporal = self.model.table.temporal
        if self.state.driven == "vr":
            return free_gait(gait.vr + a * (target.vr - gait.vr), temporal)
        return gait_from_lcr_fc(gait.lcr + a * (target.lcr - gait.lcr),
                                gait.fc + a * (target.fc - gait.fc), temporal)

    def pose(self) -> Pose:
        """The poses at the current state, without advancing."""
        return self._batch_pose()

    def _batch_pose(self) -> Pose:
        st, m = self.state, self.model
        return pose_at(m, st.time, st.t_pct, st.d_rel, st.gait, m.heights, m.start, m.lane)

    def with_path(self, path: Path, public: bool | None = None) -> None:
        """Follow another path from now on (the distance covered is kept)."""
        self.model = replace(
            self.model, path=path,
            public_path=self.model.public_path if public is None else public,
        )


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
        response: float = 0.3,
    ) -> None:
        super().__init__(1, height=height, vr=vr, model=model, path=path,
                         public_path=public_path, response=response)

    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        return super().step(dt, gait).take(0)

    def pose(self) -> Pose:
        return self._batch_pose().take(0)
