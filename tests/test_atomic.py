"""The atomic writer: nothing half-written, no part file left, permissions kept, data flushed
before the rename (issue 9, item 9)."""

from __future__ import annotations

import errno
import os
import stat
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from freewalk.errors import OutputError
from freewalk.io import atomic
from freewalk.io.atomic import atomic_output, part_name, remove_stale_parts


def dead_pid() -> int:
    """The id of a process that has exited and been reaped."""
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def parts(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


@pytest.fixture
def umask_027() -> Iterator[int]:
    old = os.umask(0o027)
    try:
        yield 0o027
    finally:
        os.umask(old)


def test_part_name_carries_the_pid(tmp_path: Path) -> None:
    p = part_name(tmp_path / "walk.bvh", token="0123abcd")
    assert p.name == f".walk.bvh.{os.getpid()}-0123abcd.freewalk.part"
    assert p.parent == tmp_path


def test_writes_and_leaves_no_part(tmp_path: Path) -> None:
    out = tmp_path / "a.csv"
    with atomic_output(out) as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".a.csv.")
        tmp.write_text("x\n")
        assert not out.exists()
    assert out.read_text() == "x\n"
    assert parts(tmp_path) == []


def test_error_in_block_keeps_old_file_and_removes_part(tmp_path: Path) -> None:
    out = tmp_path / "a.csv"
    out.write_text("old\n")
    for exc in (RuntimeError("boom"), KeyboardInterrupt(), SystemExit(143)):
        with pytest.raises(type(exc)), atomic_output(out) as tmp:
            tmp.write_text("new, half-written")
            raise exc
        assert out.read_text() == "old\n"
        assert parts(tmp_path) == []


def test_stale_parts_of_dead_processes_removed(tmp_path: Path) -> None:
    """A part file of a dead process goes; a live process's, an unrelated dot file and a
    folder of the same form stay."""
    dead = tmp_path / f".x.bvh.{dead_pid()}-deadbeef.freewalk.part"
    mine = tmp_path / f".y.bvh.{os.getpid()}-0000aaaa.freewalk.part"
    init = tmp_path / ".z.bvh.1-0000bbbb.freewalk.part"  # pid 1 is always alive
    other = tmp_path / ".w.bvh.abc123.part"  # not ours: a different form
    folder = tmp_path / f".v.bvh.{dead_pid()}-cafecafe.freewalk.part"
    for f in (dead, mine, init, other):
        f.write_bytes(b"\0" * 1000)
    folder.mkdir()
    with atomic_output(tmp_path / "new.csv") as tmp:
        tmp.write_text("ok\n")
    assert not dead.exists()
    assert mine.exists() and init.exists() and other.exists() and folder.is_dir()
    assert remove_stale_parts(tmp_path) == []


@pytest.mark.parametrize("mode", [0o600, 0o640, 0o755])
def test_overwritten_file_keeps_its_permissions(tmp_path: Path, mode: int) -> None:
    out = tmp_path / "secret.csv"
    out.write_text("old\n")
    out.chmod(mode)
    with atomic_output(out) as tmp:
        tmp.write_text("new\n")
    assert stat.S_IMODE(out.stat().st_mode) == mode
    assert out.read_text() == "new\n"


def test_new_file_gets_the_umask_permissions(tmp_path: Path, umask_027: int) -> None:
    out = tmp_path / "new.csv"
    with atomic_output(out) as tmp:
        tmp.write_text("x\n")
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask_027 == 0o640
    ref = tmp_path / "ref.txt"
    ref.write_text("x")  # what open() gives a new file under the same umask
    assert stat.S_IMODE(ref.stat().st_mode) == stat.S_IMODE(out.stat().st_mode)


def test_file_fsynced_before_rename_and_folder_after(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "a.csv"
    calls: list[tuple[str, bool]] = []
    real_fsync = os.fsync

    def spy(fd: int) -> None:
        target = os.readlink(f"/proc/self/fd/{fd}")
        calls.append((target, out.exists()))
        real_fsync(fd)

    monkeypatch.setattr(os, "fsync", spy)
    with atomic_output(out) as tmp:
        tmp.write_text("x\n")
    assert len(calls) == 2
    (first, existed_first), (second, existed_second) = calls
    assert first == str(tmp) and not existed_first  # the part file, before the rename
    assert second == str(tmp_path) and existed_second  # the folder, after it


def test_disk_full_is_a_typed_error_and_leaves_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)
    out = tmp_path / "a.csv"
    msg = r"output='.*a\.csv': writing failed \(No space left"
    with pytest.raises(OutputError, match=msg), atomic_output(out) as tmp:
        tmp.write_text("x\n")
    assert list(tmp_path.iterdir()) == []


def test_write_error_in_block_is_a_typed_error(tmp_path: Path) -> None:
    """A real failing write: /dev/full answers every write with ENOSPC."""
    out = tmp_path / "a.bin"
    with (pytest.raises(OutputError, match="No space left on device"), atomic_output(out),
          open("/dev/full", "wb") as fh):
        fh.write(b"x" * 10)
        fh.flush()
    assert list(tmp_path.iterdir()) == []


def test_folder_where_no_file_can_be_created(tmp_path: Path) -> None:
    """The issue's case: /proc accepts no new file (whatever the user)."""
    msg = r"output='/proc/x\.csv': cannot create a file in '/proc'"
    with pytest.raises(OutputError, match=msg), atomic_output("/proc/x.csv"):
        pass  # pragma: no cover


def test_check_folder(tmp_path: Path) -> None:
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(OutputError, match=r"is a file; expected a folder"):
        atomic.check_folder(f)
    with pytest.raises(OutputError, match="cannot be created"):
        atomic.check_folder(f / "sub")
    assert atomic.check_folder(tmp_path / "a" / "b").is_dir()


def test_pid_alive() -> None:
    assert atomic.pid_alive(os.getpid()) and atomic.pid_alive(1)
    assert not atomic.pid_alive(dead_pid())
    assert not atomic.pid_alive(0) and not atomic.pid_alive(10**30)


def test_a_signal_inside_the_import_system_is_kept_for_the_next_check() -> None:
    """Raised in the import system's module-lock callback, the termination would be printed
    as an ignored exception with its traceback and lost; there it is only remembered, and
    the next check raises it. Anywhere else it is raised at once."""
    import sys

    found: dict[str, Any] = {}
    exec(compile("found['frame'] = sys._getframe()", "<frozen importlib._bootstrap>", "exec"),
         {"sys": sys, "found": found})
    try:
        atomic.request_termination(15, found["frame"])  # no exception here
        with pytest.raises(atomic.Terminated) as raised:
            atomic.check_termination()
        assert raised.value.signum == 15
        with pytest.raises(atomic.Terminated):
            atomic.request_termination(1, sys._getframe())
        with pytest.raises(atomic.Terminated):
            atomic.request_termination(1)
    finally:
        atomic._TERMINATION.clear()
