"""Rigs of the exports: which bones a BVH, GLB or FBX holds, their rest pose, and how each
bone follows freewalk's 21 joints (issue 13: rigs that engines know, a rest T-pose, a root
bone).

A *layout* (:class:`Layout`) lists the exported bones (names, parents, rest positions) and,
for each bone, the freewalk joint whose motion it carries. Every bone's frame is aligned with
the world at rest (x forward, y left, z up in freewalk's axes), as in freewalk's own skeleton
(Fig. 3), so a bone's rest offset is also its offset in its parent's frame.

Rest poses (``--rest``)
-----------------------
* ``model``: the skeleton of Fig. 3 standing, arms hanging (the default of the freewalk rig).
* ``tpose``: the same body with both arms raised sideways to the horizontal (the upper arm,
  forearm and hand turned by :data:`TPOSE_ARM_DEG` about the forward axis). Written as the
  rest pose of the file; the animation is unchanged in world space.

How a bone follows its joint
----------------------------
Let ``R_j(t), p_j(t)`` be joint j's world orientation and position, ``T_j`` the world rotation
that takes j's body part from the model's rest to the export's rest (the identity but for the
arms of the T-pose). A bone b carrying joint j has the world orientation
``W_b(t) = R_j(t) T_j^T`` and the position ``p_j(t) + R_j(t) d_b``, ``d_b`` its offset in
j's frame at the model's rest (0 for the bone of joint j itself; a point along the segment for
an *extra* bone of the target rig, e.g. Mixamo's ``Spine1``, held at rest relative to its
parent). The file stores ``W_parent^T W_b`` per bone: forward kinematics of the file with its
rest offsets gives freewalk's joint positions exactly.

A *root bone* (``ue5``'s ``root``; ``--root-bone`` for the freewalk rig, named ``Root``) sits
on the ground (z = 0) under the hips, aligned with the world, and carries the horizontal
motion of the hips (the root motion an engine extracts); the pelvis's translation is then
animated relative to it (:func:`translation`: the pelvis's position in the root's frame).
Every format carries it: a GLB or FBX as the translation of the pelvis node, a BVH as
position channels on the pelvis joint below the ROOT (:mod:`freewalk.io.bvh`).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.model.rotations import axis_rotation
from freewalk.model.skeleton import END_SITES, JOINT_INDEX, JOINTS, PARENTS, Skeleton

if TYPE_CHECKING:
    from freewalk.walking.clip import ClipStream, Motion
    from freewalk.walking.records import Pose

RESTS = ("model", "tpose")
"""Rest poses of ``--rest`` (module docstring)."""

TPOSE_ARM_DEG = 90.0
"""How far the T-pose raises each arm from hanging to horizontal, degrees (about the body's
forward axis: the left arm up to +y, the right arm to -y)."""

ROOT_BONE = "Root"
"""Name of the freewalk rig's root bone (``--root-bone``)."""

_ARM = ("Arm", "ForeArm", "Hand")


@dataclass(frozen=True)
class Bone:
    """One bone of a target rig: its name, its parent's name, the freewalk joint it carries
    (None: the root bone) and, for an extra bone, the fraction of the way from that joint to
    the child joint ``toward`` where it sits (held at rest relative to its parent)."""

    name: str
    parent: str | None
    joint: str | None
    toward: str | None = None
    fraction: float = 0.0


def _sides(left: tuple[Bone, ...], right_of: dict[str, str]) -> tuple[Bone, ...]:
    """The left bones and their mirror images (names through ``right_of``)."""
    def mirror(b: Bone) -> Bone:
        return Bone(right_of[b.name], right_of.get(b.parent or "", b.parent),
                    (b.joint or "").replace("Left", "Right") or None)
    return (*left, *(mirror(b) for b in left))


def _freewalk_bones() -> tuple[Bone, ...]:
    return tuple(Bone(n, JOINTS[p] if p >= 0 else None, n) for n, p in zip(JOINTS, PARENTS,
                                                                         strict=True))


