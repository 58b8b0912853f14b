"""Compiled (numba) kernels of the skeleton's forward kinematics (3.1) and of its support
sites, one batch row at a time.

:mod:`freewalk.model.skeleton` holds the skeleton and the typed entry points
(:func:`freewalk.model.skeleton.forward_kinematics`,
:func:`freewalk.model.skeleton.site_positions`) and
imports this module on first use, so that numba loads only when a pose is computed. Each
entry point here runs its rows serially or split between threads (:func:`freewalk.threads.run`,
the same result either way).

Layouts (float64, C-contiguous; N rows of the flattened batch, J joints): ``parents`` (J,)
int64, ``offsets`` (J, 3), local rotations ``local`` (N, J, 3, 3), root positions ``root``
(N, 3); results ``pos`` (N, J, 3) and ``rot`` (N, J, 3, 3).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numba
from numba.extending import intrinsic
from numba.np import arrayobj as _arrayobj

from freewalk.checks import FloatArray, IntArray
from freewalk.compiled import jit, parallel_jit
from freewalk.threads import run

F = TypeVar("F", bound=Callable[..., Any])
A = TypeVar("A", FloatArray, IntArray)
ARRAYOBJ: Any = _arrayobj
"""numba's array model (untyped for the type checker)."""

PARALLEL_ROWS = 1024
"""Rows from which the parallel kernels here pay. A row of forward kinematics costs about
0.5 us (21 joints), and waking the second thread (OpenMP, passive waiting:
:data:`freewalk.threads.WAIT_POLICY`) costs tens of microseconds on the 2-core machine of
docs/performance.md ("Threads"): there two threads were slower than one at 256 rows (a
speed-up of 0.57) and 1.3 times faster at 1,024."""


