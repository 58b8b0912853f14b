"""Tests of freewalk.paths: cardinal-spline paths, adaptive sampling, arc length (paper 5.1 D).

Expectations come from independent computations: a cardinal spline written in its textbook
matrix form, dense sampling of it, the analytic circle, and hand-derived special cases.
"""

from __future__ import annotations

import json
import math
import pathlib
from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.errors import FreewalkError, PathError
from freewalk.paths import (
    DEFAULT_TOLERANCE,
    Path,
    PathCursor,
    PathFrame,
    SplinePath,
    parse_path,
)

# -- an independent reference: the cardinal spline in matrix form ------------------------------


def cardinal_matrix(tension: float) -> FloatArray:
    """Cardinal basis with s = (1 - c) / 2: C(t) = [t^3 t^2 t 1] M [P-1 P0 P1 P2]."""
    s = (1.0 - tension) / 2.0
    return np.array(
        [
            [-s, 2 - s, s - 2, s],
            [2 * s, s - 3, 3 - 2 * s, -s],
            [-s, 0, s, 0],
            [0, 1, 0, 0],
        ]
    )


def reference_curve(
    points: ArrayLike, tension: float = 0.0, closed: bool = False, per_piece: int = 400
) -> FloatArray:
    """Dense samples of the uniform cardinal spline, (pieces * per_piece + 1, 3)."""
    p = np.asarray(points, dtype=float)
    if p.shape[1] == 2:
        p = np.c_[p, np.zeros(len(p))]
    if closed:
        ext = np.vstack([p[-1], p, p[0], p[1]])
        n_pieces = len(p)
    else:
        ext = np.vstack([2 * p[0] - p[1], p, 2 * p[-1] - p[-2]])
        n_pieces = len(p) - 1
    m = cardinal_matrix(tension)
    t = np.linspace(0.0, 1.0, per_piece, endpoint=False)
    basis = np.c_[t**3, t**2, t, np.ones_like(t)] @ m  # (per_piece, 4)
    out = [basis @ ext[i : i + 4] for i in range(n_pieces)]
    last = np.ones(4) @ m @ ext[n_pieces - 1 : n_pieces + 3]  # t = 1 on the last piece
    return np.vstack([*out, last])


def distance_to_polyline(q: FloatArray, poly: FloatArray) -> FloatArray:
    """Distance of each point q (K, 3) to the polyline poly (M, 3)."""
    a, b = poly[:-1], poly[1:]
    ab = b - a
    t = np.einsum("kmj,mj->km", q[:, None, :] - a[None], ab) / np.sum(ab * ab, axis=1)
    t = np.clip(t, 0.0, 1.0)
    nearest = a[None] + t[..., None] * ab[None]
    return np.asarray(np.min(np.linalg.norm(q[:, None, :] - nearest, axis=2), axis=1))


WIGGLY = np.array([[0.0, 0.0], [2.0, 0.0], [3.0, 1.0], [3.0, 3.0], [1.0, 3.5], [0.5, 2.0]])


# -- the spline and its sampling ---------------------------------------------------------------


def test_polyline_passes_through_control_points() -> None:
    path = Path.from_points(WIGGLY)
    for i, p in enumerate(WIGGLY):
        (j,) = np.flatnonzero(path.params == i)
        np.testing.assert_array_equal(path.vertices[j], [p[0], p[1], 0.0])
        np.testing.assert_allclose(path.position(path.arc[j]), [p[0], p[1], 0.0], atol=1e-12)
    assert path.params[0] == 0 and path.params[-1] == len(WIGGLY) - 1
    assert path.arc[0] == 0 and path.arc[-1] == pytest.approx(path.length)
    assert np.all(np.diff(path.arc) > 0) and np.all(np.diff(path.params) > 0)


def test_spline_matches_the_textbook_cardinal_spline() -> None:
    for tension in (0.0, 0.3, 0.8):
        path = Path.from_points(WIGGLY, tension=tension)
        ref = reference_curve(WIGGLY, tension, per_piece=50)
        u = np.linspace(0.0, len(WIGGLY) - 1, len(ref))
        np.testing.assert_allclose(path.evaluate(u)[0], ref, atol=1e-12)


