"""Session 14 (fused0): a Walker's uncorrected step with less glue around its kernels.

Each shortcut one walker's step takes is checked against the general way it replaces, bit
for bit: the path's frame of one arc length (a (1,) float64 row) against the frame of the
same arc length given as a list (the checked, general way), the batch's one frame time as
the kernel's (1,) row against NumPy's broadcast, and the noise table of a batch without noise
(no column flagged, the flags never written).
"""

from __future__ import annotations

import numpy as np
import pytest

from freewalk.errors import PathError
from freewalk.model.personify import noise_table
from freewalk.model.trajectories import N_COLUMNS
from freewalk.paths import Path
from freewalk.walking.supports import _one_time


def same_bits(a: object, b: object) -> bool:
    """Equal shapes, dtypes and bytes."""
    x, y = np.asarray(a), np.asarray(b)
    return x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()


@pytest.mark.parametrize("path", [Path.line(), Path.circle(3.0)], ids=["line", "circle"])
@pytest.mark.parametrize("s", [0.0, 1.25, -0.4, 40.0])
def test_one_arc_length_frame_is_the_general_frame(path: Path, s: float) -> None:
    row = np.array([s])
    frame, heading = path.oriented(row)
    general, general_heading = path.oriented([s])  # (a list: checked, converted, copied)
    assert same_bits(heading, general_heading)
    for got, want in zip(frame, general, strict=True):
        assert same_bits(got, want)
    # the heading's columns are the frame's axes (forward, left, up)
    assert same_bits(frame.forward, heading[..., 0])
    assert same_bits(frame.up, heading[..., 2])
    assert frame.position.shape == (1, 3) and heading.shape == (1, 3, 3)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_one_arc_length_not_finite_is_refused(bad: float) -> None:
    with pytest.raises(PathError):
        Path.line().oriented(np.array([bad]))


def test_one_frame_time_is_the_broadcast_row() -> None:
    t = np.asarray(2.5)
    row = _one_time(t)
    assert same_bits(row, np.ascontiguousarray(np.broadcast_to(t, (1,))))
    # (a time already (1,): the general way)
    assert same_bits(_one_time(np.array([0.5])), np.array([0.5]))


def test_noise_table_without_noise_flags_no_column() -> None:
    noise, noisy = noise_table(None, None, np.zeros(1), (1,))
    again, flags = noise_table(np.zeros((1, N_COLUMNS)), {}, np.zeros(1), (1,))
    assert noisy.shape == (N_COLUMNS,) and noisy.dtype == np.int64
    assert not noisy.any() and not flags.any() and not noise.any() and not again.any()
    assert noise.shape == (1, N_COLUMNS)


def test_a_walkers_pose_gait_is_its_gait_row() -> None:
    from dataclasses import fields

    from freewalk.walking.crowd import Walker

    w = Walker(vr=1.0, constraint=0, response=0.0)
    first = w.step(1.0 / 60.0)
    second = w.step(1.0 / 60.0)  # (the gait holds: its row is the last step's)
    want = w.state.gait.take(0)
    for pose in (first, second):
        for f in fields(want):
            assert same_bits(getattr(pose.gait, f.name), getattr(want, f.name))
    w.set_vr(2.0)  # (a new gait: its own row)
    third = w.step(1.0 / 60.0)
    assert same_bits(third.gait.vr, 2.0)
    assert same_bits(first.gait.vr, 1.0)
