"""The body carried by its stance leg: a prediction whose stance foot does not slide.

The walk motor advances the body by LcR per cycle (3.2) while the legs follow their angle
curves (Appendix B) from a body that oscillates about its average position (Appendix A). Unless
they agree, the foot on the floor slides in the prediction, and the correction (5.2) has to
hold it: the more it holds, the more it bends the legs away from their coach. Measured people
do not slide, so a model fitted to their angles and their step lengths should not either.

:func:`stance_drift` measures the disagreement on the prediction alone (no correction), for a
neutral walker on a straight line, over :data:`MID_STANCE`, where the whole foot rests on the
floor: the ankle's forward velocity in the world, per cycle, is

    LcR Tj + d(ankle_x)/dt%,

ankle_x being the ankle's position in the body frame relative to the body's average position
(the body's forward oscillation included). :func:`drift_samples` gives it sample by sample,
for the fit (:func:`freewalk.fitting.fit.fit_table`, ``carry_legs``), which moves the hip, knee and
ankle control points the least it can, against the measured curves, to bring it to zero.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.motor import LEG_FRACTION, free_gait
from freewalk.model.pose import local_rotations, root_offset
from freewalk.model.skeleton import JOINT_INDEX, forward_kinematics, make_skeleton
from freewalk.model.trajectories import ControlTable, evaluate
from freewalk.walking.adapt import primary_adaptation

MID_STANCE = (0.15, 0.45)
"""The mid-support of the left leg (t%), from after the opposite foot's take-off to before
the heel's rise, where the whole foot rests on the floor and its ankle should not move."""
SAMPLES = 61
"""Samples of the mid-support."""
STEP = 1e-4
"""t% step of the central differences."""

_UNIT = make_skeleton(1.0)


class Drift(NamedTuple):
    """The stance ankle's forward velocity over the mid-support, as a fraction of the body's
    speed: its mean (a drift forward if positive) and its root mean square."""

    mean: float
    rms: float


def _ankle_x(table: ControlTable, vr: float, t: FloatArray) -> FloatArray:
    """The left ankle's forward position in the body frame (unit height) at t% ``t``."""
    gait = free_gait(vr, table.laws)
    traj = evaluate(table, t, np.full(t.shape, float(gait.vr_shape)),
                    np.full(t.shape, float(gait.stance_fraction)))
    adapt = primary_adaptation(_UNIT, table, gait, {}, {})
    rot = local_rotations(_UNIT, traj, gait.lcr_width, gait.foot_angle, sway=adapt.sway)
    pos, _ = forward_kinematics(_UNIT, rot, root_offset(_UNIT, traj))
    return np.asarray(pos[:, JOINT_INDEX["LeftFoot"], 0])


def drift_samples(table: ControlTable, vr: float) -> FloatArray:
    """The stance ankle's forward velocity over the mid-support (SAMPLES,) as a fraction of
    the body's speed (0: still), uncorrected, at free walking ``vr`` > 0."""
    t = np.linspace(*MID_STANCE, SAMPLES)
    both = _ankle_x(table, vr, np.concatenate([t + STEP, t - STEP]))
    rate = (both[:SAMPLES] - both[SAMPLES:]) / (2.0 * STEP)  # per cycle, unit height
    body = float(table.laws.lcr(vr)) * LEG_FRACTION
    return np.asarray(1.0 + rate / body)


def stance_drift(table: ControlTable, vr: float) -> Drift:
    """The stance ankle's velocity over the mid-support against the body's, uncorrected."""
    if vr <= 0.0:
        return Drift(0.0, 0.0)
    ratio = drift_samples(table, vr)
    return Drift(float(np.mean(ratio)), float(np.sqrt(np.mean(ratio * ratio))))
