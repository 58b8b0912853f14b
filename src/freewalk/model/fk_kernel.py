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
(N, 3); results ``pos`` (N, J, 3) and ``rot`` (N, J, 3, 3). The lanes' intrinsics also take
float32 arrays (a float32 crowd's outputs, :func:`freewalk.model.pose.posed`). Where the
local rotations and the world orientations are both float32, a joint's rotation product is
float arithmetic (four floats a vector, the offsets rounded to float32; session 23), its
position's sum in float64 when the positions are float64 (the sum over the chain, and the
placed joint = pos * h + root in float64, rounded once); otherwise float32 entries are read
widened to float64 and written rounded to float32, the arithmetic in float64.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numba
from llvmlite import ir
from numba.core import types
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


def _c_floats(*arrays: Any) -> bool:
    """Whether every numba type given is a C-contiguous float64 or float32 array (a float32
    crowd's outputs: :func:`_load`, :func:`_store`)."""
    return all(isinstance(t, types.Array) and t.dtype in (types.float64, types.float32)
               and t.layout == "C" for t in arrays)


I64, DOUBLE, SINGLE = ir.IntType(64), ir.DoubleType(), ir.FloatType()
"""LLVM's types of the lanes' code: an index, a double, a float (four of either a
vector)."""


def _at(builder: Any, ptr: Any, base: Any, k: int) -> Any:
    """The address of entry ``base`` + ``k`` of an array's data ``ptr`` (double* or
    float*)."""
    return builder.gep(ptr, [builder.add(base, ir.Constant(I64, k))])


def _load(builder: Any, ptr: Any, lanes: bool = False, kind: Any = DOUBLE) -> Any:
    """The number (``lanes``: the four numbers) at ``ptr`` in the arithmetic's type ``kind``
    (double, or float: :func:`_arithmetic`): a float32 entry widened to a double exactly, a
    float64 entry rounded to the nearest float where the arithmetic is float."""
    elem = ptr.type.pointee
    if lanes:
        ptr = builder.bitcast(ptr, ir.VectorType(elem, 4).as_pointer())
    value = builder.load(ptr, align=8 if elem == DOUBLE else 4)
    if elem == kind:
        return value
    convert = builder.fpext if kind == DOUBLE else builder.fptrunc
    return convert(value, ir.VectorType(kind, 4) if lanes else kind)


def _store(builder: Any, value: Any, ptr: Any, lanes: bool = False) -> None:
    """The number (``lanes``: four numbers) ``value``, double or float, at ``ptr``: into a
    float32 array a double rounded to the nearest float (a float32 crowd's outputs,
    :func:`freewalk.model.pose.posed`), into a float64 array a float widened."""
    elem = ptr.type.pointee
    if lanes:
        ptr = builder.bitcast(ptr, ir.VectorType(elem, 4).as_pointer())
    kind = value.type.element if lanes else value.type
    if kind != elem:
        convert = builder.fptrunc if elem == SINGLE else builder.fpext
        value = convert(value, ir.VectorType(elem, 4) if lanes else elem)
    builder.store(value, ptr, align=8 if elem == DOUBLE else 4)


def _arithmetic(local: Any, rot: Any) -> Any:
    """The lanes' arithmetic type for a joint's rotation product: float (four floats a
    vector) where the local rotations and the world orientations (numba array types) are
    both float32 (a float32 crowd's pass: issue 12, docs/performance.md "Session 23"), else
    double, the float64 arrays' code as before."""
    return SINGLE if local.dtype == rot.dtype == types.float32 else DOUBLE


def _matrix_rows(builder: Any, ptr: Any, base: Any, last: list[Any], kind: Any = DOUBLE
                 ) -> list[Any]:
    """The three rows of the 3 x 3 matrix at entry ``base`` of ``ptr`` as four lanes of
    ``kind`` each, lane 3 of row b ``last[b]``: rows 0 and 1 loaded from their first entry,
    row 2 from one entry earlier and shifted (the four numbers read stay inside the
    matrix)."""
    rows = []
    for b in range(3):
        start = 3 * b if b < 2 else 5
        v = _load(builder, _at(builder, ptr, base, start), lanes=True, kind=kind)
        if b == 2:
            v = builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(ir.IntType(32), 4),
                                                         [1, 2, 3, 0]))
        rows.append(builder.insert_element(v, last[b], ir.Constant(I64, 3)))
    return rows


