"""The designer's web server: FastAPI under uvicorn, one walker for every tab.

One background asyncio task steps the :class:`~freewalk.designer.session.Session`'s walker at
the display rate (60 Hz) on the model's clock and offers each frame to every connected
WebSocket client. Each client has its own sender task holding only the latest frame, so a slow
tab skips frames instead of delaying the others; state messages and replies are queued and
never dropped. Client messages are applied as they arrive, so a change shows in the next frame.

HTTP: ``/`` (the page), ``/static/*``, ``/vendor/three/*`` (three.js from ``node_modules``),
``/api/state``, ``/api/style`` (GET the current style, POST one to load), ``/api/export``
and ``/api/cycle``. See docs/designer.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import os
import shutil
import socket
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import AsyncIterator, Callable
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.background import BackgroundTask

from ..errors import FreewalkError
from .protocol import (
    MAX_MESSAGE_BYTES,
    Message,
    ProtocolError,
    decode_json,
    dumps,
    error,
    parse_export,
    parse_message,
)
from .session import Session, export_clip

DISPLAY_RATE = 60.0
MAX_QUEUED = 256
"""Control messages waiting for one client beyond which it is disconnected."""

MEDIA_TYPES = {"bvh": "text/plain", "glb": "model/gltf-binary", "csv": "text/csv"}


def static_dir() -> Path:
    """The page's files (shipped in the package)."""
    return Path(str(resources.files("freewalk.designer").joinpath("static")))


def find_three() -> Path | None:
    """three.js from npm: ``$FREEWALK_THREE_DIR``, else ``node_modules/three`` in the working
    directory or a parent of this file (the source checkout)."""
    env = os.environ.get("FREEWALK_THREE_DIR")
    candidates = [Path(env)] if env else []
    for base in (Path.cwd(), *Path(__file__).resolve().parents):
        candidates.append(base / "node_modules" / "three")
    for c in candidates:
        if (c / "build" / "three.module.js").is_file():
            return c
    return None


class Client:
    """One WebSocket connection: a queue of control messages and the latest frame."""

    def __init__(self, ws: WebSocket) -> None:
        self.ws = ws
        self.frame: str | None = None
        self.control: deque[str] = deque()
        self.wake = asyncio.Event()
        self.closed = False

    def offer_frame(self, text: str) -> None:
        self.frame = text
        self.wake.set()

    def send(self, obj: dict[str, Any]) -> None:
        """Queue a message (never dropped); a client that lets :data:`MAX_QUEUED` of them
        pile up is disconnected."""
        if self.closed:
            return
        if len(self.control) >= MAX_QUEUED:
            self.closed = True
        else:
            self.control.append(dumps(obj))
        self.wake.set()

    async def pump(self) -> None:
        """Send queued messages, then the latest frame, whenever there is something."""
        while not self.closed:
            await self.wake.wait()
            self.wake.clear()
            while self.control:
                await self.ws.send_text(self.control.popleft())
            if self.frame is not None:
                text, self.frame = self.frame, None
                await self.ws.send_text(text)
        await self.ws.close(code=1008, reason="client does not read its messages")


