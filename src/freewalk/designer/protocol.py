"""The designer's WebSocket protocol (``/ws``): JSON text messages, one object each.

Client to server (every message may carry an ``"id"``, echoed in the reply or error):

* ``{"type": "set", "params": {...}}`` -- change any live setting (:data:`NUMBER_PARAMS`,
  ``model``, ``constraint``, ``supports``, ``loop``, ``public_path`` and ``trajectories``, the
  personification in the format of a style file). A message is applied entirely or not at all.
* ``{"type": "path", "points": [[x, y], ...], "tension": c, "closed": b}`` -- a cardinal
  spline through the points, or ``{"type": "path", "preset": "line" | "circle:R"}``.
* ``{"type": "style", "style": {...}}`` (a style object, as in ``--style`` files) or
  ``{"type": "style", "name": "tired"}`` (a shipped style); ``"motor": true`` applies the
  style's speed too (by default only its personification).
* ``{"type": "pause"}``, ``{"type": "resume"}``, ``{"type": "restart"}`` (back to the start of
  the path), ``{"type": "state"}`` (ask for the state), ``{"type": "ping"}``,
  ``{"type": "export", "format": "bvh" | "glb" | "csv", "seconds": S}`` (answered with the
  URL of the file).

Server to client: ``hello`` (on connecting, with the state), ``frame`` (at the display rate),
``state`` (after every accepted change, to every client), ``pong``, ``export`` and ``error``.
A malformed, unknown or oversized message (more than :data:`MAX_MESSAGE_BYTES`) is answered by
an ``error``; the connection and the walker keep running. See docs/designer.md.

This module only parses and checks the messages' form (types, names, finite numbers in range);
:mod:`freewalk.designer.session` applies them, where the model's own checks apply too.
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection
from dataclasses import dataclass, field, replace
from typing import Any

from freewalk.checks import HEIGHT_RANGE
from freewalk.errors import FreewalkError
from freewalk.io.jsontext import read_json
from freewalk.model.motor import FC_MAX, LCR_MAX, VR_MAX
from freewalk.model.personify import BUILTIN_STYLES, Style, load_style, style_from_dict
from freewalk.model.trajectories import ALL_TRAJECTORIES, BUILTIN_TABLES
from freewalk.walking.supports import SUPPORT_MODES

PROTOCOL_VERSION = 1
"""Sent with the state (``hello``); incremented when a message changes meaning."""
MAX_MESSAGE_BYTES = 64 * 1024
"""Largest accepted client message (UTF-8 bytes); larger ones are answered by an error."""

MAX_PATH_POINTS = 256
"""Most control points of a spline ``path`` message (a hand-drawn path needs tens)."""
PATH_EXTENT = 1e4
"""Largest |x| or |y| of a path's control point, metres (10 km)."""
CIRCLE_RADIUS = (0.5, 1000.0)
"""Radii of a ``circle:R`` preset, metres: from the tightest turn a walker follows to 1 km."""
MAX_TENSION = 0.95
"""Largest cardinal tension of a spline (1 would make straight lines with corners)."""
EXPORT_FORMATS = ("bvh", "glb", "csv")
EXPORT_SECONDS = (0.1, 120.0)
"""Shortest and longest export, seconds (a designer's export is a sample, not a dataset)."""
EXPORT_SECONDS_DEFAULT = 10.0
"""Seconds of an export that does not say."""
CONSTRAINTS = (0, 5)
"""The support constraints (4.3), 0 (none) to 5 (a height field)."""
SUPPORTS = SUPPORT_MODES
MAX_SPEED = 15.0
"""Fastest ``speed`` accepted, m/s: beyond any body's VR limit (the walker's own check
then names it)."""
MAX_DC = 1.0e6
"""Longest cycle duration accepted, seconds (a walk almost frozen)."""
TIME_SCALES = (0.0, 4.0)
"""The designer's time speed: from frozen to four times real time."""
MAX_RESPONSE = 5.0
"""Longest time constant of the walk motor's response to a new setting, seconds."""

