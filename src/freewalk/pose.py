"""From trajectories to joint rotations: the model's angles placed on the standard skeleton.

Mapping (docs/conventions.md gives the same in a table). Joint frames: x forward, y left,
z up at rest; angles in degrees in the paper's signs.

* Root ``Hips`` (the pelvis, Oc): Rz(torsion) Rx(-list) Ry(-tilt) in the body frame. The
  paper's negative torsion brings the left hip forward, its negative list raises the left side
  (the pelvis falls on the swinging side), its negative tilt is a forward tilt.
* ``Spine`` undoes the reference pelvis rotation so the trunk stays upright (what a style
  adds to the pelvis rotations carries the trunk); ``Chest`` turns by the
  thorax torsion (in opposition to the pelvis); ``Neck`` turns back so the head faces the
  walking direction.
* Arms: shoulder flexion Ry(-a) at ``*Arm``, elbow flexion Ry(-a) at ``*ForeArm``.
* Legs (:func:`coach_legs`, :func:`freewalk.ik.leg_rotations`): at ``*UpLeg``
  Rx(-/+ adduction) Ry(-hip flexion) Rz(+/- Op), where the adduction
  brings the feet to the step width lcR Tj and Op (3.2) opens the feet outward; knee flexion
  Ry(+a) at ``*Leg``; ankle flexion Ry(-a) at ``*Foot`` (dorsiflexion lifts the toes); toe
  flexion Ry(-a) at ``*ToeBase``.
* Translations (Appendix A) move Oc in the body frame: forward along x, lateral along y,
  vertical along z, each times Tj; Oc rests at Tc above the virtual floor.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .checks import FloatArray
from .ik import SIDES, leg_rotations
from .rotations import rot_x, rot_y, rot_z, xyz_angles
from .skeleton import JOINT_INDEX, Skeleton
from .trajectories import Trajectories


def hip_adduction(skeleton: Skeleton, lcr_width: FloatArray, sway: ArrayLike = 0.0
                  ) -> FloatArray:
    """Adduction (degrees, >= 0 brings the foot toward the midline) that puts the feet at the
    step width lcR Tj given the hip joint spacing. ``sway`` (Tj, from the primary adaptation)
    is how far outside its half-width a foot would strike with the plain adduction (negative:
    inside, as the body's sway and the pelvis torsion make it): the leg is adducted by as much
    more, or less, so the feet land lcR Tj apart."""
    half_gap = skeleton.hip_half_width - 0.5 * lcr_width * skeleton.leg_length + np.asarray(
        sway) * skeleton.leg_length
    return np.asarray(np.degrees(np.arcsin(np.clip(half_gap / skeleton.leg_length, -1.0, 1.0))))


def pelvis_rotation(traj: Trajectories) -> FloatArray:
    """The pelvis in the body frame: Rz(torsion) Rx(-list) Ry(-tilt), (..., 3, 3)."""
    return np.asarray(
        rot_z(traj["pelvis_torsion"]) @ rot_x(-traj["pelvis_list"]) @ rot_y(-traj["pelvis_tilt"])
    )


def local_rotations(
    skeleton: Skeleton,
    traj: Trajectories,
    lcr_width: FloatArray,
    foot_angle: FloatArray,
    trunk_reference: Trajectories | None = None,
    sway: ArrayLike = 0.0,
    turn: ArrayLike = 0.0,
    legs: FloatArray | None = None,
) -> FloatArray:
    """Joint rotations (..., 21, 3, 3); entry 0 is the pelvis in the body frame. The legs are
    the coach legs (:func:`coach_legs` of ``sway`` and ``turn``), or ``legs`` when given.

    The ``Spine`` undoes the pelvis rotation of ``trunk_reference`` (default: of ``traj``):
    given the reference (unpersonified) trajectories, the trunk stays upright through the
    reference pelvis motion and follows what a style adds to it (a forward lean, a limp's
    list)."""
    shape = np.shape(traj["pelvis_torsion"])
    rot = np.broadcast_to(np.eye(3), (*shape, len(skeleton.joints), 3, 3)).copy()
    pelvis = pelvis_rotation(traj)
    ref = pelvis if trunk_reference is None else pelvis_rotation(trunk_reference)
    j = JOINT_INDEX
    rot[..., j["Hips"], :, :] = pelvis
    rot[..., j["Spine"], :, :] = np.swapaxes(ref, -1, -2)
    rot[..., j["Chest"], :, :] = rot_z(traj["thorax_torsion"])
    rot[..., j["Neck"], :, :] = rot_z(-traj["thorax_torsion"])
    for k, side in enumerate(("Left", "Right")):
        rot[..., j[side + "Arm"], :, :] = rot_y(-traj["shoulder_flexion"][..., k])
        rot[..., j[side + "ForeArm"], :, :] = rot_y(-traj["elbow_flexion"][..., k])
    set_legs(rot, coach_legs(skeleton, traj, lcr_width, foot_angle, sway, turn)
             if legs is None else legs)
    return rot


LEG_JOINTS = ("UpLeg", "Leg", "Foot", "ToeBase")


def coach_legs(
    skeleton: Skeleton, traj: Trajectories, lcr_width: FloatArray, foot_angle: FloatArray,
    sway: ArrayLike = 0.0, turn: ArrayLike = 0.0,
) -> FloatArray:
    """The coach legs (5.1 C) as joint angles q (..., 2, 7), radians, in the order of
    :data:`freewalk.ik.DOFS`: hip adduction (to the step width), hip flexion, hip rotation
    (the foot opening Op), knee, ankle and toe flexion, and foot inversion (0: the paper has
    no curve for it; the correction uses it).

    The hips carry the thighs through the pelvis list and torsion (freewalk's extension: the
    paper gives no hip adduction or rotation curve): the thigh keeps its frontal and
    transverse orientation in the body frame while the pelvis rocks and turns above it, and
    only its flexion is taken relative to the pelvis (as the clinical hip flexion is). So a
    supporting foot keeps its heading and stays flat instead of turning with the pelvis, and
    the hip adduction follows the pelvic obliquity as the measured one does (Schwartz 2008:
    stance hip adduction rises with the pelvis on the supporting side).

    ``turn`` (..., 2) radians is an extra yaw of each foot by its hip rotation, positive to
    the left: the anticipation of a turn (:mod:`freewalk.turning`)."""
    shape = np.shape(traj["hip_flexion"])
    s = SIDES
    add = np.broadcast_to(np.asarray(hip_adduction(skeleton, lcr_width, sway))[..., None],
                          shape)
    op = np.broadcast_to(np.asarray(foot_angle, dtype=np.float64)[..., None], shape)
    tilt = rot_y(-np.asarray(traj["pelvis_tilt"]))[..., None, :, :]
    # thigh in the body frame: the tilted pelvis, then adduction, flexion and opening
    yaw = s * op + np.degrees(np.asarray(turn, dtype=np.float64))
    thigh = tilt @ rot_x(-s * add) @ rot_y(-traj["hip_flexion"]) @ rot_z(yaw)
    local = np.swapaxes(pelvis_rotation(traj), -1, -2)[..., None, :, :] @ thigh
    a, b, c = np.moveaxis(np.degrees(xyz_angles(local)), -1, 0)
    q = np.stack([-s * a, -b, s * c, traj["knee_flexion"], traj["ankle_flexion"],
                  traj["toe_flexion"], np.zeros(shape)], axis=-1)
    return np.asarray(np.radians(q))


def set_legs(rot: FloatArray, q: FloatArray) -> None:
    """Write the leg joints' local rotations (in place) from angles q (..., 2, 7), radians."""
    parts = leg_rotations(q)  # each (..., 2, 3, 3)
    for k, side in enumerate(("Left", "Right")):
        for name, r in zip(LEG_JOINTS, parts, strict=True):
            rot[..., JOINT_INDEX[side + name], :, :] = r[..., k, :, :]


def root_offset(skeleton: Skeleton, traj: Trajectories) -> FloatArray:
    """Position of Oc in the body frame relative to the average position on the virtual
    floor (..., 3), metres: Tj (forward, lateral, vertical) + (0, 0, Tc)."""
    tj = skeleton.leg_length
    return np.stack(
        [
            tj * traj["forward"],
            tj * traj["lateral"],
            skeleton.spine_height + tj * traj["vertical"],
        ],
        axis=-1,
    )
