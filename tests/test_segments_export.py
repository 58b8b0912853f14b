"""Per-segment kinematics in the exports (issue 14): ``freewalk walk --segments`` (.npz) and
``freewalk segments`` (.csv), checked against expectations computed here from the joints:
a segment's centre is the midpoint of its two joints, its velocity the central difference of
the centres over the frame times, its length the distance of its joints at rest (the sum of
the skeleton's offsets along the chain) and the same at every frame."""

from __future__ import annotations

import csv
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from freewalk.cli import main
from freewalk.io import tables
from freewalk.io.tables import SEGMENT_CSV_COLUMNS, SEGMENT_MEMBERS, write_npz
from freewalk.model.skeleton import JOINT_INDEX, PARENTS, make_skeleton
from freewalk.sensing.segments import SEGMENTS, SegmentTracker, segments
from freewalk.walking.clip import Chunk, ClipStream, Motion, as_stream, walk_clip
from freewalk.walking.schedule import Schedule

WALK = ["--vr", "0:0.6,1:1.6", "--duration", "2", "--fps", "50", "--height", "1.6",
        "--style", "proud"]
"""A walk that speeds up (the velocities change), on a body that is not the default's."""
HEIGHT = 1.6
JOINTED = [(k, s, e) for k, (_, s, e) in enumerate(SEGMENTS) if e is not None]
"""The segments between two joints (all but the head)."""


@pytest.fixture(scope="module")
def npz(tmp_path_factory: pytest.TempPathFactory) -> dict[str, NDArray[Any]]:
    out = tmp_path_factory.mktemp("seg") / "walk.npz"
    assert main(["walk", *WALK, "--segments", "-o", str(out)]) == 0
    with np.load(out) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def motion() -> Motion:
    return walk_clip(1.0, 40.0, vr=Schedule.constant(1.3), style="tired", constraint=3)


def _rest_length(start: str, end: str) -> float:
    """The distance of two joints at rest: the offsets summed from ``end`` up to ``start``."""
    offsets = make_skeleton(HEIGHT).offsets
    j, total = JOINT_INDEX[end], np.zeros(3)
    while j != JOINT_INDEX[start]:
        total += offsets[j]
        j = PARENTS[j]
    return float(np.linalg.norm(total))


def test_the_centre_is_the_midpoint_of_the_joints(npz: dict[str, NDArray[Any]]) -> None:
    pos = npz["positions"].astype(np.float64)
    assert list(npz["segment_names"]) == [name for name, _, _ in SEGMENTS]
    assert npz["segment_positions"].shape == (pos.shape[0], len(SEGMENTS), 3)
    for k, s, e in JOINTED:
        mid = 0.5 * (pos[:, JOINT_INDEX[s]] + pos[:, JOINT_INDEX[e]])
        np.testing.assert_allclose(npz["segment_positions"][:, k], mid, atol=2e-6)
        d = pos[:, JOINT_INDEX[e]] - pos[:, JOINT_INDEX[s]]
        unit = d / np.linalg.norm(d, axis=-1, keepdims=True)
        np.testing.assert_allclose(npz["segment_axes"][:, k], unit, atol=2e-5)
    head = npz["segment_positions"][:, 0] - pos[:, JOINT_INDEX["Head"]]
    half = 0.5 * npz["segment_lengths"][0] * npz["segment_axes"][:, 0]
    np.testing.assert_allclose(head, half, atol=2e-6)


def test_the_velocity_is_the_central_difference(npz: dict[str, NDArray[Any]]) -> None:
    t = npz["times"]
    c = npz["segment_positions"].astype(np.float64)
    expected = np.empty_like(c)
    expected[1:-1] = (c[2:] - c[:-2]) / (t[2:] - t[:-2])[:, None, None]
    expected[0] = (c[1] - c[0]) / (t[1] - t[0])
    expected[-1] = (c[-1] - c[-2]) / (t[-1] - t[-2])
    np.testing.assert_allclose(npz["segment_velocities"], expected, atol=2e-4)
    # the walk speeds up: the pelvis's forward speed follows (not a constant)
    fwd = npz["segment_velocities"][:, SEGMENTS.index(("pelvis", "Hips", "Spine")), 0]
    assert fwd[-10:].mean() > 1.5 * fwd[:10].mean()


def test_the_length_is_the_skeletons_at_every_frame(npz: dict[str, NDArray[Any]]) -> None:
    pos = npz["positions"].astype(np.float64)
    lengths = npz["segment_lengths"]
    for k, s, e in JOINTED:
        assert lengths[k] == pytest.approx(_rest_length(s, e), abs=1e-9)
        measured = np.linalg.norm(pos[:, JOINT_INDEX[e]] - pos[:, JOINT_INDEX[s]], axis=-1)
        np.testing.assert_allclose(measured, lengths[k], atol=2e-6)
    assert lengths[0] == pytest.approx(0.13 * HEIGHT)


@pytest.mark.parametrize("size", [1, 2, 7, 40])
def test_streamed_segments_equal_the_whole_clip(motion: Motion, size: int,
                                                tmp_path: Path) -> None:
    """Chunks of any size, in the tracker and through the npz writer, give the whole clip's
    positions, axes and velocities (continuous across the chunk boundaries)."""
    whole = segments(motion)
    tracker = SegmentTracker(motion.skeleton)
    parts = [tracker.push(c.pose) for c in as_stream(motion, size)] + [tracker.finish()]
    assert [p.start for p in parts if p.time.size] == sorted({p.start for p in parts
                                                               if p.time.size})
    for name in ("positions", "velocities", "axes"):
        got = np.concatenate([getattr(p, name) for p in parts])
        np.testing.assert_allclose(got, getattr(whole, name), rtol=0, atol=1e-9)
    out = write_npz(as_stream(motion, size), tmp_path / "m.npz", segments=True)
    with np.load(out) as z:
        np.testing.assert_allclose(z["segment_velocities"], whole.velocities, atol=1e-5)
        np.testing.assert_allclose(z["segment_positions"], whole.positions, atol=1e-6)


