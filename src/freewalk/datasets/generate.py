"""Generating a dataset on Dask: a local cluster (processes, one thread each) or an existing
scheduler; one task per shard, each writing its own files from the worker (only a clip count
comes back), so the client's and each worker's memory stay bounded by a shard.

Order of the checks, so that a refused request writes nothing: the request (clip count, SPEC),
the output folder (another dataset there is refused; the same one only with ``resume``), the
scheduler (a connection refused or silent for :data:`CONNECT_TIMEOUT` seconds), and only then
the folder, ``dataset.json`` and the shards. A worker lost mid-task (killed) has its task
rerun elsewhere by the scheduler; a shard's files are written atomically, so a half-written
shard never counts as done."""

from __future__ import annotations

import json
import os
import secrets
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from freewalk.datasets.shards import (
    DatasetConfig,
    frames_file,
    read_summaries,
    shard_done,
    write_shard,
)
from freewalk.datasets.spec import PARAMETERS, parse_spec
from freewalk.errors import DatasetError

CONNECT_TIMEOUT = 8.0
"""Seconds to wait for an existing scheduler before giving up (the request: under 10 s)."""
TASK_RETRIES = 2
"""Reruns of a shard whose task raised (a worker lost mid-task is rerun by the scheduler
itself, up to its ``allowed-failures``)."""
MAX_CLIPS = 10_000_000
"""Most clips of one dataset (``--clips``): a bound on its metadata table, far beyond the
throughput of a day on a cluster."""


def check_request(clips: int, duration: float, fps: float, shard_size: int,
                  workers: int, seed: int = 0) -> None:
    """The numeric arguments, before anything else."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise DatasetError(f"--seed={seed!r}: expected an integer 0 .. 2**63 - 1")
    if isinstance(clips, bool) or not isinstance(clips, int) or not 1 <= clips <= MAX_CLIPS:
        raise DatasetError(f"--clips={clips!r}: expected an integer 1 .. {MAX_CLIPS}")
    if not 0 < duration <= 3600:
        raise DatasetError(f"--duration={duration!r}: expected seconds in (0, 3600]")
    if not 1 <= fps <= 1000:
        raise DatasetError(f"--fps={fps!r}: expected frames per second in [1, 1000]")
    if not 1 <= shard_size <= 10_000:
        raise DatasetError(f"--shard-size={shard_size!r}: expected clips per shard 1 .. 10000")
    if not 1 <= workers <= 256:
        raise DatasetError(f"--workers={workers!r}: expected 1 .. 256")


def check_folder(directory: Path, config: DatasetConfig, resume: bool) -> None:
    """Refuse a folder that holds anything but the same dataset resumed."""
    if not directory.exists():
        return
    if not directory.is_dir():
        raise DatasetError(f"-o {str(directory)!r} is a file; expected a dataset folder")
    stored = directory / "dataset.json"
    if not stored.is_file():
        if any(directory.iterdir()):
            raise DatasetError(f"-o {str(directory)!r} is a folder of other files (no "
                               "dataset.json): choose a new or empty folder")
        return
    try:
        old = json.loads(stored.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise DatasetError(f"-o {str(directory)!r}: unreadable dataset.json ({exc})") from exc
    new = config.to_json()
    if old != new:
        keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        shown = ", ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} asked" for k in keys)
        raise DatasetError(f"-o {str(directory)!r} holds another dataset ({shown}); choose "
                           "another folder")
    if not resume:
        raise DatasetError(f"-o {str(directory)!r} already holds this dataset: add --resume "
                           "to complete it (shards already written are kept)")


@contextmanager
def dask_client(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A Dask client: to ``scheduler`` if given (an unreachable one raises
    :class:`DatasetError` within :data:`CONNECT_TIMEOUT` s), else to a new local cluster of
    ``workers`` processes of one thread each."""
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)  # type: ignore[no-untyped-call]
        except (OSError, TimeoutError, ValueError) as exc:
            raise DatasetError(f"--scheduler={scheduler!r}: no Dask scheduler answered within "
                               f"{CONNECT_TIMEOUT:g} s ({exc}); expected tcp://HOST:PORT of a "
                               "running `dask scheduler`") from exc
        with client:
            yield client
        return
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1,  # type: ignore[no-untyped-call]
                           processes=True, dashboard_address=":0")
    with cluster, Client(cluster) as client:  # type: ignore[no-untyped-call]
        yield client


