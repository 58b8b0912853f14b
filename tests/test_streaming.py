"""Streaming exports: a clip computed chunk by chunk (walk_chunks) and written chunk by chunk
equals the clip computed whole, in every format, and memory does not grow with its length."""

from __future__ import annotations

import dataclasses
import tracemalloc
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib
import pytest
from scipy.spatial.transform import Rotation

import freewalk.walking.clip as motion_module
from freewalk.cli import export_motion
from freewalk.io import bvh as bvh_module
from freewalk.io import gltf as gltf_module
from freewalk.io import tables as tables_module
from freewalk.io.bvh import AngleStream, _continuous_angles
from freewalk.paths import Path as WalkPath
from freewalk.walking.clip import POSE_ARRAYS, Motion, walk_chunks, walk_clip
from freewalk.walking.clock import cumulative
from freewalk.walking.schedule import parse_schedule

FORMATS = ("bvh", "csv", "npz", "glb")
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
"""freewalk (z up) to file (y up) axes, the same for BVH and glTF: (x, y, z) -> (x, z, -y)."""


def _small_chunks(mp: pytest.MonkeyPatch, frames: int) -> None:
    """Every chunk size (the clip's and each writer's) set to ``frames``."""
    for module in (motion_module, bvh_module, gltf_module):
        mp.setattr(module, "CHUNK_FRAMES", frames)
    mp.setattr(tables_module, "CSV_BLOCK", frames)


# -------------------------------------------------------------------------- the clip


def test_running_integral_is_the_whole_clips_bit_for_bit() -> None:
    rng = np.random.default_rng(4)
    rates = 0.5 + rng.random(10_000)
    whole = cumulative(rates, 1.0 / 120.0)
    run = motion_module._RunningIntegral(1.0 / 120.0)
    cuts = [0, 1, 2, 700, 4096, 4097, 9000, 10_000]
    parts = [run.next(rates[a:b]) for a, b in zip(cuts[:-1], cuts[1:], strict=True)]
    assert np.array_equal(np.concatenate(parts), whole)


@pytest.mark.parametrize("constraint", [0, 3])
def test_chunks_concatenate_to_the_whole_clip(monkeypatch: pytest.MonkeyPatch,
                                              constraint: int) -> None:
    """The same walk computed in one chunk and in chunks of 97 frames (a speed change, a
    turning path, a style with noise): the clock and the support state carried between
    chunks give the same frames; walk_clip is their concatenation. To the last bits only:
    numpy's vectorized sin, cos and arctan2 round the last bit differently in the SIMD body
    of an array and in its unaligned head and tail, which move with the chunk's length and
    its place in memory."""
    kw: dict[str, Any] = {"duration": 8.0, "fps": 60.0, "vr": parse_schedule("0:0.8,5:1.6"),
          "path": WalkPath.circle(3.0), "style": "tired", "constraint": constraint}
    monkeypatch.setattr(motion_module, "CHUNK_FRAMES", 10_000)
    whole = walk_clip(**kw)
    monkeypatch.setattr(motion_module, "CHUNK_FRAMES", 97)
    stream = walk_chunks(**kw)
    chunks = list(stream)
    assert [c.start for c in chunks] == list(range(0, 480, 97))
    assert stream.frames == whole.frames == chunks[-1].stop == 480
    clip = walk_clip(**kw)
    for f in POSE_ARRAYS:
        cat = np.concatenate([np.asarray(getattr(c.pose, f)) for c in chunks])
        np.testing.assert_allclose(cat, np.asarray(getattr(clip.pose, f)), rtol=0,
                                   atol=1e-12 if constraint == 0 else 1e-9, err_msg=f)
        np.testing.assert_allclose(cat, np.asarray(getattr(whole.pose, f)), rtol=0,
                                   atol=1e-12 if constraint == 0 else 1e-9, err_msg=f)
    assert np.array_equal(stream.times(0, 480), whole.times)


