"""The thread count of the compiled kernels (freewalk.threads): the same poses whatever the
count, the serial fallback from concurrent Python threads, the typed errors."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import threading
from collections.abc import Iterator

import numba
import numpy as np
import pytest

import freewalk
from freewalk import threads
from freewalk.checks import FloatArray
from freewalk.walking.crowd import Crowd

WALKERS = 50
"""The crowd's size; every kernel's parallel threshold is lowered to 1 row (:func:`_restore`)
so that two threads split every kernel of a step."""
THRESHOLDS = (("freewalk.model.fk_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.pose_kernel", "PARALLEL_ROWS"),
              ("freewalk.model.trajectories.kernel", "PARALLEL_ROWS"),
              ("freewalk.walking.ik_kernel", "SOLVE_PARALLEL_ROWS"),
              ("freewalk.walking.ik_kernel", "FK_PARALLEL_ROWS"))
STEPS = 4
DT = 1.0 / 60.0
TOL = 1e-12

needs_two = pytest.mark.skipif(threads.max_threads() < 2,
                               reason="numba allows one thread on this machine")


@pytest.fixture(autouse=True)
def _restore(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    for module, name in THRESHOLDS:
        monkeypatch.setattr(importlib.import_module(module), name, 1)
    before = threads.get_threads()
    yield
    threads.set_threads(before)


def _walk(count: int, constraint: int) -> list[FloatArray]:
    """Positions, local rotations and sites of a crowd's first STEPS steps with ``count``
    threads."""
    threads.set_threads(count)
    crowd = Crowd(WALKERS, vr=np.linspace(0.3, 2.5, WALKERS), lane=np.arange(WALKERS) * 0.8,
                  constraint=constraint)
    out = []
    for _ in range(STEPS):
        pose = crowd.step(DT)
        out += [pose.positions.copy(), pose.local.copy(), pose.sites.copy()]
    return out


@needs_two
@pytest.mark.parametrize("constraint", [0, 3])
def test_one_and_two_threads_give_the_same_crowd(constraint: int) -> None:
    numba.set_num_threads(1)
    one = _walk(1, constraint)
    assert numba.get_num_threads() == 1  # one thread: every kernel ran serially
    two = _walk(2, constraint)
    assert numba.get_num_threads() == 2  # the parallel kernels ran (they set the count)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_allclose(b, a, rtol=0.0, atol=TOL)


@needs_two
def test_python_threads_at_once_get_the_serial_result() -> None:
    """Two Python threads stepping crowds at once: one runs the parallel kernels, the other
    (finding them busy) the serial ones; both give the poses of one thread."""
    reference = _walk(1, 3)
    threads.set_threads(2)
    results: list[list[FloatArray]] = [[], []]

    def work(k: int) -> None:
        results[k] = _walk(2, 3)

    workers = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    for got in results:
        assert len(got) == len(reference)
        for a, b in zip(reference, got, strict=True):
            np.testing.assert_allclose(b, a, rtol=0.0, atol=TOL)


def test_set_threads_is_exported_and_takes_effect() -> None:
    freewalk.set_threads(1)
    assert threads.get_threads() == 1
    freewalk.set_threads(threads.max_threads())
    assert threads.get_threads() == threads.max_threads()


@pytest.mark.parametrize("bad", [0, -1, "max", 1.5, True, None])
def test_bad_thread_counts_are_refused(bad: object) -> None:
    top = threads.max_threads()
    with pytest.raises(threads.ThreadsError, match=rf"threads=.* expected an integer from 1 to "
                                                   rf"{top}") as err:
        threads.set_threads(bad)  # type: ignore[arg-type]
    assert isinstance(err.value, freewalk.FreewalkError)
    with pytest.raises(threads.ThreadsError):
        threads.set_threads(top + 1)


def _in_fresh_process(value: str, code: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, FREEWALK_THREADS=value)
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, check=False)


def test_the_environment_variable_sets_the_count() -> None:
    done = _in_fresh_process(
        "1", "from freewalk import threads; print(threads.get_threads())")
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["1"]


def test_a_bad_environment_variable_is_named_by_the_first_kernel() -> None:
    code = ("from freewalk import threads\n"
            "from freewalk.walking.crowd import Walker\n"
            "try:\n    Walker(vr=1.4)\n"
            "except threads.ThreadsError as e:\n    print(e)\n")
    done = _in_fresh_process("lots", code)
    assert done.returncode == 0, done.stderr
    assert "FREEWALK_THREADS='lots' is not allowed: expected an integer from 1" in done.stdout


def test_importing_freewalk_makes_openmp_wait_passively() -> None:
    code = "import os, freewalk; print(os.environ['OMP_WAIT_POLICY'])"
    done = _in_fresh_process("1", code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == [threads.WAIT_POLICY[1]]
    env = dict(os.environ, OMP_WAIT_POLICY="ACTIVE")
    kept = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=False)
    assert kept.stdout.split() == ["ACTIVE"]  # a value already set is the user's


@pytest.mark.parametrize("count", [1, 2])
@pytest.mark.parametrize("rows", [1, 5])
def test_run_packed_calls_the_kernels_as_run_does(count: int, rows: int) -> None:
    """``run_packed(..., args)`` is ``run(..., *args)``: the serial kernel with the arguments
    below the threshold (3 rows) or at one thread, else the parallel one with the count
    first."""
    threads.set_threads(min(count, threads.max_threads()))
    args = (np.arange(3.0), 2, True)
    seen: list[tuple[str, tuple[object, ...]]] = []

    def serial(*a: object) -> None:
        seen.append(("serial", a))

    def parallel(*a: object) -> None:
        seen.append(("parallel", a))

    threads.run(serial, parallel, rows, 3, *args)
    threads.run_packed(serial, parallel, rows, 3, args)
    want = ("parallel", (threads.get_threads(), *args)) \
        if rows >= 3 and threads.get_threads() > 1 else ("serial", args)
    assert seen == [want, want]