def _row_times(builder: Any, ptr: Any, base: Any, rows: list[Any]) -> Any:
    """Row p = (p0, p1, p2) at entry ``base`` of ``ptr`` times ``rows`` (:func:`_matrix_rows`):
    lane c = (p0 * m0c + p1 * m1c) + p2 * m2c, in the rows' type (double or float)."""
    kind = rows[0].type.element
    vector = ir.VectorType(kind, 4)
    p_ = []
    for b in range(3):
        one = builder.insert_element(ir.Constant(vector, None),
                                     _load(builder, _at(builder, ptr, base, b), kind=kind),
                                     ir.Constant(I64, 0))
        p_.append(builder.shuffle_vector(one, ir.Constant(vector, None), ir.Constant(
            ir.VectorType(ir.IntType(32), 4), None)))
    return builder.fadd(builder.fadd(builder.fmul(p_[0], rows[0]),
                                     builder.fmul(p_[1], rows[1])),
                        builder.fmul(p_[2], rows[2]))


def _store_three(builder: Any, lanes: Any, ptr: Any, base: Any) -> None:
    """Lanes 0, 1, 2 into entries ``base`` to ``base`` + 2 of ``ptr``."""
    for c in range(3):
        _store(builder, builder.extract_element(lanes, ir.Constant(I64, c)),
               _at(builder, ptr, base, c))


def _store_matrix(builder: Any, rows: list[Any], ptr: Any, base: Any) -> None:
    """Lanes 0, 1, 2 of ``rows[b]`` (b = 0, 1, 2) into row b of the 3 x 3 matrix at entry
    ``base`` of ``ptr``, as three four-wide stores that stay inside the matrix: row 0 at its
    first entry and row 1 at its first entry (each lane 3 written over by the next store),
    row 2 from one entry earlier, shifted, its lane 0 row 1's lane 2 (the mirror of
    :func:`_matrix_rows`' loads). The same values land in the same entries as
    :func:`_store_three` row by row; nine extracts and scalar stores become three stores."""
    last = builder.shuffle_vector(rows[1], rows[2], ir.Constant(
        ir.VectorType(ir.IntType(32), 4), [2, 4, 5, 6]))
    for start, v in ((0, rows[0]), (3, rows[1]), (5, last)):
        _store(builder, v, _at(builder, ptr, base, start), lanes=True)


