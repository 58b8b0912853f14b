"""The planned correction's compiled kernels (freewalk.walking.plan_kernel): the pivot of each
foot on the floor, its turn to the anchored heading and slope with the flattening, and a
foot's points turned rigidly.

They replaced NumPy expressions and must give the same plan to the bit (the golden exports
depend on it): each is checked against an independent NumPy reference written here (the
expressions of the planner before it was compiled, one array operation at a time) on the
chunks of real walks (constraints 3, 4 and 5, mandatory support phases, a crowd), and
against properties of the plan (the pivot's shares add up to 1; a foot has swung once it
left the floor and stays so; rotations by scipy)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from test_turn_kernel import numpy_rise_lift

from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.model.motor import PAPER_LAWS
from freewalk.model.rotations import rotvec_matrices
from freewalk.walking import plan as planner
from freewalk.walking import plan_kernel
from freewalk.walking.clip import walk_clip
from freewalk.walking.crowd import Crowd
from freewalk.walking.schedule import parse_schedule
from freewalk.walking.smooth import (
    saturate,
    sigmoid,
    smooth_max,
    smooth_ramp,
    smootherstep,
    softplus,
)


def unit_clamp(x: FloatArray, width: float) -> FloatArray:
    """x clamped to [0, 1], the corners rounded over ``width``: the flattening's saturation
    as the planner wrote it in NumPy before it was compiled (a difference of softplus)."""
    return np.asarray(softplus(x, width) - softplus(x - 1.0, width))


def _chunks(monkeypatch: pytest.MonkeyPatch, **settings: Any) -> list[planner.Chunk]:
    """The chunks the planner sees in a 3 s clip at 60 fps with ``settings``."""
    seen: list[planner.Chunk] = []
    real = planner._pivot

    def spy(ch: planner.Chunk) -> planner.Pivot:
        seen.append(ch)
        return real(ch)

    monkeypatch.setattr(planner, "_pivot", spy)
    walk_clip(3.0, 60, **settings)
    monkeypatch.undo()
    return seen


def _crowd_chunks(monkeypatch: pytest.MonkeyPatch) -> list[planner.Chunk]:
    seen: list[planner.Chunk] = []
    real = planner._pivot

    def spy(ch: planner.Chunk) -> planner.Pivot:
        seen.append(ch)
        return real(ch)

    crowd = Crowd(7, vr=np.linspace(0.4, 2.4, 7), lane=np.arange(7) * 0.8, constraint=3)
    monkeypatch.setattr(planner, "_pivot", spy)
    for _ in range(90):
        crowd.step(1 / 60)
    monkeypatch.undo()
    return seen[::10]


CASES: dict[str, dict[str, Any]] = {
    "constraint 3": {"vr": parse_schedule(1.4), "constraint": 3},
    "constraint 3, tired, fast": {"vr": parse_schedule(2.3), "constraint": 3, "style": "tired"},
    "constraint 4": {"vr": parse_schedule(1.0), "constraint": 4},
    "constraint 5, bumps": {"vr": parse_schedule(1.4), "constraint": 5,
                            "floor": ramp_and_bumps(0.1, 0.03)},
    "phases": {"vr": parse_schedule(1.2), "constraint": 2, "phases": True},
}


def _reference_pivot(ch: planner.Chunk) -> planner.Pivot:
    """The pivot, one NumPy operation at a time (the planner's expressions before they were
    compiled)."""
    st, phase, since, geo = ch.st, ch.pred.cycle.phase, ch.sup.since, ch.geo
    uneven = ch.variant.uneven
    sole = ch.anchors[..., 3, :] - ch.anchors[..., 0, :]
    slope = sole[..., 2] / np.maximum(np.linalg.norm(sole, axis=-1), 1e-9)
    tilt = slope if ch.variant.tilt else np.zeros_like(slope)
    if uneven and ch.variant.tilt:
        tilt = planner._slope_tilt(slope, planner._sole_pitch(ch.sites))
    untilted = slope - tilt
    w_heel = sigmoid((st.foot_x[..., 2] - untilted) / planner.PIVOT_BAND)
    w_ext = (1.0 - w_heel) * sigmoid(-(st.toe_x[..., 2] - untilted) / planner.PIVOT_BAND)
    on_heel = (1.0 - smootherstep(np.clip(since / planner.HEEL_HOLD, 0.0, 1.0))) * (
        st.foot_x[..., 2] > (0.0 if uneven else untilted))
    w_ext = w_ext * (1.0 - on_heel)
    w_heel = w_heel + (1.0 - w_heel) * on_heel
    to_site = np.stack([geo.heel_site, geo.toe], axis=-2)
    leg = (np.linalg.norm(geo.knee, axis=-1) + np.linalg.norm(geo.ankle, axis=-1))[:, None]
    reach_p = (leg + np.linalg.norm(to_site, axis=-1)) * ch.pred.heights[..., None, None]
    far = np.linalg.norm(ch.anchors[..., [0, 2], :] - ch.hip[..., None, :], axis=-1) / reach_p
    late = smootherstep(np.clip((phase - planner.LET_GO_PHASE) / planner.LET_GO_PHASE_BAND,
                                0.0, 1.0))
    keep = 1.0 - late[..., None] * smootherstep(
        np.clip((far - planner.LET_GO) / planner.LET_GO_BAND, 0.0, 1.0))
    w_ball = 1.0 - w_heel - w_ext
    w_ball, w_heel = w_ball + w_heel * (1.0 - keep[..., 0]), w_heel * keep[..., 0]
    w_ext, w_ball = w_ext + w_ball * (1.0 - keep[..., 1]), w_ball * keep[..., 1]
    wp = np.stack([w_heel, w_ball, w_ext], axis=-1)[..., None]
    fl, anchors, contact, state = ch.pred.floor, ch.anchors, ch.contact, ch.state
    piv = ch.sites[..., [0, 2, 3], :]
    gap = piv[..., 2] - fl.height(piv)
    held = anchors[..., [0, 2, 3], :].copy()
    prev_c = np.concatenate([state.contact[None], contact[:-1]], axis=0)
    swung = state.swung[None] | np.logical_or.accumulate(prev_c & ~contact, axis=0)
    # (the descent over LAND_EASE; the slowest walks' over LAND_EASE_SLOW, blended by a
    # smootherstep of fc over LAND_EASE_SLOW_FC, fc read from the support's share, session 20)
    fc = (PAPER_LAWS.ds_slope - ch.pred.stance) / -PAPER_LAWS.ds_offset
    lo, hi = planner.LAND_EASE_SLOW_FC
    slow = planner.LAND_EASE_SLOW_FLAT if ch.variant.flat else planner.LAND_EASE_SLOW
    share = 1.0 - smootherstep(np.clip((fc - lo) / (hi - lo), 0.0, 1.0))[..., None]
    land_ease = planner.LAND_EASE + (slow - planner.LAND_EASE) * share
    landed = smootherstep(np.clip(since / land_ease, 0.0, 1.0))
    down = np.where(swung, planner.SWING_LIFT, 0.0) * (1.0 - landed)
    raised = anchors[..., [0, 2, 3], 2] - fl.height(anchors[..., [0, 2, 3], :])
    above = smooth_max(gap, down[..., None] - raised,
                       planner.LAND_SOFTNESS * down[..., None] / planner.SWING_LIFT)
    if not ch.variant.phases:
        held[..., 2] += smooth_ramp(above, planner.PIVOT_HOVER)
    held_p = np.sum(wp * held, axis=-2)
    if not ch.variant.phases:
        # (a landed foot coming down keeps a share of its heel's lift beyond the shares' mean)
        lift = held[..., 2] - piv[..., 2]
        beyond = lift[..., 0] - np.sum(wp[..., 0] * lift, axis=-1)
        # (the slowest walks' larger share, narrower rounding and longer ease, session 21,
        # by the same gate; not for a foot laid flat)
        more = 0.0 if ch.variant.flat else 1.0
        w = planner.LAND_HEEL_ROUNDING + more * (
            planner.LAND_HEEL_ROUNDING_SLOW - planner.LAND_HEEL_ROUNDING) * share
        u = np.clip((beyond / w + 1.0) * 0.5, 0.0, 1.0)
        ramp = np.where(beyond >= w, beyond, 2.0 * w * ((u * u) * (u * u)) * (2.5 + u * (u - 3.0)))
        onset = planner.HEEL_HOLD if ch.variant.flat else planner.LAND_HEEL_TIME
        heel_ease = planner.LAND_EASE + more * (planner.LAND_EASE_SLOW - planner.LAND_EASE) * share
        ease = (1.0 - smootherstep(np.clip(since / heel_ease, 0.0, 1.0))) * smootherstep(
            np.clip(since / onset, 0.0, 1.0))
        part = planner.LAND_HEEL + more * (planner.LAND_HEEL_SLOW - planner.LAND_HEEL) * share
        held_p[..., 2] += part * np.where(contact & swung, ease, 0.0) * ramp
    return planner.Pivot(weights=wp, tilt=tilt, untilted=untilted, at=np.sum(wp * piv, axis=-2),
                   held=held_p, swung=swung)


def _reference_rotated(rot: FloatArray, a: FloatArray, p: FloatArray, c: FloatArray
                       ) -> FloatArray:
    return np.asarray(a + np.einsum("...ij,...j->...i", rotvec_matrices(rot), p - c))



def _reference_shank_follow(ch: planner.Chunk, ank0: FloatArray, up: FloatArray) -> FloatArray:
    """The foot's share of its shank's expected turn, one NumPy operation at a time."""
    geo, h = ch.geo, ch.pred.heights
    hip_t = ch.hip.copy()
    hip_t[..., 2] += planner.FLATTEN_PELVIS * np.mean(
        softplus(numpy_rise_lift(ch, up), planner.FLATTEN_SOFTNESS), axis=-1)[..., None]
    l1 = np.linalg.norm(geo.knee, axis=-1) * h[..., None]
    l2 = np.linalg.norm(geo.ankle, axis=-1) * h[..., None]
    fwd = np.stack([np.cos(ch.headings), np.sin(ch.headings)], axis=-1)

    def shank(hp: FloatArray, ak: FloatArray) -> FloatArray:
        v = ak - hp
        x = np.sum(v[..., :2] * fwd, axis=-1)
        z = v[..., 2]
        d = np.maximum(np.hypot(x, z), 1e-6)
        d = -smooth_max(-d, -planner.SHANK_CAP * (l1 + l2),
                        planner.SHANK_CAP_SOFTNESS * (l1 + l2))
        alpha = np.arccos(np.clip((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0))
        th = np.arctan2(x, -z) + alpha
        kx, kz = l1 * np.sin(th), -l1 * np.cos(th)
        return np.asarray(np.arctan2(x - kx, -(z - kz)))

    turn_s = shank(hip_t, ank0) - shank(ch.hip, ch.ankle)
    bent = smootherstep(np.clip((ch.pred.q_coach[..., 3] - planner.SHANK_KNEE)
                                / planner.SHANK_KNEE, 0.0, 1.0)) * ch.landed * ch.contact
    return np.asarray(-(planner.SHANK_FOLLOW * bent * turn_s)[..., None]
                      * planner._lateral(ch.headings))


def _reference_turn(ch: planner.Chunk, pv: planner.Pivot) -> tuple[FloatArray, FloatArray]:
    """The turn and flattening of a foot on the floor, one NumPy operation at a time."""
    st, lateral = ch.st, planner._lateral(ch.headings)
    coach_heading = np.arctan2(st.foot_x[..., 1], st.foot_x[..., 0])
    turn = np.angle(np.exp(1j * (ch.headings - coach_heading)))
    rot_s = turn[..., None] * np.array([0.0, 0.0, 1.0]) - np.arcsin(
        np.clip(pv.tilt, -1.0, 1.0))[..., None] * lateral
    coach_sole = ch.sites[..., 3, :] - ch.sites[..., 0, :]
    to_flat = np.arcsin(np.clip(coach_sole[..., 2] / np.maximum(
        np.linalg.norm(coach_sole, axis=-1), 1e-9), -1.0, 1.0)) - np.arcsin(
        np.clip(pv.untilted, -1.0, 1.0))
    ank0 = _reference_rotated(rot_s, pv.held, ch.ankle, pv.at)
    rate_z = np.cross(lateral, ank0 - pv.held)[..., 2]
    short = np.linalg.norm(ch.ankle - ch.hip, axis=-1) - np.linalg.norm(ank0 - ch.hip, axis=-1)
    up = np.sum(pv.weights[..., 0] * ch.anchors[..., [0, 2, 3], 2], axis=-1) - pv.at[..., 2]
    short = short - planner.FLATTEN_PELVIS * np.mean(
        softplus(numpy_rise_lift(ch, up), planner.FLATTEN_SOFTNESS), axis=-1)[..., None]
    lift = softplus(-smooth_max(-up, -short, planner.FLATTEN_SOFTNESS), planner.FLATTEN_SOFTNESS)
    want = -planner.FLATTEN * lift * rate_z / (rate_z * rate_z + planner.FLATTEN_RATE ** 2) * (
        1.0 - pv.heel) ** 2
    safe = np.where(np.abs(want) > 1e-9, want, 1e-9)
    beta = want * unit_clamp(to_flat / safe, planner.FLATTEN_CLAMP)
    # (the largest turn: FLATTEN_MAX, blended to FLATTEN_FAST_MAX over the cycle frequencies
    # FLATTEN_FAST_FC, fc read from the support's share Ds% = a + b fc, session 17)
    fc = (PAPER_LAWS.ds_slope - ch.pred.stance) / -PAPER_LAWS.ds_offset
    lo, hi = planner.FLATTEN_FAST_FC
    fast = smootherstep(np.clip((fc - lo) / (hi - lo), 0.0, 1.0))[..., None]
    limit = planner.FLATTEN_MAX - (planner.FLATTEN_MAX - planner.FLATTEN_FAST_MAX) * fast
    beta = saturate(beta, np.broadcast_to(limit, beta.shape)) * ch.landed * ch.contact
    rot_s = rot_s + beta[..., None] * lateral
    return rot_s + _reference_shank_follow(ch, ank0, up), up


def _same_pivot(ch: planner.Chunk) -> planner.Pivot:
    pv, ref = planner._pivot(ch), _reference_pivot(ch)
    for name in ("weights", "tilt", "untilted", "at", "held", "swung"):
        got, want = getattr(pv, name), getattr(ref, name)
        assert got.shape == want.shape, name
        assert np.array_equal(got, want), name
    return pv


@pytest.mark.parametrize("case", sorted(CASES))
def test_pivot_and_turn_as_numpy(case: str, monkeypatch: pytest.MonkeyPatch) -> None:
    chunks = _chunks(monkeypatch, **CASES[case])
    assert chunks
    for ch in chunks:
        pv = _same_pivot(ch)
        rot, up = planner._turn_and_flatten(ch, pv)
        rot_ref, up_ref = _reference_turn(ch, pv)
        assert np.array_equal(rot, rot_ref)
        assert np.array_equal(up, up_ref)


def test_crowd_chunks_as_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    for ch in _crowd_chunks(monkeypatch):
        assert ch.contact.shape == (1, 7, 2)
        pv = _same_pivot(ch)
        rot, up = planner._turn_and_flatten(ch, pv)
        rot_ref, up_ref = _reference_turn(ch, pv)
        assert np.array_equal(rot, rot_ref) and np.array_equal(up, up_ref)



def _reference_stretch(ch: planner.Chunk, pv: planner.Pivot, rot_s: FloatArray
                       ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The stretched leg's roll onto the toes, one NumPy operation at a time; with the pitch."""
    full, lateral = ch.full, planner._lateral(ch.headings)
    ank = _reference_rotated(rot_s, pv.held, ch.ankle, pv.at)
    hip_up = ch.hip.copy()
    if ch.variant.uneven:
        # (each coach point's depth under the floor, rounded tail-less: session 15)
        depth = smooth_ramp(ch.pred.floor.height(ch.sites) - ch.sites[..., 2],
                            planner.RIDE_ROUNDING)
        hip_up[..., 2] += planner.RIDE * np.mean(depth, axis=(-2, -1))[..., None]
    arm = ank - hip_up
    dist = np.linalg.norm(arm, axis=-1)
    rate_b = np.sum(arm / dist[..., None] * np.cross(lateral, ank - pv.held), axis=-1)
    excess = softplus(dist - smooth_max(planner.STRETCH * full,
                                        np.linalg.norm(ch.ankle - ch.hip, axis=-1),
                                        planner.STRETCH_ROUNDING),
                      planner._stretch_softness(ch))
    pitch = np.clip(excess / np.maximum(-rate_b, planner.STRETCH_MIN_RATE * full), 0.0,
                    planner.STRETCH_MAX_PITCH) * (1.0 - pv.stretch_shares[..., 0]) ** 2
    # (the heel's share the stretch reads: the pivot's, held back in a slow walk's loading
    # response, session 21; the gate's values by hand in test_smooth_correction.py)
    ball_t = _reference_rotated(rot_s, pv.held, ch.ball, pv.at)
    tip_t = _reference_rotated(rot_s, pv.held, ch.sites[..., 3, :], pv.at)
    share = (pv.extremity / np.maximum(pv.ball + pv.extremity, 1e-9))[..., None]
    about = ball_t + share * (tip_t - ball_t)
    d_s = _reference_rotated(pitch[..., None] * lateral, about, ball_t, about) - ch.ball
    return d_s, rot_s + pitch[..., None] * lateral, pitch


