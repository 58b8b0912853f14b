"""The turn towards flat (plan._turn_and_flatten with its limit and the shank's share, one
compiled pass of turn_kernel since session 18) against the NumPy expressions it replaced, to
the bit (NaN at the same places, the other values' int64 views): the heading's turn as the
angle of (cos d, sin d), the arc sines of the clipped slopes, the rigid turn of the ankle
(scipy's rotation matrix formulas, ``np.einsum``'s sum), the flattening's bound and rounded
clamp, its saturation (``smooth.saturate``: NumPy's tanh) at the limit blended over the cycle
frequency, the landing's ease, and the shank's two-link estimate (arccos, arctan2), one array
operation at a time. On random chunks (NaN among the points and slopes, slopes beyond +-1,
turns inside and past 0.9 of the limit, both sides of the limit's blend, feet on and off the
floor, straight and bent knees; with no, one and two batch axes) and on every chunk of real
walks (a Walker and a Crowd at constraint 3, on the level, and 5, on the bumpy ramp)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits

from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.model.motor import PAPER_LAWS
from freewalk.model.rotations import rotvec_matrices
from freewalk.walking import plan
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.smooth import saturate, smooth_max, smootherstep, softplus


def _norm(v: FloatArray) -> FloatArray:
    """The length of each vector (..., 3), its squares added left to right."""
    return np.asarray(np.sqrt(v[..., 0] * v[..., 0] + v[..., 1] * v[..., 1]
                              + v[..., 2] * v[..., 2]))


def _unit(u: FloatArray) -> FloatArray:
    """``u`` clipped to [0, 1] as the kernels clip it, ``min(max(u, 0), 1)`` of Python's
    rule (the first of two unless the second is larger, smaller: a NaN and -0.0 kept)."""
    u = np.where(u < 0.0, 0.0, u)
    return np.asarray(np.where(u > 1.0, 1.0, u))


def _landed(since: FloatArray) -> FloatArray:
    """The landing's ease: the smootherstep of ``since / LAND_EASE`` clipped by :func:`_unit`."""
    return np.asarray(smootherstep(_unit(since / plan.LAND_EASE)))


