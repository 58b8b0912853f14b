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

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, IntArray
from freewalk.model.trajectories.table import (
    BODY_TRAJECTORIES,
    BUILTIN_TABLES,
    CURVES,
    ControlTable,
    load_table,
)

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
    "COLUMNS",
    "CURVES",
    "ControlTable",
    "GaitCurves",
    "PackedTrajectories",
    "SCALAR_TRAJECTORIES",
    "SIDED_TRAJECTORIES",
    "Trajectories",
    "evaluate",
    "load_table",
    "pack_trajectories",
    "packed_array",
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
    from freewalk.model.trajectories import kernel as trajectory_kernel  # numba loads on first use

    tl, v = np.asarray(t, dtype=np.float64), np.asarray(vr, dtype=np.float64)
    shape = np.broadcast_shapes(tl.shape, v.shape)
    tl, v = np.broadcast_to(tl, shape), np.broadcast_to(v, shape)
    if stance is None:
        ds = table.laws.stance_fraction(table.laws.fc(v))
    else:
        ds = np.broadcast_to(np.asarray(stance, dtype=np.float64), shape)
    size = math.prod(shape)
    out = np.empty((*shape, N_COLUMNS))
    knots, scale, ct, cy, cs, count, shoulder = packed(table)
    trajectory_kernel.evaluate_rows(knots, scale, ct, cy, cs, count, shoulder,
                                    np.ascontiguousarray(tl).reshape(size),
                                    np.ascontiguousarray(v).reshape(size),
                                    np.ascontiguousarray(ds).reshape(size),
                                    out.reshape(size, -1))
    return PackedTrajectories(out)


N_COLUMNS = len(SCALAR_TRAJECTORIES) + 2 * len(SIDED_TRAJECTORIES)
"""Columns of a packed table: one per scalar trajectory, two (left, right) per sided one."""
COLUMNS: dict[str, int] = {}
"""The first column of each trajectory in a packed table."""
for _name in ALL_TRAJECTORIES:
    COLUMNS[_name] = sum(2 if n in SIDED_TRAJECTORIES else 1 for n in ALL_TRAJECTORIES[
        : ALL_TRAJECTORIES.index(_name)])


class PackedTrajectories(dict[str, FloatArray]):
    """Trajectories whose values are views of one array (..., 19), its columns in the order
    of :data:`ALL_TRAJECTORIES` (the sided ones as left, right): the compiled kernels take
    that array as it is (:meth:`rows`) instead of gathering the columns again."""

    def __init__(self, full: FloatArray) -> None:
        views: dict[str, FloatArray] = {}
        k = 0
        for name in ALL_TRAJECTORIES:
            if name in SIDED_TRAJECTORIES:
                views[name] = full[..., k : k + 2]
                k += 2
            else:
                views[name] = full[..., k]
                k += 1
        super().__init__(views)
        self._full = full
        self._views = tuple(views.values())

    def rows(self) -> FloatArray | None:
        """The packed array, (..., 19), while every entry is still its view (None once one
        has been replaced)."""
        if len(self) != len(self._views) or any(
                self.get(name) is not view
                for name, view in zip(ALL_TRAJECTORIES, self._views, strict=True)):
            return None
        return self._full


def packed_array(traj: Trajectories) -> FloatArray:
    """``traj`` as one array (..., 19) in the order of :class:`PackedTrajectories` (its own
    array, without a copy, when it is one still packed)."""
    if isinstance(traj, PackedTrajectories):
        full = traj.rows()
        if full is not None:
            return full
    shape = np.broadcast_shapes(*(np.shape(traj[n]) for n in SCALAR_TRAJECTORIES),
                                *(np.shape(traj[n])[:-1] for n in SIDED_TRAJECTORIES))
    full = np.empty((*shape, N_COLUMNS))
    k = 0
    for name in ALL_TRAJECTORIES:
        width = 2 if name in SIDED_TRAJECTORIES else 1
        full[..., k : k + width] = np.asarray(traj[name])[..., None] if width == 1 else traj[
            name]
        k += width
    return full


def pack_trajectories(traj: Trajectories) -> PackedTrajectories:
    """``traj`` as a :class:`PackedTrajectories` (itself when it is one still packed)."""
    if isinstance(traj, PackedTrajectories) and traj.rows() is not None:
        return traj
    return PackedTrajectories(packed_array(traj))


PACKED_CURVES = ("thorax_torsion", "hip_flexion", "knee_flexion", "ankle_flexion",
                 "toe_flexion", "elbow_flexion")