@pytest.mark.parametrize("tolerance", [1e-3, 1e-2])
@pytest.mark.parametrize("closed", [False, True])
def test_chord_deviation_below_tolerance(tolerance: float, closed: bool) -> None:
    path = Path.from_points(WIGGLY, closed=closed, tolerance=tolerance)
    dense = reference_curve(WIGGLY, closed=closed, per_piece=400)
    dev = distance_to_polyline(dense, path.vertices)
    assert dev.max() <= tolerance
    assert dev.max() > tolerance / 20  # the tolerance is used, not wildly over-sampled
    # every vertex lies on the curve
    assert distance_to_polyline(path.vertices, dense).max() < 1e-4 * tolerance + 1e-5


def test_coarser_tolerance_gives_fewer_vertices() -> None:
    counts = [len(Path.from_points(WIGGLY, tolerance=t).vertices) for t in (1e-4, 1e-3, 1e-2)]
    assert counts[0] > counts[1] > counts[2]
    # a deviation ~ w^2 per segment: 10x tolerance is about sqrt(10)x fewer segments
    assert 2.0 < counts[0] / counts[1] < 5.0


def test_arc_length_equals_dense_arc_length() -> None:
    path = Path.from_points(WIGGLY)
    dense = reference_curve(WIGGLY, per_piece=20000)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    assert path.length == pytest.approx(cum[-1], rel=1e-8)
    # the point at arc length s is where the dense curve has covered s
    s = np.linspace(0.0, path.length, 37)
    expected = np.stack([np.interp(s, cum, dense[:, k]) for k in range(3)], axis=-1)
    np.testing.assert_allclose(path.position(s), expected, atol=DEFAULT_TOLERANCE)


def test_arc_length_of_a_spline_through_a_circle_approaches_2_pi_r() -> None:
    radius = 2.0
    errors = []
    for n in (8, 16, 32, 64):
        ang = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        path = Path.from_points(radius * np.c_[np.cos(ang), np.sin(ang)], closed=True)
        errors.append(abs(path.length / (2 * np.pi * radius) - 1.0))
    assert all(e1 > e2 for e1, e2 in zip(errors, errors[1:], strict=False))
    assert errors[0] < 1e-2 and errors[-1] < 1e-5


def test_tension_changes_the_curve() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    loose = Path.from_points(pts, tension=0.0)
    tight = Path.from_points(pts, tension=0.5)
    # Hermite midpoint, derived by hand: C(1/2) = (P1 + P2)/2 + (m1 - m2)/8 with the cardinal
    # tangents m_i = (1 - c)(P_i+1 - P_i-1)/2: m1 = (1-c)(1, 1)/2, m2 = (1-c)(-1, 1)/2.
    for path, c in ((loose, 0.0), (tight, 0.5)):
        m1 = (1 - c) * np.array([1.0, 1.0, 0.0]) / 2
        m2 = (1 - c) * np.array([-1.0, 1.0, 0.0]) / 2
        expected = np.array([1.0, 0.5, 0.0]) + (m1 - m2) / 8
        np.testing.assert_allclose(path.evaluate(1.5)[0], expected, atol=1e-12)
    # a tighter spline stays closer to its control polygon, and is shorter
    poly = np.c_[pts, np.zeros(4)]
    assert (
        distance_to_polyline(tight.vertices, poly).max()
        < distance_to_polyline(loose.vertices, poly).max()
    )
    assert tight.length < loose.length


def test_adaptive_sampling_refines_where_the_curve_bends() -> None:
    # a long straight stretch (pieces 0-2), then a hairpin of radius ~0.2 m
    pts = np.array(
        [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.2, 0.2], [3.0, 0.4], [2.0, 0.4]]
    )
    path = Path.from_points(pts)
    seg_piece = np.floor(path.params[:-1]).astype(int)
    seg_len = np.diff(path.arc)
    straight = seg_piece <= 1  # pieces 0 and 1 are exactly straight and uniform
    bend = (seg_piece == 3) | (seg_piece == 4)
    assert np.sum(straight) == 2  # one segment per straight piece
    assert np.sum(bend) > 10
    density_straight = np.sum(straight) / seg_len[straight].sum()
    density_bend = np.sum(bend) / seg_len[bend].sum()
    assert density_bend > 10 * density_straight