@pytest.mark.parametrize("frames", [150, 200, 201, 330])
def test_clip_holds_the_streams_frames(monkeypatch: pytest.MonkeyPatch, frames: int) -> None:
    """walk_clip of up to WHOLE_CLIP_CHUNKS chunks (of 50 frames here) is one chunk, computed
    at once; a longer one is computed in the stream's chunks into the whole clip's arrays:
    then it is the stream's frames exactly (the same computations), with their dtypes, the
    gait's included, and progress is reported after each chunk."""
    kw: dict[str, Any] = {"duration": frames / 60.0, "fps": 60.0,
          "vr": parse_schedule("0:0.8,5:1.6"), "constraint": 3}
    monkeypatch.setattr(motion_module, "CHUNK_FRAMES", 50)
    calls: list[tuple[int, int]] = []
    clip = walk_clip(**kw, progress=lambda d, n: calls.append((d, n)))
    assert clip.frames == frames
    if frames <= motion_module.WHOLE_CLIP_CHUNKS * 50:
        assert calls == [(frames, frames)]
        monkeypatch.setattr(motion_module, "CHUNK_FRAMES", frames)  # the stream in one chunk
    else:
        assert calls == [(min(k + 50, frames), frames) for k in range(0, frames, 50)]
    chunks = list(walk_chunks(**kw))
    for f in POSE_ARRAYS:
        cat = np.concatenate([np.asarray(getattr(c.pose, f)) for c in chunks])
        got = np.asarray(getattr(clip.pose, f))
        assert got.dtype == cat.dtype and np.array_equal(got, cat), f
    for g in dataclasses.fields(clip.pose.gait):
        cat = np.concatenate([np.asarray(getattr(c.pose.gait, g.name)) for c in chunks])
        got = np.asarray(getattr(clip.pose.gait, g.name))
        assert got.dtype == cat.dtype and np.array_equal(got, cat), g.name


def test_bad_schedule_refused_before_any_frame() -> None:
    """The VR schedule is checked at every frame when the stream is made, not when a late
    chunk is reached."""
    from freewalk.errors import ParameterError

    with pytest.raises(ParameterError, match=r"VR=3\.04167 is not allowed"):
        walk_chunks(100.0, 60.0, vr=parse_schedule("0:1,99:1,100:3.5"))


# ----------------------------------------------------------------- angles across chunks


def _locked_rotations(frames: int) -> np.ndarray[Any, Any]:
    """File-axes local rotations (F, 4, 3, 3): smooth YXZ angles whose middle angle sits at
    exactly +-90 degrees (gimbal lock) over runs of frames, one joint locked from the first
    frame, one up to the last."""
    t = np.linspace(0.0, 1.0, frames)
    ang = np.zeros((frames, 4, 3))
    ang[..., 0] = 720.0 * t[:, None] * np.arange(1, 5)
    ang[..., 2] = 30.0 + 300.0 * t[:, None]
    ang[..., 1] = 60.0 * np.sin(6.0 * t)[:, None]
    ang[10:31, 0, 1] = 90.0
    ang[45:46, 1, 1] = -90.0
    ang[:15, 2, 1] = 90.0
    ang[60:, 3, 1] = -90.0
    ang[20:52, 1, 1] = 90.0
    return np.asarray(Rotation.from_euler("YXZ", ang.reshape(-1, 3), degrees=True)
                      .as_matrix().reshape(frames, 4, 3, 3))


@pytest.mark.parametrize("cuts", [[7, 1, 13, 20, 3, 26], [52, 18], [1] * 70, [70]])
def test_angle_stream_equals_whole_clip_through_gimbal_lock(cuts: list[int]) -> None:
    """Locked runs across chunk ends are held back until their unlocked frame comes: the
    angles fed chunk by chunk are the whole clip's (to the last bits of numpy's vectorized
    arctan2, which depend on the array's length and alignment)."""
    rot = _locked_rotations(70)
    whole = _continuous_angles(rot)
    stream = AngleStream()
    edges = np.cumsum([0, *cuts])
    parts = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        out, (index,) = stream.feed(rot[a:b], (np.arange(a, b),), final=b == 70)
        parts.append(out)
        assert out.shape[0] == index.shape[0]
    np.testing.assert_allclose(np.concatenate(parts), whole, rtol=0, atol=1e-9)
    back = Rotation.from_euler("YXZ", whole.reshape(-1, 3), degrees=True).as_matrix()
    np.testing.assert_allclose(back.reshape(rot.shape), rot, atol=1e-9)


