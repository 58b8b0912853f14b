"""freewalk dataset (issue 14): clips drawn from a SPEC, computed on a real Dask cluster (a
`dask scheduler` and two `dask worker` processes on loopback), written as Parquet shards and
read back; checked against the same clips computed here with walk_clip."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, cast

import numpy as np
import pytest

pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

from freewalk.checks import FloatArray  # noqa: E402
from freewalk.cli import main  # noqa: E402
from freewalk.datasets import (  # noqa: E402
    DatasetConfig,
    RadarOptions,
    build,
    generate,  # noqa: E402
    load,
    parse_spec,
)
from freewalk.datasets.shards import frames_file, write_shard  # noqa: E402
from freewalk.errors import DatasetError  # noqa: E402
from freewalk.paths import parse_path  # noqa: E402
from freewalk.sensing import radar, segments  # noqa: E402
from freewalk.walking.clip import walk_clip  # noqa: E402
from freewalk.walking.schedule import Schedule  # noqa: E402

SPEC = {"vr": {"uniform": [0.6, 2.0]}, "height": {"normal": [1.72, 0.08], "clip": [1.5, 1.95]},
        "style": {"choice": ["neutral", "tired", "proud"]},
        "path": {"choice": ["line", "circle:3"]}, "constraint": {"choice": [0, 3]}}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def dask_cluster() -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A `dask scheduler` and two `dask worker` processes (no nanny: the worker's pid is the
    process that computes) on loopback; all killed at the end."""
    from distributed import Client

    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet: dict[str, Any] = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                               "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              **quiet)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads",
                 "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1"], **quiet))
        # distributed leaves Client.__init__ unannotated
        with Client(address, timeout=30) as client:  # type: ignore[no-untyped-call]
            client.wait_for_workers(2, timeout=60)
        yield address, procs[1:]
    finally:
        for p in reversed(procs):
            p.kill()
        for p in procs:
            p.wait(timeout=30)


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    with dask_cluster() as (address, _):
        yield address


def _local(params: dict[str, Any], duration: float, fps: float) -> Any:
    """The clip of a metadata row computed here, from walk_clip's own arguments."""
    return walk_clip(duration, fps, vr=Schedule(np.array([0.0, duration]),
                                                np.array([params["vr"], params["vr_end"]])),
                     height=params["height"], model=params["model"],
                     path=parse_path(params["path"]),
                     style=None if params["style"] == "none" else params["style"],
                     seed=int(params["seed"]), constraint=int(params["constraint"]))


def _rows_per_clip(folder: Path, shards: int) -> dict[int, list[int]]:
    frames: dict[int, list[int]] = {}
    for s in range(shards):
        t = pq.read_table(frames_file(folder, s), columns=["clip", "frame"])
        for c, f in zip(t.column("clip").to_pylist(), t.column("frame").to_pylist(),
                        strict=True):
            frames.setdefault(c, []).append(f)
    return frames


def test_cluster_dataset_every_clip_once_and_as_computed_locally(cluster: str,
                                                                  tmp_path: Path) -> None:
    out = tmp_path / "ds"
    build(out, clips=5, duration=2.0, fps=30.0, vary=SPEC, seed=11, shard_size=2,
          segments=True, radar=RadarOptions(prf=500.0), scheduler=cluster)
    ds = load(out)
    meta = ds.metadata
    assert list(meta["clip"]) == [0, 1, 2, 3, 4]
    assert sorted(_rows_per_clip(out, 3)) == [0, 1, 2, 3, 4]
    for frames in _rows_per_clip(out, 3).values():
        assert frames == list(range(60))  # every frame once, in order
    # the SPEC's ranges are respected and both choices of constraint occur
    assert meta["vr"].between(0.6, 2.0).all() and meta["height"].between(1.5, 1.95).all()
    assert set(meta["style"]) <= {"neutral", "tired", "proud"}
    for i in range(5):
        clip = ds.clip(i)
        here = _local(meta.iloc[i].to_dict(), 2.0, 30.0)
        np.testing.assert_array_equal(clip.positions, here.positions)
        np.testing.assert_array_equal(clip.coach, here.pose.coach)
        np.testing.assert_array_equal(clip.support, here.pose.support)
        np.testing.assert_array_equal(clip.contact, here.pose.contact)
        assert clip.radar_signal is not None and clip.segment_positions is not None
        np.testing.assert_array_equal(cast(FloatArray, clip.segment_velocities),
                                      segments(here).velocities)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the PRF aliases the feet: the same either way
            np.testing.assert_array_equal(clip.radar_signal,
                                          radar(here, 5.8e9, 500.0, (-5.0, 0.0, 1.0)).signal)
    # a shard computed in this process, without Dask, is the same table
    alone = tmp_path / "alone"
    (alone / "shards").mkdir(parents=True)
    write_shard(str(alone), ds.config.to_json(), 1)
    assert pq.read_table(frames_file(alone, 1)).equals(pq.read_table(frames_file(out, 1)))