def _lanes_codegen(placing: bool) -> Any:
    """The code of :func:`_joint_lanes_intrinsic` (arguments j, p, offsets, local, pos, rot)
    and, with ``placing``, of :func:`_placed_lanes_intrinsic` (then h, root, placed): each
    row ``a`` of rot_p times the joint's local rotation and offset side by side, four lanes
    of one vector, lane c = (p0 * m0c + p1 * m1c) + p2 * m2c with m = [local_j | offset_j]
    (3, 4): the same products and sums, in the same order, as the scalar formulas, so the
    same bits (no fused multiply-add: LLVM contracts only with fast-math flags, which these
    instructions do not carry); pos_j[a] = pos_p[a] + lane 3, and placed, placed_j[a] =
    pos_j[a] * h + root[a] (:func:`place_row`'s sum). The lanes are floats where local and
    rot are float32 (:func:`_arithmetic`: the same sums in float32), pos_j's sum then in
    float64 if pos is float64, the placed sum in float64 always."""

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        i64 = I64
        jv, pv = args[0], args[1]
        arrays = [(t, v) for t, v in zip(signature.args, args, strict=True)
                  if isinstance(t, types.Array)]
        data = [ARRAYOBJ.make_array(t)(context, builder, value=v).data for t, v in arrays]
        off, loc, pos_d, rot_d = data[:4]
        kind = _arithmetic(signature.args[3], signature.args[5])
        # the position's sum in the wider of the lanes' and the positions' types
        wide = DOUBLE if DOUBLE in (kind, pos_d.type.pointee) else SINGLE

        j9, j3 = builder.mul(jv, ir.Constant(i64, 9)), builder.mul(jv, ir.Constant(i64, 3))
        p9, p3 = builder.mul(pv, ir.Constant(i64, 9)), builder.mul(pv, ir.Constant(i64, 3))
        rows = _matrix_rows(builder, loc, j9,
                            [_load(builder, _at(builder, off, j3, b), kind=kind)
                             for b in range(3)], kind)
        products = [_row_times(builder, rot_d, builder.add(p9, ir.Constant(i64, 3 * a)), rows)
                    for a in range(3)]
        _store_matrix(builder, products, rot_d, j9)
        for a, lanes in enumerate(products):
            moved = builder.extract_element(lanes, ir.Constant(i64, 3))
            x = builder.fadd(_load(builder, _at(builder, pos_d, p3, a), kind=wide),
                             moved if wide == kind else builder.fpext(moved, wide))
            _store(builder, x, _at(builder, pos_d, j3, a))
            if placing:
                root_d, placed_d = data[4], data[5]
                y = builder.fadd(builder.fmul(x if wide == DOUBLE else builder.fpext(x, DOUBLE),
                                              args[6]),
                                 _load(builder, _at(builder, root_d, ir.Constant(i64, 0), a)))
                _store(builder, y, _at(builder, placed_d, j3, a))
        return context.get_dummy_value()

    return codegen


@intrinsic
def _joint_lanes_intrinsic(typingctx: Any, j: Any, p: Any, offsets: Any, local: Any, pos: Any,
                           rot: Any) -> Any:
    """numba intrinsic of :func:`joint_into` (its arrays C-contiguous, float64 or float32;
    the code: :func:`_lanes_codegen`)."""
    if not _c_floats(offsets, local, pos, rot):
        return None
    return (types.void(types.int64, types.int64, offsets, local, pos, rot),
            _lanes_codegen(False))


@intrinsic
def _placed_lanes_intrinsic(typingctx: Any, j: Any, p: Any, offsets: Any, local: Any,
                            pos: Any, rot: Any, h: Any, root: Any, placed: Any) -> Any:
    """numba intrinsic of :func:`placed_joint_into` (as :func:`_joint_lanes_intrinsic`,
    ``h`` float64)."""
    if not (_c_floats(offsets, local, pos, rot, root, placed) and h == types.float64):
        return None
    return (types.void(types.int64, types.int64, offsets, local, pos, rot, types.float64,
                       root, placed), _lanes_codegen(True))


@intrinsic
def _product_lanes_intrinsic(typingctx: Any, left: Any, m: Any) -> Any:
    """numba intrinsic of :func:`product_into` (C-contiguous, float64 or float32): every row
    of ``m`` loaded first, then row a of left @ m as :func:`_row_times` gives it (lane 3 unused,
    zero)."""
    if not _c_floats(left, m):
        return None

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        left_d, m_d = (ARRAYOBJ.make_array(t)(context, builder, value=v).data
                       for t, v in zip(signature.args, args, strict=True))
        zero, nought = ir.Constant(I64, 0), ir.Constant(DOUBLE, 0.0)
        rows = _matrix_rows(builder, m_d, zero, [nought] * 3)
        for a in range(3):
            lanes = _row_times(builder, left_d, ir.Constant(I64, 3 * a), rows)
            _store_three(builder, lanes, m_d, ir.Constant(I64, 3 * a))
        return context.get_dummy_value()

    return types.void(left, m), codegen


if TYPE_CHECKING:
    def _joint_lanes(j: int, p: int, offsets: FloatArray, local: FloatArray, pos: FloatArray,
                     rot: FloatArray) -> None:
        """(the type checker's view of the intrinsic above)"""

    def _placed_lanes(j: int, p: int, offsets: FloatArray, local: FloatArray,
                      pos: FloatArray, rot: FloatArray, h: float, root: FloatArray,
                      placed: FloatArray) -> None:
        """(the type checker's view of the intrinsic above)"""

    def _product_lanes(left: FloatArray, m: FloatArray) -> None:
        """(the type checker's view of the intrinsic above)"""
