"""The ``freewalk`` command. Its commands, options and outputs are a stable contract
(docs/formats.md, docs/export.md, docs/conventions.md).

Every failure ends in one line on stderr and a non-zero status (``--debug`` adds the
traceback):

=====  ======================================================================================
2      bad input: a :class:`~freewalk.errors.FreewalkError`, before any output is touched
1      the system failed (an ``OSError``: a disk full, a file that cannot be read), memory
       ran out, or an unexpected error (a bug: the line names the exception)
130    interrupted (Ctrl-C, ``SIGINT``)
143    terminated (``SIGTERM``; 129 for ``SIGHUP``)
=====  ======================================================================================

Output files are written atomically (:mod:`freewalk.io.atomic`): an interrupted or failed
command leaves neither a partial file nor its temporary file (``SIGTERM`` and ``SIGHUP`` are
turned into an exception so that the cleanup runs; after a ``SIGKILL`` the next write into
the same folder removes the orphan).
"""

from __future__ import annotations

import argparse
import csv
import difflib
import json
import math
import os
import signal
import sys
import threading
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from freewalk.checks import check_height, check_range
from freewalk.errors import FreewalkError, ParameterError, StyleError
from freewalk.io.atomic import (
    Terminated,
    atomic_output,
    check_folder,
    check_output,
    check_termination,
    request_termination,
)
from freewalk.io.rigs import RigOptions, check_rig_options
from freewalk.model.motor import (
    LEG_FRACTION,
    VR_MAX,
    Gait,
    check_fc,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
)
from freewalk.model.trajectories import ControlTable, load_table
from freewalk.walking.options import WalkOptions
from freewalk.walking.schedule import Schedule
from freewalk.walking.supports import SUPPORT_MODES

if TYPE_CHECKING:
    from freewalk.model.personify import Style
    from freewalk.walking.clip import Motion

EXIT_INPUT, EXIT_FAILURE, EXIT_INTERRUPTED = 2, 1, 130
"""Exit statuses: bad input, a failure of the system or a bug, Ctrl-C (module docstring)."""
SIGNAL_EXIT_BASE = 128
"""A command ended by signal N exits with 128 + N (the shells' convention)."""


DEFAULT_HEIGHT = 1.75
"""Default ``--height``, metres: an adult of about average height."""
DEFAULT_DURATION, DEFAULT_FPS = 10.0, 60.0
"""Default ``--duration`` (seconds: several gait cycles) and ``--fps`` (Hz: a display's
rate) of a walk."""
CYCLE_POINTS_MAX = 100_000
"""Most samples ``freewalk cycle --points`` writes over one cycle (far beyond any use: a bound
on the file's size)."""
PROGRESS_MIN_FRAMES = 1200
"""Jobs of fewer frames (20 s of clip at 60 fps: a few seconds of work) show no progress
bar."""
ERROR_LINE_MAX = 800
"""Characters of the one-line error message beyond which it is cut."""

DEMO_VR = "0:0.6,4:1.4"
"""The demo walk's VR schedule (seconds:Tj/s): a slow start, then a brisk walk."""
DEMO_REPORT_VR = 1.4
"""VR of the demo's gait report and cycle, Tj/s: a usual walk."""
CYCLE_POINTS = 101
"""Default ``freewalk cycle --points``: every 1 % of the cycle, both ends included."""


class CommandLineError(FreewalkError):
    """Command-line options that are missing or do not go together."""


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
    temporal = table.laws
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
        raise CommandLineError(
            "--vr is required: give --vr VR, or --lcr together with --dc or --fc (the "
            "value held when only one of them is given comes from --vr)"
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
    check_range("VR", args.vr, 0.0, VR_MAX, unit="Tj/s")
    height = float(check_height(args.height))
    check_range("points", args.points, 2, CYCLE_POINTS_MAX)
    out = check_output(args.output, (".csv",))
    print(write_cycle(load_table(args.model), args.vr, height, int(args.points), out))
    return 0


def write_cycle(table: ControlTable, vr: float, height: float, points: int, out: Path) -> Path:
    """One left-leg cycle in clinical conventions as CSV (``freewalk cycle``), atomically."""
    from freewalk.fitting.clinical import CYCLE_COLUMNS, clinical_cycle

    cyc = clinical_cycle(table, vr, height, points)
    with atomic_output(out) as tmp, tmp.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CYCLE_COLUMNS)
        for row in np.column_stack([cyc[c] for c in CYCLE_COLUMNS]):
            w.writerow([f"{x:.6g}" for x in row])
    return out