NUMBER_PARAMS: dict[str, tuple[float, float, str]] = {
    "vr": (0.0, VR_MAX, "Tj/s"),
    "speed": (0.0, MAX_SPEED, "m/s"),
    "lcr": (0.0, LCR_MAX, "Tj"),
    "fc": (0.0, FC_MAX, "Hz"),
    "dc": (1.0 / FC_MAX, MAX_DC, "s"),
    "height": (*HEIGHT_RANGE, "m"),
    "time_scale": (*TIME_SCALES, ""),
    "response": (0.0, MAX_RESPONSE, "s"),
}
"""Numeric ``set`` parameters and their ranges (ends included)."""

OTHER_PARAMS = ("model", "constraint", "supports", "loop", "public_path", "trajectories")
MOTOR_PARAMS = ("vr", "speed", "lcr", "fc", "dc")

MESSAGE_TYPES = ("set", "path", "style", "pause", "resume", "restart", "undo", "redo",
                 "state", "ping", "export")


class ProtocolError(FreewalkError):
    """A client message that cannot be accepted; the text goes back in an ``error``."""


class MessageError(ProtocolError):
    """A JSON object that is not a known message; ``id`` is its id, for the reply."""

    def __init__(self, message: str, id: Any = None) -> None:
        super().__init__(message)
        self.id = id


@dataclass(frozen=True)
class Message:
    """A parsed client message: its type, its fields (without ``type``/``id``) and id."""

    type: str
    fields: dict[str, Any]
    id: Any = None


@dataclass(frozen=True)
class SetRequest:
    """The checked parameters of a ``set`` message (None: not given)."""

    numbers: dict[str, float] = field(default_factory=dict)
    model: str | None = None
    constraint: int | None = None
    supports: str | None = None
    loop: bool | None = None
    public_path: bool | None = None
    trajectories: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class PathRequest:
    """A checked ``path`` message: a preset or spline control points."""

    kind: str
    """``line``, ``circle`` or ``spline``."""
    radius: float = 0.0
    points: tuple[tuple[float, float], ...] = ()
    tension: float = 0.0
    closed: bool = False


def decode_json(text: str | bytes, origin: str = "message") -> Any:
    """JSON from a client, read with the limits of :func:`freewalk.io.jsontext.read_json`
    (no NaN or infinity, at most 64 levels of nesting and 40-digit integers); raises
    :class:`ProtocolError`."""
    return read_json(text, origin, error=ProtocolError)


def parse_message(text: str | bytes | None) -> Message:
    """Decode one client message; raises :class:`ProtocolError` on anything malformed."""
    if text is None:
        raise ProtocolError("empty message")
    if isinstance(text, bytes):
        raise ProtocolError("binary messages are not accepted: send JSON text")
    size = len(text.encode("utf-8", errors="replace"))
    if size > MAX_MESSAGE_BYTES:
        raise ProtocolError(
            f"message of {size} bytes is too large (at most {MAX_MESSAGE_BYTES} bytes)"
        )
    data = decode_json(text)
    if not isinstance(data, dict):
        raise ProtocolError("a message is a JSON object with a \"type\"")
    kind = data.get("type")
    if not isinstance(kind, str):
        raise MessageError("a message needs a string \"type\"; "
                           f"known types: {', '.join(MESSAGE_TYPES)}", data.get("id"))
    if kind not in MESSAGE_TYPES:
        raise MessageError(f"unknown message type {kind!r}; known types: "
                           f"{', '.join(MESSAGE_TYPES)}", data.get("id"))
    fields = {k: v for k, v in data.items() if k not in ("type", "id")}
    return Message(type=kind, fields=fields, id=data.get("id"))


