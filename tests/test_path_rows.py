"""The compiled rows of the path's frame (paths/frame_kernel.py) and of the root placed in it
(model/fused_kernel.root_rows), against the circle's geometry and hand-worked placements."""

from __future__ import annotations

import math

import numpy as np

from freewalk.model import fused_kernel
from freewalk.model.trajectories import COLUMNS
from freewalk.paths import Path


def test_circle_frame_is_the_circle_walked_at_unit_speed() -> None:
    r = 3.7
    s = np.linspace(-20.0, 60.0, 801)
    frame, heading = Path.circle(r).oriented(s)
    centre = np.array([0.0, r, 0.0])
    # on the circle, starting at the origin along +x, turning left (the centre at +y)
    np.testing.assert_allclose(np.linalg.norm(frame.position - centre, axis=-1), r, atol=1e-12)
    np.testing.assert_allclose(Path.circle(r).oriented(0.0)[0].position, 0.0, atol=1e-15)
    # consecutive points a chord 2 R sin(ds / 2R) apart: unit speed along the arc
    ds = s[1] - s[0]
    chord = np.linalg.norm(np.diff(frame.position, axis=0), axis=-1)
    np.testing.assert_allclose(chord, 2 * r * math.sin(ds / (2 * r)), rtol=1e-9)
    # forward is the unit tangent (the finite difference's direction), left points at the
    # centre, up is +z; the heading's columns are those vectors: a rotation
    tangent = np.diff(frame.position, axis=0)
    tangent /= np.linalg.norm(tangent, axis=-1, keepdims=True)
    mid = 0.5 * (frame.forward[1:] + frame.forward[:-1])
    mid /= np.linalg.norm(mid, axis=-1, keepdims=True)
    np.testing.assert_allclose(mid, tangent, atol=1e-9)
    to_centre = (centre - frame.position) / r
    np.testing.assert_allclose(frame.left, to_centre, atol=1e-12)
    np.testing.assert_allclose(frame.up, np.broadcast_to([0.0, 0.0, 1.0], frame.up.shape))
    np.testing.assert_allclose(np.einsum("...ji,...jk->...ik", heading, heading),
                               np.broadcast_to(np.eye(3), heading.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(heading), 1.0, atol=1e-12)
    # a closed path: a lap further is the same frame
    lap = Path.circle(r).oriented(s + 2 * math.pi * r)[0]
    np.testing.assert_allclose(lap.position, frame.position, atol=1e-9)


def test_line_frame_is_the_world_frame_along_x() -> None:
    frame, heading = Path.line().oriented(np.array([[-1.5, 0.0], [2.0, 7.25]]))
    np.testing.assert_array_equal(frame.position[..., 0], [[-1.5, 0.0], [2.0, 7.25]])
    np.testing.assert_array_equal(frame.position[..., 1:], 0.0)
    np.testing.assert_array_equal(heading, np.broadcast_to(np.eye(3), (2, 2, 3, 3)))


def test_root_placed_in_the_path_frame_by_hand() -> None:
    # a body of H = 2 m with translations forward 0.1, lateral -0.05, vertical 0.02 leg
    # lengths (tj = 0.5), TcP 0.4, lane 1 m, on a path turned 90 deg left at (3, 4, 0)
    traj = np.zeros((2, 19))
    traj[:, COLUMNS["forward"]] = 0.1
    traj[:, COLUMNS["lateral"]] = -0.05
    traj[:, COLUMNS["vertical"]] = 0.02
    h, tj, tcp, lane = np.full(2, 2.0), 0.5, np.full(2, 0.4), np.full(2, 1.0)
    position = np.tile([3.0, 4.0, 0.0], (2, 1))
    heading = np.tile(np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), (2, 1, 1))
    out = np.empty((2, 3))
    for private, up in ((False, 2.0 * (0.4 + 0.01)), (True, 2.0 * 0.01)):
        fused_kernel.root_rows(traj, h, tj, tcp, lane, private, position, heading, out)
        forward, left = 2.0 * 0.05, 2.0 * -0.025 + 1.0  # metres along the path and to its left
        # forward is the world +y here, left the world -x
        np.testing.assert_allclose(out, np.tile([3.0 - left, 4.0 + forward, up], (2, 1)),
                                   atol=1e-15)
