"""Throughput of ``freewalk dataset`` on this machine (issue 14's targets).

Prints, for the same clips (VR uniform on [0.8, 1.8], height normal, line and circle paths):

- clip-seconds generated per wall second on a local Dask cluster of ``--workers`` processes
  (one thread each), without the correction (constraint 0), with it (constraint 3) and with
  it plus the radar return of every clip;
- the largest worker's peak resident memory so far (a shard at a time: it grows with the
  shard size and the clips' length, not with the number of clips);
- the overhead of Dask: the same shards written by a plain loop in this process against a
  local cluster of one worker (same work, same files), ``dask / loop - 1``.

Every timing covers computing and writing the shards and the metadata table, not the
cluster's start (printed apart); the workers and this process are warmed first (numba's
compilation, imports). The machine is shared: run twice and take the lower figures.

    python bench/bench_dataset.py [--duration 10] [--clips 32] [--workers 2] [--repeats 3]
                                  [--quick]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path
from typing import Any

from freewalk.datasets.generate import _run, _start, dask_client, write_metadata
from freewalk.datasets.shards import DatasetConfig, RadarOptions, write_shard
from freewalk.datasets.spec import parse_spec

SPEC: dict[str, Any] = {"vr": {"uniform": [0.8, 1.8]},
                        "height": {"normal": [1.72, 0.08], "clip": [1.5, 1.95]},
                        "path": {"choice": ["line", "circle:4"]}}


def _config(clips: int, duration: float, fps: float, constraint: int, shard: int,
            radar: bool) -> DatasetConfig:
    spec = {**SPEC, "constraint": constraint}
    return DatasetConfig(clips=clips, duration=duration, fps=fps, spec=spec, seed=1,
                         shard_size=shard, radar=RadarOptions(prf=1000.0) if radar else None,
                         parsed=parse_spec(spec))


def _warm() -> int:
    """Compile and import on a worker what a shard needs (one short clip and its radar)."""
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "shards").mkdir()
        write_shard(d, _config(1, 1.0, 30.0, 3, 1, True).to_json(), 0)
    return 0


def _peak_rss_mb() -> float:
    """This process's peak resident memory so far, MB (Linux reports kB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def on_dask(client: Any, config: DatasetConfig) -> float:
    """Wall seconds to write ``config``'s dataset through ``client`` (a fresh folder)."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        _start(Path(d), config)
        _run(client, Path(d), config, None)
        write_metadata(Path(d), config)
        return time.perf_counter() - t0


def in_loop(config: DatasetConfig) -> float:
    """Wall seconds to write the same shards one after the other in this process."""
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        _start(Path(d), config)
        for s in range(config.shards):
            write_shard(d, config.to_json(), s)
        write_metadata(Path(d), config)
        return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=10.0, help="seconds per clip")
    ap.add_argument("--fps", type=float, default=60.0)
    ap.add_argument("--clips", type=int, default=32)
    ap.add_argument("--shard-size", type=int, default=8, help="clips per task (the CLI default)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3, help="runs of the overhead's pair")
    ap.add_argument("--quick", action="store_true", help="4 clips of 5 s")
    a = ap.parse_args()
    if a.quick:
        a.clips, a.duration = 4, 5.0
    total = a.clips * a.duration
    print(f"{a.clips} clips of {a.duration:g} s at {a.fps:g} fps ({total:g} clip-seconds), "
          f"{a.shard_size} clips per shard")
    _warm()
    t0 = time.perf_counter()
    with dask_client(None, a.workers) as client:
        print(f"local cluster of {a.workers} workers started in {time.perf_counter() - t0:.2f} s")
        client.run(_warm)
        for label, constraint, radar in (("without correction (constraint 0)", 0, False),
                                         ("with correction (constraint 3)", 3, False),
                                         ("with correction and radar (1 kHz)", 3, True)):
            wall = on_dask(client, _config(a.clips, a.duration, a.fps, constraint,
                                           a.shard_size, radar))
            peak = max(client.run(_peak_rss_mb).values())
            print(f"  {label:36s} {wall:6.2f} s  {total / wall:7.1f} clip-s per wall s  "
                  f"worker peak RSS {peak:5.0f} MB")
    print("Dask overhead, constraint 3, one worker against a plain loop in one process "
          f"(best of {a.repeats}, alternated):")
    config = _config(a.clips, a.duration, a.fps, 3, a.shard_size, False)
    loops, dasks = [], []
    with dask_client(None, 1) as client:
        client.run(_warm)
        for _ in range(a.repeats):
            loops.append(in_loop(config))
            dasks.append(on_dask(client, config))
    loop, dask = min(loops), min(dasks)
    print(f"  plain loop {loop:6.2f} s, Dask (1 worker) {dask:6.2f} s: "
          f"overhead {100 * (dask / loop - 1):+.1f} %")
    print(f"load average (the machine is shared): {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
