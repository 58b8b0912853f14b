"""Less to correct (issue 10): the calibrated walk motor's spatial law fitted to the measured
step lengths, and the fit's consistency term (``carry_legs``) that lets the stance leg carry
the body with a still foot. Measured on walked clips (the whole prediction, no correction),
against the measured data and the physics of a foot that does not slide."""

from __future__ import annotations

import json
from importlib import resources

import numpy as np
import pytest

from freewalk.errors import ParameterError, TableError
from freewalk.fitting.fit import fit_table
from freewalk.fitting.laws import fit_spatial
from freewalk.fitting.measured import group_vr, schwartz_curves, schwartz_spatiotemporal
from freewalk.fitting.validation import compare_curves
from freewalk.model.motor import LCR_COEF, PAPER_LAWS, MotorLaws
from freewalk.model.skeleton import JOINTS
from freewalk.model.trajectories import ControlTable, load_table
from freewalk.model.trajectories.table import table_from_dict
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.consistency import MID_STANCE, stance_drift
from freewalk.walking.schedule import parse_schedule

FPS = 120
HEIGHT = 1.75
TJ = 0.53 * HEIGHT


CYCLES = 6
"""Cycles walked per clip (the first is left out of the measures)."""


def _walk(vr: float, model: str | ControlTable = "calibrated") -> Motion:
    table = load_table(model) if isinstance(model, str) else model
    duration = max(5.0, CYCLES / float(table.laws.fc(vr)))
    return walk_clip(duration, FPS, vr=parse_schedule(vr), constraint=0, model=table,
                     height=HEIGHT)


def _ankle_drift(m: Motion, side: str = "Left") -> float:
    """The stance ankle's mean forward velocity over the mid-support (after the first
    cycle), as a fraction of the body's mean speed: from the joint positions alone."""
    ankle = m.positions[:, JOINTS.index(f"{side}Foot"), 0]
    v = np.gradient(ankle, 1.0 / FPS)
    body = np.gradient(m.root[:, 0], 1.0 / FPS)
    phase = m.pose.phase[:, 0 if side == "Left" else 1]
    settled = m.times > m.times[-1] / CYCLES
    mid = (phase > MID_STANCE[0]) & (phase < MID_STANCE[1]) & settled
    return float(v[mid].mean() / body[settled].mean())


def _fitted(carry_legs: bool) -> ControlTable:
    """The calibrated fit with the measured spatial law (and the consistency term)."""
    data = fit_table(schwartz_curves(), group_vr(HEIGHT),
                     schwartz_spatiotemporal()["foot_off_fraction"], name="measured law",
                     base=load_table("boulic1990"),
                     step_length=schwartz_spatiotemporal()["step_length_dimensionless"],
                     carry_legs=carry_legs)
    return table_from_dict(data)


@pytest.fixture(scope="module")
def measured_law() -> ControlTable:
    return _fitted(False)


@pytest.fixture(scope="module")
def carried() -> ControlTable:
    return _fitted(True)


@pytest.mark.parametrize("vr", [0.3, 0.6, 1.0, 1.4, 1.8, 2.5])
def test_carried_legs_keep_the_uncorrected_stance_foot_still(carried: ControlTable,
                                                             vr: float) -> None:
    # issue 10: without correction the stance ankle moved forward at 13-17 % of the body's
    # speed through mid-stance; the target is under 3 % at every VR
    m = _walk(vr, carried)
    for side in ("Left", "Right"):
        assert abs(_ankle_drift(m, side)) < 0.03


def test_carried_legs_stay_within_a_degree_of_the_measured_curves(carried: ControlTable
                                                                  ) -> None:
    # ... at the price of at most 1 deg more RMSE against the measured curves (Schwartz
    # 2008), measured on the clinical cycle, not on the fit's own residuals
    cols = ("hip_flexion", "knee_flexion", "ankle_dorsiflexion")
    before = compare_curves(load_table("calibrated"), columns=cols)
    after = compare_curves(carried, columns=cols)
    for g in before:
        for c in cols:
            assert after[g][c].rmse <= before[g][c].rmse + 1.0, (g, c)


def test_the_paper_table_is_left_as_published() -> None:
    # the paper's law and Appendix A's oscillation: its stance foot slides (-42 % of the
    # body's speed at VR 0.6, +12 % at VR 2.2, as measured before the calibrated law)
    assert _ankle_drift(_walk(0.6, "boulic1990")) < -0.3
    assert _ankle_drift(_walk(2.2, "boulic1990")) > 0.1