def test_straight_spline_has_a_constant_frame() -> None:
    direction = np.array([3.0, 4.0, 0.0]) / 5.0
    start = np.array([1.0, -2.0, 0.5])
    pts = start + np.outer([0.0, 1.0, 2.0, 3.0], direction)
    path = Path.from_points(pts)
    assert path.length == pytest.approx(3.0, rel=1e-12)
    assert len(path.vertices) == 4
    s = np.linspace(-1.0, 4.0, 51)  # including beyond both ends
    frame = path.frame(s)
    np.testing.assert_allclose(frame.position, start + s[:, None] * direction, atol=1e-12)
    np.testing.assert_allclose(frame.forward, np.broadcast_to(direction, (51, 3)), atol=1e-12)
    np.testing.assert_allclose(frame.up, np.broadcast_to([0, 0, 1.0], (51, 3)), atol=1e-12)
    np.testing.assert_allclose(frame.left, np.broadcast_to([-0.8, 0.6, 0], (51, 3)), atol=1e-12)
    np.testing.assert_allclose(frame.heading, math.atan2(4, 3), atol=1e-12)


def test_uneven_collinear_points_cusp_is_refused_and_centripetal_is_straight() -> None:
    pts = [[0.0, 0.0], [1.0, 0.0], [10.0, 0.0]]
    # uniform Catmull-Rom: x(t) = 4t^3 - 4t^2 + t on piece 0, which turns back at t = 1/6
    with pytest.raises(PathError, match=r"cusp.*piece 0, between control points 0 and 1"):
        Path.from_points(pts)
    path = Path.from_points(pts, alpha=0.5)
    s = np.linspace(0.0, 10.0, 41)
    frame = path.frame(s)
    np.testing.assert_allclose(frame.forward, np.broadcast_to([1.0, 0, 0], (41, 3)), atol=1e-12)
    np.testing.assert_allclose(frame.position[:, 0], s, atol=DEFAULT_TOLERANCE)
    # the curve goes back on itself (P0 -> P1 -> P0): the tangent vanishes at P1
    with pytest.raises(PathError, match="cusp"):
        Path.from_points([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])


def test_ends_continue_straight_along_the_end_tangents() -> None:
    path = Path.from_points(WIGGLY)
    start, end = path.frame(0.0), path.frame(path.length)
    np.testing.assert_allclose(end.position, [0.5, 2.0, 0.0], atol=1e-12)
    # open-end tangents: (1 - c)(P_N-1 - P_N-2) and (1 - c)(P_1 - P_0)
    np.testing.assert_allclose(end.forward, np.array([-0.5, -1.5, 0]) / math.sqrt(2.5))
    np.testing.assert_allclose(start.forward, [1.0, 0.0, 0.0])
    beyond = path.frame([path.length + 2.5, -1.5])
    np.testing.assert_allclose(beyond.position[0], end.position + 2.5 * end.forward)
    np.testing.assert_allclose(beyond.position[1], start.position - 1.5 * start.forward)
    np.testing.assert_allclose(beyond.forward[0], end.forward)
    np.testing.assert_allclose(beyond.left[1], start.left)


def test_closed_spline_wraps() -> None:
    path = Path.from_points(WIGGLY, closed=True)
    assert path.closed and path.params[-1] == len(WIGGLY)
    np.testing.assert_array_equal(path.vertices[-1], path.vertices[0])
    s = np.linspace(0.0, path.length, 13)[:-1]
    a = path.frame(s)
    for shift in (path.length, -2 * path.length):
        b = path.frame(s + shift)
        np.testing.assert_allclose(b.position, a.position, atol=1e-9)
        np.testing.assert_allclose(b.forward, a.forward, atol=1e-9)
    wrapped = path.wrap(s + 3 * path.length)
    assert np.all((wrapped >= 0) & (wrapped < path.length))
    gap = np.abs(wrapped - s)
    np.testing.assert_allclose(np.minimum(gap, path.length - gap), 0.0, atol=1e-9)
    # the tangent is continuous across the seam
    np.testing.assert_allclose(path.frame(-1e-9).forward, path.frame(1e-9).forward, atol=1e-6)
    # a repeated closing point is dropped
    again = Path.from_points(np.vstack([WIGGLY, WIGGLY[:1]]), closed=True)
    assert again.length == pytest.approx(path.length, rel=1e-12)


