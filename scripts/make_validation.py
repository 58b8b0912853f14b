"""Generate docs/validation.md: both built-in tables against Schwartz 2008.

Usage (from the repository root)::

    .venv/bin/python scripts/make_validation.py [--check]

For every speed group (adult of 1.75 m, VR per ``freewalk.fitting.measured.group_vr``) the
model's left-leg cycle in clinical conventions is compared with the measured mean curve: RMSE
and Pearson correlation for hip flexion, knee flexion and ankle dorsiflexion (the targets)
and, for information, pelvis tilt / obliquity / rotation, foot progression and thorax
rotation (against trunk_rotation); the model's stance fraction against the measured foot-off
fraction. All numbers come from ``freewalk.fitting.validation``. With ``--check`` nothing is
written; the exit status says whether the page is up to date.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from freewalk.fitting.fit import fit_table
from freewalk.fitting.measured import (
    REFERENCE_HEIGHT,
    SPEED_GROUPS,
    group_vr,
    schwartz_curves,
    schwartz_spatiotemporal,
)
from freewalk.fitting.validation import (
    INFO_ANGLES,
    MEASURED_ANGLE,
    RMSE_TARGET_DEG,
    STANCE_TARGET,
    TARGET_ANGLES,
    CurveComparison,
    StanceComparison,
    check_targets,
    compare_curves,
    compare_stance,
)
from freewalk.model.motor import LCR_COEF, LEG_FRACTION
from freewalk.model.trajectories import ControlTable, load_table
from freewalk.model.trajectories.table import table_from_dict
from freewalk.walking.consistency import stance_drift

ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "docs" / "validation.md"
TABLES = ("calibrated", "boulic1990")


def _r(x: float) -> str:
    return "n/a" if math.isnan(x) else f"{x:.3f}"


def _angle_table(
    column: str, results: dict[str, dict[str, dict[str, CurveComparison]]]
) -> list[str]:
    head = "| group | VR | " + " | ".join(f"{t} RMSE | {t} r" for t in TABLES) + " |"
    lines = [head, "|" + "---|" * (2 + 2 * len(TABLES))]
    for g in SPEED_GROUPS:
        cells = []
        vr = results[TABLES[0]][g][column].vr
        for t in TABLES:
            c = results[t][g][column]
            cells += [f"{c.rmse:.2f}", _r(c.r)]
        lines.append(f"| {g} | {vr:.2f} | " + " | ".join(cells) + " |")
    return lines


def _stance_table(stance: dict[str, dict[str, StanceComparison]]) -> list[str]:
    head = "| group | VR | measured foot off | " + " | ".join(
        f"{t} Ds% | {t} residual" for t in TABLES) + " |"
    lines = [head, "|" + "---|" * (3 + 2 * len(TABLES))]
    for g in SPEED_GROUPS:
        first = stance[TABLES[0]][g]
        cells = []
        for t in TABLES:
            s = stance[t][g]
            cells += [f"{s.model:.3f}", f"{s.residual:+.3f}"]
        lines.append(f"| {g} | {first.vr:.2f} | {first.measured:.2f} | " + " | ".join(cells)
                     + " |")
    return lines


def _targets(name: str, table: ControlTable, curves: dict[str, dict[str, CurveComparison]],
             stance: dict[str, StanceComparison]) -> list[str]:
    check = check_targets(curves, stance)
    met = check.met
    lines = []
    for col in TARGET_ANGLES:
        word = "met" if met[col] else "NOT met"
        lines.append(f"- {name}, {col}: largest RMSE over the groups "
                     f"{check.worst_rmse[col]:.2f} deg (target <= {RMSE_TARGET_DEG:g}): "
                     f"**{word}**")
    word = "met" if met["stance_fraction"] else "NOT met"
    lines.append(f"- {name}, stance fraction: largest |model - measured| "
                 f"{check.worst_stance:.3f} (target <= {STANCE_TARGET:g}): **{word}**")
    laws = table.laws
    lines.append(f"- {name}: LcR = {laws.lcr_coef:.4f} VR^{laws.lcr_exponent:.4f}, "
                 f"Ds% = {laws.ds_slope:.4f} {laws.ds_offset:+.4f} fc, "
                 f"P = {table.pelvis_tilt_offset:.2f} deg, {len(table.vr_knots)} VR knots")
    return lines


def _fitted_variants() -> dict[str, ControlTable]:
    """The calibrated fit with the measured spatial law, without and with carried legs."""
    data = schwartz_spatiotemporal()
    out = {}
    for label, carry in (("measured law", False), ("carried legs", True)):
        fitted = fit_table(schwartz_curves(), group_vr(REFERENCE_HEIGHT),
                           data["foot_off_fraction"], name=label, base=load_table("boulic1990"),
                           step_length=data["step_length_dimensionless"], carry_legs=carry)
        out[label] = table_from_dict(fitted, label)
    return out


def _carried_table(tables: dict[str, ControlTable], vrs: dict[str, float]) -> list[str]:
    """Step length (3.2) and the stance ankle's drift (freewalk.walking.consistency) per group."""
    measured = schwartz_spatiotemporal()["step_length_dimensionless"]
    head = "| group | VR | measured step (Tj) | " + " | ".join(
        f"{t} step | {t} ankle drift" for t in tables) + " |"
    lines = [head, "|" + "---|" * (3 + 2 * len(tables))]
    for g in SPEED_GROUPS:
        cells = []
        for t in tables:
            step = float(tables[t].laws.lcr(vrs[g])) / 2.0
            drift = stance_drift(tables[t], vrs[g]).mean
            cells += [f"{step:.3f} ({step / measured[g] - 1.0:+.1%})", f"{drift:+.1%}"]
        lines.append(f"| {g} | {vrs[g]:.2f} | {measured[g]:.3f} | " + " | ".join(cells) + " |")
    return lines


