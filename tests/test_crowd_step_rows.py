"""A crowd's one-frame step computes some terms at the feet that need them only (session 22):
the strike's pitch of the feet whose contact begins (``plan._pivot_strike``), the landing
glide's drift of the feet measured now (``plan._glide_velocity``), and the laid feet's axes,
heights, floor and start flags gathered at their rows (``supports._lay``). Each against the
NumPy expressions over the whole crowd they replaced, to the bit, on the calls of a real
crowd's walk (constraint 3, every foot's contacts met; the chunk's one frame)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.model.floor import LevelFloor
from freewalk.walking import plan, supports
from freewalk.walking.crowd import Crowd
from freewalk.walking.supports import heading_of, last_index


def _walk_checked(module: Any, name: str, check: Callable[..., int], steps: int = 60,
                  n: int = 300, restart: int | None = None) -> int:
    """``check(*args, result)`` at every call of ``module.name`` in a crowd's first ``steps``
    steps, at the call (a step's arrays are in memory a later step writes again); returns
    the sum of what the checks return. From step ``restart`` on, every third walker has
    no corrected frame (its last legs NaN, as at a walk's start) until it is corrected
    again."""
    original: Callable[..., Any] = getattr(module, name)
    met = [0]

    def spy(*args: Any) -> Any:
        out = original(*args)
        met[0] += check(*args, out)
        return out

    with pytest.MonkeyPatch.context() as m:
        m.setattr(module, name, spy)
        crowd = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8, constraint=3)
        for k in range(steps):
            if k == restart:
                last_q = np.array(crowd.state.support.last_q)
                last_q[::3] = np.nan
                crowd.state.support = replace(crowd.state.support, last_q=last_q)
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
    def check(ch: Any, pv: Any, on: Any, share: Any, got: Any) -> int:
        assert share is None  # (constraint 3: no constraint 4 share of the drift)
        want = whole_velocity(ch, pv, on)
        assert_same_bits(got, want)
        return int((on & np.isnan(np.asarray(ch.state.glide)[..., 0])
                    & ~np.isnan(want[..., 0])).sum())

    # (velocities were measured in the walk, not only carried)
    assert _walk_checked(plan, "_glide_velocity", check) > 100


def whole_lay(rows: Any, shape: Any, state: Any, depth: Any, sites: Any, foot_x: Any, h: Any,
              fl: Any, uneven: bool) -> tuple[Any, Any]:
    """``supports._lay`` as it read the laid feet's values: out of flattened copies of the
    whole crowd's foot axes, heights, level floor and start flags."""
    sites_m = sites.reshape(-1, 4, 3)[rows]
    foot_x_m = foot_x.reshape(-1, 3)[rows]
    first = np.argmax(depth.reshape(-1, 4)[rows], axis=-1)
    if uneven:
        first = np.where(foot_x_m[..., 2] > 0.0, 0, first)
    point = np.take_along_axis(sites_m, first[..., None, None], axis=-2)[..., 0, :]
    heading = heading_of(foot_x_m)
    h_m = np.broadcast_to(np.asarray(h)[..., None], shape).reshape(-1)[rows]
    fl_m = fl
    if isinstance(fl, LevelFloor):
        z = np.asarray(fl.z)
        fl_m = LevelFloor(np.broadcast_to(z.reshape(z.shape + (1,) * (len(shape) - z.ndim)),
                                          shape).reshape(-1)[rows])
    laid = supports.anchor_layout(first, point, heading, h_m, fl_m)
    per_frame = int(np.prod(shape[1:]))
    starting = np.isnan(np.asarray(state.last_q)).any(axis=-1).reshape(-1)
    frame0 = (rows < per_frame) & starting[rows % per_frame]
    if frame0.any():
        ahead = (np.arange(4) >= first[..., None]) & ((first >= 2) & frame0)[..., None]
        laid0 = sites_m.copy()
        laid0[..., 2] = fl_m.height(sites_m)
        laid = np.where(ahead[..., None], laid0, laid)
    return laid, heading


def test_the_laid_feet_are_those_of_the_crowds_arrays_copied_whole() -> None:
    met = {"view": 0, "start": 0}

    def check(rows: Any, shape: Any, state: Any, depth: Any, sites: Any, foot_x: Any, h: Any,
              fl: Any, uneven: bool, got: Any) -> int:
        want = whole_lay(rows, shape, state, depth, sites, foot_x, h, fl, uneven)
        assert_same_bits(got[0], want[0])
        assert_same_bits(got[1], want[1])
        # (the feet laid from a view of the coach's rotations, as a step's are; and at the
        # walk's start, whose feet are laid where their coach has them)
        met["view"] += 0 if foot_x.flags.c_contiguous else int(rows.size)
        met["start"] += int(np.isnan(np.asarray(state.last_q)).any())
        return int(rows.size)

    assert _walk_checked(supports, "_lay", check, restart=30) > 100
    assert met["view"] > 100 and met["start"] > 1


@pytest.mark.parametrize("frames", [1, 3])
def test_random_laid_feet_with_some_walkers_at_their_start_are_the_whole_crowds(
        frames: int) -> None:
    # feet of 50 walkers whose deepest point is any of the four, every third walker without
    # a corrected frame (at its start: laid where its coach has it), the axes a strided view
    rng = np.random.default_rng(22)
    w = 50
    shape = (frames, w, 2)
    sites = rng.normal(0.0, 0.3, (*shape, 4, 3))
    depth = rng.uniform(0.0, 0.02, (*shape, 4))
    axes = rng.normal(0.0, 1.0, (*shape, 3, 3))
    axes /= np.linalg.norm(axes, axis=-2, keepdims=True)
    foot_x = axes[..., :, 0]
    assert not foot_x.flags.c_contiguous
    h = rng.uniform(1.5, 1.9, (frames, w))
    fl = LevelFloor(rng.uniform(-0.1, 0.1, (frames, w)))
    last_q = rng.normal(0.0, 0.5, (w, 2, 7))
    last_q[::3, :, 2] = np.nan
    state = cast(supports.SupportState, SimpleNamespace(last_q=last_q))  # (what _lay reads)
    rows = np.flatnonzero(rng.uniform(size=shape) < 0.4)
    for uneven in (False, True):
        got = supports._lay(rows, shape, state, depth, sites, foot_x, h, fl, uneven)
        want = whole_lay(rows, shape, state, depth, sites, foot_x, h, fl, uneven)
        assert_same_bits(got[0], want[0])
        assert_same_bits(got[1], want[1])


def whole_landing_match(ch: Any, pts: Any, ground: Any, lifts: Any, dz: Any, strike: Any
                        ) -> Any:
    """``plan._landing_match`` as it computed the strike's lift for every foot of the crowd
    (then kept where a contact begins, ``_at_strike``): the targets' points ``pts`` lifted in
    place, the lift carried returned (None where the walk's share g is 0 throughout)."""
    swing_lift, landed_lift = lifts
    pitch, swung = strike
    c, since = ch.contact, ch.sup.since
    g = plan._raised_share(c, swing_lift, landed_lift,
                           plan._slow_band(ch, 0.0, 1.0, plan.LAND_MATCH_FC))
    if not g.any():
        return None
    low = np.min(pts[..., 2] - ground, axis=-1)
    ease = 1.0 - smoothstep5(np.clip(since / plan.LAND_EASE, 0.0, 1.0))
    old = np.maximum(landed_lift, 0.0) * ease
    m = np.maximum(swing_lift, 0.0)
    carry = m + g * (low - m)
    carried = np.broadcast_to(np.asarray(ch.state.swing_lift, dtype=np.float64), c.shape[1:])
    before = np.concatenate((carried[None], carry[:-1]), axis=0)
    was_on = np.concatenate((np.broadcast_to(ch.state.contact, c.shape[1:])[None], c[:-1]))
    struck = c & ~was_on & swung
    full = before - g * (low - old)
    keep = g * (1.0 - smoothstep5(np.clip(pitch / plan.STRETCH_HEEL_PITCH, 0.0, 1.0)))
    at = np.where(struck, full + keep * (np.maximum(dz, 0.0)[..., None] - full), 0.0)
    k = last_index(c & ~was_on, -1)
    kept = np.where(k >= 0, np.take_along_axis(at, np.maximum(k, 0), axis=0), carried[None])
    lift = np.where(c & swung, kept, 0.0)
    pts[..., 2] += np.where(c, lift * ease - old, 0.0)[..., None]
    return np.where(c, lift, carry)


def smoothstep5(u: Any) -> Any:
    """6 u^5 - 15 u^4 + 10 u^3 in Horner's order, NumPy's operations."""
    return u * u * u * (10.0 + u * (6.0 * u - 15.0))


def test_a_crowds_landing_match_is_the_whole_crowds_at_the_feet_that_strike() -> None:
    original = plan._landing_match
    met = [0]

    def spy(ch: Any, tg: Any, lifts: Any, dz: Any, strike: Any) -> Any:
        pts = np.array(tg.points)
        want = whole_landing_match(ch, pts, tg.ground, lifts, dz, strike)
        got = original(ch, tg, lifts, dz, strike)
        assert (got is None) == (want is None)
        if want is not None:
            assert_same_bits(got, want)
            assert_same_bits(tg.points, pts)
            struck = ch.contact[0] & ~np.broadcast_to(ch.state.contact, ch.contact.shape[1:])
            met[0] += int((struck & strike[1][0]).sum())
        return got

    with pytest.MonkeyPatch.context() as m:
        m.setattr(plan, "_landing_match", spy)
        n = 300  # (VR 0.3 to 1.2: about half the walkers below LAND_MATCH_FC's end)
        crowd = Crowd(n, vr=np.linspace(0.3, 1.2, n), lane=np.arange(n) * 0.8, constraint=3)
        for _ in range(60):
            crowd.step(1 / 60)
    assert met[0] > 100  # (feet struck in the walk: the gathered path was taken)