def test_frame_is_orthonormal_right_handed_and_follows_the_tangent_in_3d() -> None:
    ang = np.linspace(0.0, 3 * np.pi, 14)
    helix = np.c_[np.cos(ang), np.sin(ang), 0.3 * ang]
    path = Path.from_points(helix)
    s = np.linspace(0.0, path.length, 200)
    f = path.frame(s)
    basis = np.stack([f.forward, f.left, f.up], axis=-1)  # columns
    np.testing.assert_allclose(
        np.einsum("nji,njk->nik", basis, basis),
        np.broadcast_to(np.eye(3), (200, 3, 3)),
        atol=1e-12,
    )
    np.testing.assert_allclose(np.linalg.det(basis), 1.0, atol=1e-12)
    np.testing.assert_allclose(f.left, np.cross(f.up, f.forward), atol=1e-12)
    # forward is the direction of motion: finite differences of the position
    ds = 1e-6
    fd = (path.position(s[1:-1] + ds) - path.position(s[1:-1] - ds)) / (2 * ds)
    np.testing.assert_allclose(fd / np.linalg.norm(fd, axis=1)[:, None], f.forward[1:-1], atol=1e-4)
    np.testing.assert_allclose(np.linalg.norm(fd, axis=1), 1.0, atol=1e-4)  # unit speed in s
    # the heading uses the horizontal component of the tangent
    np.testing.assert_allclose(f.heading, np.arctan2(f.forward[:, 1], f.forward[:, 0]))
    # on the rising helix, up is +z tilted back so as to be normal to the tangent
    assert np.all(f.forward[:, 2] > 0) and np.all(f.up[:, 2] > 0.9)
    np.testing.assert_allclose(np.sum(f.up * f.forward, axis=1), 0.0, atol=1e-12)


def test_up_vectors_are_interpolated_and_reorthogonalised() -> None:
    bank = math.radians(30.0)
    tilted = [0.0, -math.sin(bank), math.cos(bank)]  # banked 30 deg, rolling right
    path = Path.from_points([[0.0, 0.0], [4.0, 0.0]], up=[[0.0, 0.0, 1.0], tilted])
    # straight uniform piece: u = s / 4; up = normalise((1 - u) z + u tilted)
    for u in (0.0, 0.25, 0.5, 1.0):
        f = path.frame(4.0 * u)
        roll = math.atan2(u * math.sin(bank), 1 - u + u * math.cos(bank))
        np.testing.assert_allclose(f.up, [0.0, -math.sin(roll), math.cos(roll)], atol=1e-12)
        np.testing.assert_allclose(f.left, [0.0, math.cos(roll), math.sin(roll)], atol=1e-12)
    assert math.degrees(math.atan2(-path.frame(2.0).up[1], path.frame(2.0).up[2])) == (
        pytest.approx(15.0)
    )
    # an up vector not normal to the path is re-orthogonalised; its length does not matter
    leaning = Path.from_points([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], up=[5.0, 0.0, 5.0])
    np.testing.assert_allclose(leaning.frame([0.2, 0.7]).up, [[0, 0, 1.0], [0, 0, 1.0]])
    # on a ramp, the default up is +z tilted back, normal to the 45-degree tangent
    ramp = Path.from_points([[0.0, 0.0, 0.0], [1.0, 0.0, 1.0]])
    f = ramp.frame(0.5)
    np.testing.assert_allclose(f.forward, np.array([1.0, 0.0, 1.0]) / math.sqrt(2))
    np.testing.assert_allclose(f.up, np.array([-1.0, 0.0, 1.0]) / math.sqrt(2))
    np.testing.assert_allclose(f.left, [0.0, 1.0, 0.0], atol=1e-15)
    assert f.heading == pytest.approx(0.0)


