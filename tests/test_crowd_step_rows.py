"""A crowd's one-frame step computes some terms at the feet that need them only (session 22):
the strike's pitch of the feet whose contact begins (``plan._pivot_strike``), the landing
glide's drift of the feet measured now (``plan._glide_velocity``), and the laid feet's axes,
heights, floor and start flags gathered at their rows (``supports._lay``). Each against the
NumPy expressions over the whole crowd they replaced, to the bit, on the calls of a real
crowd's walk (constraint 3, every foot's contacts met; the chunk's one frame)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.walking import plan, supports
from freewalk.walking.crowd import Crowd
from freewalk.walking.supports import last_index


def _walk_checked(module: Any, name: str, check: Callable[..., int], steps: int = 60,
                  n: int = 300) -> int:
    """``check(*args, result)`` at every call of ``module.name`` in a crowd's first ``steps``
    steps, at the call (a step's arrays are in memory a later step writes again); returns
    the sum of what the checks return."""
    original: Callable[..., Any] = getattr(module, name)
    met = [0]

    def spy(*args: Any) -> Any:
        out = original(*args)
        met[0] += check(*args, out)
        return out

    with pytest.MonkeyPatch.context() as m:
        m.setattr(module, name, spy)
        crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=3)
        for _ in range(steps):
            crowd.step(1 / 60)
    return met[0]


def whole_strike(ch: Any, untilted: Any) -> Any:
    """The strike's pitch as every foot's: the coach's pitch of the whole crowd, kept to
    float32, the first contact frame's where a contact begins, else the carried one."""
    pitch = (np.arcsin(np.clip(ch.st.foot_x[..., 2], -1.0, 1.0))
             - np.arcsin(np.clip(untilted, -1.0, 1.0)))
    values = pitch.astype(np.float32).astype(np.float64)
    before = np.broadcast_to(ch.state.contact, ch.contact.shape[1:])[None]
    k = last_index(ch.contact & ~before, -1)
    at = np.take_along_axis(values, np.maximum(k, 0), axis=0)
    return np.where(k >= 0, at, np.asarray(ch.state.strike_pitch)[None])


def test_a_crowds_strike_pitch_is_the_whole_crowds_at_the_feet_that_strike() -> None:
    def check(ch: Any, untilted: Any, got: Any) -> int:
        assert ch.contact.shape[0] == 1
        assert_same_bits(np.asarray(got, dtype=np.float64), whole_strike(ch, untilted))
        return int((ch.contact[0] > ch.state.contact).sum())

    # (contacts began in the walk: the gathered path was taken)
    assert _walk_checked(plan, "_pivot_strike", check) > 100


def whole_velocity(ch: Any, pv: Any, on: Any) -> Any:
    """The glide's velocity of one frame with the drift of every foot: where a landed foot
    carries none, the whole crowd's drift (NaN beyond a frame's step after the strike)."""
    since = ch.sup.since
    velocity = np.array(np.broadcast_to(np.asarray(ch.state.glide, dtype=np.float64),
                                        (*ch.contact.shape, 2)))
    ok = on & (since <= 1.5 * ch.steps.reshape((-1,) + (1,) * (since.ndim - 1)))
    d = (pv.at[..., :2] - pv.held[..., :2]) / np.where(ok, since, 1.0)[..., None]
    drift = np.where(ok[..., None], d.astype(np.float32).astype(np.float64), np.nan)
    new = on & np.isnan(velocity[..., 0])
    velocity[new] = drift[new]
    velocity[~on] = np.nan
    return velocity


def test_a_crowds_glide_velocity_is_the_whole_crowds_drift_at_the_new_feet() -> None:
    def check(ch: Any, pv: Any, on: Any, got: Any) -> int:
        want = whole_velocity(ch, pv, on)
        assert_same_bits(got, want)
        return int((on & np.isnan(np.asarray(ch.state.glide)[..., 0])
                    & ~np.isnan(want[..., 0])).sum())

    # (velocities were measured in the walk, not only carried)
    assert _walk_checked(plan, "_glide_velocity", check) > 100


def test_the_laid_feet_are_those_of_the_crowds_arrays_copied_whole() -> None:
    lay = supports._lay  # (the function itself: the walk's calls are spied on)

    def check(rows: Any, shape: Any, state: Any, depth: Any, sites: Any, foot_x: Any, h: Any,
              fl: Any, uneven: bool, got: Any) -> int:
        # the same feet given flat copies of the whole crowd's arrays
        flat_h = np.ascontiguousarray(np.broadcast_to(np.asarray(h)[..., None], shape))
        want = lay(rows, shape, state, depth, sites, np.ascontiguousarray(foot_x),
                             flat_h[..., 0], fl, uneven)
        assert_same_bits(got[0], want[0])
        assert_same_bits(got[1], want[1])
        # (the feet laid from a view of the coach's rotations, as a step's are)
        return 0 if foot_x.flags.c_contiguous else int(rows.size)

    assert _walk_checked(supports, "_lay", check) > 100
