"""Personification (4.2): for every trajectory, personified = alpha * reference + beta, plus a
smooth random perturbation given by a maximal amplitude and a smoothing level.

A :class:`Style` holds, per trajectory (and per side where the trajectory has sides), alpha
(scale), beta (offset) and the noise's amplitude and smoothing, plus optional walk-motor
settings. It is read from and written to JSON (``--style FILE.json`` on the command line,
``style=`` on :class:`~freewalk.walking.crowd.Walker`).

Units: beta and the noise amplitude are in the trajectory's own units, degrees for rotations
and leg lengths Tj for the translations ``vertical``, ``lateral``, ``forward``.

The noise is a sum of a few sinusoids with seeded random frequencies (between 0.25 / smoothing
and 1 / smoothing Hz) and phases, scaled so that its magnitude never exceeds the amplitude:
smooth, band-limited, reproducible for a seed, and a function of time alone, so a walker stepped
frame by frame and a clip computed at once see the same noise.

Personification changes only trajectory values: t%, VR and the walk motor's timing stay as they
are (4.2: "the introduction of the personification does not modify the spatial and temporal
coherence").
"""

from __future__ import annotations

import math
import os
import zlib
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, IntArray
from freewalk.errors import StyleError
from freewalk.io.jsontext import read_json, read_json_file
from freewalk.model.motor import FC_MAX, LCR_MAX, VR_MAX
from freewalk.model.trajectories import (
    ALL_TRAJECTORIES,
    COLUMNS,
    N_COLUMNS,
    SIDED_TRAJECTORIES,
    PackedTrajectories,
    Trajectories,
    packed_array,
)

TRANSLATIONS = ("vertical", "lateral", "forward")
ALPHA_RANGE = (-3.0, 3.0)
BETA_RANGE_DEG = (-90.0, 90.0)
BETA_RANGE_TJ = (-0.3, 0.3)
NOISE_RANGE_DEG = (0.0, 30.0)
NOISE_RANGE_TJ = (0.0, 0.1)
SMOOTHING_RANGE = (0.05, 10.0)
"""Noise smoothing level: the shortest period of the noise, seconds."""
NOISE_TERMS = 6
BUILTIN_STYLES = ("neutral", "tired", "proud", "brisk", "limp_left", "sneaking")


def _sides(name: str) -> int:
    return 2 if name in SIDED_TRAJECTORIES else 1


@dataclass(frozen=True)
class Style:
    """Personification values; arrays are (2,) (left, right) for sided trajectories, (1,)
    otherwise. Missing trajectories are neutral (alpha 1, beta 0, no noise)."""

    name: str = "neutral"
    alpha: dict[str, FloatArray] = field(default_factory=dict)
    beta: dict[str, FloatArray] = field(default_factory=dict)
    noise_amplitude: dict[str, FloatArray] = field(default_factory=dict)
    noise_smoothing: dict[str, FloatArray] = field(default_factory=dict)
    motor: dict[str, float] = field(default_factory=dict)
    """Optional walk-motor settings: ``vr``, or ``lcr`` and/or ``fc`` (4.1 entry points)."""
    seed: int = 0
    description: str = ""

    def get(self, kind: str, name: str) -> FloatArray:
        table = {"alpha": self.alpha, "beta": self.beta,
                 "noise_amplitude": self.noise_amplitude,
                 "noise_smoothing": self.noise_smoothing}[kind]
        default = {"alpha": 1.0, "beta": 0.0, "noise_amplitude": 0.0, "noise_smoothing": 1.0}
        return table.get(name, np.full(_sides(name), default[kind]))

    def to_dict(self) -> dict[str, Any]:
        traj: dict[str, dict[str, Any]] = {}
        for name in ALL_TRAJECTORIES:
            entry: dict[str, Any] = {}
            for kind, key in (("alpha", "alpha"), ("beta", "beta")):
                if name in getattr(self, kind):
                    entry[key] = _plain(getattr(self, kind)[name])
            if name in self.noise_amplitude:
                entry["noise"] = {"amplitude": _plain(self.noise_amplitude[name]),
                                  "smoothing": _plain(self.get("noise_smoothing", name))}
            if entry:
                traj[name] = entry
        return {"name": self.name, "description": self.description, "seed": self.seed,
                "motor": dict(self.motor), "trajectories": traj}


def _plain(a: FloatArray) -> float | list[float]:
    return float(a[0]) if a.shape == (1,) else [float(x) for x in a]


