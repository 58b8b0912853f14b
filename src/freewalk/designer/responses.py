"""A file answer that a stopping server may cut short without a traceback.

When the designer stops (Ctrl-C), uvicorn waits a moment for open requests and then cancels
them. An export that finished just then is being sent as a file: the cancellation reaches
the file response, and uvicorn would print it as an "Exception in ASGI application"
traceback. :class:`ExportFile` ends such an answer quietly instead, and runs its background
task (removing the file's temporary folder) at once, in the server's thread: a worker thread
may no longer be had while the server stops. A stopping server also removes the exports'
folders: a file gone before its opening ends the answer quietly too (503, the designer is
stopping, if its start was not sent yet), not a traceback."""

from __future__ import annotations

import asyncio

from fastapi.responses import FileResponse, PlainTextResponse
from starlette.background import BackgroundTask
from starlette.types import Message, Receive, Scope, Send


class ExportFile(FileResponse):
    """A :class:`~fastapi.responses.FileResponse` ended quietly when the server cancels it."""

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        started = False

        async def sending(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await super().__call__(scope, receive, sending)
        except asyncio.CancelledError:  # the server is stopping: the connection closes
            task = self.background
            if isinstance(task, BackgroundTask) and not task.is_async:
                task.func(*task.args, **task.kwargs)
        except FileNotFoundError:  # its folder removed by the stopping server
            if not started:
                await PlainTextResponse("the designer is stopping", status_code=503)(
                    scope, receive, send)
