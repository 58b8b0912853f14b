"""The corrected pose's one pass (issue 12): the legs' local rotations from the corrected
angles, the leg chain's forward kinematics again, the placed sites and joints
(:func:`freewalk.walking.pipeline._legs_again`, :func:`freewalk.model.pose_kernel.corrected_rows`)
against the kernels' passes one after the other (``set_legs``, ``forward_kinematics``'s
update, ``site_positions``, ``placed``: the same bits, zero signs included, also on strided
and broadcast inputs), and against the paper's chain written in NumPy matrix products
(3.1: each joint's world frame its parent's times its local rotation) within 1e-12."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.pose import set_legs
from freewalk.model.rotations import axis_rotation
from freewalk.model.skeleton import (
    JOINT_INDEX,
    PARENTS,
    forward_kinematics,
    placed,
    site_positions,
)
from freewalk.walking import correct, pipeline
from freewalk.walking.clip import walk_clip
from freewalk.walking.ik import LIMITS_DEG
from freewalk.walking.predict import UNIT_SKELETON
from freewalk.walking.schedule import Schedule

Case = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


def case(n: int, seed: int) -> Case:
    """q (n, 2, 7) within the joints' limits (some exact zeros of either sign: no inversion,
    a straight joint), a pose's local (n, 21, 3, 3), rel and world of it, root (n, 3) and
    heights (n,)."""
    rng = np.random.default_rng(seed)
    lim = np.radians(LIMITS_DEG)
    q = rng.uniform(lim[:, 0], lim[:, 1], (n, 2, 7))
    zeros = rng.random((n, 2, 7)) < 0.2
    q[zeros] = np.where(rng.random(int(zeros.sum())) < 0.5, 0.0, -0.0)
    local = np.broadcast_to(np.eye(3), (n, 21, 3, 3)).copy()
    local[:, 0] = axis_rotation(2, rng.uniform(-np.pi, np.pi, n)) @ axis_rotation(
        1, rng.uniform(-0.3, 0.3, n))
    local[:, 2] = axis_rotation(2, rng.uniform(-0.2, 0.2, n))
    set_legs(local, rng.uniform(lim[:, 0], lim[:, 1], (n, 2, 7)))  # the coach's legs
    rel, world = forward_kinematics(UNIT_SKELETON, local, np.zeros(3))
    return (q, local, rel, world, rng.uniform(-20.0, 20.0, (n, 3)),
            rng.uniform(1.4, 2.0, n))


def passes(q: FloatArray, local: FloatArray, rel: FloatArray, world: FloatArray,
           root: FloatArray, heights: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The kernels' passes one after the other (a corrected step before the one pass)."""
    set_legs(local, q)
    forward_kinematics(UNIT_SKELETON, local, np.zeros(3),
                       (rel, world, pipeline._LEG_CHAIN_ROWS))
    sites = placed(site_positions(UNIT_SKELETON, rel, world), root, heights)
    return sites, placed(rel, root, heights)


def python_trig(q: FloatArray) -> FloatArray:
    """The cosine and sine (..., 2, 7, 2) of each leg angle as its rotation takes it (-s add,
    -flex, s rot, knee, -ankle, -toe, -s inversion; s = +1 left, -1 right), in Python's
    math (the C library's, as the solve computes them)."""
    out = np.empty((*q.shape, 2))
    signs = np.array([[-1.0, -1.0, 1.0, 1.0, -1.0, -1.0, -1.0],
                      [1.0, -1.0, -1.0, 1.0, -1.0, -1.0, 1.0]])
    for idx in np.ndindex(q.shape):
        angle = float(signs[idx[-2], idx[-1]] * q[idx])
        out[idx] = math.cos(angle), math.sin(angle)
    return out