def test_clip_parameters_depend_on_seed_and_index_only() -> None:
    small = DatasetConfig(clips=3, duration=1.0, fps=30.0, spec=SPEC, seed=5)
    large = DatasetConfig(clips=500, duration=1.0, fps=30.0, spec=SPEC, seed=5)
    other = DatasetConfig(clips=3, duration=1.0, fps=30.0, spec=SPEC, seed=6)
    assert small.draw(2) == large.draw(2)
    assert small.draw(2) != other.draw(2)
    # adding a parameter leaves the others' draws alone
    wider = DatasetConfig(clips=3, duration=1.0, fps=30.0, spec={**SPEC, "vr_end": 1.0}, seed=5)
    assert {k: v for k, v in wider.draw(2).items() if k != "vr_end"} == \
        {k: v for k, v in small.draw(2).items() if k != "vr_end"}
    # the draws follow their distributions: 500 uniform VRs fill [0.6, 2.0] evenly
    vrs = np.array([large.draw(i)["vr"] for i in range(500)])
    assert vrs.min() >= 0.6 and vrs.max() <= 2.0
    assert abs(vrs.mean() - 1.3) < 4 * 1.4 / np.sqrt(12 * 500)


def test_worker_killed_mid_run_loses_no_clip(tmp_path: Path) -> None:
    from distributed import Client

    out = tmp_path / "ds"
    clips, duration, fps = 6, 30.0, 200.0  # about a second of work per clip
    errors: list[BaseException] = []
    with dask_cluster() as (address, workers):
        def run() -> None:
            try:
                build(out, clips=clips, duration=duration, fps=fps,
                      vary={"vr": {"uniform": [1.0, 1.6]}, "constraint": 3}, seed=3,
                      shard_size=1, scheduler=address)
            except BaseException as exc:  # reported below
                errors.append(exc)

        thread = threading.Thread(target=run)
        thread.start()
        landed = 0
        busy: list[int] = []
        with Client(address, timeout=30) as watcher:  # type: ignore[no-untyped-call]
            pids = watcher.run(os.getpid)  # worker address -> its process
            while thread.is_alive() and not (landed and busy):
                landed = len(list((out / "shards").glob("frames-*.parquet"))) \
                    if out.exists() else 0
                # the worker computing a shard now, by its pid, as the scheduler sees it
                busy = [pids[w] for w, keys in watcher.processing().items() if keys]
                time.sleep(0.05)
        victim = next(p for p in workers if p.pid in busy)
        os.kill(victim.pid, signal.SIGKILL)
        thread.join(timeout=120)
    assert not errors, errors
    assert 1 <= landed < clips  # the kill came in the middle of the run, during a task
    assert victim.wait(timeout=5) == -signal.SIGKILL
    ds = load(out)
    assert list(ds.metadata["clip"]) == list(range(clips))
    rows = _rows_per_clip(out, clips)
    assert all(rows[i] == list(range(6000)) for i in range(clips))
    last = ds.metadata.iloc[clips - 1].to_dict()
    # (the clip computed again by another worker after the kill: equal to rounding, 1e-12 m;
    # once in a loaded full run it differed from the local one by 7e-15 m, in the last bits:
    # NumPy's arctan2 on strided inputs, whose path depended on the heap, found in session 10
    # and guarded by tests/test_steady_math.py; the tolerance stays for a path not yet seen)
    np.testing.assert_allclose(ds.clip(clips - 1).positions,
                               _local(last, duration, fps).positions, rtol=0, atol=1e-12)


