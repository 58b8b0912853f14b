"""Appendix A: periodic trajectories of the body and the pelvis, and the upper body (3.4, 3.5).

Every function takes the left leg's relative time t% (0 = left heel strike) and VR with any
common batch shape. Translations are in leg lengths Tj, rotations in degrees, in the paper's
own sign conventions (see docs/conventions.md for how they map onto the skeleton and onto the
clinical angles).

Two sign repairs, both recorded in docs/conventions.md:

* Below VR = 0.5 the lateral and forward amplitudes are printed as -0.128 VR^2 + 0.128 VR and
  -0.084 VR^2 + 0.084 VR, which meet the constant amplitudes above 0.5 (-0.032, -0.021) with
  the opposite sign. freewalk negates them so that the trajectories are continuous in VR.
* The lateral translation as printed moves the body over the swinging leg; walking moves it
  over the supporting one (2: "the centre of gravity moves alternately on the right side and
  the left side"), consistent with the paper's own pelvic list. freewalk uses
  lateral = -A_l sin(2 pi (t% - 0.1)), positive to the left.
"""

from __future__ import annotations

import numpy as np

from ..checks import FloatArray

TAU = 2.0 * np.pi


def _below_half(vr: FloatArray, above: float, quad: float) -> FloatArray:
    """Amplitude that is ``above`` for VR >= 0.5 and ``quad (VR - VR^2)`` below."""
    return np.asarray(np.where(vr >= 0.5, above, quad * (vr - vr * vr)))


def vertical(t: FloatArray, vr: FloatArray) -> FloatArray:
    """Vertical offset of Oc: -Av + Av sin(2 pi (2 t% - 0.35)), Av = 0.015 VR."""
    av = 0.015 * vr
    return np.asarray(-av + av * np.sin(TAU * (2.0 * t - 0.35)))


def lateral(t: FloatArray, vr: FloatArray) -> FloatArray:
    """Lateral offset of Oc, positive to the left: -Al sin(2 pi (t% - 0.1)),
    Al = -0.032 (VR >= 0.5), -0.128 (VR - VR^2) below (sign repaired, see module doc)."""
    al = _below_half(vr, -0.032, -0.128)
    return np.asarray(-al * np.sin(TAU * (t - 0.1)))


def forward(t: FloatArray, vr: FloatArray, stance: FloatArray) -> FloatArray:
    """Forward/backward offset of Oc, positive ahead of the average position:
    Aa sin(2 pi (2 t% + 2 a)), a = 0.625 - Ds%, Aa = -0.021 (VR >= 0.5), -0.084 (VR - VR^2)."""
    aa = _below_half(vr, -0.021, -0.084)
    a = 0.625 - stance
    return np.asarray(aa * np.sin(TAU * (2.0 * t + 2.0 * a)))


def pelvis_tilt(t: FloatArray, vr: FloatArray) -> FloatArray:
    """Rotation forward/backward: -A1 + A1 sin(2 pi (2 t% - 0.1)), A1 = 2 (VR >= 0.5),
    8 (VR - VR^2) below. Negative is a forward (anterior) tilt."""
    a1 = _below_half(vr, 2.0, 8.0)
    return np.asarray(-a1 + a1 * np.sin(TAU * (2.0 * t - 0.1)))


def pelvis_list(t: FloatArray, vr: FloatArray) -> FloatArray:
    """Rotation left/right, four pieces with A2 = 1.66 VR. Negative while the left leg
    supports: the pelvis falls on the side of the balanced (swinging) leg."""
    a2 = 1.66 * vr
    tt = np.mod(t, 1.0)
    # The four pieces are c0 A2 + c1 A2 cos(2 pi phase); one cosine serves them all.
    piece = np.searchsorted(np.array([0.15, 0.5, 0.65]), tt, side="right")
    start = np.array([0.0, 0.15, 0.5, 0.65])[piece]
    rate = np.array([10.0 / 3.0, 10.0 / 7.0, 10.0 / 3.0, 10.0 / 7.0])[piece]
    c0 = np.array([-1.0, -1.0, 1.0, 1.0])[piece]
    c1 = np.array([1.0, -1.0, -1.0, 1.0])[piece]
    return np.asarray(a2 * (c0 + c1 * np.cos(TAU * rate * (tt - start))))


def pelvis_torsion(t: FloatArray, vr: FloatArray) -> FloatArray:
    """Torsion: -A3 cos(2 pi t%), A3 = 4 VR. Negative turns the pelvis towards the left leg
    (the left hip ahead, as at left heel strike)."""
    return np.asarray(-4.0 * vr * np.cos(TAU * t))


def shoulder_flexion(
    t: FloatArray, vr: FloatArray, offset: float = 3.0, per_vr: float = 9.88
) -> FloatArray:
    """Shoulder flexion of the arm on the side whose leg has relative time ``t``:
    3 - as/2 - as cos(2 pi t%), as = 9.88 VR (the arm swings with the opposite leg)."""
    a = per_vr * vr
    return np.asarray(offset - 0.5 * a - a * np.cos(TAU * t))
