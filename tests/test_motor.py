"""The walk motor against the paper's formulas (3.2, 3.3, 4.1)."""

from collections.abc import Callable

import numpy as np
import pytest

from freewalk.errors import FreewalkError, ParameterError
from freewalk.model.motor import (
    PAPER_LAWS,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
)

VR = np.array([0.1, 0.5, 0.9, 1.3, 1.7, 2.3, 3.0])


def test_free_gait_matches_paper_formulas() -> None:
    g = free_gait(VR)
    lcr = 1.346 * np.sqrt(VR)
    dc = lcr / VR
    np.testing.assert_allclose(g.lcr, lcr)
    np.testing.assert_allclose(g.dc, dc)
    np.testing.assert_allclose(g.fc, 1 / dc)
    np.testing.assert_allclose(g.lcr_width, 0.02 * VR + 0.05)
    np.testing.assert_allclose(g.foot_angle, -1.4 * VR + 8.5)
    np.testing.assert_allclose(g.ds, 0.752 * dc - 0.143)
    np.testing.assert_allclose(g.db, 0.248 * dc + 0.143)
    np.testing.assert_allclose(g.dds, 0.252 * dc - 0.143)
    np.testing.assert_allclose(g.ds + g.db, g.dc)


def test_physical_units_for_height() -> None:
    g = free_gait(1.4)
    p = g.physical(1.75)
    tj = 0.53 * 1.75
    assert p["leg_length_m"] == pytest.approx(tj)
    assert p["speed_m_s"] == pytest.approx(1.4 * tj)
    assert p["stride_m"] == pytest.approx(1.346 * np.sqrt(1.4) * tj)
    # cadence: two steps per cycle, per minute
    assert p["cadence_steps_min"] == pytest.approx(120 * np.sqrt(1.4) / 1.346)
    assert p["step_width_m"] == pytest.approx((0.02 * 1.4 + 0.05) * tj)


def test_standing_still_has_no_division_by_zero() -> None:
    with np.errstate(all="raise"):
        g = free_gait(0.0)
        assert g.fc == 0.0 and g.vr == 0.0 and g.lcr == 0.0
        assert np.isinf(g.dc)
        assert g.stance_fraction == pytest.approx(0.752)


def test_lcr_alone_holds_dc_and_adjusts_vr() -> None:
    base = free_gait(1.2)
    g = gait_from_lcr(1.8, base.fc)
    assert g.dc == pytest.approx(base.dc)
    assert g.vr == pytest.approx(1.8 / base.dc)
    assert g.vr_shape == pytest.approx((1.8 / 1.346) ** 2)


def test_dc_alone_holds_lcr_and_adjusts_vr() -> None:
    base = free_gait(1.2)
    g = gait_from_fc(fc_from_dc(2.0), base.lcr)
    assert g.lcr == pytest.approx(base.lcr)
    assert g.vr == pytest.approx(base.lcr / 2.0)
    # a decelerated free gait keeps the shape of the free gait with that cycle length
    assert g.vr_shape == pytest.approx(1.2)
    assert g.stance_fraction == pytest.approx(base.stance_fraction)


def test_lcr_and_dc_together() -> None:
    g = gait_from_lcr_fc(1.5, 1 / 1.25)
    assert g.vr == pytest.approx(1.5 / 1.25)


def test_freezing_with_fc_zero() -> None:
    base = free_gait(1.0)
    with np.errstate(all="raise"):
        g = gait_from_fc(0.0, base.lcr)
    assert g.vr == 0.0 and np.isinf(g.dc)
    assert g.vr_shape == pytest.approx(1.0)  # the pose is held, not sent to rest
    assert fc_from_dc(np.inf) == 0.0


def test_stance_fraction_is_that_of_paper_formula() -> None:
    fc = np.sqrt(VR) / 1.346
    np.testing.assert_allclose(
        PAPER_LAWS.stance_fraction(fc), (0.752 / fc - 0.143) * fc
    )


@pytest.mark.parametrize("bad", [np.nan, np.inf, -0.1, 3.01])
def test_bad_vr_is_refused_with_range(bad: float) -> None:
    with pytest.raises(ParameterError, match=r"VR=.*\[0, 3\]"):
        free_gait(bad)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: gait_from_lcr(np.nan, 1.0), "LcR"),
        (lambda: gait_from_lcr(-1.0, 1.0), "LcR"),
        (lambda: gait_from_lcr(2.4, 1.0), "LcR"),
        (lambda: gait_from_fc(-1.0, 1.0), "fc"),
        (lambda: gait_from_fc(np.inf, 1.0), "fc"),
        (lambda: fc_from_dc(0.01), "Dc"),
        (lambda: fc_from_dc(np.nan), "Dc"),
        (lambda: gait_from_lcr_fc(2.3, 4.0), "VR"),
    ],
)
def test_bad_entry_points_name_the_parameter(call: Callable[[], object], name: str) -> None:
    with pytest.raises(FreewalkError, match=name):
        call()
    assert issubclass(ParameterError, ValueError)