def test_stretch_as_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    pitched = 0
    chunks = [ch for case in sorted(CASES) for ch in _chunks(monkeypatch, **CASES[case])]
    for ch in chunks + _crowd_chunks(monkeypatch):
        pv = planner._pivot(ch)
        rot_s, _ = planner._turn_and_flatten(ch, pv)
        d_s, rot = planner._stretch(ch, pv, rot_s)
        d_ref, rot_ref, pitch = _reference_stretch(ch, pv, rot_s)
        assert np.array_equal(d_s, d_ref) and np.array_equal(rot, rot_ref)
        pitched += int(np.count_nonzero(pitch > 1e-4))
    # (the walks stretch their legs: the roll onto the toes is taken, not only its absence)
    assert pitched > 10



def _reference_release(ch: planner.Chunk, off_s: FloatArray) -> planner.Release:
    """The take-off of each foot, one NumPy operation at a time."""
    state, phase, contact = ch.state, ch.pred.cycle.phase, ch.contact
    prev_off = np.concatenate([state.last_offset[None], off_s[:-1]], axis=0)
    prev_phase = np.concatenate([state.last_phase[None], phase[:-1]], axis=0)
    prev_contact = np.concatenate([state.contact[None], contact[:-1]], axis=0)
    dphi = np.mod(phase - prev_phase, 1.0)
    ok = prev_contact & contact & (dphi > 1e-6) & (dphi < planner.MAX_RATE_STEP)
    rate = np.where(ok[..., None], (off_s - prev_off) / np.where(ok, dphi, 1.0)[..., None],
                    0.0)
    idx = np.arange(contact.shape[0]).reshape((-1,) + (1,) * (contact.ndim - 1))
    k_last = np.maximum.accumulate(np.where(contact, idx, -1), axis=0)
    seen = k_last >= 0
    pick = np.maximum(k_last, 0)
    r_off = np.where(seen[..., None], np.take_along_axis(off_s, pick[..., None], axis=0),
                     state.release_offset[None])
    r_rate = np.where(seen[..., None], np.take_along_axis(rate, pick[..., None], axis=0),
                      state.release_rate[None])
    r_phase = np.where(seen, np.take_along_axis(phase, pick, axis=0), state.release_phase[None])
    slow = planner.RELEASE_SPAN if ch.variant.uneven else planner.RELEASE_SPAN_SLOW
    share = planner.RELEASE_SPAN + (slow - planner.RELEASE_SPAN) * planner._release_gate(ch)
    span = np.maximum(share * (planner.LAND_PHASE - r_phase), planner.MIN_RELEASE)
    u = np.clip(np.mod(phase - r_phase, 1.0) / span, 0.0, 1.0)
    u = np.where(r_phase < 0.0, 1.0, u)
    part = np.clip(np.mod(phase - r_phase, 1.0)
                   / np.maximum(planner.LAND_PHASE - r_phase, planner.MIN_SWING_LEFT), 0.0, 1.0)
    return planner.Release(offset=r_off, rate=r_rate, phase=r_phase, progress=u, seen=seen,
                           part=part)


