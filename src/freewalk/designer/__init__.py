"""The real-time gait designer: a web page where an animator shapes the walk live.

``freewalk design`` serves the page and runs one :class:`~freewalk.walking.crowd.Walker` for all the
browser tabs that connect (:mod:`freewalk.designer.server`); the WebSocket protocol is in
:mod:`freewalk.designer.protocol` and ``docs/designer.md``, the walker's live settings in
:mod:`freewalk.designer.session`. Only :mod:`.server` needs the ``designer`` extra
(FastAPI, uvicorn); importing this package does not.
"""

from __future__ import annotations

__all__: list[str] = []