def _values(where: str, value: Any, sides: int, low: float, high: float) -> FloatArray:
    raw = [value] if isinstance(value, int | float) and not isinstance(value, bool) else value
    if isinstance(value, int | float) and sides == 2:
        raw = [value, value]
    if not isinstance(raw, list) or len(raw) != sides or not all(
        isinstance(x, int | float) and not isinstance(x, bool) for x in raw
    ):
        want = "a number or [left, right]" if sides == 2 else "a number"
        raise StyleError(f"{where}: expected {want}, got {value!r}")
    try:
        arr = np.asarray(raw, dtype=np.float64)
    except OverflowError as exc:
        raise StyleError(f"{where}: a number too large for a float, expected one in "
                         f"[{low:g}, {high:g}]") from exc
    bad = ~np.isfinite(arr) | (arr < low) | (arr > high)
    if bad.any():
        raise StyleError(
            f"{where}={float(arr[bad][0]):g} is outside the allowed range [{low:g}, {high:g}]"
        )
    return arr


def style_from_dict(data: Any, origin: str = "style") -> Style:
    """Validate a decoded style and build it; raises :class:`StyleError` naming the field."""
    if not isinstance(data, dict):
        raise StyleError(f"{origin}: a style is a JSON object")
    unknown_keys = set(data) - {"name", "description", "seed", "motor", "trajectories"}
    if unknown_keys:
        raise StyleError(f"{origin}: unknown key(s) {sorted(unknown_keys)}")
    traj = data.get("trajectories", {})
    if not isinstance(traj, dict):
        raise StyleError(f"{origin}: trajectories must be an object")
    unknown = sorted(set(traj) - set(ALL_TRAJECTORIES))
    if unknown:
        raise StyleError(
            f"{origin}: unknown trajectory name(s) {unknown}; known: {list(ALL_TRAJECTORIES)}"
        )
    alpha, beta, amp, smooth = {}, {}, {}, {}
    for name, entry in traj.items():
        where = f"{origin}: {name}"
        if not isinstance(entry, dict) or set(entry) - {"alpha", "beta", "noise"}:
            raise StyleError(f"{where}: expected an object with alpha, beta and/or noise")
        n = _sides(name)
        tr = name in TRANSLATIONS
        if "alpha" in entry:
            alpha[name] = _values(f"{where}.alpha", entry["alpha"], n, *ALPHA_RANGE)
        if "beta" in entry:
            beta[name] = _values(f"{where}.beta", entry["beta"], n,
                                 *(BETA_RANGE_TJ if tr else BETA_RANGE_DEG))
        if "noise" in entry:
            nz = entry["noise"]
            if not isinstance(nz, dict) or set(nz) - {"amplitude", "smoothing"}:
                raise StyleError(f"{where}.noise: expected {{amplitude, smoothing}}")
            amp[name] = _values(f"{where}.noise.amplitude", nz.get("amplitude", 0.0), n,
                                *(NOISE_RANGE_TJ if tr else NOISE_RANGE_DEG))
            smooth[name] = _values(f"{where}.noise.smoothing", nz.get("smoothing", 1.0), n,
                                   *SMOOTHING_RANGE)
    motor = data.get("motor", {})
    if not isinstance(motor, dict) or set(motor) - {"vr", "lcr", "fc"}:
        raise StyleError(f"{origin}: motor takes vr, lcr and/or fc")
    if "vr" in motor and ({"lcr", "fc"} & set(motor)):
        raise StyleError(f"{origin}: motor: give vr, or lcr and/or fc, not both (4.1)")
    limits = {"vr": (0.0, VR_MAX), "lcr": (0.0, LCR_MAX), "fc": (0.0, FC_MAX)}
    motor_values = {k: float(_values(f"{origin}: motor.{k}", v, 1, *limits[k])[0])
                    for k, v in motor.items()}
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise StyleError(f"{origin}: seed must be an integer in [0, 2^32), got {seed!r}")
    return Style(name=str(data.get("name", origin)), alpha=alpha, beta=beta,
                 noise_amplitude=amp, noise_smoothing=smooth, motor=motor_values, seed=seed,
                 description=str(data.get("description", "")))


