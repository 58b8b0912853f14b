"""The pelvis offset (plan._pelvis, compiled in pelvis_kernel's two passes about NumPy's
tanh) against the expressions it replaced, to the bit (NaN at the same places, the other
values' int64 views): the need's NumPy expressions, ``smooth.lowpass`` and
``smooth.lookahead`` as the plan called them, ``smooth_ramp``'s NumPy expression in each
rounded maximum, ``smooth.saturate`` and the smoothing's expressions. Random chunks with NaN
(with and without a batch axis, offsets within and beyond the saturation's knee, level and
uneven), each switch of the constants off in turn (the look-ahead, the rise filter, the
smoothing, its ease), and every chunk of real walks at constraints 3 and 5 (a Walker, and a
crowd at 3)."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import pytest
from same_bits import assert_same_bits
from test_pelvis_kernel import numpy_ramp_max, numpy_smoothed, numpy_timed_lowpass
from test_plan_pelvis_need import numpy_need, random_chunk

from freewalk.checks import FloatArray
from freewalk.model.floor import ramp_and_bumps
from freewalk.walking import plan
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.smooth import LOOKAHEAD_BINS, lookahead, lowpass, saturate, time_steps


def numpy_pelvis(ch: Any, tg: Any) -> tuple[Any, ...]:
    """``plan._pelvis`` before session 18, one array operation (or filter call) at a time."""
    st, times, steps = ch.state, ch.pred.time, ch.steps
    need, moves, limit = numpy_need(ch, tg)
    prefer, dz_filter = lowpass(moves, times, st.dz_filter, st.last_time, plan.DZ_TIME,
                                steps=steps)
    legs = numpy_ramp_max(need[..., 0], need[..., 1], plan.DZ_SOFTNESS)
    now = numpy_ramp_max(legs, prefer, plan.DZ_PREFER_SOFTNESS)
    ahead_on = plan.DZ_AHEAD > 0.0 and not ch.variant.uneven
    if ahead_on:
        ahead, table, last = lookahead(
            legs, prefer, ch.pred.cycle.phase[..., 0], times, st.need_table, st.need_last,
            st.last_time, plan.DZ_AHEAD_TIME, plan.DZ_AHEAD_SOFTNESS,
            plan.DZ_PREFER_SOFTNESS, plan.DZ_AHEAD, steps=steps)
        soft = -ahead
    else:
        soft, table, last = now, st.need_table, st.need_last
    dz, allowed = -saturate(soft, limit), -saturate(now, limit)
    dz, dz_rise = numpy_rise(ch, dz)
    if plan.DZ_SMOOTH_TIME > 0.0 and ahead_on:
        if plan.DZ_SMOOTH_EASE > 0.0:
            dz, dz_smooth, since = numpy_smoothed(ch, dz, allowed)
        else:
            tau, margin = plan._smooth_rows(ch)
            lagged, dz_smooth = numpy_timed_lowpass(dz, tau, st.dz_smooth, steps)
            r = plan.DZ_SMOOTH_ROUNDING
            cap = -numpy_ramp_max(-(allowed - margin), -(dz + plan.DZ_SMOOTH_LAG), r)
            dz = -numpy_ramp_max(-lagged, -cap, r)
            since = np.asarray(st.dz_smooth_since, dtype=np.float64)
            since = np.where(np.isnan(since), np.reshape(times, -1)[0], since)
    else:
        dz_smooth, since = st.dz_smooth, st.dz_smooth_since
    return dz, dz_filter, dz_rise, (dz_smooth, since), table, last


def numpy_rise(ch: Any, dz: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The rise filter with its time constant per frame and walker (``plan._rise_time``,
    session 23; none where DZ_RISE_TIME <= 0): :func:`test_pelvis_kernel.numpy_timed_lowpass`,
    its smooth minimum fed back."""
    if plan.DZ_RISE_TIME <= 0.0:
        return dz, ch.state.dz_rise
    return numpy_timed_lowpass(dz, plan._rise_time(ch), ch.state.dz_rise, ch.steps,
                               plan.DZ_RISE_SOFTNESS)


def assert_pelvis_is_numpy(ch: Any, tg: Any) -> None:
    want = numpy_pelvis(ch, tg)
    got = plan._pelvis(cast(plan.Chunk, ch), cast(plan.Targets, tg))
    flat = [*got[:3], *got[3], *got[4:]]
    for g, w in zip(flat, [*want[:3], *want[3], *want[4:]], strict=True):
        assert_same_bits(g, w)


