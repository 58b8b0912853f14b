"""How many CPU threads the compiled kernels use: the one place that sets it.

The kernels of forward kinematics (:mod:`freewalk.model.fk_kernel`), of the local rotations
(:mod:`freewalk.model.pose_kernel`), of the trajectories
(:mod:`freewalk.model.trajectories.kernel`) and of the correction's IK
(:mod:`freewalk.walking.ik_kernel`) each come twice: a serial loop over the batch's rows
(walkers, or frames of a clip) and a parallel one (numba ``prange``) that splits the rows
between threads. Every row is computed by the same code either way, so the results are the
same to the bit whatever the thread count.

The count is, in order: the last :func:`set_threads`, else the environment variable
``FREEWALK_THREADS`` (read when :mod:`freewalk` is imported, checked when a kernel first
runs), else every thread numba allows (``numba.config.NUMBA_NUM_THREADS``, the machine's
cores unless ``NUMBA_NUM_THREADS`` says otherwise). With 1 every kernel runs serially.

:func:`run` picks the kernel: the parallel one only for batches of at least the kernel's
threshold of rows (below it, starting the threads costs more than they save) and only in
one Python thread at a time. The second rule keeps numba's threading layers safe to use from
several Python threads (the designer exports from worker threads; the ``workqueue`` layer
aborts the process if two threads enter it at once): a thread that finds the parallel
kernels busy runs the serial one, with the same result.

numba loads on first use, not when this module is imported. Importing this module sets
``OMP_WAIT_POLICY`` to ``PASSIVE`` unless it is set already (:data:`WAIT_POLICY`): with the
OpenMP layer's default, a worker thread spins between kernels for the CPU that the Python
thread and NumPy need next, and on a machine shared with other processes a 2-thread crowd
step at constraint 3 ran 2 to 3.3 times slower than on one thread (docs/performance.md,
"Threads").
"""

from __future__ import annotations

import numbers
import os
import threading
from collections.abc import Callable
from typing import Any, cast

from freewalk.errors import ParameterError

ENVIRONMENT = "FREEWALK_THREADS"
"""The environment variable read at import for the thread count."""
WAIT_POLICY = ("OMP_WAIT_POLICY", "PASSIVE")
"""OpenMP's waiting between parallel regions: sleep rather than spin (read by the OpenMP
runtime when numba first starts it, so set at this module's import; a value already in the
environment is kept)."""

os.environ.setdefault(*WAIT_POLICY)


class ThreadsError(ParameterError):
    """A thread count is not an integer from 1 to numba's largest (NUMBA_NUM_THREADS)."""


_from_environment: str | None = os.environ.get(ENVIRONMENT)
_count: int | None = None  # resolved on first use (numba loaded then)
_parallel_busy = threading.Lock()


def max_threads() -> int:
    """The largest thread count numba allows in this process (``NUMBA_NUM_THREADS``)."""
    import numba

    return int(cast(Any, numba.config).NUMBA_NUM_THREADS)


def _checked(name: str, value: object) -> int:
    """``value`` as a thread count, or :class:`ThreadsError` naming ``name``."""
    top = max_threads()
    allowed = f"an integer from 1 to {top} (numba.config.NUMBA_NUM_THREADS)"
    if isinstance(value, str):
        try:
            value = int(value.strip())
        except ValueError:
            raise ThreadsError(name, value, allowed) from None
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
            or not 1 <= int(value) <= top:
        raise ThreadsError(name, value, allowed)
    return int(value)


def set_threads(threads: int) -> None:
    """Use ``threads`` CPU threads (1 to :func:`max_threads`) in the compiled kernels, in
    every Python thread of the process, from the next kernel call on."""
    global _count
    _count = _checked("threads", threads)


def get_threads() -> int:
    """The thread count in effect (see the module's documentation for where it comes from)."""
    global _count
    if _count is None:
        raw = _from_environment
        _count = max_threads() if raw is None else _checked(ENVIRONMENT, raw)
    return _count


def run(serial: Callable[..., Any], parallel: Callable[..., Any], rows: int,
        threshold: int, *args: Any) -> None:
    """``parallel(count, *args)`` on ``count`` = :func:`get_threads` threads (the kernel
    splits its rows into ``count`` blocks, one per thread, each with its own scratch) if the
    batch has at least ``threshold`` rows, more than one thread is wanted and no other
    Python thread is in a parallel kernel; else ``serial(*args)``. (The count is an argument,
    not read inside the kernel, because numba cannot cache a kernel that calls
    ``numba.get_num_threads``.)"""
    run_packed(serial, parallel, rows, threshold, args)


def run_packed(serial: Callable[..., Any], parallel: Callable[..., Any], rows: int,
               threshold: int, args: tuple[Any, ...]) -> None:
    """:func:`run` of the kernel arguments ``args`` packed already (a caller that takes
    them as ``*args`` itself: they are unpacked once, into the kernel's call, not packed a
    second time)."""
    if rows < threshold and _count is not None:  # (a small batch: serial at once)
        serial(*args)
        return
    count = get_threads()  # (first call: a bad FREEWALK_THREADS is reported here)
    if rows < threshold or count == 1 or not _parallel_busy.acquire(blocking=False):
        serial(*args)
        return
    try:
        import numba

        numba.set_num_threads(count)  # numba's count is per Python thread
        parallel(count, *args)
    finally:
        _parallel_busy.release()
