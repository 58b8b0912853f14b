"""The work the IK solve leaves out (freewalk.walking.ik_kernel, session 20), checked bit for
bit against the solve that does all of it:

* the weights written once per row, not each iteration;
* the Jacobian's yaw row left out for a leg whose yaw weighs nothing;
* the part of dz's row of each leg's normal equations that nothing reads (its joints'
  columns) left out;
* the last forward kinematics of a chunk's solve writing only the sites and the cosines
  and sines, and no residuals after it.

The reference below is the damped iteration of 5.2 written out in Python, one step at a time,
from the kernels' unabridged pieces (every Jacobian row, every entry of each leg's system,
the weights and errors of every iteration, the whole forward kinematics at the end): the
skipping solve must give the same legs, pelvis offsets, misses, residuals and cosines and
sines, to the bit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.model.rotations import axis_rotation
from freewalk.walking import ik_kernel
from freewalk.walking.correct import LEG_GEOMETRY
from freewalk.walking.ik import LIMITS_DEG

N_ROWS, N_Q, KNEE = ik_kernel.N_ROWS, ik_kernel.N_Q, ik_kernel.KNEE
GEO = LEG_GEOMETRY.packed
LIMITS = np.ascontiguousarray(np.radians(LIMITS_DEG))
STIFFNESS = np.array([2.0, 1.0, 10.0, 1.0, 1.0, 10.0, 4.0])


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _rows(n: int, rng: np.random.Generator, crowd: bool) -> dict[str, FloatArray]:
    """``n`` rows of legs near a walk's and their tasks in the kernels' packing; ``crowd``:
    the weights a crowd's planned solve gives (points and roll; no height, pitch or yaw)."""
    root = rng.normal(size=(n, 3)) * 0.05 + [0.0, 0.0, 0.9]
    root_rot = np.ascontiguousarray(axis_rotation(2, rng.uniform(-3, 3, n)) @ axis_rotation(
        0, rng.uniform(-0.1, 0.1, n)))
    h = rng.uniform(1.5, 1.9, n)
    q_coach = np.radians(rng.uniform(-20.0, 60.0, (n, 2, N_Q)))
    q_coach[..., KNEE] = np.radians(rng.uniform(0.0, 40.0, (n, 2)))  # some straight knees
    sites = np.empty((2, 4, 3))
    point = np.empty((n, 2, 4, 3))
    scratch = (np.empty((2, 3, 3)), np.empty((2, N_Q, 3)), np.empty((2, N_Q, 3)))
    for r in range(n):
        ik_kernel.fk_row(GEO, root[r], root_rot[r], q_coach[r], h[r], sites, *scratch)
        point[r] = sites + rng.normal(size=(2, 4, 3)) * 0.03
    site_w = np.empty((n, 2, 4, 3))
    site_w[..., 0] = rng.uniform(0.5, 2.0, (n, 2, 4))
    site_w[..., 1] = rng.normal(size=(n, 2, 4)) * 0.03
    site_w[..., 2] = 0.0 if crowd else rng.uniform(0.0, 2.0, (n, 2, 4))
    heading = rng.uniform(-np.pi, np.pi, (n, 2))
    lateral = np.stack([-np.sin(heading), np.cos(heading), np.zeros((n, 2))], -1)
    foot = np.empty((n, 2, 6))
    foot[..., 0] = rng.normal(size=(n, 2)) * 0.1
    foot[..., 1] = 0.0 if crowd else rng.uniform(0.0, 1.0, (n, 2))
    # the yaw: weightless in a crowd, else on some legs only
    foot[..., 2] = 0.0 if crowd else rng.uniform(0.0, 1.0, (n, 2)) * (rng.uniform(
        size=(n, 2)) < 0.5)
    foot[..., 3] = rng.uniform(0.0, 1.0, (n, 2))
    foot[..., 4] = rng.normal(size=(n, 2)) * 0.05
    foot[..., 5] = 1.0
    return {"root": root, "root_rot": root_rot, "h": h, "q_coach": q_coach, "point": point,
            "site_w": site_w, "lateral": lateral, "foot": foot,
            "dz": rng.normal(size=n) * 0.005,
            "active": np.ones((n, 2)) if crowd else (rng.uniform(size=(n, 2)) < 0.8) * 1.0,
            "contact": (rng.uniform(size=(n, 2)) < 0.5) * 1.0}


def _params(allow_pelvis: bool, retry_miss: float, hold: bool) -> FloatArray:
    """The solve's settings (:func:`ik_kernel._frames_block`'s): 3 iterations, the last 2
    polishing, then 12 from the coach, the retry's 6."""
    return np.array([3, 2, 0.1, 0.02, 0.05, 1.0 if allow_pelvis else 0.0, 0.0424, 0.15, 0.02,
                     12, retry_miss, 6, 1.0 if hold else 0.0])


