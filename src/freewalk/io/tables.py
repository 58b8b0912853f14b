"""Tabular motion exports: CSV (one row per frame and joint) and NPZ (arrays).

CSV columns: ``frame, time, joint, x, y, z, left_support, right_support`` -- world
positions in metres (shared/DESIGN.md contract), then the support state of each foot
(1 while that leg is in its support state, 5.1 B, 0 in balance).

NPZ arrays: ``positions`` (frames, joints, 3), ``joints``, ``fps``, ``times``, ``phase``
(frames, 2: t%l, t%r), ``in_support`` (frames, 2, bool), ``sites`` (frames, 8, 3) with
``site_names``, and ``support`` (frames, 2, int8) with ``support_names``: the active support
of each foot (5.1 E), 0 none, 1 heel, 2 base, 3 toe, 4 extremity; ``contact`` (frames, 2,
bool): the foot is held by a support request; ``residual`` (frames,): what the correction
could not satisfy, metres.

Both take a clip in memory or a stream of chunks (:func:`freewalk.walking.clip.walk_chunks`) and
write it chunk by chunk, so memory does not grow with the duration. A CSV is appended frame
block by frame block. An NPZ is a zip of ``.npy`` members, each written whole before the
next, while every member spans all the frames: each chunk's arrays are appended to a scratch
file per member beside the target (named as :func:`freewalk.io.atomic.part_name` names part
files, so that a killed export's scratch files are removed like its part file), then
zipfile deflates each scratch file into its member behind the ``.npy`` header numpy writes
for the whole array: the members are those :func:`numpy.savez_compressed` writes.
"""

from __future__ import annotations

import shutil
import zipfile
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from freewalk.io.atomic import atomic_output, part_name
from freewalk.model.skeleton import SITE_NAMES
from freewalk.walking.clip import ClipStream, Motion, Progress, as_stream
from freewalk.walking.records import Pose
from freewalk.walking.supports import SUPPORT_NAMES

CSV_BLOCK = 2000
"""Frames formatted per block of CSV rows."""

NPZ_MEMBERS: tuple[tuple[str, Callable[[Pose], Any] | None], ...] = (
    ("positions", lambda p: p.positions.astype(np.float32)),
    ("joints", None),
    ("fps", None),
    ("times", lambda p: np.asarray(p.time)),
    ("phase", lambda p: p.phase),
    ("in_support", lambda p: p.support),
    ("sites", lambda p: p.sites.astype(np.float32)),
    ("site_names", None),
    ("support", lambda p: np.asarray(p.active_support, dtype=np.int8)),
    ("contact", lambda p: p.contact),
    ("residual", lambda p: np.asarray(p.residual, dtype=np.float32)),
    ("support_names", None),
)
"""The NPZ members in file order: those with the frame axis are taken from each chunk's pose,
the others (None) are the same for the whole clip."""


def _constants(stream: ClipStream) -> dict[str, Any]:
    return {"joints": np.array(stream.joints), "fps": np.float64(stream.fps),
            "site_names": np.array(SITE_NAMES), "support_names": np.array(SUPPORT_NAMES)}


def write_npz(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None) -> Path:
    """Write the clip's arrays (see module docstring) atomically, chunk by chunk;
    ``progress(done, total)`` after each chunk."""
    p = Path(path)
    stream = as_stream(clip)
    constants = _constants(stream)
    with atomic_output(p) as tmp, _scratch_files(p) as scratch:
        meta: dict[str, tuple[np.dtype[Any], tuple[int, ...]]] = {}
        for chunk in stream:
            n = chunk.stop - chunk.start
            for name, get in NPZ_MEMBERS:
                if get is None or name in constants:
                    continue
                arr = np.ascontiguousarray(get(chunk.pose))
                if arr.ndim == 0 or arr.shape[0] != n:  # no frame axis: one value for the clip
                    constants[name] = arr
                    continue
                meta.setdefault(name, (arr.dtype, arr.shape[1:]))
                scratch(name).write(arr.tobytes())
            if progress is not None:
                progress(chunk.stop, stream.frames)
        with zipfile.ZipFile(tmp, mode="w", compression=zipfile.ZIP_DEFLATED,
                             allowZip64=True) as zf:
            for name, _ in NPZ_MEMBERS:
                with zf.open(name + ".npy", "w", force_zip64=True) as member:
                    if name in constants:
                        np.lib.format.write_array(  # type: ignore[no-untyped-call]
                            member, np.asanyarray(constants[name]), allow_pickle=False)
                        continue
                    dtype, rest = meta[name]
                    descr = np.lib.format.dtype_to_descr(dtype)  # type: ignore[no-untyped-call]
                    np.lib.format.write_array_header_1_0(  # type: ignore[no-untyped-call]
                        member, {"descr": descr, "fortran_order": False,
                                 "shape": (stream.frames, *rest)})
                    source = scratch(name)
                    source.flush()
                    with open(source.name, "rb") as fh:
                        shutil.copyfileobj(fh, member, 1 << 20)
    return p


@contextmanager
def _scratch_files(target: Path) -> Iterator[Callable[[str], IO[bytes]]]:
    """Scratch files beside ``target``, one per name asked for, created on first use and
    removed at the end whatever happens."""
    files: dict[str, IO[bytes]] = {}
    with ExitStack() as stack:

        def get(name: str) -> IO[bytes]:
            if name not in files:
                path = part_name(target.with_name(f"{target.name}.{name}"))
                files[name] = stack.enter_context(open(path, "xb"))  # exclusive
                stack.callback(Path(path).unlink, missing_ok=True)  # removed (then closed)
            return files[name]

        yield get


def write_csv(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None) -> Path:
    """Write one row per frame and joint (see module docstring) atomically, appended block by
    block of :data:`CSV_BLOCK` frames; ``progress(done, total)`` after each block."""
    p = Path(path)
    stream = as_stream(clip, CSV_BLOCK)
    joints = len(stream.joints)
    names = np.array(stream.joints, dtype=object)
    with atomic_output(p) as tmp, tmp.open("w", newline="") as fh:
        fh.write("frame,time,joint,x,y,z,left_support,right_support\n")
        for chunk in stream:
            pose = chunk.pose
            for k in range(0, chunk.stop - chunk.start, CSV_BLOCK):
                stop = min(chunk.stop - chunk.start, k + CSV_BLOCK)
                fh.write(_csv_rows(pose, slice(k, stop), chunk.start, joints, names))
                if progress is not None:
                    progress(chunk.start + stop, stream.frames)
    return p


def _csv_rows(pose: Pose, sl: slice, first: int, joints: int, names: Any) -> str:
    """The CSV rows of frames ``sl`` of a chunk whose first frame is ``first``."""
    n = sl.stop - sl.start
    frame = np.repeat(np.arange(first + sl.start, first + sl.stop), joints)
    time = np.repeat(np.asarray(pose.time)[sl], joints)
    xyz = pose.positions[sl].reshape(-1, 3)
    s = np.repeat(pose.support[sl].astype(np.int8), joints, axis=0)
    cols = [
        frame.astype(str),
        np.char.mod("%.6f", time),
        np.tile(names, n).astype(str),
        np.char.mod("%.5f", xyz[:, 0]),
        np.char.mod("%.5f", xyz[:, 1]),
        np.char.mod("%.5f", xyz[:, 2]),
        s[:, 0].astype(str),
        s[:, 1].astype(str),
    ]
    rows = cols[0]
    for c in cols[1:]:
        rows = np.char.add(np.char.add(rows, ","), c)
    return "\n".join(rows.tolist()) + "\n"
