"""Control-point tables (Appendix B): the leg, thorax and arm curves as data.

A table gives, for a list of VR knots, the coordinates (t%, angle) of every control point of
every curve at each knot; between knots the coordinates are linear in VR. The paper's
formulas are linear in VR inside each of its ranges A, B and C, so knots at the range limits
reproduce them exactly, and any table is continuous in VR by construction.

A point's time may instead be tied to the support fraction: ``"t": {"stance": offset}`` puts
it at Ds% + offset (the paper's ankle point at RDs).

JSON layout::

    {"name": ..., "vr_knots": [0, ..., 3.0],
     "temporal": {"ds_slope": a, "ds_offset": b},        # Ds = a Dc + b (3.3)
     "spatial": {"lcr_coef": c, "lcr_exponent": e},      # optional, LcR = c VR^e (3.2)
     "clinical": {"pelvis_tilt_offset_deg": ...},        # anatomical pelvis frame, see docs
     "shoulder_flexion": {"offset_deg": ..., "amplitude_per_vr": ...},
     "body_scale": {"pelvis_tilt": [...per knot...], ...},   # optional, Appendix A amplitudes

Without ``spatial`` the paper's law LcR = 1.346 sqrt(VR) holds.
     "curves": {"hip_flexion": [{"t": [...], "y": [...]}, ...], ...}}
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.errors import TableError
from freewalk.io.jsontext import read_json, read_json_file
from freewalk.model.motor import VR_MAX, MotorLaws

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


def _floats(where: str, value: Any, n: int, low: float = -1e6, high: float = 1e6
            ) -> FloatArray:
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


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


ANGLE_RANGE = (-360.0, 360.0)
"""Allowed control-point angles, degrees."""
TIME_RANGE = (-1.0, 2.0)
"""Allowed control-point times t%, cycles (a curve spans at most one cycle within it)."""
MAX_KNOTS = 1000
"""Most VR knots a table may have."""


def _number(where: str, value: Any, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TableError(f"{where}: expected a number in [{low:g}, {high:g}], got {value!r}")
    x = float(value)
    if not (np.isfinite(x) and low <= x <= high):
        raise TableError(f"{where}={x:g} is outside the allowed range [{low:g}, {high:g}]")
    return x


def table_from_dict(data: Any, origin: str = "table") -> ControlTable:
    """Validate a decoded JSON table and build a :class:`ControlTable`.

    Raises :class:`~freewalk.errors.TableError` naming the first malformed field."""
    if not isinstance(data, dict):
        raise TableError(f"{origin}: a table is a JSON object, got {type(data).__name__}")
    for key in ("vr_knots", "curves"):
        if key not in data:
            raise TableError(f"{origin}: missing key {key!r}")
    raw_knots = data["vr_knots"]
    if not (isinstance(raw_knots, list) and 2 <= len(raw_knots) <= MAX_KNOTS
            and all(_is_number(x) for x in raw_knots)):
        raise TableError(f"{origin}: vr_knots must be a list of 2 to {MAX_KNOTS} numbers, got "
                         f"{_short(raw_knots)}")
    knots = np.asarray(raw_knots, dtype=np.float64)
    if (knots[0] != 0.0 or knots[-1] < VR_MAX or knots[-1] > 1e3
            or (np.diff(knots) <= 0).any()):
        raise TableError(
            f"{origin}: vr_knots must increase strictly from 0 to at least {VR_MAX:g} "
            f"(at most 1000), got {knots.tolist()}"
        )
    k = knots.size
    raw_curves = data["curves"]
    if not isinstance(raw_curves, dict):
        raise TableError(f"{origin}: curves must be an object")
    unknown = set(raw_curves) - set(CURVES)
    if unknown:
        raise TableError(f"{origin}: unknown curve(s) {sorted(unknown)}; known: {list(CURVES)}")
    curves: dict[str, Curve] = {}
    for name in CURVES:
        pts = raw_curves.get(name)
        if not isinstance(pts, list) or len(pts) < 2:
            raise TableError(f"{origin}: curve {name!r} needs a list of at least 2 points")
        ts, ys, st = [], [], []
        for j, p in enumerate(pts):
            where = f"{origin}: {name} point {j}"
            if not isinstance(p, dict) or "t" not in p or "y" not in p:
                raise TableError(f"{where}: expected an object with 't' and 'y'")
            ys.append(_floats(f"{where} y", p["y"], k, *ANGLE_RANGE))
            if isinstance(p["t"], dict):
                off = _number(f"{where} t.stance", p["t"].get("stance"), -0.5, 0.5)
                ts.append(np.full(k, np.nan))
                st.append(off)
            else:
                ts.append(_floats(f"{where} t", p["t"], k, *TIME_RANGE))
                st.append(np.nan)
        curve = Curve(t=np.array(ts), y=np.array(ys), stance=np.array(st))
        _check_order(f"{origin}: {name}", curve, knots, _laws(data, origin))
        curves[name] = curve
    laws = _laws(data, origin)
    clinical = data.get("clinical", {})
    shoulder = data.get("shoulder_flexion", {"offset_deg": 3.0, "amplitude_per_vr": 9.88})
    if not isinstance(clinical, dict) or not isinstance(shoulder, dict):
        raise TableError(f"{origin}: clinical and shoulder_flexion must be objects")
    body_scale: dict[str, FloatArray] = {}
    raw_scale = data.get("body_scale", {})
    if not isinstance(raw_scale, dict):
        raise TableError(f"{origin}: body_scale must be an object")
    for key, val in raw_scale.items():
        if key not in BODY_TRAJECTORIES:
            raise TableError(
                f"{origin}: body_scale has unknown trajectory {key!r}; known: "
                f"{list(BODY_TRAJECTORIES)}"
            )
        body_scale[key] = _floats(f"{origin}: body_scale {key}", val, k, 0.0, 10.0)
    return ControlTable(
        name=str(data.get("name", origin)),
        description=str(data.get("description", "")),
        vr_knots=knots,
        curves=curves,
        laws=laws,
        pelvis_tilt_offset=_number(
            f"{origin}: clinical.pelvis_tilt_offset_deg",
            clinical.get("pelvis_tilt_offset_deg", 10.0), -45.0, 45.0),
        shoulder_offset=_number(
            f"{origin}: shoulder_flexion.offset_deg", shoulder.get("offset_deg"), -90, 90),
        shoulder_amplitude_per_vr=_number(
            f"{origin}: shoulder_flexion.amplitude_per_vr",
            shoulder.get("amplitude_per_vr"), 0.0, 60.0),
        body_scale=body_scale,
    )


LCR_COEF_RANGE = (0.5, 3.0)
LCR_EXPONENT_RANGE = (0.2, 0.8)
"""Allowed spatial laws LcR = c VR^e: c and e (e < 1 keeps fc = VR^(1-e) / c increasing)."""


def _laws(data: dict[str, Any], origin: str) -> MotorLaws:
    raw = data.get("temporal", {"ds_slope": 0.752, "ds_offset": -0.143})
    spatial = data.get("spatial", {"lcr_coef": 1.346, "lcr_exponent": 0.5})
    if not isinstance(raw, dict) or not isinstance(spatial, dict):
        raise TableError(f"{origin}: temporal and spatial must be objects")
    return MotorLaws(
        ds_slope=_number(f"{origin}: temporal.ds_slope", raw.get("ds_slope"), 0.5, 1.0),
        ds_offset=_number(f"{origin}: temporal.ds_offset", raw.get("ds_offset"), -1.0, 1.0),
        lcr_coef=_number(f"{origin}: spatial.lcr_coef", spatial.get("lcr_coef"),
                         *LCR_COEF_RANGE),
        lcr_exponent=_number(f"{origin}: spatial.lcr_exponent", spatial.get("lcr_exponent"),
                             *LCR_EXPONENT_RANGE),
    )


def _check_order(where: str, curve: Curve, knots: FloatArray, laws: MotorLaws) -> None:
    """Control points must stay in cycle order, within one period, over all of [0, VR_MAX]."""
    vr = np.linspace(0.0, knots[-1], 301)
    stance = laws.stance_fraction(laws.fc(vr))
    t = np.array([np.interp(vr, knots, row) for row in curve.t])  # (points, 301)
    tied = ~np.isnan(curve.stance)
    t[tied] = stance[None, :] + curve.stance[tied][:, None]
    if (np.diff(t, axis=0) < -1e-9).any():
        j = int(np.argwhere(np.diff(t, axis=0) < -1e-9)[0, 0])
        raise TableError(f"{where}: control point {j + 1} comes before point {j} in the cycle")
    if ((t[-1] - t[0]) > 1.0 + 1e-9).any():
        raise TableError(f"{where}: control points span more than one cycle")


def load_table(spec: str | os.PathLike[str] = "calibrated") -> ControlTable:
    """Load a built-in table by name (``calibrated``, ``boulic1990``) or a JSON file (read
    with the limits of :func:`freewalk.io.jsontext.read_json`); anything else raises
    :class:`~freewalk.errors.TableError` naming ``model``."""
    if not isinstance(spec, str | os.PathLike):
        raise TableError(f"model={spec!r}: expected a built-in table name "
                         f"{list(BUILTIN_TABLES)} or a JSON file")
    if isinstance(spec, str) and spec in BUILTIN_TABLES:
        text = resources.files(__package__).joinpath(f"tables/{spec}.json").read_bytes()
        return table_from_dict(read_json(text, spec, TableError), spec)
    data, origin = read_json_file(spec, "model", f"a built-in table {list(BUILTIN_TABLES)}",
                                  TableError)
    return table_from_dict(data, origin)
