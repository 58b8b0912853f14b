"""Tabular motion exports: CSV (one row per frame and joint, or per frame and segment) and NPZ
(arrays). The columns and arrays are a stable contract (docs/formats.md).

CSV columns: ``frame, time, joint, x, y, z, left_support, right_support`` -- world
positions in metres, then the support state of each foot
(1 while that leg is in its support state, 5.1 B, 0 in balance).

NPZ arrays: ``positions`` (frames, joints, 3), ``joints``, ``fps``, ``times``, ``phase``
(frames, 2: t%l, t%r), ``in_support`` (frames, 2, bool), ``sites`` (frames, 8, 3) with
``site_names``, and ``support`` (frames, 2, int8) with ``support_names``: the active support
of each foot (5.1 E), 0 none, 1 heel, 2 base, 3 toe, 4 extremity; ``contact`` (frames, 2,
bool): the foot is held by a support request; ``residual`` (frames,): what the correction
could not satisfy, metres. On request, the segments' kinematics
(:data:`SEGMENT_MEMBERS`, :mod:`freewalk.sensing.segments`) follow.

The segment CSV (:func:`write_segments_csv`): :data:`SEGMENT_CSV_COLUMNS`.

All take a clip in memory or a stream of chunks (:func:`freewalk.walking.clip.walk_chunks`) and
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
from typing import IO, TYPE_CHECKING, Any

import numpy as np

from freewalk.io.atomic import atomic_output, part_name
from freewalk.io.fixed_text import format_table
from freewalk.model.skeleton import SITE_NAMES
from freewalk.walking.clip import Chunk, ClipStream, Motion, Progress, as_stream
from freewalk.walking.records import Pose
from freewalk.walking.supports import SUPPORT_NAMES

if TYPE_CHECKING:
    from freewalk.sensing.segments import SegmentFrames

CSV_BLOCK = 2000
"""Frames formatted per block of CSV rows."""
COPY_BUFFER = 1 << 20
"""Bytes read at a time when a scratch file is deflated into its member (1 MiB)."""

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


SEGMENT_MEMBERS = ("segment_positions", "segment_velocities", "segment_axes",
                   "segment_names", "segment_lengths")
"""The NPZ members of ``segments=True`` (``freewalk walk --segments``), after the others:
:mod:`freewalk.sensing.segments` per frame (float32, like ``positions``), their names and
lengths."""

_Layout = dict[str, tuple[np.dtype[Any], tuple[int, ...]]]
"""Each member with a frame axis: its dtype and its shape after the frame axis."""


def write_npz(clip: Motion | ClipStream, path: str | Path,
              progress: Progress | None = None, segments: bool = False) -> Path:
    """Write the clip's arrays (see module docstring; with ``segments`` also
    :data:`SEGMENT_MEMBERS`) atomically, chunk by chunk; ``progress(done, total)`` after each
    chunk."""
    from freewalk.sensing.segments import SEGMENT_NAMES, SegmentTracker

    p = Path(path)
    stream = as_stream(clip)
    constants = _constants(stream)
    names = [name for name, _ in NPZ_MEMBERS]
    tracker = SegmentTracker(stream.skeleton) if segments else None
    if tracker is not None:
        names.extend(SEGMENT_MEMBERS)
        constants.update(segment_names=np.array(SEGMENT_NAMES),
                         segment_lengths=tracker.lengths)
    with atomic_output(p) as tmp, _scratch_files(p) as scratch:
        layout: _Layout = {}
        for chunk in stream:
            _append_pose(chunk, constants, layout, scratch)
            if tracker is not None:
                _append_segments(tracker.push(chunk.pose), layout, scratch)
            if progress is not None:
                progress(chunk.stop, stream.frames)
        if tracker is not None:
            _append_segments(tracker.finish(), layout, scratch)
        _zip_members(tmp, names, constants, layout, scratch, stream.frames)
    return p


def _append(name: str, arr: Any, layout: _Layout, scratch: Callable[[str], IO[bytes]]) -> None:
    """Append the rows of ``arr`` (frame axis first) to member ``name``'s scratch file."""
    arr = np.ascontiguousarray(arr)
    layout.setdefault(name, (arr.dtype, arr.shape[1:]))
    scratch(name).write(arr.tobytes())


def _append_pose(chunk: Chunk, constants: dict[str, Any], layout: _Layout,
                 scratch: Callable[[str], IO[bytes]]) -> None:
    """The :data:`NPZ_MEMBERS` of one chunk; a value without the frame axis (a pose field
    that is one value for the clip) becomes a constant member."""
    n = chunk.stop - chunk.start
    for name, get in NPZ_MEMBERS:
        if get is None or name in constants:
            continue
        arr = np.ascontiguousarray(get(chunk.pose))
        if arr.ndim == 0 or arr.shape[0] != n:
            constants[name] = arr
        else:
            _append(name, arr, layout, scratch)


def _append_segments(frames: SegmentFrames, layout: _Layout,
                     scratch: Callable[[str], IO[bytes]]) -> None:
    for name, arr in (("segment_positions", frames.positions),
                      ("segment_velocities", frames.velocities),
                      ("segment_axes", frames.axes)):
        _append(name, arr.astype(np.float32), layout, scratch)


