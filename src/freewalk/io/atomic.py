"""Output files that are never left half-written: checked first, written to a temporary
file beside the target, flushed to the disk, then renamed over it.

The temporary file is named ``.NAME.<pid>-<token>.freewalk.part``: the process id in the name
proves which process owns it. A process that dies without cleaning up (``SIGKILL``, a power
cut) leaves its part file behind; the next :func:`atomic_output` into the same folder removes
every part file of this form whose process is no longer alive. A live process's part files
(another export running now) are never touched, nor any file of another form.

Failures to create, write, flush or rename the file raise :class:`OutputError` naming the
target (not the temporary file), after the temporary file is removed.
"""

from __future__ import annotations

import os
import re
import secrets
import stat
from collections.abc import Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from types import FrameType

from freewalk.errors import OutputError

PART_SUFFIX = ".freewalk.part"
_PART_NAME = re.compile(r"^\..+\.(?P<pid>[0-9]+)-[0-9a-f]{8}" + re.escape(PART_SUFFIX) + "$")


def check_output(path: str | Path, extensions: tuple[str, ...]) -> Path:
    """Check, before any work, that ``path`` has one of ``extensions`` (with the dot) and that
    its folder exists and is writable. Raises :class:`OutputError`."""
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in extensions:
        raise OutputError(
            f"output={str(path)!r}: unknown extension {ext or '(none)'!r}; "
            f"allowed: {', '.join(extensions)}"
        )
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise OutputError(f"output={str(path)!r}: folder {str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"output={str(path)!r}: folder {str(folder)!r} is not writable")
    if p.is_dir():
        raise OutputError(f"output={str(path)!r} is a folder")
    _probe(folder, str(path))
    return p


def check_folder(path: str | Path) -> Path:
    """Create the output folder ``path`` if needed (with its parents) and check that it is a
    writable folder. Raises :class:`OutputError` for a file of that name, a folder that
    cannot be created or one that is not writable."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputError(f"output={str(path)!r} is a file; expected a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"output={str(path)!r}: the folder cannot be created ({_reason(exc)})"
        ) from exc
    if not os.access(p, os.W_OK | os.X_OK):
        raise OutputError(f"output={str(path)!r}: folder is not writable")
    _probe(p, str(path))
    return p


def _probe(folder: Path, shown: str) -> None:
    """Create and delete a part file in ``folder``: the permission bits do not tell whether a
    file can be created there (root passes every check; /proc refuses new files)."""
    try:
        os.unlink(_create_part(folder / ".probe"))
    except OSError as exc:
        raise OutputError(f"output={shown!r}: cannot create a file in {str(folder)!r} "
                          f"({_reason(exc)})") from exc


def part_name(target: Path, token: str | None = None) -> Path:
    """The temporary file of ``target`` for this process: ``.NAME.<pid>-<token>.freewalk.part``
    in the target's folder (``token``: 8 hex digits, random by default)."""
    token = secrets.token_hex(4) if token is None else token
    return target.with_name(f".{target.name}.{os.getpid()}-{token}{PART_SUFFIX}")


def pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (signal 0 probes without sending anything)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    except OverflowError:
        return False
    return True


def remove_stale_parts(folder: Path) -> list[Path]:
    """Remove the part files (regular files named as :func:`part_name` makes them) in
    ``folder`` whose process is no longer alive; return those removed. Files that vanish or
    cannot be removed meanwhile are skipped: cleanup never fails a write."""
    removed: list[Path] = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = _PART_NAME.match(entry.name)
        if m is None or pid_alive(int(m["pid"])):
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            os.unlink(entry.path)
        except OSError:
            continue
        removed.append(Path(entry.path))
    return removed


def current_umask() -> int:
    """The process's umask, read without changing it where Linux shows it (threads may be
    creating files meanwhile); elsewhere by setting and restoring it."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _mode_for(target: Path) -> int:
    """Permissions of the final file: those of the file it replaces, else 0666 & ~umask
    (what ``open()`` gives a new file)."""
    try:
        st = os.stat(target)
    except OSError:
        return 0o666 & ~current_umask()
    return stat.S_IMODE(st.st_mode) if stat.S_ISREG(st.st_mode) else 0o666 & ~current_umask()


def _fsync_path(path: Path, directory: bool = False) -> None:
    """Flush ``path`` (a file, or a folder's entries) to the disk."""
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


PART_ATTEMPTS = 100
"""Random part-file names tried before giving up (with 32 random bits each, a clash is
already rare at the first)."""


def _create_part(target: Path) -> Path:
    """Create this process's part file for ``target`` exclusively (mode 0600 until done)."""
    for _ in range(PART_ATTEMPTS):
        tmp = part_name(target)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(f"no free temporary name beside {target}")  # pragma: no cover


def _reason(exc: OSError) -> str:
    return exc.strerror or str(exc) or type(exc).__name__


class Terminated(BaseException):
    """A termination signal (``SIGTERM``, ``SIGHUP``) raised as an exception, so that the
    ``finally`` blocks and the atomic writer's cleanup run before the process ends."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


_TERMINATION: list[int] = []
"""The termination signal received, if any (see :func:`request_termination`)."""


SWALLOWING_CODE = ("<frozen importlib",)
"""Where an exception raised by a signal handler is lost and printed: the import system's
own code, whose module locks' weak-reference callbacks (``_ModuleLock``'s ``cb``) run when
an import ends. An exception raised in one is reported as "Exception ignored in ..." with its
traceback on ``stderr``, and dropped."""


def request_termination(signum: int, frame: FrameType | None = None) -> None:
    """Called by a signal handler: remember the signal and raise :class:`Terminated`. The
    exception may land where Python cannot raise it (a finalizer, a callback that swallows
    it); the remembered signal is then raised by :func:`check_termination`, which the
    command's progress calls after each chunk and :func:`atomic_output` before it puts a
    file in place. Where the handler interrupted code of :data:`SWALLOWING_CODE`
    (``frame``, the frame the signal found), the signal is only remembered: raised there it
    would be lost, with a traceback printed."""
    _TERMINATION.append(signum)
    if frame is not None and frame.f_code.co_filename.startswith(SWALLOWING_CODE):
        return
    raise Terminated(signum)


def check_termination() -> None:
    """Raise :class:`Terminated` if a termination signal has been received."""
    if _TERMINATION:
        raise Terminated(_TERMINATION[0])


@contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; when the block ends without error, flush it to
    the disk (``fsync``), give it the permissions of the file it replaces (or those of a new
    file), rename it to ``path`` and flush the folder. On any error or interruption
    (including ``KeyboardInterrupt`` and ``SystemExit``) the temporary file is deleted.

    First removes the stale part files of dead processes in the target's folder
    (:func:`remove_stale_parts`). An ``OSError`` while creating, writing, flushing or
    renaming becomes an :class:`OutputError` naming ``path``."""
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    remove_stale_parts(folder)
    try:
        tmp = _create_part(p)
    except OSError as exc:
        raise OutputError(f"output={str(path)!r}: cannot create a file in {str(folder)!r} "
                          f"({_reason(exc)})") from exc
    try:
        try:
            yield tmp
            check_termination()  # a signal that arrived while writing: nothing is put in place
            _fsync_path(tmp)
            os.chmod(tmp, _mode_for(p))
            os.replace(tmp, p)
        except OSError as exc:
            raise OutputError(f"output={str(path)!r}: writing failed ({_reason(exc)})") from exc
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    with suppress(OSError):  # the file is in place; some file systems cannot flush a folder
        _fsync_path(folder, directory=True)
