"""The planned correction's tasks written in the solve's packing in one compiled pass
(:func:`freewalk.walking.ik_kernel.planned_tasks_rows`) and solved from it
(:func:`freewalk.walking.ik.solve_packed_frames`): the same bits as the NumPy expressions
of the tasks they replaced, packed and solved by :func:`freewalk.walking.ik.solve_frames`."""

from __future__ import annotations

from typing import Any

import numpy as np

import freewalk.walking.ik_kernel as ik_kernel
from freewalk.checks import BoolArray, FloatArray
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.ik import Tasks, leg_fk, solve_frames, solve_packed_frames
from freewalk.walking.plan import PIVOT_WEIGHT

FRAMES = 5


def _numpy_tasks(points: FloatArray, weights: FloatArray, contact: BoolArray,
                 ground: FloatArray, heading: FloatArray, roll: FloatArray) -> Tasks:
    """The tasks as the correction's solve built them in NumPy before (session 15)."""
    zero = np.zeros(contact.shape)
    lat = np.stack([-np.sin(heading), np.cos(heading), np.zeros(heading.shape)], axis=-1)
    extra = PIVOT_WEIGHT * weights * contact[..., None]
    point_w = np.concatenate([extra[..., :1] + 1.0, np.ones((*contact.shape, 1)),
                              extra[..., 1:] + 1.0], axis=-1)
    return Tasks(point=points, point_w=point_w, height=ground,
                 height_w=np.zeros(points.shape[:-1]), pitch=zero, pitch_w=zero, lateral=lat,
                 yaw_w=zero, toe_yaw=zero, roll=roll, roll_w=np.ones(contact.shape))


def _packed(weights: FloatArray, contact: BoolArray, ground: FloatArray,
            heading: FloatArray, roll: FloatArray
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    feet = contact.shape
    n = int(np.prod(feet[:-1]))
    site_w, foot = np.empty((*feet, 4, 3)), np.empty((*feet, 6))
    lat, on = np.empty((*feet, 3)), np.empty(feet)
    ik_kernel.planned_tasks_rows(weights.reshape(n, 2, 3), contact.reshape(n, 2),
                                 ground.reshape(n, 2, 4), roll.reshape(n, 2),
                                 np.sin(heading).reshape(n, 2), np.cos(heading).reshape(n, 2),
                                 PIVOT_WEIGHT, site_w.reshape(n, 2, 4, 3),
                                 foot.reshape(n, 2, 6), lat.reshape(n, 2, 3), on.reshape(n, 2))
    return site_w, foot, lat, on


def _inputs(rng: np.random.Generator, feet: tuple[int, ...]) -> dict[str, Any]:
    return {"weights": rng.uniform(0.0, 1.0, (*feet, 3)),
            "contact": rng.uniform(size=feet) < 0.5,
            "ground": rng.uniform(-0.02, 0.02, (*feet, 4)),
            "heading": rng.uniform(-np.pi, np.pi, feet),
            "roll": rng.uniform(-0.3, 0.3, feet)}


def test_the_packed_tasks_are_the_numpy_tasks_bit_for_bit() -> None:
    rng = np.random.default_rng(12)
    x = _inputs(rng, (FRAMES, 3, 2))
    points = rng.normal(size=(FRAMES, 3, 2, 4, 3))
    t = _numpy_tasks(points, **x)
    site_w, foot, lat, on = _packed(**x)
    for got, want in ((site_w[..., 0], t.point_w), (site_w[..., 1], t.height),
                      (site_w[..., 2], t.height_w), (foot[..., 0], t.pitch),
                      (foot[..., 1], t.pitch_w), (foot[..., 2], t.yaw_w),
                      (foot[..., 3], t.toe_yaw), (foot[..., 4], t.roll),
                      (foot[..., 5], t.roll_w), (lat, t.lateral),
                      (on, x["contact"].astype(float))):
        assert np.array_equal(got, want)
    # (a foot in contact weighs its heel, ball and extremity 1 + PIVOT_WEIGHT share)
    k = np.argwhere(x["contact"])[0]
    assert site_w[(*k, 3, 0)] == 1.0 + PIVOT_WEIGHT * x["weights"][(*k, 2)]


def test_the_packed_solve_is_the_solve_of_the_numpy_tasks() -> None:
    # (one walker's chunk of frames: the coach's legs slightly bent, their feet's sites moved
    # a centimetre as targets; the first frame from the coach)
    rng = np.random.default_rng(3)
    feet = (FRAMES, 2)
    root = np.tile([0.0, 0.0, 0.9], (FRAMES, 1)) + rng.normal(0.0, 0.01, (FRAMES, 3))
    root_rot = np.broadcast_to(np.eye(3), (FRAMES, 3, 3)).copy()
    height = np.full(FRAMES, 1.0)
    q_coach = rng.normal(0.0, 0.1, (FRAMES, 2, 7))
    coach = leg_fk(LEG_GEOMETRY, root, root_rot, q_coach, height)
    points = coach.sites + rng.normal(0.0, 0.01, coach.sites.shape)
    x = _inputs(rng, feet)
    dz = rng.uniform(-0.02, 0.0, FRAMES)
    q_prev = np.full((2, 7), np.nan)
    t = _numpy_tasks(points, **x)
    q, miss = solve_frames(LEG_GEOMETRY, root, root_rot, height, q_coach, t, np.ones(feet),
                           q_prev, x["contact"], 3, 12, 0.001, 6, dz_start=dz)
    site_w, foot, lat, on = _packed(**x)
    trig = np.empty((*feet, 7, 2))
    q2, miss2 = solve_packed_frames(LEG_GEOMETRY, root, root_rot, height, q_coach, dz, points,
                                    site_w, lat, foot, on, q_prev, 3, 12, 0.001, 6, trig)
    assert np.array_equal(q, q2) and np.array_equal(miss, miss2)
    # (the angles' cosines and sines as the rotations take them: a sine's sign the axis's)
    assert np.allclose(trig[..., 0], np.cos(q2))
    assert np.allclose(np.abs(trig[..., 1]), np.abs(np.sin(q2)))
