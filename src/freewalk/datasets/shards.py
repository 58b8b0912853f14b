"""A dataset's clips as Parquet shards: what one task computes and writes, and how a clip is
read back.

Layout of a dataset folder (docs/datasets.md):

- ``dataset.json``: the request (:class:`DatasetConfig`), written before any shard; a rerun
  with ``--resume`` must ask for the same.
- ``shards/frames-SSSSS.parquet``: one row per frame of the shard's clips, wide: ``clip``,
  ``frame``, ``time``, then ``<Joint>.x|y|z`` (21 joints, world, metres), ``angle.<Side>.<dof>``
  (the legs' 7 DOFs after the correction, radians), ``coach.<Side>.<dof>`` (before it),
  ``support.<Side>``, ``contact.<Side>``, ``active_support.<Side>`` (0 none, 1 heel, 2 base,
  3 toe, 4 extremity), ``phase.<Side>``, ``double_support``, ``residual`` and, with
  ``--segments``, ``segment.<name>.x|y|z``, ``velocity.<name>.x|y|z``, ``axis.<name>.x|y|z``.
  Its schema metadata ``freewalk.clips`` holds each clip's measured summary (frames, mean
  speed).
- ``shards/radar-SSSSS.parquet`` (with ``--radar``): one row per pulse: ``clip``, ``pulse``,
  ``time``, ``signal.re``, ``signal.im`` (the complex baseband return).
- ``metadata.parquet``: one row per clip, its parameters, walk seed, shard and summary; written
  last, when every shard is there.

Each file is written atomically (a part file renamed into place): a file that exists is
complete, so a shard is done when its files exist."""

from __future__ import annotations

import json
import warnings
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from freewalk.checks import FloatArray
from freewalk.datasets.spec import Spec, parse_spec

FORMAT = "freewalk.dataset/1"
SIDES = ("Left", "Right")


@dataclass(frozen=True)
class RadarOptions:
    """The radar of ``--radar`` (see :func:`freewalk.sensing.radar`)."""

    carrier: float = 5.8e9
    prf: float = 1000.0
    position: tuple[float, float, float] = (-5.0, 0.0, 1.0)