def cmd_report(args: argparse.Namespace) -> int:
    from freewalk.fitting.report import gait_report

    check_range("VR", args.vr, 0.0, VR_MAX, unit="Tj/s")
    height = float(check_height(args.height))
    out = check_output(args.output, (".png",))
    models = args.model or ["calibrated", "boulic1990"]
    print(gait_report([load_table(m) for m in models], args.vr, out, height))
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    """The main job on built-in defaults into a folder: a gait report, a cycle and a walk."""
    from freewalk.fitting.report import gait_report
    from freewalk.walking.clip import walk_clip
    from freewalk.walking.schedule import parse_schedule

    folder = check_folder(args.output)
    table = load_table("calibrated")
    written = [
        gait_report([table, load_table("boulic1990")], DEMO_REPORT_VR,
                    folder / "gait_report.png"),
        write_cycle(table, DEMO_REPORT_VR, DEFAULT_HEIGHT, CYCLE_POINTS,
                    folder / "cycle.csv"),
    ]
    walk = walk_clip(DEFAULT_DURATION, DEFAULT_FPS, vr=parse_schedule(DEMO_VR), model=table)
    for name in ("walk.bvh", "walk.glb"):
        written.append(export_motion(walk, folder / name, None))
    for p in written:
        print(p)
    return 0


WALK_EXTENSIONS = (".bvh", ".glb", ".csv", ".npz", ".fbx")


def cmd_walk(args: argparse.Namespace) -> int:
    """Walk along a path under a VR or speed schedule and export the clip (5.1 A-D), chunk by
    chunk: each chunk of frames is computed, written and dropped, so memory stays bounded
    whatever ``--duration``."""
    from freewalk.io.placement import check_forward, check_in_place, placed
    from freewalk.walking.clip import ClipStream, check_clip, walk_chunks

    out = check_output(args.output, WALK_EXTENSIONS)
    vr, speed = _schedules(args)
    frames = check_clip(args.duration, args.fps)
    if out.suffix.lower() in (".glb", ".fbx"):  # (an FBX is made from a GLB)
        check_glb_duration(frames, args.duration, args.fps,
                           RigOptions(args.rig, args.rest, args.root_bone))
    if out.suffix.lower() == ".fbx":
        from freewalk.io.fbx import check_fbx_support

        check_fbx_support()
    if args.floor is not None and args.constraint != 5:
        raise CommandLineError(
            f"--floor needs --constraint 5 (got --constraint {args.constraint}): only the "
            "constraint 5 puts the feet on a height field"
        )
    check_forward(args.forward)
    if args.forward != "+x" and out.suffix.lower() not in (".bvh", ".glb"):
        raise CommandLineError(f"--forward {args.forward}: the axis of a .bvh or .glb file "
                               f"(Y up); a {out.suffix} holds freewalk's own Z-up world")
    options = walk_options(args)
    if speed is not None:
        check_speed(speed, frames, args.fps, float(options.height[0]))
    if args.in_place:
        check_in_place(options.path)
    clip: Motion | ClipStream
    keyed = bool(args.set) or (args.style is not None and _keys_style(args.style))
    if args.take is not None or keyed or args.cycle is not None:
        _collector_from_now()  # a clip made in memory: the collector on while it is made
    if args.take is not None:
        clip = _take(args)
        frames = clip.frames
    elif keyed:
        clip = _keyed(args, vr, speed)
        frames = clip.frames
    elif args.cycle is not None:
        clip = _cycles(args, vr, speed, options)
        frames = clip.frames
    else:
        clip = walk_chunks(args.duration, args.fps, vr=vr, speed=speed, options=options)
    with ProgressBar(frames, f"walking to {out.name}") as tick:
        export_motion(placed(clip, options.path, args.in_place, args.forward), out,
                      _first_chunk_then(tick),
                      segments=args.segments, rig=RigOptions(args.rig, args.rest, args.root_bone))
    print(out)
    return 0


def _schedules(args: argparse.Namespace) -> tuple[Schedule | None, Schedule | None]:
    """``--vr`` or ``--speed`` (VR 1.4 when neither is given)."""
    from freewalk.walking.schedule import parse_schedule

    if args.vr is not None and args.speed is not None:
        raise CommandLineError("give either --vr or --speed, not both")
    if args.speed is not None:
        return None, parse_schedule(args.speed, "--speed")
    return parse_schedule(args.vr if args.vr is not None else DEFAULT_WALK_VR, "--vr"), None