def number(name: str, value: Any, low: float, high: float, unit: str = "") -> float:
    """``value`` as a float after checking it is a finite JSON number in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ProtocolError(f"{name}={value!r} is not allowed: expected a number")
    x = float(value)
    if not math.isfinite(x) or not low <= x <= high:
        u = f" {unit}" if unit else ""
        raise ProtocolError(
            f"{name}={x:g} is not allowed: expected a finite number in [{low:g}, {high:g}]{u}"
        )
    return x


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ProtocolError(f"{name}={value!r} is not allowed: expected true or false")
    return value


def _only(where: str, fields: dict[str, Any], allowed: tuple[str, ...]) -> None:
    extra = sorted(set(fields) - set(allowed))
    if extra:
        raise ProtocolError(f"{where}: unknown field(s) {extra}; allowed: {list(allowed)}")


def parse_set(fields: dict[str, Any]) -> SetRequest:
    """Check a ``set`` message's ``params``."""
    _only("set", fields, ("params",))
    params = fields.get("params")
    if not isinstance(params, dict) or not params:
        raise ProtocolError("set: \"params\" must be a non-empty object")
    unknown = sorted(set(params) - set(NUMBER_PARAMS) - set(OTHER_PARAMS))
    if unknown:
        raise ProtocolError(f"set: unknown parameter(s) {unknown}; known: "
                            f"{sorted([*NUMBER_PARAMS, *OTHER_PARAMS])}")
    return SetRequest(
        numbers=_numbers(params),
        model=_choice("model", params.get("model"), BUILTIN_TABLES),
        constraint=_constraint(params["constraint"]) if "constraint" in params else None,
        supports=_choice("supports", params.get("supports"), SUPPORTS),
        loop=_flag("loop", params["loop"]) if "loop" in params else None,
        public_path=_flag("public_path", params["public_path"])
        if "public_path" in params else None,
        trajectories=_trajectories(params.get("trajectories", {})),
    )


def _numbers(params: dict[str, Any]) -> dict[str, float]:
    """The numeric parameters, each in its range, and the walk motor's entries given
    together only as the paper allows (4.1: VR alone, or LcR with fc)."""
    numbers = {k: number(k, params[k], *NUMBER_PARAMS[k]) for k in NUMBER_PARAMS if k in params}
    motor = {k for k in MOTOR_PARAMS if k in numbers}
    if len(motor & {"vr", "speed"}) == 2:
        raise ProtocolError("set: give vr or speed, not both")
    if motor & {"vr", "speed"} and motor & {"lcr", "fc", "dc"}:
        raise ProtocolError("set: give vr (or speed), or lcr and/or fc (or dc), not both (4.1)")
    if {"fc", "dc"} <= motor:
        raise ProtocolError("set: give fc or dc, not both")
    return numbers


def _choice(name: str, value: Any, allowed: Collection[str]) -> str | None:
    if value is not None and value not in allowed:
        raise ProtocolError(f"{name}={value!r} is not allowed: expected one of {list(allowed)}")
    return None if value is None else str(value)


def _constraint(c: Any) -> int:
    if isinstance(c, bool) or not isinstance(c, int) or not (
        CONSTRAINTS[0] <= c <= CONSTRAINTS[1]
    ):
        raise ProtocolError(f"constraint={c!r} is not allowed: expected an integer in "
                            f"[{CONSTRAINTS[0]}, {CONSTRAINTS[1]}] (0 = none)")
    return c


def _trajectories(trajectories: Any) -> dict[str, dict[str, Any]]:
    """The form of a ``set``'s personification (the values are checked where the style is
    built, as those of a style file)."""
    if not isinstance(trajectories, dict):
        raise ProtocolError("set: trajectories must be an object {name: {alpha, beta, noise}}")
    bad = sorted(set(trajectories) - set(ALL_TRAJECTORIES))
    if bad:
        raise ProtocolError(f"set: unknown trajectory name(s) {bad}; known: "
                            f"{list(ALL_TRAJECTORIES)}")
    for name, entry in trajectories.items():
        if not isinstance(entry, dict) or not entry:
            raise ProtocolError(f"set: trajectories.{name} must be a non-empty object with "
                                "alpha, beta and/or noise")
        _only(f"set: trajectories.{name}", entry, ("alpha", "beta", "noise"))
        noise = entry.get("noise")
        if noise is not None:
            if not isinstance(noise, dict):
                raise ProtocolError(f"set: trajectories.{name}.noise must be an object "
                                    "{amplitude, smoothing}")
            _only(f"set: trajectories.{name}.noise", noise, ("amplitude", "smoothing"))
    return trajectories