MIXAMO_SPINE1_FRACTION = 0.5
"""Where Mixamo's ``Spine1`` (no freewalk joint) sits between Spine and Chest: half way."""
UE5_SPINE3_FRACTION = 0.5
"""Where the mannequin's ``spine_03`` (no freewalk joint) sits between Chest and Neck."""


def _mixamo_bones() -> tuple[Bone, ...]:
    m = "mixamorig:"
    left_names = ("LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand", "LeftUpLeg",
                  "LeftLeg", "LeftFoot", "LeftToeBase")
    parents = {"LeftShoulder": "Spine2", "LeftArm": "LeftShoulder", "LeftForeArm": "LeftArm",
               "LeftHand": "LeftForeArm", "LeftUpLeg": "Hips", "LeftLeg": "LeftUpLeg",
               "LeftFoot": "LeftLeg", "LeftToeBase": "LeftFoot"}
    left = tuple(Bone(m + n, m + parents[n], n) for n in left_names)
    right_of = {m + n: m + n.replace("Left", "Right") for n in left_names}
    return (Bone(m + "Hips", None, "Hips"), Bone(m + "Spine", m + "Hips", "Spine"),
            Bone(m + "Spine1", m + "Spine", "Spine", "Chest", MIXAMO_SPINE1_FRACTION),
            Bone(m + "Spine2", m + "Spine1", "Chest"), Bone(m + "Neck", m + "Spine2", "Neck"),
            Bone(m + "Head", m + "Neck", "Head"), *_sides(left, right_of))


def _ue5_bones() -> tuple[Bone, ...]:
    names = (("clavicle", "LeftShoulder", "spine_03"), ("upperarm", "LeftArm", "clavicle"),
             ("lowerarm", "LeftForeArm", "upperarm"), ("hand", "LeftHand", "lowerarm"),
             ("thigh", "LeftUpLeg", "pelvis"), ("calf", "LeftLeg", "thigh"),
             ("foot", "LeftFoot", "calf"), ("ball", "LeftToeBase", "foot"))
    sided = {n for n, _, _ in names}
    left = tuple(Bone(n + "_l", p + "_l" if p in sided else p, j) for n, j, p in names)
    right_of = {n + "_l": n + "_r" for n in sided}
    return (Bone("root", None, None), Bone("pelvis", "root", "Hips"),
            Bone("spine_01", "pelvis", "Spine"), Bone("spine_02", "spine_01", "Chest"),
            Bone("spine_03", "spine_02", "Chest", "Neck", UE5_SPINE3_FRACTION),
            Bone("neck_01", "spine_03", "Neck"), Bone("head", "neck_01", "Head"),
            *_sides(left, right_of))


RIGS = {"freewalk": _freewalk_bones, "mixamo": _mixamo_bones, "ue5": _ue5_bones}
"""The rig presets of ``--rig``: their bones (the mapping is tabled in docs/export.md)."""


@dataclass(frozen=True)
class RigOptions:
    """What ``--rig``, ``--rest`` and ``--root-bone`` ask of an export."""

    rig: str = "freewalk"
    rest: str | None = None
    """None: the rig's own (``model`` for freewalk, ``tpose`` for the presets)."""
    root_bone: bool = False

    @property
    def is_default(self) -> bool:
        return self.rig == "freewalk" and self.rest in (None, "model") and not self.root_bone