def random_pelvis_chunk(rng: np.random.Generator, shape: tuple[int, ...], uneven: bool,
                        scale: float) -> tuple[Any, Any]:
    """:func:`test_plan_pelvis_need.random_chunk` with what the offset's filters and
    look-ahead read: times and their steps, the cycle's t%, carried states (NaN in some:
    a walk's first chunk), ``scale`` the spread of the hips' and ankles' heights (how far the
    offset reaches into the saturation)."""
    ch, tg = random_chunk(rng, shape, uneven)
    ch.hip[..., 2] *= scale
    tg.ankles[..., 2] *= scale
    frames, batch = shape[0], shape[1:-1]
    times = np.cumsum(rng.uniform(0.005, 0.02, size=frames)) + 1.0
    last_time = np.asarray(times[0] - 0.01 if rng.random() < 0.7 else np.nan)
    start = rng.uniform(0.0, 1.0) + np.arange(frames) * 0.03
    phase = start.reshape(frames, *(1,) * (len(shape) - 1)) + np.zeros(shape)
    phase = (phase + rng.uniform(0.0, 0.1, size=shape)) % 1.0

    def carried(*tail: int, nan: bool = True) -> FloatArray:
        x = rng.normal(scale=0.02, size=(*batch, *tail))
        if nan:
            x.reshape(-1)[rng.integers(0, x.size)] = np.nan
        return x

    table = carried(LOOKAHEAD_BINS)
    last = np.stack([rng.uniform(0.0, 1.0, size=batch), rng.normal(scale=0.02, size=batch)],
                    axis=-1)
    since = rng.uniform(0.5, 1.1, size=batch) if batch else np.asarray(rng.uniform(0.5, 1.1))
    if rng.random() < 0.5:
        since.reshape(-1)[0] = np.nan
    ch.pred.time = times
    ch.pred.cycle = SimpleNamespace(phase=phase)
    # (the support's share Ds% about the rise's band of cycle frequency, plan.DZ_RISE_MID_FC,
    # and the slow smoothing's, plan.DZ_SMOOTH_SLOW_FC, fc 0.3-1.5 Hz: outside them, on their
    # edges and inside)
    ch.pred.stance = rng.uniform(0.54, 0.71, size=shape[:-1])
    ch.steps = time_steps(times, frames, last_time)
    ch.state = SimpleNamespace(dz_filter=carried(2), need_last=last, dz_rise=carried(2),
                               dz_smooth=carried(2), need_table=table, dz_smooth_since=since,
                               last_time=last_time)
    return ch, tg


SWITCHES = [{}, {"DZ_AHEAD": 0.0}, {"DZ_RISE_TIME": 0.0}, {"DZ_SMOOTH_TIME": 0.0},
            {"DZ_SMOOTH_MARGIN_SLOW": 0.0},
            {"DZ_SMOOTH_EASE": 0.0}]


@pytest.mark.parametrize("shape", [(6, 2), (5, 7, 2), (1, 1, 2), (3, 2, 4, 2)])
@pytest.mark.parametrize("uneven", [False, True])
@pytest.mark.parametrize("switch", SWITCHES)
def test_pelvis_is_the_numpy_expressions_to_the_bit(
        shape: tuple[int, ...], uneven: bool, switch: dict[str, float],
        monkeypatch: pytest.MonkeyPatch) -> None:
    for name, value in switch.items():
        monkeypatch.setattr(plan, name, value)
    rng = np.random.default_rng(18)
    for scale in (0.02, 0.2, 1.0):
        for _ in range(4):
            assert_pelvis_is_numpy(*random_pelvis_chunk(rng, shape, uneven, scale))


def test_random_chunks_meet_both_sides_of_the_knee() -> None:
    """The saturation's argument within the knee and beyond it (the cases above)."""
    rng = np.random.default_rng(18)
    within = beyond = False
    for scale in (0.02, 0.2, 1.0):
        for _ in range(4):
            ch, tg = random_pelvis_chunk(rng, (5, 7, 2), False, scale)
            need, _, limit = numpy_need(ch, tg)
            over = np.abs(need) - 0.9 * limit[..., None]
            within |= bool((over < 0.0).any())
            beyond |= bool((over > 0.0).any())
    assert within and beyond


def test_the_ramps_power_is_numpys() -> None:
    """The compiled rounding's fourth power (``pow``) gives NumPy's ``u ** 4`` bits here, on
    every side of the rounding and for NaN: the premise of the kernel's same bits."""
    from freewalk.walking import pelvis_kernel

    rng = np.random.default_rng(4)
    w = 0.016
    x = np.concatenate([rng.uniform(-2 * w, 2 * w, 5000), [np.nan, w, -w, 0.0, -0.0]])
    got = np.array([pelvis_kernel._ramp(float(v), w) for v in x])
    u = np.clip((x / w + 1.0) * 0.5, 0.0, 1.0)
    assert_same_bits(got, np.where(x >= w, x, 2.0 * w * u ** 4 * (2.5 + u * (u - 3.0))))


@pytest.mark.parametrize("constraint", [3, 5])
def test_pelvis_of_real_walks_to_the_bit(constraint: int, monkeypatch: pytest.MonkeyPatch
                                         ) -> None:
    seen: list[tuple[plan.Chunk, plan.Targets]] = []
    real = plan._pelvis

    def spy(ch: plan.Chunk, tg: plan.Targets) -> Any:
        seen.append((ch, tg))
        return real(ch, tg)

    monkeypatch.setattr(plan, "_pelvis", spy)
    w = Walker(1.3, constraint=constraint, seed=2,
               floor=ramp_and_bumps() if constraint == 5 else None)
    crowd = Crowd(4, vr=np.linspace(0.5, 2.0, 4), constraint=constraint, seed=3) \
        if constraint == 3 else None
    for k in range(90):
        if k == 45:
            w.set_vr(2.2)
        w.step(1 / 60)
        if crowd is not None:
            crowd.step(1 / 60)
    monkeypatch.undo()
    assert len(seen) >= 90 and seen[0][0].variant.uneven == (constraint == 5)
    for ch, tg in seen:
        assert_pelvis_is_numpy(ch, tg)
