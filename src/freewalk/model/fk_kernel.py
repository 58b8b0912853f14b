"""Compiled (numba) kernels of the skeleton's forward kinematics (3.1) and of its support
sites, one batch row at a time.

:mod:`freewalk.model.skeleton` holds the skeleton and the typed entry points
(:func:`freewalk.model.skeleton.forward_kinematics`,
:func:`freewalk.model.skeleton.site_positions`) and
imports this module on first use, so that numba loads only when a pose is computed. Rows run
on one thread (as :mod:`freewalk.walking.ik_kernel`'s do, for the same reason: the designer computes
poses from several Python threads).

Layouts (float64, C-contiguous; N rows of the flattened batch, J joints): ``parents`` (J,)
int64, ``offsets`` (J, 3), local rotations ``local`` (N, J, 3, 3), root positions ``root``
(N, 3); results ``pos`` (N, J, 3) and ``rot`` (N, J, 3, 3).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

from freewalk.checks import FloatArray, IntArray

F = TypeVar("F", bound=Callable[..., Any])


def jit(f: F) -> F:
    """numba's ``njit`` with an on-disk cache (``__pycache__``, or NUMBA_CACHE_DIR) and
    NumPy's float semantics (no exception on a division by zero), keeping ``f``'s signature
    for the type checker (numba has no type stubs)."""
    return cast(F, numba.njit(cache=True, error_model="numpy")(f))


@jit
def _joint(r: int, j: int, p: int, offsets: FloatArray, local: FloatArray, pos: FloatArray,
           rot: FloatArray) -> None:
    """Joint ``j`` of row ``r`` from its parent ``p``: rot_j = rot_p local_j and
    pos_j = pos_p + rot_p offset_j."""
    for a in range(3):
        p0, p1, p2 = rot[r, p, a, 0], rot[r, p, a, 1], rot[r, p, a, 2]
        for b in range(3):
            rot[r, j, a, b] = p0 * local[r, j, 0, b] + p1 * local[r, j, 1, b] + p2 * local[
                r, j, 2, b]
        pos[r, j, a] = pos[r, p, a] + (p0 * offsets[j, 0] + p1 * offsets[j, 1]
                                       + p2 * offsets[j, 2])


@jit
def fk_rows(parents: IntArray, offsets: FloatArray, local: FloatArray, root: FloatArray,
            pos: FloatArray, rot: FloatArray) -> None:
    """Every joint of every row, parents first: the root takes ``root`` and its local
    rotation (its world orientation), each other joint composes with its parent."""
    n, joints = local.shape[0], local.shape[1]
    for r in range(n):
        for a in range(3):
            pos[r, 0, a] = root[r, a]
            for b in range(3):
                rot[r, 0, a, b] = local[r, 0, a, b]
        for j in range(1, joints):
            _joint(r, j, parents[j], offsets, local, pos, rot)


@jit
def fk_update_rows(parents: IntArray, offsets: FloatArray, local: FloatArray,
                   joints: IntArray, pos: FloatArray, rot: FloatArray) -> None:
    """Recompute only ``joints`` (parents first, the root excluded) of an earlier result, in
    place: the other joints are unchanged."""
    for r in range(local.shape[0]):
        for j in joints:
            _joint(r, j, parents[j], offsets, local, pos, rot)


@jit
def site_rows(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
              out: FloatArray) -> None:
    """``out`` (N, S, 3): site k of each row at pos[joint k] + rot[joint k] offsets[k]."""
    for r in range(pos.shape[0]):
        for k in range(joint.shape[0]):
            j = joint[k]
            for a in range(3):
                out[r, k, a] = pos[r, j, a] + (rot[r, j, a, 0] * offsets[k, 0]
                                               + rot[r, j, a, 1] * offsets[k, 1]
                                               + rot[r, j, a, 2] * offsets[k, 2])