def load_style(spec: str | os.PathLike[str]) -> Style:
    """A shipped style by name (:data:`BUILTIN_STYLES`) or a JSON file (read with the limits
    of :func:`freewalk.io.jsontext.read_json`); anything else raises :class:`StyleError`."""
    if not isinstance(spec, str | os.PathLike):
        raise StyleError(f"style={spec!r}: expected a shipped style name "
                         f"{list(BUILTIN_STYLES)} or a JSON file")
    if isinstance(spec, str) and spec in BUILTIN_STYLES:
        text = resources.files("freewalk").joinpath(f"styles/{spec}.json").read_bytes()
        return style_from_dict(read_json(text, spec, StyleError), spec)
    data, origin = read_json_file(spec, "style", f"a shipped style {list(BUILTIN_STYLES)}",
                                  StyleError)
    return style_from_dict(data, origin)


def _uniform(*keys: ArrayLike) -> FloatArray:
    """Counter-based uniform numbers in [0, 1) from integer keys (splitmix64 mixing),
    vectorized: the same keys always give the same number, on any batch shape."""
    x: np.ndarray[Any, np.dtype[np.uint64]] = np.asarray(np.uint64(0x9E3779B97F4A7C15))
    with np.errstate(over="ignore"):
        for k in keys:
            x = (x ^ np.asarray(k).astype(np.uint64)) * np.uint64(0xBF58476D1CE4E5B9)
            x = x ^ (x >> np.uint64(31))
        x = x * np.uint64(0x94D049BB133111EB)
        x = x ^ (x >> np.uint64(29))
    return np.asarray((x >> np.uint64(11)).astype(np.float64) / float(1 << 53))


def smooth_noise(tau: ArrayLike, amplitude: ArrayLike, seed: ArrayLike, key: str,
                 sides: int) -> FloatArray:
    """Band-limited noise, |noise| <= amplitude, at the noise clock ``tau`` (..., sides).

    ``tau`` counts time in units of the smoothing level (tau = t / smoothing for a fixed
    smoothing; walkers integrate d tau = dt / smoothing, so changing the smoothing while
    walking never makes the noise jump). Each term has 0.25 to 1 cycles per unit of tau.
    ``amplitude`` broadcasts against (..., sides), ``seed`` against (...). Each (seed,
    trajectory, side) has its own frequencies and phases. Result: (..., sides)."""
    t = np.asarray(tau, dtype=np.float64)[..., None, :]  # (..., 1, sides)
    seeds = np.asarray(seed)[..., None, None]
    term = np.arange(NOISE_TERMS)[:, None]
    side = np.arange(sides)[None, :]
    k = zlib.crc32(key.encode())
    freq = 0.25 + 0.75 * _uniform(seeds, k, term, side, 1)
    phase = 2 * np.pi * _uniform(seeds, k, term, side, 2)
    weight = 0.5 + _uniform(seeds, k, term, side, 3)
    weight = weight / weight.sum(axis=-2, keepdims=True)
    waves = (weight * np.sin(2 * np.pi * freq * t + phase)).sum(axis=-2)
    return np.asarray(np.asarray(amplitude, dtype=np.float64) * waves)


def personify(
    traj: Trajectories,
    alpha: dict[str, FloatArray],
    beta: dict[str, FloatArray],
    noise_amplitude: dict[str, FloatArray] | None = None,
    noise_clock: dict[str, FloatArray] | None = None,
    seed: ArrayLike = 0,
) -> Trajectories:
    """personified = alpha * reference + beta + noise, for every trajectory (4.2).

    ``alpha``, ``beta`` and ``noise_amplitude`` broadcast against the trajectory: (...) for
    the scalar trajectories, (..., 2) for the sided ones; absent names are neutral.
    ``noise_clock[name]`` (..., sides) is the noise clock (see :func:`smooth_noise`), and
    ``seed`` (...) seeds the noise of each walker."""
    kinds = (alpha, beta) if noise_amplitude is None else (alpha, beta, noise_amplitude)
    if set(traj) == set(ALL_TRAJECTORIES) and all(set(d) == set(traj) for d in kinds):
        return _personify_packed(traj, alpha, beta, noise_amplitude, noise_clock, seed)
    out: Trajectories = {}
    for name, ref in traj.items():
        val = ref
        if name in alpha:
            val = val * alpha[name]
        if name in beta:
            val = val + beta[name]
        amp = None if noise_amplitude is None else noise_amplitude.get(name)
        if amp is not None and noise_clock is not None and np.any(amp > 0):
            val = val + _noise(name, amp, noise_clock[name], seed)
        out[name] = np.asarray(val)
    return out