DEFAULT_WALK_VR = 1.4
"""VR of ``freewalk walk`` given neither --vr nor --speed, Tj/s (a comfortable adult walk,
about 1.3 m/s for a 1.75 m body)."""


def walk_options(args: argparse.Namespace) -> WalkOptions:
    """The walk's options from the command line's walk arguments, checked once (by
    :meth:`WalkOptions.make`); an error names the command-line option."""
    from freewalk.paths import parse_path

    floor = None
    if args.floor is not None:
        from freewalk.model.floor import load_floor

        floor = load_floor(args.floor)
    style = None if args.style is None or _keys_style(args.style) else _style_option(args.style)
    try:
        return WalkOptions.make(
            1, height=args.height, model=args.model, path=parse_path(args.path),
            public_path=not args.private_path, style=style, seed=args.seed,
            constraint=args.constraint, floor=floor, phases=args.supports == SUPPORT_MODES[1])
    except ParameterError as exc:
        raise ParameterError("--" + exc.name.replace("_", "-"), exc.value,
                             exc.allowed) from None


def _keyed(args: argparse.Namespace, vr: Schedule | None, speed: Schedule | None) -> Motion:
    """``--set`` and style schedules: the walk as a take (every schedule point a key, the
    Walker's response in between; :func:`freewalk.walking.take.take_from_schedules`),
    rendered at ``--fps``."""
    from freewalk.walking.take import parse_style_schedule, render_take, take_from_schedules

    if args.cycle is not None or args.floor is not None or args.path not in ("line",) and (
            not args.path.startswith("circle:")):
        raise CommandLineError("--set and style schedules key a walk on --path line or "
                               "circle:R without --floor or --cycle (a take; for a path file, "
                               "key it in a take file, docs/takes.md)")
    settings = [_set_schedule(spec) for spec in args.set]
    styles = []
    style = args.style
    if style is not None and _keys_style(style):
        styles, style = parse_style_schedule(style), None
    motor = ("vr", vr) if vr is not None else ("speed", speed)
    assert motor[1] is not None
    settings.insert(0, (motor[0], list(zip(motor[1].times.tolist(), motor[1].values.tolist(),
                                           strict=True))))
    start = {"height": args.height, "model": args.model, "seed": args.seed,
             "constraint": args.constraint}
    if style is not None:
        start["style"] = style
    first: list[dict[str, Any]] = [{"type": "set", "params": {
        "supports": args.supports, "public_path": not args.private_path}}]
    if args.path != "line":
        first.append({"type": "path", "preset": args.path})
    take = take_from_schedules(args.duration, start, settings, styles, first,
                               "the keyed walk (--vr/--speed, --set, --style)")
    return render_take(take, args.fps)


def _keys_style(spec: str) -> bool:
    """Whether ``--style`` is a schedule of styles (``0:neutral,4:tired``)."""
    from freewalk.walking.take import is_style_schedule

    return is_style_schedule(spec)


def _set_schedule(spec: str) -> tuple[str, list[tuple[float, float]]]:
    """One ``--set NAME=SCHEDULE``."""
    from freewalk.walking.schedule import parse_schedule

    name, sep, text = spec.partition("=")
    if not sep or not name.strip():
        raise CommandLineError(f"--set {spec!r}: expected NAME=SCHEDULE, e.g. "
                               "knee_flexion.beta=0:0,5:10")
    schedule = parse_schedule(text, f"--set {name.strip()}")
    return name.strip(), list(zip(schedule.times.tolist(), schedule.values.tolist(),
                                  strict=True))


def _take(args: argparse.Namespace) -> Motion:
    """``--take FILE``: the take rendered at ``--fps`` (freewalk.walking.take)."""
    from freewalk.walking.take import load_take, render_take

    given = [o for o, v in (("--vr", args.vr), ("--speed", args.speed), ("--style", args.style),
                            ("--cycle", args.cycle), ("--set", args.set or None))
             if v is not None]
    if given:
        raise CommandLineError(f"--take gives the whole walk: {', '.join(given)} cannot be "
                               "given with it")
    return render_take(load_take(args.take), args.fps)