def build(directory: str | os.PathLike[str], clips: int, duration: float, fps: float,
          vary: str | dict[str, Any], seed: int = 0, shard_size: int = 8,
          segments: bool = False, radar: Any = None, scheduler: str | None = None,
          workers: int = 2, resume: bool = False,
          progress: Callable[[int, int], None] | None = None) -> Path:
    """Generate (or, with ``resume``, complete) the dataset of ``clips`` clips in
    ``directory``; return the metadata table's path. ``radar``: a
    :class:`~freewalk.datasets.shards.RadarOptions` or None; ``progress(done, total)`` is
    called in clips."""
    check_request(clips, duration, fps, shard_size, workers, seed)
    spec = parse_spec(vary)
    config = DatasetConfig(clips=clips, duration=float(duration), fps=float(fps),
                           spec=spec.source, seed=int(seed), shard_size=shard_size,
                           segments=segments, radar=radar, parsed=spec)
    folder = Path(directory)
    check_folder(folder, config, resume)
    with dask_client(scheduler, workers) as client:
        _start(folder, config)
        _run(client, folder, config, progress)
    return write_metadata(folder, config)


def _start(folder: Path, config: DatasetConfig) -> None:
    """The folder, its shards folder and ``dataset.json`` (atomically; kept on resume)."""
    from freewalk.io.atomic import atomic_output, check_folder

    check_folder(folder / "shards")
    stored = folder / "dataset.json"
    if not stored.is_file():
        with atomic_output(stored) as tmp:
            tmp.write_text(json.dumps(config.to_json(), indent=2) + "\n", encoding="utf-8")


def _run(client: Any, folder: Path, config: DatasetConfig,
         progress: Callable[[int, int], None] | None) -> None:
    """Submit the shards not yet complete and wait for them, reporting clips done."""
    from distributed import as_completed

    todo = [s for s in range(config.shards) if not shard_done(folder, config, s)]
    done = config.clips - sum(len(config.shard_clips(s)) for s in todo)
    if progress is not None:
        progress(done, config.clips)
    payload = config.to_json()
    run = secrets.token_hex(4)  # keys unique to this run: a finished key is never reused
    futures = [client.submit(write_shard, str(folder.resolve()), payload, s, pure=False,
                             retries=TASK_RETRIES, key=f"freewalk-shard-{s:05d}-{run}")
               for s in todo]
    try:
        for future in as_completed(futures):  # type: ignore[no-untyped-call]
            done += int(future.result())
            if progress is not None:
                progress(done, config.clips)
    finally:
        for future in futures:
            future.cancel()


def write_metadata(folder: Path, config: DatasetConfig) -> Path:
    """``metadata.parquet``: one row per clip, its drawn parameters, walk seed, shard and
    measured summary (read from the shards)."""
    import pandas as pd

    from freewalk.io.atomic import atomic_output

    missing = [s for s in range(config.shards) if not shard_done(folder, config, s)]
    if missing:
        raise DatasetError(f"{str(folder)!r}: shards {missing[:5]} missing; rerun with --resume")
    summaries = {s["clip"]: s for s in read_summaries(folder, config)}
    rows = []
    for i in range(config.clips):
        row: dict[str, Any] = {"clip": i, "shard": i // config.shard_size}
        row.update(config.draw(i))
        row.update({k: v for k, v in summaries[i].items() if k != "clip"})
        row["duration"], row["fps"] = config.duration, config.fps
        rows.append(row)
    columns = ["clip", "shard", *PARAMETERS, "seed", "frames", "speed", "residual_max",
               "duration", "fps"]
    table = pd.DataFrame(rows, columns=columns)
    out = folder / "metadata.parquet"
    with atomic_output(out) as tmp:
        table.to_parquet(tmp, index=False)
    assert frames_file(folder, 0).is_file()
    return out
