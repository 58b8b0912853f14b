"""The monostatic radar return of a walk, and its micro-Doppler spectrogram.

The model of V.C. Chen's micro-Doppler work on this very walking model, and of the simulators
built on it: each body segment (:mod:`.segments`) is an ellipsoid whose radar cross-section
depends on its aspect angle theta to the radar's line of sight,

    sigma = pi a^4 c^2 / (a^2 sin^2 theta + c^2 cos^2 theta)^2

(semi-axes a = b, the segment's radius, and c, half its length), and the baseband return is
the sum over segments of sqrt(sigma) / R^2 exp(-j 4 pi R / lambda), R the range from the radar
to the segment's centre and lambda = c0 / carrier. Sampled at the pulse repetition frequency
(the segments' centres and axes interpolated between the clip's frames by cubic splines);
optional white noise at ``noise_db`` below the signal's mean power. The spectrogram is the
short-time Fourier transform (``scipy.signal.stft``, two-sided, Doppler velocity f lambda / 2),
the range-time map the scatterers' cross-section binned by range. Vectorized over pulses and
segments.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, check_range
from freewalk.errors import ParameterError
from freewalk.sensing.segments import SEGMENT_NAMES, TINY_LENGTH, Segments, segments
from freewalk.walking.clip import Motion

LIGHT = 299_792_458.0
"""Speed of light, m/s."""
RADIUS = {"head": 0.055, "neck": 0.03, "torso": 0.09, "pelvis": 0.085,
          "upper_arm": 0.03, "forearm": 0.025, "thigh": 0.05, "shank": 0.035, "foot": 0.03}
"""Ellipsoid radius of each kind of segment, fraction of the body height (from the usual
anthropometric circumferences: torso about 1 m at 1.75 m, thigh 0.55 m, ...)."""
RANGE_BIN = 0.05
"""Width of a bin of the range-time map, metres."""
MIN_RANGE = 0.1
"""Metres: the closest a radar may be to a segment's centre (the far-field model of a point
scatterer at range R means nothing inside the body)."""
CARRIER_RANGE = (1e8, 3e11)
"""Carriers accepted, Hz: 100 MHz to 300 GHz (wavelengths 3 m to 1 mm, the radar bands)."""
PRF_RANGE = (10.0, 1e5)
"""Pulse repetition frequencies accepted, Hz."""
NPERSEG_RANGE = (8, 1 << 16)
"""Pulses per STFT segment accepted."""
OVERLAP = (7, 8)
"""Default overlap of the STFT segments, as a fraction (numerator, denominator) of their
length: a smooth spectrogram over time (successive segments mostly share their pulses)."""
END_SPEED_FACTOR = 1.5
"""How much faster than its centre a segment's far end may move (the toe ahead of the foot's
centre, the hand ahead of the forearm's): the margin of the aliasing warning."""
TINY_POWER = 1e-30
"""The floor of a power before its logarithm (-300 dB: an empty spectrogram gives finite
decibels)."""


def _radius(name: str) -> float:
    for kind, r in RADIUS.items():
        if name.endswith(kind):
            return r
    raise KeyError(name)


@dataclass(frozen=True)
class RadarReturn:
    """A walk's radar return and its pictures."""

    time: FloatArray
    """(P,) pulse times, seconds."""
    signal: FloatArray
    """(P,) complex baseband return."""
    wavelength: float
    prf: float
    spectrogram_time: FloatArray
    """(T,) times of the spectrogram's columns, seconds."""
    doppler_velocity: FloatArray
    """(D,) radial velocity of each Doppler bin, m/s (positive: approaching)."""
    spectrogram_db: FloatArray
    """(D, T) power, dB relative to its maximum."""
    range_bins: FloatArray
    """(R,) ranges of the range-time map's rows, metres."""
    range_time: FloatArray
    """(R, P) cross-section per range bin at each pulse, m^2."""
    max_unaliased_velocity: float
    """prf lambda / 4: the fastest radial speed the PRF samples without aliasing, m/s."""


