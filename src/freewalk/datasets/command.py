"""``freewalk dataset``: many clips with parameters drawn from a SPEC, on Dask, as Parquet
shards (docs/datasets.md)."""

from __future__ import annotations

import argparse
from collections.abc import Callable


def _point(text: str) -> tuple[float, float, float]:
    from freewalk.errors import DatasetError

    try:
        x, y, z = (float(v) for v in text.split(","))
    except ValueError as exc:
        raise DatasetError(f"--radar-at={text!r}: expected a point X,Y,Z in metres") from exc
    return x, y, z


def add_dataset_command(
        subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Register ``freewalk dataset`` (handler in ``func``)."""
    p = subparsers.add_parser("dataset", help="many walks with parameters drawn from a SPEC, "
                              "computed on Dask, written as Parquet shards")
    p.add_argument("--clips", type=int, required=True, help="number of clips N (>= 1)")
    p.add_argument("--duration", type=float, default=10.0, help="seconds per clip")
    p.add_argument("--fps", type=float, default=60.0, help="frames per second")
    p.add_argument("--vary", default="{}", help="SPEC: a JSON/YAML object or a .json/.yaml "
                   "file of ranges or choices per parameter (docs/datasets.md)")
    p.add_argument("-o", "--output", required=True, help="dataset folder DIR")
    p.add_argument("--seed", type=int, default=0, help="the dataset's seed")
    p.add_argument("--shard-size", type=int, default=8, help="clips per shard (per task)")
    p.add_argument("--scheduler", help="address of a running Dask scheduler (tcp://HOST:PORT); "
                   "default: a local cluster")
    p.add_argument("--workers", type=int, default=2, help="local cluster's worker processes")
    p.add_argument("--resume", action="store_true",
                   help="complete the dataset already in DIR (same arguments)")
    p.add_argument("--segments", action="store_true", help="also segment kinematics")
    p.add_argument("--radar", action="store_true", help="also the radar return of each clip")
    p.add_argument("--carrier", type=float, default=5.8e9, help="radar carrier, Hz")
    p.add_argument("--prf", type=float, default=1000.0, help="radar pulse rate, Hz")
    p.add_argument("--radar-at", default="-5,0,1", help="radar position X,Y,Z, metres")
    p.set_defaults(func=cmd_dataset)


def cmd_dataset(args: argparse.Namespace) -> int:
    """Check everything, then build the dataset; the progress bar (in frames of finished
    shards) appears once the checks have passed and the cluster answers."""
    from contextlib import ExitStack

    from freewalk.cli import ProgressBar
    from freewalk.datasets.generate import build
    from freewalk.datasets.shards import RadarOptions

    radar = (RadarOptions(args.carrier, args.prf, _point(args.radar_at)) if args.radar
             else None)
    frames = max(1, int(round(args.duration * args.fps)))
    with ExitStack() as stack:
        ticks: list[Callable[[int, int], None]] = []

        def progress(done: int, total: int) -> None:
            if not ticks:
                ticks.append(stack.enter_context(ProgressBar(total * frames, "dataset")))
            ticks[0](done * frames, total * frames)

        meta = build(args.output, args.clips, args.duration, args.fps, args.vary,
                     seed=args.seed, shard_size=args.shard_size, segments=args.segments,
                     radar=radar, scheduler=args.scheduler, workers=args.workers,
                     resume=args.resume, progress=progress)
    print(meta)
    return 0
