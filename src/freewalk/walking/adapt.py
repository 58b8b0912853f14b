"""Primary adaptation (4.3, 5.1 C): the personified stride and height of the virtual floor.

From the personified pose at t% = 0 (left heel strike), LcP is twice the distance along x_body
between the left and right support references (the heels), and TcP the height of the body
coordinate system's average position above the support reference that starts (the left heel).
The body then advances with VP and the virtual floor lies TcP below the average body position,
so a personified stride is not dragged at the reference speed and the supports reach the floor
whatever the style.

freewalk takes VP = VR * LcP / LcP_ref, where LcP_ref is the same measure on the reference
(unpersonified) pose: a neutral style then walks exactly at VR (the walk motor's velocity),
and a style that lengthens or shortens the stride speeds up or slows down in proportion. (The
paper's VP = LcP / Dc would make even the reference gait walk at the kinematic stride of its
legs, a few per cent off VR.)

The measure depends on a row's gait (its VR shape, support fraction, cycle width and foot
angle) and personification only, so rows that share them share it: a clip at a constant VR
has one adaptation for all its frames, a crowd of one style one per gait. It is computed once
per distinct row (bit for bit the same inputs) and copied to the others.
"""

from __future__ import annotations

import math
from dataclasses import fields
from typing import NamedTuple

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.motor import Gait
from freewalk.model.personify import personify
from freewalk.model.pose import local_rotations
from freewalk.model.skeleton import Skeleton, forward_kinematics, site_positions
from freewalk.model.trajectories import SIDED_TRAJECTORIES, ControlTable, evaluate

HEEL_LEFT, HEEL_RIGHT = 0, 4
"""Indices of the heels in skeleton.SITE_NAMES."""


class Adaptation(NamedTuple):
    lcp_ratio: FloatArray
    """LcP / LcP_ref: VP = VR * lcp_ratio."""
    tcp: FloatArray
    """TcP for a unit-height body (multiply by H), the height of Oc's average position above
    the virtual floor."""
    sway: FloatArray
    """Lateral correction of the feet's landing (Tj) for the hip adduction
    (:func:`freewalk.model.pose.hip_adduction`): what the body's sway, the pelvis rotations and the
    personification do to where a foot strikes, so that the feet land lcR Tj apart."""


GAIT_INPUTS = ("vr_shape", "stance_fraction", "lcr_width", "foot_angle")
"""The fields of the gait the adaptation reads."""


def primary_adaptation(
    unit: Skeleton,
    table: ControlTable,
    gait: Gait,
    alpha: dict[str, FloatArray],
    beta: dict[str, FloatArray],
) -> Adaptation:
    """LcP ratio and TcP for a batch (the gait's shape), from poses at t% = 0: computed once
    for each distinct row of the inputs (:data:`GAIT_INPUTS` of the gait, ``alpha`` and
    ``beta``: scalar trajectories' (...), sided ones' (..., 2))."""
    shape = np.shape(gait.vr_shape)
    n = math.prod(shape)
    if n <= 1:
        return _adaptation(unit, table, gait, alpha, beta)
    tails = [{k: (2,) if k in SIDED_TRAJECTORIES else () for k in d} for d in (alpha, beta)]
    if all(_same_rows(getattr(gait, f), shape) for f in GAIT_INPUTS) and all(
            _same_rows(v, shape, tail[k]) for d, tail in zip((alpha, beta), tails, strict=True)
            for k, v in d.items()):  # (a clip at a constant VR, a crowd alike)
        one = _adaptation(unit, table, Gait(*(_first_row(getattr(gait, f.name), shape)
                                              for f in fields(Gait))),
                          *({k: _first_row(np.asarray(v, dtype=np.float64), shape, tail[k])
                             for k, v in d.items()} for d, tail in zip((alpha, beta), tails,
                                                                       strict=True)))
        return Adaptation(*(np.full(shape, a[0]) for a in one))
    inputs = {f: np.broadcast_to(np.asarray(getattr(gait, f), dtype=np.float64), shape)
              for f in GAIT_INPUTS}
    if 2 * _distinct(inputs[GAIT_INPUTS[0]].reshape(n)) > n:  # (rows differ at least there)
        return _adaptation(unit, table, gait, alpha, beta)
    person = [{k: np.broadcast_to(np.asarray(v, dtype=np.float64), (*shape, *tail[k]))
               for k, v in d.items()} for d, tail in zip((alpha, beta), tails, strict=True)]
    key = np.concatenate([a.reshape(n, -1) for a in (*inputs.values(), *person[0].values(),
                                                      *person[1].values())], axis=1)
    bits = np.ascontiguousarray(key).view(np.int64)  # (equal bits: the same computation)
    _, first, inverse = np.unique(bits, axis=0, return_index=True, return_inverse=True)
    if 2 * first.size > n:
        return _adaptation(unit, table, gait, alpha, beta)
    some = Gait(*(np.broadcast_to(np.asarray(getattr(gait, f.name)), shape).reshape(n)[first]
                  for f in fields(Gait)))
    part = _adaptation(unit, table, some,
                       *({k: v.reshape(n, *v.shape[len(shape):])[first] for k, v in d.items()}
                         for d in person))
    return Adaptation(*(np.asarray(a[inverse.reshape(-1)].reshape(shape)) for a in part))


