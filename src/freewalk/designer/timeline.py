"""The designer's timeline: a take (:mod:`freewalk.walking.take`) rendered to a clip that the
page scrubs, plays and trims.

The page cannot compute a pose itself, and the live session only steps forward in real time,
so a take shown on the timeline is rendered on the server by
:func:`~freewalk.walking.take.render_take` (the function ``freewalk walk --take`` uses), at
:data:`TIMELINE_FPS`, in a subprocess (the live walker keeps its share of the interpreter),
and sent whole to the page: scrubbing then needs no round trip (the pose of any frame is in
the page), playing is the page's own clock over the frames, and every frame is the pose the
library computes for that take at that time (positions rounded to 0.1 mm, as in the live
frames). Trim in and out points choose what the timeline's Save take and exports contain.

HTTP endpoints (docs/designer.md):

* ``POST /api/timeline`` -- a take (JSON body, ``application/json``, at most
  :data:`MAX_TAKE_BYTES`); answers newline-delimited JSON: ``{"type": "progress", "done": k,
  "frames": n}`` lines while it renders, then one ``{"type": "clip", ...}`` line
  (:func:`clip_payload`), or an ``{"type": "error", ...}`` line if the render fails. A bad take
  is refused before anything is rendered: 400 with the take's own error (the key and its
  line), 413 past the size limit, 415 without the JSON content type, 503 when busy.
* ``GET /api/timeline/take?key=K&in=A&out=B`` -- the rendered take ``K`` trimmed to
  ``[A, B]`` seconds (:func:`trim_take`), as a take file.
* ``GET /api/timeline/export?key=K&format=bvh|glb|csv&in=A&out=B`` -- the frames of
  ``[A, B]`` of the rendered clip, exactly as the timeline shows them.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import json
import pickle
import shutil
import sys
import tempfile
from collections import OrderedDict
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from fastapi import FastAPI, Query, Request
from fastapi.responses import JSONResponse, Response, StreamingResponse
from starlette.background import BackgroundTask

from freewalk.designer.protocol import EXPORT_FORMATS, ProtocolError, dumps, error, number
from freewalk.designer.responses import ExportFile
from freewalk.errors import FreewalkError
from freewalk.model.skeleton import JOINTS, SITE_NAMES
from freewalk.walking.clip import Motion, slice_pose
from freewalk.walking.take import Key, Take, parse_take, render_take, take_from_dict

TIMELINE_FPS = 60.0
"""Frames per second of a rendered take: the designer's display rate, so a take plays on the
timeline at the rate the live walk was seen."""
MAX_TAKE_BYTES = 1024 * 1024
"""Largest take body the timeline reads (a recorded session keys up to 100 changes a second:
a few minutes of dragging sliders is some hundreds of KiB)."""
MAX_TIMELINE_SECONDS = 300.0
"""Longest take the timeline renders: 18 000 frames, about 13 MB sent to the page and 160 s
of rendering on one core (9 ms a corrected frame); longer takes render with
``freewalk walk --take``."""
CACHED_CLIPS = 4
"""Rendered takes kept for the timeline's exports and trims (the latest ones)."""
MAX_RENDERS = 1
"""Renders at once: one core for the live walker, one for a render."""
MAX_RENDERS_WAITING = 2
"""Renders waiting beyond which a request is answered 503."""
POSITION_DIGITS = 4
"""Decimals of the positions sent to the page (0.1 mm, as in the live ``frame`` messages)."""
FRAME_TOLERANCE = 0.5
"""A frame belongs to a trimmed range when its time is within this fraction of a frame
period of the range."""


class TimelineError(ProtocolError):
    """A timeline request that cannot be served (its text goes back in an ``error``)."""


class TimelineBusyError(TimelineError):
    """Too many takes are being rendered or waiting."""


class UnknownClipError(TimelineError):
    """A key that names no rendered take (never rendered, or dropped from the cache)."""


# -- takes in and out ---------------------------------------------------------------------------

