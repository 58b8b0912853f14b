"""The body's segments as rigid bodies: centre, axis, length and velocity per frame.

Each segment runs from a joint to its child joint of the standard skeleton (3.1); the head,
which has no joint above it, runs from the Head joint along the head's own up axis for
:data:`HEAD_LENGTH` of the body height. A segment's length is the skeleton's (the distance of
its two joints in the rest pose: the bones are rigid, so it holds at every frame). Velocities
are the centres' time derivatives, world frame, metres per second: central differences over
the clip's frames (``numpy.gradient``: second order inside, one-sided at the first and last
frame). Vectorized over frames and segments.

:func:`segments` takes a clip in memory; :class:`SegmentTracker` takes a clip chunk by chunk
(the streaming exports), one frame behind the chunks so that the velocity of a chunk's last
frame sees the next chunk's first: the velocities are those of the whole clip.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.skeleton import JOINT_INDEX, Skeleton

if TYPE_CHECKING:
    from freewalk.walking.clip import Motion
    from freewalk.walking.records import Pose

SEGMENTS = (
    ("head", "Head", None),
    ("neck", "Neck", "Head"),
    ("torso", "Spine", "Neck"),
    ("pelvis", "Hips", "Spine"),
    ("left_upper_arm", "LeftArm", "LeftForeArm"),
    ("left_forearm", "LeftForeArm", "LeftHand"),
    ("right_upper_arm", "RightArm", "RightForeArm"),
    ("right_forearm", "RightForeArm", "RightHand"),
    ("left_thigh", "LeftUpLeg", "LeftLeg"),
    ("left_shank", "LeftLeg", "LeftFoot"),
    ("left_foot", "LeftFoot", "LeftToeBase"),
    ("right_thigh", "RightUpLeg", "RightLeg"),
    ("right_shank", "RightLeg", "RightFoot"),
    ("right_foot", "RightFoot", "RightToeBase"),
)
"""(name, start joint, end joint) of each segment; the head's end is above its joint."""
SEGMENT_NAMES = tuple(s[0] for s in SEGMENTS)
HEAD_LENGTH = 0.13
"""Length of the head above the Head joint, fraction of the body height (Contini's head and
neck 0.182 H less the neck)."""
TINY_LENGTH = 1e-12
"""Metres: the floor of a length divided by, so that a degenerate segment gives a zero axis
instead of a division by zero."""

_STARTS = [JOINT_INDEX[s] for _, s, _ in SEGMENTS]


@dataclass(frozen=True)
class Segments:
    """Per-frame kinematics of the segments (frames, S, ...), world frame, metres."""

    names: tuple[str, ...]
    positions: FloatArray
    """(F, S, 3) centres."""
    velocities: FloatArray
    """(F, S, 3) centres' velocities, m/s."""
    axes: FloatArray
    """(F, S, 3) unit axes, from the start joint to the end."""
    lengths: FloatArray
    """(S,) lengths."""
    starts: FloatArray
    """(F, S, 3) start points."""
    ends: FloatArray
    """(F, S, 3) end points."""


def segment_lengths(skeleton: Skeleton) -> FloatArray:
    """(S,) the segments' lengths, metres: their joints' distance in the skeleton's rest
    pose (every joint rotation the identity), the head's :data:`HEAD_LENGTH` of the height."""
    rest = np.zeros_like(skeleton.offsets)
    for j, parent in enumerate(skeleton.parents):
        rest[j] = skeleton.offsets[j] + (rest[parent] if parent >= 0 else 0.0)
    return np.array([HEAD_LENGTH * skeleton.height if e is None
                     else float(np.linalg.norm(rest[JOINT_INDEX[e]] - rest[JOINT_INDEX[s]]))
                     for _, s, e in SEGMENTS])