def _reference_row(t: dict[str, FloatArray], r: int, q_start: FloatArray, dz_start: float,
                   iterations: int, params: FloatArray, held: FloatArray
                   ) -> tuple[FloatArray, float, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Row ``r``'s solve with nothing left out: its legs, pelvis offset, final sites, errors,
    weights and cosines and sines."""
    polish, polish_damping = int(params[1]), params[2]
    lam2, attraction, allow_pelvis = params[3] ** 2, params[4], params[5] > 0.0
    q_step, h = params[7], t["h"][r]
    active = t["active"][r]
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, N_Q, 3)), np.empty((2, N_Q, 3))
    err, w, jac = np.empty((2, N_ROWS)), np.empty((2, N_ROWS)), np.empty((2, N_ROWS, N_Q + 1))
    m, c = np.empty((2, N_Q + 1, N_Q + 2)), np.empty(N_Q)
    rows, w_rows = np.empty((N_ROWS, N_Q + 2)), np.empty((N_ROWS, N_Q + 1))
    qn = np.array([[_clip(q_start[s, i], LIMITS[i, 0], LIMITS[i, 1]) for i in range(N_Q)]
                   for s in range(2)])
    dzn, scale = dz_start, 1.0
    lam2_dz = ik_kernel.PELVIS_DAMPING * lam2 if allow_pelvis else ik_kernel.PELVIS_LOCKED

    def legs(trig: FloatArray | None = None) -> None:
        lifted = t["root"][r] + [0.0, 0.0, dzn]
        ik_kernel.fk_row(GEO, lifted, t["root_rot"][r], qn, h, sites, frames, axes, pivots,
                         trig)
        ik_kernel.residuals_row(sites, frames, t["point"][r], t["site_w"][r], t["lateral"][r],
                                t["foot"][r], active, err, w)

    def systems() -> None:
        for s in range(2):
            ik_kernel._leg_system(jac[s], w[s], err[s], t["q_coach"][r, s], qn[s], STIFFNESS,
                                  lam2, scale, attraction, m[s], rows, w_rows)

    for it in range(iterations):
        if it == iterations - polish:
            attraction, scale, lam2_dz = 0.0, polish_damping, lam2_dz * polish_damping
        legs()
        ik_kernel.jacobian_row(sites, frames, axes, pivots, t["lateral"][r], t["foot"][r], jac)
        systems()
        z_z = -dzn / h * attraction
        x_z = ik_kernel._schur(m, lam2_dz, z_z, c)
        bound = [ik_kernel._knee_bound(m[s], x_z, held[s] * active[s], qn[s, KNEE], LIMITS,
                                       q_step) for s in range(2)]
        if not all(math.isnan(b) for b in bound):
            systems()
            for s in range(2):
                if not math.isnan(bound[s]):
                    m[s, KNEE] = 0.0
                    m[s, KNEE, KNEE] = 1.0
                    m[s, KNEE, N_Q + 1] = bound[s] - qn[s, KNEE]
            x_z = ik_kernel._schur(m, lam2_dz, z_z, c)
        for s in range(2):
            for i in range(N_Q):
                step = _clip(m[s, i, N_Q + 1] - m[s, i, N_Q] * x_z, -q_step, q_step)
                qn[s, i] = _clip(qn[s, i] + step * active[s], LIMITS[i, 0], LIMITS[i, 1])
        if allow_pelvis:
            limit = params[6] * h
            dzn = _clip(dzn + _clip(x_z, -params[8], params[8]), -limit, limit)
    trig = np.empty((2, N_Q, 2))
    legs(trig)
    return qn, dzn, sites.copy(), err, w, trig


def _reference_chunk(t: dict[str, FloatArray], frames: int, q_prev: FloatArray,
                     params: FloatArray) -> tuple[FloatArray, ...]:
    """:func:`ik_kernel._frames_block`'s chunk, each row by :func:`_reference_row`: the legs,
    pelvis offsets, misses and cosines and sines."""
    n, walkers = len(t["h"]), len(q_prev)
    q, dz, miss = np.empty((n, 2, N_Q)), np.empty(n), np.empty(n)
    trig = np.empty((n, 2, N_Q, 2))
    for b in range(walkers):
        start, warm = q_prev[b], bool(np.isfinite(q_prev[b]).all())
        for f in range(frames):
            r = f * walkers + b
            contact = t["contact"][r]
            held = (1.0 - contact) * params[12]
            if not warm:
                start = t["q_coach"][r]
            iterations = int(params[0] if warm else params[9])
            qr, dzr, sites, _, _, cs = _reference_row(t, r, start, t["dz"][r], iterations,
                                                      params, held)
            worst = float(np.max(np.abs(sites - t["point"][r])[contact > 0.0], initial=0.0))
            if worst > params[10]:
                qr, dzr, sites, _, _, cs = _reference_row(t, r, qr, dzr, int(params[11]),
                                                          params, held)
                worst = float(np.max(np.abs(sites - t["point"][r])[contact > 0.0],
                                     initial=0.0))
            q[r], dz[r], miss[r], trig[r] = qr, dzr, worst, cs
            start, warm = qr, True
    return q, dz, miss, trig


def _same_bits(a: FloatArray, b: FloatArray) -> bool:
    return a.shape == b.shape and np.array_equal(np.asarray(a).view(np.int64),
                                                 np.asarray(b).view(np.int64))


@pytest.mark.parametrize("crowd", [True, False])
@pytest.mark.parametrize("allow_pelvis", [False, True])
@pytest.mark.parametrize("retry_miss, hold", [(1e-3, True), (0.0, True), (math.inf, False)])
def test_the_chunk_solve_is_the_unabridged_iteration_bit_for_bit(
        crowd: bool, allow_pelvis: bool, retry_miss: float, hold: bool) -> None:
    rng = np.random.default_rng(20)
    frames, walkers = 3, 8
    t = _rows(frames * walkers, rng, crowd)
    q_prev = t["q_coach"][:walkers] + rng.normal(size=(walkers, 2, N_Q)) * 0.02
    q_prev[0] = np.nan  # a walker that starts from its coach
    params = _params(allow_pelvis, retry_miss, hold)
    n = frames * walkers
    q, dz, miss, trig = np.empty((n, 2, N_Q)), np.empty(n), np.empty(n), np.empty((n, 2, N_Q, 2))
    ik_kernel.solve_frames_rows(frames, GEO, t["root"], t["root_rot"], t["h"], t["q_coach"],
                                q_prev, t["dz"], t["active"], t["point"], t["site_w"],
                                t["lateral"], t["foot"], t["contact"], LIMITS, STIFFNESS,
                                params, q, dz, miss, trig)
    want = _reference_chunk(t, frames, q_prev, params)
    for got, ref, name in zip((q, dz, miss, trig), want, ("q", "dz", "miss", "trig"),
                              strict=True):
        assert _same_bits(got, ref), name
    # the cosines and sines are those of the legs' angles as their rotations take them
    sign = np.array([1.0, -1.0])[:, None]
    angles = np.stack([-sign[:, 0] * q[..., 0], -q[..., 1], sign[:, 0] * q[..., 2], q[..., 3],
                       -q[..., 4], -q[..., 5], -sign[:, 0] * q[..., 6]], -1)
    assert _same_bits(trig, np.stack([np.cos(angles), np.sin(angles)], -1))


@pytest.mark.parametrize("crowd", [True, False])
def test_the_rows_solve_is_the_unabridged_iteration_bit_for_bit(crowd: bool) -> None:
    rng = np.random.default_rng(21)
    n = 16
    t = _rows(n, rng, crowd)
    q_start = t["q_coach"] + rng.normal(size=(n, 2, N_Q)) * 0.05
    params = _params(True, math.inf, False)[:9].copy()
    params[0] = 6
    q, dz, residual = np.empty((n, 2, N_Q)), np.empty(n), np.empty(n)
    ik_kernel.solve_rows(GEO, t["root"], t["root_rot"], t["h"], t["q_coach"], q_start,
                         t["dz"], t["active"], t["point"], t["site_w"], t["lateral"], t["foot"],
                         LIMITS, STIFFNESS, params, q, dz, residual)
    for r in range(n):
        qr, dzr, _, err, w, _ = _reference_row(t, r, q_start[r], t["dz"][r], 6, params,
                                               np.zeros(2))
        assert _same_bits(q[r], qr) and _same_bits(dz[r:r + 1], np.array([dzr])), r
        worst = np.max(np.abs(err) * (w > 0.0))
        assert _same_bits(residual[r:r + 1], np.array([worst])), r


def test_the_yaw_row_is_left_out_only_where_it_weighs_nothing() -> None:
    rng = np.random.default_rng(22)
    t = _rows(4, rng, crowd=False)
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, N_Q, 3)), np.empty((2, N_Q, 3))
    for r in range(4):
        ik_kernel.fk_row(GEO, t["root"][r], t["root_rot"][r], t["q_coach"][r], t["h"][r],
                         sites, frames, axes, pivots)
        full, skipped = np.empty((2, N_ROWS, N_Q + 1)), np.full((2, N_ROWS, N_Q + 1), np.nan)
        w = np.ones((2, N_ROWS))
        w[0, 17] = 0.0  # the left yaw weighs nothing, the right does
        ik_kernel.jacobian_row(sites, frames, axes, pivots, t["lateral"][r], t["foot"][r], full)
        ik_kernel.jacobian_row(sites, frames, axes, pivots, t["lateral"][r], t["foot"][r],
                               skipped, w)
        assert np.all(skipped[0, 17] == 0.0)
        rest = np.ones((2, N_ROWS), dtype=bool)
        rest[0, 17] = False
        assert _same_bits(skipped[rest], full[rest])
        # the right yaw row is the rate of (f + blend (t - f)) . lateral, f and t the foot's
        # and toe segment's axes turning about each joint's axis (the toe turns only t)
        blend = t["foot"][r, 1, 3]
        rate_f = np.cross(axes[1], frames[1, 0])
        rate_f[ik_kernel.TOE] = 0.0
        rate_t = np.cross(axes[1], frames[1, 1])
        want = (rate_f + blend * (rate_t - rate_f)) @ t["lateral"][r, 1]
        np.testing.assert_allclose(skipped[1, 17, :N_Q], want, rtol=1e-12, atol=1e-15)


def test_a_legs_system_without_dz_row_leaves_only_its_unread_entries() -> None:
    rng = np.random.default_rng(23)
    t = _rows(3, rng, crowd=True)
    sites, frames = np.empty((2, 4, 3)), np.empty((2, 3, 3))
    axes, pivots = np.empty((2, N_Q, 3)), np.empty((2, N_Q, 3))
    jac, err, w = np.empty((2, N_ROWS, N_Q + 1)), np.empty((2, N_ROWS)), np.empty((2, N_ROWS))
    scratch = (np.empty((N_ROWS, N_Q + 2)), np.empty((N_ROWS, N_Q + 1)))
    for r in range(3):
        ik_kernel.fk_row(GEO, t["root"][r], t["root_rot"][r], t["q_coach"][r], t["h"][r],
                         sites, frames, axes, pivots)
        ik_kernel.residuals_row(sites, frames, t["point"][r], t["site_w"][r], t["lateral"][r],
                                t["foot"][r], t["active"][r], err, w)
        ik_kernel.jacobian_row(sites, frames, axes, pivots, t["lateral"][r], t["foot"][r], jac)
        for s in range(2):
            args = (jac[s], w[s], err[s], t["q_coach"][r, s], t["q_coach"][r, s] * 0.9,
                    STIFFNESS, 4e-4, 1.0, 0.05)
            full = np.full((N_Q + 1, N_Q + 2), np.nan)
            part = np.full((N_Q + 1, N_Q + 2), np.nan)
            ik_kernel._leg_system(*args, full, *scratch)
            ik_kernel._leg_system(*args, part, *scratch, False)
            assert np.all(np.isnan(part[N_Q, :N_Q])) and not np.any(np.isnan(full))
            assert _same_bits(part[:N_Q], full[:N_Q])
            assert _same_bits(part[N_Q, N_Q:], full[N_Q, N_Q:])
            # dz's own entries: J_dz^T W J_dz and J_dz^T W e, dz moving the sites' heights
            z = list(ik_kernel.DZ_ROWS)
            np.testing.assert_allclose(part[N_Q, N_Q:], [w[s, z].sum(), w[s, z] @ err[s, z]],
                                       rtol=1e-12)


def test_the_last_forward_kinematics_writes_the_sites_and_the_cosines_and_sines() -> None:
    rng = np.random.default_rng(24)
    t = _rows(2, rng, crowd=True)
    for r in range(2):
        full = [np.empty((2, 4, 3)), np.empty((2, 3, 3)), np.empty((2, N_Q, 3)),
                np.empty((2, N_Q, 3)), np.empty((2, N_Q, 2))]
        part = [np.full(a.shape, np.nan) for a in full]
        legs = (GEO, t["root"][r], t["root_rot"][r], t["q_coach"][r], t["h"][r])
        ik_kernel.fk_row(*legs, full[0], full[1], full[2], full[3], full[4])
        ik_kernel.fk_row(*legs, part[0], part[1], part[2], part[3], part[4], True)
        assert _same_bits(part[0], full[0]) and _same_bits(part[4], full[4])
        assert all(np.all(np.isnan(a)) for a in part[1:4])
