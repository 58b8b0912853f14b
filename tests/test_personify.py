"""Personification (4.2): alpha * reference + beta, smooth noise, styles, and the coherence
of time (t%, VR) that personification must never change."""

import json
from pathlib import Path as FsPath

import numpy as np
import pytest

from freewalk.errors import StyleError
from freewalk.model.personify import (
    BUILTIN_STYLES,
    load_style,
    personify,
    smooth_noise,
    style_arrays,
    style_from_dict,
)
from freewalk.model.trajectories import evaluate, load_table
from freewalk.walking.clip import walk_clip
from freewalk.walking.crowd import Walker
from freewalk.walking.schedule import parse_schedule


def test_alpha_beta_per_trajectory_and_side() -> None:
    table = load_table("calibrated")
    t = np.linspace(0, 1, 40)
    ref = evaluate(table, t, 1.3)
    style = style_from_dict({"trajectories": {
        "knee_flexion": {"alpha": [0.5, 1.0], "beta": [10.0, 0.0]},
        "pelvis_list": {"alpha": 2.0, "beta": -1.0},
        "vertical": {"beta": 0.02}}})
    arr = style_arrays(style)
    out = personify(ref, arr["alpha"], arr["beta"])
    np.testing.assert_allclose(out["knee_flexion"][:, 0], 0.5 * ref["knee_flexion"][:, 0] + 10)
    np.testing.assert_allclose(out["knee_flexion"][:, 1], ref["knee_flexion"][:, 1])
    np.testing.assert_allclose(out["pelvis_list"], 2 * ref["pelvis_list"] - 1)
    np.testing.assert_allclose(out["vertical"], ref["vertical"] + 0.02)
    np.testing.assert_allclose(out["hip_flexion"], ref["hip_flexion"])  # absent: neutral


def test_noise_is_bounded_smooth_and_seeded() -> None:
    tau = np.linspace(0, 200, 20001)[:, None] * np.ones(2)
    a = smooth_noise(tau, 3.0, 7, "hip_flexion", 2)
    b = smooth_noise(tau, 3.0, 7, "hip_flexion", 2)
    c = smooth_noise(tau, 3.0, 8, "hip_flexion", 2)
    assert np.abs(a).max() <= 3.0 + 1e-12
    assert np.abs(a).max() > 1.5  # it does use its amplitude
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert not np.allclose(a[:, 0], a[:, 1])  # each side its own noise
    # band-limited: no term faster than one cycle per unit of tau, so |dn/dtau| <= 2 pi A
    slope = np.abs(np.diff(a, axis=0)) / np.diff(tau, axis=0)
    assert slope.max() <= 2 * np.pi * 3.0
    assert abs(a.mean()) < 0.5


def test_personification_keeps_timing() -> None:
    plain = walk_clip(4.0, 60, vr=parse_schedule(1.2))
    styled = walk_clip(4.0, 60, vr=parse_schedule(1.2), style="limp_left")
    np.testing.assert_array_equal(plain.pose.phase, styled.pose.phase)
    np.testing.assert_array_equal(plain.pose.support, styled.pose.support)
    np.testing.assert_array_equal(plain.pose.gait.vr, styled.pose.gait.vr)
    assert not np.allclose(plain.positions, styled.positions)


def test_neutral_style_walks_at_vr_and_stride_scales_speed() -> None:
    tj = 0.53 * 1.75
    plain = walk_clip(10.0, 60, vr=parse_schedule(1.2))
    speed = (plain.root[-1, 0] - plain.root[0, 0]) / plain.times[-1]
    assert speed == pytest.approx(1.2 * tj, rel=0.01)
    longer = style_from_dict({"trajectories": {"hip_flexion": {"alpha": 1.3}}})
    fast = walk_clip(10.0, 60, vr=parse_schedule(1.2), style=longer)
    assert (fast.root[-1, 0] - fast.root[0, 0]) / fast.times[-1] > 1.1 * speed


def test_changes_while_walking_do_not_jump() -> None:
    w = Walker(vr=1.2, constraint=0)
    prev = w.step(1 / 60)
    steps = []
    for k in range(90):
        if k == 30:
            w.set_personification("knee_flexion", beta=30.0)
            w.set_style("sneaking")
        p = w.step(1 / 60)
        steps.append(np.abs(p.positions - prev.positions).max())
        prev = p
    assert max(steps[30:]) < 1.6 * max(steps[:30])


def test_stepping_with_style_equals_clip() -> None:
    data = load_style("tired").to_dict()  # it has noise
    data["motor"] = {}  # the clip's schedule drives; a walker would take the style's VR
    style = style_from_dict(data)
    clip = walk_clip(1.5, 60, vr=parse_schedule(0.9), style=style, constraint=0)
    w = Walker(vr=0.9, style=style, response=0.0, constraint=0)
    for k in range(1, clip.frames):
        p = w.step(1 / 60)
        np.testing.assert_allclose(p.positions, clip.positions[k], atol=1e-9)


@pytest.mark.parametrize("name", BUILTIN_STYLES)
def test_shipped_styles_load_and_round_trip(name: str, tmp_path: FsPath) -> None:
    style = load_style(name)
    f = tmp_path / "s.json"
    f.write_text(json.dumps(style.to_dict()))
    again = load_style(str(f))
    for kind in ("alpha", "beta", "noise_amplitude"):
        for k, v in getattr(style, kind).items():
            np.testing.assert_allclose(getattr(again, kind)[k], v)
    assert again.motor == style.motor