def _zip_members(target: Path, names: list[str], constants: dict[str, Any], layout: _Layout,
                 scratch: Callable[[str], IO[bytes]], frames: int) -> None:
    """Deflate each member in ``names`` order into the zip ``target``: a constant whole, a
    member with a frame axis as the ``.npy`` header of its (frames, ...) array followed by
    its scratch file's bytes."""
    with zipfile.ZipFile(target, mode="w", compression=zipfile.ZIP_DEFLATED,
                         allowZip64=True) as zf:
        for name in names:
            with zf.open(name + ".npy", "w", force_zip64=True) as member:
                if name in constants:
                    np.lib.format.write_array(  # type: ignore[no-untyped-call]
                        member, np.asanyarray(constants[name]), allow_pickle=False)
                    continue
                dtype, rest = layout[name]
                descr = np.lib.format.dtype_to_descr(dtype)  # type: ignore[no-untyped-call]
                np.lib.format.write_array_header_1_0(  # type: ignore[no-untyped-call]
                    member, {"descr": descr, "fortran_order": False, "shape": (frames, *rest)})
                source = scratch(name)
                source.flush()
                with open(source.name, "rb") as fh:
                    shutil.copyfileobj(fh, member, COPY_BUFFER)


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
    """The CSV rows of frames ``sl`` of a chunk whose first frame is ``first``: the numbers
    as ``%d`` (frame, supports), ``%.6f`` (time) and ``%.5f`` (x, y, z), the joint's name
    third (:func:`freewalk.io.fixed_text.format_table`)."""
    n = sl.stop - sl.start
    cols = np.empty((n * joints, 7))
    cols[:, 0] = np.repeat(np.arange(first + sl.start, first + sl.stop), joints)
    cols[:, 1] = np.repeat(np.asarray(pose.time)[sl], joints)
    cols[:, 2:5] = pose.positions[sl].reshape(-1, 3)
    cols[:, 5:7] = np.repeat(pose.support[sl].astype(np.int8), joints, axis=0)
    return format_table(cols, (0, 6, 5, 5, 5, 0, 0), ",", names.tolist(),
                        np.tile(np.arange(joints), n), 2)


SEGMENT_CSV_BLOCK = 500
"""Frames formatted per block of segment CSV rows (7,000 rows: a few MB of text)."""
SEGMENT_CSV_COLUMNS = ("frame", "time", "segment", "x", "y", "z", "vx", "vy", "vz",
                       "ax", "ay", "az", "length")
"""The segment CSV (``freewalk segments``): one row per frame and segment, the centre
(metres), its velocity (m/s) and the unit axis, world frame, and the segment's length."""


def write_segments_csv(clip: Motion | ClipStream, path: str | Path,
                       progress: Progress | None = None) -> Path:
    """Write :data:`SEGMENT_CSV_COLUMNS` (:mod:`freewalk.sensing.segments`) atomically, a
    block of :data:`CSV_BLOCK` frames at a time; ``progress(done, total)`` after each."""
    from freewalk.sensing.segments import SEGMENT_NAMES, SegmentTracker

    p = Path(path)
    stream = as_stream(clip, CSV_BLOCK)
    tracker = SegmentTracker(stream.skeleton)
    names = np.array(SEGMENT_NAMES, dtype=object)
    lengths = np.asarray(tracker.lengths, dtype=np.float64)
    with atomic_output(p) as tmp, tmp.open("w", newline="") as fh:
        fh.write(",".join(SEGMENT_CSV_COLUMNS) + "\n")
        for chunk in stream:
            _write_segment_rows(fh, tracker.push(chunk.pose), names, lengths)
            if progress is not None:
                progress(chunk.stop, stream.frames)
        _write_segment_rows(fh, tracker.finish(), names, lengths)
    return p


def _write_segment_rows(fh: IO[str], frames: SegmentFrames, names: Any, lengths: Any) -> None:
    """The segment CSV rows of ``frames``, formatted :data:`SEGMENT_CSV_BLOCK` frames at a
    time (the text of a whole chunk would take many times its numbers' memory)."""
    for k in range(0, frames.time.shape[0], SEGMENT_CSV_BLOCK):
        fh.write(_segment_rows(frames, slice(k, k + SEGMENT_CSV_BLOCK), names, lengths))


def _segment_rows(frames: SegmentFrames, sl: slice, names: Any, lengths: Any) -> str:
    """The segment CSV rows of the frames ``sl`` of ``frames``: frame, time (``%.6f``), the
    segment's name, centre and velocity (``%.5f``), axis (``%.6f``), length (``%.5f``)."""
    time = frames.time[sl]
    n, count = time.shape[0], len(names)
    first = frames.start + (sl.start or 0)
    cols = np.empty((n * count, 12))
    cols[:, 0] = np.repeat(np.arange(first, first + n), count)
    cols[:, 1] = np.repeat(time, count)
    for k, arr in enumerate((frames.positions, frames.velocities, frames.axes)):
        cols[:, 2 + 3 * k:5 + 3 * k] = arr[sl].reshape(-1, 3)
    cols[:, 11] = np.tile(lengths, n)
    return format_table(cols, (0, 6, 5, 5, 5, 5, 5, 5, 6, 6, 6, 5), ",", names.tolist(),
                        np.tile(np.arange(count), n), 2)