def test_a_one_frame_clip_stands_still(tmp_path: Path) -> None:
    m = walk_clip(0.01, 60.0, vr=Schedule.constant(1.0))
    assert m.frames == 1
    out = write_npz(m, tmp_path / "one.npz", segments=True)
    with np.load(out) as z:
        assert z["segment_velocities"].shape == (1, len(SEGMENTS), 3)
        assert not z["segment_velocities"].any()


def test_without_the_flag_the_npz_has_no_segments(tmp_path: Path) -> None:
    out = tmp_path / "plain.npz"
    assert main(["walk", "--duration", "0.5", "-o", str(out)]) == 0
    with np.load(out) as z:
        assert not set(SEGMENT_MEMBERS) & set(z.files)


def test_segments_is_refused_for_other_formats(tmp_path: Path) -> None:
    out = tmp_path / "walk.bvh"
    assert main(["walk", "--duration", "0.5", "--segments", "-o", str(out)]) == 2
    assert list(tmp_path.iterdir()) == []


def test_the_segment_csv_holds_the_npz_values(npz: dict[str, NDArray[Any]], tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(tables, "SEGMENT_CSV_BLOCK", 7)  # blocks end inside the walk
    out = tmp_path / "seg.csv"
    assert main(["segments", *WALK, "-o", str(out)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["seg.csv"]  # no part file left
    with out.open(newline="") as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == SEGMENT_CSV_COLUMNS
    frames, count = npz["positions"].shape[0], len(SEGMENTS)
    assert len(rows) == 1 + frames * count
    body = np.array(rows[1:], dtype=object).reshape(frames, count, -1)
    assert (body[:, :, 0].astype(int) == np.arange(frames)[:, None]).all()
    assert (body[:, :, 2] == npz["segment_names"]).all()
    np.testing.assert_allclose(body[:, 0, 1].astype(float), npz["times"], atol=1e-6)
    for cols, name, tol in (((3, 6), "segment_positions", 1e-5),
                            ((6, 9), "segment_velocities", 1e-4),
                            ((9, 12), "segment_axes", 1e-5)):
        np.testing.assert_allclose(body[:, :, cols[0]:cols[1]].astype(float), npz[name],
                                   atol=tol)
    np.testing.assert_allclose(body[:, :, 12].astype(float),
                               np.broadcast_to(npz["segment_lengths"], (frames, count)),
                               atol=1e-5)


def test_the_segment_command_refuses_bad_input(tmp_path: Path) -> None:
    assert main(["segments", "-o", str(tmp_path / "seg.npz")]) == 2
    assert main(["segments", "--fps", "0", "-o", str(tmp_path / "seg.csv")]) == 2
    assert main(["segments", "--constraint", "9", "-o", str(tmp_path / "seg.csv")]) == 2
    assert list(tmp_path.iterdir()) == []



def _long_stream(motion: Motion, repeats: int,
                 before_chunk: Callable[[int], None]) -> ClipStream:
    """``motion`` played ``repeats`` times in a row, one chunk each (times shifted so they
    keep increasing): a long clip without computing one. ``before_chunk(k)`` is called
    before chunk ``k`` is handed over."""
    span = motion.frames / motion.fps

    def chunks() -> Iterator[Chunk]:
        for k in range(repeats):
            before_chunk(k)
            pose = replace(motion.pose, time=np.asarray(motion.pose.time) + k * span)
            yield Chunk(start=k * motion.frames, stop=(k + 1) * motion.frames, pose=pose)

    return ClipStream(skeleton=motion.skeleton, fps=motion.fps,
                      frames=repeats * motion.frames, chunks=chunks,
                      times=lambda a, b: np.arange(a, b) / motion.fps)


@pytest.mark.parametrize("writer", ["npz", "csv"])
def test_the_segments_go_to_disk_chunk_by_chunk(motion: Motion, writer: str,
                                                tmp_path: Path) -> None:
    """Before each chunk is handed over, the frames of the chunks before it (but the last
    frame, which waits for its velocity) are already on disk, in the part or scratch files
    beside the output: the segments are written as they come, not gathered in memory."""
    from freewalk.io.tables import write_segments_csv

    out = tmp_path / f"walk.{writer}"
    # the least a frame takes on disk: three float32 vectors per segment in the segments'
    # scratch files (npz), or a row of text per segment (csv)
    least = len(SEGMENTS) * (3 * 3 * 4 if writer == "npz" else 60)
    seen: list[int] = []

    def before_chunk(k: int) -> None:
        if k >= 2:
            on_disk = sum(f.stat().st_size for f in tmp_path.iterdir()
                          if f != out and (writer == "csv" or "segment_" in f.name))
            assert on_disk >= ((k - 1) * motion.frames - 1) * least, (k, on_disk)
            seen.append(k)

    repeats = 6
    if writer == "npz":
        write_npz(_long_stream(motion, repeats, before_chunk), out, segments=True)
        with np.load(out) as z:
            assert z["segment_velocities"].shape[0] == repeats * motion.frames
    else:
        write_segments_csv(_long_stream(motion, repeats, before_chunk), out)
        assert len(out.read_text().splitlines()) == 1 + repeats * motion.frames * len(SEGMENTS)
    assert seen == list(range(2, repeats))
    assert sorted(f.name for f in tmp_path.iterdir()) == [out.name]