def check_rig_options(options: RigOptions, suffix: str | None = None) -> RigOptions:
    """``options`` checked (names known; a format that can carry them when ``suffix``, the
    output's extension, is given): a ParameterError naming the option otherwise."""
    if options.rig not in RIGS:
        raise ParameterError("--rig", options.rig, f"one of {list(RIGS)}")
    if options.rest is not None and options.rest not in RESTS:
        raise ParameterError("--rest", options.rest, f"one of {list(RESTS)}")
    if options.root_bone and options.rig != "freewalk":
        raise ParameterError("--root-bone", True, f"the freewalk rig (--rig {options.rig} "
                             "has its own root)" if options.rig == "ue5" else
                             f"the freewalk rig (--rig {options.rig} has no root bone)")
    if suffix is None or options.is_default:
        return options
    suffix = suffix.lower()
    given = (("--rig", options.rig) if options.rig != "freewalk" else
             ("--rest", options.rest) if options.rest not in (None, "model") else
             ("--root-bone", True))
    if suffix not in (".bvh", ".glb", ".fbx"):
        raise ParameterError(given[0], given[1], f"a .bvh, .glb or .fbx output (a rig is a "
                             f"skeleton file's; not a {suffix})")
    return options


@dataclass(frozen=True)
class Layout:
    """The exported bones (module docstring): names, parents (parents first, one root), rest
    world positions (B, 3) in freewalk's axes, and how each follows the clip."""

    names: tuple[str, ...]
    parents: tuple[int, ...]
    rest: FloatArray
    joint: tuple[int, ...]
    """The freewalk joint each bone carries; -1: the root bone."""
    carry: FloatArray
    """(B, 3) d_b: the bone's offset in its joint's frame at the model's rest, metres."""
    turn: FloatArray
    """(B, 3, 3) T_j^T of the bone's joint."""
    offsets: FloatArray
    """(B, 3) rest offsets from the parent bone (the root's: its rest position), metres."""
    ends: dict[int, FloatArray]
    """End offset (rest axes, metres) of each leaf bone, for BVH End Sites."""
    of_joint: tuple[int, ...]
    """The bone carrying each of the 21 freewalk joints (the body mesh's skinning)."""
    tpose: FloatArray
    """(21, 3, 3) T_j of each freewalk joint."""
    root_bone: bool

    @property
    def moving(self) -> tuple[int, ...]:
        """Bones whose translation is animated: the root, and the pelvis under a root bone."""
        return (0, 1) if self.root_bone else (0,)


def _tpose_turns(skeleton: Skeleton, rest: str) -> FloatArray:
    """(21, 3, 3) T_j: the identity for the model's rest, the raised arms for the T-pose."""
    turns = np.tile(np.eye(3), (len(JOINTS), 1, 1))
    if rest == "tpose":
        for side, sign in (("Left", 1.0), ("Right", -1.0)):
            r = axis_rotation(0, np.asarray(np.radians(sign * TPOSE_ARM_DEG)))
            for part in _ARM:
                turns[JOINT_INDEX[side + part]] = r
    return turns


def _turned(turn: FloatArray, v: FloatArray) -> FloatArray:
    """``turn @ v``, and ``v`` itself when ``turn`` is the identity (bit for bit: the default
    export's offsets stay the skeleton's own)."""
    return v if np.array_equal(turn, np.eye(3)) else np.asarray(turn @ v)


def _model_rest(skeleton: Skeleton, turns: FloatArray) -> FloatArray:
    """(21, 3) joint positions in the export's rest: Hips at the spine height, each offset
    turned by its parent's T."""
    out = np.zeros((len(JOINTS), 3))
    out[0] = (0.0, 0.0, skeleton.spine_height)
    for j in range(1, len(JOINTS)):
        p = skeleton.parents[j]
        out[j] = out[p] + _turned(turns[p], skeleton.offsets[j])
    return out


