"""The designer's export subprocess: ``python -m freewalk.designer.export_worker``.

Reads ``(settings, format, seconds, folder)`` pickled on stdin (written by the designer's
server, never by a client), writes the clip into ``folder`` and prints the file's path. Run
apart from the server so that the clip's memory goes back to the system when it ends and a
cancelled export can be killed; exit status 2 and one line on stderr on failure.
"""

from __future__ import annotations

import pickle
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from freewalk.designer.session import export_clip
from freewalk.errors import FreewalkError


def write_export(settings: dict[str, Any], fmt: str, seconds: float, folder: Path) -> Path:
    """The clip of ``settings`` over ``seconds`` written as ``folder/freewalk.FMT``."""
    from freewalk.io.bvh import write_bvh
    from freewalk.io.gltf import write_glb
    from freewalk.io.tables import write_csv

    clip = export_clip(settings, seconds)
    writers: dict[str, Callable[[Any, Path], Path]] = {
        "bvh": write_bvh, "glb": write_glb, "csv": write_csv}
    return Path(writers[fmt](clip, folder / f"freewalk.{fmt}"))


def main() -> int:
    settings, fmt, seconds, folder = pickle.loads(sys.stdin.buffer.read())  # noqa: S301
    try:
        out = write_export(settings, fmt, float(seconds), Path(folder))
    except (FreewalkError, OSError, MemoryError) as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    print(out, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
