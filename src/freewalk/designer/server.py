"""The designer's web server: FastAPI under uvicorn, one walker for every tab.

One background asyncio task steps the :class:`~freewalk.designer.session.Session`'s walker at
the display rate (60 Hz) on the model's clock and offers each frame to every connected
WebSocket client. Each client has its own sender task holding only the latest frame, the
latest state and the latest path, so a slow tab skips frames instead of delaying the others;
replies are queued. Client messages are applied as they arrive, so a change shows in the next
frame; state broadcasts go out once per frame at most.

Robustness (docs/reliability.md):

* Nothing a client sends stops the stepping task: any exception in a message handler is
  logged, answered by an ``error`` and the session restored; a walker that cannot step after
  a change has the change undone (:meth:`Session.tick`).
* Costly changes (height, table, spline path) are prepared in a worker thread, one at a time,
  the latest of a kind replacing one still waiting, and swapped in between two frames; the
  worker rests twice as long as it worked, so the frames keep their share of the interpreter.
* The frames come first: messages are applied within a time budget per frame
  (:data:`MESSAGE_BUDGET`); what does not fit waits, in order, for the next frame (a waiting
  change of the same parameters is replaced by the later one: the latest wins).
* Each client has a message rate limit and a costly-change rate limit (token buckets). A
  client whose replies pile up is read no further until it has read them (backpressure: a
  client that floods is slowed down to its own reading speed, never dropped). A client that
  does not read at all is closed when a batch of sends has waited :data:`SEND_TIMEOUT`
  (or when it misses the WebSocket pings, :data:`PING_INTERVAL` and :data:`PING_TIMEOUT`).
* Only the page's own origin may connect or change anything (:class:`OriginGuard`), HTTP
  bodies are refused past the size limit while they are read, and exports run in a
  subprocess, at most :data:`MAX_EXPORTS` at once, their temporary folders always removed.

HTTP: ``/`` (the page), ``/static/*``, ``/vendor/three/*`` (three.js from ``node_modules``),
``/api/state``, ``/api/style`` (GET the current style, POST one to load), ``/api/export``
and ``/api/cycle``. See docs/designer.md.
"""

from __future__ import annotations

import asyncio
import contextlib
import gc
import logging
import os
import pickle
import shutil
import socket
import sys
import tempfile
import threading
import time
from collections import deque
from collections.abc import AsyncIterator, Awaitable, Callable, Iterable, MutableMapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from fastapi import FastAPI, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.background import BackgroundTask

from freewalk.designer.protocol import (
    EXPORT_SECONDS_DEFAULT,
    MAX_MESSAGE_BYTES,
    Message,
    MessageError,
    ProtocolError,
    decode_json,
    dumps,
    error,
    parse_export,
    parse_message,
)
from freewalk.designer.responses import ExportFile
from freewalk.designer.session import Session
from freewalk.designer.timeline import install as install_timeline
from freewalk.errors import FreewalkError

log = logging.getLogger("freewalk.designer")

DISPLAY_RATE = 60.0
"""Frames stepped and sent per second, Hz: a display's refresh rate."""
CATCH_UP = 0.25
"""After a late frame the next one is due this fraction of a period later (the schedule
restarts rather than sending a burst of frames to catch up)."""
MAX_QUEUED = 1024
"""Replies waiting for one client beyond which it is disconnected (it does not read)."""
SEND_TIMEOUT = 5.0
"""Seconds one batch of sends to a client may wait (its buffers full) before it is closed:
a client that reads, however slowly, empties them sooner (its input is held back while its
replies wait); one that does not read at all is closed after this."""
CLOSE_TIMEOUT = 1.0
"""Seconds the close handshake with a client that does not read may take."""
PING_INTERVAL = 2.0
PING_TIMEOUT = 3.0
"""Seconds between WebSocket pings, and how long a pong may take (browsers answer pings
even from a hidden tab)."""
MESSAGE_BUDGET = 0.003
"""Seconds of each frame period (1/60 s) that applying client messages may take; the rest is
the walker's step and the frames."""
REPLY_HIGH_WATER = 256
"""Replies waiting for a client above which its next messages are not read until they have
been sent."""
MESSAGE_RATE = (100.0, 200.0)
"""Messages per second and burst accepted from one client (more get an ``error``)."""
COSTLY_RATE = (20.0, 40.0)
"""Height, table and spline-path changes per second and burst accepted from one client."""
MAX_PENDING = 64
"""Changes waiting behind costly ones beyond which new ones are refused (busy)."""
COSTLY_REST = 2.0
"""After preparing a costly change for d seconds the worker waits COSTLY_REST * d."""
MAX_EXPORTS = 2
"""Exports computed at once; :data:`MAX_EXPORTS_WAITING` more wait, further ones get 503."""
MAX_EXPORTS_WAITING = 4
EXPORT_RETRY_AFTER = 5
"""Seconds a refused (busy) export is told to wait before it asks again (``Retry-After``):
about the time a short export takes."""
LOOPBACK_NAMES = ("127.0.0.1", "localhost", "[::1]")

