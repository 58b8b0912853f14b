"""World floors for the support constraints (4.3).

Constraints 1-4 put the supports on the *virtual floor*: the plane through the path's floor
point with the path's up vector (for the built-in paths, the plane z = 0). Constraint 5
conforms the supports to a *world floor* given as a height field z = h(x, y): a function, or a
regular grid read from a file (CSV of heights with its origin and spacing, or NPZ with arrays
``x``, ``y``, ``z``), bilinearly interpolated (the paper left constraint 5 open, "under
research"; this is freewalk's answer).
"""

from __future__ import annotations

import io
import os
import struct
import zipfile
import zlib
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.errors import FloorError
from freewalk.io.jsontext import read_json

__all__ = ["FlatFloor", "Floor", "FloorError", "FunctionFloor", "GridFloor", "LevelFloor",
           "load_floor", "ramp_and_bumps"]


class Floor(ABC):
    """A floor: height z = h(x, y)."""

    @abstractmethod
    def height(self, xy: ArrayLike) -> FloatArray:
        """Height of the floor below points (..., 2 or 3), shape (...)."""


@dataclass(frozen=True)
class FlatFloor(Floor):
    """The horizontal plane z = ``z``."""

    z: float = 0.0

    def height(self, xy: ArrayLike) -> FloatArray:
        p = np.asarray(xy, dtype=np.float64)
        return np.full(p.shape[:-1], self.z)


@dataclass(frozen=True)
class LevelFloor(Floor):
    """A horizontal floor whose height differs per batch element (the virtual floor under
    each walker or frame): ``z`` has the batch shape, points carry extra trailing axes."""

    z: FloatArray

    def height(self, xy: ArrayLike) -> FloatArray:
        p = np.asarray(xy, dtype=np.float64)
        extra = p.ndim - 1 - self.z.ndim
        z = self.z.reshape(self.z.shape + (1,) * extra)
        if extra < 0:  # (NumPy's error for a batch that does not broadcast)
            return np.broadcast_to(z, p.shape[:-1]).copy()
        out = np.empty(p.shape[:-1], dtype=z.dtype)
        out[...] = z  # (the copy of the broadcast, by assignment: no broadcast's Python)
        return out


@dataclass(frozen=True)
class FunctionFloor(Floor):
    """A floor given by a vectorized function h(x, y) -> z."""

    function: Callable[[FloatArray, FloatArray], FloatArray]

    def height(self, xy: ArrayLike) -> FloatArray:
        p = np.asarray(xy, dtype=np.float64)
        z = np.asarray(self.function(p[..., 0], p[..., 1]), dtype=np.float64)
        if not np.isfinite(z).all():
            raise FloorError("floor: the height function returned NaN or infinity")
        return np.broadcast_to(z, p.shape[:-1]).copy()


@dataclass(frozen=True)
class GridFloor(Floor):
    """A regular grid of heights, bilinear in between, held at the border beyond it.

    Checked when built: x0, y0 finite within :data:`COORDINATE_LIMIT`, the spacing within
    :data:`SPACING_RANGE`, at least 2 x 2 finite heights, and no slope steeper than
    :data:`MAX_SLOPE` between neighbouring points (:class:`FloorError` otherwise)."""

    x0: float
    y0: float
    spacing: float
    z: FloatArray
    """(ny, nx) heights, metres; row j is y = y0 + j * spacing."""

    def __post_init__(self) -> None:
        for name in ("x0", "y0"):
            _coordinate(name, getattr(self, name), COORDINATE_LIMIT)
        spacing = _coordinate("spacing", self.spacing, SPACING_RANGE[1])
        if not spacing >= SPACING_RANGE[0]:
            raise FloorError(f"floor: spacing={spacing:g} is not allowed: expected a finite "
                             f"number in [{SPACING_RANGE[0]:g}, {SPACING_RANGE[1]:g}] m")
        z = _height_grid(self.z)
        object.__setattr__(self, "x0", float(self.x0))
        object.__setattr__(self, "y0", float(self.y0))
        object.__setattr__(self, "spacing", spacing)
        object.__setattr__(self, "z", z)
        _check_slope(self)

    def height(self, xy: ArrayLike) -> FloatArray:
        p = np.asarray(xy, dtype=np.float64)
        ny, nx = self.z.shape
        u = np.clip((p[..., 0] - self.x0) / self.spacing, 0.0, nx - 1.000001)
        v = np.clip((p[..., 1] - self.y0) / self.spacing, 0.0, ny - 1.000001)
        i, j = np.floor(u).astype(int), np.floor(v).astype(int)
        fu, fv = u - i, v - j
        z = self.z
        return np.asarray(
            (1 - fv) * ((1 - fu) * z[j, i] + fu * z[j, i + 1])
            + fv * ((1 - fu) * z[j + 1, i] + fu * z[j + 1, i + 1])
        )