class TakeBodyError(TimelineError):
    """A request body that is not a take: ``status`` is the HTTP answer (413 too large,
    415 not JSON)."""

    def __init__(self, message: str, status: int) -> None:
        super().__init__(message)
        self.status = status


def parse_take_body(body: bytes | None, content_type: str) -> Take:
    """The take of a request body (None: larger than :data:`MAX_TAKE_BYTES`); raises
    :class:`TakeBodyError`, :class:`TimelineError` or the take's own
    :class:`~freewalk.errors.TakeError` (naming the key and its line)."""
    kind = content_type.split(";")[0].strip().lower()
    if kind != "application/json":
        raise TakeBodyError(f"a take is sent as application/json, not "
                            f"{kind or 'without a content type'}", 415)
    if body is None:
        raise TakeBodyError(f"a take is at most {MAX_TAKE_BYTES} bytes", 413)
    take = parse_take(body.decode("utf-8", errors="replace"), "take")
    if take.duration > MAX_TIMELINE_SECONDS:
        raise TimelineError(f"take: duration={take.duration:g} s is too long for the timeline "
                            f"(at most {MAX_TIMELINE_SECONDS:g} s; render longer takes with "
                            "freewalk walk --take)")
    return take


def query_number(name: str, text: str | None) -> float | None:
    """A number given in a query string (None when absent); raises :class:`TimelineError`."""
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise TimelineError(f"{name}={text!r} is not allowed: expected a number of "
                            "seconds") from None


TRIM_ROUNDING = 5e-7
"""Seconds a trim point may lie beyond the take's ends and be taken as the end: the page
writes its trim points with six decimals, so a take of 3.0449996 s ends at "3.045000"."""


def parse_trim(duration: float, t_in: Any, t_out: Any) -> tuple[float, float]:
    """Checked trim points ``0 <= in < out <= duration`` (seconds; None: the take's ends;
    within :data:`TRIM_ROUNDING` of an end: that end)."""
    try:
        a = 0.0 if t_in is None else number("in", t_in, 0.0, duration + TRIM_ROUNDING, "s")
        b = duration if t_out is None else number("out", t_out, 0.0, duration + TRIM_ROUNDING,
                                                  "s")
    except ProtocolError as exc:
        raise TimelineError(f"trim: {exc}") from None
    a, b = min(a, duration), min(b, duration)
    if b - a < 1.0 / TIMELINE_FPS:
        raise TimelineError(f"trim: in={a:g} s and out={b:g} s leave less than one frame "
                            f"(1/{TIMELINE_FPS:g} s); out must come after in")
    return a, b


def snap(t: float, duration: float) -> float:
    """A time on the timeline moved to the nearest frame time (a multiple of
    1 / :data:`TIMELINE_FPS`), within [0, duration]: the timeline trims between frames."""
    return min(duration, max(0.0, round(t * TIMELINE_FPS) / TIMELINE_FPS))


def trim_take(take: Take, t_in: float, t_out: float) -> Take:
    """The take from ``t_in`` to ``t_out`` seconds, starting at 0: its duration is
    ``t_out - t_in``, the keys of ``(t_in, t_out]`` move back by ``t_in``, and the keys up to
    ``t_in`` are applied at 0, in their order, so the trimmed take starts with the settings in
    force at ``t_in``. (What was still settling there -- the walk motor's and the
    personification's response --, the gait's phase and the place on the path start afresh:
    the trimmed take plays the same settings, its first frames are not the original's.)"""
    a, b = parse_trim(take.duration, t_in, t_out)
    keys = [Key(t=0.0 if k.t <= a else round(k.t - a, 9), message=k.message)
            for k in take.keys if k.t <= b]
    out = Take(duration=round(b - a, 9), start=dict(take.start), keys=tuple(keys))
    return take_from_dict(out.to_dict(), "trimmed take")


