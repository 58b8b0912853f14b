"""The compiled forward kinematics (3.1), computed four entries at a time
(:func:`freewalk.model.fk_kernel.joint_into`), against independent expectations: the same
sums written out in plain Python floats (IEEE doubles, one operation at a time, left to
right: the same bits, the sign of a zero included), on rows built so that many entries and
products are exact zeros of either sign, infinite or NaN; and a NumPy chain of matrix
products (np.matmul) within 1e-12."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray, IntArray
from freewalk.model import fk_kernel
from freewalk.model.rotations import axis_rotation
from freewalk.model.skeleton import PARENTS, make_skeleton

J = len(PARENTS)
PARENT_ROWS = np.asarray(PARENTS, dtype=np.int64)


def python_fk(parents: IntArray, offsets: FloatArray, local: FloatArray, root: FloatArray,
              joints: range | list[int] | None = None, pos: FloatArray | None = None,
              rot: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """One row's FK in Python floats: rot_j[a][c] = (p0 l0c + p1 l1c) + p2 l2c and pos_j[a] =
    pos_p[a] + ((p0 o0 + p1 o1) + p2 o2), p = row a of the parent's rotation."""
    n = len(parents)
    if pos is None or rot is None:
        pos = np.empty((n, 3))
        rot = np.empty((n, 3, 3))
        pos[0] = root
        rot[0] = local[0]
    for j in (range(1, n) if joints is None else joints):
        p = int(parents[j])
        lj = [[float(local[j, b, c]) for c in range(3)] for b in range(3)]
        o = [float(v) for v in offsets[j]]
        for a in range(3):
            p0, p1, p2 = (float(v) for v in rot[p, a])
            pos[j, a] = float(pos[p, a]) + (p0 * o[0] + p1 * o[1] + p2 * o[2])
            for c in range(3):
                rot[j, a, c] = p0 * lj[0][c] + p1 * lj[1][c] + p2 * lj[2][c]
    return pos, rot


def same_bits(a: FloatArray, b: FloatArray) -> bool:
    """The same numbers bit for bit (zero signs included), NaN where the other is NaN (a
    NaN's payload is the hardware's choice)."""
    nan = np.isnan(a)
    return bool(np.array_equal(nan, np.isnan(b))
                and np.array_equal(a[~nan].view(np.int64), b[~nan].view(np.int64)))


def zero_rich_rows(rows: int, seed: int) -> FloatArray:
    """Local rotations (rows, J, 3, 3) whose entries are drawn from exact zeros of both
    signs, +-1, +-0.5 and random values, with structured joints among them: the identity,
    rotations about one coordinate axis (by 0 too: a sine of -0), the zero matrix."""
    rng = np.random.default_rng(seed)
    values = np.array([0.0, -0.0, 0.0, -0.0, 1.0, -1.0, 0.5, -0.5])
    local = values[rng.integers(0, values.size, (rows, J, 3, 3))]
    pick = rng.random((rows, J, 3, 3)) < 0.3
    local[pick] = rng.uniform(-1.0, 1.0, int(pick.sum()))
    for r in range(rows):
        for j in range(J):
            kind = rng.integers(0, 5)
            if kind == 0:
                local[r, j] = np.eye(3)
            elif kind == 1:
                angle = rng.choice([0.0, -0.0, rng.uniform(-3.0, 3.0)])
                local[r, j] = axis_rotation(int(rng.integers(0, 3)), angle)
                local[r, j, local[r, j] == 0.0] *= rng.choice([1.0, -1.0])
            elif kind == 2:
                local[r, j] = 0.0 * rng.choice([1.0, -1.0], (3, 3))
    return np.asarray(local, dtype=np.float64)


def zero_rich_offsets(seed: int) -> FloatArray:
    """Offsets (J, 3) with exact zeros of both signs among them."""
    rng = np.random.default_rng(seed)
    offsets = rng.uniform(-0.5, 0.5, (J, 3))
    offsets[rng.random((J, 3)) < 0.4] = 0.0
    offsets[rng.random((J, 3)) < 0.2] = -0.0
    return offsets