def test_frame_is_vectorized_over_any_shape() -> None:
    path = Path.from_points(WIGGLY)
    s = np.linspace(-1.0, path.length + 1.0, 24).reshape(2, 3, 4)
    f = path.frame(s)
    for arr in f:
        assert arr.shape == (2, 3, 4, 3)
    flat = path.frame(s.ravel())
    np.testing.assert_array_equal(f.position.reshape(-1, 3), flat.position)
    scalar = path.frame(1.0)
    assert scalar.position.shape == (3,) and scalar.heading.shape == ()
    for p in (Path.line(), Path.circle(2.0)):
        assert p.frame(s).up.shape == (2, 3, 4, 3)


# -- the incremental cursor ---------------------------------------------------------------------


@pytest.mark.parametrize("closed", [False, True])
def test_cursor_gives_the_same_result_as_the_direct_lookup(closed: bool) -> None:
    path = Path.from_points(WIGGLY, closed=closed)
    rng = np.random.default_rng(1)
    n = 50
    s = rng.uniform(-0.5, 1.0, n)
    cursor = path.cursor()
    assert isinstance(cursor, PathCursor) and cursor.segments is None
    for step in range(200):
        if step == 120:
            s = s + rng.uniform(-3.0, 3.0, n)  # jumps, some backwards
        s = s + rng.uniform(0.0, 0.08, n)  # advancing walkers at various speeds
        got, want = cursor.frame(s), path.frame(s)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)
    assert cursor.segments is not None and cursor.segments.shape == (n,)
    # the stored segments are those of the last lookup
    k = (
        np.searchsorted(
            path.arc, path.wrap(s) if closed else np.clip(s, 0, path.length), side="right"
        )
        - 1
    )
    np.testing.assert_array_equal(cursor.segments, np.clip(k, 0, len(path.arc) - 2))
    # a new shape restarts from a direct lookup
    np.testing.assert_array_equal(cursor.frame(s[:7]).position, path.frame(s[:7]).position)
    cursor.reset()
    assert cursor.segments is None


def test_cursor_on_exact_paths() -> None:
    for path in (Path.line(), Path.circle(1.5)):
        s = np.array([0.0, 1.0, 20.0])
        np.testing.assert_array_equal(path.cursor().frame(s).position, path.frame(s).position)



def test_cursor_on_a_path_defined_outside_the_package() -> None:
    """A Path subclass written by a user works with a cursor through the base class alone."""

    class Diagonal(Path):
        """The line y = x from the origin: an exact path with no segments."""

        @property
        def length(self) -> float:
            return math.inf

        @property
        def closed(self) -> bool:
            return False

        def frame(self, s: ArrayLike) -> PathFrame:
            arr = np.asarray(s, dtype=np.float64)
            fwd = np.broadcast_to(np.array([1.0, 1.0, 0.0]) / math.sqrt(2.0), (*arr.shape, 3))
            up = np.broadcast_to(np.array([0.0, 0.0, 1.0]), (*arr.shape, 3))
            return PathFrame(arr[..., None] * fwd, fwd, np.cross(up, fwd), up)

    path = Diagonal()
    cursor = path.cursor()
    s = np.array([0.0, 1.0, 2.0])
    for _ in range(3):
        s = s + 0.5
        got = cursor.frame(s)
        np.testing.assert_allclose(got.position[:, 0], s / math.sqrt(2.0))
        np.testing.assert_allclose(got.heading, math.pi / 4)
    assert cursor.segments is None  # an exact path keeps no polyline segments


@pytest.mark.parametrize("tension", [0.9, 0.99])
@pytest.mark.parametrize("tolerance", [1e-3, 0.1])
def test_arc_length_map_never_runs_backwards_at_high_tension(
    tension: float, tolerance: float
) -> None:
    """Near the control points of a tense spline |C'| is small; the cubic map from arc
    length to spline parameter would overshoot and turn back there (Fritsch and Carlson's
    a^2 + b^2 > 9), so such segments map linearly: the position always advances along
    forward as s grows, and stays on the spline."""
    path = Path.from_points(
        [[0, 0], [2, 0], [3, 1], [3, 3]], tension=tension, tolerance=tolerance
    )
    s = np.linspace(0.0, path.length, 20001)
    f = path.frame(s)
    advance = np.sum(np.diff(f.position, axis=0) * f.forward[:-1], axis=1)
    assert advance.min() > 0.0
    dense = reference_curve(path.points, tension)
    assert distance_to_polyline(f.position[::50], dense).max() < 1e-3