"""The curves in the order the kernel takes them."""

Packed = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, IntArray,
               FloatArray]
_PACKED: dict[int, tuple[ControlTable, Packed]] = {}


def packed(table: ControlTable) -> Packed:
    """The table as :func:`freewalk.model.trajectories.kernel.evaluate_rows` takes it: the VR knots
    (K,), the Appendix A amplitude scales (6, K) (1 where the table sets none), the curves'
    control-point times and values (6, P, K) (P the most points of a curve; the unused ones
    are zero), the offsets from Ds% of the points tied to it (6, P) (NaN for a fixed time),
    each curve's number of points (6,) and the shoulder's offset and amplitude per VR (2,).
    Computed once per table."""
    held = _PACKED.get(id(table))
    if held is not None and held[0] is table:
        return held[1]
    knots = np.ascontiguousarray(table.vr_knots, dtype=np.float64)
    scale = np.stack([np.broadcast_to(np.asarray(table.body_scale.get(name, 1.0), np.float64),
                                      knots.shape) for name in BODY_TRAJECTORIES])
    most = max(table.curves[c].t.shape[0] for c in PACKED_CURVES)
    ct = np.zeros((len(PACKED_CURVES), most, knots.size))
    cy = np.zeros_like(ct)
    cs = np.full((len(PACKED_CURVES), most), np.nan)
    count = np.zeros(len(PACKED_CURVES), dtype=np.int64)
    for c, name in enumerate(PACKED_CURVES):
        curve = table.curves[name]
        m = curve.t.shape[0]
        ct[c, :m], cy[c, :m], cs[c, :m], count[c] = curve.t, curve.y, curve.stance, m
    shoulder = np.array([table.shoulder_offset, table.shoulder_amplitude_per_vr])
    result: Packed = (knots, np.ascontiguousarray(scale), ct, cy, cs, count, shoulder)
    if len(_PACKED) > 64:  # tables made on the fly (fits): forget the old ones
        _PACKED.clear()
    _PACKED[id(table)] = (table, result)
    return result


@dataclass(frozen=True)
class GaitCurves:
    """What each of ``n`` walkers' trajectories take from its gait alone (Appendices A and B
    between the VR knots, :func:`freewalk.model.trajectories.kernel.gait_row`), kept by a crowd
    from step to step: the prediction's pass (:func:`freewalk.model.pose.posed`) computes a
    walker's again only when its VR shape or support fraction is not the one it was computed
    at (a walker whose gait holds interpolates the control points once, not at every step;
    the same bits either way). The arrays are the pass's to write; the walker axis is
    first, so that a part of a crowd takes its walkers' rows (:mod:`freewalk.walking.batch`)."""

    table: ControlTable
    """The table the curves are of (for another, :meth:`fits` is False)."""
    key: FloatArray
    """(n, 2) the VR shape and Ds% each row was computed at (NaN: not yet)."""
    blend: FloatArray
    """(n, 6) the Appendix A amplitude scales at the row's VR."""
    t: FloatArray
    """(n, 6, P) the control points' times of the six curves (:data:`PACKED_CURVES`)."""
    y: FloatArray
    """(n, 6, P) their values, degrees."""
    trig: FloatArray
    """(n, 6) the coach legs' hip adduction and left opening yaw (radians) each row's
    cosines and sines were computed at (NaN: not yet), then those cosines and sines
    (:func:`freewalk.model.pose_kernel.held_cos_sin`): angles that hold while the gait and
    the path do."""

    @staticmethod
    def empty(table: ControlTable, n: int) -> GaitCurves:
        """Curves for ``n`` walkers, none computed yet."""
        points = packed(table)[2].shape[:2]
        return GaitCurves(table, np.full((n, 2), np.nan), np.zeros((n, 6)),
                          np.zeros((n, *points)), np.zeros((n, *points)),
                          np.full((n, 6), np.nan))

    def fits(self, table: ControlTable, n: int) -> bool:
        """Whether these are curves of ``table`` for ``n`` rows, in the layout the pass
        writes (C-contiguous float64)."""
        if self.table is not table or self.key.shape != (n, 2) or self.trig.shape != (n, 6):
            return False
        # (a loop, not all() of a generator: a crowd's and a Walker's step asks each step)
        for a in (self.key, self.blend, self.t, self.y, self.trig):
            flags = a.flags
            if not (flags.c_contiguous and flags.writeable and a.dtype == np.float64):
                return False
        return True