def _resample(t_old: FloatArray, values: FloatArray, t_new: FloatArray) -> FloatArray:
    if t_old.shape == t_new.shape and np.array_equal(t_old, t_new):
        return values
    from scipy.interpolate import CubicSpline

    return np.asarray(CubicSpline(t_old, values, axis=0)(t_new))


def radar(motion: Motion, carrier: float = 24e9, prf: float | None = None,
          position: ArrayLike = (10.0, 0.0, 1.0), noise_db: float | None = None,
          window: str = "hann", nperseg: int = 256, noverlap: int | None = None,
          seed: int = 0, parts: tuple[str, ...] = SEGMENT_NAMES) -> RadarReturn:
    """The return of ``motion`` seen by a radar at ``position`` (metres, world frame) at
    ``carrier`` Hz, pulsed at ``prf`` Hz (default: the clip's frame rate), from the segments
    ``parts`` (default all). Warns when the PRF aliases the walk's fastest segment. See the
    module docstring."""
    prf_hz, where = _check(motion, carrier, prf, position, nperseg, parts)
    seg = segments(motion)
    keep = [SEGMENT_NAMES.index(p) for p in parts]
    lam = LIGHT / carrier
    t0 = motion.times
    n = max(1, int(np.floor((t0[-1] - t0[0]) * prf_hz)) + 1)
    t = t0[0] + np.arange(n) / prf_hz
    centre = _resample(t0, seg.positions[:, keep], t)
    axis = _resample(t0, seg.axes[:, keep], t)
    axis = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), TINY_LENGTH)
    los = centre - where
    dist = np.linalg.norm(los, axis=-1)  # (P, S)
    if dist.min() < MIN_RANGE:
        raise ParameterError("radar", position.__repr__(), f"a point at least {MIN_RANGE:g} m "
                             f"from every body segment (it comes within {dist.min():.3f} m)")
    cos = np.abs(np.sum(los * axis, axis=-1)) / dist
    a = motion.skeleton.height * np.array([_radius(SEGMENT_NAMES[k]) for k in keep])
    sigma = _ellipsoid_rcs(a, 0.5 * seg.lengths[keep], cos)
    signal = np.sum(np.sqrt(sigma) / dist**2 * np.exp(-4j * np.pi * dist / lam), axis=-1)
    if noise_db is not None:
        signal = signal + _noise(signal, noise_db, seed)
    v_max = prf_hz * lam / 4.0
    _warn_aliasing(_fastest_radial(seg, where), v_max, prf_hz, carrier)
    freq, tt, spec = _stft(signal, prf_hz, window, min(nperseg, n), noverlap)
    power = np.abs(spec) ** 2
    peak = max(float(power.max()), float(np.finfo(np.float64).tiny))
    db = 10.0 * np.log10(np.maximum(power / peak, TINY_POWER))
    range_bins, rt = _range_time(dist, sigma)
    return RadarReturn(time=t, signal=signal, wavelength=lam, prf=prf_hz,
                       spectrogram_time=t[0] + tt, doppler_velocity=freq * lam / 2.0,
                       spectrogram_db=db, range_bins=range_bins, range_time=rt,
                       max_unaliased_velocity=v_max)


def _check(motion: Motion, carrier: float, prf: float | None, position: ArrayLike,
           nperseg: int, parts: tuple[str, ...]) -> tuple[float, FloatArray]:
    """Check :func:`radar`'s arguments; the PRF (Hz) and the radar's position."""
    check_range("carrier", carrier, CARRIER_RANGE[0], CARRIER_RANGE[1], unit="Hz")
    prf_hz = float(motion.fps if prf is None else prf)
    check_range("prf", prf_hz, PRF_RANGE[0], PRF_RANGE[1], unit="Hz")
    where = np.asarray(position, dtype=np.float64)
    if where.shape != (3,) or not np.isfinite(where).all():
        raise ParameterError("radar", position, "a point x, y, z in metres")
    check_range("nperseg", nperseg, NPERSEG_RANGE[0], NPERSEG_RANGE[1])
    unknown = sorted(set(parts) - set(SEGMENT_NAMES))
    if unknown or not parts:
        raise ParameterError("parts", unknown or parts, f"segments among {list(SEGMENT_NAMES)}")
    return prf_hz, where


