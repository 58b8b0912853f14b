"""Where an exported clip stands and faces: in place, and along the axis an engine expects.

freewalk walks along its path from the path's start, +X forward in its world (Z up), and the
exports map that world into their own axes (BVH and glTF: Y up, see docs/export.md). Game
engines usually want a cycle *in place* (the root's progression taken out, the engine moving
the character itself) and a forward axis of their own: glTF's convention is +Z forward.

* :func:`in_place` takes out the progression along a straight path: each frame moves back by
  the distance its body's average position has walked (``Pose.progress``), so the sway, the
  bounce and the pelvis oscillations of Appendix A stay.
* :func:`facing` turns the whole clip about the vertical so that the walk faces the export's
  ``+x`` (as today), ``+z`` or ``-z`` (in the file's own, Y-up axes).

Both apply to a clip in memory or to a stream of chunks (each chunk is turned as it comes), and
return the same kind.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.model.rotations import rot_z
from freewalk.paths import LinePath, Path
from freewalk.walking.clip import Chunk, ClipStream, Motion
from freewalk.walking.records import Pose

FORWARD_AXES = {"+x": 0.0, "+z": -90.0, "-z": 90.0}
"""The yaw (degrees, about freewalk's Z up) that makes the walk face each file axis: the files
map freewalk's (x, y, z) to (x, z, -y), so its -Y is the file's +Z."""


def check_forward(forward: str) -> float:
    """The yaw of a forward axis name, or a ParameterError naming the allowed ones."""
    if forward not in FORWARD_AXES:
        raise ParameterError("forward", forward, f"one of {list(FORWARD_AXES)}")
    return FORWARD_AXES[forward]


def check_in_place(path: Path) -> FloatArray:
    """The walking direction of a straight path (3,), or a ParameterError: in place means
    walking on the spot, which a turning path cannot do without turning the figure."""
    if not isinstance(path, LinePath):
        raise ParameterError("in_place", True, "a straight path (--path line): a path that "
                             "turns cannot be walked in place")
    return np.asarray(path.frame(np.zeros(1)).forward[0], dtype=np.float64)


def place_pose(pose: Pose, shift: FloatArray | None, yaw: float) -> Pose:
    """``pose`` (frames first) moved back by ``shift`` (F, 3) and turned by ``yaw``."""
    pos, sites = pose.positions, pose.sites
    if shift is not None:
        pos = pos - shift[:, None, :]
        sites = sites - shift[:, None, :]
    if yaw == 0.0:
        return replace(pose, positions=pos, sites=sites)
    r = rot_z(yaw)
    local = pose.local.copy()
    local[:, 0] = r @ local[:, 0]
    return replace(pose, positions=pos @ r.T, sites=sites @ r.T,
                   rotations=np.einsum("ij,...jk->...ik", r, pose.rotations), local=local)


def _shift(pose: Pose, direction: FloatArray | None) -> FloatArray | None:
    if direction is None:
        return None
    return np.asarray(pose.progress, dtype=np.float64)[:, None] * direction[None, :]


def placed(clip: Motion | ClipStream, path: Path, in_place: bool = False,
           forward: str = "+x") -> Motion | ClipStream:
    """The clip walked on the spot (``in_place``, straight paths only) and facing
    ``forward``; the clip itself when neither applies. Checks both before any frame."""
    yaw = check_forward(forward)
    direction = check_in_place(path) if in_place else None
    if direction is None and yaw == 0.0:
        return clip
    if isinstance(clip, Motion):
        return replace(clip, pose=place_pose(clip.pose, _shift(clip.pose, direction), yaw))

    stream = clip

    def chunks() -> Iterator[Chunk]:
        for c in stream.chunks():
            yield Chunk(start=c.start, stop=c.stop,
                        pose=place_pose(c.pose, _shift(c.pose, direction), yaw))

    return replace(stream, chunks=chunks)
