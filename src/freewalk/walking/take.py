"""Takes: a walk keyed over time, recorded in the designer or written by hand, rendered to a
clip (issue 13).

A take holds the settings a session starts from (height, VR, table, style, seed, constraint,
response) and a list of *keys*: at model time ``t`` (seconds), a designer message (the
protocol of :mod:`freewalk.designer.protocol`: ``set`` of any parameter -- walk motor entry
points with their priorities (4.1), height, table, constraint, every personification alpha,
beta and noise (4.2) --, ``style``, ``path``, ``restart``). Between keys a parameter varies as
the Walker's response makes it (its first-order filter, ``response`` seconds; a style blends
by the personification's response). Rendering replays the keys in a headless designer session
stepped at a fixed rate, so a take walks as the designer walked it.

File (JSON, schema ``freewalk.take/1``)::

    {"schema": "freewalk.take/1", "duration": 12.0,
     "start": {"height": 1.75, "vr": 1.0, "model": "calibrated", "style": "neutral",
               "seed": 0, "constraint": 3, "response": 0.3},
     "keys": [{"t": 2.0, "message": {"type": "set", "params": {"vr": 1.8}}},
              {"t": 6.5, "message": {"type": "style", "name": "tired"}}]}

A key with an unknown message or parameter, a time out of [0, duration] or before the
previous key's, or another schema version is refused with a :class:`~freewalk.errors.TakeError`
naming the key and its line in the file.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from freewalk.errors import FreewalkError, TakeError
from freewalk.io.jsontext import read_json, read_json_file
from freewalk.model.personify import style_from_dict
from freewalk.walking.clip import Motion, motion_of
from freewalk.walking.records import Pose

if TYPE_CHECKING:
    from freewalk.walking.crowd import Walker

SCHEMA = "freewalk.take/1"
KEYED_TYPES = ("set", "style", "path", "restart")
"""The messages a take keys (pausing is not part of a walk in model time)."""
START_FIELDS: dict[str, type | tuple[type, ...]] = {
    "height": float, "vr": float, "model": str, "style": (str, dict), "seed": int,
    "constraint": int, "response": float}
"""The settings a take starts from, and their types."""
MAX_DURATION = 3600.0
"""Longest take, seconds."""


@dataclass(frozen=True)
class Key:
    """A designer message applied at model time ``t`` (seconds)."""

    t: float
    message: dict[str, Any]


@dataclass(frozen=True)
class Take:
    """A walk keyed over time (see the module docstring)."""

    duration: float
    start: dict[str, Any] = field(default_factory=dict)
    keys: tuple[Key, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "duration": self.duration, "start": dict(self.start),
                "keys": [{"t": k.t, "message": k.message} for k in self.keys]}

    def drive(self, walker: Walker | None = None) -> TakePlayer:
        """A :class:`TakePlayer` that plays this take on ``walker`` (an existing one, from
        its time now) or on a walker built from the take's start settings."""
        return TakePlayer(self, walker)

    def render(self, fps: float = 60.0) -> Motion:
        """The take as a clip (:func:`render_take`)."""
        return render_take(self, fps)


def _key_lines(text: str) -> list[int]:
    """The line of each key's ``"t"`` in the file, in order (for the error messages)."""
    return [text.count("\n", 0, m.start()) + 1 for m in re.finditer(r'"t"\s*:', text)]