def lane_trig(q: FloatArray) -> FloatArray:
    """The cosines and sines (..., 2, 7, 2) as ``set_legs`` computes them (session 21: in
    the vector lanes, :func:`freewalk.model.pose_kernel.leg_lanes`; the inversion's in
    Python's math, as there), which the one pass then takes: the two compared to the bit."""
    from freewalk.model.pose_kernel import LEG_LANE, leg_lanes

    out = python_trig(q)
    flat, rows = np.ascontiguousarray(q).reshape(-1, 2, 7), out.reshape(-1, 2, 7, 2)
    for r in range(flat.shape[0]):
        cs, sn = leg_lanes(flat[r], True)
        for k in range(2):
            for i in range(6):
                rows[r, k, i] = cs[LEG_LANE[i] + k], sn[LEG_LANE[i] + k]
    return out


def one_pass(q: FloatArray, local: FloatArray, rel: FloatArray, world: FloatArray,
             root: FloatArray, heights: FloatArray, trig: FloatArray | None = None
             ) -> tuple[FloatArray, FloatArray]:
    sites = np.empty((*rel.shape[:-2], 8, 3))
    positions = np.empty(rel.shape)
    pipeline._legs_again(q, python_trig(q) if trig is None else trig, local, rel, world, root,
                         heights, sites, positions)
    return sites, positions


def same_bits(a: FloatArray, b: FloatArray) -> bool:
    return a.shape == b.shape and bool(np.array_equal(
        np.ascontiguousarray(a).view(np.int64), np.ascontiguousarray(b).view(np.int64)))


def copies(c: Case) -> Case:
    q, local, rel, world, root, heights = (np.array(a) for a in c)
    return q, local, rel, world, root, heights


@pytest.mark.parametrize("n", [1, 7, 1500])
def test_one_pass_is_the_passes_bit_for_bit(n: int) -> None:
    c = case(n, n)
    a, b = copies(c), copies(c)
    out_a, out_b = passes(*a), one_pass(*b, trig=lane_trig(b[0]))
    for x, y in zip(a + out_a, b + out_b, strict=True):
        assert same_bits(x, y)
    # the legs changed (the test compares something)
    assert not np.array_equal(a[1], c[1]) and not np.array_equal(a[3], c[3])


def test_strided_and_broadcast_inputs() -> None:
    """Frames of a clip as views: every input every other row of a larger array (local, rel
    and world written back through their copies), the root and the height broadcast, and a
    batch of two axes."""
    c = case(24, 3)
    big = [np.repeat(a, 2, axis=0) for a in c]
    a = [x[::2].reshape(4, 6, *x.shape[1:]) for x in copies(tuple(big))]  # type: ignore[arg-type]
    b = copies(tuple(a))  # type: ignore[arg-type]
    a[4] = np.broadcast_to(c[4][0], (4, 6, 3))
    a[5] = np.float64(1.75)  # type: ignore[call-overload]
    b4, b5 = np.broadcast_to(c[4][0], (4, 6, 3)).copy(), np.full((4, 6), 1.75)
    assert not a[1].flags.c_contiguous and not a[3].flags.c_contiguous
    out_a = one_pass(a[0], a[1], a[2], a[3], a[4], a[5], trig=lane_trig(a[0]))
    out_b = passes(b[0], b[1], b[2], b[3], b4, b5)
    # (local, rel and world compared through the caller's own views: written back)
    for x, y in zip(a[:4] + list(out_a), list(b[:4]) + list(out_b), strict=True):
        assert same_bits(x, y)