def _cycles(args: argparse.Namespace, vr: Schedule | None, speed: Schedule | None,
            options: WalkOptions) -> Motion:
    """``--cycle N``: a looping clip of N cycles (:func:`freewalk.walking.clip.walk_cycles`),
    after checking that the walk can loop: one constant VR, a straight line, no height
    field."""
    from freewalk.paths import LinePath
    from freewalk.walking.clip import walk_cycles

    schedule = vr if vr is not None else speed
    assert schedule is not None
    if np.unique(schedule.values).size != 1:
        raise CommandLineError("--cycle: a loop needs a constant --vr (or --speed), not a "
                               "schedule")
    if not isinstance(options.path, LinePath) or options.floor is not None:
        raise CommandLineError("--cycle: a loop is walked on a straight line over flat ground "
                               "(--path line, no --floor)")
    value = float(schedule.values[0]) / (1.0 if vr is not None else
                                         float(options.leg_lengths[0]))
    return walk_cycles(args.cycle, args.fps, vr=value, options=options)


def speed_limit(height: float) -> float:
    """The fastest walk of a body of ``height`` m, m/s: the walk motor's VR limit times the
    leg length Tj = 0.53 H (speed = VR Tj)."""
    return VR_MAX * LEG_FRACTION * height


def check_speed(speed: Schedule, frames: int, fps: float, height: float) -> None:
    """Check a ``--speed`` schedule (m/s) at every frame against [0, :func:`speed_limit`]
    before the walk (a block of frames at a time), so that the message speaks in m/s, not in
    VR."""
    from freewalk.walking.clip import CHUNK_FRAMES

    limit = speed_limit(height)
    for start in range(0, frames, CHUNK_FRAMES):
        times = np.arange(start, min(frames, start + CHUNK_FRAMES)) / fps
        values = speed(times)
        bad = np.flatnonzero((values < 0.0) | (values > limit))
        if bad.size:
            k = int(bad[0])
            when = f" at t={times[k]:g} s" if np.ptp(speed.values) > 0 else ""
            raise CommandLineError(
                f"--speed={values[k]:g} m/s{when} is not allowed: expected a speed in "
                f"[0, {limit:.2f}] m/s for --height {height:g} m (the walk motor's limit VR "
                f"{VR_MAX:g} leg lengths per second, leg length 0.53 H)"
            )


def _style_option(spec: str) -> Style:
    """The ``--style`` option: a shipped style or a JSON file; a near miss of a shipped name
    (``sneeking``, ``Proud``) gets a suggestion."""
    from freewalk.model.personify import BUILTIN_STYLES, load_style

    if spec not in BUILTIN_STYLES and not Path(spec).is_file():
        close = difflib.get_close_matches(spec.lower(), BUILTIN_STYLES, n=3, cutoff=0.6)
        hint = f"did you mean {' or '.join(repr(c) for c in close)}? " if close else ""
        raise StyleError(
            f"--style={spec!r}: not a shipped style nor an existing file; {hint}"
            f"shipped styles: {', '.join(BUILTIN_STYLES)}"
        )
    return load_style(spec)


FLOAT32_FRACTION_BITS = 23
"""Stored fraction bits of a float32 (24 significant bits): numbers below 2^(e + 1) are
2^(e - 23) apart at most."""


def check_glb_duration(frames: int, duration: float, fps: float,
                       rig: RigOptions | None = None) -> None:
    """Refuse, before the walk, a clip a .glb cannot hold, naming ``--duration``, the format
    and the longest duration that fits at ``fps``: a GLB's length is a 32-bit field (4 GiB),
    and its frame times are float32 seconds, which must still increase from frame to frame
    (their spacing 2^(e - 23) near 2^e s must not exceed 1 / fps). The other formats have
    neither limit. The bytes per frame are those of ``rig``'s bones."""
    from freewalk.io.gltf import FIXED_BYTES, MAX_GLB_BYTES, bytes_per_frame
    from freewalk.io.rigs import make_layout
    from freewalk.model.skeleton import make_skeleton

    per_frame = bytes_per_frame(make_layout(make_skeleton(), rig or RigOptions()))
    by_size = (MAX_GLB_BYTES - FIXED_BYTES) // per_frame
    e = math.floor(FLOAT32_FRACTION_BITS - math.log2(fps))
    by_time = math.floor(2.0 ** (e + 1) * fps)  # frames whose last time is below 2^(e + 1) s
    longest = min(by_size, by_time)
    if frames <= longest:
        return
    why = (f"{frames} frames need about {frames * per_frame / 2**30:.1f} GiB and a "
           ".glb holds at most 4 GiB" if frames > by_size else
           f"a .glb stores its frame times as float32 seconds, {1.0 / fps:g} s apart at "
           f"--fps {fps:g}, which float32 cannot tell apart beyond {2.0 ** (e + 1):g} s")
    raise ParameterError(
        "--duration", duration,
        f"at most {longest / fps:.0f} s at --fps {fps:g} for a .glb output: {why}; a lower "
        "--fps, a shorter --duration, or a .bvh, .csv or .npz output (no such limit) fits",
    )