def take_from_dict(data: Any, origin: str = "take", text: str = "") -> Take:
    """Check a decoded take and build it; raises :class:`TakeError` naming the first bad
    field (and, for a key, its index and line when ``text`` is the file's)."""
    from freewalk.designer.protocol import parse_message

    if not isinstance(data, dict):
        raise TakeError(f"{origin}: a take is a JSON object, got {type(data).__name__}")
    if data.get("schema") != SCHEMA:
        raise TakeError(f"{origin}: schema={data.get('schema')!r} is not known; this version "
                        f"reads {SCHEMA!r}")
    unknown = set(data) - {"schema", "duration", "start", "keys"}
    if unknown:
        raise TakeError(f"{origin}: unknown field(s) {sorted(unknown)}")
    duration = data.get("duration")
    if isinstance(duration, bool) or not isinstance(duration, int | float) or not (
            0.0 < duration <= MAX_DURATION):
        raise TakeError(f"{origin}: duration={duration!r} must be a number of seconds in "
                        f"(0, {MAX_DURATION:g}]")
    start = data.get("start", {})
    if not isinstance(start, dict) or set(start) - set(START_FIELDS):
        raise TakeError(f"{origin}: start must be an object with fields among "
                        f"{sorted(START_FIELDS)}")
    for name, kind in START_FIELDS.items():
        if name in start and (isinstance(start[name], bool) or not isinstance(
                start[name], int | float if kind is float else kind)):
            kinds = kind if isinstance(kind, tuple) else (kind,)
            what = " or ".join(k.__name__ for k in kinds)
            raise TakeError(f"{origin}: start.{name}={start[name]!r} must be a {what}")
    if isinstance(start.get("style"), dict):
        try:
            style_from_dict(start["style"], f"{origin}: start.style")
        except FreewalkError as exc:
            raise TakeError(str(exc)) from exc
    raw = data.get("keys", [])
    if not isinstance(raw, list):
        raise TakeError(f"{origin}: keys must be a list")
    lines = _key_lines(text)
    keys: list[Key] = []
    for i, k in enumerate(raw):
        where = f"{origin}: key {i}" + (f" (line {lines[i]})" if i < len(lines) else "")
        if not isinstance(k, dict) or set(k) != {"t", "message"}:
            raise TakeError(f"{where}: a key is an object with \"t\" and \"message\"")
        t = k["t"]
        if isinstance(t, bool) or not isinstance(t, int | float) or not 0.0 <= t <= duration:
            raise TakeError(f"{where}: t={t!r} must be a time in [0, {duration:g}] s")
        if keys and t < keys[-1].t:
            raise TakeError(f"{where}: t={t:g} comes before the previous key's "
                            f"{keys[-1].t:g}: keys are in time order")
        msg = k["message"]
        if not isinstance(msg, dict) or msg.get("type") not in KEYED_TYPES:
            raise TakeError(f"{where}: message must be an object of type "
                            f"{list(KEYED_TYPES)}")
        try:
            _check_message(parse_message(json.dumps(msg)))
        except FreewalkError as exc:
            raise TakeError(f"{where}: {exc}") from exc
        keys.append(Key(t=float(t), message=msg))
    return Take(duration=float(duration), start=dict(start), keys=tuple(keys))


def _check_message(msg: Any) -> None:
    """The designer's own checks of a keyed message's fields (parameters, ranges, names)."""
    from freewalk.designer.protocol import parse_path, parse_set, parse_style

    check = {"set": parse_set, "path": parse_path, "style": parse_style}.get(msg.type)
    if check is not None:
        check(msg.fields)


def load_take(spec: str | os.PathLike[str]) -> Take:
    """Read a take file (JSON, with the limits of :func:`freewalk.io.jsontext.read_json`)."""
    data, origin = read_json_file(spec, "take", "a take file (JSON)", TakeError)
    return take_from_dict(data, origin, Path(spec).read_text(encoding="utf-8", errors="replace"))


def parse_take(text: str, origin: str = "take") -> Take:
    """A take from its JSON text."""
    return take_from_dict(read_json(text, origin, TakeError), origin, text)


MAX_STEP = 0.1
"""Longest step of a :class:`TakePlayer`, seconds (a designer session steps at most this)."""
MATCHED_START = ("height", "model", "seed")
"""Start settings a walker driven by a take must already have (a walker of another height
or table is a new walker; the seed is its noise's)."""