def _ellipsoid_rcs(a: FloatArray, c: FloatArray, cos: FloatArray) -> FloatArray:
    """sigma = pi a^4 c^2 / (a^2 sin^2 theta + c^2 cos^2 theta)^2, m^2: the cross-section of
    an ellipsoid of semi-axes a = b and c seen at aspect angle theta (``cos``: cos theta)."""
    sin2 = 1.0 - cos * cos
    return np.asarray(np.pi * a**4 * c**2 / (a**2 * sin2 + c**2 * cos * cos) ** 2)


def _noise(signal: FloatArray, noise_db: float, seed: int) -> FloatArray:
    """Complex white Gaussian noise ``noise_db`` below the signal's mean power."""
    rng = np.random.default_rng(seed)
    n = signal.shape[0]
    power = float(np.mean(np.abs(signal) ** 2)) * 10.0 ** (-noise_db / 10.0)
    return np.asarray(np.sqrt(power / 2.0)
                      * (rng.standard_normal(n) + 1j * rng.standard_normal(n)))


def _warn_aliasing(fastest: float, v_max: float, prf_hz: float, carrier: float) -> None:
    if fastest > v_max:
        warnings.warn(f"radar: the PRF {prf_hz:g} Hz aliases the walk's Doppler: its fastest "
                      f"segment moves at {fastest:.2f} m/s along the line of sight, the PRF "
                      f"samples up to {v_max:.2f} m/s (prf lambda / 4) at {carrier:g} Hz",
                      stacklevel=3)


def _range_time(dist: FloatArray, sigma: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The range-time map: the bins' centres (R,) and the cross-section (R, P) of the
    scatterers in each :data:`RANGE_BIN` wide bin at each pulse (``dist``, ``sigma``:
    (P, S))."""
    n = dist.shape[0]
    edges = np.arange(np.floor(dist.min() / RANGE_BIN), np.ceil(dist.max() / RANGE_BIN) + 2)
    edges = edges * RANGE_BIN
    idx = np.clip(np.digitize(dist, edges) - 1, 0, edges.size - 2)  # (P, S)
    rt = np.zeros((edges.size - 1, n))
    np.add.at(rt, (idx, np.broadcast_to(np.arange(n)[:, None], idx.shape)), sigma)
    return 0.5 * (edges[:-1] + edges[1:]), rt


def _fastest_radial(seg: Segments, where: FloatArray) -> float:
    los = seg.positions - where
    unit = los / np.maximum(np.linalg.norm(los, axis=-1, keepdims=True), TINY_LENGTH)
    return float(np.abs(np.sum(seg.velocities * unit, axis=-1)).max()) * END_SPEED_FACTOR


def _stft(signal: FloatArray, fs: float, window: str, nperseg: int, noverlap: int | None
          ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Two-sided STFT with the zero Doppler in the middle (scipy.signal.stft)."""
    from scipy.signal import stft

    over = nperseg * OVERLAP[0] // OVERLAP[1] if noverlap is None else noverlap
    if not 0 <= over < nperseg:
        raise ParameterError("noverlap", noverlap, f"an overlap in [0, {nperseg - 1}]")
    f, tt, z = stft(signal, fs=fs, window=window, nperseg=nperseg, noverlap=over,
                    return_onesided=False, boundary=None, padded=False)
    # positive frequency = the range shrinking = approaching (exp(-j 4 pi R / lambda))
    order = np.argsort(f)
    return f[order], tt, z[order]
