"""The sensing commands: ``freewalk radar`` (a walk's radar return, micro-Doppler spectrogram
and segment kinematics, as an .npz of arrays or a .png of the spectrogram) and ``freewalk
segments`` (the segments' kinematics as a CSV, streamed); docs/sensing.md."""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from freewalk.cli import (
    DEFAULT_DURATION,
    DEFAULT_FPS,
    DEFAULT_HEIGHT,
    DEFAULT_WALK_VR,
    ProgressBar,
)
from freewalk.errors import ParameterError

MAX_WALK_FPS = 1000.0
"""The walk is computed at the PRF up to this rate, then resampled to the pulses."""
RADAR_DURATION = 8.0
"""Default ``freewalk radar --duration``, seconds: four to five gait cycles, enough for the
spectrogram's periodicity to show."""
CARRIER, PRF, RADAR_AT, NPERSEG = 5.8e9, 1000.0, "10,0,1", 256
"""Defaults of ``freewalk radar``: a 5.8 GHz carrier (the ISM band of the simulators'
examples), a 1 kHz PRF (unaliased up to 13 m/s there), the radar 10 m ahead of the start at
1 m height, and 256-pulse STFT segments (a quarter second: a few per step)."""
PICTURE_FLOOR_DB = -50.0
"""The spectrogram picture's colour range starts this far below its maximum, dB."""
PICTURE_PAD = 0.15
"""Margin above and below the Doppler band the picture shows, fraction of its width."""
PICTURE_MIN_BAND = 1.0
"""m/s: the margins are those of a band at least this wide (a body standing still)."""
PICTURE_SIZE, PICTURE_DPI = (9.0, 4.5), 110
"""The picture's size, inches, and resolution, dots per inch (990 x 495 pixels)."""


def _point(text: str) -> tuple[float, float, float]:
    try:
        x, y, z = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise ParameterError("--radar", text, "a point X,Y,Z in metres") from exc
    return x, y, z


def add_walk_options(p: argparse.ArgumentParser, duration: float) -> None:
    """The walk options of the sensing commands (a subset of ``freewalk walk``'s, same
    meaning); ``duration``: the default ``--duration``, seconds."""
    p.add_argument("--vr", default=str(DEFAULT_WALK_VR),
                   help="VR schedule (as for freewalk walk)")
    p.add_argument("--height", type=float, default=DEFAULT_HEIGHT, help="body height H, m")
    p.add_argument("--model", default="calibrated", help="control-point table")
    p.add_argument("--duration", type=float, default=duration,
                   help=f"seconds (default {duration:g})")
    p.add_argument("--path", default="line", help="line, circle:R or a file")
    p.add_argument("--style", help="a shipped style or a style file")
    p.add_argument("--seed", type=int, default=0, help="seed of the style's noise")
    p.add_argument("--constraint", type=int, default=3,
                   help="support constraint 0 (none) to 5 (4.3); default 3: planted feet")


def walk_arguments(args: argparse.Namespace) -> dict[str, Any]:
    """The keyword arguments of :func:`~freewalk.walking.clip.walk_clip` (or ``walk_chunks``)
    that :func:`add_walk_options` gives: the VR schedule and the walk's options."""
    from freewalk.paths import parse_path
    from freewalk.walking.options import WalkOptions
    from freewalk.walking.schedule import parse_schedule

    options = WalkOptions.make(1, height=args.height, model=args.model,
                               path=parse_path(args.path), style=args.style, seed=args.seed,
                               constraint=args.constraint)
    return {"vr": parse_schedule(args.vr, "--vr"), "options": options}


