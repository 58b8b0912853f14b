"""The compiled clock (walking/clock_kernel.py through walking/clock.py's ``advance`` and
``cycle_state``) against the walk motor's formulas (3.2, 3.3) and hand-worked cycle states."""

from __future__ import annotations

import numpy as np

from freewalk.checks import FloatArray
from freewalk.model.motor import free_gait
from freewalk.walking.clock import advance, cycle_state


def test_free_walk_at_unit_acceleration_integrates_to_the_closed_form() -> None:
    # VR(t) = t: free walking's fc = VR / LcR with LcR = 1.346 sqrt(VR) (3.2, 3.3) integrates
    # to t% = (2/3) VR^(3/2) / 1.346 = 0.495 VR^(3/2), and dR to VR^2 / 2
    dt, steps = 1e-3, 2000
    t = np.zeros(3)
    d_rel = np.zeros(3)
    d_pers = np.zeros(3)
    noise = np.zeros((3, 19))
    rates = np.tile(1.0 / np.linspace(0.2, 2.0, 19), (3, 1))
    vr0: FloatArray
    vr1: FloatArray
    for k in range(steps):
        vr0, vr1 = np.full(3, k * dt), np.full(3, (k + 1) * dt)
        fc0, fc1 = free_gait(vr0).fc, free_gait(vr1).fc
        t, d_rel, d_pers, noise = advance(dt, t, (fc0, fc1), d_rel, (vr0, vr1), d_pers,
                                          (2 * vr0, 2 * vr1), noise, (rates, rates))
    vr = steps * dt
    np.testing.assert_allclose(t, 2.0 / 3.0 * vr ** 1.5 / 1.346, rtol=1e-3)
    np.testing.assert_allclose(d_rel, vr ** 2 / 2, rtol=1e-9)
    np.testing.assert_allclose(d_pers, vr ** 2, rtol=1e-9)
    # a constant rate: its clock is the elapsed time over the smoothing
    np.testing.assert_allclose(noise, rates * steps * dt, rtol=1e-9)


def test_a_step_leaves_its_inputs_and_takes_a_shared_rate_table() -> None:
    t = np.array([0.25, 1.0])
    rate = np.full(19, 4.0)  # one table shared by both walkers
    out = advance(0.5, t, (np.ones(2), np.full(2, 3.0)), np.zeros(2), (np.ones(2), np.ones(2)),
                  np.zeros(2), (np.zeros(2), np.zeros(2)), np.zeros((2, 19)), (rate, rate))
    np.testing.assert_array_equal(out.t_pct, [0.25 + 0.5 * 2.0, 1.0 + 0.5 * 2.0])
    np.testing.assert_array_equal(out.noise_clock, np.full((2, 19), 2.0))
    np.testing.assert_array_equal(t, [0.25, 1.0])


def test_cycle_state_of_both_legs_by_hand() -> None:
    st = cycle_state(np.array([1.3, 0.05, 2.75, 0.62]), np.array([0.6, 0.6, 0.6, 0.62]))
    np.testing.assert_allclose(st.phase, [[0.3, 0.8], [0.05, 0.55], [0.75, 0.25],
                                          [0.62, 0.12]], atol=1e-12)
    assert st.support.tolist() == [[True, False], [True, True], [False, True], [False, True]]
    assert st.double_support.tolist() == [False, True, False, False]
    assert st.single_support.tolist() == [True, False, True, True]