def kernel_fk(offsets: FloatArray, local: FloatArray, root: FloatArray
              ) -> tuple[FloatArray, FloatArray]:
    rows = local.shape[0]
    pos, rot = np.empty((rows, J, 3)), np.empty((rows, J, 3, 3))
    fk_kernel.fk_rows(PARENT_ROWS, offsets, local, root, pos, rot)
    return pos, rot


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_zero_signs_as_the_full_sums(seed: int) -> None:
    local = zero_rich_rows(40, seed)
    offsets = zero_rich_offsets(seed)
    root = np.random.default_rng(seed).choice([0.0, -0.0, 1.5], (40, 3))
    pos, rot = kernel_fk(offsets, local, root)
    zeros = rot[rot == 0.0]
    # the rows hit the cases: results that are zeros of each sign, from sums of products
    assert np.signbit(zeros).sum() > 100 and (~np.signbit(zeros)).sum() > 100
    pzeros = pos[pos == 0.0]
    assert np.signbit(pzeros).sum() > 10 and (~np.signbit(pzeros)).sum() > 10
    for r in range(local.shape[0]):
        want_pos, want_rot = python_fk(PARENT_ROWS, offsets, local[r], root[r])
        assert same_bits(pos[r], want_pos), r
        assert same_bits(rot[r], want_rot), r


def test_infinite_and_nan_entries_as_the_full_sums() -> None:
    local = zero_rich_rows(30, 7)
    rng = np.random.default_rng(7)
    specials = np.array([np.inf, -np.inf, np.nan])
    for r in range(local.shape[0]):
        j, b, c = rng.integers(0, J), rng.integers(0, 3), rng.integers(0, 3)
        local[r, j, b, c] = specials[r % 3]
    offsets = zero_rich_offsets(7)
    root = np.zeros((30, 3))
    pos, rot = kernel_fk(offsets, local, root)
    assert np.isnan(rot).any() and np.isinf(rot).any()
    for r in range(local.shape[0]):
        want_pos, want_rot = python_fk(PARENT_ROWS, offsets, local[r], root[r])
        assert same_bits(pos[r], want_pos), r
        assert same_bits(rot[r], want_rot), r


def test_update_as_the_full_sums() -> None:
    """:func:`freewalk.model.fk_kernel.fk_update_rows` recomputes the listed joints only,
    with the same bits; the others are left as they are."""
    local = zero_rich_rows(20, 3)
    offsets = zero_rich_offsets(3)
    root = np.zeros((20, 3))
    pos, rot = kernel_fk(offsets, local, root)
    changed = local.copy()
    changed[:, 14:17] = zero_rich_rows(20, 4)[:, 14:17]
    leg = np.array([14, 15, 16], dtype=np.int64)
    before_pos, before_rot = pos.copy(), rot.copy()
    fk_kernel.fk_update_rows(PARENT_ROWS, offsets, changed, leg, pos, rot)
    others = np.setdiff1d(np.arange(J), leg)
    assert same_bits(pos[:, others], before_pos[:, others])
    assert same_bits(rot[:, others], before_rot[:, others])
    for r in range(20):
        want_pos, want_rot = python_fk(PARENT_ROWS, offsets, changed[r], root[r], [14, 15, 16],
                                       before_pos[r].copy(), before_rot[r].copy())
        assert same_bits(pos[r], want_pos), r
        assert same_bits(rot[r], want_rot), r


def random_rotations(shape: tuple[int, ...], rng: np.random.Generator) -> FloatArray:
    q, _ = np.linalg.qr(rng.normal(size=(*shape, 3, 3)))
    return np.asarray(q)


