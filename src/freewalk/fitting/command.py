"""The command ``freewalk fit CURVES.csv -o table.json``: fit a control-point table to
measured gait curves (:func:`freewalk.fitting.fit.fit_table`) and write it.

Every input is checked before the fit (the curves file, the GROUP=VALUE options, the
height, the output's extension and folder); the table is written atomically. Group names of
Schwartz 2008 get their VR, stance fraction and, with ``--step-length measured``, step
length from the shipped data.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from freewalk.checks import check_height
from freewalk.errors import ParameterError
from freewalk.fitting.fit import fit_table
from freewalk.fitting.measured import (
    CURVES_COLUMNS_TEXT,
    REFERENCE_HEIGHT,
    SPEED_GROUPS,
    GaitCurves,
    group_vr,
    read_curves_file,
    schwartz_spatiotemporal,
)
from freewalk.model.trajectories.table import load_table, write_table

FIT_BASE = "boulic1990"
"""Default table to start from: the paper's (Appendix B), so a fit re-estimates its
numbers and keeps its structure."""


def parse_assignments(text: str | None, option: str) -> dict[str, float]:
    """Parse ``GROUP=VALUE,GROUP=VALUE`` (the --vr and --stance options)."""
    out: dict[str, float] = {}
    if text is None:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        group, sep, value = item.partition("=")
        if not sep or not group.strip():
            raise ParameterError(option, item, "GROUP=NUMBER items separated by commas")
        try:
            out[group.strip()] = float(value)
        except ValueError as exc:
            raise ParameterError(f"{option} {group.strip()}", value, "a number") from exc
    return out


def add_fit_command(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``freewalk fit`` on an argparse subparsers object (handler in ``func``)."""
    p = subparsers.add_parser(
        "fit", help="fit a control-point table to measured gait curves (Appendix B), JSON"
    )
    p.add_argument("curves", help=f"CSV with columns {CURVES_COLUMNS_TEXT} (docs/formats.md)")
    p.add_argument("-o", "--output", required=True, help="FILE.json")
    p.add_argument("--vr", help="GROUP=VR,... (default for the Schwartz 2008 group names: "
                   "from the shipped spatio-temporal data at --height)")
    p.add_argument("--stance", help="GROUP=FRACTION,... measured stance fractions (default "
                   "for the Schwartz group names: the shipped foot-off fractions)")
    p.add_argument("--step-length", help="GROUP=LENGTH,... measured step lengths in leg "
                   "lengths, to fit the spatial law LcR = c VR^e (3.2); 'measured': the shipped "
                   "Schwartz 2008 ones for its group names (default: keep the base's law)")
    p.add_argument("--carry-legs", action="store_true",
                   help="move the hip, knee and ankle angles the least they can so that the "
                   "uncorrected stance foot stays still (freewalk.walking.consistency)")
    p.add_argument("--height", type=float, default=REFERENCE_HEIGHT,
                   help="body height H, m, for the default VRs (0.5..2.5)")
    p.add_argument("--name", help="name of the fitted table (default: the output's stem)")
    p.add_argument("--base", default=FIT_BASE,
                   help="table to start from and to keep the unfitted curves of")
    p.set_defaults(func=cmd_fit)


def _group_values(
    args: argparse.Namespace, groups: dict[str, GaitCurves], height: float
) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """The VR, stance fraction and step length of each group: the options', completed for
    the Schwartz 2008 group names by the shipped data; every group must end with a VR."""
    vr = parse_assignments(args.vr, "--vr")
    stance = parse_assignments(args.stance, "--stance")
    measured = args.step_length == "measured"
    steps = {} if measured else parse_assignments(args.step_length, "--step-length")
    schwartz_vr = group_vr(height)
    foot_off = schwartz_spatiotemporal().get("foot_off_fraction", {})
    measured_steps = schwartz_spatiotemporal().get("step_length_dimensionless", {})
    for g in (g for g in groups if g in SPEED_GROUPS):
        if g not in vr:
            vr[g] = schwartz_vr[g]
        if args.stance is None and g in foot_off:
            stance[g] = foot_off[g]
        if measured and g in measured_steps:
            steps[g] = measured_steps[g]
    for g in list(vr):
        if g not in groups:
            raise ParameterError(f"--vr {g}", vr[g], f"a group of the CSV: {sorted(groups)}")
    missing = sorted(g for g in groups if g not in vr)
    if missing:
        raise ParameterError(
            "--vr", ",".join(missing),
            "a VR for every group of the CSV; missing for " + ", ".join(missing),
        )
    return vr, stance, steps


def cmd_fit(args: argparse.Namespace) -> int:
    """``freewalk fit``: validate every input, fit, write the table atomically."""
    from freewalk.io.atomic import check_output

    height = float(check_height(args.height))
    out = check_output(args.output, (".json",))
    groups = read_curves_file(args.curves)
    vr, stance, steps = _group_values(args, groups, height)
    base = load_table(args.base)
    table = fit_table(
        groups, vr, stance or None, name=args.name or Path(out).stem, base=base,
        source=f"freewalk fit {Path(args.curves).name} (base {base.name})",
        step_length=steps or None, carry_legs=args.carry_legs,
    )
    write_table(table, out)
    for g, info in table["fit"]["groups"].items():
        errs = ", ".join(f"{a} {v:.2f}" for a, v in info["rmse_deg"].items())
        print(f"{g}: VR {info['vr']:.3f}, RMSE deg: {errs}")
    print(out)
    return 0
