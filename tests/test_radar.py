"""Radar micro-Doppler of a walk (issue 14), against the physics of Doppler: a line at
2 v / lambda for each scatterer's radial velocity, a pattern that repeats with the gait cycle,
no Doppler for a body standing still or crossing the line of sight."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.model.trajectories import load_table
from freewalk.sensing import SEGMENT_NAMES, RadarReturn, radar, segments
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.schedule import Schedule

CARRIER = 5.8e9
PRF = 1000.0
RADAR = np.array([30.0, 0.0, 1.0])


@pytest.fixture(scope="module")
def walk() -> Motion:
    return walk_clip(8.0, 250, vr=Schedule.constant(1.4), constraint=0)


def _radial(m: Motion, name: str, where: FloatArray = RADAR) -> FloatArray:
    """Approach speed of a segment's centre along the line of sight (F,)."""
    seg = segments(m)
    k = SEGMENT_NAMES.index(name)
    los = seg.positions[:, k] - where
    radial: FloatArray = -np.sum(seg.velocities[:, k] * los, axis=-1) / np.linalg.norm(los, axis=-1)
    return radial


def _centroid(r: RadarReturn) -> FloatArray:
    p = 10.0 ** (r.spectrogram_db / 10.0)
    centroid: FloatArray = (r.doppler_velocity[:, None] * p).sum(0) / p.sum(0)
    return centroid


def test_the_torso_line_sits_at_its_radial_velocity(walk: Motion) -> None:
    r = radar(walk, CARRIER, PRF, RADAR, nperseg=256, parts=("torso",))
    v = _radial(walk, "torso")
    half = 128 / PRF
    window = np.array([v[(walk.times >= t - half) & (walk.times < t + half)].mean()
                       for t in r.spectrogram_time])
    bin_width = float(np.diff(r.doppler_velocity)[0])
    assert bin_width == pytest.approx(PRF / 256 * r.wavelength / 2)
    assert np.abs(_centroid(r) - window).max() < bin_width  # f = 2 v / lambda, one bin


def test_the_spectrogram_repeats_with_the_gait_cycle(walk: Motion) -> None:
    r = radar(walk, CARRIER, PRF, RADAR, nperseg=256, noverlap=224)
    s = r.spectrogram_db.clip(-40.0, None)
    s = s - s.mean(axis=1, keepdims=True)
    step = float(np.diff(r.spectrogram_time)[0])
    dc = 1.0 / float(load_table("calibrated").laws.fc(1.4))
    lags = np.arange(1, s.shape[1] // 2)
    corr = np.array([np.sum(s[:, :-k] * s[:, k:]) / (s.shape[1] - k) for k in lags])
    near = (lags * step > 0.7 * dc) & (lags * step < 1.3 * dc)
    best = lags[near][np.argmax(corr[near])] * step
    assert best == pytest.approx(dc, abs=2 * step)


def test_the_feet_reach_their_peak_speed(walk: Motion) -> None:
    r = radar(walk, CARRIER, PRF, RADAR, nperseg=128, noverlap=120,
              parts=("left_foot", "right_foot"))
    top = max(_radial(walk, "left_foot").max(), _radial(walk, "right_foot").max())
    bin_width = float(np.diff(r.doppler_velocity)[0])
    seen = r.doppler_velocity[(r.spectrogram_db > -30.0).any(axis=1)].max()
    assert seen == pytest.approx(top, abs=2.5 * bin_width)
    assert top > 2.0 * 1.4 * 0.53 * 1.75  # a swinging foot moves at more than twice the body


def test_crossing_the_line_of_sight_gives_no_mean_doppler() -> None:
    m = walk_clip(6.0, 250, vr=Schedule.constant(1.2), constraint=0)
    side = np.array([float(m.root[m.frames // 2, 0]), 6.0, 1.0])  # closest at mid-clip
    r = radar(m, CARRIER, PRF, side, nperseg=256)
    bin_width = float(np.diff(r.doppler_velocity)[0])
    # over the gait cycle around the crossing (the pelvis's sway, along the line of sight
    # there, averages out over a cycle)
    dc = 1.0 / float(load_table("calibrated").laws.fc(1.2))
    around = np.abs(r.spectrogram_time - m.times[m.frames // 2]) <= dc / 2
    assert abs(_centroid(r)[around].mean()) < bin_width
    assert _centroid(r)[0] > 2 * bin_width  # (while far, it approaches)


def test_a_body_standing_still_returns_only_the_static_echo() -> None:
    m = walk_clip(3.0, 250, vr=Schedule.constant(0.0), constraint=0)
    r = radar(m, CARRIER, PRF, RADAR, nperseg=256)
    zero = int(np.argmin(np.abs(r.doppler_velocity)))
    assert (np.argmax(r.spectrogram_db, axis=0) == zero).all()
    off = np.abs(np.arange(r.doppler_velocity.size) - zero) > 2
    assert r.spectrogram_db[off].max() < -60.0


def test_bad_radar_input(walk: Motion) -> None:
    with pytest.raises(ParameterError, match="radar"):
        radar(walk, CARRIER, PRF, walk.root[10] + np.array([0.0, 0.0, 0.25]))
    with pytest.raises(ParameterError, match="parts"):
        radar(walk, CARRIER, PRF, RADAR, parts=("tail",))
    with pytest.warns(UserWarning, match=r"aliases .* samples up to \d+\.\d+ m/s"):
        radar(walk, 24e9, 500.0, RADAR)


def test_the_command_writes_arrays_and_a_picture(tmp_path: Path) -> None:
    from freewalk.cli import main

    npz = tmp_path / "r.npz"
    assert main(["radar", "--duration", "2", "--constraint", "0", "-o", str(npz)]) == 0
    d = np.load(npz)
    assert d["signal"].dtype == np.complex128 and d["signal"].size == 2000  # 2 s at 1 kHz
    assert d["segment_positions"].shape[1:] == (14, 3)
    assert list(d["segment_names"]) == list(SEGMENT_NAMES)
    png = tmp_path / "r.png"
    assert main(["radar", "--duration", "2", "--constraint", "0", "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["radar", "--radar", "1,2", "-o", str(tmp_path / "bad.npz")]) == 2
    assert not (tmp_path / "bad.npz").exists()