def _distinct(x: FloatArray) -> int:
    """How many distinct float64 bit patterns the 1-D ``x`` holds: a lower bound on the
    distinct rows of any key that has ``x`` as a column (a crowd of n different VRs is
    known to be worth no sharing without sorting its whole key, 13-16 ms for 10,000)."""
    bits = np.sort(np.ascontiguousarray(x).view(np.int64))
    return int(bits.size and 1 + np.count_nonzero(bits[1:] != bits[:-1]))


def _same_rows(x: object, shape: tuple[int, ...], tail: tuple[int, ...] = ()) -> bool:
    """Whether every row of ``x`` broadcast to (*shape, *tail) (the batch ``shape``) has the
    same bits as float64: at once for an array without the batch's axes or broadcast along
    them (stride 0), else compared as int64."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim <= len(tail):
        return True
    b = np.broadcast_to(a, (*shape, *tail))
    if all(b.strides[i] == 0 or b.shape[i] == 1 for i in range(len(shape))):
        return True
    bits = np.ascontiguousarray(b).view(np.int64).reshape(math.prod(shape), -1)
    return bool(np.all(bits == bits[0]))


def _first_row(x: object, shape: tuple[int, ...], tail: tuple[int, ...] = ()) -> FloatArray:
    """The first row of ``x`` broadcast to (*shape, *tail), as a batch of one (1, *tail)."""
    a = np.asarray(x)
    if a.ndim == len(tail):  # (without the batch's axes: every row's)
        return a[None]
    return np.asarray(np.broadcast_to(a, (*shape, *tail))[(0,) * len(shape)])[None]


def _adaptation(
    unit: Skeleton,
    table: ControlTable,
    gait: Gait,
    alpha: dict[str, FloatArray],
    beta: dict[str, FloatArray],
) -> Adaptation:
    """:func:`primary_adaptation` of every row of the batch."""
    shape = np.shape(gait.vr_shape)
    traj = evaluate(table, np.zeros(shape), gait.vr_shape, gait.stance_fraction)
    pers = personify(traj, alpha, beta)
    both = {k: np.stack([traj[k], pers[k]]) for k in traj}  # (2, ...): reference, personified
    ref = {k: np.stack([traj[k], traj[k]]) for k in traj}
    rot = local_rotations(unit, both, gait.lcr_width, gait.foot_angle, ref)
    root = np.zeros((*rot.shape[:-3], 3))
    pos, world = forward_kinematics(unit, rot, root)
    sites = site_positions(unit, pos, world)
    step = sites[..., HEEL_LEFT, 0] - sites[..., HEEL_RIGHT, 0]  # (2, ...)
    lcp_ref, lcp = 2.0 * step[0], 2.0 * step[1]
    ratio = np.where(lcp_ref > 1e-6, np.maximum(lcp, 0.0) / np.maximum(lcp_ref, 1e-6), 1.0)
    # TcP: from Oc's average position down to the left heel. The pose is in the body frame with
    # Oc at the origin; Oc itself sits at its vertical offset from the average position.
    vertical_now = pers["vertical"] * unit.leg_length
    tcp = -sites[1, ..., HEEL_LEFT, 2] - vertical_now
    # Step width: where the striking (left) heel lands from Oc's average position, against
    # half the relative cycle width lcR (3.2).
    land = sites[1, ..., HEEL_LEFT, 1] + pers["lateral"] * unit.leg_length
    sway = (land - 0.5 * gait.lcr_width * unit.leg_length) / unit.leg_length
    return Adaptation(lcp_ratio=np.asarray(ratio), tcp=np.asarray(tcp), sway=np.asarray(sway))
