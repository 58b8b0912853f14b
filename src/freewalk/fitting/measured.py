"""Measured normative gait data (Schwartz et al. 2008), shipped in ``freewalk/data``.

Five self-selected speed groups of typically developing children, joint angles over the cycle
in clinical conventions, and spatio-temporal means; see ``freewalk/data/README.md`` for the
source, licence (CC BY-SA 4.0) and conventions. The dimensionless speed v^ converts to the
model's relative velocity as VR = v^ sqrt(g / L) with L = Tj = LEG_FRACTION H = 0.53 H (Hof's
scaling)."""

from __future__ import annotations

import csv
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from io import StringIO
from pathlib import Path

import numpy as np

from freewalk.checks import FloatArray
from freewalk.errors import TableError
from freewalk.model.motor import LEG_FRACTION

GRAVITY = 9.81
"""Acceleration of gravity g, m/s^2 (Hof's dimensionless speed v^ = v / sqrt(g L))."""
SPEED_GROUPS = ("very_slow", "slow", "free", "fast", "very_fast")
"""Schwartz 2008's speed groups, slowest first."""
REFERENCE_HEIGHT = 1.75
"""The adult the data are scaled to for comparisons (m)."""
NOISE_DEG = 3.0
"""Differences from the mean curves below this are noise, degrees (the data's README,
src/freewalk/data/README.md)."""

CURVES_COLUMNS = ("speed_group", "angle", "cycle", "mean_deg", "sd_deg")
"""Columns of a curves CSV (docs/formats.md)."""
CURVES_COLUMNS_TEXT = ", ".join(CURVES_COLUMNS)
MIN_SAMPLES = 5
"""Fewest cycle values of a measured curve (docs/formats.md; the fit asks for more)."""


@dataclass(frozen=True)
class GaitCurves:
    """Mean and SD curves of one speed group: ``angles[name] = (mean, sd)`` over ``cycle``."""

    group: str
    cycle: FloatArray
    angles: dict[str, tuple[FloatArray, FloatArray]]


Rows = dict[str, dict[str, list[tuple[float, float, float]]]]
"""group -> angle -> (cycle, mean, sd) rows as read."""


def parse_curves(text: str, origin: str = "curves") -> dict[str, GaitCurves]:
    """Parse a curves CSV (:data:`CURVES_COLUMNS`) into groups.

    Raises :class:`~freewalk.errors.TableError` naming the line of the first malformed row."""
    rows = csv.DictReader(StringIO(text))
    need = set(CURVES_COLUMNS)
    if rows.fieldnames is None or not need <= set(rows.fieldnames):
        raise TableError(f"{origin}: expected columns {sorted(need)}, got {rows.fieldnames}")
    raw: Rows = {}
    for line, r in enumerate(rows, start=2):
        try:
            c, m, s = float(r["cycle"]), float(r["mean_deg"]), float(r["sd_deg"])
        except (TypeError, ValueError) as exc:
            raise TableError(f"{origin} line {line}: non-numeric cycle/mean_deg/sd_deg") from exc
        if not (np.isfinite([c, m, s]).all() and 0.0 <= c <= 1.0 and s >= 0.0):
            raise TableError(
                f"{origin} line {line}: cycle must be in [0, 1], mean finite, sd >= 0 "
                f"(got cycle={c:g}, mean={m:g}, sd={s:g})"
            )
        raw.setdefault(r["speed_group"], {}).setdefault(r["angle"], []).append((c, m, s))
    if not raw:
        raise TableError(f"{origin}: no data rows")
    return {group: _group(origin, group, angles) for group, angles in raw.items()}


def _group(origin: str, group: str, angles: Mapping[str, list[tuple[float, float, float]]]
           ) -> GaitCurves:
    """One group's curves, every angle sorted by cycle on one grid."""
    cycle: FloatArray | None = None
    out: dict[str, tuple[FloatArray, FloatArray]] = {}
    for name, vals in angles.items():
        arr = np.array(sorted(vals))
        if len(arr) < MIN_SAMPLES or (np.diff(arr[:, 0]) <= 0).any():
            raise TableError(
                f"{origin}: {group}/{name} needs at least {MIN_SAMPLES} distinct, increasing "
                "cycle values"
            )
        if cycle is None:
            cycle = arr[:, 0]
        elif arr.shape[0] != cycle.shape[0] or not np.allclose(arr[:, 0], cycle):
            raise TableError(f"{origin}: {group}/{name} is sampled on another cycle grid")
        out[name] = (arr[:, 1], arr[:, 2])
    assert cycle is not None  # a group holds at least one angle
    return GaitCurves(group=group, cycle=cycle, angles=out)


MAX_CURVES_BYTES = 64 * 2**20
"""Largest curves CSV read, bytes (the shipped Schwartz 2008 file is 0.2 MB)."""


def read_curves_file(path: str | Path) -> dict[str, GaitCurves]:
    """Read a curves CSV file (format in docs/formats.md; the layout of the shipped
    Schwartz 2008 kinematics).

    Raises :class:`TableError` naming the file for a missing, unreadable, oversized, binary
    or non-UTF-8 file, for text the CSV reader cannot split (a field over its limit), and
    for every malformed row (:func:`parse_curves`)."""
    p = Path(path)
    name = f"curves={str(path)!r}"
    expected = f"expected a CSV text file with columns {CURVES_COLUMNS_TEXT}"
    if not p.is_file():
        raise TableError(f"{name}: no such file")
    try:
        size = p.stat().st_size
        if size > MAX_CURVES_BYTES:
            raise TableError(f"{name}: {size} bytes, more than {MAX_CURVES_BYTES} ({expected})")
        data = p.read_bytes()
    except OSError as exc:
        raise TableError(f"{name}: cannot be read ({exc.strerror or exc})") from exc
    if b"\0" in data:
        raise TableError(f"{name}: a binary file (NUL bytes); {expected}")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise TableError(f"{name}: not UTF-8 text (byte {exc.start}); {expected}") from exc
    try:
        return parse_curves(text, str(p))
    except csv.Error as exc:
        raise TableError(f"{name}: not a CSV file ({exc}); {expected}") from exc


def _data(name: str) -> str:
    return resources.files("freewalk").joinpath(f"data/{name}").read_text()


@cache
def schwartz_curves() -> dict[str, GaitCurves]:
    """The shipped Schwartz 2008 kinematics, by speed group."""
    return parse_curves(_data("schwartz2008_kinematics.csv"), "schwartz2008_kinematics.csv")


@cache
def schwartz_spatiotemporal() -> dict[str, dict[str, float]]:
    """``quantity -> {group: mean}`` from the shipped spatio-temporal table."""
    out: dict[str, dict[str, float]] = {}
    for r in csv.DictReader(StringIO(_data("schwartz2008_spatiotemporal.csv"))):
        out.setdefault(r["quantity"], {})[r["speed_group"]] = float(r["mean"])
    return out


def group_vr(height: float = REFERENCE_HEIGHT) -> dict[str, float]:
    """The model's VR of each speed group for a body of ``height``: v^ sqrt(g / L)."""
    leg = LEG_FRACTION * height
    speeds = schwartz_spatiotemporal()["speed_dimensionless"]
    return {g: speeds[g] * float(np.sqrt(GRAVITY / leg)) for g in SPEED_GROUPS}


def nearest_group(vr: float, height: float = REFERENCE_HEIGHT) -> str:
    """The speed group whose VR is closest to ``vr``."""
    vrs = group_vr(height)
    return min(vrs, key=lambda g: abs(vrs[g] - vr))