def test_release_as_numpy(monkeypatch: pytest.MonkeyPatch) -> None:
    rated = 0
    chunks = [ch for case in sorted(CASES) for ch in _chunks(monkeypatch, **CASES[case])]
    for ch in chunks + _crowd_chunks(monkeypatch):
        off_s = planner._stance_offset(ch, planner._pivot(ch))[0]
        rel, ref = planner._release(ch, off_s), _reference_release(ch, off_s)
        for name in ("offset", "rate", "phase", "progress", "seen", "part"):
            got, want = getattr(rel, name), getattr(ref, name)
            assert got.shape == want.shape and np.array_equal(got, want), name
        rated += int(np.count_nonzero(rel.rate))
    # (take-offs with a rate and fading swings: not only the carried state)
    assert rated > 100


def test_pivot_shares_and_swing(monkeypatch: pytest.MonkeyPatch) -> None:
    (ch, *_) = _chunks(monkeypatch, vr=parse_schedule(1.4), constraint=3)
    pv = planner._pivot(ch)
    w = pv.weights[..., 0]
    np.testing.assert_allclose(w.sum(axis=-1), 1.0, rtol=0, atol=1e-12)
    assert (w >= -1e-12).all() and (w <= 1.0 + 1e-12).all()
    # (the pivot is the shares' blend of heel, ball and extremity of the coach foot)
    np.testing.assert_allclose(pv.at, np.einsum("...k,...kc->...c", w,
                                                ch.sites[..., [0, 2, 3], :]),
                               rtol=0, atol=1e-12)
    # (the walk starts on both feet: a foot has swung from the frame after its first
    # contact ends, and stays so)
    left = ch.contact & ~np.roll(ch.contact, -1, axis=0)
    left[-1] = False
    for s in range(2):
        first = int(np.argmax(left[:, s]))
        assert left[first, s]
        assert not pv.swung[: first + 1, s].any()
        assert pv.swung[first + 1:, s].all()