def _first_chunk_then(tick: Callable[[int, int], None]) -> Callable[[int, int], None]:
    """``tick``, after :func:`_collector_from_now` at its first call (the first chunk written:
    the walk's kernels and the writer's are loaded by then)."""

    def first(done: int, total: int) -> None:
        _collector_from_now()
        tick(done, total)

    return first


def export_motion(clip: object, out: Path, progress: Callable[[int, int], None] | None,
                  segments: bool = False, rig: RigOptions | None = None) -> Path:
    """Write a clip (in memory, or a stream of chunks written as they are computed) in the
    format its extension names (.bvh, .glb, .csv, .npz); ``segments``: the .npz also holds
    the segments' kinematics (``--segments``, refused for another format before anything is
    written)."""
    from freewalk.walking.clip import ClipStream, Motion

    assert isinstance(clip, Motion | ClipStream)
    ext = out.suffix.lower()
    if segments and ext != ".npz":
        raise CommandLineError(f"--segments adds arrays to a .npz output, not to a {ext} "
                               "(`freewalk segments` writes them as a CSV)")
    if rig is not None:  # (``rig``: --rig, --rest, --root-bone; freewalk.io.rigs)
        check_rig_options(rig, ext)
    if ext == ".bvh":
        from freewalk.io.bvh import write_bvh

        return write_bvh(clip, out, progress=progress, rig=rig)
    if ext == ".glb":
        from freewalk.io.gltf import write_glb

        return write_glb(clip, out, progress=progress, rig=rig)
    if ext == ".fbx":
        from freewalk.io.fbx import write_fbx

        return write_fbx(clip, out, progress=progress, rig=rig)
    from freewalk.io.tables import write_csv, write_npz

    if ext == ".csv":
        return write_csv(clip, out, progress=progress)
    return write_npz(clip, out, progress=progress, segments=segments)


