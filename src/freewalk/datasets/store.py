"""Reading a dataset back: :func:`load` gives the metadata table (pandas) and the clips on
demand (one shard file read, filtered to the clip's rows)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from freewalk.checks import FloatArray
from freewalk.datasets.shards import SIDES, DatasetConfig, frames_file, radar_file
from freewalk.errors import DatasetError


@dataclass(frozen=True)
class Clip:
    """One clip of a dataset, arrays with the frame axis first."""

    index: int
    params: dict[str, Any]
    """The clip's row of the metadata (parameters, walk seed, summary)."""
    time: FloatArray
    positions: FloatArray
    """(F, 21, 3) world joint positions (skeleton.JOINTS order), metres."""
    angles: FloatArray
    """(F, 2, 7) legs' DOFs after the correction (ik.DOFS order; Left, Right), radians."""
    coach: FloatArray
    """(F, 2, 7) the same before the correction."""
    support: NDArray[Any]
    """(F, 2) booleans, as are ``contact`` and (F,) ``double_support``."""
    contact: NDArray[Any]
    active_support: NDArray[Any]
    """(F, 2) int8: 0 none, 1 heel, 2 base, 3 toe, 4 extremity."""
    phase: FloatArray
    """(F, 2) t%l, t%r."""
    double_support: NDArray[Any]
    segment_positions: FloatArray | None = None
    """(F, 14, 3) with ``--segments`` (sensing.SEGMENT_NAMES order), also velocities, axes."""
    segment_velocities: FloatArray | None = None
    segment_axes: FloatArray | None = None
    radar_time: FloatArray | None = None
    radar_signal: NDArray[np.complex128] | None = None
    """(P,) complex baseband return at each pulse, with ``--radar``."""


class Dataset:
    """A dataset folder: ``metadata`` (a pandas DataFrame, one row per clip) and
    :meth:`clip`."""

    def __init__(self, directory: Path, config: DatasetConfig, metadata: Any) -> None:
        self.directory = directory
        self.config = config
        self.metadata = metadata

    def __len__(self) -> int:
        return int(self.config.clips)

    def clip(self, index: int) -> Clip:
        """Clip ``index`` read from its shard."""
        import pyarrow.parquet as pq

        from freewalk.model.skeleton import JOINTS
        from freewalk.walking.ik import DOFS

        if not 0 <= index < self.config.clips:
            raise DatasetError(f"clip={index!r}: expected 0 .. {self.config.clips - 1}")
        shard = index // self.config.shard_size
        t = pq.read_table(frames_file(self.directory, shard), filters=[("clip", "==", index)])

        def stack(names: list[str], shape: tuple[int, ...]) -> NDArray[Any]:
            cols = [t.column(n).to_numpy() for n in names]
            out: NDArray[Any] = np.stack(cols, axis=-1).reshape(len(t), *shape)
            return out

        def sided(prefix: str) -> NDArray[Any]:
            return stack([f"{prefix}.{s}" for s in SIDES], (2,))

        extra: dict[str, Any] = {}
        if self.config.segments:
            from freewalk.sensing import SEGMENT_NAMES

            for key, prefix in (("segment_positions", "segment"),
                                ("segment_velocities", "velocity"), ("segment_axes", "axis")):
                extra[key] = stack([f"{prefix}.{n}.{a}" for n in SEGMENT_NAMES for a in "xyz"],
                                   (len(SEGMENT_NAMES), 3))
        if self.config.radar is not None:
            r = pq.read_table(radar_file(self.directory, shard), filters=[("clip", "==", index)])
            extra["radar_time"] = r.column("time").to_numpy()
            extra["radar_signal"] = (r.column("signal.re").to_numpy()
                                     + 1j * r.column("signal.im").to_numpy())
        row = self.metadata.iloc[index].to_dict()
        return Clip(
            index=index, params=row, time=t.column("time").to_numpy(),
            positions=stack([f"{j}.{a}" for j in JOINTS for a in "xyz"], (len(JOINTS), 3)),
            angles=stack([f"angle.{s}.{d}" for s in SIDES for d in DOFS], (2, len(DOFS))),
            coach=stack([f"coach.{s}.{d}" for s in SIDES for d in DOFS], (2, len(DOFS))),
            support=sided("support"), contact=sided("contact"),
            active_support=sided("active_support"), phase=sided("phase"),
            double_support=t.column("double_support").to_numpy(), **extra)


def load(directory: str | Path) -> Dataset:
    """The dataset in ``directory`` (made by ``freewalk dataset``); an incomplete one (no
    metadata table yet) raises :class:`DatasetError`."""
    import pandas as pd

    folder = Path(directory)
    try:
        config = DatasetConfig.from_json(
            json.loads((folder / "dataset.json").read_text(encoding="utf-8")))
    except (OSError, ValueError, KeyError) as exc:
        raise DatasetError(f"{str(folder)!r} is not a freewalk dataset ({exc})") from exc
    meta = folder / "metadata.parquet"
    if not meta.is_file():
        raise DatasetError(f"{str(folder)!r} is incomplete (no metadata.parquet): rerun "
                           "freewalk dataset with the same arguments and --resume")
    return Dataset(folder, config, pd.read_parquet(meta))