def parse_path(fields: dict[str, Any]) -> PathRequest:
    """Check a ``path`` message."""
    _only("path", fields, ("points", "preset", "tension", "closed"))
    if ("points" in fields) == ("preset" in fields):
        raise ProtocolError("path: give either \"points\" [[x, y], ...] or \"preset\" "
                            "(\"line\" or \"circle:R\")")
    if "preset" in fields:
        preset = fields["preset"]
        if preset == "line":
            return PathRequest(kind="line")
        if isinstance(preset, str) and preset.startswith("circle:"):
            try:
                radius = float(preset.split(":", 1)[1])
            except ValueError:
                radius = math.nan
            return PathRequest(kind="circle",
                               radius=number("circle radius", radius, *CIRCLE_RADIUS, "m"))
        raise ProtocolError(f"path: preset={preset!r} is not allowed: expected \"line\" or "
                            "\"circle:R\" (R in metres)")
    pts = fields["points"]
    if not isinstance(pts, list) or not 2 <= len(pts) <= MAX_PATH_POINTS:
        raise ProtocolError(f"path: points must be a list of 2 to {MAX_PATH_POINTS} [x, y] pairs")
    out: list[tuple[float, float]] = []
    for i, p in enumerate(pts):
        if not isinstance(p, list) or len(p) != 2:
            raise ProtocolError(f"path: point {i} must be [x, y], got {p!r}")
        out.append((number(f"point {i} x", p[0], -PATH_EXTENT, PATH_EXTENT, "m"),
                    number(f"point {i} y", p[1], -PATH_EXTENT, PATH_EXTENT, "m")))
    tension = number("tension", fields.get("tension", 0.0), 0.0, MAX_TENSION)
    closed = _flag("closed", fields.get("closed", False))
    return PathRequest(kind="spline", points=tuple(out), tension=tension, closed=closed)


def parse_style(fields: dict[str, Any]) -> Style:
    """Check a ``style`` message: a shipped style by ``name``, or a ``style`` object (the
    ``--style`` format); its motor settings (a speed) are kept only with ``"motor": true``
    (choosing a style changes how the figure walks, not how fast, unless asked)."""
    if ("name" in fields) == ("style" in fields) or set(fields) - {"name", "style", "motor"}:
        raise ProtocolError("style: give either \"name\" (one of "
                            f"{list(BUILTIN_STYLES)}) or \"style\" (a style object), "
                            "and optionally \"motor\": true to apply its speed too")
    with_motor = fields.get("motor", False)
    if not isinstance(with_motor, bool):
        raise ProtocolError(f"style: motor={with_motor!r} must be true or false")
    if "name" in fields:
        name = fields["name"]
        if name not in BUILTIN_STYLES:
            raise ProtocolError(f"style: name={name!r} is not a shipped style; known: "
                                f"{list(BUILTIN_STYLES)}")
        style = load_style(str(name))
    else:
        style = style_from_dict(fields["style"], "style")
    return style if with_motor else replace(style, motor={})


def parse_export(fields: dict[str, Any]) -> tuple[str, float]:
    """Check an export request (WebSocket message or query): (format, seconds)."""
    _only("export", fields, ("format", "seconds"))
    fmt = fields.get("format", "bvh")
    if fmt not in EXPORT_FORMATS:
        raise ProtocolError(f"export: format={fmt!r} is not allowed: expected one of "
                            f"{list(EXPORT_FORMATS)}")
    seconds = number("seconds", fields.get("seconds", EXPORT_SECONDS_DEFAULT), *EXPORT_SECONDS,
                     "s")
    return str(fmt), seconds


def error(message: str, id: Any = None) -> dict[str, Any]:
    """An ``error`` message for the client."""
    out: dict[str, Any] = {"type": "error", "message": message}
    if id is not None:
        out["id"] = id
    return out


def dumps(obj: Any) -> str:
    """Compact JSON; NaN and infinity are never sent (they are not JSON)."""
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)
