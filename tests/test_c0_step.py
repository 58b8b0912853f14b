"""A crowd's uncorrected step (constraint 0): the coach legs' sines and cosines kept per
walker (model/pose_kernel.held_cos_sin, GaitCurves.trig) and the support analysis without
the times since contact and the rolls (walking/supports_kernel.unlaid_rows), against their
definitions: the cosine and sine of each angle, the coach legs of NumPy's rotations, the
same support outputs as with those arrays written."""

from __future__ import annotations

import math

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model import pose_kernel
from freewalk.model.pose import hip_adduction
from freewalk.model.rotations import axis_rotation
from freewalk.walking import pipeline, supports_kernel
from freewalk.walking.crowd import Crowd
from freewalk.walking.predict import UNIT_SKELETON


def bits(a: FloatArray) -> FloatArray:
    return np.asarray(a, np.float64).view(np.int64)


def test_held_cos_sin_keeps_the_angles_cosine_and_sine_and_computes_a_new_angles() -> None:
    held = np.full(6, np.nan)
    for i, angle in ((0, 0.31), (1, -1.7), (0, 0.31), (1, 2.2), (1, 0.0), (1, -0.0)):
        c, s = pose_kernel.held_cos_sin(held, i, angle)
        assert bits(np.array([c, s])).tolist() == bits(
            np.array([np.cos(angle), np.sin(angle)])).tolist()
        assert bits(held[[i, 2 + 2 * i, 3 + 2 * i]]).tolist() == bits(
            np.array([angle, c, s])).tolist()
    # kept values are returned as kept (no recomputation) while the angle holds
    held[4], held[5] = 9.0, 8.0
    assert pose_kernel.held_cos_sin(held, 1, -0.0) == (9.0, 8.0)
    assert math.copysign(1.0, pose_kernel.held_cos_sin(held, 1, 0.0)[1]) == 1.0


def coach_q(row: FloatArray, adduction: float, opening: float, turn: FloatArray
            ) -> FloatArray:
    """The coach legs of one trajectory row in NumPy: the thigh Ry(-tilt) Rx(-s add)
    Ry(-flexion) Rz(s Op + turn) relative to the pelvis Rz(torsion) Rx(-list) Ry(-tilt),
    split as Rx(a) Ry(b) Rz(c)."""
    r = np.radians
    pelvis = (axis_rotation(2, r(row[pose_kernel.TORSION]))
              @ axis_rotation(0, r(-row[pose_kernel.LIST]))
              @ axis_rotation(1, r(-row[pose_kernel.TILT])))
    q = np.zeros((2, 7))
    for k, s in enumerate((1.0, -1.0)):
        thigh = (axis_rotation(1, r(-row[pose_kernel.TILT]))
                 @ axis_rotation(0, -s * r(adduction))
                 @ axis_rotation(1, r(-row[pose_kernel.HIP + k]))
                 @ axis_rotation(2, s * r(opening) + turn[k]))
        m = pelvis.T @ thigh
        q[k, 0] = -s * math.atan2(-m[1, 2], m[2, 2])
        q[k, 1] = -math.asin(min(max(m[0, 2], -1.0), 1.0))
        q[k, 2] = s * math.atan2(-m[0, 1], m[0, 0])
        for i, column in ((3, pose_kernel.KNEE), (4, pose_kernel.ANKLE),
                          (5, pose_kernel.TOE)):
            q[k, i] = r(row[column + k])
    return q


@pytest.mark.parametrize("turn", [(0.0, 0.0), (0.12, -0.05), (-0.0, 0.0), (0.2, -0.2)])
def test_coach_legs_with_kept_sines_are_numpys_rotations_and_the_same_kept_or_not(
        turn: tuple[float, float]) -> None:
    rng = np.random.default_rng(5)
    yaw = np.array(turn)
    held = np.full(6, np.nan)
    for opening in (7.5, 0.0, -0.0, -4.0):
        for adduction in (2.5, 0.0):
            row = rng.uniform(-25.0, 25.0, 19)
            mats = np.empty((2, 3, 3))
            q, again = np.empty((2, 7)), np.empty((2, 7))
            pose_kernel.coach_row(row, adduction, opening, yaw, q, mats[0], mats[1], held)
            # the same row, nothing kept: the same bits
            pose_kernel.coach_row(row, adduction, opening, yaw, again, mats[0], mats[1],
                                  np.full(6, np.nan))
            assert np.array_equal(bits(q), bits(again))
            np.testing.assert_allclose(q, coach_q(row, adduction, opening, yaw), atol=1e-13)
            assert bits(held[:2]).tolist() == bits(
                np.array([math.radians(-adduction), math.radians(opening) + yaw[0]])).tolist()


@pytest.mark.parametrize("through_step0", [True, False])
def test_a_crowd_keeps_each_walkers_adduction_and_opening_cosines_and_sines(
        through_step0: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    if not through_step0:  # the stages one by one (a crowd of STEP0_ROWS or more)
        monkeypatch.setattr(pipeline, "STEP0_ROWS", 0)
    n = 7
    crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=0)
    crowd.step(1 / 60)
    curves = crowd.state.curves
    assert curves is not None
    gait, adapt = crowd.state.gait, crowd.state.adapt
    add = np.radians(-hip_adduction(UNIT_SKELETON, np.asarray(gait.lcr_width), adapt.sway))
    yaw = np.radians(np.asarray(gait.foot_angle)) + 0.0
    expected = np.stack([add, yaw, np.cos(add), np.sin(add), np.cos(yaw), np.sin(yaw)], -1)
    np.testing.assert_array_equal(bits(curves.trig), bits(expected))


def test_unlaid_rows_without_rolls_gives_the_same_supports() -> None:
    rng = np.random.default_rng(2)
    feet = 40
    sites = rng.uniform(-0.05, 0.08, (feet, 4, 3))
    level = np.zeros(feet // 2)
    in_support = rng.random(feet) < 0.6
    carried = rng.random(feet) < 0.5
    anchors0 = np.full((feet, 4, 3), np.nan)
    heading0 = np.full(feet, np.nan)
    start_time0 = rng.uniform(0.0, 1.0, feet)
    world = rng.uniform(-1.0, 1.0, (feet // 2, 21, 3, 3))
    outs = []
    for rolls in (True, False):
        contact, support = np.empty(feet, np.bool_), np.empty(feet, np.intp)
        anchors, headings = np.full((feet, 4, 3), 7.0), np.full(feet, 7.0)
        start_time = np.empty(feet)
        since, roll = (np.empty(feet), np.empty(feet)) if rolls else (np.empty(0),
                                                                        np.empty(0))
        wrote = supports_kernel.unlaid_rows(
            sites, True, level, np.zeros((1, 4)), in_support, False, 0.02, carried,
            anchors0, heading0, start_time0, np.array([1.5]), world, 15, 19, 0.1, contact,
            anchors, headings, since, roll, support, start_time)
        outs.append((wrote, contact, support, anchors, headings, start_time))
    (w0, *a), (w1, *b) = outs
    assert w0 == w1
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(bits(np.asarray(x, np.float64)), bits(np.asarray(y, np.float64)))
    # the supports' rule itself: in contact where in support and a point within lift (or
    # carried and still in support); 1.5 s the start time where a contact began
    began = outs[0][1] & ~carried
    assert np.array_equal(outs[0][1], in_support & (carried | (
        (level[np.arange(feet) // 2, None] - sites[:, :, 2]) > -0.02).any(-1)))
    assert np.array_equal(outs[0][5][began], np.full(int(began.sum()), 1.5))
