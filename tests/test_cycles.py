"""Looping clips for game engines (issue 13): ``walk_cycles`` / ``freewalk walk --cycle N``
gives exactly N gait cycles whose last frame joins the first, checked on the poses and on the
written file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from freewalk.cli import main
from freewalk.errors import ParameterError
from freewalk.model.trajectories import load_table
from freewalk.walking.clip import Motion, walk_cycles


def _wrap_mismatch(m: Motion) -> tuple[float, float]:
    """How far the last frame is from the first once the root's advance is taken out: the
    largest joint distance (mm) and joint rotation (deg)."""
    p = m.positions
    advance = p[-1, 0] - p[0, 0]
    mm = 1000.0 * float(np.abs(p[-1] - p[0] - advance).max())
    rel = np.einsum("jab,jcb->jac", m.pose.local[-1], m.pose.local[0])
    deg = float(np.degrees(Rotation.from_matrix(rel).magnitude()).max())
    return mm, deg


@pytest.mark.parametrize("cycles, vr, constraint", [(1, 0.8, 0), (2, 1.4, 3), (1, 2.0, 3)])
def test_a_loop_joins_its_first_frame(cycles: int, vr: float, constraint: int) -> None:
    m = walk_cycles(cycles, 60, vr=vr, constraint=constraint)
    mm, deg = _wrap_mismatch(m)
    assert mm <= 0.1 and deg <= 0.1, (mm, deg)
    # exactly N cycles: from a left heel strike to the N-th next one, at about the asked rate
    dc = 1.0 / float(load_table("calibrated").laws.fc(vr))
    assert (m.frames - 1) / m.fps == pytest.approx(cycles * dc, rel=1e-9)
    assert abs(m.fps - 60.0) <= 60.0 / (2 * (m.frames - 1)) + 1e-9
    phase = float(m.pose.phase[0, 0])
    assert min(phase, 1.0 - phase) < 1e-6  # (t% 0 or a hair under 1)
    # the body advanced by N strides (LcR Tj), and starts at the path's start at time 0
    stride = float(load_table("calibrated").laws.lcr(vr)) * 0.53 * 1.75
    advance = m.pose.progress[-1] - m.pose.progress[0]
    assert advance == pytest.approx(cycles * stride, rel=1e-6)
    assert m.pose.time[0] == 0.0 and m.pose.progress[0] == pytest.approx(0.0, abs=1e-12)


def test_the_loop_plays_without_a_jump_at_the_wrap() -> None:
    # played in a loop, the step over the wrap (last frame -> second frame, the last being the
    # first again) is like any other: its second difference no larger than the clip's own
    m = walk_cycles(2, 60, vr=1.4, constraint=3)
    p = m.positions
    advance = p[-1, 0] - p[0, 0]
    looped = np.concatenate([p[-3:-1] - advance, p[:3]])  # ..., F-3, F-2 | 0 (= F-1), 1, 2
    wrap = np.linalg.norm(np.diff(looped, 2, axis=0), axis=-1).max()
    inside = np.linalg.norm(np.diff(p, 2, axis=0), axis=-1).max()
    assert wrap <= inside * 1.01


def test_what_cannot_loop_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ParameterError, match="cycles"):
        walk_cycles(0)
    with pytest.raises(ParameterError, match="noise"):
        walk_cycles(1, style="tired")
    for bad, words in ((["--cycle", "2", "--vr", "0:1,5:2"], "constant --vr"),
                       (["--cycle", "2", "--path", "circle:2"], "straight line"),
                       (["--cycle", "0"], "cycles=0")):
        assert main(["walk", *bad, "-o", str(tmp_path / "loop.bvh")]) == 2
        assert words in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_the_command_writes_the_loop(tmp_path: Path) -> None:
    out = tmp_path / "loop.bvh"
    assert main(["walk", "--cycle", "2", "--vr", "1.2", "--in-place", "-o", str(out)]) == 0
    text = out.read_text()
    frames = int(text.split("Frames:")[1].split()[0])
    m = walk_cycles(2, 60, vr=1.2)
    assert frames == m.frames
    rows = text.split("Frame Time:")[1].strip().splitlines()[1:]
    first, last = (np.array([float(v) for v in rows[k].split()]) for k in (0, -1))
    np.testing.assert_allclose(last, first, atol=2e-3)  # in place: the same line again