else:
    _joint_lanes = _joint_lanes_intrinsic
    _product_lanes = _product_lanes_intrinsic
    _placed_lanes = _placed_lanes_intrinsic


@jit
def product_into(left: FloatArray, m: FloatArray) -> None:
    """``m`` (3, 3) = left (3, 3) @ m in place, entry (a, c) the sum over b of left[a, b]
    times m[b, c] in the order b = 0, 1, 2 (:func:`_product_lanes_intrinsic`)."""
    _product_lanes(left, m)


@jit
def joint_into(j: int, p: int, offsets: FloatArray, local: FloatArray, pos: FloatArray,
               rot: FloatArray) -> None:
    """Joint ``j`` of one row (``local`` (J, 3, 3), ``pos`` (J, 3), ``rot`` (J, 3, 3)) from
    its parent ``p``: rot_j = rot_p local_j and pos_j = pos_p + rot_p offset_j, each entry
    the sum over b of rot_p[a, b] times local_j[b, c] (or offset_j[b]) in the order b = 0,
    1, 2 (the offset's sum then added to pos_p), computed four entries at a time
    (:func:`_lanes_codegen`)."""
    _joint_lanes(j, p, offsets, local, pos, rot)


@jit
def placed_joint_into(j: int, p: int, offsets: FloatArray, local: FloatArray,
                      pos: FloatArray, rot: FloatArray, h: float, root: FloatArray,
                      placed: FloatArray) -> None:
    """:func:`joint_into`, and joint ``j`` placed on a body of height ``h`` at ``root`` (3,):
    placed[j] = pos[j] * h + root (:func:`place_row`'s sum), while pos[j] is at hand."""
    _placed_lanes(j, p, offsets, local, pos, rot, h, root, placed)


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
def placed_fk_row(parents: IntArray, offsets: FloatArray, local: FloatArray,
                  origin: FloatArray, h: float, root: FloatArray, pos: FloatArray,
                  rot: FloatArray, placed: FloatArray) -> None:
    """:func:`fk_row` from ``origin`` (3,), each joint also placed on a body of height ``h``
    at ``root`` (3,) as it is computed: ``placed`` (J, 3) = pos * h + root, the same bits
    as :func:`place_row` on ``pos`` after :func:`fk_row`, without a second pass over
    ``pos`` (:func:`placed_joint_into`)."""
    for a in range(3):
        pos[0, a] = origin[a]
        placed[0, a] = pos[0, a] * h + root[a]
        for b in range(3):
            rot[0, a, b] = local[0, a, b]
    for j in range(1, local.shape[0]):
        placed_joint_into(j, parents[j], offsets, local, pos, rot, h, root, placed)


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
def site_at(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray, k: int,
            a: int) -> float:
    """Coordinate ``a`` of one row's site ``k``: pos[joint k] + rot[joint k] offsets[k]."""
    j = joint[k]
    return float(pos[j, a] + (rot[j, a, 0] * offsets[k, 0] + rot[j, a, 1] * offsets[k, 1]
                              + rot[j, a, 2] * offsets[k, 2]))


@jit
def site_row(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
             out: FloatArray) -> None:
    """One row's sites ``out`` (S, 3): site k at pos[joint k] + rot[joint k] offsets[k]
    (:func:`site_at`)."""
    for k in range(joint.shape[0]):
        for a in range(3):
            out[k, a] = site_at(joint, offsets, pos, rot, k, a)


@jit
def placed_site_row(joint: IntArray, offsets: FloatArray, pos: FloatArray, rot: FloatArray,
                    h: float, root: FloatArray, out: FloatArray) -> None:
    """One row's sites ``out`` (S, 3) placed on a body of height ``h`` at ``root`` (3,):
    :func:`site_row` then :func:`place_row` in one pass (each site times h plus the root,
    the same bits)."""
    for k in range(joint.shape[0]):
        for a in range(3):
            out[k, a] = site_at(joint, offsets, pos, rot, k, a) * h + root[a]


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