# ----------------------------------------------------------- streamed file == in memory


@pytest.mark.parametrize("fmt", FORMATS)
def test_streamed_file_equals_in_memory_file(fmt: str, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """3 s of uncorrected walk on a turning path, computed in chunks of 50 frames: streamed
    chunk by chunk into the writer, the file is byte for byte the one the writer makes from
    the whole clip in memory at once (a .npz: the same members, byte for byte; the zip's
    timestamps differ)."""
    kw: dict[str, Any] = {"duration": 3.0, "fps": 60.0, "vr": parse_schedule("0:0.8,3:1.5"),
          "path": WalkPath.circle(2.0), "constraint": 0}
    _small_chunks(monkeypatch, 10_000)
    monkeypatch.setattr(motion_module, "CHUNK_FRAMES", 50)
    clip = walk_clip(**kw)
    memory = export_motion(clip, tmp_path / f"memory.{fmt}", None)
    _small_chunks(monkeypatch, 50)
    calls: list[tuple[int, int]] = []
    streamed = export_motion(walk_chunks(**kw), tmp_path / f"stream.{fmt}",
                             lambda d, n: calls.append((d, n)))
    assert calls[-1] == (180, 180) and len(calls) >= 4
    if fmt == "npz":
        with zipfile.ZipFile(memory) as a, zipfile.ZipFile(streamed) as b:
            assert a.namelist() == b.namelist()
            assert all(a.read(n) == b.read(n) for n in a.namelist())
    else:
        assert streamed.read_bytes() == memory.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([memory.name, streamed.name])


def test_glb_container_is_pygltflibs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The streamed .glb, loaded by pygltflib and saved again from memory by it, is the same
    bytes: the JSON chunk, its padding and the binary chunk's layout are pygltflib's."""
    _small_chunks(monkeypatch, 40)
    out = export_motion(walk_chunks(2.0, 50.0, vr=parse_schedule(1.2), constraint=0),
                        tmp_path / "w.glb", None)
    doc = pygltflib.GLTF2.load_binary(str(out))
    assert b"".join(doc.save_to_bytes()) == out.read_bytes()


# ------------------------------------------------------------- a long-ish clip streamed


@pytest.fixture(scope="module")
def long_clip() -> Motion:
    return walk_clip(120.0, 60.0, vr=parse_schedule("0:0.6,30:1.8,90:1.0"))


def _read(doc: pygltflib.GLTF2, index: int) -> np.ndarray[Any, Any]:
    acc = doc.accessors[index]
    view = doc.bufferViews[acc.bufferView]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
    raw = doc.binary_blob()[view.byteOffset:view.byteOffset + view.byteLength]
    return np.frombuffer(raw, dtype="<f4").reshape(acc.count, width)


@pytest.mark.parametrize("fmt", FORMATS)
def test_long_clip_streams_and_reads_back(fmt: str, long_clip: Motion, tmp_path: Path,
                                          monkeypatch: pytest.MonkeyPatch) -> None:
    """120 s at 60 fps with planted feet, in chunks of 600 frames (12 chunks): each file reads
    back whole, its frames those of the clip computed in memory, to the file's precision."""
    _small_chunks(monkeypatch, 600)
    m = long_clip
    out = export_motion(walk_chunks(120.0, 60.0, vr=parse_schedule("0:0.6,30:1.8,90:1.0")),
                        tmp_path / f"long.{fmt}", None)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    local_file = C @ m.pose.local @ C.T
    if fmt == "bvh":
        with out.open() as fh:
            lines = fh.read().splitlines()
        start = lines.index("MOTION")
        assert lines[start + 1] == "Frames: 7200"
        rows = np.array([r.split() for r in lines[start + 3:]], dtype=np.float64)
        assert rows.shape == (7200, 66)
        np.testing.assert_allclose(rows[:, :3], m.root @ C.T, rtol=0, atol=1e-6)
        angles = rows[:, 3:].reshape(7200, 21, 3)
        back = Rotation.from_euler("YXZ", angles.reshape(-1, 3), degrees=True).as_matrix()
        np.testing.assert_allclose(back.reshape(7200, 21, 3, 3), local_file, rtol=0,
                                   atol=1e-6)
    elif fmt == "csv":
        table = np.loadtxt(out, delimiter=",", skiprows=1, usecols=(0, 1, 3, 4, 5, 6, 7))
        assert table.shape == (7200 * 21, 7)
        np.testing.assert_array_equal(table[:, 0], np.repeat(np.arange(7200), 21))
        np.testing.assert_allclose(table[:, 1], np.repeat(m.times, 21), rtol=0, atol=5e-7)
        np.testing.assert_allclose(table[:, 2:5], m.positions.reshape(-1, 3), rtol=0,
                                   atol=5e-6)
        np.testing.assert_array_equal(table[:, 5:], np.repeat(m.pose.support, 21, axis=0))
    elif fmt == "npz":
        with np.load(out) as z:
            np.testing.assert_allclose(z["positions"], m.positions.astype(np.float32),
                                       rtol=0, atol=1e-6)
            np.testing.assert_array_equal(z["times"], m.times)
            np.testing.assert_array_equal(z["in_support"], m.pose.support)
            np.testing.assert_array_equal(z["support"], m.pose.active_support)
            assert z["sites"].shape == (7200, 8, 3) and z["residual"].shape == (7200,)
    else:
        doc = pygltflib.GLTF2.load_binary(str(out))
        anim = doc.animations[0]
        times = _read(doc, anim.samplers[0].input)[:, 0]
        np.testing.assert_array_equal(times, m.times.astype(np.float32))
        assert doc.accessors[anim.samplers[0].input].max == [float(times[-1])]
        np.testing.assert_allclose(_read(doc, anim.samplers[0].output), m.root @ C.T,
                                   rtol=0, atol=1e-5)
        q = np.stack([_read(doc, anim.samplers[j + 1].output) for j in range(21)], axis=1)
        assert np.all(np.sum(q[1:] * q[:-1], axis=-1) >= 0.0)  # sign-continuous across chunks
        back = Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(7200, 21, 3, 3)
        np.testing.assert_allclose(back, local_file, rtol=0, atol=1e-5)


def test_streaming_memory_does_not_grow_with_duration(tmp_path: Path,
                                                      monkeypatch: pytest.MonkeyPatch) -> None:
    """The peak of Python-tracked memory (numpy's arrays included) while streaming an
    uncorrected walk to .bvh in chunks of 300 frames: the same for 40 s as for 10 s, where a
    clip held in memory takes what it holds on top of that, at least three times as much for
    four times the duration."""
    _small_chunks(monkeypatch, 300)

    def peak(duration: float, stream: bool) -> int:
        tracemalloc.start()
        try:
            clip = (walk_chunks if stream else walk_clip)(duration, 60.0,
                                                          vr=parse_schedule(1.3), constraint=0)
            export_motion(clip, tmp_path / "w.bvh", None)
            return tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()

    short, long = peak(10.0, True), peak(40.0, True)
    assert long < 1.2 * short, (short, long)
    held_short, held_long = peak(10.0, False), peak(40.0, False)
    assert held_long - long > 3.0 * (held_short - short), (short, long, held_short, held_long)


@pytest.mark.parametrize("fmt", FORMATS)
def test_termination_mid_stream_leaves_nothing(fmt: str, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """A termination signal seen after the second chunk (as the CLI's progress callback
    raises it): neither the file, nor its part file, nor an NPZ's scratch files remain, and
    a file already there is left as it was."""
    from freewalk.io.atomic import Terminated

    _small_chunks(monkeypatch, 40)

    def stop(done: int, total: int) -> None:
        if done > 80:
            raise Terminated(15)

    target = tmp_path / f"w.{fmt}"
    with pytest.raises(Terminated):
        export_motion(walk_chunks(4.0, 60.0, vr=parse_schedule(1.2), constraint=0), target,
                      stop)
    assert list(tmp_path.iterdir()) == []
    target.write_bytes(b"old")
    with pytest.raises(Terminated):
        export_motion(walk_chunks(4.0, 60.0, vr=parse_schedule(1.2), constraint=0), target,
                      stop)
    assert [p.name for p in tmp_path.iterdir()] == [target.name]
    assert target.read_bytes() == b"old"
