"""The model's angles in the clinical gait conventions of the measured data
(Vicon Plug-in Gait / CGM, src/freewalk/data/README.md), for one leg's cycle.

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
from freewalk.fitting.measured import REFERENCE_HEIGHT
from freewalk.model.motor import free_gait
from freewalk.model.pose import coach_legs, local_rotations, root_offset
from freewalk.model.skeleton import JOINT_INDEX, forward_kinematics, make_skeleton
from freewalk.model.trajectories import ControlTable, Trajectories, evaluate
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
"""Columns of ``freewalk cycle`` (a contract of the command line, docs/formats.md)."""


CYCLE_POINTS = 101
"""Default samples of a cycle, both ends included: a step of 1 % of the cycle (the default of
``freewalk cycle --points``)."""


def clinical_cycle(
    table: ControlTable, vr: float, height: float = REFERENCE_HEIGHT, points: int = CYCLE_POINTS
) -> dict[str, FloatArray]:
    """One cycle of the left leg from left heel strike, in clinical conventions (degrees).

    ``cycle`` runs over [0, 1] in ``points`` samples (both ends included, as in the data).
    The pose is the free gait's prediction at ``vr`` without personification, path or
    correction: walk motor (3.2, 3.3) -> trajectories (Appendices A, B) -> the primary
    adaptation's sway (5.1 C) -> coach legs and forward kinematics."""
    gait = free_gait(vr, table.laws)
    t = np.linspace(0.0, 1.0, points)
    traj = evaluate(table, t, gait.vr_shape, gait.stance_fraction)
    skel = make_skeleton(height)
    adapt = primary_adaptation(make_skeleton(1.0), table, gait, {}, {})
    rot = local_rotations(skel, traj, gait.lcr_width, gait.foot_angle, sway=adapt.sway)
    _, world = forward_kinematics(skel, rot, root_offset(skel, traj))
    hip = np.degrees(coach_legs(skel, traj, gait.lcr_width, gait.foot_angle, adapt.sway))
    angles = {"cycle": t, **_clinical_angles(traj, table.pelvis_tilt_offset),
              "foot_progression": _foot_progression(world),
              "hip_adduction": hip[:, 0, 0], "hip_rotation": -hip[:, 0, 2]}
    return {k: angles[k] for k in (*CYCLE_COLUMNS, *EXTRA_COLUMNS)}


EXTRA_COLUMNS = ("hip_adduction", "hip_rotation")
"""Columns of :func:`clinical_cycle` after :data:`CYCLE_COLUMNS` (for the validation page)."""


def _clinical_angles(traj: Trajectories, p: float) -> dict[str, FloatArray]:
    """The trajectories in clinical conventions (the module's mapping; P = ``p``)."""
    return {
        "pelvis_tilt": p - traj["pelvis_tilt"],
        "pelvis_obliquity": -traj["pelvis_list"],
        "pelvis_rotation": -traj["pelvis_torsion"],
        "hip_flexion": traj["hip_flexion"][:, 0] + p,
        "knee_flexion": traj["knee_flexion"][:, 0],
        "ankle_dorsiflexion": traj["ankle_flexion"][:, 0],
        "thorax_rotation": -traj["thorax_torsion"],
        "shoulder_flexion": traj["shoulder_flexion"][:, 0],
        "elbow_flexion": traj["elbow_flexion"][:, 0],
    }


def _foot_progression(world: FloatArray) -> FloatArray:
    """The left foot's long axis (the foot frame's x axis, parallel to the sole, heel to toe
    tip) against the walking direction +x, degrees, internal positive."""
    axis = world[:, JOINT_INDEX["LeftFoot"], :, 0]
    return np.asarray(-np.degrees(np.arctan2(axis[:, 1], axis[:, 0])))
