"""Measures of a clip's contact with the floor (issue 4's definitions), shared by the bench
and the tests.

* Foot sliding: for each foot and each frame where the foot's lowest support point is within
  5 mm of the floor in that frame and in the next, the horizontal displacement of that point
  between the two frames (mm).
* Penetration: the depth of any support point below the floor (mm).
* Coach RMSE: the corrected leg joint angles against the coach legs (degrees).
* Correction jump (not a target of the issue, reported to show the correction's smoothness):
  the largest change between two frames of a leg angle's correction (corrected - coach),
  degrees, after the first half second (the start-up, where the first contacts are laid).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from freewalk.checks import FloatArray
from freewalk.errors import FreewalkError
from freewalk.model.floor import FlatFloor, Floor
from freewalk.model.rotations import xyz_angles
from freewalk.walking.clip import Motion

CONTACT_BAND = 0.005


class ContactMeasures(NamedTuple):
    sliding_mean_mm: float
    sliding_max_mm: float
    penetration_mm: float
    coach_rmse_deg: float
    contact_frames: int
    correction_jump_deg: float


def contact_measures(motion: Motion, floor: Floor | None = None) -> ContactMeasures:
    fl = floor if floor is not None else FlatFloor()
    sites = motion.pose.sites.reshape(motion.frames, 2, 4, 3)
    height = sites[..., 2] - fl.height(sites)  # (F, 2, 4)
    low = np.argmin(height, axis=-1)  # (F, 2)
    low_h = np.take_along_axis(height, low[..., None], axis=-1)[..., 0]
    near = (low_h[:-1] <= CONTACT_BAND) & np.take_along_axis(
        height[1:], low[:-1, :, None], axis=-1)[..., 0].__le__(CONTACT_BAND)
    a = np.take_along_axis(sites[:-1], low[:-1, :, None, None], axis=-2)[..., 0, :2]
    b = np.take_along_axis(sites[1:], low[:-1, :, None, None], axis=-2)[..., 0, :2]
    slide = np.linalg.norm(b - a, axis=-1)[near] * 1000.0
    pen = float(max(0.0, -height.min()) * 1000.0)
    q = _leg_angles(motion)
    dq = q - motion.pose.coach
    rmse = float(np.degrees(np.sqrt(np.mean(dq ** 2))))
    steady = dq[int(round(0.5 * motion.fps)):]
    jump = float(np.degrees(np.abs(np.diff(steady, axis=0)).max())) if len(steady) > 1 else 0.0
    return ContactMeasures(
        sliding_mean_mm=float(slide.mean()) if slide.size else 0.0,
        sliding_max_mm=float(slide.max()) if slide.size else 0.0,
        penetration_mm=pen,
        coach_rmse_deg=rmse,
        contact_frames=int(near.sum()),
        correction_jump_deg=jump,
    )


def _leg_angles(motion: Motion) -> FloatArray:
    """The legs' joint angles (F, 2, 7) radians recovered from the local rotations."""
    from freewalk.model import steady_math
    from freewalk.model.skeleton import JOINT_INDEX
    from freewalk.walking.ik import N_DOF, SIDES

    loc = motion.pose.local
    out = np.zeros((motion.frames, 2, N_DOF))
    for k, side in enumerate(("Left", "Right")):
        s = SIDES[k]
        # UpLeg = Rx(-s add) Ry(-flex) Rz(s rot)
        a_, b, c = np.moveaxis(xyz_angles(loc[:, JOINT_INDEX[side + "UpLeg"]]), -1, 0)
        out[:, k, 0] = -s * a_
        out[:, k, 1] = -b
        out[:, k, 2] = s * c
        for j, name in ((3, "Leg"), (4, "Foot"), (5, "ToeBase")):
            m = loc[:, JOINT_INDEX[side + name]]
            # Ry(t) Rx(u): m00 = cos t, m20 = -sin t, m11 = cos u, m12 = -sin u
            ang = steady_math.arctan2(-m[:, 2, 0], m[:, 0, 0])
            out[:, k, j] = ang if j == 3 else -ang
            if name == "Foot":  # Foot = Ry(-ankle) Rx(-s inversion)
                out[:, k, 6] = s * steady_math.arctan2(m[:, 1, 2], m[:, 1, 1])
    return out


