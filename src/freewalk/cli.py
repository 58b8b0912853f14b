"""The ``freewalk`` command (contracts in shared/DESIGN.md).

Every bad input is a :class:`~freewalk.errors.FreewalkError`: the command prints it on one
line and exits with status 2, before any output file is touched.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .checks import check_height, check_range
from .correct import SUPPORT_MODES
from .errors import FreewalkError, ParameterError
from .io.atomic import atomic_output, check_output
from .motor import (
    Gait,
    check_fc,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
)
from .trajectories import ControlTable, load_table

Handler = Callable[[argparse.Namespace], int]


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def gait_summary(gait: Gait, height: float) -> dict[str, float | None]:
    """The ``freewalk gait --json`` object for a scalar gait."""
    phys = gait.physical(height)
    values = {
        "vr": gait.vr,
        "lcr": gait.lcr,
        "lcr_width": gait.lcr_width,
        "foot_angle_deg": gait.foot_angle,
        "dc_s": gait.dc,
        "ds_s": gait.ds,
        "db_s": gait.db,
        "dds_s": gait.dds,
        "fc_hz": gait.fc,
        "stance_fraction": gait.stance_fraction,
        "speed_m_s": phys["speed_m_s"],
        "stride_m": phys["stride_m"],
        "cadence_steps_min": phys["cadence_steps_min"],
        "leg_length_m": phys["leg_length_m"],
    }
    return {k: _finite_or_none(float(v)) for k, v in values.items()}


def _motor(args: argparse.Namespace) -> Gait:
    """Apply the walk motor's entry points with the paper's priorities (4.1)."""
    table = load_table(args.model)
    temporal = table.temporal
    fc = None
    if args.dc is not None and args.fc is not None:
        raise ParameterError("Dc", args.dc, "either --dc or --fc, not both")
    if args.dc is not None:
        fc = fc_from_dc(args.dc)
    elif args.fc is not None:
        fc = check_fc(args.fc)
    if args.vr is not None and args.lcr is None and fc is None:
        return free_gait(args.vr, temporal)
    if args.lcr is not None and fc is not None:
        return gait_from_lcr_fc(args.lcr, fc, temporal)
    if args.vr is None:
        raise ParameterError(
            "VR", None, "--vr, or --lcr together with --dc/--fc (the held value comes from VR)"
        )
    base = free_gait(args.vr, temporal)
    if args.lcr is not None:
        return gait_from_lcr(args.lcr, base.fc, temporal)
    assert fc is not None
    return gait_from_fc(fc, base.lcr, temporal)


def cmd_gait(args: argparse.Namespace) -> int:
    height = float(check_height(args.height))
    summary = gait_summary(_motor(args), height)
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:>18}  {'inf' if v is None else f'{v:.4f}'}")
    return 0


def cmd_cycle(args: argparse.Namespace) -> int:
    check_range("VR", args.vr, 0.0, 3.0, unit="Tj/s")
    height = float(check_height(args.height))
    check_range("points", args.points, 2, 100000)
    out = check_output(args.output, (".csv",))
    print(write_cycle(load_table(args.model), args.vr, height, int(args.points), out))
    return 0


def write_cycle(table: ControlTable, vr: float, height: float, points: int, out: Path) -> Path:
    """One left-leg cycle in clinical conventions as CSV (``freewalk cycle``), atomically."""
    from .clinical import CYCLE_COLUMNS, clinical_cycle

    cyc = clinical_cycle(table, vr, height, points)
    with atomic_output(out) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CYCLE_COLUMNS)
        for row in np.column_stack([cyc[c] for c in CYCLE_COLUMNS]):
            w.writerow([f"{x:.6g}" for x in row])
    return out


def cmd_report(args: argparse.Namespace) -> int:
    from .report import gait_report

    check_range("VR", args.vr, 0.0, 3.0, unit="Tj/s")
    height = float(check_height(args.height))
    out = check_output(args.output, (".png",))
    models = args.model or ["calibrated", "boulic1990"]
    print(gait_report([load_table(m) for m in models], args.vr, out, height))
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on built-in defaults: a default walk and a gait report in ./out."""
    from .report import gait_report

    folder = Path(args.output)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    table = load_table("calibrated")
    written.append(
        gait_report([table, load_table("boulic1990")], 1.4, folder / "gait_report.png")
    )
    written.append(write_cycle(table, 1.4, 1.75, 101, folder / "cycle.csv"))
    from .motion import walk_clip
    from .schedule import parse_schedule

    walk = walk_clip(10.0, 60.0, vr=parse_schedule("0:0.6,4:1.4"), model=table)
    for name in ("walk.bvh", "walk.glb"):
        written.append(export_motion(walk, folder / name, None))
    for extra in _DEMO_EXTRAS:
        written.extend(extra(folder))
    for p in written:
        print(p)
    return 0


