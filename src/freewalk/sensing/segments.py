"""The body's segments as rigid bodies: centre, axis, length and velocity per frame.

Each segment runs from a joint to its child joint of the standard skeleton (3.1); the head,
which has no joint above it, runs from the Head joint along the head's own up axis for
:data:`HEAD_LENGTH` of the body height. Velocities are the centres' time derivatives (central
differences over the clip's frames, ``numpy.gradient``), world frame, metres per second.
Vectorized over frames and segments.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.skeleton import JOINT_INDEX
from freewalk.walking.clip import Motion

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


def segments(motion: Motion) -> Segments:
    """The segments of a clip (see the module docstring)."""
    p = motion.positions
    start = p[:, [JOINT_INDEX[s] for _, s, _ in SEGMENTS]]
    ends = []
    for _, s, e in SEGMENTS:
        if e is None:  # the head: along its own up axis
            up = motion.pose.rotations[:, JOINT_INDEX[s], :, 2]
            ends.append(p[:, JOINT_INDEX[s]] + HEAD_LENGTH * motion.skeleton.height * up)
        else:
            ends.append(p[:, JOINT_INDEX[e]])
    end = np.stack(ends, axis=1)
    d = end - start
    length = np.linalg.norm(d, axis=-1)
    centre = 0.5 * (start + end)
    t = motion.times
    vel = np.gradient(centre, t, axis=0) if motion.frames > 1 else np.zeros_like(centre)
    return Segments(names=SEGMENT_NAMES, positions=centre, velocities=vel,
                    axes=d / np.maximum(length, 1e-12)[..., None],
                    lengths=np.median(length, axis=0), starts=start, ends=end)