def test_the_model_level_drift_agrees_with_the_walked_clip() -> None:
    # freewalk.walking.consistency measures from the prediction's functions, the clip from the joint
    # positions of a walk: two routes to the same figure
    table = load_table("calibrated")
    for vr in (0.6, 1.4):
        assert stance_drift(table, vr).mean == pytest.approx(_ankle_drift(_walk(vr)), abs=0.01)


def test_the_fitted_law_walks_the_measured_step_lengths(measured_law: ControlTable) -> None:
    # each group's step length (Schwartz 2008, dimensionless, leg lengths) against the stride
    # the walk actually takes: the distance between two successive left heel strikes / 2
    measured = schwartz_spatiotemporal()["step_length_dimensionless"]
    assert measured_law.laws.lcr_coef == pytest.approx(1.311, abs=0.01)
    assert measured_law.laws.lcr_exponent == pytest.approx(0.4275, abs=0.01)
    for group, vr in group_vr(HEIGHT).items():
        m = _walk(vr, measured_law)
        phase = m.pose.phase[:, 0]
        strikes = np.flatnonzero(np.diff(phase) < -0.5) + 1
        stride = np.diff(m.root[strikes, 0]).mean() / TJ
        assert stride / 2.0 == pytest.approx(measured[group], rel=0.02), group
        # ... and the body's speed is still VR (the walk motor's input)
        assert np.diff(m.root[strikes, 0]).sum() / np.diff(m.times[strikes]).sum() == (
            pytest.approx(vr * TJ, rel=1e-3))


def test_the_shipped_tables_keep_the_paper_law() -> None:
    # (the calibrated table too: see docs/validation.md for why the measured law is not its
    # default yet)
    for name in ("boulic1990", "calibrated"):
        laws = load_table(name).laws
        assert (laws.lcr_coef, laws.lcr_exponent) == (LCR_COEF, 0.5)
    laws = load_table("boulic1990").laws
    vr = np.array([0.5, 1.0, 2.0])
    np.testing.assert_allclose(laws.lcr(vr), 1.346 * np.sqrt(vr))
    np.testing.assert_allclose(laws.fc(vr), np.sqrt(vr) / 1.346)
    np.testing.assert_allclose(laws.vr_of(laws.lcr(vr)), vr)


def test_fit_spatial_recovers_a_known_law() -> None:
    vrs = np.array([0.5, 0.9, 1.4, 1.8, 2.3])
    truth = MotorLaws(lcr_coef=1.2, lcr_exponent=0.45)
    fitted = fit_spatial(vrs, truth.lcr(vrs), PAPER_LAWS)
    assert fitted.lcr_coef == pytest.approx(1.2, abs=1e-4)
    assert fitted.lcr_exponent == pytest.approx(0.45, abs=1e-4)
    # one group: the coefficient only, the base's exponent
    one = fit_spatial(vrs[:1], truth.lcr(vrs[:1]), PAPER_LAWS)
    assert one.lcr_exponent == 0.5
    assert float(one.lcr(vrs[0])) == pytest.approx(float(truth.lcr(vrs[0])), rel=1e-4)
    with pytest.raises(ParameterError, match="step_length"):
        fit_spatial(vrs, 0.01 * vrs**2, PAPER_LAWS)


def _shipped() -> dict[str, object]:
    text = resources.files("freewalk.model.trajectories").joinpath("tables/calibrated.json")
    data: dict[str, object] = json.loads(text.read_text())
    return data


def test_tables_check_the_law_and_the_oscillation() -> None:
    bad = _shipped()
    bad["spatial"] = {"lcr_coef": 1.3, "lcr_exponent": 1.5}
    with pytest.raises(TableError, match=r"spatial.lcr_exponent=1.5 .*\[0.2, 0.8\]"):
        table_from_dict(bad)
    bad = _shipped()
    bad["spatial"] = [1.3, 0.4]
    with pytest.raises(TableError, match="temporal and spatial must be objects"):
        table_from_dict(bad)


def test_a_longer_cycle_than_the_law_allows_is_refused(measured_law: ControlTable) -> None:
    from freewalk.walking.crowd import Walker

    w = Walker(constraint=0, model=measured_law)
    top = measured_law.laws.lcr_max  # 2.096: LcR at VR 3 by the fitted law
    with pytest.raises(ParameterError, match=rf"LcR=2.2 .*\[0, {top:.4f}"):
        w.set_lcr(2.2)
    Walker(constraint=0).set_lcr(2.2)  # the paper's law goes to 2.33
