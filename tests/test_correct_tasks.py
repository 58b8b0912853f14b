"""The correction's support-point weights (walking/correct._solve, written by
ik_kernel.planned_tasks_rows): each foot's heel, ball and extremity count 1 + PIVOT_WEIGHT
times their share of the pivot where the foot is in contact, its base 1 (a swinging foot's
points all 1), bit for bit as that expression."""

from __future__ import annotations

from typing import Any

import numpy as np

import freewalk.walking.correct as correct_module
from freewalk.walking.clip import walk_clip
from freewalk.walking.plan import PIVOT_WEIGHT
from freewalk.walking.schedule import Schedule


def test_point_weights() -> None:
    seen: list[tuple[Any, Any]] = []
    real_plan, real_solve = correct_module.plan, correct_module.solve_packed_frames  # type: ignore[attr-defined]

    def plan_spy(*args: Any) -> Any:
        out = real_plan(*args)
        seen.append((out, None))
        return out

    def solve_spy(*args: Any, **kwargs: Any) -> Any:
        seen[-1] = (seen[-1][0], (args[6], args[7], args[10]))  # point, site_w, contact
        return real_solve(*args, **kwargs)

    correct_module.plan = plan_spy  # type: ignore[attr-defined, assignment]
    correct_module.solve_packed_frames = solve_spy  # type: ignore[attr-defined]
    try:
        walk_clip(1.2, 60, vr=Schedule.constant(1.5), constraint=3)
    finally:
        correct_module.plan = real_plan  # type: ignore[attr-defined]
        correct_module.solve_packed_frames = real_solve  # type: ignore[attr-defined]
    planned, (point, site_w, contact) = seen[0]
    share = planned.weights[..., 0]  # (F, 2, 3): heel, ball, extremity
    on = np.asarray(contact, dtype=np.float64)[..., None]
    want = np.ones(point.shape[:-1])
    want[..., [0, 2, 3]] = 1.0 + PIVOT_WEIGHT * share * on
    assert np.array_equal(site_w[..., 0], want)  # (the solve's packing: the point weight first)
    # (contact and no contact both seen, and pivots weighted)
    assert on.any() and not on.all() and (want > 1.0).any()