def _noise(name: str, amp: FloatArray, clock: FloatArray, seed: ArrayLike) -> FloatArray:
    """Trajectory ``name``'s noise: (..., 2) for a sided trajectory, (...) otherwise."""
    sided = name in SIDED_TRAJECTORIES
    a = amp if sided else np.asarray(amp)[..., None]
    nz = smooth_noise(clock, a, seed, name, 2 if sided else 1)
    return nz if sided else nz[..., 0]


def _personify_packed(traj: Trajectories, alpha: dict[str, FloatArray],
                      beta: dict[str, FloatArray], noise_amplitude: dict[str, FloatArray] | None,
                      noise_clock: dict[str, FloatArray] | None, seed: ArrayLike
                      ) -> PackedTrajectories:
    """:func:`personify` of a whole table with every trajectory's values given, compiled
    (:func:`freewalk.model.personify_kernel.personify_rows`): alpha and beta applied to the
    packed table, the noise added to the trajectories whose amplitude is not zero."""
    from freewalk.model import personify_kernel  # numba loads on first use

    ref, a, b = packed_array(traj), packed_array(alpha), packed_array(beta)
    shape = np.broadcast_shapes(ref.shape, a.shape, b.shape)[:-1]
    noise, noisy = noise_table(None if noise_amplitude is None else packed_array(
        noise_amplitude), noise_clock, seed, shape)
    out = np.empty((*shape, N_COLUMNS))
    personify_kernel.personify_rows(table_rows(ref, shape), table_rows(a, shape),
                                    table_rows(b, shape), table_rows(noise, shape), noisy,
                                    out.reshape(-1, N_COLUMNS))
    return PackedTrajectories(out)


def table_rows(table: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    """A packed table (..., 19) for the batch ``shape`` as C-contiguous rows: (N, 19), or
    (1, 19) for a table the same for the whole batch (the kernels take row r % rows).
    Without a copy when it has that layout already."""
    full = np.asarray(table, dtype=np.float64)
    if math.prod(full.shape[:-1]) == 1:
        return np.ascontiguousarray(full.reshape(1, N_COLUMNS))
    if full.shape != (*shape, N_COLUMNS) or not full.flags.c_contiguous:
        full = np.ascontiguousarray(np.broadcast_to(full, (*shape, N_COLUMNS)))
    return full.reshape(-1, N_COLUMNS)


def noise_table(amplitude: FloatArray | None, noise_clock: dict[str, FloatArray] | None,
                seed: ArrayLike, shape: tuple[int, ...]) -> tuple[FloatArray, IntArray]:
    """The noise of a batch ``shape`` as a packed table (..., 19) (:func:`smooth_noise` of
    each trajectory whose amplitude, in the packed table ``amplitude`` (..., 19), is not zero
    anywhere in the batch; zero elsewhere) and the (19,) int64 flags of the columns it is
    added to (both columns of such a sided trajectory)."""
    if amplitude is None or noise_clock is None or not (amplitude > 0).any():
        return _NO_NOISE, _NOT_NOISY
    noisy = np.zeros(N_COLUMNS, dtype=np.int64)
    some = np.any(amplitude.reshape(-1, N_COLUMNS) > 0, axis=0)
    noise = np.zeros((*shape, N_COLUMNS))
    for name in ALL_TRAJECTORIES:
        k = COLUMNS[name]
        width = 2 if name in SIDED_TRAJECTORIES else 1
        if some[k : k + width].any():
            noisy[k : k + width] = 1
            amp = amplitude[..., k : k + width] if width == 2 else amplitude[..., k]
            nz = _noise(name, amp, noise_clock[name], seed)
            noise[..., k : k + width] = nz if width == 2 else np.asarray(nz)[..., None]
    return noise, noisy


_NO_NOISE = np.zeros((1, N_COLUMNS))
"""The noise table of a batch without noise (read only by the kernels)."""
_NOT_NOISY = np.zeros(N_COLUMNS, dtype=np.int64)
"""The column flags of a batch without noise: none (read only by the kernels; one array for
every step, not a new one)."""


def style_arrays(style: Style) -> dict[str, dict[str, FloatArray]]:
    """The style as the arrays :func:`personify` takes: alpha, beta, noise_amplitude and
    noise_smoothing of every trajectory, (2,) for sided ones and () otherwise."""
    def shaped(kind: str, name: str) -> FloatArray:
        v = style.get(kind, name)
        return v if name in SIDED_TRAJECTORIES else np.asarray(v[0])

    return {kind: {n: shaped(kind, n) for n in ALL_TRAJECTORIES}
            for kind in ("alpha", "beta", "noise_amplitude", "noise_smoothing")}