def add_radar_command(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("radar", help="a walk's monostatic radar return and its "
                              "micro-Doppler spectrogram (.npz arrays or .png picture)")
    add_walk_options(p, RADAR_DURATION)
    p.add_argument("--carrier", type=float, default=CARRIER, help="carrier frequency, Hz")
    p.add_argument("--prf", type=float, default=PRF, help="pulse repetition frequency, Hz")
    p.add_argument("--radar", default=RADAR_AT, help="radar position X,Y,Z, metres")
    p.add_argument("--noise-db", type=float, help="white noise this far below the signal")
    p.add_argument("--window", default="hann", help="STFT window (scipy.signal)")
    p.add_argument("--nperseg", type=int, default=NPERSEG, help="STFT samples per segment")
    p.add_argument("--noverlap", type=int, help="STFT overlap (default 7/8 of nperseg)")
    p.add_argument("-o", "--output", required=True, help="OUT.npz or OUT.png")
    p.set_defaults(func=cmd_radar)


def add_segments_command(
        subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("segments", help="a walk's body segments (centre, velocity, "
                              "axis, length per frame) as a CSV")
    add_walk_options(p, DEFAULT_DURATION)
    p.add_argument("--fps", type=float, default=DEFAULT_FPS,
                   help=f"frames per second (default {DEFAULT_FPS:g})")
    p.add_argument("-o", "--output", required=True, help="OUT.csv")
    p.set_defaults(func=cmd_segments)


def cmd_segments(args: argparse.Namespace) -> int:
    """Walk (as ``freewalk walk``, chunk by chunk) and write the segment CSV as it goes."""
    from freewalk.io.atomic import check_output
    from freewalk.io.tables import write_segments_csv
    from freewalk.walking.clip import walk_chunks

    out = check_output(args.output, (".csv",))
    stream = walk_chunks(args.duration, args.fps, **walk_arguments(args))
    with ProgressBar(stream.frames, f"segments to {out.name}") as tick:
        write_segments_csv(stream, out, tick)
    print(out)
    return 0


def cmd_radar(args: argparse.Namespace) -> int:
    """Walk (as ``freewalk walk``), then compute the radar return and write it."""
    from freewalk.io.atomic import atomic_output, check_output
    from freewalk.sensing.radar import radar
    from freewalk.sensing.segments import segments
    from freewalk.walking.clip import walk_clip

    out = check_output(args.output, (".npz", ".png"))
    where = _point(args.radar)
    fps = min(float(args.prf), MAX_WALK_FPS)
    motion = walk_clip(args.duration, fps, **walk_arguments(args))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = radar(motion, args.carrier, args.prf, where, args.noise_db, args.window,
                  args.nperseg, args.noverlap)
    for w in caught:
        print(f"freewalk radar: warning: {w.message}")
    if out.suffix.lower() == ".png":
        _picture(r, out, args)
    else:
        seg = segments(motion)
        with atomic_output(out) as tmp, tmp.open("wb") as fh:
            np.savez_compressed(
                fh, time=r.time, signal=r.signal, carrier=args.carrier, prf=r.prf,
                wavelength=r.wavelength, radar=np.asarray(where),
                spectrogram_db=r.spectrogram_db, spectrogram_time=r.spectrogram_time,
                doppler_velocity=r.doppler_velocity, range_bins=r.range_bins,
                range_time=r.range_time, max_unaliased_velocity=r.max_unaliased_velocity,
                segment_time=motion.times, segment_names=np.array(seg.names),
                segment_positions=seg.positions, segment_velocities=seg.velocities,
                segment_axes=seg.axes, segment_lengths=seg.lengths)
    print(out)
    return 0


def _picture(r: object, out: Path, args: argparse.Namespace) -> None:
    """The spectrogram with its axes: time (s) and Doppler velocity (m/s), dB."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from freewalk.io.atomic import atomic_output

    fig, ax = plt.subplots(figsize=PICTURE_SIZE, dpi=PICTURE_DPI)
    t = r.spectrogram_time  # type: ignore[attr-defined]
    v = r.doppler_velocity  # type: ignore[attr-defined]
    db = r.spectrogram_db  # type: ignore[attr-defined]
    im = ax.pcolormesh(t, v, db, vmin=PICTURE_FLOOR_DB, vmax=0, shading="nearest",
                       cmap="viridis")
    seen = v[(db > PICTURE_FLOOR_DB).any(axis=1)]
    if seen.size:
        pad = PICTURE_PAD * max(float(np.ptp(seen)), PICTURE_MIN_BAND)
        ax.set_ylim(float(seen.min()) - pad, float(seen.max()) + pad)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("Doppler velocity (m/s, + approaching)")
    ax.set_title(f"micro-Doppler of a walk: VR {args.vr}, carrier {args.carrier / 1e9:g} GHz, "
                 f"PRF {args.prf:g} Hz, radar at {args.radar} m")
    fig.colorbar(im, ax=ax, label="power (dB of the maximum)")
    fig.tight_layout()
    with atomic_output(out) as tmp, tmp.open("wb") as fh:
        fig.savefig(fh, format="png")
    plt.close(fig)