@dataclass(frozen=True)
class DatasetConfig:
    """Everything that decides a dataset's content (not how it is computed: workers and
    scheduler are left out)."""

    clips: int
    duration: float
    fps: float
    spec: dict[str, Any]
    seed: int = 0
    shard_size: int = 8
    segments: bool = False
    radar: RadarOptions | None = None
    format: str = FORMAT
    parsed: Spec | None = field(default=None, compare=False, repr=False)

    @property
    def shards(self) -> int:
        return -(-self.clips // self.shard_size)

    def shard_clips(self, shard: int) -> range:
        return range(shard * self.shard_size, min(self.clips, (shard + 1) * self.shard_size))

    def frames_per_clip(self) -> int:
        return int(round(self.duration * self.fps))

    def draw(self, index: int) -> dict[str, Any]:
        """Clip ``index``'s parameters (:meth:`Spec.draw`)."""
        spec = self.parsed if self.parsed is not None else parse_spec(self.spec)
        return spec.draw(self.seed, index)

    def to_json(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop("parsed")
        if self.radar is not None:
            out["radar"]["position"] = list(self.radar.position)
        return out

    @staticmethod
    def from_json(data: dict[str, Any]) -> DatasetConfig:
        radar = data.get("radar")
        opts = None if radar is None else RadarOptions(
            float(radar["carrier"]), float(radar["prf"]), tuple(radar["position"]))
        return DatasetConfig(clips=int(data["clips"]), duration=float(data["duration"]),
                             fps=float(data["fps"]), spec=data["spec"], seed=int(data["seed"]),
                             shard_size=int(data["shard_size"]),
                             segments=bool(data["segments"]), radar=opts,
                             format=str(data["format"]))


def frames_file(directory: Path, shard: int) -> Path:
    return directory / "shards" / f"frames-{shard:05d}.parquet"


def radar_file(directory: Path, shard: int) -> Path:
    return directory / "shards" / f"radar-{shard:05d}.parquet"


def shard_done(directory: Path, config: DatasetConfig, shard: int) -> bool:
    """Whether every file of ``shard`` is in place (each is written atomically)."""
    files = [frames_file(directory, shard)]
    if config.radar is not None:
        files.append(radar_file(directory, shard))
    return all(f.is_file() for f in files)


def walk(config: DatasetConfig, params: dict[str, Any]) -> Any:
    """The clip of ``params`` (a row of the metadata), as :func:`freewalk.walking.clip.walk_clip`
    computes it."""
    from freewalk.paths import parse_path
    from freewalk.walking.clip import walk_clip
    from freewalk.walking.schedule import Schedule

    vr = Schedule(np.array([0.0, config.duration]),
                  np.array([float(params["vr"]), float(params["vr_end"])]))
    style = None if params["style"] == "none" else params["style"]
    return walk_clip(config.duration, config.fps, vr=vr, height=float(params["height"]),
                     model=params["model"], path=parse_path(params["path"]), style=style,
                     seed=int(params["seed"]), constraint=int(params["constraint"]))


def frame_columns(config: DatasetConfig, motion: Any) -> dict[str, FloatArray]:
    """The frame table's columns of one clip (see the module docstring)."""
    from freewalk.model.skeleton import JOINTS
    from freewalk.walking.ik import DOFS
    from freewalk.walking.metrics import _leg_angles

    pose = motion.pose
    cols: dict[str, FloatArray] = {"time": np.asarray(pose.time, dtype=np.float64)}
    for j, name in enumerate(JOINTS):
        for a, axis in enumerate("xyz"):
            cols[f"{name}.{axis}"] = pose.positions[:, j, a]
    angles = _leg_angles(motion)
    for s, side in enumerate(SIDES):
        for d, dof in enumerate(DOFS):
            cols[f"angle.{side}.{dof}"] = angles[:, s, d]
            cols[f"coach.{side}.{dof}"] = pose.coach[:, s, d]
    for s, side in enumerate(SIDES):
        cols[f"support.{side}"] = pose.support[:, s]
        cols[f"contact.{side}"] = pose.contact[:, s]
        cols[f"active_support.{side}"] = pose.active_support[:, s].astype(np.int8)
        cols[f"phase.{side}"] = pose.phase[:, s]
    cols["double_support"] = pose.double_support
    cols["residual"] = np.broadcast_to(np.asarray(pose.residual, dtype=np.float64),
                                       (motion.frames,))
    if config.segments:
        from freewalk.sensing import segments

        seg = segments(motion)
        for prefix, values in (("segment", seg.positions), ("velocity", seg.velocities),
                               ("axis", seg.axes)):
            for k, name in enumerate(seg.names):
                for a, axis in enumerate("xyz"):
                    cols[f"{prefix}.{name}.{axis}"] = values[:, k, a]
    return cols


def radar_columns(config: DatasetConfig, motion: Any) -> dict[str, FloatArray]:
    """The radar table's columns of one clip: the complex return at each pulse."""
    from freewalk.sensing import radar

    assert config.radar is not None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # aliasing: the request's choice, documented
        r = radar(motion, config.radar.carrier, config.radar.prf, config.radar.position)
    return {"time": r.time, "signal.re": r.signal.real, "signal.im": r.signal.imag}


def _table(index_name: str, parts: list[tuple[int, dict[str, FloatArray]]],
           meta: dict[str, str] | None = None) -> Any:
    """One Arrow table of the clips' columns, with ``clip`` and ``index_name`` first."""
    import pyarrow as pa

    names = list(parts[0][1])
    n = [len(c["time"]) for _, c in parts]
    data: dict[str, Any] = {
        "clip": np.concatenate([np.full(k, i, dtype=np.int32) for (i, _), k in zip(parts, n,
                                                                               strict=True)]),
        index_name: np.concatenate([np.arange(k, dtype=np.int32) for k in n]),
    }
    for name in names:
        data[name] = np.concatenate([np.asarray(c[name]) for _, c in parts])
    table = pa.table(data)
    if meta:
        table = table.replace_schema_metadata({k.encode(): v.encode() for k, v in meta.items()})
    return table


def write_shard(directory: str, config_json: dict[str, Any], shard: int) -> int:
    """Compute and write shard ``shard`` of the dataset in ``directory`` (a Dask task: only
    the clip count comes back). The radar file first, the frames file last, each atomically;
    a shard already complete is left alone."""
    import pyarrow.parquet as pq

    from freewalk.io.atomic import atomic_output

    folder = Path(directory)
    config = DatasetConfig.from_json(config_json)
    config = replace(config, parsed=parse_spec(config.spec))  # parsed once per shard
    clips = config.shard_clips(shard)
    if shard_done(folder, config, shard):
        return len(clips)
    frames: list[tuple[int, dict[str, FloatArray]]] = []
    pulses: list[tuple[int, dict[str, FloatArray]]] = []
    summary = []
    for i in clips:
        params = config.draw(i)
        motion = walk(config, params)
        frames.append((i, frame_columns(config, motion)))
        if config.radar is not None:
            pulses.append((i, radar_columns(config, motion)))
        summary.append(clip_summary(i, motion))
        del motion
    if config.radar is not None:
        with atomic_output(radar_file(folder, shard)) as tmp:
            pq.write_table(_table("pulse", pulses), tmp)
    table = _table("frame", frames, {"freewalk.clips": json.dumps(summary)})
    with atomic_output(frames_file(folder, shard)) as tmp:
        pq.write_table(table, tmp)
    return len(clips)


def clip_summary(index: int, motion: Any) -> dict[str, Any]:
    """What the metadata table records of a computed clip: frames, mean speed along the path
    (m/s), the correction's largest residual (m)."""
    t = motion.times
    progress = np.asarray(motion.pose.progress, dtype=np.float64)
    span = float(t[-1] - t[0]) if motion.frames > 1 else 0.0
    speed = float((progress[-1] - progress[0]) / span) if span > 0 else 0.0
    return {"clip": index, "frames": motion.frames, "speed": speed,
            "residual_max": float(np.max(np.asarray(motion.pose.residual)))}


def read_summaries(directory: Path, config: DatasetConfig) -> list[dict[str, Any]]:
    """Every clip's summary, from the frames files' schema metadata (nothing else is read)."""
    import pyarrow.parquet as pq

    out: list[dict[str, Any]] = []
    for shard in range(config.shards):
        meta = pq.read_schema(frames_file(directory, shard)).metadata or {}
        out.extend(json.loads(meta[b"freewalk.clips"]))
    return out