def test_against_a_numpy_chain_of_matrix_products() -> None:
    rng = np.random.default_rng(11)
    rows = 64
    local = random_rotations((rows, J), rng)
    root = rng.normal(size=(rows, 3))
    offsets = np.asarray(make_skeleton(1.0).offsets, dtype=np.float64)
    pos, rot = kernel_fk(offsets, local, root)
    want_rot = np.empty_like(rot)
    want_pos = np.empty_like(pos)
    want_rot[:, 0], want_pos[:, 0] = local[:, 0], root
    for j in range(1, J):
        p = PARENTS[j]
        want_rot[:, j] = np.matmul(want_rot[:, p], local[:, j])
        want_pos[:, j] = want_pos[:, p] + np.matmul(want_rot[:, p], offsets[j])
    np.testing.assert_allclose(rot, want_rot, rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(pos, want_pos, rtol=0.0, atol=1e-12)


def test_placed_rows_as_the_python_sums() -> None:
    """:func:`freewalk.model.fk_kernel.placed_fk_row` (the pass's FK, each joint placed as
    it is computed) and :func:`freewalk.model.fk_kernel.placed_site_row`: pos * h + root and
    (pos_j + rot_j o_k) * h + root in Python floats, bit for bit."""
    local = zero_rich_rows(10, 5)
    offsets = zero_rich_offsets(5)
    rng = np.random.default_rng(5)
    site_joint = np.array([15, 15, 16, 16, 19, 19, 20, 20], dtype=np.int64)
    site_offsets = rng.choice([0.0, -0.0, 0.1, -0.07], (8, 3))
    for r in range(local.shape[0]):
        h = float(rng.choice([1.0, 1.75, -0.0, 0.5]))
        root = rng.choice([0.0, -0.0, 2.5, -1.0], 3)
        pos, rot, placed = np.empty((J, 3)), np.empty((J, 3, 3)), np.empty((J, 3))
        fk_kernel.placed_fk_row(PARENT_ROWS, offsets, local[r], np.zeros(3), h, root, pos, rot,
                                placed)
        want_pos, want_rot = python_fk(PARENT_ROWS, offsets, local[r], np.zeros(3))
        want_placed = np.array([[float(want_pos[j, a]) * h + float(root[a]) for a in range(3)]
                                for j in range(J)])
        assert same_bits(pos, want_pos) and same_bits(rot, want_rot)
        assert same_bits(placed, want_placed), r
        sites = np.empty((8, 3))
        fk_kernel.placed_site_row(site_joint, site_offsets, pos, rot, h, root, sites)
        want_sites = np.empty((8, 3))
        for k, j in enumerate(site_joint):
            o = [float(v) for v in site_offsets[k]]
            for a in range(3):
                s = float(pos[j, a]) + (float(rot[j, a, 0]) * o[0] + float(rot[j, a, 1]) * o[1]
                                        + float(rot[j, a, 2]) * o[2])
                want_sites[k, a] = s * h + float(root[a])
        assert same_bits(sites, want_sites), r


def test_product_into_as_the_python_sums() -> None:
    """:func:`freewalk.model.fk_kernel.product_into` (the pass's pelvis turned to the path's
    frame): m = left @ m in place, entry (a, c) = (l_a0 m_0c + l_a1 m_1c) + l_a2 m_2c in
    Python floats, bit for bit, on zero-rich matrices; and np.matmul within 1e-12."""
    pairs = zero_rich_rows(4, 9).reshape(-1, 2, 3, 3)
    rng = np.random.default_rng(9)
    pairs[:4] = rng.normal(size=(4, 2, 3, 3))
    hits = 0
    for left, m in pairs:
        got = m.copy()
        fk_kernel.product_into(np.ascontiguousarray(left), got)
        want = np.array([[float(left[a, 0]) * float(m[0, c]) + float(left[a, 1]) * float(m[1, c])
                          + float(left[a, 2]) * float(m[2, c]) for c in range(3)]
                         for a in range(3)])
        assert same_bits(got, want)
        np.testing.assert_allclose(got, np.matmul(left, m), rtol=0.0, atol=1e-12)
        hits += int(np.signbit(got[got == 0.0]).sum())
    assert hits > 10


@pytest.mark.parametrize("placing", [False, True])
def test_a_joint_writes_its_own_entries_only(placing: bool) -> None:
    """A joint's rotation is stored as three four-wide vectors, the third from one entry
    earlier (:func:`freewalk.model.fk_kernel._store_matrix`): after one joint, every entry of
    the other joints, and the entries just past the array (the last joint of a view into a
    larger buffer), keep their sentinel; the joint's own hold the Python sums."""
    rng = np.random.default_rng(13)
    local = random_rotations((J,), rng)
    offsets = rng.normal(size=(J, 3))
    sentinel = -7.25
    for j in (1, 7, J - 1):
        p = PARENTS[j]
        rot_buf, pos_buf = np.full((J + 1, 3, 3), sentinel), np.full((J + 1, 3), sentinel)
        placed_buf = np.full((J + 1, 3), sentinel)
        rot_buf[p], pos_buf[p] = random_rotations((), rng), rng.normal(size=3)
        rot, pos, placed = rot_buf[:J], pos_buf[:J], placed_buf[:J]
        want_rot, want_pos = rot_buf.copy(), pos_buf.copy()
        python_fk(PARENT_ROWS, offsets, local, np.zeros(3), [j], want_pos, want_rot)
        if placing:
            fk_kernel.placed_joint_into(j, p, offsets, local, pos, rot, 1.5, np.ones(3), placed)
            assert same_bits(placed_buf[j], want_pos[j] * 1.5 + 1.0)
            assert np.all(np.delete(placed_buf, j, axis=0) == sentinel)
        else:
            fk_kernel.joint_into(j, p, offsets, local, pos, rot)
        assert same_bits(rot_buf, want_rot), j
        assert same_bits(pos_buf, want_pos), j
        assert np.all(np.delete(rot_buf, [j, p], axis=0) == sentinel)


def python_fk32(parents: IntArray, offsets: FloatArray, local: Any, root: Any
                ) -> tuple[Any, Any]:
    """One row's FK as :func:`python_fk` but each rotation product in NumPy float32 scalars
    (every product and sum rounded to float32, left to right; the offsets rounded to float32
    first), each position the sum of its parent's and the product in the root's type: for a
    float64 root the float32 product widened, for a float32 root a float32 sum."""
    n = len(parents)
    pos, rot = np.empty((n, 3), dtype=root.dtype), np.empty((n, 3, 3), dtype=np.float32)
    pos[0], rot[0] = root, local[0]
    for j in range(1, n):
        p = int(parents[j])
        o = [np.float32(v) for v in offsets[j]]
        for a in range(3):
            p0, p1, p2 = rot[p, a]
            turned = p0 * o[0] + p1 * o[1] + p2 * o[2]
            pos[j, a] = (float(pos[p, a]) + float(turned) if root.dtype == np.float64
                         else pos[p, a] + turned)
            for c in range(3):
                rot[j, a, c] = p0 * local[j, 0, c] + p1 * local[j, 1, c] + p2 * local[j, 2, c]
    return pos, rot


def test_float32_rows_as_the_python_float32_sums() -> None:
    """Session 23 (a float32 crowd's arithmetic): the lanes' forward kinematics on float32
    local rotations and world orientations (float64 positions and root) computes each
    rotation product in float32 (four floats a vector) and each position's sum in float64:
    the same bits as the same sums in NumPy float32 scalars (:func:`python_fk32`), and
    within 2e-6 of the float64 chain."""
    rng = np.random.default_rng(22)
    rows = 30
    local: Any = random_rotations((rows, J), rng).astype(np.float32)
    offsets = zero_rich_offsets(22)
    root = rng.uniform(-9000.0, 9000.0, (rows, 3))
    pos, rot = np.empty((rows, J, 3)), np.empty((rows, J, 3, 3), dtype=np.float32)
    rot_: Any = rot
    fk_kernel.fk_rows(PARENT_ROWS, offsets, local, root, pos, rot_)
    for r in range(rows):
        want_pos, want_rot = python_fk32(PARENT_ROWS, offsets, local[r], root[r])
        assert same_bits(pos[r], want_pos), r
        assert np.array_equal(rot[r].view(np.int32), want_rot.view(np.int32)), r
    # (float32 sums: not the float64 chain's bits rounded, within float32's rounding)
    exact_pos, exact_rot = kernel_fk(offsets, local.astype(np.float64), root)
    assert not np.array_equal(rot, exact_rot.astype(np.float32))
    np.testing.assert_allclose(rot, exact_rot, rtol=0.0, atol=2e-6)
    np.testing.assert_allclose(pos - root[:, None], exact_pos - root[:, None], rtol=0.0,
                               atol=2e-6)
    # every array float32 (bench_crowd's float32 case): the positions' sums in float32 too
    root32: Any = root.astype(np.float32)
    pos32 = np.empty((rows, J, 3), dtype=np.float32)
    pos32_: Any = pos32
    off32: Any = offsets.astype(np.float32)
    fk_kernel.fk_rows(PARENT_ROWS, off32, local, root32, pos32_, rot_)
    for r in range(rows):
        want_pos, want_rot = python_fk32(PARENT_ROWS, offsets, local[r], root32[r])
        assert np.array_equal(pos32[r].view(np.int32), want_pos.view(np.int32)), r
        assert np.array_equal(rot[r].view(np.int32), want_rot.view(np.int32)), r
    # placed as the pass places them: from the origin, pos * h + root in float64, rounded once
    placed: Any = np.empty((J, 3), dtype=np.float32)
    for r in range(rows):
        rel = np.empty((J, 3))
        rot_r: Any = np.empty((J, 3, 3), dtype=np.float32)
        fk_kernel.placed_fk_row(PARENT_ROWS, offsets, local[r], np.zeros(3), 1.7, root[r], rel,
                                rot_r, placed)
        want_rel, want_rot = python_fk32(PARENT_ROWS, offsets, local[r], np.zeros(3))
        assert same_bits(rel, want_rel) and np.array_equal(rot_r, want_rot), r
        assert np.array_equal(placed, (want_rel * 1.7 + root[r]).astype(np.float32)), r