# -- built-in paths ----------------------------------------------------------------------------


def test_line() -> None:
    path = Path.line()
    assert path.length == math.inf and not path.closed
    s = np.array([-3.0, 0.0, 1e6])
    f = path.frame(s)
    np.testing.assert_array_equal(f.position, np.c_[s, np.zeros(3), np.zeros(3)])
    np.testing.assert_array_equal(f.forward, np.tile([1.0, 0, 0], (3, 1)))
    np.testing.assert_array_equal(f.left, np.tile([0.0, 1, 0], (3, 1)))
    np.testing.assert_array_equal(f.up, np.tile([0.0, 0, 1], (3, 1)))


def test_circle_is_the_analytic_circle() -> None:
    radius = 1.5
    path = Path.circle(radius)
    assert path.closed and path.length == pytest.approx(2 * math.pi * radius)
    s = np.linspace(-10.0, 25.0, 301)
    f = path.frame(s)
    centre = np.array([0.0, radius, 0.0])
    np.testing.assert_allclose(np.linalg.norm(f.position - centre, axis=1), radius, atol=1e-12)
    theta = s / radius
    np.testing.assert_allclose(f.position[:, 0], radius * np.sin(theta), atol=1e-12)
    np.testing.assert_allclose(f.position[:, 1], radius * (1 - np.cos(theta)), atol=1e-12)
    np.testing.assert_allclose(f.forward, np.c_[np.cos(theta), np.sin(theta), 0 * s], atol=1e-12)
    # left points to the centre (the circle turns left), up is +z
    np.testing.assert_allclose(f.left * radius, centre - f.position, atol=1e-12)
    np.testing.assert_array_equal(f.up, np.tile([0.0, 0, 1], (len(s), 1)))
    # starts at the origin heading +x, a quarter turn later heads +y at (R, R)
    np.testing.assert_allclose(path.position(0.0), [0, 0, 0], atol=1e-15)
    quarter = path.frame(path.length / 4)
    np.testing.assert_allclose(quarter.position, [radius, radius, 0], atol=1e-12)
    assert quarter.heading == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(path.position(s + path.length), f.position, atol=1e-12)


def test_sampled_circle_agrees_with_the_exact_circle() -> None:
    radius = 3.0
    ang = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    pts = np.c_[radius * np.sin(ang), radius * (1 - np.cos(ang))]
    spline = Path.from_points(pts, closed=True)
    exact = Path.circle(radius)
    s = np.linspace(0.0, spline.length, 97)
    np.testing.assert_allclose(
        spline.position(s), exact.position(s * exact.length / spline.length), atol=2e-3
    )
    turn = spline.heading(s) - exact.heading(s * exact.length / spline.length)
    np.testing.assert_allclose(np.angle(np.exp(1j * turn)), 0.0, atol=2e-3)


# -- parse_path ---------------------------------------------------------------------------------


def test_parse_path_builtins() -> None:
    assert isinstance(parse_path("line"), type(Path.line()))
    circle = parse_path(" circle:2.5 ")
    assert circle.closed and circle.length == pytest.approx(5 * math.pi)


def parse_spline(spec: str) -> SplinePath:
    path = parse_path(spec)
    assert isinstance(path, SplinePath)
    return path


def test_parse_path_files(tmp_path: pathlib.Path) -> None:
    csv2 = tmp_path / "p.csv"
    csv2.write_text("x,y\n0,0\n2,0\n\n# a comment\n3,1\n")
    path = parse_path(str(csv2))
    assert isinstance(path, SplinePath)
    np.testing.assert_array_equal(path.points, [[0, 0, 0], [2, 0, 0], [3, 1, 0]])
    csv3 = tmp_path / "p3.CSV"
    csv3.write_text("0, 0, 0\n1, 0, 0.5\n2, 1, 1\n")
    np.testing.assert_array_equal(parse_spline(str(csv3)).points[:, 2], [0, 0.5, 1])
    js = tmp_path / "p.json"
    js.write_text(json.dumps([[0, 0], [1, 0], [1, 1]]))
    np.testing.assert_array_equal(parse_spline(str(js)).points[-1], [1, 1, 0])
    obj = tmp_path / "o.json"
    obj.write_text(
        json.dumps(
            {
                "points": WIGGLY.tolist(),
                "tension": 0.25,
                "closed": True,
                "up": [[0, 0, 1]] * len(WIGGLY),
            }
        )
    )
    p = parse_path(str(obj))
    assert isinstance(p, SplinePath) and p.closed and p.tension == 0.25
    assert p.length == pytest.approx(Path.from_points(WIGGLY, 0.25, closed=True).length)