class Hub:
    """The session, its clients and the stepping task."""

    def __init__(self, session: Session, rate: float = DISPLAY_RATE) -> None:
        self.session = session
        self.rate = rate
        self.clients: set[Client] = set()
        self.ticks = 0
        self.wake = asyncio.Event()

    async def run(self) -> None:
        """Step the walker at ``rate`` Hz and broadcast each frame (the model's clock is the
        wall clock times the session's time speed). An accepted change wakes the task early
        (at most half a period after the last step), so that it shows in the next frame
        without waiting for the next tick."""
        loop = asyncio.get_running_loop()
        period = 1.0 / self.rate
        last = loop.time()
        deadline = last + period
        while True:
            self.wake.clear()
            early = False
            with contextlib.suppress(TimeoutError):
                await asyncio.wait_for(self.wake.wait(), max(0.0, deadline - loop.time()))
                early = True
            now = loop.time()
            if now - last < 0.5 * period:
                await asyncio.sleep(last + 0.5 * period - now)
                now = loop.time()
            try:
                self.session.tick(now - last)
            except FreewalkError as exc:  # pragma: no cover - a model failure mid-walk
                self.session.paused = True
                self.broadcast(error(f"the walker stopped: {exc}"))
            last = now
            self.ticks += 1
            deadline = now + period if early else deadline + period
            if deadline < now:
                deadline = now + period
            if self.clients:
                text = dumps(self.session.frame())
                for c in self.clients:
                    c.offer_frame(text)

    def broadcast(self, obj: dict[str, Any]) -> None:
        for c in self.clients:
            c.send(obj)

    def changed(self, path: bool = False) -> None:
        """After an accepted change: every client gets the new state (and the new path), and
        the next frame is computed now."""
        if path:
            self.broadcast(self.session.path_message())
        self.broadcast(self.session.state_message())
        self.wake.set()

    def handle(self, client: Client, text: str | bytes | None) -> None:
        """Apply one client message; answer the sender, broadcast changes."""
        msg_id = None
        try:
            msg = parse_message(text)
            msg_id = msg.id
            rev, path_rev = self.session.rev, self.session.path_rev
            reply = self.session.apply(msg)
        except FreewalkError as exc:
            client.send(error(str(exc), msg_id))
            return
        if reply is not None:
            if msg_id is not None:
                reply["id"] = msg_id
            client.send(reply)
        if self.session.rev != rev:
            if msg_id is not None:
                client.send({"type": "ack", "id": msg_id, "rev": self.session.rev})
            self.changed(path=self.session.path_rev != path_rev)


def create_app(session: Session | None = None, rate: float = DISPLAY_RATE) -> FastAPI:
    """The designer's application (one walker, shared by every client)."""
    hub = Hub(session or Session(), rate)
    three = find_three()

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        task = asyncio.create_task(hub.run())
        try:
            yield
        finally:
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    app = FastAPI(title="freewalk designer", lifespan=lifespan, docs_url=None, redoc_url=None)
    app.state.hub = hub
    app.mount("/static", StaticFiles(directory=static_dir()), name="static")
    if three is not None:
        app.mount("/vendor/three", StaticFiles(directory=three), name="three")

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(static_dir() / "index.html", media_type="text/html",
                            headers={"Cache-Control": "no-cache"})

    @app.get("/api/state")
    async def get_state() -> dict[str, Any]:
        return {**hub.session.state(), "frame": hub.session.frame(),
                "three_available": three is not None}

    @app.get("/api/style")
    async def get_style() -> dict[str, Any]:
        return hub.session.current_style().to_dict()

    @app.post("/api/style")
    async def post_style(request: Request) -> JSONResponse:
        body = await request.body()
        if len(body) > MAX_MESSAGE_BYTES:
            return JSONResponse(error(f"style of {len(body)} bytes is too large (at most "
                                      f"{MAX_MESSAGE_BYTES} bytes)"), status_code=413)
        try:
            data = decode_json(body.decode("utf-8"))
            hub.session.apply(Message(type="style", fields={"style": data}))
        except UnicodeDecodeError:
            return JSONResponse(error("a style is UTF-8 JSON text"), status_code=400)
        except FreewalkError as exc:
            return JSONResponse(error(str(exc)), status_code=400)
        hub.changed()
        return JSONResponse(hub.session.current_style().to_dict())

    @app.get("/api/cycle")
    async def get_cycle() -> dict[str, Any]:
        return hub.session.cycle()

    @app.get("/api/export")
    async def get_export(format: str = "bvh", seconds: float = 10.0) -> Response:
        try:
            fmt, secs = parse_export({"format": format, "seconds": seconds})
        except ProtocolError as exc:
            return JSONResponse(error(str(exc)), status_code=400)
        settings = hub.session.export_settings()
        tmp = Path(tempfile.mkdtemp(prefix="freewalk-export-"))
        try:
            out = await asyncio.to_thread(_write_export, settings, fmt, secs, tmp)
        except FreewalkError as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            return JSONResponse(error(str(exc)), status_code=400)
        name = f"freewalk_{settings['name']}_vr{settings['vr']:.2f}.{fmt}"
        return FileResponse(out, media_type=MEDIA_TYPES[fmt], filename=name,
                            background=BackgroundTask(shutil.rmtree, tmp, True))

    @app.websocket("/ws")
    async def ws_endpoint(ws: WebSocket) -> None:
        await ws.accept()
        client = Client(ws)
        hub.clients.add(client)
        client.send({"type": "hello", **hub.session.state()})
        pump = asyncio.create_task(client.pump())
        try:
            while True:
                msg = await ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                text = msg.get("text")
                hub.handle(client, text if text is not None else msg.get("bytes"))
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            hub.clients.discard(client)
            pump.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await pump

    return app