class TakePlayer:
    """A take applied to a walker: each :meth:`step` first applies the keys that are due, as
    the designer applies a message before its next frame (a key at ``t`` before the first
    step ending after ``t - dt / 2``), then steps the walker; between keys a value follows
    the Walker's response (the walk motor's first-order filter, 4.1, and the
    personification's, 4.2), so a style key blends into the next.

    With ``walker=None`` the walker is built from the take's start settings, which is what
    :func:`render_take` plays. With a walker (one walker of a
    :class:`~freewalk.walking.crowd.Walker`, say a game character already walking), the
    take's times count from the walker's time now; the start settings the take gives for
    ``vr``, ``style``, ``constraint`` and ``response`` are applied to it first, where they
    differ from the walker's (a style without its motor settings, as a ``style`` key), and
    ``height``, ``model`` and ``seed``, when the take gives them, must be the walker's own
    (:class:`~freewalk.errors.TakeError` otherwise). A ``height`` or ``model`` key
    rebuilds the walker where it is, as the designer does: :attr:`walker` is the one being
    driven; and a walker at the end of a finite open path starts it again (the designer's
    ``loop``, which a ``set`` key of ``loop`` turns off)."""

    def __init__(self, take: Take, walker: Walker | None = None) -> None:
        from freewalk.designer.session import Session

        self.take = take
        start = dict(take.start)
        if isinstance(start.get("style"), dict):
            start["style"] = style_from_dict(start["style"], "take: start.style")
        if walker is None:
            self.session = Session(**start)
        else:
            self.session = Session(walker=walker)
            self._start_on(start)
        self.t0 = float(self.session.walker.state.time)
        """The walker's time when the take started."""
        self._pending = list(take.keys)

    def _start_on(self, start: dict[str, Any]) -> None:
        """Bring the given walker to the take's start settings (see the class)."""
        from freewalk.walking.options import as_style

        session = self.session
        own = {"height": session.height, "model": session.model_name, "seed": session.seed}
        for name in MATCHED_START:
            if name in start and start[name] != own[name]:
                raise TakeError(f"take: start.{name}={start[name]!r} is not the walker's "
                                f"({own[name]!r}); build the walker with the take's {name}")
        w = session.walker
        params: dict[str, Any] = {}
        if "vr" in start and (w.state.driven != "vr" or start["vr"] != float(
                np.asarray(w.state.target.vr).reshape(-1)[0])):
            params["vr"] = start["vr"]
        if "constraint" in start and start["constraint"] != w.options.constraint:
            params["constraint"] = start["constraint"]
        if "response" in start and start["response"] != w.response:
            params["response"] = start["response"]
        messages: list[dict[str, Any]] = [{"type": "set", "params": params}] if params else []
        if "style" in start:
            style = as_style(start["style"])
            if style.to_dict() != w.style.to_dict():
                messages.append({"type": "style", "style": style.to_dict()})
        for msg in messages:
            self._apply(msg, "start")

    @property
    def walker(self) -> Walker:
        """The walker being driven."""
        return self.session.walker

    @property
    def time(self) -> float:
        """The take's time: seconds since the take started on the walker."""
        return float(self.session.walker.state.time) - self.t0

    @property
    def done(self) -> bool:
        """Whether the take's duration has been played."""
        return self.time >= self.take.duration - 1e-9

    def _apply(self, message: dict[str, Any], where: str) -> None:
        from freewalk.designer.protocol import parse_message

        try:
            self.session.apply(parse_message(json.dumps(message)))
        except FreewalkError as exc:
            raise TakeError(f"take: the {where} was refused: {exc}") from exc

    def step(self, dt: float) -> Pose:
        """Apply the keys due, then step the walker by ``dt`` seconds (in (0, 0.1]); the
        walker's pose after the step. Past the take's duration the walker walks on with
        the last settings."""
        from freewalk.checks import check_range

        check_range("dt", dt, 0.0, MAX_STEP, low_open=True, unit="s")
        now = self.time
        while self._pending and self._pending[0].t <= now + 0.5 * dt:
            key = self._pending.pop(0)
            self._apply(key.message, f"key at t={key.t:g} s")
        return self.session.tick(dt)


def render_take(take: Take, fps: float = 60.0,
                progress: Callable[[int, int], None] | None = None) -> Motion:
    """The take walked in a headless designer session stepped at ``fps``
    (:class:`TakePlayer` on a walker built from the take's start): each key is applied
    before the first frame at or after its time, as the designer applies a message before
    its next frame. Any key the session refuses (a change the walker cannot walk) raises a
    :class:`TakeError` naming it."""
    from freewalk.checks import check_range

    check_range("fps", fps, 10.0, 1000.0, unit="Hz")  # (a session step is at most 0.1 s)
    player = TakePlayer(take)
    frames = max(1, int(round(take.duration * fps)))
    poses = []
    for k in range(frames):
        poses.append(player.step(1.0 / fps))
        if progress is not None and (k + 1) % 256 == 0:
            progress(k + 1, frames)
    return motion_of(poses, float(player.session.walker.model.heights[0]), fps)


