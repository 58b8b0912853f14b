"""One record of options, one pipeline: a clip and a stepped walker are the same walk (issue 11).

A clip computes its frames a chunk at a time (the frames are the batch); a stepped walker
computes one frame per step (its walkers are the batch). Given the same options and a constant
VR they must give the same motion, with the correction on: the prediction and the correction
are one code path, and everything the correction carries between frames is causal.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.errors import FreewalkError, ParameterError
from freewalk.model.floor import Floor, ramp_and_bumps
from freewalk.model.motor import LEG_FRACTION
from freewalk.model.personify import load_style
from freewalk.paths import Path
from freewalk.walking.clip import walk_clip
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.options import DEFAULT_VR, WalkOptions, WalkSettings
from freewalk.walking.schedule import Schedule

FPS = 60.0
VR = 1.3


def _stepped(options: WalkOptions, frames: int) -> FloatArray:
    walker = Walker(VR, options=options)
    poses = [walker.pose()] + [walker.step(1.0 / FPS) for _ in range(frames - 1)]
    return np.array([p.positions for p in poses])


@pytest.mark.parametrize("constraint, floor",
                         [(3, None), (4, None), (5, ramp_and_bumps())],
                         ids=["planted feet", "flat on the base", "height field"])
def test_clip_equals_stepped_walker_with_correction(constraint: int, floor: Floor | None) -> None:
    # a curved path and a noisy style, so that every stage of the pipeline takes part; no
    # response lag, so that the stepped gait is the clip's constant one
    options = WalkOptions.make(1, height=1.7, style="tired", seed=2, constraint=constraint,
                               floor=floor, path=Path.circle(5.0), response=0.0)
    clip = walk_clip(2.0, FPS, vr=Schedule.constant(VR), options=options)
    stepped = _stepped(options, clip.frames)
    # (the stepped walker's start pose is solved with more iterations: 0.5 um there)
    assert np.abs(stepped - clip.positions).max() < 1e-6
    assert np.abs(stepped[1:] - clip.positions[1:]).max() < 1e-9


def test_settings_name_every_option() -> None:
    fields = {f.name for f in dataclasses.fields(WalkOptions)}
    assert set(WalkSettings.__annotations__) == fields


def test_options_are_checked_once_with_the_field_named() -> None:
    with pytest.raises(ParameterError, match="constraint"):
        WalkOptions.make(1, constraint=7)
    with pytest.raises(FreewalkError, match="height"):
        WalkOptions.make(2, height=[1.7, 9.0])
    options = WalkOptions.make(2, height=[1.6, 1.8])
    with pytest.raises(FreewalkError, match="lane"):
        options.replace(lane=[0.0, 0.0, 0.0])
    moved = options.replace(lane=0.5, constraint=0)
    assert moved.lane.tolist() == [0.5, 0.5] and moved.constraint == 0
    assert options.lane.tolist() == [0.0, 0.0] and options.constraint == 3  # frozen
    np.testing.assert_allclose(options.leg_lengths, LEG_FRACTION * np.array([1.6, 1.8]))


def test_a_crowd_from_options_is_the_crowd_from_settings() -> None:
    settings: WalkSettings = {"height": [1.6, 1.9], "style": "proud", "seed": 4,
                              "path": Path.circle(3.0), "lane": [0.0, 0.8]}
    a = Crowd(2, [1.0, 1.5], **settings)
    b = Crowd(2, [1.0, 1.5], options=WalkOptions.make(2, **settings))
    for _ in range(5):
        np.testing.assert_array_equal(a.step(0.02).positions, b.step(0.02).positions)
    with pytest.raises(ParameterError, match="options"):
        Crowd(3, options=WalkOptions.make(2))


def test_the_style_drives_the_motor_only_when_no_vr_is_given() -> None:
    brisk = load_style("brisk")
    assert brisk.motor.get("vr") not in (None, VR)
    # a VR given drives, for a stepped walker as for a clip's schedule
    assert float(Walker(VR, style=brisk).state.gait.vr[0]) == pytest.approx(VR)
    # none given: the style's walk-motor settings, for both
    assert float(Walker(style=brisk).state.gait.vr[0]) == pytest.approx(brisk.motor["vr"])
    clip = walk_clip(0.5, 30.0, style=brisk)
    np.testing.assert_allclose(clip.pose.gait.vr, brisk.motor["vr"])
    # and a style without them walks at the default VR
    assert float(Walker().state.gait.vr[0]) == pytest.approx(DEFAULT_VR)
