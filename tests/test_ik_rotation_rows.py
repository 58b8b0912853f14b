"""The legs' kernels read the pelvis rotations where a pose keeps them (issue 12): a pose's
``local[..., 0, :, :]`` (rows 21 matrices apart) is passed as a strided view, not copied
(walking/ik._rotation_rows), and the legs' forward kinematics and the frames' solve give the
same bits from it as from a C-contiguous copy of the same matrices."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import freewalk.walking.correct as correct_module
from freewalk.walking import ik
from freewalk.walking.clip import walk_clip
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.schedule import Schedule


@pytest.fixture(scope="module")
def solve_args() -> tuple[tuple[Any, ...], dict[str, Any]]:
    """The arguments of the solve of a real clip's chunk (C3, VR 1.6, 1 s)."""
    seen: list[tuple[tuple[Any, ...], dict[str, Any]]] = []
    real = correct_module.solve_packed_frames  # type: ignore[attr-defined]

    def spy(*args: Any, **kwargs: Any) -> Any:
        seen.append((args, kwargs))
        return real(*args, **kwargs)

    correct_module.solve_packed_frames = spy  # type: ignore[attr-defined]
    try:
        walk_clip(1.0, 60, vr=Schedule.constant(1.6), constraint=3)
    finally:
        correct_module.solve_packed_frames = real  # type: ignore[attr-defined]
    return seen[0]


def test_a_poses_pelvis_is_read_in_place(solve_args: tuple[tuple[Any, ...], dict[str, Any]]
                                         ) -> None:
    root_rot = solve_args[0][2]
    assert not root_rot.flags.c_contiguous  # (the pose's local[..., 0, :, :])
    rows = ik._rotation_rows(root_rot, root_rot.shape[:-2])
    assert rows.shape == (root_rot.shape[0], 3, 3)
    assert np.shares_memory(rows, root_rot) and np.array_equal(rows, root_rot)
    # a broadcast (read-only) rotation and a non-contiguous matrix are copied, C-contiguous
    one = np.broadcast_to(np.eye(3), (5, 3, 3))
    for a in (one, np.eye(3)[None].repeat(5, 0).transpose(0, 2, 1)):
        got = ik._rotation_rows(a, (5,))
        assert got.flags.c_contiguous and not np.shares_memory(got, a)
        assert np.array_equal(got, a)


def test_same_bits_as_from_a_copy(solve_args: tuple[tuple[Any, ...], dict[str, Any]]) -> None:
    args, kwargs = solve_args
    root, root_rot, h, q_coach = args[1], args[2], args[3], args[4]
    copy = np.ascontiguousarray(root_rot)
    strided = ik.leg_fk(LEG_GEOMETRY, root, root_rot, q_coach, h)
    dense = ik.leg_fk(LEG_GEOMETRY, root, copy, q_coach, h)
    for f in ("sites", "foot_x", "toe_x", "foot_y", "axes", "pivots"):
        assert np.array_equal(getattr(strided, f), getattr(dense, f))
    q, miss = ik.solve_packed_frames(*args, **kwargs)
    dense_args = list(args)
    dense_args[2] = copy
    q_copy, miss_copy = ik.solve_packed_frames(*dense_args, **kwargs)
    assert np.array_equal(q, q_copy) and np.array_equal(miss, miss_copy, equal_nan=True)
    assert not np.array_equal(q, q_coach)  # (the solve moved the legs)
