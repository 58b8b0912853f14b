"""A streamed BVH export written by a second thread while the next chunk is computed
(:mod:`freewalk.io.overlap`): the same bytes as the export in one thread, the writes done in
the other thread, progress in order in the caller's thread, and an error on either side
raised in the caller's thread with no partial file and no thread left behind; the kernels
release the GIL (what lets the two threads run at once)."""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path as FsPath

import pytest

import freewalk.walking.clip as clip_module
from freewalk.checks import FloatArray
from freewalk.errors import OutputError
from freewalk.io import bvh as bvh_module
from freewalk.io import overlap
from freewalk.io.bvh import write_bvh
from freewalk.io.fixed_text import format_rows as real_format_rows
from freewalk.paths import Path
from freewalk.walking.clip import Chunk, ClipStream, walk_chunks
from freewalk.walking.schedule import Schedule

FRAMES = 64
"""Frames a chunk of the streams here (three chunks and a part)."""


def _stream(monkeypatch: pytest.MonkeyPatch) -> ClipStream:
    # (constraint 3, the command's default: a stream whose chunks carry the correction's
    # state from one to the next)
    monkeypatch.setattr(clip_module, "CHUNK_FRAMES", FRAMES)
    return walk_chunks(3.3, 60, vr=Schedule.constant(1.4), path=Path.circle(2.0))


def _recording(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The names of the threads that format the file's rows, one a block, as they do."""
    writers: list[str] = []

    def format_rows(values: FloatArray) -> str:
        writers.append(threading.current_thread().name)
        return real_format_rows(values)

    monkeypatch.setattr(bvh_module, "format_rows", format_rows)
    return writers


@pytest.fixture
def single(tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch) -> bytes:
    """The stream's file written in one thread."""
    with monkeypatch.context() as m:
        m.setattr(overlap, "OVERLAP_THREADS", 10**6)
        return write_bvh(_stream(m), tmp_path / "single.bvh").read_bytes()


def test_the_file_is_the_same_and_written_by_the_other_thread(
        single: bytes, tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(overlap, "OVERLAP_THREADS", 1)
    writers = _recording(monkeypatch)
    calls: list[tuple[int, int, str]] = []
    stream = _stream(monkeypatch)
    out = write_bvh(stream, tmp_path / "both.bvh",
                    progress=lambda d, n: calls.append((d, n, threading.current_thread().name)))
    assert out.read_bytes() == single
    assert writers and set(writers) == {"freewalk-writer"}
    main = threading.current_thread().name
    assert calls == [(min(k + FRAMES, stream.frames), stream.frames, main)
                     for k in range(0, stream.frames, FRAMES)]
    assert not [t for t in threading.enumerate() if t.name == "freewalk-writer"]


def test_one_thread_writes_in_the_caller_s(single: bytes, tmp_path: FsPath,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    # (below OVERLAP_THREADS, as with FREEWALK_THREADS=1: nothing in a second thread)
    monkeypatch.setattr(overlap, "get_threads", lambda: 1)
    writers = _recording(monkeypatch)
    assert write_bvh(_stream(monkeypatch), tmp_path / "one.bvh").read_bytes() == single
    assert set(writers) == {threading.current_thread().name}


def test_a_writer_s_error_is_raised_and_leaves_no_file(tmp_path: FsPath,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(overlap, "OVERLAP_THREADS", 1)
    written: list[int] = []

    def format_rows(values: FloatArray) -> str:
        if written:
            raise OSError(28, "No space left on device")
        written.append(1)
        return real_format_rows(values)

    monkeypatch.setattr(bvh_module, "format_rows", format_rows)
    with pytest.raises(OutputError, match="writing failed"):
        write_bvh(_stream(monkeypatch), tmp_path / "walk.bvh")
    assert list(tmp_path.iterdir()) == []
    assert not [t for t in threading.enumerate() if t.name == "freewalk-writer"]


def test_a_walk_s_error_is_raised_and_leaves_no_file(tmp_path: FsPath,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(overlap, "OVERLAP_THREADS", 1)
    stream = _stream(monkeypatch)
    chunks = stream.chunks

    def broken() -> Iterator[Chunk]:
        for k, chunk in enumerate(chunks()):
            if k == 2:
                raise KeyboardInterrupt
            yield chunk

    target = tmp_path / "walk.bvh"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        write_bvh(ClipStream(stream.skeleton, stream.fps, stream.frames, broken, stream.times),
                  target)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.bvh"]
    assert not [t for t in threading.enumerate() if t.name == "freewalk-writer"]


def test_every_kernel_releases_the_gil() -> None:
    from freewalk.compiled import dispatchers, kernel_modules

    held = [f"{m.__name__}.{d.__name__}" for m in kernel_modules() for d in dispatchers(m)
            if not d.targetoptions.get("nogil")]
    assert held == []