def take_key(take: Take) -> str:
    """A short name of a take's content (the cache key the page gets back)."""
    text = json.dumps(take.to_dict(), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# -- clips --------------------------------------------------------------------------------------

def frames_between(motion: Motion, t_in: float, t_out: float) -> slice:
    """The frames of ``motion`` whose times lie in ``(t_in, t_out]`` (within
    :data:`FRAME_TOLERANCE` of a frame): a take's frame ``k`` is the pose at the end of its
    ``k + 1``-th step, ``(k + 1) / fps``, so the range holds as many frames as the take
    trimmed to it renders."""
    times = np.asarray(motion.times, dtype=np.float64)
    tol = FRAME_TOLERANCE / motion.fps
    inside = np.flatnonzero((times > t_in + tol) & (times <= t_out + tol))
    if inside.size == 0:
        raise TimelineError(f"trim: no frame between {t_in:g} and {t_out:g} s")
    return slice(int(inside[0]), int(inside[-1]) + 1)


def trim_clip(motion: Motion, t_in: float, t_out: float) -> Motion:
    """The frames of ``(t_in, t_out]``, unchanged (the timeline's exports)."""
    return replace(motion, pose=slice_pose(motion.pose, frames_between(motion, t_in, t_out)))


def _flat(a: Any, digits: int) -> list[float]:
    return [float(x) for x in np.round(np.asarray(a, dtype=np.float64), digits).reshape(-1)]


def clip_payload(motion: Motion, take: Take, key: str) -> dict[str, Any]:
    """What the page needs to scrub and play a rendered take: for every frame its time, the
    21 joints and 8 support sites (flat, metres), the supports and phases of both legs and the
    walk motor's output (``vr``, ``lcr``, ``fc``, ``stance_fraction``, ``speed_m_s``,
    ``stride_m``, ``cadence_steps_min``), with the take itself and its ``key``."""
    pose = motion.pose
    height = float(motion.skeleton.height)
    g = pose.gait
    phys = g.physical(height)
    gait = {"vr": g.vr, "lcr": g.lcr, "fc": g.fc, "stance_fraction": g.stance_fraction,
            "speed_m_s": phys["speed_m_s"], "stride_m": phys["stride_m"],
            "cadence_steps_min": phys["cadence_steps_min"]}
    return {
        "type": "clip", "key": key, "fps": motion.fps, "frames": motion.frames,
        "duration": take.duration, "height": height,
        "joint_names": list(JOINTS), "site_names": list(SITE_NAMES),
        "t": _flat(motion.times, 6),
        "joints": _flat(pose.positions, POSITION_DIGITS),
        "sites": _flat(pose.sites, POSITION_DIGITS),
        "support": [int(x) for x in np.asarray(pose.support).reshape(-1)],
        "phase": _flat(pose.phase, 4),
        "gait": {k: _flat(np.broadcast_to(v, (motion.frames,)), 5) for k, v in gait.items()},
        "take": take.to_dict(),
    }


# -- rendering ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Rendered:
    take: Take
    motion: Motion


class Timeline:
    """The rendered takes (the latest :data:`CACHED_CLIPS`) and the renders, each in a
    subprocess (its memory goes back to the system when it ends; a page that goes away
    while its take renders has the render killed), at most :data:`MAX_RENDERS` at once."""

    def __init__(self) -> None:
        self.cache: OrderedDict[str, Rendered] = OrderedDict()
        self.running = asyncio.Semaphore(MAX_RENDERS)
        self.waiting = 0
        self.renders = 0
        """Renders completed since the start."""

    def get(self, key: str) -> Rendered:
        found = self.cache.get(key)
        if found is None:
            raise UnknownClipError(f"key={key!r} names no rendered take (the timeline keeps "
                                   f"the latest {CACHED_CLIPS}): load the take again")
        self.cache.move_to_end(key)
        return found

    def keep(self, key: str, rendered: Rendered) -> None:
        self.cache[key] = rendered
        self.cache.move_to_end(key)
        while len(self.cache) > CACHED_CLIPS:
            self.cache.popitem(last=False)

    def admit(self) -> None:
        """Raise :class:`TimelineBusyError` when too many renders are waiting."""
        if self.running.locked() and self.waiting >= MAX_RENDERS_WAITING:
            raise TimelineBusyError(f"busy: {MAX_RENDERS} take is rendering and "
                                    f"{self.waiting} waiting; try again when one has finished")

    async def render(self, take: Take, progress: Callable[[int, int], None]) -> Motion:
        """The take's clip at :data:`TIMELINE_FPS`, rendered in a subprocess;
        ``progress(done, frames)`` as it goes."""
        self.waiting += 1
        try:
            await self.running.acquire()
        finally:
            self.waiting -= 1
        folder = Path(tempfile.mkdtemp(prefix="freewalk-timeline-"))
        try:
            motion = await _render_subprocess(take, folder, progress)
            self.renders += 1
            return motion
        finally:
            shutil.rmtree(folder, ignore_errors=True)
            self.running.release()

    async def stream(self, take: Take) -> AsyncIterator[str]:
        """The lines of a ``POST /api/timeline`` answer: progress, then the clip."""
        key = take_key(take)
        queue: asyncio.Queue[str] = asyncio.Queue()
        if key not in self.cache:
            task = asyncio.create_task(self.render(
                take, lambda k, n: queue.put_nowait(dumps(
                    {"type": "progress", "done": k, "frames": n}) + "\n")))
            try:
                while not task.done() or not queue.empty():
                    getter = asyncio.create_task(queue.get())
                    await asyncio.wait({task, getter}, return_when=asyncio.FIRST_COMPLETED)
                    if getter.done():
                        yield getter.result()
                    else:
                        getter.cancel()
                motion = task.result()
            except FreewalkError as exc:
                yield dumps(error(str(exc))) + "\n"
                return
            finally:
                task.cancel()
            self.keep(key, Rendered(take, motion))
        rendered = self.get(key)
        payload = await asyncio.to_thread(clip_payload, rendered.motion, rendered.take, key)
        yield dumps(payload) + "\n"


async def _render_subprocess(take: Take, folder: Path,
                             progress: Callable[[int, int], None]) -> Motion:
    proc = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "freewalk.designer.timeline", str(folder),
        stdin=asyncio.subprocess.PIPE, stdout=asyncio.subprocess.PIPE,
        stderr=asyncio.subprocess.PIPE)
    try:
        assert proc.stdin is not None and proc.stdout is not None
        proc.stdin.write(json.dumps(take.to_dict()).encode())
        proc.stdin.close()
        async for line in proc.stdout:
            words = line.decode().split()
            if len(words) == 3 and words[0] == "progress":
                progress(int(words[1]), int(words[2]))
        err = await proc.stderr.read() if proc.stderr is not None else b""
        await proc.wait()
    except BaseException:
        with contextlib.suppress(ProcessLookupError):
            proc.kill()
        raise
    result = folder / RESULT_NAME
    if proc.returncode != 0 or not result.is_file():
        lines = err.decode("utf-8", "replace").strip().splitlines()
        raise FreewalkError(f"render failed: {lines[-1] if lines else proc.returncode}")
    motion: Motion = pickle.loads(result.read_bytes())  # noqa: S301 - written by our worker
    return motion