def test_rotated_as_scipy() -> None:
    rng = np.random.default_rng(4)
    rot = rng.normal(size=(300, 2, 3)) * np.array([1.0, 1e-2, 1e-4])[:, None, None].repeat(
        100, axis=0)
    rot[:3] = 0.0
    a, p, c = (rng.normal(size=(300, 2, 3)) for _ in range(3))
    got = planner._rotated(rot, a, p, c)
    assert np.array_equal(got, _reference_rotated(rot, a, p, c))
    want = a + Rotation.from_rotvec(rot.reshape(-1, 3)).apply((p - c).reshape(-1, 3)
                                                              ).reshape(p.shape)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)
    # (broadcast: one centre for every row; a quarter turn about z)
    quarter = planner._rotated(np.array([0.0, 0.0, np.pi / 2]), np.zeros((4, 3)),
                         np.eye(3)[[0, 1, 2, 0]], np.zeros(3))
    np.testing.assert_allclose(quarter, [[0, 1, 0], [-1, 0, 0], [0, 0, 1], [0, 1, 0]],
                               rtol=0, atol=1e-15)



def test_rotated_points_as_the_targets_einsum() -> None:
    # a foot's four points turned by one rotation per foot (broadcast over the points), as the
    # targets' ``np.einsum("...ij,...kj->...ki", ...)`` of scipy's matrices gives them
    rng = np.random.default_rng(7)
    rot = rng.normal(size=(10_000, 3)) * rng.choice([1.0, 1e-2, 1e-4], size=(10_000, 1))
    base, ball = rng.normal(size=(10_000, 3)), rng.normal(size=(10_000, 3))
    sites = rng.normal(size=(10_000, 4, 3))
    got = planner._rotated(rot[:, None, :], base[:, None, :], sites, ball[:, None, :])
    want = base[:, None, :] + np.einsum("...ij,...kj->...ki", rotvec_matrices(rot),
                                        sites - ball[:, None, :])
    assert np.array_equal(got, want)
    # (the matrix once per foot: the same bits; broadcast, one rotation for all feet)
    assert np.array_equal(planner._rotated_points(rot, base, sites, ball), want)
    assert np.array_equal(planner._rotated_points(rot[0], base, sites, ball),
                          planner._rotated(rot[0], base[:, None, :], sites, ball[:, None, :]))
    # (a turn about the vertical through the ball: each point keeps its height and its
    # distance from the ball's vertical, and the ball goes to ``base``)
    yaw = np.array([0.0, 0.0, 0.7])
    pts = planner._rotated(yaw, np.zeros(3), sites[:5], np.zeros(3))
    np.testing.assert_allclose(pts[..., 2], sites[:5, :, 2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.hypot(pts[..., 0], pts[..., 1]),
                               np.hypot(sites[:5, :, 0], sites[:5, :, 1]), rtol=0, atol=1e-14)
    assert np.array_equal(planner._rotated(yaw, base[0], ball[0], ball[0]), base[0])


def _reference_rest_fix(x: FloatArray, deficit: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The rest fix's Newton iterations, one NumPy operation at a time."""
    lam = np.zeros(deficit.shape[:-1])
    th = np.zeros(deficit.shape[:-1])
    w = planner.REST_SOFTNESS
    for _ in range(int(planner.REST_NEWTON)):
        r = deficit - lam[..., None] - th[..., None] * x
        sp = softplus(r, w)
        d1 = sigmoid(r / w)
        d2 = d1 * (1.0 - d1) / w
        k = planner.REST_STIFFNESS * (d1 * d1 + sp * d2)
        g_l = lam - planner.REST_STIFFNESS * np.sum(sp * d1, axis=-1)
        g_t = planner.REST_LEVER ** 2 * th - planner.REST_STIFFNESS * np.sum(sp * d1 * x, axis=-1)
        h_ll = 1.0 + np.sum(k, axis=-1)
        h_lt = np.sum(k * x, axis=-1)
        h_tt = planner.REST_LEVER ** 2 + np.sum(k * x * x, axis=-1)
        det = h_ll * h_tt - h_lt * h_lt
        lam = lam - (h_tt * g_l - h_lt * g_t) / det
        th = th - (h_ll * g_t - h_lt * g_l) / det
    return lam, th


def test_rest_fix_as_numpy_and_its_aim() -> None:
    rng = np.random.default_rng(6)
    # (a foot's four points from 5 cm behind its pivot to 20 cm ahead, from 1 cm under the
    # floor to 1 cm above it; rows of frames and feet)
    x = np.sort(rng.uniform(-0.05, 0.2, size=(400, 2, 4)), axis=-1)
    deficit = rng.uniform(-0.01, 0.01, size=(400, 2, 4))
    lam, th = planner._rest_fix(x, deficit)
    lam_ref, th_ref = _reference_rest_fix(x, deficit)
    assert lam.shape == th.shape == (400, 2)
    assert np.array_equal(lam, lam_ref) and np.array_equal(th, th_ref)
    # (its aim: every point ends at most a few hundredths of a millimetre under the floor;
    # a foot with every point 5 mm or more above it is not moved)
    left = deficit - lam[..., None] - th[..., None] * x
    assert left.max() < 1e-4
    above = planner._rest_fix(x, -0.005 - np.abs(deficit))
    np.testing.assert_allclose(above, 0.0, rtol=0, atol=1e-12)
    # (one point 10 mm under, at the pivot: lifted by it (within 0.1 mm), hardly turned)
    one = np.array([[0.0, 0.05, 0.1, 0.15]]), np.array([[0.01, -0.02, -0.02, -0.02]])
    lam_1, th_1 = planner._rest_fix(*one)
    assert abs(lam_1[0] - 0.01) < 1e-4 and abs(th_1[0]) < 0.01


def test_composed_as_scipy() -> None:
    rng = np.random.default_rng(8)
    first = rng.normal(size=(500, 2, 3)) * 0.3
    then = rng.normal(size=(500, 2, 3))
    first[:5] = 0.0
    then[5:10] = 1e-5 * then[5:10]
    got = planner._composed(first, then)
    both = Rotation.from_rotvec(first.reshape(-1, 3)) * Rotation.from_rotvec(then.reshape(-1, 3))
    assert np.array_equal(got, Rotation.from_matrix(
        np.einsum("...ij,...jk->...ik", rotvec_matrices(first), rotvec_matrices(then))
        .reshape(-1, 3, 3)).as_rotvec().reshape(got.shape))
    np.testing.assert_allclose(got, both.as_rotvec().reshape(got.shape), rtol=0, atol=1e-12)
    # (two turns about the vertical add up; past pi the vector is the canonical one)
    z = planner._composed(np.array([0.0, 0.0, 0.4]), np.array([[0.0, 0.0, 0.5],
                                                                [0.0, 0.0, 3.0]]))
    np.testing.assert_allclose(z, [[0.0, 0.0, 0.9], [0.0, 0.0, 3.4 - 2 * np.pi]], rtol=0,
                               atol=1e-14)


def test_the_kernels_maximum_is_numpys_to_the_sign_of_zero() -> None:
    """``plan_kernel._maximum`` (which the compiled plan terms share) against ``np.maximum``:
    of two equal values the second, NaN from either side."""
    for a, b in ((0.0, -0.0), (-0.0, 0.0), (1.0, np.nan), (np.nan, 1.0), (2.0, 1.0),
                 (1.0, 2.0), (-3.0, -3.0)):
        got, want = plan_kernel._maximum(a, b), float(np.maximum(a, b))
        assert (np.isnan(got) and np.isnan(want)) or (
            got == want and np.copysign(1.0, got) == np.copysign(1.0, want)), (a, b)
