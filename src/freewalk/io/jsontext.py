"""JSON text from outside (files, WebSocket messages, HTTP bodies), read with limits.

Python's :func:`json.loads` accepts ``NaN`` and ``Infinity``, turns ``1e999`` into infinity,
parses integers of thousands of digits (which then overflow ``float``) and recurses once per
level of nesting (30,000 nested brackets raise ``RecursionError``). :func:`read_json` refuses
all of these with the caller's own :class:`~freewalk.errors.FreewalkError` subclass, naming
where the text came from, before any value reaches the model.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path
from typing import Any

from freewalk.errors import FreewalkError

MAX_DEPTH = 64
"""Deepest accepted nesting of arrays and objects (a style or a table needs 4)."""
MAX_INT_DIGITS = 40
"""Longest accepted integer literal, digits (a 64-bit seed has 20)."""

_STRINGS = re.compile(r'"(?:[^"\\]|\\.)*"', re.DOTALL)


def nesting_depth(text: str) -> int:
    """The deepest nesting of ``[`` and ``{`` in JSON text, strings not counted (a linear
    scan, without recursion)."""
    depth = deepest = 0
    for ch in _STRINGS.sub('""', text):
        if ch in "[{":
            depth += 1
            if depth > deepest:
                deepest = depth
        elif ch in "]}":
            depth -= 1
    return deepest


def read_json(text: str | bytes, origin: str, error: type[FreewalkError] = FreewalkError,
              max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON ``text`` from ``origin`` (a file name, "message", ...).

    Raises ``error`` (a :class:`FreewalkError` subclass) if the text is not UTF-8, not JSON,
    nested deeper than ``max_depth``, holds an integer of more than :data:`MAX_INT_DIGITS`
    digits, or a number that is not finite (``NaN``, ``Infinity``, ``1e999``)."""
    if isinstance(text, bytes | bytearray):
        try:
            text = bytes(text).decode("utf-8")
        except UnicodeDecodeError as exc:
            raise error(f"{origin}: not UTF-8 text (byte {exc.start}); expected JSON") from exc
    depth = nesting_depth(text)
    if depth > max_depth:
        raise error(f"{origin}: JSON nested {depth} levels deep (at most {max_depth})")

    def parse_int(token: str) -> int:
        digits = len(token.lstrip("-"))
        if digits > MAX_INT_DIGITS:
            raise error(f"{origin}: an integer of {digits} digits (at most {MAX_INT_DIGITS})")
        return int(token)

    def parse_float(token: str) -> float:
        x = float(token)
        if not math.isfinite(x):
            raise error(f"{origin}: the number {token[:40]} is too large for a float")
        return x

    def parse_constant(token: str) -> float:
        raise error(f"{origin}: {token} is not a JSON number (only finite numbers are "
                    "accepted)")

    try:
        return json.loads(text, parse_int=parse_int, parse_float=parse_float,
                          parse_constant=parse_constant)
    except json.JSONDecodeError as exc:
        raise error(f"{origin}: not valid JSON ({exc})") from exc
    except RecursionError as exc:  # pragma: no cover - the depth check comes first
        raise error(f"{origin}: JSON nested too deeply") from exc


def read_json_file(spec: str | os.PathLike[str], param: str, known: str,
                   error: type[FreewalkError] = FreewalkError) -> tuple[Any, str]:
    """The JSON file ``spec`` named by parameter ``param`` (read with :func:`read_json`),
    and its name. ``known`` says what else the parameter could have named (the shipped
    ones), for the message when there is no such file."""
    path = Path(spec)
    if not path.is_file():
        raise error(f"{param}={str(spec)!r}: not {known} nor an existing JSON file")
    origin = str(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"{param}={origin!r}: cannot be read ({exc.strerror})") from exc
    return read_json(data, origin, error), origin