def ramp_and_bumps(slope: float = 0.10, bump: float = 0.03, start: float = 2.0,
                   wavelength: float = 0.9) -> FunctionFloor:
    """A test floor: flat, then from x = start a ramp of ``slope`` with smooth bumps whose
    crests stand ``bump`` above it every ``wavelength`` metres (continuous everywhere).

    Its steepest slope, ``|slope| + pi bump / wavelength``, must not exceed
    :data:`MAX_SLOPE` (45 degrees)."""
    sl = _coordinate("slope", slope, MAX_SLOPE)
    bp = _coordinate("bump", bump, 1.0)
    _coordinate("start", start, COORDINATE_LIMIT)
    wl = _coordinate("wavelength", wavelength, 1e3)
    if not (bp >= 0.0 and wl >= 0.05):
        raise FloorError(f"floor: bump={bp:g} m and wavelength={wl:g} m: expected bump >= 0 "
                         "and wavelength >= 0.05 m")
    steepest = abs(sl) + np.pi * bp / wl
    if steepest > MAX_SLOPE:
        raise FloorError(f"floor: slope={sl:g} with bump={bp:g} m every {wl:g} m is "
                         f"{steepest:.3g} at its steepest: expected at most {MAX_SLOPE:g} "
                         "(45 degrees)")

    def h(x: FloatArray, y: FloatArray) -> FloatArray:
        u = np.maximum(x - start, 0.0)
        bumps = bump * 0.5 * (1 - np.cos(2 * np.pi * u / wavelength))
        return np.asarray(slope * u + bumps + 0.0 * y)

    return FunctionFloor(h)


MAX_SLOPE = 1.0
"""Steepest floor accepted: a height difference of at most one spacing between two
neighbouring grid points along x or along y (45 degrees; the bilinear surface in between is
then no steeper along either axis). A walker's feet cannot follow anything steeper, and the
correction would report residuals of metres."""
COORDINATE_LIMIT = 1e6
"""Largest |x0|, |y0| and |z| of a floor, metres."""
SPACING_RANGE = (1e-3, 1e3)
"""Allowed grid spacing, metres."""
MAX_GRID = 4096 * 4096
"""Most heights a grid may hold."""


