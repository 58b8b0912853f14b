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

The formulas are compiled (numba, :mod:`freewalk.model.trajectories.kernel`, one sample at a time);
the functions here apply them elementwise to arrays of any common batch shape.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray


def _apply(name: str, t: ArrayLike, vr: ArrayLike, *extra: ArrayLike) -> FloatArray:
    """The compiled formula ``name`` applied elementwise (numba loads on first use)."""
    from freewalk.model.trajectories import kernel as trajectory_kernel

    args = [np.asarray(a, dtype=np.float64) for a in (t, vr, *extra)]
    shape = np.broadcast_shapes(*(a.shape for a in args))
    size = math.prod(shape)
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape)).reshape(size) for a in args]
    more = np.zeros((size, 2))
    for k, a in enumerate(flat[2:]):
        more[:, k] = a
    out = np.empty(shape)
    trajectory_kernel.body_rows(trajectory_kernel.BODY_FORMULAS.index(name), flat[0], flat[1],
                                more, out.reshape(size))
    return out


def vertical(t: ArrayLike, vr: ArrayLike) -> FloatArray:
    """Vertical offset of Oc: -Av + Av sin(2 pi (2 t% - 0.35)), Av = 0.015 VR."""
    return _apply("vertical", t, vr)


def lateral(t: ArrayLike, vr: ArrayLike) -> FloatArray:
    """Lateral offset of Oc, positive to the left: -Al sin(2 pi (t% - 0.1)),
    Al = -0.032 (VR >= 0.5), -0.128 (VR - VR^2) below (sign repaired, see module doc)."""
    return _apply("lateral", t, vr)


def forward(t: ArrayLike, vr: ArrayLike, stance: ArrayLike) -> FloatArray:
    """Forward/backward offset of Oc, positive ahead of the average position:
    Aa sin(2 pi (2 t% + 2 a)), a = 0.625 - Ds%, Aa = -0.021 (VR >= 0.5), -0.084 (VR - VR^2)."""
    return _apply("forward", t, vr, stance)


def pelvis_tilt(t: ArrayLike, vr: ArrayLike) -> FloatArray:
    """Rotation forward/backward: -A1 + A1 sin(2 pi (2 t% - 0.1)), A1 = 2 (VR >= 0.5),
    8 (VR - VR^2) below. Negative is a forward (anterior) tilt."""
    return _apply("pelvis_tilt", t, vr)


def pelvis_list(t: ArrayLike, vr: ArrayLike) -> FloatArray:
    """Rotation left/right, four pieces with A2 = 1.66 VR (see
    :func:`freewalk.model.trajectories.kernel.pelvis_list_at`). Negative while the left leg
    supports:
    the pelvis falls on the side of the balanced (swinging) leg."""
    return _apply("pelvis_list", t, vr)


def pelvis_torsion(t: ArrayLike, vr: ArrayLike) -> FloatArray:
    """Torsion: -A3 cos(2 pi t%), A3 = 4 VR. Negative turns the pelvis towards the left
    leg (the left hip ahead, as at left heel strike)."""
    return _apply("pelvis_torsion", t, vr)


def shoulder_flexion(t: ArrayLike, vr: ArrayLike, offset: float = 3.0, per_vr: float = 9.88
                     ) -> FloatArray:
    """Shoulder flexion of the arm on the side whose leg has relative time ``t``:
    offset - as/2 - as cos(2 pi t%), as = per_vr VR (the paper: 3 deg and 9.88 VR; the arm
    swings with the opposite leg)."""
    return _apply("shoulder_flexion", t, vr, offset, per_vr)