def render() -> str:
    tables = {t: load_table(t) for t in TABLES}
    vrs = group_vr(REFERENCE_HEIGHT)
    curves = {t: compare_curves(tables[t], vrs=vrs) for t in TABLES}
    stance = {t: compare_stance(tables[t], vrs=vrs) for t in TABLES}
    out = _header(vrs)
    for t in TABLES:
        out += _targets(t, tables[t], curves[t], stance[t])
    out += _curve_sections(curves)
    out += _carried_section(tables, vrs)
    out += ["## Stance fraction", "",
            "Model: Ds% = Ds / Dc of the free gait at the group's VR (3.3); measured: "
            "foot_off_fraction.", ""] + _stance_table(stance) + [""]
    return "\n".join(out)


def _header(vrs: dict[str, float]) -> list[str]:
    """The page's title, data and model, and the targets' statement."""
    return [
        "# Validation against measured gait (Schwartz et al. 2008)",
        "",
        "<!-- generated by scripts/make_validation.py: do not edit by hand -->",
        "_This page is generated by scripts/make_validation.py from freewalk.fitting.validation; "
        "rerun it after changing a table (`make docs`)._",
        "",
        "Data: mean curves of the five self-selected speed groups of Schwartz, Rozumalski "
        "and Trost (2008), shipped in `freewalk/data` (CC BY-SA 4.0). The model is an adult "
        f"of {REFERENCE_HEIGHT:.2f} m walking freely at each group's VR = v^ sqrt(g / L), "
        f"L = {LEG_FRACTION:g} H: " + ", ".join(f"{g} {vrs[g]:.2f}" for g in SPEED_GROUPS) + ". "
        "Model curves: the left leg's cycle from heel strike in clinical conventions "
        "(`freewalk.fitting.clinical.clinical_cycle`), sampled on the data's cycle grid. RMSE in "
        "degrees; r is Pearson's correlation over the cycle.",
        "",
        "## Targets",
        "",
        f"The calibrated table must reach RMSE <= {RMSE_TARGET_DEG:g} deg for hip flexion, "
        "knee flexion and ankle dorsiflexion in every speed group, and a stance fraction "
        f"within {STANCE_TARGET:g} of the measured foot-off fraction. The paper's table is "
        "shown for reference (it has no target).",
        "",
    ]


def _curve_sections(curves: dict[str, dict[str, dict[str, CurveComparison]]]) -> list[str]:
    """One table per target curve, then per curve shown for information."""
    out = ["", "## Target curves", ""]
    for col in TARGET_ANGLES:
        out += [f"### {col}", ""] + _angle_table(col, curves) + [""]
    out += ["## Other curves (information only)", "",
            "These trajectories come from Appendix A (pelvis), the thorax torsion and the "
            "skeleton's forward kinematics (foot progression); the fit scales only the "
            "pelvis and thorax amplitudes.", ""]
    for col in INFO_ANGLES:
        measured = MEASURED_ANGLE.get(col, col)
        title = col if measured == col else f"{col} (against {measured})"
        out += [f"### {title}", ""] + _angle_table(col, curves) + [""]
    return out


def _carried_section(tables: dict[str, ControlTable], vrs: dict[str, float]) -> list[str]:
    """The fitted variants (measured spatial law, carried legs): text and table."""
    variants = _fitted_variants()
    laws = variants["measured law"].laws
    out = ["## Step length and a still stance foot", "",
            "Both shipped tables keep the paper's spatial law "
            f"LcR = {LCR_COEF:g} sqrt(VR) (3.2). The fit can give a table the law of the "
            "measured step lengths (`freewalk fit "
            "--step-length measured`, `fit_table(step_length=...)`; twice them, LcR being a "
            f"stride): LcR = {laws.lcr_coef:.4f} VR^{laws.lcr_exponent:.4f} on these data, "
            "steps within 1 % of the measured ones where the paper's law is 5-10 % long at "
            "the free to very fast speeds. It can also move the leg angles the least it can so "
            "that the stance ankle stays still (`--carry-legs`, `fit_table(carry_legs=True)`: "
            "a consistency term against the measured curves, at most 0.7 deg more RMSE). "
            "Ankle drift: the stance ankle's mean forward velocity over the mid-support "
            "(t% 0.15-0.45) as a fraction of the body's speed, without correction "
            "(`freewalk.walking.consistency.stance_drift`).", "",
            "Neither is the calibrated table's default yet, because the corrected walk "
            "(constraint 3, the default) measures further from the data with them: with the "
            "measured law, knee and ankle RMSE to the measured curves at the very fast speed "
            "5.8 -> 8.7 and 5.0 -> 7.6 deg, and the correction keeps the walk 5.7 deg from its "
            "coach at VR 2.5 (issue 4's target: 5); with the carried legs as well, knee 5.3 -> "
            "7.7 deg at the free speed. The correction's work is elsewhere: the foot's roll at "
            "landing and push-off, and the coach's toes 1-6 cm under the floor late in the "
            "support, not the mid-support drift. (Figures of issue 10's closing note, "
            "measured on 10 s clips at each group's VR.)", ""]
    return out + _carried_table({**tables, **variants}, vrs) + [""]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="do not write; fail if docs/validation.md differs")
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        same = OUTPUT.is_file() and OUTPUT.read_text() == text
        print(f"{OUTPUT}: {'up to date' if same else 'OUT OF DATE'}")
        return 0 if same else 1
    from freewalk.io.atomic import atomic_output

    OUTPUT.parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(OUTPUT) as tmp:
        tmp.write_text(text)
    print(OUTPUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