class SmoothnessMeasures(NamedTuple):
    """Issue 10's measures of a corrected clip against its coach (the same walk, constraint
    0), joint positions after the first second."""

    jitter: float
    """Mean over joints and frames of |third difference of position| x fps^3, m/s^3."""
    coach_jitter: float
    pop_mm: float
    """Largest second difference of any joint between frames, mm."""
    coach_pop_mm: float
    landing_excess_mm: float
    """Largest amount by which a landing foot moves more than the coach's own foot in the
    frame it lands (its lowest support point, horizontally and vertically), mm."""

    @property
    def jitter_ratio(self) -> float:
        return self.jitter / self.coach_jitter if self.coach_jitter > 0 else float("inf")

    @property
    def pop_ratio(self) -> float:
        return self.pop_mm / self.coach_pop_mm if self.coach_pop_mm > 0 else float("inf")


def jitter_and_pop(motion: Motion, settle: float = 1.0) -> tuple[float, float]:
    """(jitter in m/s^3, largest second difference in metres) of a clip's joint positions
    after ``settle`` seconds."""
    p = motion.pose.positions[int(round(settle * motion.fps)):]
    if p.shape[0] < 4:
        return 0.0, 0.0
    jit = float(np.linalg.norm(np.diff(p, n=3, axis=0), axis=-1).mean()) * motion.fps ** 3
    pop = float(np.linalg.norm(np.diff(p, n=2, axis=0), axis=-1).max())
    return jit, pop


def smoothness_measures(motion: Motion, coach: Motion) -> SmoothnessMeasures:
    """Jitter, pops and landings of ``motion`` against ``coach`` (the same walk, uncorrected,
    frame for frame)."""
    if coach.frames != motion.frames:
        raise FreewalkError(f"coach: {coach.frames} frames, the corrected clip has {motion.frames}")
    jit, pop = jitter_and_pop(motion)
    cjit, cpop = jitter_and_pop(coach)
    sites = motion.pose.sites.reshape(motion.frames, 2, 4, 3)
    csites = coach.pose.sites.reshape(coach.frames, 2, 4, 3)
    contact = np.asarray(motion.pose.contact, dtype=bool)
    lands = contact[1:] & ~contact[:-1]  # (F-1, 2): the foot lands in frame k+1
    excess = 0.0
    for k, side in zip(*np.nonzero(lands), strict=True):
        low = int(np.argmin(sites[k + 1, side, :, 2]))
        moved = np.linalg.norm(sites[k + 1, side, low] - sites[k, side, low])
        own = np.linalg.norm(csites[k + 1, side, low] - csites[k, side, low])
        excess = max(excess, float(moved - own))
    return SmoothnessMeasures(jitter=jit, coach_jitter=cjit, pop_mm=pop * 1000.0,
                              coach_pop_mm=cpop * 1000.0, landing_excess_mm=excess * 1000.0)


class PhysDiffMeasures(NamedTuple):
    """PhysDiff's (Yuan et al. 2023) ground measures, taken on the eight support points of
    the feet instead of a body mesh (so comparable in kind, not to the millimetre), mm:
    Skate, the mean horizontal move per frame of the lowest point while it stays within 5 mm
    of the floor; Penetrate, the mean depth of the lowest point below the floor; Float, the
    mean height of the lowest point above the floor beyond 5 mm."""

    skate_mm: float
    penetrate_mm: float
    float_mm: float


def physdiff_measures(motion: Motion, floor: Floor | None = None) -> PhysDiffMeasures:
    fl = floor if floor is not None else FlatFloor()
    sites = motion.pose.sites.reshape(motion.frames, 8, 3)
    height = sites[..., 2] - fl.height(sites)  # (F, 8)
    low = np.argmin(height, axis=-1)
    low_h = np.take_along_axis(height, low[:, None], axis=-1)[:, 0]
    near = (low_h[:-1] <= CONTACT_BAND) & (
        np.take_along_axis(height[1:], low[:-1, None], axis=-1)[:, 0] <= CONTACT_BAND)
    a = np.take_along_axis(sites[:-1], low[:-1, None, None], axis=-2)[:, 0, :2]
    b = np.take_along_axis(sites[1:], low[:-1, None, None], axis=-2)[:, 0, :2]
    skate = np.where(near, np.linalg.norm(b - a, axis=-1), 0.0)
    return PhysDiffMeasures(
        skate_mm=float(skate.mean()) * 1000.0 if skate.size else 0.0,
        penetrate_mm=float(np.maximum(-low_h, 0.0).mean()) * 1000.0,
        float_mm=float(np.maximum(low_h - CONTACT_BAND, 0.0).mean()) * 1000.0,
    )
