"""A file answer that a stopping server may cut short without a traceback.

When the designer stops (Ctrl-C), uvicorn waits a moment for open requests and then cancels
them. An export that finished just then is being sent as a file: the cancellation reaches
the file response, and uvicorn would print it as an "Exception in ASGI application"
traceback. :class:`ExportFile` ends such an answer quietly instead, and runs its background
task (removing the file's temporary folder) at once, in the server's thread: a worker thread
may no longer be had while the server stops."""

from __future__ import annotations

import asyncio

from fastapi.responses import FileResponse
from starlette.background import BackgroundTask
from starlette.types import Receive, Scope, Send


class ExportFile(FileResponse):
    """A :class:`~fastapi.responses.FileResponse` ended quietly when the server cancels it."""

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        try:
            await super().__call__(scope, receive, send)
        except asyncio.CancelledError:  # the server is stopping: the connection closes
            task = self.background
            if isinstance(task, BackgroundTask) and not task.is_async:
                task.func(*task.args, **task.kwargs)