MEDIA_TYPES = {"bvh": "text/plain", "glb": "model/gltf-binary", "csv": "text/csv"}

Scope = MutableMapping[str, Any]
Receive = Callable[[], Awaitable[MutableMapping[str, Any]]]
Send = Callable[[MutableMapping[str, Any]], Awaitable[None]]
ASGIApp = Callable[[Scope, Receive, Send], Awaitable[None]]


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


# -- who may connect ----------------------------------------------------------------------------

def _host_of(value: str) -> str:
    """``host[:port]`` of a Host header or an origin's netloc, lower case."""
    return value.strip().lower()


@dataclass(frozen=True)
class Origins:
    """The origins and Host headers the designer answers: the loopback names with the port
    served (and the address it listens on, if it is not a wildcard), plus deliberate
    exceptions (``--allow-origin``)."""

    extra: tuple[str, ...] = ()

    def hosts(self, server: tuple[str, int] | None) -> set[str]:
        port = server[1] if server else None
        names = list(LOOPBACK_NAMES)
        if server and server[0] not in ("0.0.0.0", "::", ""):
            names.append(f"[{server[0]}]" if ":" in server[0] else server[0])
        out = {f"{n}:{port}" for n in names} if port is not None else set(names)
        if port == 80:
            out.update(names)
        out.update(_host_of(urlsplit(o).netloc) for o in self.extra)
        return out

    def allowed_origin(self, origin: str, server: tuple[str, int] | None) -> bool:
        o = origin.strip().lower().rstrip("/")
        if o in {e.lower().rstrip("/") for e in self.extra}:
            return True
        parts = urlsplit(o)
        return parts.scheme == "http" and parts.path == "" and \
            _host_of(parts.netloc) in self.hosts(server) - {
                _host_of(urlsplit(e).netloc) for e in self.extra}

    def refusal(self, scope: Scope) -> str | None:
        """Why a request is refused (None: it is served). Every request needs an allowed
        Host (DNS rebinding); the WebSocket, every request other than GET/HEAD and the
        export need an allowed Origin when one is sent, and no cross-site fetch."""
        headers = {k.decode("latin-1").lower(): v.decode("latin-1")
                   for k, v in scope.get("headers", [])}
        server = scope.get("server")
        host = headers.get("host")
        if host is not None and _host_of(host) not in self.hosts(server):
            return f"Host {host!r} is not served (only this machine's designer page)"
        guarded = scope["type"] == "websocket" or scope.get("method") not in ("GET", "HEAD") \
            or scope.get("path") == "/api/export"
        if not guarded:
            return None
        origin = headers.get("origin")
        if origin is not None and not self.allowed_origin(origin, server):
            return (f"Origin {origin!r} is not allowed (only the designer's own page; see "
                    "--allow-origin)")
        if origin is None and headers.get("sec-fetch-site") in ("cross-site", "same-site"):
            return "cross-site requests are not allowed"
        return None


