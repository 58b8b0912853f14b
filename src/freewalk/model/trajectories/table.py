"""Control-point tables (Appendix B): the leg, thorax and arm curves as data.

A table gives, for a list of VR knots, the coordinates (t%, angle) of every control point of
every curve at each knot; between knots the coordinates are linear in VR. The paper's
formulas are linear in VR inside each of its ranges A, B and C, so knots at the range limits
reproduce them exactly, and any table is continuous in VR by construction.

A point's time may instead be tied to the support fraction: ``"t": {"stance": offset}`` puts
it at Ds% + offset (the paper's ankle point at RDs).

This module is the one place that knows the JSON format: :func:`table_from_dict` reads and
validates it, :func:`table_to_dict` and :func:`table_json` write it (a table written then
read is the same table). JSON layout::

    {"name": ..., "vr_knots": [0, ..., VR_MAX],
     "temporal": {"ds_slope": a, "ds_offset": b},        # Ds = a Dc + b (3.3)
     "spatial": {"lcr_coef": c, "lcr_exponent": e},      # optional, LcR = c VR^e (3.2)
     "clinical": {"pelvis_tilt_offset_deg": ...},        # anatomical pelvis frame, see docs
     "shoulder_flexion": {"offset_deg": ..., "amplitude_per_vr": ...},
     "body_scale": {"pelvis_tilt": [...per knot...], ...},   # optional, Appendix A amplitudes
     "curves": {"hip_flexion": [{"t": [...], "y": [...]}, ...], ...}}

Without ``spatial`` the paper's law LcR = 1.346 sqrt(VR) holds; docs/formats.md lists every
key with its range and default.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.errors import TableError
from freewalk.io.jsontext import read_json, read_json_file
from freewalk.model.motor import PAPER_LAWS, VR_MAX, MotorLaws

CURVES = (
    "hip_flexion",
    "knee_flexion",
    "ankle_flexion",
    "toe_flexion",
    "thorax_torsion",
    "elbow_flexion",
)
"""Curves every table must hold (degrees)."""

BODY_TRAJECTORIES = (
    "vertical",
    "lateral",
    "forward",
    "pelvis_tilt",
    "pelvis_list",
    "pelvis_torsion",
)
"""Appendix A trajectories whose amplitudes a table may scale with ``body_scale``."""

BUILTIN_TABLES = ("calibrated", "boulic1990")


@dataclass(frozen=True)
class Curve:
    """One periodic curve: control point times and values at each VR knot.

    ``t`` and ``y`` have shape (points, knots); ``stance`` (points,) holds NaN for a fixed
    time and the offset from Ds% for a point tied to the support fraction."""

    t: FloatArray
    y: FloatArray
    stance: FloatArray


@dataclass(frozen=True)
class ControlTable:
    """A complete, validated control-point table."""

    name: str
    vr_knots: FloatArray
    curves: dict[str, Curve]
    laws: MotorLaws
    """The walk motor's spatial (3.2) and temporal (3.3) laws of this table."""
    pelvis_tilt_offset: float
    shoulder_offset: float
    shoulder_amplitude_per_vr: float
    body_scale: dict[str, FloatArray] = field(default_factory=dict)
    description: str = ""

    def knot_weights(self, vr: FloatArray) -> tuple[IntArray, FloatArray]:
        """Index i of the knot interval holding each VR and the weight w of knot i+1."""
        k = self.vr_knots
        i = np.clip(np.searchsorted(k, vr, side="right") - 1, 0, len(k) - 2).astype(np.intp)
        w = np.clip((vr - k[i]) / (k[i + 1] - k[i]), 0.0, 1.0)
        return i, w

    def at_knots(self, values: FloatArray, i: IntArray, w: FloatArray) -> FloatArray:
        """Interpolate per-knot ``values`` (knots,) or (points, knots) to the batch:
        result (batch...) or (points, batch...)."""
        a = np.take(values, i, axis=-1)  # np.take is several times faster than fancy indexing
        b = np.take(values, i + 1, axis=-1)
        return np.asarray(a + (b - a) * w)

    def points(
        self, name: str, i: IntArray, w: FloatArray, stance: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Control points of curve ``name`` for a batch: times and values (points, batch...)."""
        c = self.curves[name]
        t = self.at_knots(c.t, i, w)
        tied = np.flatnonzero(~np.isnan(c.stance))
        for j in tied:
            t[j] = stance + c.stance[j]
        return t, self.at_knots(c.y, i, w)

    def scale(self, name: str, i: IntArray, w: FloatArray) -> FloatArray | float:
        """Amplitude scale of an Appendix A trajectory (1 where the table sets none)."""
        s = self.body_scale.get(name)
        return 1.0 if s is None else self.at_knots(s, i, w)


# --------------------------------------------------------------------------------------------
# Allowed values and defaults (docs/formats.md)

ANGLE_RANGE = (-360.0, 360.0)
"""Allowed control-point angles, degrees."""
TIME_RANGE = (-1.0, 2.0)
"""Allowed control-point times t%, cycles (a curve spans at most one cycle within it)."""
STANCE_OFFSET_RANGE = (-0.5, 0.5)
"""Allowed offsets of a point tied to the support fraction, t% = Ds% + offset, cycles."""
MAX_KNOTS = 1000
"""Most VR knots a table may have."""
MAX_KNOT_VR = 1e3
"""Largest VR a knot may have, Tj/s (knots past :data:`VR_MAX` only hold the curves' trend)."""
BODY_SCALE_RANGE = (0.0, 10.0)
"""Allowed amplitude scales of the Appendix A trajectories (``body_scale``)."""

DS_SLOPE_RANGE = (0.5, 1.0)
DS_OFFSET_RANGE = (-1.0, 1.0)
"""Allowed temporal laws Ds% = a + b fc (3.3): a = ds_slope, b = ds_offset, per cycle."""
LCR_COEF_RANGE = (0.5, 3.0)
LCR_EXPONENT_RANGE = (0.2, 0.8)
"""Allowed spatial laws LcR = c VR^e: c and e (e < 1 keeps fc = VR^(1-e) / c increasing)."""

PELVIS_TILT_OFFSET_DEG = 10.0
"""Default clinical pelvis tilt offset P, degrees: the anatomical (ASIS-PSIS) pelvis frame's
anterior tilt at rest (docs/conventions.md), the ``boulic1990`` value."""
PELVIS_TILT_OFFSET_RANGE = (-45.0, 45.0)
"""Allowed P, degrees."""

SHOULDER_OFFSET_DEG = 3.0
SHOULDER_AMPLITUDE_PER_VR = 9.88
"""Default shoulder flexion offset - as/2 - as cos(2 pi t%), as = 9.88 VR degrees and the
offset 3 degrees (3.5, the paper's arm swing; :func:`freewalk.model.trajectories.body.
shoulder_flexion`)."""
SHOULDER_OFFSET_RANGE = (-90.0, 90.0)
SHOULDER_AMPLITUDE_RANGE = (0.0, 60.0)
"""Allowed shoulder offset, degrees, and amplitude per VR, degrees per Tj/s."""

ORDER_SAMPLES = 301
"""VRs over [0, last knot] at which the points' cycle order is checked."""
ORDER_TOLERANCE = 1e-9
"""Slack, cycles, of the order and one-period checks (rounding of the written times)."""


# --------------------------------------------------------------------------------------------
# Reading


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _floats(where: str, value: Any, n: int, low: float, high: float) -> FloatArray:
    if not isinstance(value, list) or not all(_is_number(x) for x in value):
        raise TableError(f"{where}: expected a list of {n} numbers, got {_short(value)}")
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (n,):
        raise TableError(f"{where}: expected {n} numbers (one per VR knot), got shape {arr.shape}")
    bad = ~np.isfinite(arr) | (arr < low) | (arr > high)
    if bad.any():
        raise TableError(f"{where}: values must be finite numbers in [{low:g}, {high:g}], got "
                         f"{float(arr[bad][0]):g}")
    return arr


def _number(where: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TableError(f"{where}: expected a number in [{low:g}, {high:g}], got {value!r}")
    x = float(value)
    if not (np.isfinite(x) and low <= x <= high):
        raise TableError(f"{where}={x:g} is outside the allowed range [{low:g}, {high:g}]")
    return x


def _object(data: dict[str, Any], key: str, default: dict[str, Any], origin: str
            ) -> dict[str, Any]:
    value = data.get(key, default)
    if not isinstance(value, dict):
        raise TableError(f"{origin}: {key} must be an object")
    return value


def table_from_dict(data: Any, origin: str = "table") -> ControlTable:
    """Validate a decoded JSON table and build a :class:`ControlTable`.

    Raises :class:`~freewalk.errors.TableError` naming the first malformed field."""
    if not isinstance(data, dict):
        raise TableError(f"{origin}: a table is a JSON object, got {type(data).__name__}")
    for key in ("vr_knots", "curves"):
        if key not in data:
            raise TableError(f"{origin}: missing key {key!r}")
    knots = _knots(data["vr_knots"], origin)
    laws = _laws(data, origin)
    clinical = _object(data, "clinical", {}, origin)
    shoulder = _object(data, "shoulder_flexion", {"offset_deg": SHOULDER_OFFSET_DEG,
                                                  "amplitude_per_vr": SHOULDER_AMPLITUDE_PER_VR},
                       origin)
    return ControlTable(
        name=str(data.get("name", origin)),
        description=str(data.get("description", "")),
        vr_knots=knots,
        curves=_curves(data["curves"], knots, laws, origin),
        laws=laws,
        pelvis_tilt_offset=_number(
            f"{origin}: clinical.pelvis_tilt_offset_deg",
            clinical.get("pelvis_tilt_offset_deg", PELVIS_TILT_OFFSET_DEG),
            *PELVIS_TILT_OFFSET_RANGE),
        shoulder_offset=_number(
            f"{origin}: shoulder_flexion.offset_deg", shoulder.get("offset_deg"),
            *SHOULDER_OFFSET_RANGE),
        shoulder_amplitude_per_vr=_number(
            f"{origin}: shoulder_flexion.amplitude_per_vr",
            shoulder.get("amplitude_per_vr"), *SHOULDER_AMPLITUDE_RANGE),
        body_scale=_body_scale(_object(data, "body_scale", {}, origin), knots.size, origin),
    )


def _knots(raw: Any, origin: str) -> FloatArray:
    """The VR knots: 2 to :data:`MAX_KNOTS` numbers from 0 strictly up to at least VR_MAX."""
    if not (isinstance(raw, list) and 2 <= len(raw) <= MAX_KNOTS
            and all(_is_number(x) for x in raw)):
        raise TableError(f"{origin}: vr_knots must be a list of 2 to {MAX_KNOTS} numbers, got "
                         f"{_short(raw)}")
    knots = np.asarray(raw, dtype=np.float64)
    if (knots[0] != 0.0 or knots[-1] < VR_MAX or knots[-1] > MAX_KNOT_VR
            or (np.diff(knots) <= 0).any()):
        raise TableError(
            f"{origin}: vr_knots must increase strictly from 0 to at least {VR_MAX:g} "
            f"(at most {MAX_KNOT_VR:g}), got {knots.tolist()}"
        )
    return knots


def _curves(raw: Any, knots: FloatArray, laws: MotorLaws, origin: str) -> dict[str, Curve]:
    """Every curve of :data:`CURVES`, its points in cycle order at every VR."""
    if not isinstance(raw, dict):
        raise TableError(f"{origin}: curves must be an object")
    unknown = set(raw) - set(CURVES)
    if unknown:
        raise TableError(f"{origin}: unknown curve(s) {sorted(unknown)}; known: {list(CURVES)}")
    curves: dict[str, Curve] = {}
    for name in CURVES:
        curve = _curve(origin, name, raw.get(name), knots.size)
        _check_order(f"{origin}: {name}", curve, knots, laws)
        curves[name] = curve
    return curves


def _curve(origin: str, name: str, pts: Any, k: int) -> Curve:
    """One curve's points, each ``{"t": [k times] or {"stance": offset}, "y": [k angles]}``."""
    if not isinstance(pts, list) or len(pts) < 2:
        raise TableError(f"{origin}: curve {name!r} needs a list of at least 2 points")
    where = f"{origin}: {name}"
    ts, ys, st = [], [], []
    for j, p in enumerate(pts):
        at = f"{where} point {j}"
        if not isinstance(p, dict) or "t" not in p or "y" not in p:
            raise TableError(f"{at}: expected an object with 't' and 'y'")
        ys.append(_floats(f"{at} y", p["y"], k, *ANGLE_RANGE))
        if isinstance(p["t"], dict):
            st.append(_number(f"{at} t.stance", p["t"].get("stance"), *STANCE_OFFSET_RANGE))
            ts.append(np.full(k, np.nan))
        else:
            ts.append(_floats(f"{at} t", p["t"], k, *TIME_RANGE))
            st.append(np.nan)
    return Curve(t=np.array(ts), y=np.array(ys), stance=np.array(st))


def _body_scale(raw: dict[str, Any], k: int, origin: str) -> dict[str, FloatArray]:
    """Amplitude scales per knot of the Appendix A trajectories."""
    body_scale: dict[str, FloatArray] = {}
    for key, val in raw.items():
        if key not in BODY_TRAJECTORIES:
            raise TableError(
                f"{origin}: body_scale has unknown trajectory {key!r}; known: "
                f"{list(BODY_TRAJECTORIES)}"
            )
        body_scale[key] = _floats(f"{origin}: body_scale {key}", val, k, *BODY_SCALE_RANGE)
    return body_scale


def _laws(data: dict[str, Any], origin: str) -> MotorLaws:
    """The temporal (3.3) and spatial (3.2) laws; the paper's where the table gives none."""
    raw = data.get("temporal", {"ds_slope": PAPER_LAWS.ds_slope,
                                "ds_offset": PAPER_LAWS.ds_offset})
    spatial = data.get("spatial", {"lcr_coef": PAPER_LAWS.lcr_coef,
                                   "lcr_exponent": PAPER_LAWS.lcr_exponent})
    if not isinstance(raw, dict) or not isinstance(spatial, dict):
        raise TableError(f"{origin}: temporal and spatial must be objects")
    return MotorLaws(
        ds_slope=_number(f"{origin}: temporal.ds_slope", raw.get("ds_slope"), *DS_SLOPE_RANGE),
        ds_offset=_number(f"{origin}: temporal.ds_offset", raw.get("ds_offset"),
                          *DS_OFFSET_RANGE),
        lcr_coef=_number(f"{origin}: spatial.lcr_coef", spatial.get("lcr_coef"),
                         *LCR_COEF_RANGE),
        lcr_exponent=_number(f"{origin}: spatial.lcr_exponent", spatial.get("lcr_exponent"),
                             *LCR_EXPONENT_RANGE),
    )


def _check_order(where: str, curve: Curve, knots: FloatArray, laws: MotorLaws) -> None:
    """Control points must stay in cycle order, within one period, over all of [0, VR_MAX]."""
    vr = np.linspace(0.0, knots[-1], ORDER_SAMPLES)
    stance = laws.stance_fraction(laws.fc(vr))
    t = np.array([np.interp(vr, knots, row) for row in curve.t])  # (points, ORDER_SAMPLES)
    tied = ~np.isnan(curve.stance)
    t[tied] = stance[None, :] + curve.stance[tied][:, None]
    if (np.diff(t, axis=0) < -ORDER_TOLERANCE).any():
        j = int(np.argwhere(np.diff(t, axis=0) < -ORDER_TOLERANCE)[0, 0])
        raise TableError(f"{where}: control point {j + 1} comes before point {j} in the cycle")
    if ((t[-1] - t[0]) > 1.0 + ORDER_TOLERANCE).any():
        raise TableError(f"{where}: control points span more than one cycle")


_BUILTIN: dict[str, ControlTable] = {}
"""The built-in tables, each read and validated once per process (a clip or a crowd asks for
its table every time; parsing and checking the JSON took 1.5 ms of a 27 ms clip)."""


def _read_only(table: ControlTable) -> ControlTable:
    """``table`` with every array made read-only: a built-in table is shared by every caller,
    so an attempt to write into it raises instead of changing everybody's walk."""
    arrays = [table.vr_knots, *table.body_scale.values()]
    for curve in table.curves.values():
        arrays += [curve.t, curve.y, curve.stance]
    for a in arrays:
        a.flags.writeable = False
    return table


def load_table(spec: str | os.PathLike[str] = "calibrated") -> ControlTable:
    """Load a built-in table by name (``calibrated``, ``boulic1990``: read once per process,
    shared, its arrays read-only) or a JSON file (read with the limits of
    :func:`freewalk.io.jsontext.read_json`, every time); anything else raises
    :class:`~freewalk.errors.TableError` naming ``model``."""
    if not isinstance(spec, str | os.PathLike):
        raise TableError(f"model={spec!r}: expected a built-in table name "
                         f"{list(BUILTIN_TABLES)} or a JSON file")
    if isinstance(spec, str) and spec in BUILTIN_TABLES:
        held = _BUILTIN.get(spec)
        if held is None:
            text = resources.files(__package__).joinpath(f"tables/{spec}.json").read_bytes()
            held = _BUILTIN[spec] = _read_only(table_from_dict(read_json(text, spec,
                                                                         TableError), spec))
        return held
    data, origin = read_json_file(spec, "model", f"a built-in table {list(BUILTIN_TABLES)}",
                                  TableError)
    return table_from_dict(data, origin)


# --------------------------------------------------------------------------------------------
# Writing


def table_to_dict(table: ControlTable) -> dict[str, Any]:
    """The JSON-ready dict of ``table``, every key :func:`table_from_dict` reads (the spatial
    law always written); :func:`table_from_dict` of it gives ``table`` back exactly."""
    laws = table.laws
    data: dict[str, Any] = {
        "name": table.name,
        "description": table.description,
        "vr_knots": _listed(table.vr_knots),
        "temporal": {"ds_slope": laws.ds_slope, "ds_offset": laws.ds_offset},
        "spatial": {"lcr_coef": laws.lcr_coef, "lcr_exponent": laws.lcr_exponent},
        "clinical": {"pelvis_tilt_offset_deg": table.pelvis_tilt_offset},
        "shoulder_flexion": {"offset_deg": table.shoulder_offset,
                             "amplitude_per_vr": table.shoulder_amplitude_per_vr},
        "body_scale": {k: _listed(v) for k, v in table.body_scale.items()},
        "curves": {name: _points(c) for name, c in table.curves.items()},
    }
    if not table.body_scale:
        del data["body_scale"]
    return data


def _listed(values: FloatArray) -> list[float]:
    return [float(v) for v in values]


def _points(curve: Curve) -> list[dict[str, Any]]:
    """A curve's points as JSON objects: fixed times as a list, tied ones as their offset."""
    out: list[dict[str, Any]] = []
    for t, y, stance in zip(curve.t, curve.y, curve.stance, strict=True):
        t_spec: Any = _listed(t) if np.isnan(stance) else {"stance": float(stance)}
        out.append({"t": t_spec, "y": _listed(y)})
    return out


SPLIT_KEYS = ("body_scale", "fit")
"""Top-level objects that :func:`table_json` writes one entry per line."""


def table_json(data: Mapping[str, Any]) -> str:
    """A table dict (:func:`table_to_dict` or the fit's) as JSON text laid out like the
    shipped tables: one line per top-level key, per entry of :data:`SPLIT_KEYS` and per
    control point."""
    lines = ["{"]
    items = list(data.items())
    for k, (key, value) in enumerate(items):
        end = "," if k < len(items) - 1 else ""
        if key == "curves" and isinstance(value, Mapping):
            lines += _curves_lines(value, end)
        elif key in SPLIT_KEYS and isinstance(value, Mapping):
            lines.append(f"  {json.dumps(key)}: {{")
            sub = list(value.items())
            for m, (k2, v2) in enumerate(sub):
                sep = "," if m < len(sub) - 1 else ""
                lines.append(f"    {json.dumps(k2)}: {json.dumps(v2)}{sep}")
            lines.append("  }" + end)
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value)}{end}")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _curves_lines(curves: Mapping[str, Any], end: str) -> list[str]:
    lines = ['  "curves": {']
    names = list(curves)
    for m, curve in enumerate(names):
        lines.append(f"    {json.dumps(curve)}: [")
        pts = curves[curve]
        for j, pt in enumerate(pts):
            sep = "," if j < len(pts) - 1 else ""
            lines.append(f"      {json.dumps(pt)}{sep}")
        lines.append("    ]" + ("," if m < len(names) - 1 else ""))
    lines.append("  }" + end)
    return lines


def write_table(data: Mapping[str, Any], path: str | Path) -> Path:
    """Write a table dict as :func:`table_json` text to ``path``, atomically
    (:func:`freewalk.io.atomic.atomic_output`: no half-written file on failure)."""
    from freewalk.io.atomic import atomic_output

    out = Path(path)
    with atomic_output(out) as tmp:
        tmp.write_text(table_json(data))
    return out