def _coordinate(name: str, value: object, limit: float) -> float:
    """A finite number (not a bool or a string) with ``|value| <= limit``."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.integer
                                                             | np.floating):
        raise FloorError(f"floor: {name}={value!r} is not a number")
    v = float(value)
    if not (np.isfinite(v) and abs(v) <= limit):
        raise FloorError(f"floor: {name}={v:g} is not allowed: expected a finite number in "
                         f"[{-limit:g}, {limit:g}]")
    return v


def _height_grid(raw: object) -> FloatArray:
    """The (ny, nx) heights of a grid: at least 2 x 2 finite numbers within the limits."""
    try:
        arr = np.asarray(raw)
    except (TypeError, ValueError) as exc:
        raise FloorError("floor: z must be a rectangular grid of numbers (rows of equal "
                         "length)") from exc
    if arr.dtype.kind not in "iuf":
        raise FloorError(f"floor: z must hold numbers, not {arr.dtype.name} values")
    z = np.asarray(arr, dtype=np.float64)
    if z.ndim != 2 or z.shape[0] < 2 or z.shape[1] < 2:
        raise FloorError(f"floor: the grid needs at least 2 x 2 heights, got {z.shape}")
    if z.size > MAX_GRID:
        raise FloorError(f"floor: the grid has {z.size} heights (at most {MAX_GRID})")
    if not np.isfinite(z).all():
        j, i = np.argwhere(~np.isfinite(z))[0]
        raise FloorError(f"floor: the grid has a hole (NaN or inf) at row {j}, column {i}")
    if (np.abs(z) > COORDINATE_LIMIT).any():
        raise FloorError(f"floor: heights must be within +-{COORDINATE_LIMIT:g} m")
    return z


def _check_slope(grid: GridFloor) -> None:
    """Refuse a grid steeper than :data:`MAX_SLOPE` between neighbouring points."""
    for axis, label in ((1, "x"), (0, "y")):
        step = np.abs(np.diff(grid.z, axis=axis)) / grid.spacing
        if (step > MAX_SLOPE).any():
            j, i = np.unravel_index(int(np.argmax(step)), step.shape)
            raise FloorError(
                f"floor: slope {float(step[j, i]):.3g} along {label} at row {j}, column {i} "
                f"is too steep: expected at most {MAX_SLOPE:g} (45 degrees) between "
                "neighbouring grid points")


def load_floor(path: str | Path) -> GridFloor:
    """A height field file: ``.npz`` with ``x`` (nx,), ``y`` (ny,), ``z`` (ny, nx) on a
    regular grid of equal spacing, or ``.json`` {"x0", "y0", "spacing", "z": [[...], ...]}."""
    if not isinstance(path, str | os.PathLike):
        raise FloorError(f"floor={path!r}: expected the name of a .npz or .json file")
    p = Path(path)
    name = f"floor={str(path)!r}"
    if not p.is_file():
        raise FloorError(f"{name}: no such file")
    suffix = p.suffix.lower()
    if suffix not in (".npz", ".json"):
        raise FloorError(f"{name}: expected a .npz or .json height field")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise FloorError(f"{name}: cannot be read ({exc.strerror})") from exc
    try:
        return _npz_floor(data) if suffix == ".npz" else _json_floor(data, name)
    except FloorError as exc:
        raise FloorError(f"{name}: {str(exc).removeprefix('floor: ')}") from exc


def _npz_floor(data: bytes) -> GridFloor:
    """Arrays x (nx,), y (ny,), z (ny, nx) of numbers, on one regular spacing."""
    try:
        archive = np.load(io.BytesIO(data), allow_pickle=False)
        if not isinstance(archive, np.lib.npyio.NpzFile):
            raise FloorError("not an NPZ archive (a single .npy array?); expected arrays x, "
                             "y and z")
        with archive as d:
            if not {"x", "y", "z"} <= set(d.files):
                raise FloorError("needs arrays x, y and z")
            x, y, z = (d[k] for k in ("x", "y", "z"))
    except FloorError:
        raise
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError, zlib.error,
            struct.error, NotImplementedError, RuntimeError, MemoryError) as exc:
        raise FloorError(f"not a readable NPZ archive of numeric arrays x, y and z "
                         f"({type(exc).__name__}: {str(exc)[:80]})") from exc
    for key, arr in (("x", x), ("y", y)):
        if arr.dtype.kind not in "iuf" or arr.ndim != 1:
            raise FloorError(f"{key} must be a 1-D array of numbers, got {arr.dtype.name} "
                             f"{arr.shape}")
    grid = _height_grid(z)
    xs, ys = x.astype(np.float64), y.astype(np.float64)
    if grid.shape != (ys.size, xs.size):
        raise FloorError("z must have shape (len(y), len(x))")
    if not (np.isfinite(xs).all() and np.isfinite(ys).all()):
        raise FloorError("x and y must be finite")
    dx, dy = np.diff(xs), np.diff(ys)
    if not (np.allclose(dx, dx[0]) and np.allclose(dy, dx[0])):
        raise FloorError("x and y must be one regular spacing")
    return GridFloor(float(xs[0]), float(ys[0]), float(dx[0]), grid)


def _json_floor(data: bytes, name: str) -> GridFloor:
    """An object {"x0", "y0", "spacing", "z": [[...], ...]}."""
    d = read_json(data, name, FloorError)
    if not isinstance(d, dict):
        raise FloorError("expected a JSON object with x0, y0, spacing and z")
    missing = [k for k in ("x0", "y0", "spacing", "z") if k not in d]
    if missing:
        raise FloorError(f"expected x0, y0, spacing and z; missing {missing}")
    unknown = sorted(set(d) - {"x0", "y0", "spacing", "z"})
    if unknown:
        raise FloorError(f"unknown key(s) {unknown}: expected x0, y0, spacing and z")
    z = d["z"]
    if not (isinstance(z, list) and all(isinstance(row, list) for row in z) and all(
            isinstance(v, int | float) and not isinstance(v, bool) for row in z for v in row)):
        raise FloorError("z must be a list of rows of numbers")
    return GridFloor(d["x0"], d["y0"], d["spacing"], _height_grid(z))
