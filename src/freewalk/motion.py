"""Clips: a walker's poses at a fixed frame rate, computed for all frames at once.

:func:`walk_clip` runs the same prediction as :meth:`Crowd.step` (walk motor, clock,
trajectories, path; 5.1 B-D) over a batch of frames instead of a batch of walkers: the clock's
trapezoid rule becomes a running sum over the frames, so a clip equals stepping a
:class:`~freewalk.walker.Walker` frame by frame (tests check it).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields

import numpy as np

from .adapt import Adaptation
from .checks import FloatArray, check_height, check_range
from .clock import cumulative
from .errors import ParameterError
from .floor import Floor
from .motor import LEG_FRACTION, Gait, free_gait
from .path import Path
from .personify import Style
from .schedule import Schedule
from .skeleton import JOINTS, Skeleton, make_skeleton
from .trajectories import ControlTable, load_table
from .walker import (
    Personification,
    Pose,
    Walker,
    WalkerModel,
    _as_style,
    adaptation,
    check_constraint,
    noise_rates,
    pose_at,
)

CHUNK_FRAMES = 4096
"""Frames computed per slice (cache blocking and progress reporting)."""

Progress = Callable[[int, int], None]
"""Called as progress(done_frames, total_frames)."""


@dataclass(frozen=True)
class Motion:
    """One walker's clip: poses batched over frames, at ``fps`` frames per second."""

    skeleton: Skeleton
    fps: float
    pose: Pose
    """Every array has the frame axis first: positions (F, 21, 3), local (F, 21, 3, 3)..."""
    joints: tuple[str, ...] = JOINTS

    @property
    def frames(self) -> int:
        return int(self.pose.positions.shape[0])

    @property
    def times(self) -> FloatArray:
        return np.asarray(self.pose.time)

    @property
    def positions(self) -> FloatArray:
        return self.pose.positions

    @property
    def root(self) -> FloatArray:
        """(F, 3) world position of the root joint."""
        return self.pose.positions[:, 0]


def walk_clip(
    duration: float,
    fps: float = 60.0,
    vr: Schedule | None = None,
    speed: Schedule | None = None,
    height: float = 1.75,
    model: str | ControlTable = "calibrated",
    path: Path | None = None,
    public_path: bool = True,
    style: Style | str | None = None,
    seed: int = 0,
    constraint: int = 3,
    floor: Floor | None = None,
    phases: bool = False,
    progress: Progress | None = None,
) -> Motion:
    """Walk for ``duration`` seconds at ``fps``, VR (or speed in m/s) following a schedule.

    Frames are at t = k / fps, k = 0 .. round(duration fps) - 1, the clip starting at left heel
    strike (t% = 0) at the start of the path. ``style`` personifies the gait (4.2); its motor
    settings, if any, are ignored here: the schedule drives."""
    check_range("duration", duration, 0.0, 24 * 3600.0, low_open=True, unit="s")
    check_range("fps", fps, 1.0, 1000.0, unit="Hz")
    h = float(check_height(height))
    if (vr is None) == (speed is None):
        raise ParameterError("vr/speed", None, "exactly one of a VR or a speed schedule")
    table = model if isinstance(model, ControlTable) else load_table(model)
    frames = max(1, int(round(duration * fps)))
    times = np.arange(frames) / fps
    tj = LEG_FRACTION * h
    values = vr(times) if vr is not None else speed(times) / tj  # type: ignore[misc]
    name = "VR" if vr is not None else "VR (speed / Tj)"
    gait = free_gait(check_range(name, values, 0.0, 3.0, unit="Tj/s"), table.laws)
    sty = _as_style(style)
    check_constraint(constraint)
    wm = WalkerModel(table=table, heights=np.array([h]), path=path or Path.line(),
                     public_path=public_path, seeds=np.array([sty.seed + int(seed)]),
                     constraint=int(constraint), floor=floor, phases=phases)
    person = Personification.from_style(sty)
    t_pct = cumulative(gait.fc, 1.0 / fps)
    adapt = adaptation(wm, gait, person)
    d_pers = cumulative(gait.vr * adapt.lcp_ratio, 1.0 / fps)
    clock = {k: times[:, None] * r for k, r in noise_rates(person).items()}
    parts: list[Pose] = []
    support = None
    for k in range(0, frames, CHUNK_FRAMES):
        sl = slice(k, min(frames, k + CHUNK_FRAMES))
        pose, support = pose_at(wm, times[sl], t_pct[sl], d_pers[sl], gait.take(sl), person,
                                {n: c[sl] for n, c in clock.items()}, support, walkers=0,
                                frames=True,
                                adapt=Adaptation(adapt.lcp_ratio[sl], adapt.tcp[sl],
                                                 adapt.sway[sl]))
        parts.append(pose)
        if progress is not None:
            progress(sl.stop, frames)
    return Motion(skeleton=make_skeleton(h), fps=float(fps), pose=_concat(parts, gait))


POSE_ARRAYS = ("time", "positions", "rotations", "local", "sites", "phase", "support",
               "double_support", "contact", "active_support", "residual", "coach")
"""The fields of a :class:`~freewalk.walker.Pose` that carry the frame axis in a clip."""


def _concat(parts: list[Pose], gait: Gait) -> Pose:
    if len(parts) == 1:
        return parts[0]
    cat = {f: np.concatenate([getattr(p, f) for p in parts]) for f in POSE_ARRAYS}
    return Pose(gait=gait, **cat)


def record(walker: Walker, duration: float, fps: float = 60.0) -> Motion:
    """Step ``walker`` for ``duration`` seconds at ``fps`` and keep its poses as a clip: what
    the designer and crowds compute (frame by frame, with their settings' responses and the
    stepped correction), measured like a clip."""
    check_range("duration", duration, 0.0, 24 * 3600.0, low_open=True, unit="s")
    check_range("fps", fps, 1.0, 1000.0, unit="Hz")
    poses = [walker.step(1.0 / fps) for _ in range(max(1, int(round(duration * fps))))]
    stacked = {f: np.stack([np.asarray(getattr(p, f)) for p in poses]) for f in POSE_ARRAYS}
    gait = Gait(**{f.name: np.stack([np.asarray(getattr(p.gait, f.name)) for p in poses])
                   for f in fields(Gait)})
    height = float(walker.model.heights[0])
    return Motion(skeleton=make_skeleton(height), fps=float(fps), pose=Pose(gait=gait, **stacked))