def test_shipped_styles_differ_clearly() -> None:
    poses = {}
    for name in BUILTIN_STYLES:
        clip = walk_clip(2.0, 30, vr=parse_schedule(1.0), style=name)
        rel = clip.positions - clip.positions[:, :1]
        poses[name] = rel
    names = list(poses)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            assert np.abs(poses[a] - poses[b]).max() > 0.05, (a, b)


@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"trajectories": {"kneee_flexion": {"alpha": 1}}}, "unknown trajectory"),
        ({"trajectories": {"knee_flexion": {"alpha": float("nan")}}}, "alpha"),
        ({"trajectories": {"knee_flexion": {"alpha": 7}}}, "[-3, 3]"),
        ({"trajectories": {"hip_flexion": {"beta": [1, 2, 3]}}}, "[left, right]"),
        ({"trajectories": {"vertical": {"beta": 2.0}}}, "vertical.beta"),
        ({"trajectories": {"pelvis_list": {"noise": {"amplitude": -1}}}}, "amplitude"),
        ({"trajectories": {"pelvis_list": {"noise": {"smoothing": 0}}}}, "smoothing"),
        ({"motor": {"vr": 5}}, "motor.vr"),
        ({"motor": {"vr": 1, "lcr": 1}}, "not both"),
        ({"colour": "red"}, "unknown key"),
        ([], "JSON object"),
    ],
)
def test_bad_styles(data: object, needle: str) -> None:
    with pytest.raises(StyleError, match=None) as err:
        style_from_dict(data)
    assert needle in str(err.value)


# -- issue 9, items 5 and 6: typed errors for styles and personification values -------------


def test_style_with_a_5000_digit_integer(tmp_path: FsPath) -> None:
    f = tmp_path / "huge.json"
    f.write_text('{"trajectories": {"vertical": {"alpha": ' + "9" * 5000 + "}}}")
    with pytest.raises(StyleError, match="huge.json: an integer of 5000 digits"):
        load_style(f)


def test_style_dict_with_a_huge_python_integer() -> None:
    # style_from_dict is also fed decoded messages: an int too large for a float is refused
    with pytest.raises(StyleError, match="vertical.alpha"):
        style_from_dict({"trajectories": {"vertical": {"alpha": 10**400}}})


def test_binary_style_file(tmp_path: FsPath) -> None:
    f = tmp_path / "bin.json"
    f.write_bytes(b"\xff\xfe\x00\x81" * 10)
    with pytest.raises(StyleError, match="bin.json: not UTF-8"):
        load_style(f)


@pytest.mark.parametrize(("kwargs", "needle"), [
    ({"alpha": "x"}, "hip_flexion.alpha"),
    ({"alpha": [1.0, 1.0, 1.0]}, "hip_flexion.alpha"),
    ({"beta": [[1.0, 2.0]]}, "hip_flexion.beta"),
    ({"noise_amplitude": True}, "hip_flexion.noise.amplitude"),
    ({"noise_smoothing": 0.0}, "hip_flexion.noise.smoothing"),
    ({"alpha": 4.0}, "hip_flexion.alpha"),
])
def test_set_personification_refuses_bad_values(kwargs: dict[str, object], needle: str) -> None:
    w = Walker(constraint=0)
    before = w.state.person_target
    with pytest.raises(StyleError, match=needle.replace(".", r"\.")):
        w.set_personification("hip_flexion", **kwargs)  # type: ignore[arg-type]
    assert w.state.person_target is before
    w.step(1 / 60)


def test_set_personification_refuses_an_unknown_trajectory() -> None:
    with pytest.raises(StyleError, match="'bogus' is not a trajectory"):
        Walker(constraint=0).set_personification("bogus", noise_amplitude=1)


def test_a_crowd_is_personified_trajectory_by_trajectory() -> None:
    """Per-walker alpha, beta and noise on every trajectory (the crowd's case): each value is
    alpha * reference + beta + the trajectory's own noise, and a trajectory whose amplitude
    is zero for every walker gets no noise."""
    table = load_table("calibrated")
    n = 5
    rng = np.random.default_rng(4)
    ref = evaluate(table, rng.uniform(0, 1, n), rng.uniform(0.3, 2.5, n))
    arr = style_arrays(load_style("limp_left"))
    per = {kind: {k: np.broadcast_to(v, (n, *v.shape)) * rng.uniform(0.5, 1.5, (n, *v.shape))
                  for k, v in d.items()} for kind, d in arr.items()}
    per["noise_amplitude"]["pelvis_tilt"] = np.zeros(n)
    per["noise_amplitude"]["hip_flexion"] = np.full((n, 2), 4.0)
    clock = {k: rng.uniform(0, 30, (n, 2 if np.ndim(v) == 2 else 1))
             for k, v in per["noise_amplitude"].items()}
    seeds = np.arange(n) + 11
    out = personify(ref, per["alpha"], per["beta"], per["noise_amplitude"], clock, seeds)
    for name, value in out.items():
        sided = np.ndim(ref[name]) == 2
        amp = per["noise_amplitude"][name]
        noise = smooth_noise(clock[name], amp if sided else amp[:, None], seeds, name,
                             2 if sided else 1)
        want = per["alpha"][name] * ref[name] + per["beta"][name] + (
            noise if sided else noise[:, 0])
        np.testing.assert_allclose(value, want, rtol=0, atol=1e-12, err_msg=name)
    np.testing.assert_allclose(out["pelvis_tilt"],
                               per["alpha"]["pelvis_tilt"] * ref["pelvis_tilt"]
                               + per["beta"]["pelvis_tilt"], atol=1e-12)
    assert np.abs(out["hip_flexion"] - per["alpha"]["hip_flexion"] * ref["hip_flexion"]
                  - per["beta"]["hip_flexion"]).max() > 0.5