def numpy_chain(q: FloatArray, local: FloatArray, root: FloatArray, heights: FloatArray
                ) -> tuple[FloatArray, FloatArray]:
    """The corrected pose as NumPy matrix products: the legs' local rotations from q (UpLeg
    Rx(-s add) Ry(-flex) Rz(s rot), Leg Ry(knee), Foot Ry(-ankle) Rx(-s inv), ToeBase
    Ry(-toe)), world_j = world_parent local_j and rel_j = rel_parent + world_parent
    offset_j over the whole skeleton, sites at rel_joint + world_joint offset, placed at
    root + H x."""
    local = local.copy()
    for k, side in enumerate(("Left", "Right")):
        s = 1.0 - 2.0 * k
        a = q[:, k]
        local[:, JOINT_INDEX[side + "UpLeg"]] = (axis_rotation(0, -s * a[:, 0])
                                                @ axis_rotation(1, -a[:, 1])
                                                @ axis_rotation(2, s * a[:, 2]))
        local[:, JOINT_INDEX[side + "Leg"]] = axis_rotation(1, a[:, 3])
        local[:, JOINT_INDEX[side + "Foot"]] = axis_rotation(1, -a[:, 4]) @ axis_rotation(
            0, -s * a[:, 6])
        local[:, JOINT_INDEX[side + "ToeBase"]] = axis_rotation(1, -a[:, 5])
    n = q.shape[0]
    world = np.empty((n, 21, 3, 3))
    rel = np.zeros((n, 21, 3))
    world[:, 0] = local[:, 0]
    for j in range(1, 21):
        p = PARENTS[j]
        world[:, j] = world[:, p] @ local[:, j]
        rel[:, j] = rel[:, p] + world[:, p] @ UNIT_SKELETON.offsets[j]
    idx, offs = UNIT_SKELETON.site_offsets()
    sites = rel[:, idx] + np.einsum("nkab,kb->nka", world[:, idx], offs)
    place = heights[:, None, None]
    return root[:, None] + place * sites, root[:, None] + place * rel


def test_against_the_chain_in_numpy() -> None:
    c = copies(case(200, 11))
    want_sites, want_positions = numpy_chain(c[0], c[1], c[4], c[5])
    sites, positions = one_pass(*c)
    np.testing.assert_allclose(sites, want_sites, rtol=0, atol=1e-12)
    np.testing.assert_allclose(positions, want_positions, rtol=0, atol=1e-12)


def test_the_rotations_come_from_the_given_cosines_and_sines() -> None:
    """The pass takes the solve's cosines and sines as they are (it computes none): with
    those of other angles, the legs' rotations are those of the other angles."""
    c = copies(case(5, 2))
    other = c[0] * 0.5
    a, b = copies(c), copies(c)
    one_pass(a[0], *a[1:], trig=lane_trig(other))
    passes(other, *b[1:])
    assert same_bits(a[1], b[1]) and same_bits(a[3], b[3])


def test_the_solves_cosines_and_sines() -> None:
    """A corrected clip's Correction.trig: the C library's cosine and sine of each of its
    legs' angles, bit for bit (what the one pass takes instead of computing them)."""
    seen: list[correct.Correction] = []
    real = correct.correct

    def spy(*args: Any, **kwargs: Any) -> correct.Correction:
        out = real(*args, **kwargs)
        seen.append(out)
        return out

    pipeline.correct = spy  # type: ignore[attr-defined]
    try:
        walk_clip(0.5, 60, vr=Schedule.constant(1.3), constraint=4)
    finally:
        pipeline.correct = real  # type: ignore[attr-defined]
    corr = seen[0]
    assert corr.trig is not None and corr.trig.shape == (*corr.q.shape, 2)
    assert same_bits(corr.trig, python_trig(corr.q))


def test_one_thread_and_two_alike() -> None:
    """The rows split between two threads (from PARALLEL_ROWS rows) give the serial bits."""
    from freewalk import threads
    from freewalk.model.pose_kernel import PARALLEL_ROWS

    c = case(PARALLEL_ROWS + 77, 5)
    before = threads.get_threads()
    outs = []
    try:
        for count in (1, 2):
            threads.set_threads(count)
            a = copies(c)
            outs.append(a + one_pass(*a))
    finally:
        threads.set_threads(before)
    for x, y in zip(*outs, strict=True):
        assert same_bits(x, y)
