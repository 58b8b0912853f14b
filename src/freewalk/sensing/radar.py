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
from freewalk.sensing.segments import SEGMENT_NAMES, Segments, segments
from freewalk.walking.clip import Motion

LIGHT = 299_792_458.0
"""Speed of light, m/s."""
RADIUS = {"head": 0.055, "neck": 0.03, "torso": 0.09, "pelvis": 0.085,
          "upper_arm": 0.03, "forearm": 0.025, "thigh": 0.05, "shank": 0.035, "foot": 0.03}
"""Ellipsoid radius of each kind of segment, fraction of the body height (from the usual
anthropometric circumferences: torso about 1 m at 1.75 m, thigh 0.55 m, ...)."""
RANGE_BIN = 0.05
"""Width of a bin of the range-time map, metres."""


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
    check_range("carrier", carrier, 1e8, 3e11, unit="Hz")
    prf_hz = float(motion.fps if prf is None else prf)
    check_range("prf", prf_hz, 10.0, 1e5, unit="Hz")
    where = np.asarray(position, dtype=np.float64)
    if where.shape != (3,) or not np.isfinite(where).all():
        raise ParameterError("radar", position, "a point x, y, z in metres")
    check_range("nperseg", nperseg, 8, 1 << 16)
    unknown = sorted(set(parts) - set(SEGMENT_NAMES))
    if unknown or not parts:
        raise ParameterError("parts", unknown or parts, f"segments among {list(SEGMENT_NAMES)}")
    seg = segments(motion)
    keep = [SEGMENT_NAMES.index(p) for p in parts]
    lam = LIGHT / carrier
    t0 = motion.times
    n = max(1, int(np.floor((t0[-1] - t0[0]) * prf_hz)) + 1)
    t = t0[0] + np.arange(n) / prf_hz
    centre = _resample(t0, seg.positions[:, keep], t)
    axis = _resample(t0, seg.axes[:, keep], t)
    axis = axis / np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
    los = centre - where
    dist = np.linalg.norm(los, axis=-1)  # (P, S)
    if dist.min() < 0.1:
        raise ParameterError("radar", position.__repr__(), "a point at least 0.1 m from every "
                             f"body segment (it comes within {dist.min():.3f} m)")
    cos = np.abs(np.sum(los * axis, axis=-1)) / dist
    sin2 = 1.0 - cos * cos
    h = motion.skeleton.height
    a = h * np.array([_radius(SEGMENT_NAMES[k]) for k in keep])
    c = 0.5 * seg.lengths[keep]
    sigma = np.pi * a**4 * c**2 / (a**2 * sin2 + c**2 * cos * cos) ** 2
    signal = np.sum(np.sqrt(sigma) / dist**2 * np.exp(-4j * np.pi * dist / lam), axis=-1)
    if noise_db is not None:
        rng = np.random.default_rng(seed)
        power = float(np.mean(np.abs(signal) ** 2)) * 10.0 ** (-noise_db / 10.0)
        signal = signal + np.sqrt(power / 2.0) * (rng.standard_normal(n)
                                                  + 1j * rng.standard_normal(n))
    v_max = prf_hz * lam / 4.0
    fastest = _fastest_radial(seg, where)
    if fastest > v_max:
        warnings.warn(f"radar: the PRF {prf_hz:g} Hz aliases the walk's Doppler: its fastest "
                      f"segment moves at {fastest:.2f} m/s along the line of sight, the PRF "
                      f"samples up to {v_max:.2f} m/s (prf lambda / 4) at {carrier:g} Hz",
                      stacklevel=2)
    freq, tt, spec = _stft(signal, prf_hz, window, min(nperseg, n), noverlap)
    power = np.abs(spec) ** 2
    db = 10.0 * np.log10(np.maximum(power / max(float(power.max()), 1e-300), 1e-30))
    edges = np.arange(np.floor(dist.min() / RANGE_BIN), np.ceil(dist.max() / RANGE_BIN) + 2)
    edges = edges * RANGE_BIN
    idx = np.clip(np.digitize(dist, edges) - 1, 0, edges.size - 2)  # (P, S)
    rt = np.zeros((edges.size - 1, n))
    np.add.at(rt, (idx, np.broadcast_to(np.arange(n)[:, None], idx.shape)), sigma)
    return RadarReturn(time=t, signal=signal, wavelength=lam, prf=prf_hz,
                       spectrogram_time=t[0] + tt, doppler_velocity=freq * lam / 2.0,
                       spectrogram_db=db, range_bins=0.5 * (edges[:-1] + edges[1:]),
                       range_time=rt, max_unaliased_velocity=v_max)


def _fastest_radial(seg: Segments, where: FloatArray) -> float:
    los = seg.positions - where
    unit = los / np.maximum(np.linalg.norm(los, axis=-1, keepdims=True), 1e-12)
    # (the ends of a segment move faster than its centre: the foot's toe, the hand)
    return float(np.abs(np.sum(seg.velocities * unit, axis=-1)).max()) * 1.5


def _stft(signal: FloatArray, fs: float, window: str, nperseg: int, noverlap: int | None
          ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Two-sided STFT with the zero Doppler in the middle (scipy.signal.stft)."""
    from scipy.signal import stft

    over = nperseg * 7 // 8 if noverlap is None else noverlap
    if not 0 <= over < nperseg:
        raise ParameterError("noverlap", noverlap, f"an overlap in [0, {nperseg - 1}]")
    f, tt, z = stft(signal, fs=fs, window=window, nperseg=nperseg, noverlap=over,
                    return_onesided=False, boundary=None, padded=False)
    # positive frequency = the range shrinking = approaching (exp(-j 4 pi R / lambda))
    order = np.argsort(f)
    return f[order], tt, z[order]
