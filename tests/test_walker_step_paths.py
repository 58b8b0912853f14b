"""One Walker's corrected step (issue 12): the landing glide's and constraint 4's swing
follow's one-walker forms (Python floats, early exits) against the array forms they stand in
for, bit for bit, and their terms against hand-worked values."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from freewalk import threads
from freewalk.walking import plan as planner
from freewalk.walking.crowd import Walker


def _stance_at(fc: float) -> float:
    """The support's share Ds% at a cycle frequency fc (Ds% = a + b fc, 3.3)."""
    return planner._STANCE_AT_REST - planner._STANCE_PER_FC * fc


def _captured(name: str, constraint: int, vr: float, steps: int) -> list[tuple[Any, ...]]:
    """The arguments of ``plan.<name>`` over a Walker's ``steps`` steps of 1/60 s."""
    threads.set_threads(1)
    seen: list[tuple[Any, ...]] = []
    real: Callable[..., Any] = getattr(planner, name)

    def spy(*args: Any) -> Any:
        seen.append(args)
        return real(*args)

    mp = pytest.MonkeyPatch()
    mp.setattr(planner, name, spy)
    try:
        w = Walker(vr=vr, constraint=constraint)
        for _ in range(steps):
            w.step(1 / 60)
    finally:
        mp.undo()
    return seen


def _same(a: Any, b: Any) -> bool:
    """The same shape, dtype and bytes."""
    a, b = np.asarray(a), np.asarray(b)
    return bool(a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes())


def test_glide_distance_is_the_integral_of_one_less_a_smootherstep() -> None:
    u = np.linspace(0.0, 1.0, 20001)
    rate = 1.0 - (6 * u ** 5 - 15 * u ** 4 + 10 * u ** 3)
    integral = np.concatenate(([0.0], np.cumsum((rate[1:] + rate[:-1]) / 2 * np.diff(u))))
    assert np.allclose(planner._glide_distance(np.ones_like(u), u), integral, atol=1e-8)
    assert planner._glide_distance(0.05, 1.0) == pytest.approx(0.025)  # (T phi(1) = T / 2)
    assert planner._glide_distance(0.05, 1e-6) == pytest.approx(0.05e-6)  # (phi'(0) = 1)


@pytest.mark.parametrize("fcs", [planner.LANDING_GLIDE_SLOW_FC, (0.65, 0.8), (1.1, 1.3)])
def test_fast_share_of_a_float_is_the_array_forms_bits(fcs: tuple[float, float]) -> None:
    fc = np.linspace(0.3, 2.5, 221)
    stance = np.array([_stance_at(f) for f in fc.tolist()])
    array = planner._fast_share(stance, fcs)
    floats = np.array([planner._fast_share(s, fcs) for s in stance.tolist()])
    assert _same(array, floats)
    assert np.all(floats[fc < fcs[0] - 1e-9] == 0.0) and np.all(floats[fc > fcs[1] + 1e-9] == 1.0)


@pytest.mark.parametrize("vr", [0.3, 0.6, 1.4, 2.0])
def test_one_walkers_glide_is_the_array_forms_bits(vr: float) -> None:
    calls = _captured("_landing_glide", 3, vr, 120)
    scalar = 0
    mp = pytest.MonkeyPatch()
    for ch, pv in calls:
        one = planner._landing_glide(ch, pv)
        scalar += planner._landing_glide_one(ch, pv) is not None
        with mp.context() as m:
            m.setattr(planner, "_landing_glide_one", lambda ch, pv: None)
            arr = planner._landing_glide(ch, pv)
        assert _same(one[1], arr[1])
        assert _same(one[0].held, arr[0].held)
    assert scalar > 0.8 * len(calls)  # (the one-walker form takes most steps)
    moved = [planner._landing_glide(ch, pv)[0].held - pv.held for ch, pv in calls]
    assert any(np.abs(m[..., :2]).max() > 1e-4 for m in moved)  # (the glide does move feet)


@pytest.mark.parametrize("fc, expected", [(0.5, 0.0), (0.725, 0.5), (0.95, 1.0), (1.2, 0.5),
                                          (1.6, 0.0)])
def test_flat_swing_gate_by_cycle_frequency(fc: float, expected: float) -> None:
    assert planner.FLAT_SWING_LOW_FC == (0.65, 0.8, 1.1, 1.3)  # (the hand-worked midpoints below)
    assert planner._flat_swing_gate(_stance_at(fc)) == pytest.approx(expected, abs=1e-9)
    assert _same(np.array(planner._flat_swing_gate(_stance_at(fc))),
                 planner._flat_swing_gate(np.array(_stance_at(fc))))


@pytest.mark.parametrize("vr", [0.6, 1.4])
def test_flat_swing_follow_is_the_full_expressions_bits(vr: float) -> None:
    calls = _captured("_flat_swing_follow", 4, vr, 90)
    for ch, dz in calls:
        stance = np.asarray(ch.pred.stance)[..., None]
        gate = np.asarray(np.broadcast_to(
            (1.0 + (0.0 - 1.0) * (1.0 - planner._fast_share(stance, (0.65, 0.8))))
            * (0.0 + (1.0 - 0.0) * (1.0 - planner._fast_share(stance, (1.1, 1.3)))),
            ch.contact.shape))[..., 0]
        for d in (dz, np.full_like(dz, -0.0), -np.abs(dz)):
            full = d - planner.FLAT_SWING_LOW * gate * np.minimum(d, 0.0)
            assert _same(planner._flat_swing_follow(ch, d), full)