_DEMO_EXTRAS: list[Callable[[Path], list[Path]]] = []
"""Further demo outputs registered by later modules (the walk exports)."""


WALK_EXTENSIONS = (".bvh", ".glb", ".csv", ".npz")


def cmd_walk(args: argparse.Namespace) -> int:
    """Walk along a path under a VR or speed schedule and export the clip (5.1 A-D)."""
    from .motion import walk_clip
    from .path import parse_path
    from .schedule import parse_schedule

    out = check_output(args.output, WALK_EXTENSIONS)
    height = float(check_height(args.height))
    if args.vr is not None and args.speed is not None:
        raise ParameterError("vr/speed", None, "either --vr or --speed, not both")
    vr = parse_schedule(args.vr, "--vr") if args.vr is not None else None
    speed = parse_schedule(args.speed, "--speed") if args.speed is not None else None
    if vr is None and speed is None:
        vr = parse_schedule(1.4, "--vr")
    check_range("duration", args.duration, 0.0, 24 * 3600.0, low_open=True, unit="s")
    check_range("fps", args.fps, 1.0, 1000.0, unit="Hz")
    path = parse_path(args.path)
    table = load_table(args.model)
    style = None
    if args.style is not None:
        from .personify import load_style

        style = load_style(args.style)
    floor = None
    if args.floor is not None:
        from .floor import load_floor

        floor = load_floor(args.floor)
    if args.constraint not in range(6):
        raise ParameterError("--constraint", args.constraint, "an integer from 0 (none) to 5")
    if floor is not None and args.constraint != 5:
        raise ParameterError("--floor", args.floor, "a height field goes with --constraint 5")
    check_range("--seed", args.seed, 0, 2**31)
    frames = int(round(args.duration * args.fps))
    with ProgressBar(frames, "walking") as tick:
        motion = walk_clip(args.duration, args.fps, vr=vr, speed=speed, height=height,
                           model=table, path=path, public_path=not args.private_path,
                           style=style, seed=args.seed, constraint=args.constraint,
                           floor=floor, phases=args.supports == SUPPORT_MODES[1], progress=tick)
    with ProgressBar(frames, f"writing {out.name}") as tick:
        export_motion(motion, out, tick)
    print(out)
    return 0


def export_motion(motion: object, out: Path, progress: Callable[[int, int], None] | None) -> Path:
    """Write a clip in the format its extension names (.bvh, .glb, .csv, .npz)."""
    from .motion import Motion

    assert isinstance(motion, Motion)
    ext = out.suffix.lower()
    if ext == ".bvh":
        from .io.bvh import write_bvh

        write_bvh(motion, out, progress=progress)
        return out
    if ext == ".glb":
        from .io.gltf import write_glb

        write_glb(motion, out, progress=progress)
        return out
    from .io.tables import write_csv, write_npz

    if ext == ".csv":
        return write_csv(motion, out, progress=progress)
    write_npz(motion, out)
    if progress is not None:
        progress(motion.frames, motion.frames)
    return out


