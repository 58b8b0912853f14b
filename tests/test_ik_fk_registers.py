"""The legs' forward kinematics with its rotations held in registers (freewalk.walking.ik_kernel:
each joint's rotation a 9-tuple, not a scratch array), checked against NumPy: each turn is
r @ R_axis(angle) (freewalk.model.rotations.axis_rotation), a joint placed from its parent is
origin + r @ (h offset), and the row's cosines and sines are those of its angles as the
rotations take them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking import ik_kernel
from freewalk.walking.correct import LEG_GEOMETRY

TURNS = (ik_kernel._turn_x, ik_kernel._turn_y, ik_kernel._turn_z)


def _rotation(rng: np.random.Generator) -> FloatArray:
    """A random rotation matrix (3, 3)."""
    angles = rng.uniform(-np.pi, np.pi, 3)
    return axis_rotation(2, angles[0]) @ axis_rotation(1, angles[1]) @ axis_rotation(
        0, angles[2])


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_a_turn_is_the_product_with_the_axis_rotation(axis: int) -> None:
    rng = np.random.default_rng(axis)
    for _ in range(20):
        r = _rotation(rng)
        angle = float(rng.uniform(-np.pi, np.pi))
        got = TURNS[axis](ik_kernel._rows(r), np.cos(angle), np.sin(angle))
        np.testing.assert_allclose(np.reshape(got, (3, 3)), r @ axis_rotation(axis, angle),
                                   rtol=0.0, atol=1e-15)


def test_a_placed_joint_is_its_parent_plus_the_turned_offset() -> None:
    rng = np.random.default_rng(7)
    r, origin, offset = _rotation(rng), rng.normal(size=3), rng.normal(size=3)
    got = ik_kernel._place((origin[0], origin[1], origin[2]), ik_kernel._rows(r), offset, 1.7)
    np.testing.assert_allclose(got, origin + r @ (1.7 * offset), rtol=0.0, atol=1e-15)


def test_the_rows_trig_is_that_of_its_angles() -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(-0.8, 0.8, (2, ik_kernel.N_Q))
    trig = np.empty((2, ik_kernel.N_Q, 2))
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, ik_kernel.N_Q, 3)), np.empty((2, ik_kernel.N_Q, 3))
    ik_kernel.fk_row(LEG_GEOMETRY.packed, np.array([0.0, 0.0, 0.9]), _rotation(rng), q, 1.75,
                     sites, frames, axes, pivots, trig)
    sign = np.array([1.0, -1.0])[:, None]
    # as the rotations take them: -s add, -flex, s rot, knee, -ankle, -toe, -s inversion
    taken = np.stack([-sign[:, 0] * q[:, 0], -q[:, 1], sign[:, 0] * q[:, 2], q[:, 3],
                      -q[:, 4], -q[:, 5], -sign[:, 0] * q[:, 6]], -1)
    # the C library's, as the kernel calls it (NumPy's own may differ in the last bit)
    np.testing.assert_array_equal(trig[..., 0], np.vectorize(math.cos)(taken))
    np.testing.assert_array_equal(trig[..., 1], np.vectorize(math.sin)(taken))
