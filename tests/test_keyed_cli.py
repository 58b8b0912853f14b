"""Schedules for every parameter on the command line (issue 13): ``--set NAME=SCHEDULE`` and
``--style t0:style0,...`` key the walk as a take (docs/takes.md)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from freewalk.checks import FloatArray
from freewalk.cli import main
from freewalk.model.skeleton import JOINT_INDEX

FPS = "30"


def _walk(tmp_path: Path, name: str, *args: str) -> dict[str, NDArray[Any]]:
    out = tmp_path / f"{name}.npz"
    assert main(["walk", "--fps", FPS, "-o", str(out), *args]) == 0
    with np.load(out) as data:
        return {k: data[k] for k in data.files}


def _knee_flexion(positions: FloatArray, side: str) -> FloatArray:
    """The knee's flexion (F,), degrees, from the joint positions: the angle between the
    thigh and the shank (the knee turns about one axis)."""
    hip, knee, ankle = (positions[:, JOINT_INDEX[side + j]] for j in ("UpLeg", "Leg", "Foot"))
    thigh, shank = knee - hip, ankle - knee
    cos = np.sum(thigh * shank, axis=-1) / (np.linalg.norm(thigh, axis=-1)
                                             * np.linalg.norm(shank, axis=-1))
    flexion: FloatArray = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return flexion


def test_a_keyed_beta_adds_to_the_knee(tmp_path: Path) -> None:
    # 4.2: personified = alpha * reference + beta; uncorrected, the legs are the coach's
    plain = _walk(tmp_path, "plain", "--duration", "4", "--constraint", "0", "--set",
                  "knee_flexion.beta=0:0")
    keyed = _walk(tmp_path, "keyed", "--duration", "4", "--constraint", "0", "--set",
                  "knee_flexion.beta=0:0,1:12")
    late = slice(int(3.2 * float(FPS)), None)  # the response (0.3 s) has settled
    for side in ("Left", "Right"):
        before = _knee_flexion(plain["positions"], side)
        after = _knee_flexion(keyed["positions"], side)
        np.testing.assert_allclose(after[late] - before[late], 12.0, atol=0.05)
        np.testing.assert_allclose(after[:int(float(FPS))], before[:int(float(FPS))],
                                   atol=1e-9)  # the key is at 1 s


def test_schedules_are_the_take_they_stand_for(tmp_path: Path) -> None:
    """--vr, --set and a style schedule render as the take file written out by hand."""
    args = ["--duration", "3", "--vr", "0:1.1,2:1.5", "--set", "hip_flexion.alpha=0:1,1.5:1.2",
            "--style", "0:neutral,1:tired", "--path", "circle:4", "--seed", "2"]
    cli = _walk(tmp_path, "cli", *args)
    take = {"schema": "freewalk.take/1", "duration": 3.0,
            "start": {"height": 1.75, "model": "calibrated", "seed": 2, "constraint": 3},
            "keys": [
                {"t": 0.0, "message": {"type": "set", "params": {"supports": "requests",
                                                                 "public_path": True}}},
                {"t": 0.0, "message": {"type": "path", "preset": "circle:4"}},
                {"t": 0.0, "message": {"type": "style", "name": "neutral"}},
                {"t": 0.0, "message": {"type": "set", "params": {"vr": 1.1}}},
                {"t": 0.0, "message": {"type": "set", "params": {
                    "trajectories": {"hip_flexion": {"alpha": 1.0}}}}},
                {"t": 1.0, "message": {"type": "style", "name": "tired"}},
                {"t": 1.5, "message": {"type": "set", "params": {
                    "trajectories": {"hip_flexion": {"alpha": 1.2}}}}},
                {"t": 2.0, "message": {"type": "set", "params": {"vr": 1.5}}}]}
    path = tmp_path / "take.json"
    path.write_text(json.dumps(take))
    by_hand = _walk(tmp_path, "by_hand", "--take", str(path))
    np.testing.assert_array_equal(cli["positions"], by_hand["positions"])


@pytest.mark.parametrize(("args", "message"), [
    (["--set", "knee_flexion.gamma=0:1"], "the part after the dot is one of"),
    (["--set", "foo=0:1"], "not a parameter that can be keyed"),
    (["--set", "knee_flexion.beta"], "expected NAME=SCHEDULE"),
    (["--set", "knee_flexion.beta=0:99"], "99"),
    (["--style", "0:neutral,2:tird"], "tird"),
    (["--style", "2:tired,1:neutral"], "must not decrease"),
    (["--set", "vr=0:1", "--path", "examples/path.csv"], "--path line or circle:R"),
])
def test_bad_schedules_are_refused_before_writing(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], message: str
) -> None:
    out = tmp_path / "never.npz"
    assert main(["walk", "--duration", "2", *args, "-o", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []
