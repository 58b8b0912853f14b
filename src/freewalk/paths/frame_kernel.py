"""Compiled (numba) rows of the path's frame (5.1 D) for the paths whose frame is a closed
form, :class:`~freewalk.paths.geometry.LinePath` and
:class:`~freewalk.paths.geometry.CirclePath` (a spline path stays with its sampled cursor in
NumPy), and of a point given in that frame placed in the world.

Layouts (float64, C-contiguous; N rows): arc lengths ``s`` (N,); positions ``position``
(N, 3); ``heading`` (N, 3, 3) whose columns are the frame's forward, left and up vectors
(the rotation from the path's frame to the world); offsets ``offset`` (N, 3) in the path's
frame.
"""

from __future__ import annotations

import math

from freewalk.checks import FloatArray
from freewalk.compiled import jit

LINE, CIRCLE = 0, 1
"""The kinds of path these rows know."""


@jit
def line_row(s: float, position: FloatArray, heading: FloatArray) -> None:
    """The straight path along +x: the point (s, 0, 0), the world frame."""
    for a in range(3):
        position[a] = 0.0
        for b in range(3):
            heading[a, b] = 1.0 if a == b else 0.0
    position[0] = s


@jit
def circle_row(radius: float, length: float, s: float, position: FloatArray,
               heading: FloatArray) -> None:
    """The horizontal circle of ``radius`` (``length`` its circumference) from the origin
    along +x, turning left: with theta = (s mod length) / radius, the point
    (R sin theta, R (1 - cos theta), 0), forward (cos theta, sin theta, 0), left
    (-sin theta, cos theta, 0), up +z."""
    theta = (s % length) / radius
    c, sn = math.cos(theta), math.sin(theta)
    position[0] = radius * sn
    position[1] = radius * (1.0 - c)
    position[2] = 0.0
    heading[0, 0], heading[1, 0], heading[2, 0] = c, sn, 0.0
    heading[0, 1], heading[1, 1], heading[2, 1] = -sn, c, 0.0
    heading[0, 2], heading[1, 2], heading[2, 2] = 0.0, 0.0, 1.0


@jit
def frame_rows(kind: int, radius: float, length: float, s: FloatArray, position: FloatArray,
               heading: FloatArray) -> None:
    """The frame of every row on a path of ``kind`` (:data:`LINE`; :data:`CIRCLE` of
    ``radius`` and circumference ``length``)."""
    for r in range(s.shape[0]):
        if kind == LINE:
            line_row(s[r], position[r], heading[r])
        else:
            circle_row(radius, length, s[r], position[r], heading[r])


@jit
def place_in_frame(position: FloatArray, heading: FloatArray, offset: FloatArray,
                   out: FloatArray) -> None:
    """``out`` (3,) = position + heading @ offset: a point given in the path's frame, in the
    world."""
    for a in range(3):
        out[a] = position[a] + (heading[a, 0] * offset[0] + heading[a, 1] * offset[1]
                                + heading[a, 2] * offset[2])
