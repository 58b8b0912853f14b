"""A streamed export's chunks written while the next one is computed (issue 12: two cores).

An exporter of a clip computed chunk by chunk (:func:`freewalk.walking.clip.walk_chunks`)
alternates two kinds of work: the walk's chunk (the prediction, the support analysis, the
plan and the solve, 5.1-5.2) and the writer's (a BVH file's angles, the text, the write).
The writer's chunk needs only its chunk; the next chunk needs only the walk's own carried
state. :func:`each_chunk` hands each chunk to ``write`` in a second Python thread while the
calling thread computes the next one: at most one chunk is being written and one computed,
so memory grows by one chunk at most. The chunks are written in their order by one thread,
so the file is the same, byte for byte.

The two threads run at once only outside the GIL: in the compiled kernels (numba's
``nogil``, :func:`freewalk.compiled.jit`), in NumPy's loops and in the file's writes.
``progress`` is called in the calling thread, in order, once a chunk is written; an error in
either thread stops both and is raised in the calling thread (the writer finishes the chunk
it has, then stops: an interrupted export leaves no partial file, as before).
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterable
from typing import TypeVar

from freewalk.threads import get_threads

C = TypeVar("C")

OVERLAP_THREADS = 2
"""Thread count (:func:`freewalk.threads.get_threads`) from which :func:`each_chunk` writes
in a second thread: on one thread (``FREEWALK_THREADS=1``) everything runs in the caller's."""


def each_chunk(chunks: Iterable[C], write: Callable[[C], int],
               progress: Callable[[int, int], None] | None, total: int,
               computed: bool) -> None:
    """``write(chunk)`` of every chunk of ``chunks`` in order, then ``progress(done,
    total)`` with the frames done that ``write`` returns. ``computed``: the chunks are
    computed as they are taken (a stream, not views of a clip in memory): from
    :data:`OVERLAP_THREADS` threads each is written by a second thread while the next one
    is computed (module docstring); else both in the caller's thread."""
    if not computed or get_threads() < OVERLAP_THREADS:
        for chunk in chunks:
            done = write(chunk)
            if progress is not None:
                progress(done, total)
        return
    _overlapped(chunks, write, progress, total)


_STOP = object()
"""Tells the writer thread there is no chunk left."""


def _overlapped(chunks: Iterable[C], write: Callable[[C], int],
                progress: Callable[[int, int], None] | None, total: int) -> None:
    """:func:`each_chunk` with the writes in a second thread, one chunk ahead."""
    todo: queue.SimpleQueue[object] = queue.SimpleQueue()
    done: queue.SimpleQueue[tuple[int, BaseException | None]] = queue.SimpleQueue()

    def writer() -> None:
        while (chunk := todo.get()) is not _STOP:
            try:
                frames = write(chunk)  # type: ignore[arg-type]
            except BaseException as exc:  # (raised again in the caller's thread)
                done.put((0, exc))
                return
            # (the chunk let go before the caller hears of it: the next chunk it computes
            # takes its memory again, freewalk.model.pose.Blocks, not a fresh block)
            del chunk
            done.put((frames, None))

    thread = threading.Thread(target=writer, name="freewalk-writer", daemon=True)
    thread.start()
    busy = False
    try:
        for chunk in chunks:  # (computed here while the writer has the chunk before)
            if busy:
                _written(done, progress, total)
            todo.put(chunk)
            busy = True
        if busy:
            busy = False
            _written(done, progress, total)
    finally:
        todo.put(_STOP)
        thread.join()


def _written(done: queue.SimpleQueue[tuple[int, BaseException | None]],
             progress: Callable[[int, int], None] | None, total: int) -> None:
    """Wait for the writer's chunk; raise its error, else report its progress."""
    frames, error = done.get()
    if error is not None:
        raise error
    if progress is not None:
        progress(frames, total)