class OriginGuard:
    """ASGI middleware refusing, with 403, what :meth:`Origins.refusal` refuses."""

    def __init__(self, app: ASGIApp, origins: Origins) -> None:
        self.app = app
        self.origins = origins

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        reason = self.origins.refusal(scope)
        if reason is None:
            await self.app(scope, receive, send)
            return
        log.warning("designer: refused %s %s: %s", scope["type"], scope.get("path"), reason)
        if scope["type"] == "websocket":
            await receive()  # websocket.connect
            await send({"type": "websocket.close", "code": 1008, "reason": reason[:120]})
            return
        body = dumps(error(reason)).encode()
        await send({"type": "http.response.start", "status": 403,
                    "headers": [(b"content-type", b"application/json"),
                                (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


# -- clients ------------------------------------------------------------------------------------

class RateLimitError(ProtocolError):
    """A client sent more than its rate limit allows."""


class TokenBucket:
    """``rate`` events per second on average, ``burst`` at once."""

    def __init__(self, rate: float, burst: float) -> None:
        self.rate, self.burst = rate, burst
        self.tokens = burst
        self.t = time.monotonic()

    def take(self) -> bool:
        now = time.monotonic()
        self.tokens = min(self.burst, self.tokens + (now - self.t) * self.rate)
        self.t = now
        if self.tokens >= 1.0:
            self.tokens -= 1.0
            return True
        return False


class Client:
    """One WebSocket connection: queued replies, and the latest path, state and frame."""

    def __init__(self, ws: WebSocket) -> None:
        self.ws = ws
        self.frame: str | None = None
        self.state: str | None = None
        self.path: str | None = None
        self.control: deque[str] = deque()
        self.wake = asyncio.Event()
        self.closed = False
        self.close_reason = ""
        self.drained = asyncio.Event()
        """Set while few enough replies wait (see :data:`REPLY_HIGH_WATER`)."""
        self.drained.set()
        self.messages = TokenBucket(*MESSAGE_RATE)
        self.costly = TokenBucket(*COSTLY_RATE)
        self.waiting = 0
        """This client's messages waiting behind a costly change (kept in order)."""

    def offer_frame(self, text: str) -> None:
        self.frame = text
        self.wake.set()

    def offer_state(self, state: str | None, path: str | None) -> None:
        if path is not None:
            self.path = path
        if state is not None:
            self.state = state
        self.wake.set()

    def send(self, obj: dict[str, Any]) -> None:
        """Queue a reply; a client that lets :data:`MAX_QUEUED` of them pile up is
        disconnected."""
        if self.closed:
            return
        if len(self.control) >= MAX_QUEUED:
            self.close("the client does not read its messages (queue full)")
        else:
            self.control.append(dumps(obj))
            if len(self.control) > REPLY_HIGH_WATER:
                self.drained.clear()
        self.wake.set()

    def close(self, reason: str) -> None:
        if not self.closed:
            self.closed, self.close_reason = True, reason
        self.wake.set()
        self.drained.set()

    def _take(self) -> list[str]:
        """Everything there is to send, in order: the queued replies, then the latest path,
        state and frame (taken together, so that a state arriving at every frame never
        holds the frame back)."""
        out = list(self.control)
        self.control.clear()
        for slot in ("path", "state", "frame"):
            text = getattr(self, slot)
            if text is not None:
                setattr(self, slot, None)
                out.append(str(text))
        self.drained.set()
        return out

    async def pump(self) -> None:
        """Send what there is whenever there is something; sending one batch may wait at
        most :data:`SEND_TIMEOUT`, else the client is closed. (The sends of a batch are
        awaited one after the other without a task each, so that a busy server still
        delivers every client's frame within a turn of its event loop.)"""
        try:
            while not self.closed:
                await self.wake.wait()
                self.wake.clear()
                batch = self._take()
                async with asyncio.timeout(SEND_TIMEOUT):
                    for text in batch:
                        if self.closed:
                            break
                        await self.ws.send_text(text)
        except TimeoutError:
            self.close(f"the client does not read its messages (a send waited "
                       f"{SEND_TIMEOUT:g} s)")
        except Exception:  # the connection went away
            self.close("connection lost")
            return
        with contextlib.suppress(Exception):
            await asyncio.wait_for(self.ws.close(code=1008, reason=self.close_reason[:120]),
                                   CLOSE_TIMEOUT)


@dataclass
class _Pending:
    client: Client
    msg: Message
    prepare: Callable[[], Any] | None
    key: tuple[str, ...] | None
    """Changes with the same key replace each other while waiting (the latest wins)."""


def _coalesce_key(msg: Message) -> tuple[str, ...] | None:
    """Waiting changes with the same key replace each other (the latest wins): paths, styles
    and ``set`` messages of the same parameters."""
    if msg.type in ("path", "style"):
        return (msg.type,)
    params = msg.fields.get("params")
    if msg.type == "set" and isinstance(params, dict) and "trajectories" not in params:
        return ("set", *sorted(params))
    return None


def _changes(msg: Message) -> bool:
    """Whether a message changes the session (else it is answered at once: ping, state,
    export)."""
    return msg.type not in ("ping", "state", "export")


class Hub:
    """The session, its clients, the stepping task and the worker for costly changes."""

    def __init__(self, session: Session, rate: float = DISPLAY_RATE) -> None:
        self.session = session
        self.rate = rate
        self.clients: set[Client] = set()
        self.ticks = 0
        self.spent = 0.0
        """Seconds spent applying messages since the last frame (see MESSAGE_BUDGET)."""
        self.ticked = asyncio.Event()
        self.pending: deque[_Pending] = deque()
        self.work = asyncio.Event()
        self.state_dirty = False
        self.path_dirty = False
        self.failures = 0
        """Unexpected exceptions caught (in handlers or steps) since the start."""
        self.superseded = 0
        """Costly changes replaced by a later one before they were applied."""
        self.costly_rest = COSTLY_REST
        self.connected = asyncio.Event()
        """Set while a page is connected: without one the walk pauses (see :meth:`run`)."""
        self.idle_pauses = 0
        """How many times the walk paused for want of a page."""

    def join(self, client: Client) -> None:
        self.clients.add(client)
        self.connected.set()

    def leave(self, client: Client) -> None:
        self.clients.discard(client)
        if not self.clients:
            self.connected.clear()

    # -- the stepping task -------------------------------------------------------------------
    async def run(self) -> None:
        """Step the walker at ``rate`` Hz and broadcast each frame (the model's clock is the
        wall clock times the session's time speed); a change shows in the next frame. After
        each frame the message budget starts again. Nothing raised by a step stops the
        task. While no page is connected the walk pauses (the server sleeps, its model time
        stands still) and resumes where it was when a page connects."""
        loop = asyncio.get_running_loop()
        period = 1.0 / self.rate
        last = loop.time()
        deadline = last + period
        while True:
            if not self.connected.is_set():
                self.idle_pauses += 1
                await self.connected.wait()
                last = loop.time()
                deadline = last + period
            await asyncio.sleep(max(0.0, deadline - loop.time()))
            now = loop.time()
            self.step(now - last)
            last = now
            self.ticks += 1
            self.spent = 0.0
            self.ticked.set()
            self.ticked.clear()
            deadline += period
            if deadline < loop.time():
                deadline = loop.time() + CATCH_UP * period

    def step(self, wall_dt: float) -> None:
        """One tick and its broadcasts; a failure is reported to every client, never
        raised."""
        try:
            self.session.tick(wall_dt)
        except FreewalkError as exc:  # a change undone, or the walker stopped
            self.broadcast(error(str(exc)))
            self.state_dirty = True
        except Exception as exc:  # a bug outside the step Session.tick guards
            self.failures += 1
            log.exception("designer: a step failed")
            self.session.paused = True
            self.broadcast(error(f"the walker stopped: {type(exc).__name__}: {exc}"))
            self.state_dirty = True
        try:
            self.publish()
        except Exception:
            self.failures += 1
            log.exception("designer: a frame could not be sent")

    def publish(self) -> None:
        """Offer the frame, and the state and path if they changed, to every client."""
        if not self.clients:
            return
        state = dumps(self.session.state_message()) if self.state_dirty else None
        path = dumps(self.session.path_message()) if self.path_dirty else None
        self.state_dirty = self.path_dirty = False
        text = dumps(self.session.frame())
        for c in list(self.clients):
            if state is not None or path is not None:
                c.offer_state(state, path)
            c.offer_frame(text)

    def broadcast(self, obj: dict[str, Any]) -> None:
        for c in list(self.clients):
            c.send(obj)

    def changed(self, path: bool = False) -> None:
        """After an accepted change: every client gets the new state (and the new path) with
        the next frame, which is computed now."""
        self.state_dirty = True
        self.path_dirty = self.path_dirty or path

    # -- messages ------------------------------------------------------------------------------
    def handle(self, client: Client, text: str | bytes | None) -> None:
        """Take one client message: refuse it (rate limits, malformed), queue it behind
        costly changes, or apply it now. Every message with an id is answered."""
        msg_id = None
        try:
            msg = parse_message(text)
            msg_id = msg.id
            if not client.messages.take():
                raise RateLimitError(
                    f"rate limit: at most {MESSAGE_RATE[0]:g} messages per second (burst "
                    f"{MESSAGE_RATE[1]:g}) from one page; this message was not applied")
            prepare = self.session.costly_part(msg)
            if prepare is None and not client.waiting and (
                    self.spent < MESSAGE_BUDGET or not _changes(msg)):
                self.apply(client, msg)
                return
            if prepare is not None and not client.costly.take():
                raise RateLimitError(
                    f"rate limit: at most {COSTLY_RATE[0]:g} height, table or path changes "
                    f"per second (burst {COSTLY_RATE[1]:g}); this change was not applied")
            self.enqueue(_Pending(client, msg, prepare, _coalesce_key(msg)))
        except MessageError as exc:
            client.send(error(str(exc), exc.id))
        except FreewalkError as exc:
            client.send(error(str(exc), msg_id))
        except Exception as exc:
            self.failures += 1
            log.exception("designer: a message could not be handled")
            client.send(error(f"internal error: {type(exc).__name__}: {exc}", msg_id))

    def enqueue(self, item: _Pending) -> None:
        """Queue a change behind the costly ones; a waiting costly change of the same kind
        is replaced (answered with an ``ack`` marked ``superseded``)."""
        last = self.pending[-1] if self.pending else None
        if item.key is not None and last is not None and last.key == item.key:
            self.pending.pop()
            last.client.waiting -= 1
            self.superseded += 1
            if last.msg.id is not None:
                last.client.send({"type": "ack", "id": last.msg.id, "rev": self.session.rev,
                                  "superseded": True})
        elif len(self.pending) >= MAX_PENDING:
            raise ProtocolError(f"busy: {len(self.pending)} changes are waiting to be "
                                "applied; this one was not")
        item.client.waiting += 1
        self.pending.append(item)
        self.work.set()

    def apply(self, client: Client, msg: Message, prepared: Any = None) -> None:
        """Apply one parsed message; answer the sender, broadcast changes. The time it takes
        counts against this frame's message budget."""
        t0 = time.perf_counter()
        try:
            self._apply(client, msg, prepared)
        finally:
            self.spent += time.perf_counter() - t0

    def _apply(self, client: Client, msg: Message, prepared: Any) -> None:
        session = self.session
        rev, path_rev = session.rev, session.path_rev
        try:
            reply = session.apply(msg, prepared)
        except FreewalkError as exc:
            client.send(error(str(exc), msg.id))
            return
        except Exception as exc:  # pragma: no cover - Session.apply wraps failures
            self.failures += 1
            log.exception("designer: a %s message failed", msg.type)
            client.send(error(f"{msg.type}: internal error: {type(exc).__name__}: {exc}",
                              msg.id))
            return
        if reply is not None:
            if msg.id is not None:
                reply["id"] = msg.id
            client.send(reply)
        if session.rev != rev:
            if msg.id is not None:
                # (seq: the last frame computed before the change; the next one shows it)
                client.send({"type": "ack", "id": msg.id, "rev": session.rev,
                             "seq": session.seq})
            self.changed(path=session.path_rev != path_rev)

    async def worker(self) -> None:
        """Apply queued changes in order: a costly one is prepared in a thread (the
        frames go on meanwhile), then swapped in; the worker then rests
        ``costly_rest`` (:data:`COSTLY_REST`) times as long as it worked."""
        loop = asyncio.get_running_loop()
        while True:
            await self.work.wait()
            self.work.clear()
            while self.pending:
                while self.spent >= MESSAGE_BUDGET:
                    await self.ticked.wait()  # this frame's budget is spent
                item = self.pending.popleft()
                item.client.waiting -= 1
                prepared = None
                spent = 0.0
                if item.prepare is not None:
                    t0 = loop.time()
                    try:
                        prepared = await asyncio.to_thread(item.prepare)
                    except Exception as exc:
                        prepared = None
                        if not isinstance(exc, FreewalkError):
                            log.exception("designer: preparing a %s message failed",
                                          item.msg.type)
                    spent = loop.time() - t0
                try:
                    self.apply(item.client, item.msg, prepared)
                except Exception:  # pragma: no cover - apply answers errors itself
                    self.failures += 1
                    log.exception("designer: a queued message failed")
                if spent:
                    await asyncio.sleep(self.costly_rest * spent)


# -- exports ------------------------------------------------------------------------------------

class ExportBusyError(FreewalkError):
    """Too many exports are running or waiting."""


class Exports:
    """At most :data:`MAX_EXPORTS` exports computed at once, each in a subprocess (its memory
    goes back to the system when it ends; cancelling one kills it), in a temporary folder
    removed whatever happens."""

    def __init__(self) -> None:
        self.running = asyncio.Semaphore(MAX_EXPORTS)
        self.waiting = 0
        self.folders: set[Path] = set()

    def cleanup(self) -> None:
        for folder in list(self.folders):
            shutil.rmtree(folder, ignore_errors=True)
            self.folders.discard(folder)

    def release(self, folder: Path) -> None:
        shutil.rmtree(folder, ignore_errors=True)
        self.folders.discard(folder)

    async def make(self, settings: dict[str, Any], fmt: str, seconds: float) -> Path:
        """The exported file, in a new temporary folder (removed by :meth:`release`).
        Raises :class:`ExportBusyError` when too many are waiting, a
        :class:`FreewalkError` if the export fails."""
        if self.running.locked() and self.waiting >= MAX_EXPORTS_WAITING:
            raise ExportBusyError(f"busy: {MAX_EXPORTS} exports are running and "
                                  f"{self.waiting} waiting; try again when one has finished")
        self.waiting += 1
        try:
            await self.running.acquire()
        finally:
            self.waiting -= 1
        folder = Path(tempfile.mkdtemp(prefix="freewalk-export-"))
        self.folders.add(folder)
        try:
            return await _export_subprocess(settings, fmt, seconds, folder)
        except BaseException:
            self.release(folder)
            raise
        finally:
            self.running.release()


async def _export_subprocess(settings: dict[str, Any], fmt: str, seconds: float,
                             folder: Path) -> Path:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "freewalk.designer.export_worker",
        stdin=asyncio.subprocess.PIPE, stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.PIPE)
    try:
        out, err = await proc.communicate(pickle.dumps((settings, fmt, seconds, str(folder))))
    except BaseException:
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        raise
    if proc.returncode != 0:
        lines = err.decode("utf-8", "replace").strip().splitlines()
        raise FreewalkError(f"export failed: {lines[-1] if lines else proc.returncode}")
    return Path(out.decode().strip())


# -- the application ----------------------------------------------------------------------------

async def read_body(request: Request, limit: int = MAX_MESSAGE_BYTES) -> bytes | None:
    """The request body, or None as soon as it is known to exceed ``limit`` bytes (from
    Content-Length, or while it streams in): a huge body is never read whole."""
    length = request.headers.get("content-length")
    if length is not None and length.isdigit() and int(length) > limit:
        return None
    chunks: list[bytes] = []
    size = 0
    async for chunk in request.stream():
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
    return b"".join(chunks)


async def _read_messages(ws: WebSocket, client: Client, hub: Hub) -> None:
    """Hand each message of one client to the hub until it disconnects or is closed."""
    with contextlib.suppress(WebSocketDisconnect, RuntimeError):
        while not client.closed:
            await client.drained.wait()  # backpressure: its replies are read first
            msg = await ws.receive()
            if msg["type"] == "websocket.disconnect":
                break
            text = msg.get("text")
            hub.handle(client, text if text is not None else msg.get("bytes"))
    client.close(client.close_reason or "disconnected")


def create_app(session: Session | None = None, rate: float = DISPLAY_RATE,
               allow_origins: Iterable[str] = ()) -> FastAPI:
    """The designer's application (one walker, shared by every client). ``allow_origins``:
    origins allowed besides the page's own (``--allow-origin``)."""
    hub = Hub(session or Session(), rate)
    three = find_three()
    exports = Exports()
    app = FastAPI(title="freewalk designer", lifespan=_lifespan(hub, exports), docs_url=None,
                  redoc_url=None)
    app.state.hub = hub
    app.state.exports = exports
    app.add_middleware(OriginGuard, origins=Origins(tuple(allow_origins)))
    app.mount("/static", StaticFiles(directory=static_dir()), name="static")
    if three is not None:
        app.mount("/vendor/three", StaticFiles(directory=three), name="three")
    _add_pages(app, hub, three is not None)
    _add_style(app, hub)
    _add_export(app, hub, exports)
    _add_websocket(app, hub)
    return app


def _lifespan(hub: Hub, exports: Exports
              ) -> Callable[[FastAPI], contextlib.AbstractAsyncContextManager[None]]:
    """The server's lifetime: the stepping task and the worker run while it serves; the
    exports' folders are removed when it stops."""

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        # The objects made so far (modules, numba's compiled kernels, the session) live as
        # long as the server: kept out of the collector's full passes, which otherwise scan
        # them all and hold a frame up by 120-160 ms about twice a minute under load.
        gc.freeze()
        tasks = [asyncio.create_task(hub.run()), asyncio.create_task(hub.worker())]
        try:
            yield
        finally:
            for task in tasks:
                task.cancel()
            for task in tasks:
                with contextlib.suppress(asyncio.CancelledError):
                    await task
            exports.cleanup()

    return lifespan


def _add_pages(app: FastAPI, hub: Hub, three_available: bool) -> None:
    """``/``, ``/api/state``, ``/api/take`` and ``/api/cycle``."""

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(static_dir() / "index.html", media_type="text/html",
                            headers={"Cache-Control": "no-cache"})

    @app.get("/api/state")
    async def get_state() -> dict[str, Any]:
        return {**hub.session.state(), "frame": hub.session.frame(),
                "three_available": three_available}

    install_timeline(app)  # /api/timeline: takes scrubbed, played, trimmed (timeline.py)

    @app.get("/api/take")
    async def get_take() -> Response:
        """The session so far as a take file (freewalk.walking.take): start settings and every
        accepted change at its model time; `freewalk walk --take` renders it."""
        body = dumps(hub.session.take().to_dict())
        return Response(body, media_type="application/json",
                        headers={"Content-Disposition": 'attachment; filename="take.json"'})

    @app.get("/api/cycle")
    async def get_cycle() -> dict[str, Any]:
        return hub.session.cycle()


def _add_style(app: FastAPI, hub: Hub) -> None:
    """``/api/style``: GET the current style, POST one (JSON) to load."""

    @app.get("/api/style")
    async def get_style() -> dict[str, Any]:
        return hub.session.current_style().to_dict()

    @app.post("/api/style")
    async def post_style(request: Request, motor: bool = False) -> JSONResponse:
        kind = request.headers.get("content-type", "").split(";")[0].strip().lower()
        if kind != "application/json":
            return JSONResponse(error(f"a style is sent as application/json, not "
                                      f"{kind or 'without a content type'}"), status_code=415)
        body = await read_body(request)
        if body is None:
            return JSONResponse(error(f"a style is at most {MAX_MESSAGE_BYTES} bytes"),
                                status_code=413)
        try:
            data = decode_json(body, "style")
            hub.session.apply(Message(type="style", fields={"style": data, "motor": motor}))
        except FreewalkError as exc:
            return JSONResponse(error(str(exc)), status_code=400)
        except Exception as exc:  # pragma: no cover - Session.apply wraps failures
            log.exception("designer: a posted style failed")
            return JSONResponse(error(f"style: internal error: {type(exc).__name__}"),
                                status_code=500)
        hub.changed()
        return JSONResponse(hub.session.current_style().to_dict())


def _add_export(app: FastAPI, hub: Hub, exports: Exports) -> None:
    """``/api/export?format=F&seconds=S``: the walk from the current settings, as a file."""

    @app.get("/api/export")
    async def get_export(format: str = "bvh", seconds: float = EXPORT_SECONDS_DEFAULT) -> Response:
        try:
            fmt, secs = parse_export({"format": format, "seconds": seconds})
        except ProtocolError as exc:
            return JSONResponse(error(str(exc)), status_code=400)
        settings = hub.session.export_settings()
        try:
            out = await exports.make(settings, fmt, secs)
        except asyncio.CancelledError:  # the server is stopping (Ctrl-C): nothing is left
            return JSONResponse(error("the designer stopped during the export"),
                                status_code=503)
        except ExportBusyError as exc:
            return JSONResponse(error(str(exc)), status_code=503,
                                headers={"Retry-After": str(EXPORT_RETRY_AFTER)})
        except FreewalkError as exc:
            return JSONResponse(error(str(exc)), status_code=400)
        name = f"freewalk_{settings['name']}_vr{settings['vr']:.2f}.{fmt}"
        return ExportFile(out, media_type=MEDIA_TYPES[fmt], filename=name,
                          background=BackgroundTask(exports.release, out.parent))


def _add_websocket(app: FastAPI, hub: Hub) -> None:
    """``/ws``: the protocol of :mod:`freewalk.designer.protocol`, one client per
    connection."""

    @app.websocket("/ws")
    async def ws_endpoint(ws: WebSocket) -> None:
        await ws.accept()
        client = Client(ws)
        hub.join(client)
        client.send({"type": "hello", **hub.session.state()})
        pump = asyncio.create_task(client.pump())
        reader = asyncio.create_task(_read_messages(ws, client, hub))
        try:
            # A client closed for not reading may never answer the close handshake: its
            # reader is cancelled with it.
            await asyncio.wait({pump, reader}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            hub.leave(client)
            client.close(client.close_reason or "disconnected")
            reader.cancel()
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await reader
            with contextlib.suppress(asyncio.CancelledError, Exception):
                await asyncio.wait_for(pump, 2 * CLOSE_TIMEOUT)


SEND_BUFFER = 256 * 1024
"""Kernel send buffer of each connection, bytes (inherited from the listening socket): a
client that stops reading fills it within seconds, and is then closed (:data:`SEND_TIMEOUT`),
instead of parking megabytes in an auto-tuned buffer first."""
LISTEN_BACKLOG = 128
"""Connections the listening socket queues before they are accepted."""
GRACEFUL_SHUTDOWN = 2
"""Seconds uvicorn waits for open connections when the designer stops."""
WS_MAX_FRAME = 16 * 1024 * 1024
"""Bytes of the largest WebSocket frame uvicorn reads (beyond it the connection is closed);
a message above :data:`MAX_MESSAGE_BYTES` but below this is answered by an ``error``."""
BROWSER_DELAY = 0.5
"""Seconds between printing the URL and opening the browser (the server listens by then)."""
THREAD_TIMEOUT = 10.0
"""Seconds :class:`ThreadedServer` waits for its server to start, and to stop."""


def bind(host: str = "127.0.0.1", port: int = 8000) -> socket.socket:
    """A listening TCP socket (port 0 picks a free port)."""
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, SEND_BUFFER)
    sock.bind((host, port))
    sock.listen(LISTEN_BACKLOG)
    sock.set_inheritable(True)
    return sock


def url_of(sock: socket.socket) -> str:
    host, port = sock.getsockname()[:2]
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/"


def _server(app: FastAPI) -> Any:
    import uvicorn

    config = uvicorn.Config(app, log_level="warning", lifespan="on",
                            timeout_graceful_shutdown=GRACEFUL_SHUTDOWN,
                            ws_max_size=WS_MAX_FRAME,
                            ws_ping_interval=PING_INTERVAL, ws_ping_timeout=PING_TIMEOUT,
                            ws_per_message_deflate=False)
    return uvicorn.Server(config)


def serve(host: str = "127.0.0.1", port: int = 8000, open_browser: bool = True,
          session: Session | None = None, allow_origins: Iterable[str] = (),
          sock: socket.socket | None = None) -> int:
    """Run the designer until Ctrl-C; prints the URL and opens the browser. ``sock``: a
    socket already listening (else one is bound to ``host``:``port``)."""
    sock = sock if sock is not None else bind(host, port)
    url = url_of(sock)
    app = create_app(session, allow_origins=allow_origins)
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

        threading.Timer(BROWSER_DELAY, webbrowser.open, args=(url,)).start()
    try:
        server.run(sockets=[sock])
    except (KeyboardInterrupt, asyncio.CancelledError):  # pragma: no cover - uvicorn
        pass  # handles SIGINT itself; a second Ctrl-C may land here
    finally:
        sock.close()
        app.state.exports.cleanup()
    print("freewalk designer: stopped", flush=True)
    return 0


class ThreadedServer:
    """The designer served from a background thread (tests, screenshots)::

        with ThreadedServer() as srv:
            print(srv.url)
    """

    def __init__(self, host: str = "127.0.0.1", port: int = 0,
                 session: Session | None = None, allow_origins: Iterable[str] = ()) -> None:
        self.sock = bind(host, port)
        self.url = url_of(sock=self.sock)
        self.app = create_app(session, allow_origins=allow_origins)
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
        deadline = time.monotonic() + THREAD_TIMEOUT
        while not self.server.started:
            if time.monotonic() > deadline or not self.thread.is_alive():
                raise RuntimeError("the designer server did not start")
            time.sleep(0.02)
        return self

    def __exit__(self, *exc: object) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=THREAD_TIMEOUT)
        self.sock.close()
