"""Paths from text: the command line's ``--path`` and the CSV and JSON path files.

:func:`parse_path` turns ``line``, ``circle:RADIUS`` or the name of a ``.csv`` / ``.json``
file of control points into a :class:`~freewalk.paths.Path`; a file gives a
:class:`~freewalk.paths.SplinePath` (the cardinal spline of paper 5.1 D). A malformed spec
or file raises :class:`~freewalk.errors.PathError` naming the file, the line or the key at
fault, before any walk starts.
"""

from __future__ import annotations

import pathlib
from typing import Any

import numpy as np
from numpy.typing import NDArray

from freewalk.errors import PathError
from freewalk.io.jsontext import read_json
from freewalk.paths.cardinal import DEFAULT_ALPHA, DEFAULT_TENSION
from freewalk.paths.geometry import Path
from freewalk.paths.sampling import DEFAULT_TOLERANCE
from freewalk.paths.spline import SplinePath

FloatArray = NDArray[np.float64]

_JSON_KEYS = ("points", "tension", "up", "closed", "tolerance", "alpha")
"""The keys a JSON path object may hold; only ``points`` is required."""

_JSON_NUMBERS = (
    ("tension", DEFAULT_TENSION),
    ("tolerance", DEFAULT_TOLERANCE),
    ("alpha", DEFAULT_ALPHA),
)
"""The JSON object's numeric keys and their defaults, those of :class:`SplinePath`."""


def parse_path(spec: str) -> Path:
    """Build a path from the command line's ``--path`` argument.

    Parameters
    ----------
    spec : str
        ``line`` (:meth:`Path.line`); ``circle:RADIUS`` (:meth:`Path.circle`, metres); or the
        name of a file: a ``.csv`` with one control point per row, ``x,y`` or ``x,y,z``
        (an optional header line first; blank lines and lines starting with ``#`` are
        skipped), or a ``.json`` holding either a list of ``[x, y]`` / ``[x, y, z]`` points
        or an object ``{"points": [...], "tension": t, "up": [[ux, uy, uz], ...],
        "closed": bool, "tolerance": metres, "alpha": a}`` where only ``points`` is
        required. Files give a :class:`SplinePath` (see there for the defaults).

    Raises
    ------
    PathError
        For an unknown spec, a missing or malformed file, or malformed points.
    """
    if not isinstance(spec, str):
        raise PathError(f"path spec {spec!r}: expected 'line', 'circle:RADIUS' or a file name")
    text = spec.strip()
    low = text.lower()
    if low == "line":
        return Path.line()
    if low == "circle" or low.startswith("circle:"):
        return _circle(spec, text.partition(":")[2].strip())
    if low.endswith((".csv", ".json")):
        return _path_file(text)
    raise PathError(
        f"unknown path spec {spec!r}: expected 'line', 'circle:RADIUS', or a "
        ".csv or .json file of control points"
    )


def _circle(spec: str, radius: str) -> Path:
    """The circle of ``circle:RADIUS``; ``radius`` is the text after the colon."""
    if not radius:
        raise PathError(f"path spec {spec!r} has no radius: expected circle:RADIUS (metres, > 0)")
    try:
        value = float(radius)
    except ValueError as exc:
        raise PathError(
            f"circle radius {radius!r} is not a number: expected circle:RADIUS (metres, > 0)"
        ) from exc
    return Path.circle(value)


def _path_file(text: str) -> SplinePath:
    """The spline of a ``.csv`` or ``.json`` file; errors name the file."""
    file = pathlib.Path(text)
    if not file.is_file():
        raise PathError(f"path file {text!r} does not exist")
    try:
        content = file.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise PathError(f"path file {text!r} cannot be read: {exc}") from exc
    try:
        if text.lower().endswith(".csv"):
            return Path.from_points(_csv_points(content))
        return _json_path(content)
    except PathError as exc:
        raise PathError(f"path file {text!r}: {exc}") from exc


def _csv_points(content: str) -> list[list[float]]:
    """Control points of a CSV path file: rows ``x,y`` or ``x,y,z``, all of one width.

    Blank lines and lines starting with ``#`` are skipped; the first other line may be a
    header (it is skipped when it is not a row of numbers).
    """
    rows: list[list[float]] = []
    seen_first = False
    for lineno, line in enumerate(content.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = [f.strip() for f in stripped.split(",")]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not seen_first:  # the header line
                seen_first = True
                continue
            raise PathError(f"line {lineno} is not a row of numbers: {stripped!r}") from None
        seen_first = True
        if len(values) not in (2, 3):
            raise PathError(f"line {lineno} has {len(values)} values: expected x,y or x,y,z")
        if rows and len(values) != len(rows[0]):
            raise PathError(
                f"line {lineno} has {len(values)} values but the rows before it have {len(rows[0])}"
            )
        rows.append(values)
    if not rows:
        raise PathError("no control points (expected rows x,y or x,y,z)")
    return rows


def _json_path(content: str) -> SplinePath:
    """The spline of a JSON path file: a list of points, or an object of ``_JSON_KEYS``."""
    data: Any = read_json(content, "path JSON", PathError)
    if isinstance(data, list):
        return Path.from_points(_json_array(data, "points"))
    if not isinstance(data, dict):
        raise PathError("expected a list of points or an object with a 'points' key")
    unknown = sorted(set(data) - set(_JSON_KEYS))
    if unknown:
        raise PathError(
            f"unknown key(s) {', '.join(map(repr, unknown))}: expected "
            f"{', '.join(map(repr, _JSON_KEYS))}"
        )
    if "points" not in data:
        raise PathError("the object has no 'points' key")
    closed = data.get("closed", False)
    if not isinstance(closed, bool):
        raise PathError(f"'closed' must be true or false, not {closed!r}")
    numbers: dict[str, float] = {}
    for key, default in _JSON_NUMBERS:
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise PathError(f"{key!r} must be a number, not {value!r}")
        numbers[key] = float(value)
    up = data.get("up")
    return Path.from_points(
        _json_array(data["points"], "points"),
        tension=numbers["tension"],
        up=None if up is None else _json_array(up, "up"),
        closed=closed,
        tolerance=numbers["tolerance"],
        alpha=numbers["alpha"],
    )


def _json_array(value: Any, name: str) -> FloatArray:
    """A JSON list of rows of numbers as an array; for ``up`` also one bare 3-vector."""

    def numeric(v: Any) -> bool:
        return not isinstance(v, bool) and isinstance(v, int | float)

    if not isinstance(value, list):
        raise PathError(f"{name!r} must be a list, not {type(value).__name__}")
    if name == "up" and value and all(numeric(v) for v in value):
        return np.asarray(value, dtype=np.float64)  # one up vector for every point
    for i, row in enumerate(value):
        if not (isinstance(row, list) and all(numeric(v) for v in row)):
            raise PathError(f"{name} entry {i} is not a list of numbers: {row!r}")
    try:
        return np.asarray(value, dtype=np.float64)
    except ValueError as exc:
        raise PathError(f"{name!r} rows have different lengths") from exc