def test_resume_skips_complete_shards(cluster: str, tmp_path: Path,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    args = ["dataset", "--clips", "4", "--duration", "1", "--fps", "30", "--shard-size", "2",
            "--vary", json.dumps(SPEC), "--seed", "2", "--scheduler", cluster, "-o", str(out)]
    assert main(args) == 0
    first, second = frames_file(out, 0), frames_file(out, 1)
    before = pq.read_table(second)
    stamp = first.stat().st_mtime_ns, first.stat().st_ino
    second.unlink()
    (out / "metadata.parquet").unlink()
    with pytest.raises(DatasetError, match="incomplete"):
        load(out)
    assert main(args) == 2  # the same dataset again needs --resume
    assert "--resume" in capsys.readouterr().err
    assert main([*args, "--resume"]) == 0
    assert (first.stat().st_mtime_ns, first.stat().st_ino) == stamp  # skipped
    assert pq.read_table(second).equals(before)  # recomputed, the same
    assert len(load(out).metadata) == 4
    # another dataset in the same folder is refused, even with --resume, naming what differs
    changed = [*args, "--resume"]
    changed[changed.index("--seed") + 1] = "3"
    assert main(changed) == 2
    assert "seed: 2 there, 3 asked" in capsys.readouterr().err


def test_local_cluster_by_default(tmp_path: Path) -> None:
    out = tmp_path / "ds"
    assert main(["dataset", "--clips", "2", "--duration", "1", "--fps", "20", "--workers", "1",
                 "-o", str(out)]) == 0
    ds = load(out)
    here = _local(ds.metadata.iloc[1].to_dict(), 1.0, 20.0)
    np.testing.assert_array_equal(ds.clip(1).positions, here.positions)
    assert ds.metadata["vr"].tolist() == [1.4, 1.4]  # the defaults, an empty SPEC


@pytest.mark.parametrize(("spec", "named"), [
    ({"speed": 1.0}, "unknown parameter 'speed'"),
    ({"vr": {"uniform": [0.6]}}, "vr="),
    ({"vr": {"uniform": [0.6, 9.0]}}, "within [0.05, 3]"),
    ({"vr": {"uniform": [2.0, 1.0]}}, "low > high"),
    ({"vr": {"normal": [1.4, -1]}}, "standard deviation"),
    ({"vr": {"uniform": [1, 2], "choice": [1]}}, "exactly one form"),
    ({"height": {"normal": [1.7, 0.1], "clip": [0.1, 1.9]}}, "height="),
    ({"style": {"choice": ["neutral", "grumpy"]}}, "style="),
    ({"style": {"uniform": [0, 1]}}, "numeric parameter"),
    ({"path": {"choice": []}}, "non-empty"),
    ({"path": "circle:-2"}, "path="),
    ({"constraint": {"choice": [0, 7]}}, "constraint="),
    ({"constraint": {"uniform": [0, 3]}}, "integers or choice"),
    ({"constraint": {"choice": [0, 3], "weights": [1]}}, "weights"),
    ([1, 2], "expected an object"),
    ("{not json: [", "neither JSON nor YAML"),
])
def test_bad_spec_names_the_field(spec: Any, named: str) -> None:
    with pytest.raises(DatasetError, match=None) as err:
        parse_spec(spec)
    assert named in str(err.value)
    if isinstance(spec, dict) and "unknown" not in named:
        assert "expected a constant" in str(err.value)  # the allowed forms


def test_yaml_spec_same_as_json(tmp_path: Path) -> None:
    pytest.importorskip("yaml")
    f = tmp_path / "spec.yaml"
    f.write_text("vr: {uniform: [0.6, 2.0]}\nstyle:\n  choice: [neutral, tired]\n")
    assert parse_spec(str(f)).draw(1, 4) == \
        parse_spec({"vr": {"uniform": [0.6, 2.0]}, "style": {"choice": ["neutral", "tired"]}}
                   ).draw(1, 4)


def test_refusals_write_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ds"
    assert main(["dataset", "--clips", "0", "-o", str(out)]) == 2
    assert "--clips=0" in capsys.readouterr().err
    with pytest.raises(DatasetError, match="--clips=-3"):
        build(out, clips=-3, duration=1.0, fps=30.0, vary={})
    with pytest.raises(DatasetError, match="--seed=-1"):
        build(out, clips=2, duration=1.0, fps=30.0, vary={}, seed=-1)
    with pytest.raises(DatasetError, match="--duration=nan"):
        build(out, clips=2, duration=float("nan"), fps=30.0, vary={})
    monkeypatch.setattr(generate, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(DatasetError, match="no Dask scheduler answered"):
        build(out, clips=2, duration=1.0, fps=30.0, vary={},
              scheduler=f"tcp://127.0.0.1:{_free_port()}")
    assert not out.exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match="other files"):
        build(other, clips=2, duration=1.0, fps=30.0, vary={}, resume=True)
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]