def segment_ends(pose: Pose, height: float) -> tuple[FloatArray, FloatArray]:
    """The start and end points (F, S, 3) of the segments of a pose batched over frames."""
    p = pose.positions
    ends = []
    for _, s, e in SEGMENTS:
        if e is None:  # the head: along its own up axis
            up = pose.rotations[:, JOINT_INDEX[s], :, 2]
            ends.append(p[:, JOINT_INDEX[s]] + HEAD_LENGTH * height * up)
        else:
            ends.append(p[:, JOINT_INDEX[e]])
    return p[:, _STARTS], np.stack(ends, axis=1)


def _centres_axes(start: FloatArray, end: FloatArray) -> tuple[FloatArray, FloatArray]:
    d = end - start
    length = np.linalg.norm(d, axis=-1)
    return 0.5 * (start + end), d / np.maximum(length, TINY_LENGTH)[..., None]


def segments(motion: Motion) -> Segments:
    """The segments of a clip (see the module docstring)."""
    start, end = segment_ends(motion.pose, motion.skeleton.height)
    centre, axes = _centres_axes(start, end)
    t = motion.times
    vel = np.gradient(centre, t, axis=0) if motion.frames > 1 else np.zeros_like(centre)
    return Segments(names=SEGMENT_NAMES, positions=centre, velocities=vel, axes=axes,
                    lengths=segment_lengths(motion.skeleton), starts=start, ends=end)


@dataclass(frozen=True)
class SegmentFrames:
    """The segments' kinematics over frames ``start`` .. ``start + len(time) - 1``."""

    start: int
    time: FloatArray
    """(n,) seconds."""
    positions: FloatArray
    """(n, S, 3) centres, metres."""
    velocities: FloatArray
    """(n, S, 3) m/s."""
    axes: FloatArray
    """(n, S, 3) unit axes."""


class SegmentTracker:
    """The segments of a clip given chunk by chunk, in order (:meth:`push`), then
    :meth:`finish`. Each call returns the frames whose velocity is known: a push returns
    every frame so far but the last (its velocity needs the next frame), ``finish`` returns
    the last one. The two frames before the next chunk are all that is kept."""

    def __init__(self, skeleton: Skeleton) -> None:
        self.height = skeleton.height
        self.lengths = segment_lengths(skeleton)
        self._done = 0
        """Frames returned so far."""
        self._time = np.zeros(0)
        self._centre = np.zeros((0, len(SEGMENTS), 3))
        self._axes = np.zeros((0, len(SEGMENTS), 3))
        """The last frames pushed (at most two): the last one is not returned yet."""
        self._last_velocity = np.zeros((len(SEGMENTS), 3))

    def push(self, pose: Pose) -> SegmentFrames:
        """Take the next chunk (a pose batched over frames)."""
        centre, axes = _centres_axes(*segment_ends(pose, self.height))
        time = np.concatenate([self._time, np.asarray(pose.time, dtype=np.float64)])
        centre = np.concatenate([self._centre, centre])
        axes = np.concatenate([self._axes, axes])
        if time.shape[0] < 2:  # a first chunk of one frame: its velocity waits
            self._time, self._centre, self._axes = time, centre, axes
            return self._frames(time[:0], centre[:0], centre[:0], axes[:0])
        vel = np.gradient(centre, time, axis=0)
        first = max(self._time.shape[0] - 1, 0)  # the first row not returned yet
        self._time, self._centre, self._axes = time[-2:], centre[-2:], axes[-2:]
        self._last_velocity = vel[-1]
        return self._frames(time[first:-1], centre[first:-1], vel[first:-1], axes[first:-1])

    def finish(self) -> SegmentFrames:
        """The clip's last frame (one-sided difference; zero velocity for a one-frame
        clip)."""
        if self._time.shape[0] == 0:
            return self._frames(self._time, self._centre, self._centre, self._axes)
        last = slice(-1, None)
        return self._frames(self._time[last], self._centre[last],
                            self._last_velocity[None], self._axes[last])

    def _frames(self, time: FloatArray, centre: FloatArray, vel: FloatArray,
                axes: FloatArray) -> SegmentFrames:
        out = SegmentFrames(start=self._done, time=time, positions=centre, velocities=vel,
                            axes=axes)
        self._done += time.shape[0]
        return out