def _shank_angle(hip: FloatArray, ankle: FloatArray, fwd: FloatArray, l1: FloatArray,
                 l2: FloatArray) -> FloatArray:
    """The shank's angle forward of down of the two-link leg from ``hip`` to ``ankle``."""
    v = ankle - hip
    x = v[..., 0] * fwd[..., 0] + v[..., 1] * fwd[..., 1]
    z = v[..., 2]
    d = np.maximum(np.hypot(x, z), 1e-6)
    ll = l1 + l2
    width = cast(float, plan.SHANK_CAP_SOFTNESS * ll)  # (a width per foot)
    d = -smooth_max(-d, -(plan.SHANK_CAP * ll), width)
    alpha = np.arccos(np.clip((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0))
    th = np.arctan2(x, -z) + alpha
    return np.asarray(np.arctan2(x - l1 * np.sin(th), -(z - -l1 * np.cos(th))))


def numpy_rise_lift(ch: Any, up: FloatArray) -> FloatArray:
    """The lift (..., 2) each foot gives the pelvis's expected rise: its pivot's ``up``;
    in a slow walk (RISE_LOW of the gate over RISE_LOW_FC) blended, in the swing and over the
    landing's ease, to its lowest point's (the largest anchor height less its point's)."""
    shape = ch.contact.shape
    stance = np.broadcast_to(ch.pred.stance[..., None], shape)
    fc = (PAPER_LAWS.ds_slope - stance) / -PAPER_LAWS.ds_offset
    lo, hi = plan.RISE_LOW_FC
    g = plan.RISE_LOW * (1.0 - smootherstep(_unit((fc - lo) / (hi - lo))))
    if plan.RISE_LOW <= 0.0:
        return up
    depth = ch.anchors[..., 2] - ch.sites[..., 2]
    low = depth[..., 0]
    for j in range(1, 4):
        low = np.where(depth[..., j] > low, depth[..., j], low)
    landed = np.where(ch.contact, _landed(ch.sup.since), 0.0)
    return np.asarray(np.where(g > 0.0, up + g * (1.0 - landed) * (low - up), up))


def numpy_turn(ch: Any, pv: Any) -> tuple[FloatArray, FloatArray]:
    """``plan._turn_and_flatten`` as NumPy expressions, one operation at a time."""
    shape = ch.contact.shape
    lateral = np.broadcast_to(ch.lateral, (*shape, 3))
    d = ch.headings - ch.coach_heading
    turn = np.arctan2(np.sin(d), np.cos(d))
    a = np.arcsin(np.clip(pv.tilt, -1.0, 1.0))
    rot = np.stack([turn * 0.0, turn * 0.0, turn * 1.0], axis=-1) - a[..., None] * lateral
    pivots = ch.st.pivots
    hip, ankle = pivots[..., 0, :], pivots[..., 4, :]
    arm = ankle - pv.at
    m = rotvec_matrices(rot)
    turned = np.stack([(m[..., i, 0] * arm[..., 0] + m[..., i, 2] * arm[..., 2])
                       + m[..., i, 1] * arm[..., 1] for i in range(3)], axis=-1)
    ank0 = pv.held + turned
    w = pv.weights[..., 0]
    up = (w[..., 0] * ch.anchors[..., 0, 2] + w[..., 1] * ch.anchors[..., 2, 2]
          + w[..., 2] * ch.anchors[..., 3, 2]) - pv.at[..., 2]
    soft = plan.FLATTEN_SOFTNESS
    read = numpy_rise_lift(ch, up)
    rise = plan.FLATTEN_PELVIS * ((softplus(read[..., 0], soft) + softplus(read[..., 1], soft))
                                  / 2.0)[..., None]
    rate_z = (lateral[..., 0] * (ank0[..., 1] - pv.held[..., 1])
              - lateral[..., 1] * (ank0[..., 0] - pv.held[..., 0]))
    short = (_norm(ankle - hip) - _norm(ank0 - hip)) - rise
    lift = softplus(-smooth_max(-up, -short, soft), soft)
    heel = 1.0 - w[..., 0]
    want = -plan.FLATTEN * lift * rate_z / (rate_z * rate_z + plan.FLATTEN_RATE ** 2) * (
        heel * heel)
    safe = np.where(np.abs(want) > 1e-9, want, 1e-9)
    sole = ch.sites[..., 3, :] - ch.sites[..., 0, :]
    pitch = sole[..., 2] / np.maximum(_norm(sole), 1e-9)
    to_flat = (np.arcsin(np.clip(pitch, -1.0, 1.0))
               - np.arcsin(np.clip(pv.untilted, -1.0, 1.0)))
    x = to_flat / safe
    beta = want * (softplus(x, plan.FLATTEN_CLAMP) - softplus(x - 1.0, plan.FLATTEN_CLAMP))
    # (the limit: FLATTEN_MAX blended to FLATTEN_FAST_MAX by fc, read from the stance)
    stance = np.broadcast_to(ch.pred.stance[..., None], shape)
    fc = (PAPER_LAWS.ds_slope - stance) / -PAPER_LAWS.ds_offset
    lo, hi = plan.FLATTEN_FAST_FC
    fast = smootherstep(np.clip((fc - lo) / (hi - lo), 0.0, 1.0))
    limit = plan.FLATTEN_MAX - (plan.FLATTEN_MAX - plan.FLATTEN_FAST_MAX) * fast
    landed = _landed(ch.sup.since)
    on = np.where(ch.contact, 1.0, 0.0)
    v = saturate(beta, limit) * landed * on
    rot = rot + v[..., None] * lateral
    # (the shank's share)
    h = ch.pred.heights[..., None]
    l1, l2 = ch.geo.thigh * h, ch.geo.shank * h
    fwd = np.stack([np.cos(ch.headings), np.sin(ch.headings)], axis=-1)
    raised = hip.copy()
    raised[..., 2] = hip[..., 2] + rise
    shank = _shank_angle(raised, ank0, fwd, l1, l2) - _shank_angle(hip, ankle, fwd, l1, l2)
    knee = ch.pred.q_coach[..., 3]
    bent = (smootherstep(_unit((knee - plan.SHANK_KNEE) / plan.SHANK_KNEE)) * landed) * on
    s = -(plan.SHANK_FOLLOW * bent * shank)
    if plan.SHANK_FOLLOW == 0.0:
        follow = np.zeros((*shape, 3))
    else:
        follow = np.stack([s * -np.sin(ch.headings), s * np.cos(ch.headings), s * 0.0], axis=-1)
    return np.asarray(rot + follow), np.asarray(up)


def random_chunk(rng: np.random.Generator, shape: tuple[int, ...]) -> tuple[Any, Any]:
    """A chunk's and a pivot's stand-ins of per-foot ``shape`` (F, ..., 2): the coach's ankle
    near its pivot, sunk pivots and turns inside and past the limit, NaN in a few values."""
    def nan(x: FloatArray, k: int = 1) -> FloatArray:
        x.reshape(-1)[rng.integers(0, x.size, k)] = np.nan
        return x

    walkers = shape[:-1]
    hip = rng.normal(scale=0.05, size=(*shape, 3)) + [0.0, 0.0, 0.9]
    pivots = rng.normal(scale=0.05, size=(*shape, 7, 3))
    pivots[..., 0, :] = hip
    pivots[..., 4, :] = hip + rng.normal(scale=0.05, size=(*shape, 3)) - [0.0, 0.0, 0.8]
    sites = nan(pivots[..., 4, None, :] + rng.normal(scale=0.08, size=(*shape, 4, 3)))
    anchors = sites + rng.normal(scale=0.01, size=sites.shape)
    weights = rng.dirichlet([1.0, 1.0, 1.0], size=shape)[..., None]
    weights.reshape(-1, 3)[rng.random(weights.size // 3) < 0.2] = [1.0, 0.0, 0.0]
    at = pivots[..., 4, :] + rng.normal(scale=0.05, size=(*shape, 3))
    at[..., 2] = anchors[..., 0, 2] - rng.uniform(-0.01, 0.04, size=shape)  # (sunk, mostly)
    since = rng.uniform(-0.05, 0.3, size=shape)
    since.reshape(-1)[:2] = [0.0, -0.0]
    fc = rng.uniform(0.3, 1.4, size=walkers)  # (the slow rise (RISE_LOW_FC) to the fast limit)
    stance = PAPER_LAWS.ds_slope + PAPER_LAWS.ds_offset * fc
    q = rng.uniform(0.0, 0.7, size=(*shape, 7))
    headings = rng.uniform(-4.0, 4.0, size=shape)
    coach = headings + rng.normal(scale=0.2, size=shape)  # (turned a little, or wrapped)
    foot_x = np.stack([np.cos(coach), np.sin(coach), rng.normal(scale=0.1, size=shape)], -1)
    chunk: Any = plan.Chunk  # (stand-ins for the prediction, supports and coach legs)
    ch = chunk(
        geo=LEG_GEOMETRY,
        pred=SimpleNamespace(stance=stance, heights=rng.uniform(1.5, 2.0, size=walkers),
                             q_coach=q),
        sup=SimpleNamespace(since=nan(since), contact=rng.random(shape) < 0.7),
        state=None, variant=plan.Variant(),
        st=SimpleNamespace(sites=sites, pivots=pivots,
                           foot_x=foot_x),
        anchors=anchors, headings=nan(headings))
    tilt = nan(rng.normal(scale=0.3, size=shape))
    tilt.reshape(-1)[:2] = [1.2, -1.5]
    pv = plan.Pivot(weights=weights, tilt=tilt, untilted=nan(rng.normal(scale=0.6, size=shape)),
                    at=at, held=at + rng.normal(scale=0.01, size=at.shape) + [0, 0, 0.04],
                    swung=np.ones(shape, dtype=bool))
    return ch, pv


def assert_turn_is_numpy(ch: Any, pv: Any) -> tuple[FloatArray, FloatArray]:
    rot, up = plan._turn_and_flatten(ch, pv)
    want_rot, want_up = numpy_turn(ch, pv)
    assert_same_bits(rot, want_rot)
    assert_same_bits(up, want_up)
    return rot, up


@pytest.mark.parametrize("shape", [(6, 5, 2), (40, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.filterwarnings("ignore:invalid value encountered")  # (NaN among the values)
def test_turn_is_the_numpy_expressions_to_the_bit(shape: tuple[int, ...]) -> None:
    rng = np.random.default_rng(18)
    for _ in range(10):
        assert_turn_is_numpy(*random_chunk(rng, shape))


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_random_chunks_meet_both_sides_of_each_branch(monkeypatch: pytest.MonkeyPatch) -> None:
    """Turns past and within 0.9 of the limit, limits at both ends of the blend, slopes
    beyond +-1, walks on both sides of the slow rise's gate, straight and bent knees on the
    floor, and no shank's share or slow rise at all."""
    rng = np.random.default_rng(18)
    ch, pv = random_chunk(rng, (6, 5, 2))
    import freewalk.walking.turn_kernel as turn_kernel

    seen: dict[str, Any] = {}
    real = turn_kernel.turn_flatten

    def spy(*args: Any) -> bool:
        out = bool(real(*args))
        seen["bend"], seen["work"], seen["out"] = args[-2], args[-1], out
        return out

    monkeypatch.setattr(turn_kernel, "turn_flatten", spy)
    assert_turn_is_numpy(ch, pv)
    beta, limit = seen["work"][..., 6], seen["work"][..., 7]
    over = np.abs(beta) > 0.9 * limit
    assert seen["out"] and over.any() and (~over & (np.abs(beta) > 1e-3)).any()
    assert np.isclose(limit, plan.FLATTEN_MAX).any() and np.isclose(
        limit, plan.FLATTEN_FAST_MAX).any()
    assert (np.abs(pv.tilt) > 1.0).any()
    fc = (PAPER_LAWS.ds_slope - ch.pred.stance) / -PAPER_LAWS.ds_offset
    assert (fc < plan.RISE_LOW_FC[0]).any() and (fc > plan.RISE_LOW_FC[1]).any()
    knee = ch.pred.q_coach[..., 3]
    assert (ch.contact & (knee < plan.SHANK_KNEE)).any() and (ch.contact & (knee > 0.4)).any()
    monkeypatch.setattr(plan, "SHANK_FOLLOW", 0.0)
    assert_turn_is_numpy(ch, pv)
    monkeypatch.setattr(plan, "RISE_LOW", 0.0)
    assert_turn_is_numpy(ch, pv)


@pytest.mark.parametrize("constraint", [3, 5])
def test_turn_of_real_walks_to_the_bit(constraint: int, monkeypatch: pytest.MonkeyPatch
                                       ) -> None:
    """Every chunk of a Walker's and a Crowd's walk (a VR change among them) at
    ``constraint`` (5: on the bumpy ramp)."""
    seen: list[tuple[Any, Any]] = []
    real = plan._turn_and_flatten

    def spy(ch: plan.Chunk, pv: plan.Pivot) -> Any:
        seen.append((ch, pv))
        return real(ch, pv)

    monkeypatch.setattr(plan, "_turn_and_flatten", spy)
    floor = ramp_and_bumps() if constraint == 5 else None
    w = Walker(1.3, constraint=constraint, seed=2, floor=floor)
    crowd = Crowd(4, vr=np.linspace(0.5, 2.0, 4), constraint=constraint, seed=3)
    for k in range(120):
        if k == 40:
            w.set_vr(2.2)
        w.step(1 / 60)
        crowd.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 240
    moved = 0
    for ch, pv in seen:
        rot, _ = assert_turn_is_numpy(ch, pv)
        moved += int(np.count_nonzero(np.abs(rot) > 1e-4))
    assert moved > 100
