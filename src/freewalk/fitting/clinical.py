"""The model's angles in the clinical gait conventions of the measured data
(Vicon Plug-in Gait / CGM, shared/data/schwartz2008/README.md), for one leg's cycle.

Mapping, left leg, from left heel strike (docs/conventions.md):

* pelvis_tilt = P - pelvis tilt (paper), anterior positive. P is the tilt of the anatomical
  pelvis frame (ASIS-PSIS) at rest, a table value (clinical.pelvis_tilt_offset_deg).
* pelvis_obliquity = -pelvis list (paper): up on the measured side positive.
* pelvis_rotation = -pelvis torsion (paper): the measured side forward positive.
* hip_flexion = hip flexion (paper) + P: the thigh against the anatomical pelvis frame.
* knee_flexion, ankle_dorsiflexion, shoulder_flexion, elbow_flexion: the model's own angles
  (same signs).
* foot_progression: the foot's long axis (parallel to the sole) against the walking direction
  from forward kinematics, internal positive (toe-out negative).
* thorax_rotation = -thorax torsion (paper), the measured side forward positive.
* hip_adduction, hip_rotation (not in the CSV: for the validation page): the coach legs' hip
  adduction (positive toward the midline) and rotation (internal positive, the opening Op
  negated), which carry the thigh through the pelvis list and torsion
  (:func:`freewalk.model.pose.coach_legs`).
"""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.motor import free_gait
from freewalk.model.pose import coach_legs, local_rotations, root_offset
from freewalk.model.skeleton import JOINT_INDEX, forward_kinematics, make_skeleton
from freewalk.model.trajectories import ControlTable, evaluate
from freewalk.walking.adapt import primary_adaptation

CYCLE_COLUMNS = (
    "cycle",
    "pelvis_tilt",
    "pelvis_obliquity",
    "pelvis_rotation",
    "hip_flexion",
    "knee_flexion",
    "ankle_dorsiflexion",
    "foot_progression",
    "thorax_rotation",
    "shoulder_flexion",
    "elbow_flexion",
)
"""Columns of ``freewalk cycle`` (shared/DESIGN.md contract)."""


def clinical_cycle(
    table: ControlTable, vr: float, height: float = 1.75, points: int = 101
) -> dict[str, FloatArray]:
    """One cycle of the left leg from left heel strike, in clinical conventions (degrees).

    ``cycle`` runs over [0, 1] in ``points`` samples (both ends included, as in the data)."""
    gait = free_gait(vr, table.laws)
    t = np.linspace(0.0, 1.0, points)
    traj = evaluate(table, t, gait.vr_shape, gait.stance_fraction)
    p = table.pelvis_tilt_offset
    skel = make_skeleton(height)
    adapt = primary_adaptation(make_skeleton(1.0), table, gait, {}, {})
    rot = local_rotations(skel, traj, gait.lcr_width, gait.foot_angle, sway=adapt.sway)
    _, world = forward_kinematics(skel, rot, root_offset(skel, traj))
    # Foot long axis: the foot frame's x axis, parallel to the sole (heel to toe tip).
    axis = world[:, JOINT_INDEX["LeftFoot"], :, 0]
    progression = -np.degrees(np.arctan2(axis[:, 1], axis[:, 0]))
    hip = np.degrees(coach_legs(skel, traj, gait.lcr_width, gait.foot_angle, adapt.sway))
    return {
        "cycle": t,
        "pelvis_tilt": p - traj["pelvis_tilt"],
        "pelvis_obliquity": -traj["pelvis_list"],
        "pelvis_rotation": -traj["pelvis_torsion"],
        "hip_flexion": traj["hip_flexion"][:, 0] + p,
        "knee_flexion": traj["knee_flexion"][:, 0],
        "ankle_dorsiflexion": traj["ankle_flexion"][:, 0],
        "foot_progression": progression,
        "thorax_rotation": -traj["thorax_torsion"],
        "shoulder_flexion": traj["shoulder_flexion"][:, 0],
        "elbow_flexion": traj["elbow_flexion"][:, 0],
        "hip_adduction": hip[:, 0, 0],
        "hip_rotation": -hip[:, 0, 2],
    }