@pytest.mark.parametrize(
    ("spec", "content", "match"),
    [
        ("walk", None, r"unknown path spec 'walk'"),
        ("circle", None, "no radius"),
        ("circle:abc", None, r"circle radius 'abc' is not a number"),
        ("circle:-1", None, "radius=-1"),
        ("circle:nan", None, "radius=nan"),
        ("missing.csv", None, "does not exist"),
        ("bad.csv", "x,y\n0,0\n1,zz\n", "line 3 is not a row of numbers"),
        ("bad.csv", "0,0\n1\n", "line 2 has 1 values"),
        ("bad.csv", "0,0\n1,0,0\n", "line 2 has 3 values but the rows before it have 2"),
        ("bad.csv", "x,y\n", "no control points"),
        ("bad.csv", "0,0\n1,nan\n", r"point 1 has a non-finite coordinate: \(1, nan, 0\)"),
        ("bad.json", "[[0, 0], [1", "not valid JSON"),
        ("bad.json", '{"pts": [[0, 0], [1, 0]]}', "unknown key.*'pts'"),
        ("bad.json", '{"tension": 0.5}', "no 'points' key"),
        ("bad.json", '{"points": [[0, 0], [1, 0]], "closed": 1}', "'closed' must be true"),
        ("bad.json", '{"points": [[0, 0], [1, 0]], "tension": "x"}', "'tension' must be a"),
        ("bad.json", '{"points": [[0, 0], "a"]}', "points entry 1 is not a list of numbers"),
        ("bad.json", '{"points": [[0, 0], [1, 0]], "tension": 2}', "tension=2"),
        ("bad.json", '"line"', "expected a list of points"),
    ],
)
def test_parse_path_errors(
    tmp_path: pathlib.Path, spec: str, content: str | None, match: str
) -> None:
    if content is not None:
        (tmp_path / spec).write_text(content)
        spec = str(tmp_path / spec)
    elif spec.endswith(".csv"):
        spec = str(tmp_path / spec)
    with pytest.raises(PathError, match=match):
        parse_path(spec)