class ProgressBar:
    """A rich progress bar on stderr for long jobs, when stderr is a terminal (silent below a
    few seconds of clip); its callback also stops the job if a termination signal has been
    received.

    Off a terminal (a pipe, a file, a log) rich draws no bar: it would only print the bar's
    last state once the job is done. freewalk then prints nothing and does not import rich
    (25-30 ms of a 10-minute walk to BVH): :func:`may_be_terminal`."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.label = total, label
        self.bar: object | None = None

    def __enter__(self) -> Callable[[int, int], None]:
        if self.total < PROGRESS_MIN_FRAMES or not may_be_terminal(sys.stderr):
            return lambda done, total: check_termination()
        from rich.console import Console
        from rich.progress import Progress

        bar = Progress(transient=False, console=Console(stderr=True))
        bar.start()
        task = bar.add_task(self.label, total=self.total)
        self.bar = bar

        def tick(done: int, total: int) -> None:
            check_termination()  # a signal whose exception was lost stops the job here
            bar.update(task, completed=done)

        return tick

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.stop()  # type: ignore[attr-defined]


def may_be_terminal(stream: object) -> bool:
    """Whether rich would take ``stream`` for a terminal (its ``Console.is_terminal``, in
    its order): ``TTY_COMPATIBLE=0`` no, ``TTY_COMPATIBLE=1`` yes, ``FORCE_COLOR`` set: yes
    unless empty, otherwise whether the stream is a TTY. (rich's own test, made when the bar
    starts, still decides; this one only saves importing rich where it would draw none.)"""
    tty_compatible = os.environ.get("TTY_COMPATIBLE", "")
    if tty_compatible in ("0", "1"):
        return tty_compatible == "1"
    force_color = os.environ.get("FORCE_COLOR")
    if force_color is not None:
        return force_color != ""
    try:
        return bool(stream.isatty())  # type: ignore[attr-defined]
    except (AttributeError, ValueError):  # (no isatty, or a closed stream)
        return False


def _add_motor_args(p: argparse.ArgumentParser, vr_required: bool = False) -> None:
    p.add_argument("--vr", type=float, required=vr_required, help="relative velocity VR, Tj/s")
    p.add_argument("--height", type=float, default=DEFAULT_HEIGHT,
                   help="body height H, m (0.5..2.5)")
    p.add_argument("--model", default="calibrated",
                   help="control-point table: calibrated, boulic1990, or a JSON file")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="freewalk", description="Human walking designed in real time (Boulic et al. 1990)"
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _add_motor_commands(sub)
    _add_walk_command(sub)
    p = sub.add_parser("demo", help="the main job on defaults: walk and report into a folder")
    p.add_argument("-o", "--output", default="out", help="folder (default ./out)")
    p.set_defaults(func=cmd_demo)
    for register in _COMMANDS:
        register(sub)
    _add_debug(parser, False)
    for command in sub.choices.values():
        _add_debug(command, argparse.SUPPRESS)  # also accepted after the command's name
    return parser


def _add_motor_commands(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``gait``, ``cycle`` and ``report``: the walk motor and its curves (3.2, 3.3, 4.1)."""
    p = sub.add_parser("gait", help="the walk motor's global characteristics (3.2, 3.3, 4.1)")
    _add_motor_args(p)
    p.add_argument("--lcr", type=float, help="relative cycle length LcR (Dc held unless given)")
    p.add_argument("--dc", type=float, help="cycle duration Dc, s (LcR held unless given)")
    p.add_argument("--fc", type=float, help="cycle frequency fc, Hz (0 freezes)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_gait)

    p = sub.add_parser("cycle", help="one left-leg cycle in clinical conventions, CSV")
    _add_motor_args(p, vr_required=True)
    p.add_argument("--points", type=int, default=CYCLE_POINTS,
                   help="samples over the cycle")
    p.add_argument("-o", "--output", required=True, help="FILE.csv")
    p.set_defaults(func=cmd_cycle)

    p = sub.add_parser("report", help="gait-report figure on the measured normal band, PNG")
    p.add_argument("--vr", type=float, required=True, help="relative velocity VR, Tj/s")
    p.add_argument("--height", type=float, default=DEFAULT_HEIGHT, help="body height H, m")
    p.add_argument("--model", action="append",
                   help="table(s) to draw (repeatable); default: calibrated and boulic1990")
    p.add_argument("-o", "--output", required=True, help="FILE.png")
    p.set_defaults(func=cmd_report)


def _add_walk_command(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """``walk``: the options of :func:`cmd_walk`."""
    p = sub.add_parser("walk", help="walk a path and export BVH, glTF (.glb), CSV or NPZ")
    p.add_argument("--vr", help="VR schedule: a number or t0:v0,t1:v1,... (seconds:Tj/s)")
    p.add_argument("--speed", help="speed schedule in m/s, same form as --vr")
    p.add_argument("--height", type=float, default=DEFAULT_HEIGHT,
                   help="body height H, m (0.5..2.5)")
    p.add_argument("--model", default="calibrated",
                   help="control-point table: calibrated, boulic1990, or a JSON file")
    p.add_argument("--duration", type=float, default=DEFAULT_DURATION,
                   help=f"seconds (default {DEFAULT_DURATION:g})")
    p.add_argument("--fps", type=float, default=DEFAULT_FPS,
                   help=f"frames per second (default {DEFAULT_FPS:g})")
    p.add_argument("--path", default="line",
                   help="line, circle:RADIUS, or a CSV/JSON file of x,y control points")
    p.add_argument("--private-path", action="store_true",
                   help="the path carries the body's average position, not the floor (4.3)")
    p.add_argument("--style", help="personification: a style JSON file or a shipped style "
                   "(neutral, tired, proud, brisk, limp_left, sneaking), or shipped styles over "
                   "time t0:style0,t1:style1,... (each blends into the next)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=SCHEDULE",
                   help="key any designer parameter over time, e.g. knee_flexion.beta=0:0,5:10 "
                   "or height=0:1.6,8:1.9 (repeatable; the walk is then rendered as a take, "
                   "docs/takes.md)")
    p.add_argument("--seed", type=int, default=0, help="seed of the style's noise")
    p.add_argument("--constraint", type=int, default=3,
                   help="support constraint 0 (none) to 5 (4.3); default 3: planted feet")
    p.add_argument("--floor", help="height field (.npz x, y, z or .json) for --constraint 5")
    p.add_argument("--supports", choices=SUPPORT_MODES, default=SUPPORT_MODES[0],
                   help="what puts a foot on the floor: support requests (5.1 E, default) or "
                   "the walk motor's fixed support and balance ranges of the cycle")
    p.add_argument("--take", metavar="FILE.json",
                   help="render a take (a designer recording or keyed settings, docs/takes.md) "
                   "instead of --vr/--speed/--style: its start settings and keys drive")
    p.add_argument("--cycle", type=int, metavar="N",
                   help="exactly N gait cycles at a constant --vr on a straight line, the last "
                   "frame joining the first (a loop for engines; --duration is then unused)")
    p.add_argument("--in-place", action="store_true",
                   help="take the walk's progression out (on the spot, for engines that move "
                   "the character themselves; straight paths only)")
    p.add_argument("--forward", default="+x",
                   help="the file's axis the walk faces: +x (default), +z (glTF's convention) "
                   "or -z")
    p.add_argument("--rig", default="freewalk",
                   help="bones of a .bvh/.glb/.fbx: freewalk (default), mixamo or ue5 "
                   "(with a root bone on the ground; docs/export.md)")
    p.add_argument("--rest", help="rest pose of a .bvh/.glb/.fbx: model (arms hanging, the "
                   "freewalk rig's default) or tpose (the presets' default)")
    p.add_argument("--root-bone", action="store_true",
                   help="a Root bone on the ground under the hips carries the root motion "
                   "(freewalk rig, .bvh/.glb/.fbx; --rig ue5 has its own root)")
    p.add_argument("--segments", action="store_true",
                   help="the .npz also holds the body segments' centres, velocities, axes "
                   "and lengths (docs/sensing.md)")
    p.add_argument("-o", "--output", required=True, help="OUT.bvh, .glb, .csv or .npz")
    p.set_defaults(func=cmd_walk)


_COMMANDS: list[Callable[[argparse._SubParsersAction[argparse.ArgumentParser]], None]] = []
"""Subcommands contributed by other modules (:mod:`freewalk.commands`: fit, design, radar,
segments, dataset), registered when the command line is parsed so that ``import
freewalk.cli`` stays light."""


CORE_COMMANDS = ("gait", "cycle", "report", "walk", "demo")
"""The commands this module defines: parsing one of them does not need :data:`_COMMANDS`."""


def _needs_optional_commands(argv: Sequence[str]) -> bool:
    """Whether parsing ``argv`` needs the other modules' subcommands: not when it names one
    of :data:`CORE_COMMANDS` (``--debug`` may come before it), so that ``freewalk walk`` does
    not import the fitting, sensing, dataset and designer modules; help, errors and their
    commands still see every subcommand."""
    words = [a for a in argv if a != "--debug"]
    return not words or words[0] not in CORE_COMMANDS


def _register_optional_commands() -> None:
    if _COMMANDS:
        return
    from freewalk import commands

    _COMMANDS.extend(commands.SUBCOMMANDS)


TERMINATING_SIGNALS = ("SIGTERM", "SIGHUP")


@contextmanager
def terminate_cleanly() -> Iterator[None]:
    """Within the block, ``SIGTERM`` and ``SIGHUP`` raise :class:`Terminated` (once: a second
    signal during the cleanup is ignored); the previous handlers come back after it. Only the
    main thread can set handlers: elsewhere the block runs unchanged."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signums = [getattr(signal, n) for n in TERMINATING_SIGNALS if hasattr(signal, n)]

    def handler(signum: int, frame: FrameType | None) -> None:
        for s in signums:
            signal.signal(s, signal.SIG_IGN)
        request_termination(signum, frame)

    previous = {s: signal.signal(s, handler) for s in signums}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def _one_line(text: str, limit: int = ERROR_LINE_MAX) -> str:
    """``text`` on one line (whitespace runs collapsed), at most ``limit`` characters."""
    line = " ".join(text.split())
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _os_error(exc: OSError) -> str:
    """An ``OSError`` as a sentence: what failed and on which file."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    names = [n for n in (exc.filename, exc.filename2) if n is not None]
    where = " -> ".join(repr(os.fsdecode(n)) for n in names)
    return f"{reason}: {where}" if where else reason


def _fail(message: str, code: int, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    print(f"freewalk: {_one_line(message)}", file=sys.stderr)
    return code


def run_command(args: argparse.Namespace) -> int:
    """Run the parsed command; turn every failure into one line on stderr and an exit status
    (see the module docstring)."""
    debug = bool(getattr(args, "debug", False))
    if args.func is not cmd_walk:
        _collector_from_now()
    try:
        with terminate_cleanly():
            code: int = args.func(args)
        return code
    except FreewalkError as exc:
        return _fail(f"error: {exc}", EXIT_INPUT, debug)
    except KeyboardInterrupt:
        return _fail("interrupted (no output written)", EXIT_INTERRUPTED, debug)
    except Terminated as exc:
        name = signal.Signals(exc.signum).name
        return _fail(f"terminated by {name} (no output written)",
                     SIGNAL_EXIT_BASE + exc.signum, debug)
    except BrokenPipeError:
        # stdout closed early (``freewalk gait | head -1``): nothing to say, nowhere to say it
        with _quiet_stdout():
            return SIGNAL_EXIT_BASE + signal.SIGPIPE
    except OSError as exc:
        return _fail(f"error: {_os_error(exc)}", EXIT_FAILURE, debug)
    except MemoryError:
        return _fail("error: out of memory (a shorter --duration or a lower --fps needs less)",
                     EXIT_FAILURE, debug)
    except Exception as exc:  # a bug: say what it was, in one line
        hint = "" if debug else " (run with --debug for the traceback)"
        return _fail(f"internal error: {type(exc).__name__}: {exc}{hint}", EXIT_FAILURE, debug)


@contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Point stdout at /dev/null, so that the interpreter's last flush does not fail too."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass
    yield


def _add_debug(parser: argparse.ArgumentParser, default: object) -> None:
    parser.add_argument("--debug", action="store_true", default=default,
                        help="on failure, show the traceback as well")


_OWN_PROCESS = False
"""Set by :func:`run`: the process is the command's own (not a test calling :func:`main`), so
the garbage collector may be frozen for it (:func:`_collector_from_now`)."""


def run() -> None:
    """The console script and ``python -m freewalk``: :func:`main`, then the process's exit.

    The garbage collector is off from the start until the command's work begins
    (:func:`run_command`), or for ``walk`` until its kernels are loaded
    (:func:`_collector_from_now`, after the first chunk): the objects alive then (the
    modules, numba's compiled objects) are frozen out of its reach, so its collections during
    the walk traverse only the walk's own objects (the collector took 0.13-0.26 s of a
    10-minute walk to BVH, most of it traversing numba's objects again and again). Before
    exiting, the objects alive are frozen (:func:`gc.freeze`): the interpreter's last
    collection then skips numba's many compiled objects, 0.3-0.45 s of a short command's
    time (measured on ``freewalk walk``); the exit itself skips the interpreter's
    finalization (:func:`_leave`). Tests call :func:`main` in-process instead, which leaves
    their collector alone."""
    import gc

    from freewalk.startup import skip_start_probes

    global _OWN_PROCESS
    _OWN_PROCESS = True
    skip_start_probes()  # numba's start without scipy.linalg nor the extensions' scan
    gc.disable()
    code = main()
    gc.freeze()
    _leave(code)


def _leave(code: int) -> NoReturn:
    """Exit the command's own process with status ``code``: the ``atexit`` functions run and
    the standard streams are flushed, as in a usual exit, then :func:`os._exit` ends the
    process without the interpreter's finalization, which only tears down its ~1,000
    modules (numba's) and frees memory the system reclaims anyway (25-40 ms of ``freewalk
    walk``, measured). The usual :func:`sys.exit` when another thread is alive (the
    interpreter would wait for it) or a stream cannot be flushed (a closed pipe: the usual
    exit reports it as before)."""
    import atexit

    if threading.active_count() == 1:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
            atexit._run_exitfuncs()  # (cleared once run: a sys.exit after runs none again)
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):
            pass
        else:
            os._exit(code)
    sys.exit(code)


def _collector_from_now() -> None:
    """In the command's own process (:func:`run`), freeze the objects alive and turn the
    garbage collector back on (once; nothing in-process or when it is on already)."""
    import gc

    if _OWN_PROCESS and not gc.isenabled():
        gc.freeze()
        gc.enable()


def main(argv: Sequence[str] | None = None) -> int:
    """The ``freewalk`` entry point: parse, run, report failures in one line."""
    try:
        if _needs_optional_commands(sys.argv[1:] if argv is None else argv):
            _register_optional_commands()
        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("freewalk: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return run_command(args)


if __name__ == "__main__":
    sys.exit(main())