RESULT_NAME = "clip.pickle"
"""The rendered clip the worker leaves in its folder."""

def worker(folder: Path) -> int:
    """``python -m freewalk.designer.timeline FOLDER``: render the take read on stdin (JSON),
    print ``progress k n`` lines, leave the clip pickled in ``FOLDER``; exit status 2 and one
    line on stderr on failure."""
    try:
        take = take_from_dict(json.loads(sys.stdin.read()), "take")
        frames = max(1, int(round(take.duration * TIMELINE_FPS)))

        def progress(done: int, total: int) -> None:
            print(f"progress {done} {total}", flush=True)

        progress(0, frames)
        motion = render_take(take, TIMELINE_FPS, progress)
        progress(frames, frames)
    except (FreewalkError, OSError, MemoryError, ValueError) as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 2
    (folder / RESULT_NAME).write_bytes(pickle.dumps(motion))
    return 0


MEDIA_TYPES = {"bvh": "text/plain", "glb": "model/gltf-binary", "csv": "text/csv"}


def _write(motion: Motion, fmt: str, folder: Path) -> Path:
    from freewalk.io.bvh import write_bvh
    from freewalk.io.gltf import write_glb
    from freewalk.io.tables import write_csv

    writers: dict[str, Callable[[Any, Path], Path]] = {
        "bvh": write_bvh, "glb": write_glb, "csv": write_csv}
    return Path(writers[fmt](motion, folder / f"take.{fmt}"))