# -- bad input ----------------------------------------------------------------------------------

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": [[0.0, 0.0]]}, "at least 2 distinct points; got 1"),
        ({"points": np.zeros((0, 2))}, "at least 2 distinct points; got 0"),
        ({"points": [[1.0, 2.0]] * 3}, r"all 3 points are \(1, 2, 0\)"),
        ({"points": [[0, 0], [1, 0], [1, 0], [2, 0]]}, r"points 1 and 2 are equal \(\(1, 0, 0\)\)"),
        ({"points": [[0, 0], [1, np.nan], [2, 0]]}, r"point 1 has a non-finite coordinate"),
        ({"points": [[0, 0, 0], [1, 0, np.inf]]}, r"point 1 has a non-finite.*inf"),
        ({"points": [0.0, 1.0, 2.0]}, r"\(N, 2\) or \(N, 3\) array; got shape \(3,\)"),
        ({"points": np.zeros((3, 4))}, r"got shape \(3, 4\)"),
        ({"points": [["a", "b"], ["c", "d"]]}, "array of numbers"),
        ({"points": [[0, 0], [1, 0]], "closed": True}, "closed path needs at least 3"),
        ({"points": [[0, 0], [1, 0], [0, 0]], "closed": True}, "closed path needs at least 3"),
        ({"points": SQUARE, "tension": 1.0}, r"tension=1 is not allowed: expected .*\[0, 1\)"),
        ({"points": SQUARE, "tension": -0.1}, r"tension=-0.1 is not allowed"),
        ({"points": SQUARE, "tension": math.nan}, r"tension=nan"),
        ({"points": SQUARE, "tension": "loose"}, r"tension='loose' is not a number"),
        ({"points": SQUARE, "tolerance": 0.0}, r"tolerance=0 is not allowed: expected .* > 0"),
        ({"points": SQUARE, "tolerance": -1e-3}, r"tolerance=-0.001"),
        ({"points": SQUARE, "tolerance": math.inf}, r"tolerance=inf"),
        ({"points": SQUARE, "tolerance": 1e-14}, r"tolerance=1e-14 is too small"),
        ({"points": SQUARE, "alpha": 2.0}, r"alpha=2 is not allowed"),
        ({"points": SQUARE, "up": [0.0, 0.0, 0.0]}, "up vector 0 is zero"),
        (
            {"points": SQUARE, "up": [[0, 0, 1], [0, 0, 1], [0, 0, 0], [0, 0, 1]]},
            "up vector 2 is zero",
        ),
        (
            {"points": SQUARE, "up": [[0, 0, 1], [0, 0, 1], [0, 0, 1], [0, np.nan, 1]]},
            "up vector 3 has a non-finite",
        ),
        ({"points": SQUARE, "up": [[0, 0, 1]] * 3}, r"shape \(4, 3\), one per control point"),
        (
            {"points": SQUARE, "up": [[0, 0, 1], [0, 0, -1], [0, 0, 1], [0, 0, 1]]},
            "up vectors 0 and 1 are opposite",
        ),
        ({"points": [[0, 0, 0], [0, 0, 3]]}, r"parallel to the path's tangent.*points 0 and 1"),
        ({"points": SQUARE, "up": [1.0, 0.0, 0.0]}, r"parallel.*between control points 0 and 1"),
    ],
)
def test_bad_input_raises_path_error(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(PathError, match=match) as info:
        Path.from_points(**kwargs)
    assert isinstance(info.value, FreewalkError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize("radius", [0.0, -2.0, math.inf, math.nan, "big"])
def test_bad_circle_radius(radius: Any) -> None:
    with pytest.raises(PathError, match="radius"):
        Path.circle(radius)


@pytest.mark.parametrize("path", [Path.line(), Path.circle(1.0), Path.from_points(SQUARE)])
def test_bad_arc_length(path: Path) -> None:
    with pytest.raises(PathError, match=r"arc length s=nan at index \(1,\)"):
        path.frame([0.0, math.nan])
    with pytest.raises(PathError, match="arc length s=inf"):
        path.cursor().frame(math.inf)
    with pytest.raises(PathError, match="arc length"):
        path.frame("far")


# -- issue 9, item 10: absurd paths are refused ----------------------------------------------


@pytest.mark.parametrize("radius", [1e-9, 0.49, 1e7, True])
def test_circle_radius_outside_the_walkable_range(radius: Any) -> None:
    # a 1 nm circle was accepted and left residuals of metres
    with pytest.raises(PathError, match=r"radius"):
        Path.circle(radius)


def test_circle_radius_at_the_bounds() -> None:
    from freewalk.paths import MAX_COORDINATE, MIN_RADIUS

    assert Path.circle(MIN_RADIUS).length == pytest.approx(2 * math.pi * MIN_RADIUS)
    assert Path.circle(MAX_COORDINATE).radius == MAX_COORDINATE


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"points": [[2.0, 1.0]] * 3}, "distinct"),
        ({"points": [[0.0, 0.0], [1.0, math.nan], [2.0, 0.0]]}, "point 1"),
        ({"points": [[0.0, 0.0], [2e6, 0.0]]}, "point 1"),
        ({"points": [[0.0, 0.0], [10**400, 0.0]]}, "points"),
        ({"points": [[0, 0], [1, 0], [1, 1]], "closed": "no"}, "closed"),
        ({"points": [[0, 0], [1, 0]], "tension": True}, "tension"),
    ],
)
def test_degenerate_control_points(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(PathError, match=match):
        Path.from_points(**kwargs)


def test_parse_path_refuses_a_non_string() -> None:
    with pytest.raises(PathError, match="path spec"):
        parse_path(None)  # type: ignore[arg-type]