def _write_export(settings: dict[str, Any], fmt: str, seconds: float, folder: Path) -> Path:
    from ..io.bvh import write_bvh
    from ..io.gltf import write_glb
    from ..io.tables import write_csv

    clip = export_clip(settings, seconds)
    writers: dict[str, Callable[[Any, Path], Path]] = {
        "bvh": write_bvh, "glb": write_glb, "csv": write_csv}
    return Path(writers[fmt](clip, folder / f"freewalk.{fmt}"))


def bind(host: str = "127.0.0.1", port: int = 8000) -> socket.socket:
    """A listening TCP socket (port 0 picks a free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.bind((host, port))
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def url_of(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def _server(app: FastAPI) -> Any:
    import uvicorn

    config = uvicorn.Config(app, log_level="warning", lifespan="on",
                            timeout_graceful_shutdown=2, ws_max_size=16 * 1024 * 1024,
                            ws_ping_interval=None)
    return uvicorn.Server(config)


def serve(host: str = "127.0.0.1", port: int = 8000, open_browser: bool = True,
          session: Session | None = None) -> int:
    """Run the designer until Ctrl-C; prints the URL and opens the browser."""
    sock = bind(host, port)
    url = url_of(sock)
    app = create_app(session)
    server = _server(app)
    if find_three() is None:
        print("freewalk design: warning: three.js not found (run `npm install` in the source "
              "checkout, or set FREEWALK_THREE_DIR); the 3D view will not load",
              file=sys.stderr)
    if host not in ("127.0.0.1", "localhost", "::1"):
        print(f"freewalk design: warning: listening on {host}, not only this machine",
              file=sys.stderr)
    print(f"freewalk designer: {url}  (Ctrl-C stops)", flush=True)
    if open_browser:
        import webbrowser

        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:  # pragma: no cover - uvicorn normally handles SIGINT
        pass
    finally:
        sock.close()
    print("freewalk designer: stopped", flush=True)
    return 0


class ThreadedServer:
    """The designer served from a background thread (tests, screenshots)::

        with ThreadedServer() as srv:
            print(srv.url)
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0,
                 session: Session | None = None) -> None:
        self.sock = bind(host, port)
        self.url = url_of(sock=self.sock)
        self.app = create_app(session)
        self.server = _server(self.app)
        self.thread = threading.Thread(target=self.server.run,
                                       kwargs={"sockets": [self.sock]}, daemon=True)

    @property
    def hub(self) -> Hub:
        hub: Hub = self.app.state.hub
        return hub

    @property
    def ws_url(self) -> str:
        return self.url.replace("http://", "ws://") + "ws"

    def __enter__(self) -> ThreadedServer:
        self.thread.start()
        deadline = time.monotonic() + 10.0
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the designer server did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=10.0)
        self.sock.close()