def make_layout(skeleton: Skeleton, options: RigOptions = RigOptions()) -> Layout:
    """The layout of ``options`` (checked) for ``skeleton``."""
    check_rig_options(options)
    rest_name = options.rest or ("model" if options.rig == "freewalk" else "tpose")
    bones = list(RIGS[options.rig]())
    if options.root_bone:
        bones = [Bone(ROOT_BONE, None, None),
                 *(replace(b, parent=b.parent or ROOT_BONE) for b in bones)]
    turns = _tpose_turns(skeleton, rest_name)
    joint_rest = _model_rest(skeleton, turns)
    index = {b.name: i for i, b in enumerate(bones)}
    joint = tuple(JOINT_INDEX[b.joint] if b.joint else -1 for b in bones)
    carry = np.zeros((len(bones), 3))
    rest = np.zeros((len(bones), 3))
    for i, b in enumerate(bones):
        if b.toward is not None:
            carry[i] = b.fraction * skeleton.offsets[JOINT_INDEX[b.toward]]
        if joint[i] >= 0:
            rest[i] = joint_rest[joint[i]] + _turned(turns[joint[i]], carry[i])
        else:  # the root bone: on the ground under the hips
            rest[i] = (joint_rest[0][0], joint_rest[0][1], 0.0)
    parents = tuple(index[b.parent] if b.parent else -1 for b in bones)
    offsets = rest.copy()
    for i, p in enumerate(parents):
        if p < 0:
            continue
        j = joint[i]
        if min(j, joint[p]) >= 0 and not (carry[i].any() or carry[p].any()) \
                and joint[p] == skeleton.parents[j]:
            offsets[i] = _turned(turns[joint[p]], skeleton.offsets[j])
        else:
            offsets[i] = rest[i] - rest[p]
    ends = {i: _turned(turns[joint[i]], skeleton.end_site(JOINTS[joint[i]]))
            for i in range(len(bones)) if i not in parents and JOINTS[joint[i]] in END_SITES}
    of_joint = tuple(next(i for i, b in enumerate(bones) if b.joint == n and b.toward is None)
                     for n in JOINTS)
    return Layout(names=tuple(b.name for b in bones), parents=parents, rest=rest, joint=joint,
                  carry=carry, turn=np.swapaxes(turns[list(joint)], -1, -2), offsets=offsets,
                  ends=ends, of_joint=of_joint, tpose=turns, root_bone=joint[0] < 0)


def bone_pose(pose: Pose, layout: Layout) -> Pose:
    """``pose`` (frames first) as the layout's bones: positions (F, B, 3), world rotations and
    local rotations (F, B, 3, 3) (module docstring); the other fields unchanged."""
    src = np.asarray([max(j, 0) for j in layout.joint])
    r = pose.rotations[:, src]
    world = r @ layout.turn
    pos = pose.positions[:, src] + np.einsum("fbij,bj->fbi", r, layout.carry)
    if layout.root_bone:
        world[:, 0] = np.eye(3)
        pos[:, 0] = pose.positions[:, 0] * np.array([1.0, 1.0, 0.0])
    parents = np.asarray(layout.parents)
    local = world.copy()
    child = parents >= 0
    local[:, child] = np.swapaxes(world[:, parents[child]], -1, -2) @ world[:, child]
    return replace(pose, positions=pos, rotations=world, local=local)


def translation(pose: Pose, bone: int, parent: int) -> FloatArray:
    """(F, 3) a bone's position in its parent's frame (the root's: in the world), freewalk's
    axes, from a pose of the layout's bones (:func:`bone_pose`): what the translation
    channels of a moving bone (:attr:`Layout.moving`) hold."""
    pos = np.asarray(pose.positions[:, bone], dtype=np.float64)
    if parent < 0:
        return pos
    rel = pos - pose.positions[:, parent]
    return np.asarray(np.einsum("fji,fj->fi", pose.rotations[:, parent], rel))


def rigged(clip: Motion | ClipStream, layout: Layout) -> Motion | ClipStream:
    """The clip as the layout's bones (:func:`bone_pose`), in memory or chunk by chunk."""
    from freewalk.walking.clip import Chunk, Motion

    if isinstance(clip, Motion):
        return replace(clip, pose=bone_pose(clip.pose, layout), joints=layout.names)
    stream = clip

    def chunks() -> Iterator[Chunk]:
        for c in stream.chunks():
            yield Chunk(start=c.start, stop=c.stop, pose=bone_pose(c.pose, layout))

    return replace(stream, chunks=chunks, joints=layout.names)

