"""A rigid foot resting on the ground (supports._rest_on): on flat ground its points are the
ground itself, to the bit (the flat case takes one line, not the six pairs); on uneven ground
the lowest straight line that no ground point rises above."""

from __future__ import annotations

import itertools

import numpy as np

from freewalk.checks import FloatArray
from freewalk.walking.supports import _rest_on

X = np.array([-0.065, 0.0, 0.13, 0.195])
"""Along-foot positions of the four support points (a 0.26 m foot, metres)."""


def test_on_flat_ground_the_points_are_the_ground() -> None:
    rng = np.random.default_rng(5)
    for z in (0.0, 0.3, -1.25, 1e-12, float(rng.uniform(-2, 2))):
        ground = np.full((3, 2, 4), z)
        x = np.broadcast_to(X * rng.uniform(0.8, 1.2), ground.shape).copy()
        got = _rest_on(x, ground)
        assert got.shape == ground.shape
        assert np.array_equal(got, ground)


def _lowest_line(x: FloatArray, ground: FloatArray) -> FloatArray:
    """The expectation, by brute force over the pairs of points of one foot."""
    best, best_sum = ground, np.inf
    for i, j in itertools.combinations(range(4), 2):
        line = ground[i] + (ground[j] - ground[i]) / (x[j] - x[i]) * (x - x[i])
        if np.all(line >= ground - 1e-9) and line.sum() < best_sum:
            best, best_sum = line, line.sum()
    return best


def test_on_uneven_ground_the_foot_rests_on_the_two_points_that_carry_it() -> None:
    rng = np.random.default_rng(6)
    ground = rng.uniform(0.0, 0.03, size=(20, 4))
    ground[:5] = 0.01  # (flat feet among uneven ones: the loop over pairs)
    x = np.broadcast_to(X, ground.shape)
    got = _rest_on(x, ground)
    for k in range(ground.shape[0]):
        want = _lowest_line(X, ground[k])
        assert np.allclose(got[k], want, rtol=0, atol=1e-12)
        assert np.all(got[k] >= ground[k] - 1e-9)
    assert np.array_equal(got[:5], ground[:5])