@intrinsic
def _borrowed(typingctx: Any, arr: Any) -> Any:
    """numba intrinsic of :func:`borrowed`: the array's data, shape and strides in a new
    array struct whose meminfo (the reference-counted owner) is null."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        aty = signature.args[0]
        src = ARRAYOBJ.make_array(aty)(context, builder, value=args[0])
        out = ARRAYOBJ.make_array(aty)(context, builder)
        ARRAYOBJ.populate_array(out, data=src.data, shape=src.shape, strides=src.strides,
                                itemsize=src.itemsize, meminfo=None)
        return out._getvalue()

    return arr(arr), codegen


if TYPE_CHECKING:
    def borrowed(arr: A) -> A:
        """(the type checker's view of the intrinsic below)"""
else:
    borrowed = _borrowed
"""In a compiled function, a view of an array that holds no reference to it: the views
taken of it (a row, a joint) and the calls it is passed to then count no references (numba
counts each view's and each call's reference to the array's owner with an atomic increment
and decrement, around every call of a function it does not inline; in a pass over a crowd,
tens of them a row, a fifth of the step). Only for an argument of the compiled function (its
caller keeps it alive for the call), never for an array the function allocates, and never
returned."""


@jit
def _block(b: int, blocks: int, n: int) -> tuple[int, int]:
    """Rows [lo, hi) of block ``b`` when ``n`` rows are split into ``blocks`` blocks."""
    return b * n // blocks, (b + 1) * n // blocks


@jit
def joint_into(j: int, p: int, offsets: FloatArray, local: FloatArray, pos: FloatArray,
               rot: FloatArray) -> None:
    """Joint ``j`` of one row (``local`` (J, 3, 3), ``pos`` (J, 3), ``rot`` (J, 3, 3)) from
    its parent ``p``: rot_j = rot_p local_j and pos_j = pos_p + rot_p offset_j. The joint's
    local rotation and offset are read once into locals (the stores to ``rot`` could alias
    them for the compiler, which would read them again for every entry); each entry is the
    same sum in the same order."""
    l00, l01, l02 = local[j, 0, 0], local[j, 0, 1], local[j, 0, 2]
    l10, l11, l12 = local[j, 1, 0], local[j, 1, 1], local[j, 1, 2]
    l20, l21, l22 = local[j, 2, 0], local[j, 2, 1], local[j, 2, 2]
    o0, o1, o2 = offsets[j, 0], offsets[j, 1], offsets[j, 2]
    for a in range(3):
        p0, p1, p2 = rot[p, a, 0], rot[p, a, 1], rot[p, a, 2]
        x = pos[p, a] + (p0 * o0 + p1 * o1 + p2 * o2)
        r0 = p0 * l00 + p1 * l10 + p2 * l20
        r1 = p0 * l01 + p1 * l11 + p2 * l21
        r2 = p0 * l02 + p1 * l12 + p2 * l22
        rot[j, a, 0] = r0
        rot[j, a, 1] = r1
        rot[j, a, 2] = r2
        pos[j, a] = x


@jit
def fk_row(parents: IntArray, offsets: FloatArray, local: FloatArray, root: FloatArray,
           pos: FloatArray, rot: FloatArray) -> None:
    """Every joint of one row, parents first: the root takes ``root`` (3,) and its local
    rotation (its world orientation), each other joint composes with its parent
    (:func:`joint_into`)."""
    for a in range(3):
        pos[0, a] = root[a]
        for b in range(3):
            rot[0, a, b] = local[0, a, b]
    for j in range(1, local.shape[0]):
        joint_into(j, parents[j], offsets, local, pos, rot)


@jit
def _fk_block(lo: int, hi: int, parents: IntArray, offsets: FloatArray, local: FloatArray,
              root: FloatArray, pos: FloatArray, rot: FloatArray) -> None:
    """Rows ``lo`` to ``hi`` of the batch (:func:`fk_row`), every array borrowed
    (:func:`borrowed`: no reference counted a row)."""
    parents, offsets, local, root = borrowed(parents), borrowed(offsets), borrowed(
        local), borrowed(root)
    pos, rot = borrowed(pos), borrowed(rot)
    for r in range(lo, hi):
        fk_row(parents, offsets, local[r], root[r], pos[r], rot[r])


@jit
def _fk_serial(parents: IntArray, offsets: FloatArray, local: FloatArray, root: FloatArray,
               pos: FloatArray, rot: FloatArray) -> None:
    _fk_block(0, local.shape[0], parents, offsets, local, root, pos, rot)


@parallel_jit
def _fk_parallel(blocks: int, parents: IntArray, offsets: FloatArray, local: FloatArray,
                 root: FloatArray, pos: FloatArray, rot: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, local.shape[0])
        _fk_block(lo, hi, parents, offsets, local, root, pos, rot)


def fk_rows(parents: IntArray, offsets: FloatArray, local: FloatArray, root: FloatArray,
            pos: FloatArray, rot: FloatArray) -> None:
    """Every joint of every row into ``pos`` and ``rot`` (:func:`_fk_block`)."""
    run(_fk_serial, _fk_parallel, local.shape[0], PARALLEL_ROWS,
        parents, offsets, local, root, pos, rot)


@jit
def _update_block(lo: int, hi: int, parents: IntArray, offsets: FloatArray,
                  local: FloatArray, joints: IntArray, pos: FloatArray, rot: FloatArray
                  ) -> None:
    """Rows ``lo`` to ``hi`` of :func:`fk_update_rows`, every array borrowed."""
    parents, offsets, local, joints = borrowed(parents), borrowed(offsets), borrowed(
        local), borrowed(joints)
    pos, rot = borrowed(pos), borrowed(rot)
    for r in range(lo, hi):
        for j in joints:
            joint_into(j, parents[j], offsets, local[r], pos[r], rot[r])


@jit
def _update_serial(parents: IntArray, offsets: FloatArray, local: FloatArray,
                   joints: IntArray, pos: FloatArray, rot: FloatArray) -> None:
    _update_block(0, local.shape[0], parents, offsets, local, joints, pos, rot)


@parallel_jit
def _update_parallel(blocks: int, parents: IntArray, offsets: FloatArray,
                     local: FloatArray, joints: IntArray, pos: FloatArray,
                     rot: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, local.shape[0])
        _update_block(lo, hi, parents, offsets, local, joints, pos, rot)


def fk_update_rows(parents: IntArray, offsets: FloatArray, local: FloatArray,
                   joints: IntArray, pos: FloatArray, rot: FloatArray) -> None:
    """Recompute only ``joints`` (parents first, the root excluded) of an earlier result, in
    place: the other joints are unchanged."""
    run(_update_serial, _update_parallel, local.shape[0], PARALLEL_ROWS,
        parents, offsets, local, joints, pos, rot)


@jit
def site_row(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
             out: FloatArray) -> None:
    """One row's sites ``out`` (S, 3): site k at pos[joint k] + rot[joint k] offsets[k]."""
    for k in range(joint.shape[0]):
        j = joint[k]
        for a in range(3):
            out[k, a] = pos[j, a] + (rot[j, a, 0] * offsets[k, 0] + rot[j, a, 1] * offsets[k, 1]
                                     + rot[j, a, 2] * offsets[k, 2])


@jit
def _site_block(lo: int, hi: int, joint: IntArray, offsets: FloatArray, pos: FloatArray,
                rot: FloatArray, out: FloatArray) -> None:
    """Rows ``lo`` to ``hi``'s sites (:func:`site_row`), every array borrowed."""
    joint, offsets, pos, rot, out = borrowed(joint), borrowed(offsets), borrowed(
        pos), borrowed(rot), borrowed(out)
    for r in range(lo, hi):
        site_row(joint, offsets, pos[r], rot[r], out[r])


@jit
def _site_serial(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
                 out: FloatArray) -> None:
    _site_block(0, pos.shape[0], joint, offsets, pos, rot, out)


@parallel_jit
def _site_parallel(blocks: int, joint: IntArray, offsets: FloatArray, pos: FloatArray,
                   rot: FloatArray, out: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, pos.shape[0])
        _site_block(lo, hi, joint, offsets, pos, rot, out)


def site_rows(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
              out: FloatArray) -> None:
    """``out`` (N, S, 3): site k of each row at pos[joint k] + rot[joint k] offsets[k]."""
    run(_site_serial, _site_parallel, pos.shape[0], PARALLEL_ROWS,
        joint, offsets, pos, rot, out)


@jit
def place_row(rel: FloatArray, root: FloatArray, h: float, out: FloatArray) -> None:
    """One row's points ``out`` (K, 3) = rel (K, 3) * h + root (3,) (``out`` may be
    ``rel``)."""
    for k in range(rel.shape[0]):
        for a in range(3):
            out[k, a] = rel[k, a] * h + root[a]


@jit
def _place_block(lo: int, hi: int, rel: FloatArray, root: FloatArray, height: FloatArray,
                 out: FloatArray) -> None:
    """Rows ``lo`` to ``hi``: out[r, k] = rel[r, k] * height[r] + root[r]
    (:func:`place_row`)."""
    rel, root, out = borrowed(rel), borrowed(root), borrowed(out)
    for r in range(lo, hi):
        place_row(rel[r], root[r], height[r], out[r])


@jit
def _place_serial(rel: FloatArray, root: FloatArray, height: FloatArray, out: FloatArray
                  ) -> None:
    _place_block(0, rel.shape[0], rel, root, height, out)


@parallel_jit
def _place_parallel(blocks: int, rel: FloatArray, root: FloatArray, height: FloatArray,
                    out: FloatArray) -> None:
    for b in numba.prange(blocks):
        lo, hi = _block(b, blocks, rel.shape[0])
        _place_block(lo, hi, rel, root, height, out)


def place_rows(rel: FloatArray, root: FloatArray, height: FloatArray, out: FloatArray) -> None:
    """``out`` (N, K, 3): points ``rel`` (N, K, 3) of a unit-height body scaled by each row's
    ``height`` (N,) and put at its ``root`` (N, 3), in one pass."""
    run(_place_serial, _place_parallel, rel.shape[0], PARALLEL_ROWS, rel, root, height, out)
