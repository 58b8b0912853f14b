"""Clips: a walker's poses at a fixed frame rate, computed a chunk of frames at a time.

:func:`walk_chunks` yields a clip chunk by chunk (bounded memory, for streaming exports);
:func:`walk_clip` computes a clip of a few chunks as one chunk and a longer one chunk by
chunk into the whole clip's arrays, as one :class:`Motion`. Both run the same
prediction as :meth:`Crowd.step` (walk motor, clock, trajectories, path; 5.1 B-D) over a
batch of frames instead of a batch of walkers: the clock's trapezoid rule becomes a running
sum over the frames, so a clip equals stepping a :class:`~freewalk.walking.crowd.Walker` frame by
frame (tests check it).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any, Unpack

import numpy as np

from freewalk.checks import FloatArray, check_range
from freewalk.errors import ParameterError
from freewalk.model.motor import LEG_FRACTION, VR_MAX, Gait, free_gait
from freewalk.model.skeleton import JOINTS, Skeleton, make_skeleton
from freewalk.walking.clock import cumulative
from freewalk.walking.options import (
    DEFAULT_VR,
    WalkOptions,
    WalkSettings,
    given_options,
    style_gait,
)
from freewalk.walking.pipeline import pose_at
from freewalk.walking.predict import adaptation
from freewalk.walking.records import Moment, Personification, Pose, WalkerModel
from freewalk.walking.schedule import Schedule

MAX_DURATION = 24 * 3600.0
"""Longest clip, seconds (a day: every export format but GLB streams, see freewalk.io)."""
FPS_RANGE = (1.0, 1000.0)
"""Frame rates a clip may have, Hz."""

if TYPE_CHECKING:
    from freewalk.walking.crowd import Walker

CHUNK_FRAMES = 4096
"""Frames computed per chunk: the unit of streaming (memory), cache blocking and progress."""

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


WARMUP_CYCLES = 2
"""Cycles walked before a looping clip starts (the supports and the correction settle)."""
MAX_CYCLES = 100
"""Most cycles a looping clip may hold."""


def walk_cycles(cycles: int, fps: float = 60.0, vr: float = 1.4, *,
                options: WalkOptions | None = None, **settings: Unpack[WalkSettings]
                ) -> Motion:
    """Exactly ``cycles`` gait cycles of free walking at a constant ``vr`` on a straight line,
    from a left heel strike to the next left heel strike ``cycles`` cycles later, both frames
    included: the last frame is the first again, moved on by the cycles' length, so the clip
    loops without a jump (a game engine's walk cycle; drop the last frame if the engine
    repeats it). The cycles fit a whole number of frames: the rate is ``fps`` adjusted by at
    most half a frame per clip (the clip's ``fps`` says which). The walk settles for
    :data:`WARMUP_CYCLES` cycles first. A style with noise cannot loop and is refused, as are
    a VR of 0 and a count outside [1, MAX_CYCLES]."""
    if isinstance(cycles, bool) or not isinstance(cycles, int | np.integer) or not (
            1 <= cycles <= MAX_CYCLES):
        raise ParameterError("cycles", cycles, f"a whole number of cycles in [1, {MAX_CYCLES}]")
    check_range("fps", fps, *FPS_RANGE, unit="Hz")
    check_range("vr", vr, 0.0, VR_MAX, low_open=True, unit="Tj/s")
    opts = given_options(1, options, settings)
    table, sty = opts.model, opts.style
    noisy = [k for k, a in sty.noise_amplitude.items() if np.any(np.asarray(a) != 0.0)]
    if noisy:
        raise ParameterError("style", sty.name or "style",
                             f"a style without noise for a looping clip (noise on {noisy})")
    period = float(cycles / table.laws.fc(vr))  # seconds
    steps = max(1, int(round(period * fps)))  # frames per loop, the last one excluded
    rate = steps / period
    warm = WARMUP_CYCLES * steps  # frames of the warm-up: a whole number of cycles too
    whole = walk_clip((warm + steps + 1) / rate, rate, vr=Schedule.constant(vr), options=opts)
    pose = _closed_loop(whole.skeleton, slice_pose(whole.pose, slice(warm, warm + steps + 1)))
    # (from the path's start and time 0: the warm-up's stride and time taken off)
    back = np.array([float(np.asarray(pose.progress)[0]), 0.0, 0.0])
    pose = replace(pose, time=np.asarray(pose.time) - float(np.asarray(pose.time)[0]),
                   positions=pose.positions - back, sites=pose.sites - back,
                   progress=np.asarray(pose.progress) - back[0])
    return Motion(skeleton=whole.skeleton, fps=rate, pose=pose)


def _closed_loop(skeleton: Skeleton, pose: Pose) -> Pose:
    """``pose`` (frames first) with what its last frame misses of its first (moved on by the
    loop's advance) spread over the frames, growing linearly from nothing at the first frame:
    each joint's rotation by a growing share of its missing rotation (scipy's rotation vectors),
    the root by a growing share of its missing translation; positions and sites again by
    forward kinematics. A walk whose supports and correction have settled misses nothing (the
    clip is unchanged); the correction's discrete retries can leave about 0.5 mm."""
    from scipy.spatial.transform import Rotation

    from freewalk.model.skeleton import forward_kinematics, site_positions

    local = pose.local
    miss = Rotation.from_matrix(np.einsum("jab,jcb->jac", local[0], local[-1])).as_rotvec()
    w = np.linspace(0.0, 1.0, local.shape[0])[:, None, None]  # (F, 1, 1)
    turn = Rotation.from_rotvec((w * miss[None]).reshape(-1, 3)).as_matrix()
    new_local = np.einsum("fjab,fjbc->fjac", turn.reshape(*local.shape), local)
    root = pose.positions[:, 0]
    advance = float(np.asarray(pose.progress)[-1] - np.asarray(pose.progress)[0])
    gap = root[0] + np.array([advance, 0.0, 0.0]) - root[-1]
    rel, world = forward_kinematics(skeleton, new_local, np.zeros(3))
    new_root = root + w[:, :, 0] * gap[None]
    positions = new_root[:, None, :] + rel
    sites = new_root[:, None, :] + site_positions(skeleton, rel, world)
    return replace(pose, local=new_local, rotations=world, positions=positions, sites=sites)


def walk_clip(duration: float, fps: float = 60.0, vr: Schedule | None = None,
              speed: Schedule | None = None, progress: Progress | None = None, *,
              options: WalkOptions | None = None, **settings: Unpack[WalkSettings]) -> Motion:
    """Walk for ``duration`` seconds at ``fps``, VR (or speed in m/s) following a schedule.

    Frames are at t = k / fps, k = 0 .. round(duration fps) - 1, the clip starting at left heel
    strike (t% = 0) at the start of the path. ``style`` personifies the gait (4.2); a VR or
    speed schedule drives, and with neither the style's walk-motor settings do (as a
    :class:`~freewalk.walking.crowd.Walker` given no VR). The clip holds the frames of
    :func:`walk_chunks` (whose arguments these are): a clip of up to
    :data:`WHOLE_CLIP_CHUNKS` chunks computed as one chunk (its arrays are the clip's,
    nothing copied), a longer one chunk by chunk into the whole clip's arrays (memory: the
    clip and a chunk); ``progress(done, total)`` is called after each chunk."""
    frames = check_clip(duration, fps)
    size = frames if frames <= WHOLE_CLIP_CHUNKS * CHUNK_FRAMES else CHUNK_FRAMES
    stream = _stream(duration, fps, vr, speed, options, settings, size)
    whole: dict[str, Any] | None = None
    pose: Pose | None = None
    for chunk in stream:
        pose = chunk.pose
        if chunk.stop - chunk.start < stream.frames:  # one of several chunks: copied in
            whole = _into_clip(whole, pose, chunk.start, stream.frames)
        if progress is not None:
            progress(chunk.stop, stream.frames)
    if whole is not None:
        gait = Gait(**{f.name: whole["gait." + f.name] for f in fields(Gait)})
        pose = Pose(gait=gait, **{f: whole[f] for f in POSE_ARRAYS})
    assert pose is not None  # (a clip has at least one frame)
    return Motion(skeleton=stream.skeleton, fps=stream.fps, pose=pose)


WHOLE_CLIP_CHUNKS = 4
"""Chunks (of :data:`CHUNK_FRAMES`) up to which :func:`walk_clip` computes a clip as one
chunk: its memory is then the clip's poses and the chunk's intermediates (about as much
again), no more than concatenating chunks would take (both at once), and no frame is
copied."""


def _into_clip(whole: dict[str, Any] | None, pose: Pose, start: int, frames: int
               ) -> dict[str, Any]:
    """The arrays of a whole clip of ``frames`` frames (the pose's fields, the gait's as
    ``"gait.NAME"``), made at the first chunk with its dtypes and trailing shapes, with the
    chunk ``pose`` of frames ``start`` .. copied in."""
    parts = {f: np.asarray(getattr(pose, f)) for f in POSE_ARRAYS}
    parts.update({"gait." + f.name: np.asarray(getattr(pose.gait, f.name))
                  for f in fields(Gait)})
    if whole is None:
        whole = {k: np.empty((frames, *a.shape[1:]), dtype=a.dtype) for k, a in parts.items()}
    for k, a in parts.items():
        whole[k][start:start + a.shape[0]] = a
    return whole


@dataclass(frozen=True)
class Chunk:
    """Frames ``start`` .. ``stop - 1`` of a clip: their poses, batched over frames."""

    start: int
    stop: int
    pose: Pose


@dataclass(frozen=True)
class ClipStream:
    """A clip known before it is computed (frame count, skeleton, rate), whose frames are
    computed :data:`CHUNK_FRAMES` at a time when it is iterated: memory is bounded by a chunk
    whatever the duration. Iterating again recomputes the same frames."""

    skeleton: Skeleton
    fps: float
    frames: int
    chunks: Callable[[], Iterator[Chunk]]
    times: Callable[[int, int], FloatArray]
    """times(start, stop): the times of frames start .. stop - 1, seconds, known before the
    frames are computed (a glTF file states their range before its data)."""
    joints: tuple[str, ...] = JOINTS

    def __iter__(self) -> Iterator[Chunk]:
        return self.chunks()


def walk_chunks(duration: float, fps: float = 60.0, vr: Schedule | None = None,
                speed: Schedule | None = None, *, options: WalkOptions | None = None,
                **settings: Unpack[WalkSettings]) -> ClipStream:
    """The clip of :func:`walk_clip` as a stream of chunks of :data:`CHUNK_FRAMES` frames.

    Every argument is checked here, before any frame is computed (the VR schedule at every
    frame, chunk by chunk). Each chunk runs the pipeline (prediction then correction, 5.1 B-E,
    5.2) on its frames; what links a chunk to the one before is carried: the clock's running
    integrals t% and dP (trapezoid rule, 5.1 B: the last value and rate) and the support
    analysis (:class:`~freewalk.walking.supports.SupportState`)."""
    return _stream(duration, fps, vr, speed, options, settings, CHUNK_FRAMES)


def _stream(duration: float, fps: float, vr: Schedule | None, speed: Schedule | None,
            options: WalkOptions | None, settings: WalkSettings, size: int) -> ClipStream:
    """:func:`walk_chunks` in chunks of ``size`` frames."""
    frames = check_clip(duration, fps)
    if vr is not None and speed is not None:
        raise ParameterError("vr/speed", None, "one of a VR or a speed schedule, not both")
    opts = given_options(1, options, settings)
    model = WalkerModel.of(opts)
    gait_at = _schedule_gait(opts, vr, speed)
    # the schedule checked at every frame; the first chunk's gait kept for its first pass
    first = [gait_at(_times(0, min(frames, size), fps))]
    for k in range(size, frames, size):
        gait_at(_times(k, min(frames, k + size), fps))
    person = Personification.from_style(opts.style)
    rates = person.noise_rates() if person.noisy else {}
    # (the noise clocks are read only where there is noise: predict's noise_table)
    dt = 1.0 / fps

    def chunks() -> Iterator[Chunk]:
        t_pct = _RunningIntegral(dt)
        d_pers = _RunningIntegral(dt)
        support = None
        for k in range(0, frames, size):
            times = _times(k, min(frames, k + size), fps)
            gait = first.pop() if k == 0 and first else gait_at(times)
            adapt = adaptation(model.table, gait, person)
            moment = Moment(time=times, t_pct=t_pct.next(gait.fc),
                            d_pers=d_pers.next(gait.vr * adapt.lcp_ratio), gait=gait,
                            person=person,
                            noise_clock={n: times[:, None] * r for n, r in rates.items()},
                            adapt=adapt)
            pose, support = pose_at(model, opts, moment, support, walkers=0, frames=True)
            yield Chunk(start=k, stop=k + times.shape[0], pose=pose)

    return ClipStream(skeleton=make_skeleton(float(opts.height[0])), fps=float(fps),
                      frames=frames, chunks=chunks, times=lambda start, stop: _times(
                          start, stop, fps))


def _times(start: int, stop: int, fps: float) -> FloatArray:
    """The times of frames ``start`` .. ``stop - 1``, seconds: k / fps."""
    return np.arange(start, stop) / fps


def check_clip(duration: float, fps: float) -> int:
    """The frame count of a clip of ``duration`` seconds at ``fps``, both checked."""
    check_range("duration", duration, 0.0, MAX_DURATION, low_open=True, unit="s")
    check_range("fps", fps, *FPS_RANGE, unit="Hz")
    return max(1, int(round(duration * fps)))


def _schedule_gait(opts: WalkOptions, vr: Schedule | None, speed: Schedule | None
                   ) -> Callable[[FloatArray], Gait]:
    """The gait at given times: the free gait of the VR (or speed / Tj) schedule, checked at
    those times; with neither, the style's walk-motor gait (else the free gait at
    DEFAULT_VR), constant."""
    laws = opts.model.laws
    if vr is None and speed is None:
        still = style_gait(opts.style, np.full(1, DEFAULT_VR), opts.model)
        return lambda times: Gait(*(np.broadcast_to(np.asarray(getattr(still, f.name)),
                                                    times.shape).copy() for f in fields(Gait)))
    tj = LEG_FRACTION * float(opts.height[0])
    name = "VR" if vr is not None else "VR (speed / Tj)"

    def gait_at(times: FloatArray) -> Gait:
        values = vr(times) if vr is not None else speed(times) / tj  # type: ignore[misc]
        return free_gait(check_range(name, values, 0.0, VR_MAX, unit="Tj/s"), laws)

    return gait_at


def as_stream(clip: Motion | ClipStream, size: int = CHUNK_FRAMES) -> ClipStream:
    """``clip`` as a stream: a :class:`ClipStream` as it is, a :class:`Motion` (already in
    memory) cut in chunks of ``size`` frames (views of its arrays, no copies)."""
    if isinstance(clip, ClipStream):
        return clip
    motion = clip

    def chunks() -> Iterator[Chunk]:
        for k in range(0, motion.frames, size):
            sl = slice(k, min(motion.frames, k + size))
            yield Chunk(start=k, stop=sl.stop, pose=slice_pose(motion.pose, sl))

    return ClipStream(skeleton=motion.skeleton, fps=motion.fps, frames=motion.frames,
                      chunks=chunks, times=lambda start, stop: motion.times[start:stop],
                      joints=motion.joints)


def slice_pose(pose: Pose, frames: slice) -> Pose:
    """The frames ``frames`` of a clip's pose. Arrays without the clip's frame axis (a
    constant gait, a default field of a pose built by hand) are kept whole."""
    total = int(np.shape(pose.positions)[0])

    def cut(a: object) -> Any:
        arr = np.asarray(a)
        return arr[frames] if arr.ndim and arr.shape[0] == total else arr

    gait = Gait(*(cut(getattr(pose.gait, f.name)) for f in fields(Gait)))
    return Pose(gait=gait, **{f: cut(getattr(pose, f)) for f in POSE_ARRAYS})


class _RunningIntegral:
    """The trapezoidal running integral of :func:`freewalk.walking.clock.cumulative` (from 0), fed
    chunk by chunk: each chunk's values equal the whole clip's, bit for bit (the last value
    and rate are carried, and the running sum restarts from the last value, as one sum over
    the whole clip adds them)."""

    def __init__(self, dt: float) -> None:
        self.dt = dt
        self.value: FloatArray | None = None
        self.rate: FloatArray | None = None

    def next(self, rates: FloatArray) -> FloatArray:
        r = np.asarray(rates, dtype=np.float64)
        if self.value is None or self.rate is None:
            out = cumulative(r, self.dt)
        else:
            both = np.concatenate([self.rate[None], r])
            steps = 0.5 * self.dt * (both[1:] + both[:-1])
            out = np.cumsum(np.concatenate([self.value[None], steps]))[1:] + 0.0
        self.value, self.rate = out[-1], r[-1]
        return out


POSE_ARRAYS = ("time", "positions", "rotations", "local", "sites", "phase", "support",
               "double_support", "contact", "active_support", "residual", "coach", "progress")
"""The fields of a :class:`~freewalk.walking.crowd.Pose` that carry the frame axis in a clip."""


def record(walker: Walker, duration: float, fps: float = 60.0) -> Motion:
    """Step ``walker`` for ``duration`` seconds at ``fps`` and keep its poses as a clip: what
    the designer and crowds compute (frame by frame, with their settings' responses and the
    stepped correction), measured like a clip."""
    poses = [walker.step(1.0 / fps) for _ in range(check_clip(duration, fps))]
    return motion_of(poses, float(walker.model.heights[0]), fps)


def motion_of(poses: list[Pose], height: float, fps: float) -> Motion:
    """A clip of the poses one walker took frame by frame (a batch of one each)."""
    stacked = {f: np.stack([np.asarray(getattr(p, f)) for p in poses]) for f in POSE_ARRAYS}
    gait = Gait(**{f.name: np.stack([np.asarray(getattr(p.gait, f.name)) for p in poses])
                   for f in fields(Gait)})
    return Motion(skeleton=make_skeleton(height), fps=float(fps), pose=Pose(gait=gait, **stacked))
