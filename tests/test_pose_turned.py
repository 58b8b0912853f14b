"""The register forms of the rotations that the pelvis and the coach legs chain
(model/pose_kernel.axis_rows, turned) and the trajectories' modulo (trajectories/kernel
.cycle_fraction), against NumPy expressions of their definitions: the same products and sums
give the same bits."""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model import pose_kernel
from freewalk.model.rotations import axis_rotation
from freewalk.model.trajectories import kernel as trajectories_kernel

Rows = tuple[tuple[float, float, float], tuple[float, float, float],
             tuple[float, float, float]]


def as_rows(m: FloatArray) -> Rows:
    a, b, c = (tuple(float(x) for x in row) for row in m)
    return (a[0], a[1], a[2]), (b[0], b[1], b[2]), (c[0], c[1], c[2])


def same_bits(a: FloatArray, b: FloatArray) -> bool:
    return bool(np.array_equal(np.asarray(a, np.float64).view(np.int64),
                               np.asarray(b, np.float64).view(np.int64)))


def test_axis_rows_are_the_axis_rotations() -> None:
    for axis in range(3):
        for angle in (0.3, -1.2, 2.9):
            c, s = math.cos(angle), math.sin(angle)
            got = np.array(pose_kernel.axis_rows(axis, c, s))
            assert same_bits(got, axis_rotation(axis, angle))


def test_turned_is_m_times_the_axis_rotation_column_by_column() -> None:
    rng = np.random.default_rng(11)
    for _ in range(20):
        m = rng.uniform(-1.0, 1.0, (3, 3))
        angle = float(rng.uniform(-math.pi, math.pi))
        c, s = math.cos(angle), math.sin(angle)
        for axis in range(3):
            u, v = (axis + 1) % 3, (axis + 2) % 3
            expected = m.copy()
            expected[:, u] = m[:, u] * c + m[:, v] * s
            expected[:, v] = m[:, v] * c - m[:, u] * s
            got = np.array(pose_kernel.turned(as_rows(m), axis, c, s))
            assert same_bits(got, expected)
            np.testing.assert_allclose(got, m @ axis_rotation(axis, angle), atol=1e-15)


def test_pelvis_into_stores_the_three_turns() -> None:
    rng = np.random.default_rng(3)
    row = rng.uniform(-20.0, 20.0, 19)
    out = np.full((3, 3), np.nan)
    ct, st = pose_kernel.pelvis_into(row, out)
    r = np.radians
    expected = (axis_rotation(2, r(row[pose_kernel.TORSION]))
                @ axis_rotation(0, r(-row[pose_kernel.LIST]))
                @ axis_rotation(1, r(-row[pose_kernel.TILT])))
    np.testing.assert_allclose(out, expected, atol=1e-15)
    tilt = math.radians(-row[pose_kernel.TILT])
    # (the lanes' cosine and sine, freewalk.model.lanes: within 4 ulp of libm's)
    assert abs(ct - math.cos(tilt)) <= 4e-16 and abs(st - math.sin(tilt)) <= 4e-16


def test_cycle_fraction_is_pythons_modulo_one() -> None:
    rng = np.random.default_rng(7)
    values = np.concatenate([
        rng.uniform(-3.0, 3.0, 2000), rng.uniform(-1e-15, 1e-15, 200),
        np.arange(-4.0, 5.0), [0.0, -0.0, 0.5, -0.5, 1.0 - 2.0**-53, -(2.0**-1074), 2.0**-1074,
                               2.0**52 + 1.0, -(2.0**53), 1e300, -1e300],
        rng.normal(0.0, 1e6, 200)])
    got = np.array([trajectories_kernel.cycle_fraction(float(x)) for x in values])
    expected = np.array([float(x) % 1.0 for x in values])
    assert same_bits(got, expected)
    assert math.isnan(trajectories_kernel.cycle_fraction(math.inf))
    assert math.isnan(trajectories_kernel.cycle_fraction(math.nan))