class ProgressBar:
    """A rich progress bar on stderr for long jobs (silent below a few seconds of clip)."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.label = total, label
        self.bar: object | None = None

    def __enter__(self) -> Callable[[int, int], None]:
        if self.total < 1200:
            return lambda done, total: None
        from rich.console import Console
        from rich.progress import Progress

        bar = Progress(transient=False, console=Console(stderr=True))
        bar.start()
        task = bar.add_task(self.label, total=self.total)
        self.bar = bar
        return lambda done, total: bar.update(task, completed=done)

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()  # type: ignore[attr-defined]


def _add_motor_args(p: argparse.ArgumentParser, vr_required: bool = False) -> None:
    p.add_argument("--vr", type=float, required=vr_required, help="relative velocity VR, Tj/s")
    p.add_argument("--height", type=float, default=1.75, help="body height H, m (0.5..2.5)")
    p.add_argument("--model", default="calibrated",
                   help="control-point table: calibrated, boulic1990, or a JSON file")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="freewalk", description="Human walking designed in real time (Boulic et al. 1990)"
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("gait", help="the walk motor's global characteristics (3.2, 3.3, 4.1)")
    _add_motor_args(p)
    p.add_argument("--lcr", type=float, help="relative cycle length LcR (Dc held unless given)")
    p.add_argument("--dc", type=float, help="cycle duration Dc, s (LcR held unless given)")
    p.add_argument("--fc", type=float, help="cycle frequency fc, Hz (0 freezes)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_gait)

    p = sub.add_parser("cycle", help="one left-leg cycle in clinical conventions, CSV")
    _add_motor_args(p, vr_required=True)
    p.add_argument("--points", type=int, default=101, help="samples over the cycle")
    p.add_argument("-o", "--output", required=True, help="FILE.csv")
    p.set_defaults(func=cmd_cycle)

    p = sub.add_parser("report", help="gait-report figure on the measured normal band, PNG")
    p.add_argument("--vr", type=float, required=True, help="relative velocity VR, Tj/s")
    p.add_argument("--height", type=float, default=1.75, help="body height H, m")
    p.add_argument("--model", action="append",
                   help="table(s) to draw (repeatable); default: calibrated and boulic1990")
    p.add_argument("-o", "--output", required=True, help="FILE.png")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("walk", help="walk a path and export BVH, glTF (.glb), CSV or NPZ")
    p.add_argument("--vr", help="VR schedule: a number or t0:v0,t1:v1,... (seconds:Tj/s)")
    p.add_argument("--speed", help="speed schedule in m/s, same form as --vr")
    p.add_argument("--height", type=float, default=1.75, help="body height H, m (0.5..2.5)")
    p.add_argument("--model", default="calibrated",
                   help="control-point table: calibrated, boulic1990, or a JSON file")
    p.add_argument("--duration", type=float, default=10.0, help="seconds (default 10)")
    p.add_argument("--fps", type=float, default=60.0, help="frames per second (default 60)")
    p.add_argument("--path", default="line",
                   help="line, circle:RADIUS, or a CSV/JSON file of x,y control points")
    p.add_argument("--private-path", action="store_true",
                   help="the path carries the body's average position, not the floor (4.3)")
    p.add_argument("--style", help="personification: a style JSON file or a shipped style "
                   "(neutral, tired, proud, brisk, limp_left, sneaking)")
    p.add_argument("--seed", type=int, default=0, help="seed of the style's noise")
    p.add_argument("--constraint", type=int, default=3,
                   help="support constraint 0 (none) to 5 (4.3); default 3: planted feet")
    p.add_argument("--floor", help="height field (.npz x, y, z or .json) for --constraint 5")
    p.add_argument("--supports", choices=SUPPORT_MODES, default=SUPPORT_MODES[0],
                   help="what puts a foot on the floor: support requests (5.1 E, default) or "
                   "the walk motor's fixed support and balance ranges of the cycle")
    p.add_argument("-o", "--output", required=True, help="OUT.bvh, .glb, .csv or .npz")
    p.set_defaults(func=cmd_walk)

    p = sub.add_parser("demo", help="the main job on defaults: walk and report into a folder")
    p.add_argument("-o", "--output", default="out", help="folder (default ./out)")
    p.set_defaults(func=cmd_demo)

    for register in _COMMANDS:
        register(sub)
    return parser


_COMMANDS: list[Callable[[argparse._SubParsersAction[argparse.ArgumentParser]], None]] = []
"""Subcommands contributed by other modules (fit, walk, design)."""


def _register_optional_commands() -> None:
    if _COMMANDS:
        return
    from . import commands

    _COMMANDS.extend(commands.SUBCOMMANDS)
    _DEMO_EXTRAS.extend(commands.DEMO_EXTRAS)


def main(argv: Sequence[str] | None = None) -> int:
    _register_optional_commands()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args.func(args)
    except FreewalkError as exc:
        print(f"freewalk: error: {exc}", file=sys.stderr)
        return 2
    return code


if __name__ == "__main__":
    sys.exit(main())