STYLE_SCHEDULE = re.compile(r"^\s*[-+0-9.]+\s*:")
"""A ``--style`` value that is a schedule (``t0:name0,t1:name1,...``) rather than a style."""
PERSONIFICATION_KINDS = ("alpha", "beta", "noise_amplitude", "noise_smoothing")
"""What ``--set TRAJECTORY.KIND=...`` may key (4.2)."""


def is_style_schedule(spec: str) -> bool:
    """Whether a ``--style`` value keys styles over time (``0:neutral,4:tired``)."""
    return bool(STYLE_SCHEDULE.match(spec))


def parse_style_schedule(spec: str, option: str = "--style") -> list[tuple[float, str]]:
    """``t0:name0,t1:name1,...`` (seconds:shipped style) in time order."""
    out: list[tuple[float, str]] = []
    for part in spec.split(","):
        t_text, sep, name = part.partition(":")
        try:
            t = float(t_text)
        except ValueError:
            t = math.nan
        if not sep or not math.isfinite(t) or t < 0.0 or not name.strip():
            raise TakeError(f"{option}={spec!r}: expected t0:style0,t1:style1,... (seconds "
                            f"from 0, a shipped style each); {part!r} is not one")
        if out and t < out[-1][0]:
            raise TakeError(f"{option}={spec!r}: the times must not decrease ({t:g} after "
                            f"{out[-1][0]:g})")
        out.append((t, name.strip()))
    return out


def _set_params(name: str, value: float, option: str) -> dict[str, Any]:
    """The ``set`` message's parameters that put ``name`` (a designer parameter such as
    ``vr`` or ``height``, or ``TRAJECTORY.KIND``) at ``value``."""
    from freewalk.designer.protocol import MOTOR_PARAMS, NUMBER_PARAMS

    if "." in name:
        trajectory, _, kind = name.partition(".")
        if kind not in PERSONIFICATION_KINDS:
            raise TakeError(f"{option} {name}: the part after the dot is one of "
                            f"{list(PERSONIFICATION_KINDS)}")
        if kind.startswith("noise_"):
            return {"trajectories": {trajectory: {"noise": {kind[len("noise_"):]: value}}}}
        return {"trajectories": {trajectory: {kind: value}}}
    if name not in NUMBER_PARAMS or name in ("time_scale",):
        keyable = sorted(set(NUMBER_PARAMS) - {"time_scale"} | set(MOTOR_PARAMS))
        raise TakeError(f"{option} {name}: not a parameter that can be keyed; keyable: "
                        f"{keyable} or TRAJECTORY.KIND with KIND in "
                        f"{list(PERSONIFICATION_KINDS)}")
    return {name: value}


def take_from_schedules(duration: float, start: dict[str, Any],
                        settings: list[tuple[str, list[tuple[float, float]]]],
                        styles: list[tuple[float, str]], first: list[dict[str, Any]],
                        option: str = "--set") -> Take:
    """A take from command-line schedules: ``settings`` (name, [(t, value), ...]) keyed at
    their points, ``styles`` [(t, name)] keyed as style messages (a style blends into the
    next over the personification's response), ``first`` messages keyed at t = 0 (the path,
    the supports); points after ``duration`` are dropped (a schedule holds its last value).
    Between keys a value follows the Walker's response (the walk motor's
    first-order filter, the personification's), not a straight line. Checked as a take file
    is (:func:`take_from_dict`): a bad name or value is a :class:`TakeError` naming it."""
    keys: list[tuple[float, int, dict[str, Any]]] = []
    order = 0
    for msg in first:
        keys.append((0.0, order, msg))
        order += 1
    for t, name in styles:
        keys.append((t, order, {"type": "style", "name": name}))
        order += 1
    for name, points in settings:
        for t, value in points:
            keys.append((t, order, {"type": "set", "params": _set_params(name, value, option)}))
            order += 1
    keys.sort(key=lambda k: (k[0], k[1]))
    data = {"schema": SCHEMA, "duration": duration, "start": start,
            "keys": [{"t": t, "message": m} for t, _, m in keys if t <= duration]}
    return take_from_dict(data, option)
