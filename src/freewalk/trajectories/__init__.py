"""Level 2 of the model: periodic trajectories of the relative time t% and of VR (3.4, 3.5,
Appendices A and B).

:func:`evaluate` returns every trajectory as one table (a dict of arrays): the translations
``vertical``, ``lateral``, ``forward`` (leg lengths Tj); the rotations ``pelvis_tilt``,
``pelvis_list``, ``pelvis_torsion``, ``thorax_torsion`` (degrees, the paper's signs); and per
side, with a last axis (left, right), ``hip_flexion``, ``knee_flexion``, ``ankle_flexion``,
``toe_flexion``, ``shoulder_flexion``, ``elbow_flexion`` (degrees). The left leg is at
t%l = t%, the right leg half a cycle later, t%r = t% + 0.5 (5.1 B).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..checks import FloatArray
from . import body
from .hermite import periodic_hermite
from .table import BODY_TRAJECTORIES, BUILTIN_TABLES, CURVES, ControlTable, load_table

Trajectories = dict[str, FloatArray]

SCALAR_TRAJECTORIES = (*BODY_TRAJECTORIES, "thorax_torsion")
SIDED_TRAJECTORIES = (
    "hip_flexion",
    "knee_flexion",
    "ankle_flexion",
    "toe_flexion",
    "shoulder_flexion",
    "elbow_flexion",
)
ALL_TRAJECTORIES = SCALAR_TRAJECTORIES + SIDED_TRAJECTORIES

__all__ = [
    "ALL_TRAJECTORIES",
    "BUILTIN_TABLES",
    "CURVES",
    "ControlTable",
    "SCALAR_TRAJECTORIES",
    "SIDED_TRAJECTORIES",
    "Trajectories",
    "evaluate",
    "load_table",
]


def evaluate(
    table: ControlTable, t: ArrayLike, vr: ArrayLike, stance: ArrayLike | None = None
) -> Trajectories:
    """All trajectories at left-leg relative time ``t`` (t%) and free-gait velocity ``vr``.

    Parameters
    ----------
    table : the control-point table (Appendix B) and its temporal coefficients.
    t : (...) relative time of the left leg, any real (taken modulo 1).
    vr : (...) the VR whose trajectories are played (``Gait.vr_shape``), in [0, 3].
    stance : (...) support fraction Ds%; by default that of the free gait at ``vr``.

    Returns
    -------
    dict of (...) arrays, and (..., 2) arrays (left, right) for the sided trajectories.
    """
    tl, v = np.broadcast_arrays(np.asarray(t, dtype=np.float64), np.asarray(vr, np.float64))
    if stance is None:
        ds = table.laws.stance_fraction(table.laws.fc(v))
    else:
        ds = np.broadcast_to(np.asarray(stance, dtype=np.float64), tl.shape)
    if tl.size <= CHUNK:
        return _evaluate(table, tl, v, ds)
    # Cache blocking: large batches are evaluated in slices that stay in the CPU cache (about
    # twice as fast as whole-array passes); the work inside a slice is fully vectorized.
    shape = tl.shape
    flat = [a.reshape(-1) for a in (tl, v, ds)]
    out: Trajectories = {}
    for k in range(0, tl.size, CHUNK):
        part = _evaluate(table, *(a[k : k + CHUNK] for a in flat))
        for name, values in part.items():
            if name not in out:
                out[name] = np.empty((tl.size, *values.shape[1:]))
            out[name][k : k + CHUNK] = values
    return {name: values.reshape(shape + values.shape[1:]) for name, values in out.items()}


CHUNK = 1 << 15
"""Samples per slice when evaluating large batches."""


def _evaluate(table: ControlTable, tl: FloatArray, v: FloatArray, ds: FloatArray) -> Trajectories:
    i, w = table.knot_weights(v)
    out: Trajectories = {
        "vertical": body.vertical(tl, v) * table.scale("vertical", i, w),
        "lateral": body.lateral(tl, v) * table.scale("lateral", i, w),
        "forward": body.forward(tl, v, ds) * table.scale("forward", i, w),
        "pelvis_tilt": body.pelvis_tilt(tl, v) * table.scale("pelvis_tilt", i, w),
        "pelvis_list": body.pelvis_list(tl, v) * table.scale("pelvis_list", i, w),
        "pelvis_torsion": body.pelvis_torsion(tl, v) * table.scale("pelvis_torsion", i, w),
    }
    kt, ky = table.points("thorax_torsion", i, w, ds)
    out["thorax_torsion"] = periodic_hermite(tl, kt, ky)
    tr = tl + 0.5  # t%r: the right leg is half a cycle behind (5.1 B)
    for name in ("hip_flexion", "knee_flexion", "ankle_flexion", "toe_flexion", "elbow_flexion"):
        kt, ky = table.points(name, i, w, ds)  # shared by both sides
        out[name] = np.stack(
            [periodic_hermite(tl, kt, ky), periodic_hermite(tr, kt, ky)], axis=-1
        )
    shoulder = (table.shoulder_offset, table.shoulder_amplitude_per_vr)
    out["shoulder_flexion"] = np.stack(
        [body.shoulder_flexion(tl, v, *shoulder), body.shoulder_flexion(tr, v, *shoulder)],
        axis=-1,
    )
    return out
