"""Compiled (numba) solve of the planned correction (5.2, :func:`freewalk.walking.correct._solve`)
in one call: the tasks written in the solve's packing and the solve of a chunk's frames,
without the NumPy and the row conversions between them.

:func:`planned_tasks` is what ``_solve`` did before its kernel: each foot's roll, the coach
foot's transverse axis's height plus the move's roll (``coach.foot_y[..., 2] +
offset[..., 6]``), and the sine and cosine of its heading (``math.sin``, ``math.cos``: the
same bits as NumPy's ``np.sin``, ``np.cos`` on this CPU, session 18's check), then
:func:`freewalk.walking.ik_kernel.planned_tasks_rows` on them. :func:`planned_solve` adds the
solve itself, :func:`freewalk.walking.ik_kernel.solve_frames_rows`' serial pass
(``_frames_lanes_block`` over every walker with one scratch, four walkers a register; one to
three walkers, a Walker's, the row block ``_frames_block`` itself, as before session 25): the
batches below :data:`freewalk.walking.ik_kernel.SOLVE_PARALLEL_ROWS` walkers, which that call
runs serially too.

Layouts: the chunk's own (F, B, ...) shapes, frames first then the B walkers (C-contiguous
but for ``foot_y``, a view of the coach's foot frames, and ``local``'s pelvis, read where it
is); R = F B rows.
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray
from freewalk.compiled import jit
from freewalk.model.vectors import LANES
from freewalk.walking.ik_kernel import (
    _frames_block,
    _frames_lanes_block,
    _scratch,
    planned_tasks_rows,
)


@jit
def planned_tasks(weights: FloatArray, contact: BoolArray, ground: FloatArray,
                  foot_y: FloatArray, offset: FloatArray, heading: FloatArray,
                  pivot_weight: float, site_w: FloatArray, foot: FloatArray,
                  lateral: FloatArray, in_contact: FloatArray) -> None:
    """The planned tasks of a chunk (``weights`` (F, B, 2, 3, 1) the pivot's shares,
    ``contact`` (F, B, 2), ``ground`` (F, B, 2, 4) the floor under the targets, ``foot_y``
    (F, B, 2, 3) the coach feet's transverse axes, ``offset`` (F, B, 2, 7) the moves,
    ``heading`` (F, B, 2) the moved feet's headings) written as
    :func:`~freewalk.walking.ik_kernel.planned_tasks_rows` writes them into the rows
    ``site_w`` (R, 2, 4, 3), ``foot`` (R, 2, 6), ``lateral`` (R, 2, 3) and ``in_contact``
    (R, 2), from the roll ``foot_y[..., 2] + offset[..., 6]`` and the heading's sine and
    cosine."""
    frames, walkers = contact.shape[0], contact.shape[1]
    n = frames * walkers
    roll = np.empty((n, 2))
    sin_h = np.empty((n, 2))
    cos_h = np.empty((n, 2))
    for f in range(frames):
        for b in range(walkers):
            r = f * walkers + b
            for s in range(2):
                roll[r, s] = foot_y[f, b, s, 2] + offset[f, b, s, 6]
                sin_h[r, s] = math.sin(heading[f, b, s])
                cos_h[r, s] = math.cos(heading[f, b, s])
    planned_tasks_rows(weights.reshape((n, 2, 3, 1))[:, :, :, 0], contact.reshape((n, 2)),
                       ground.reshape((n, 2, 4)), roll, sin_h, cos_h, pivot_weight, site_w,
                       foot, lateral, in_contact)


@jit
def planned_solve(weights: FloatArray, contact: BoolArray, ground: FloatArray,
                  foot_y: FloatArray, offset: FloatArray, heading: FloatArray,
                  pivot_weight: float, geo: FloatArray, root: FloatArray, local: FloatArray,
                  height: FloatArray, q_coach: FloatArray, q_prev: FloatArray,
                  dz_start: FloatArray, point: FloatArray, limits: FloatArray,
                  stiffness: FloatArray, params: FloatArray, q: FloatArray, miss: FloatArray,
                  trig: FloatArray) -> None:
    """:func:`planned_tasks` then the solve of the chunk's frames (each walker's frames in
    order, each from the legs of the frame before; the first from ``q_prev`` (B, 2, 7)), all
    legs active, serially: the legs' rows ``root`` (F, B, 3), the pelvis ``local[..., 0, :,
    :]`` of the local rotations (F, B, J, 3, 3), ``height`` (F, B), the coach legs ``q_coach``
    (F, B, 2, 7), the pelvis offset ``dz_start`` (F, B), the targets ``point`` (F, B, 2, 4,
    3); ``geo``, ``limits``, ``stiffness`` and ``params`` as
    :func:`~freewalk.walking.ik_kernel.solve_frames_rows` takes them. Writes the legs ``q``
    (F, B, 2, 7), the supports' miss ``miss`` (F, B) and the angles' cosines and sines
    ``trig`` (F, B, 2, 7, 2)."""
    frames, walkers = contact.shape[0], contact.shape[1]
    n = frames * walkers
    site_w = np.empty((n, 2, 4, 3))
    foot = np.empty((n, 2, 6))
    lateral = np.empty((n, 2, 3))
    in_contact = np.empty((n, 2))
    planned_tasks(weights, contact, ground, foot_y, offset, heading, pivot_weight, site_w,
                  foot, lateral, in_contact)
    active = np.empty((n, 2))
    active.fill(1.0)
    joints = local.shape[2]
    root_r, root_rot = root.reshape((n, 3)), local.reshape((n, joints, 3, 3))[:, 0]
    height_r, q_coach_r = height.reshape(n), q_coach.reshape((n, 2, 7))
    dz_r, point_r, q_r = dz_start.reshape(n), point.reshape((n, 2, 4, 3)), q.reshape((n, 2, 7))
    miss_r, trig_r = miss.reshape(n), trig.reshape((n, 2, 7, 2))
    if walkers >= LANES:  # (four walkers a register: the row block's bits)
        _frames_lanes_block(0, walkers, frames, geo, root_r, root_rot, height_r, q_coach_r,
                            q_prev, dz_r, active, point_r, site_w, lateral, foot, in_contact,
                            limits, stiffness, params, q_r, np.empty(n), miss_r, trig_r,
                            _scratch())
    else:  # (a Walker: the row block itself, without the lanes' dispatch)
        _frames_block(0, walkers, frames, geo, root_r, root_rot, height_r, q_coach_r, q_prev,
                      dz_r, active, point_r, site_w, lateral, foot, in_contact, limits,
                      stiffness, params, q_r, np.empty(n), miss_r, trig_r, _scratch())
