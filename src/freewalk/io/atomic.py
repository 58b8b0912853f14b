"""Output files that are never left half-written: checked first, written to a temporary
file beside the target, then renamed over it."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import OutputError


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
    return p


@contextmanager
def atomic_output(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` when the block ends
    without error, delete it otherwise."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".part", dir=p.parent or ".")
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_path, 0o666 & ~umask)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp_path, p)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
