"""The standard skeleton (3.1, Fig. 3) and batched forward kinematics.

21 joints, root ``Hips`` at the spine origin Oc (height Tc = 0.58 H), held as a ``parents``
index array plus rest offsets. At rest every joint frame is aligned with the body frame:
x forward, y to the left, z up. Segment lengths are fractions of the height H (Drillis and
Contini, the body proportions the paper uses with Fig. 3): hip joint 0.530 H (so the leg
length Tj = 0.53 H), knee 0.285 H, ankle 0.039 H, foot length 0.152 H, shoulder height
0.818 H, upper arm 0.186 H, forearm 0.146 H, hand 0.108 H, shoulder width 0.259 H, chin
0.870 H, top of head 1.0 H.

The hip joint centres are a quarter of the hip breadth (0.191 H) from the midline, 0.0955 H
apart (17 cm at 1.75 m): the hip breadth is the body's width, the joint centres sit inside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, IntArray, check_height
from freewalk.model.motor import LEG_FRACTION, SPINE_FRACTION
from freewalk.model.rows import as_rows, rows_view

JOINTS: tuple[str, ...] = (
    "Hips",
    "Spine",
    "Chest",
    "Neck",
    "Head",
    "LeftShoulder",
    "LeftArm",
    "LeftForeArm",
    "LeftHand",
    "RightShoulder",
    "RightArm",
    "RightForeArm",
    "RightHand",
    "LeftUpLeg",
    "LeftLeg",
    "LeftFoot",
    "LeftToeBase",
    "RightUpLeg",
    "RightLeg",
    "RightFoot",
    "RightToeBase",
)
"""Joint names of the exports (a contract of the file formats, docs/formats.md), parents
before children."""

PARENTS: tuple[int, ...] = (-1, 0, 1, 2, 3, 2, 5, 6, 7, 2, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19)

JOINT_INDEX = {name: i for i, name in enumerate(JOINTS)}

FOOT_LENGTH = 0.152
HIP_HALF_WIDTH = 0.191 / 4.0
ANKLE_HEIGHT = 0.039

# Rest offsets from the parent joint, fractions of H, in the parent's rest frame.
_OFFSETS = {
    "Hips": (0.0, 0.0, 0.0),
    "Spine": (0.0, 0.0, 0.07),
    "Chest": (0.0, 0.0, 0.07),
    "Neck": (0.0, 0.0, 0.098),
    "Head": (0.0, 0.0, 0.052),
    "LeftShoulder": (0.0, 0.02, 0.08),
    "LeftArm": (0.0, 0.259 / 2.0 - 0.02, 0.018),
    "LeftForeArm": (0.0, 0.0, -0.186),
    "LeftHand": (0.0, 0.0, -0.146),
    "LeftUpLeg": (0.0, HIP_HALF_WIDTH, LEG_FRACTION - SPINE_FRACTION),
    "LeftLeg": (0.0, 0.0, -0.245),
    "LeftFoot": (0.0, 0.0, -0.246),
    "LeftToeBase": (FOOT_LENGTH / 2.0, 0.0, -ANKLE_HEIGHT),
}

END_SITES = {
    "Head": (0.0, 0.0, 0.13),
    "LeftHand": (0.0, 0.0, -0.108),
    "RightHand": (0.0, 0.0, -0.108),
    "LeftToeBase": (FOOT_LENGTH / 4.0, 0.0, 0.0),
    "RightToeBase": (FOOT_LENGTH / 4.0, 0.0, 0.0),
}
"""Segment ends without a joint (top of head, hand tips, toe tips), fractions of H."""

SITE_NAMES = (
    "LeftHeel",
    "LeftBase",
    "LeftToe",
    "LeftExtremity",
    "RightHeel",
    "RightBase",
    "RightToe",
    "RightExtremity",
)
"""The four supports of each foot (5.1 E): heel, base (under the ankle), toe (under the toe
joint) and extremity (toe tip)."""

# (joint carrying the site, offset in that joint's frame, fractions of H), left side.
_SITES_LEFT = (
    ("LeftFoot", (-FOOT_LENGTH / 4.0, 0.0, -ANKLE_HEIGHT)),
    ("LeftFoot", (0.0, 0.0, -ANKLE_HEIGHT)),
    ("LeftToeBase", (0.0, 0.0, 0.0)),
    ("LeftToeBase", (FOOT_LENGTH / 4.0, 0.0, 0.0)),
)


def _mirror(name: str) -> str:
    return name.replace("Left", "Right")


def _rest_offsets() -> FloatArray:
    out = np.zeros((len(JOINTS), 3))
    for name, off in _OFFSETS.items():
        out[JOINT_INDEX[name]] = off
        if name.startswith("Left"):
            out[JOINT_INDEX[_mirror(name)]] = (off[0], -off[1], off[2])
    return out


@dataclass(frozen=True)
class Skeleton:
    """The standard skeleton scaled to a body height (model data, immutable)."""

    height: float
    offsets: FloatArray
    """(21, 3) rest offsets from the parent, metres."""
    parents: tuple[int, ...] = PARENTS
    joints: tuple[str, ...] = JOINTS

    @property
    def leg_length(self) -> float:
        """Tj = 0.53 H, metres."""
        return LEG_FRACTION * self.height

    @property
    def spine_height(self) -> float:
        """Tc = 0.58 H, height of the spine origin Oc above the floor at rest, metres."""
        return SPINE_FRACTION * self.height

    @property
    def hip_half_width(self) -> float:
        """Distance of each hip joint centre from the midline, metres."""
        return HIP_HALF_WIDTH * self.height

    def end_site(self, joint: str) -> FloatArray:
        """Offset of the segment end beyond ``joint`` (metres), for BVH End Sites."""
        return np.asarray(END_SITES[joint], dtype=np.float64) * self.height

    def site_offsets(self) -> tuple[tuple[int, ...], FloatArray]:
        """Joint index and local offset (metres) of each of the eight support sites."""
        idx, offs = [], []
        for side in ("Left", "Right"):
            for joint, off in _SITES_LEFT:
                name = joint.replace("Left", side)
                sign = 1.0 if side == "Left" else -1.0
                idx.append(JOINT_INDEX[name])
                offs.append((off[0], sign * off[1], off[2]))
        return tuple(idx), np.asarray(offs) * self.height


def make_skeleton(height: ArrayLike = 1.75) -> Skeleton:
    """The standard skeleton for a body of ``height`` metres (in [0.5, 2.5])."""
    h = float(check_height(height))
    return Skeleton(height=h, offsets=_rest_offsets() * h)


_SKELETON_ROWS: dict[int, tuple[Skeleton, tuple[IntArray, FloatArray, IntArray, FloatArray]]] = {}


def skeleton_rows(skeleton: Skeleton) -> tuple[IntArray, FloatArray, IntArray, FloatArray]:
    """The skeleton as the kernels take it: parents, offsets, the sites' joints and offsets
    (computed once per skeleton)."""
    held = _SKELETON_ROWS.get(id(skeleton))
    if held is not None and held[0] is skeleton:
        return held[1]
    idx, offs = skeleton.site_offsets()
    rows = (np.asarray(skeleton.parents, dtype=np.int64),
            np.ascontiguousarray(skeleton.offsets, dtype=np.float64),
            np.asarray(idx, dtype=np.int64), np.ascontiguousarray(offs, dtype=np.float64))
    if len(_SKELETON_ROWS) > 16:
        _SKELETON_ROWS.clear()
    _SKELETON_ROWS[id(skeleton)] = (skeleton, rows)
    return rows


def forward_kinematics(
    skeleton: Skeleton,
    local_rotations: FloatArray,
    root_position: FloatArray,
    update: tuple[FloatArray, FloatArray, tuple[int, ...] | IntArray] | None = None,
) -> tuple[FloatArray, FloatArray]:
    """World joint positions and orientations, batched over any leading axes.

    Parameters
    ----------
    skeleton : rest offsets (J, 3) and parents.
    local_rotations : (..., J, 3, 3) rotation of each joint relative to its parent; entry 0 is
        the root's world orientation.
    root_position : (..., 3) world position of the root joint.

    Returns
    -------
    positions : (..., J, 3) world joint positions, metres.
    rotations : (..., J, 3, 3) world joint orientations.

    ``update`` = (positions, rotations, joints) recomputes only ``joints`` (parents first,
    the root excluded) of an earlier result whose other joints are unchanged (a corrected
    leg), in place.

    Compiled (:mod:`freewalk.model.fk_kernel`): one pass over the joints of each row.
    """
    from freewalk.model import fk_kernel  # numba loads on first use

    n = len(skeleton.parents)
    local = np.asarray(local_rotations, dtype=np.float64)
    batch = local.shape[:-3]
    rows = math.prod(batch)
    parents, offsets, _, _ = skeleton_rows(skeleton)
    flat_local = np.ascontiguousarray(local).reshape(rows, n, 3, 3)
    if update is not None:
        pos, rot, joints = update
        flat_pos, flat_rot = rows_view(pos, rows, (n, 3)), rows_view(rot, rows, (n, 3, 3))
        fk_kernel.fk_update_rows(parents, offsets, flat_local, np.asarray(joints, np.int64),
                                 flat_pos, flat_rot)
        if not pos.flags.c_contiguous:  # a copy was updated: write it back
            pos[...] = flat_pos.reshape(pos.shape)
        if not rot.flags.c_contiguous:
            rot[...] = flat_rot.reshape(rot.shape)
        return pos, rot
    root = np.asarray(root_position, dtype=np.float64)
    if root.shape[:-1] != batch:
        root = np.broadcast_to(root, (*batch, 3))
    rot = np.empty((*batch, n, 3, 3))
    pos = np.empty((*batch, n, 3))
    fk_kernel.fk_rows(parents, offsets, flat_local,
                      np.ascontiguousarray(root).reshape(rows, 3),
                      pos.reshape(rows, n, 3), rot.reshape(rows, n, 3, 3))
    return pos, rot


def site_positions(skeleton: Skeleton, positions: FloatArray, rotations: FloatArray,
                   out: FloatArray | None = None) -> FloatArray:
    """World positions (..., 8, 3) of the support sites :data:`SITE_NAMES`, written into
    ``out`` (C-contiguous, of that shape) where given."""
    from freewalk.model import fk_kernel

    _, _, idx, offs = skeleton_rows(skeleton)
    n = len(skeleton.parents)
    batch = positions.shape[:-2]
    rows = math.prod(batch)
    if out is None:
        out = np.empty((*batch, len(idx), 3))
    fk_kernel.site_rows(idx, offs,
                        np.ascontiguousarray(positions, dtype=np.float64).reshape(rows, n, 3),
                        np.ascontiguousarray(rotations, dtype=np.float64).reshape(
                            rows, n, 3, 3),
                        out.reshape(rows, len(idx), 3))
    return out


def placed(relative: FloatArray, root: FloatArray, height: ArrayLike,
           out: FloatArray | None = None) -> FloatArray:
    """World positions (..., K, 3) of points ``relative`` (..., K, 3) of the skeleton for
    H = 1 m (joints from :func:`forward_kinematics` at the origin, or sites) on a body of
    ``height`` (...) metres whose root is at ``root`` (..., 3): root + H relative
    (compiled: :func:`freewalk.model.fk_kernel.place_rows`), written into ``out`` (C-contiguous,
    of that shape) where given."""
    from freewalk.model import fk_kernel

    rel = np.asarray(relative, dtype=np.float64)
    batch = rel.shape[:-2]
    rows = math.prod(batch)
    if out is None:
        out = np.empty(rel.shape)
    fk_kernel.place_rows(
        np.ascontiguousarray(rel).reshape(rows, rel.shape[-2], 3), as_rows(root, batch, (3,)),
        as_rows(height, batch),
        out.reshape(rows, rel.shape[-2], 3))
    return out