def _refusal(exc: FreewalkError) -> JSONResponse:
    """The HTTP answer to a refused timeline request."""
    status = exc.status if isinstance(exc, TakeBodyError) else \
        503 if isinstance(exc, TimelineBusyError) else \
        404 if isinstance(exc, UnknownClipError) else 400
    return JSONResponse(error(str(exc)), status_code=status)


async def _export_file(clip: Motion, fmt: str) -> ExportFile:
    """``clip`` written as a file of format ``fmt`` (in a thread: a few ms for a minute of
    clip), in a temporary folder removed once it is sent."""
    folder = Path(tempfile.mkdtemp(prefix="freewalk-timeline-"))
    try:
        out = await asyncio.to_thread(_write, clip, fmt, folder)
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    return ExportFile(out, media_type=MEDIA_TYPES[fmt], filename=f"take.{fmt}",
                      background=BackgroundTask(shutil.rmtree, folder, True))


def install(app: FastAPI) -> Timeline:
    """Add the timeline's endpoints (module docstring) to the designer's application."""
    from freewalk.designer.server import read_body  # (server.py imports this module)

    timeline = Timeline()
    app.state.timeline = timeline

    def trim_of(key: str, t_in: str | None, t_out: str | None
                ) -> tuple[Rendered, float, float]:
        rendered = timeline.get(key)
        a, b = parse_trim(rendered.take.duration, query_number("in", t_in),
                          query_number("out", t_out))
        return rendered, snap(a, rendered.take.duration), snap(b, rendered.take.duration)

    @app.post("/api/timeline")
    async def post_timeline(request: Request) -> Response:
        body = await read_body(request, MAX_TAKE_BYTES)
        try:
            take = parse_take_body(body, request.headers.get("content-type", ""))
            timeline.admit()
        except FreewalkError as exc:
            return _refusal(exc)
        return StreamingResponse(timeline.stream(take), media_type="application/x-ndjson")

    @app.get("/api/timeline/take")
    async def get_trimmed_take(key: str, t_in: str | None = Query(None, alias="in"),
                               t_out: str | None = Query(None, alias="out")) -> Response:
        try:
            rendered, a, b = trim_of(key, t_in, t_out)
            take = trim_take(rendered.take, a, b)
        except FreewalkError as exc:
            return _refusal(exc)
        return Response(dumps(take.to_dict()), media_type="application/json",
                        headers={"Content-Disposition": 'attachment; filename="take.json"'})

    @app.get("/api/timeline/export")
    async def get_timeline_export(key: str, format: str = "bvh",
                                  t_in: str | None = Query(None, alias="in"),
                                  t_out: str | None = Query(None, alias="out")) -> Response:
        try:
            if format not in EXPORT_FORMATS:
                raise TimelineError(f"export: format={format!r} is not allowed: expected one "
                                    f"of {list(EXPORT_FORMATS)}")
            rendered, a, b = trim_of(key, t_in, t_out)
            clip = trim_clip(rendered.motion, a, b)
        except FreewalkError as exc:
            return _refusal(exc)
        return await _export_file(clip, format)

    return timeline


if __name__ == "__main__":
    sys.exit(worker(Path(sys.argv[1])))
