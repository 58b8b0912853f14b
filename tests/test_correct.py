"""Support requests and the correction (4.3, 5.1 E, 5.2): planted feet, no penetration, the
personality kept, typed errors for bad floors, and the exports' support fields."""

import json
from pathlib import Path as FsPath
from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.cli import main
from freewalk.errors import FreewalkError
from freewalk.model.floor import FloorError, GridFloor, load_floor
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.crowd import Walker
from freewalk.walking.ik import LIMITS_DEG
from freewalk.walking.metrics import _leg_angles, contact_measures
from freewalk.walking.schedule import parse_schedule


@pytest.fixture(scope="module")
def free_walk() -> tuple[Motion, Motion]:
    return (walk_clip(6.0, 60, vr=parse_schedule(1.0), constraint=0),
            walk_clip(6.0, 60, vr=parse_schedule(1.0), constraint=3))


def test_correction_plants_the_feet(free_walk: tuple[Motion, Motion]) -> None:
    raw, fixed = free_walk
    before, after = contact_measures(raw), contact_measures(fixed)
    # the uncorrected model slides and sinks; the corrected one meets the targets
    assert before.sliding_mean_mm > 5 and before.penetration_mm > 5
    assert after.sliding_mean_mm <= 0.5
    assert after.sliding_max_mm <= 2.0
    assert after.penetration_mm <= 1.0
    assert after.coach_rmse_deg <= 5.0


def test_the_correction_changes_smoothly(free_walk: tuple[Motion, Motion]) -> None:
    raw, fixed = free_walk
    # no correction: the legs are the coach; with it, the correction of a leg angle changes
    # by a few degrees per frame at most once walking (5.0 deg measured at VR 1.0; 5.8
    # before a clip's correction was smoothed over its frames)
    assert contact_measures(raw).correction_jump_deg < 1e-9
    assert 0.0 < contact_measures(fixed).correction_jump_deg < 5.5


def test_supports_roll_from_heel_to_toe(free_walk: tuple[Motion, Motion]) -> None:
    _, fixed = free_walk
    left = fixed.pose.active_support[:, 0]
    seq = [int(c) for k, c in enumerate(left) if k == 0 or c != left[k - 1]]
    # a stance starts on the heel, goes flat (base), ends on the toe or its tip
    text = "".join(map(str, seq))
    assert "12" in text and ("23" in text or "24" in text)
    assert fixed.pose.contact.any(axis=1).all()  # walking: always a foot on the floor


def test_joint_limits_and_no_knee_popping(free_walk: tuple[Motion, Motion]) -> None:
    _, fixed = free_walk
    q = np.degrees(_leg_angles(fixed))
    lo, hi = LIMITS_DEG[:, 0], LIMITS_DEG[:, 1]
    assert (q >= lo - 1e-6).all() and (q <= hi + 1e-6).all()
    knee = q[..., 3]
    assert knee.min() > 0.0  # never through full extension
    assert np.abs(np.diff(knee, axis=0)).max() < 25.0  # no snap


def test_unreachable_target_stays_finite_and_reports_residual() -> None:
    # a very long personified stride cannot be held: the correction does its best
    from freewalk.model.personify import style_from_dict

    style = style_from_dict({"trajectories": {"hip_flexion": {"alpha": 2.5}}})
    m = walk_clip(3.0, 60, vr=parse_schedule(2.5), style=style)
    assert np.isfinite(m.positions).all()
    assert m.pose.residual.max() > 0.005  # reported on the pose


def test_constraints_are_selectable() -> None:
    """Each support constraint of 4.3 does what the paper says of it, told apart from the
    others on the same walk (VR 1.2 on the line, 3 s): 0 lets the coach's feet sink; 1 holds
    the support at the floor's height, the foot sliding with its coach and keeping its
    coach's orientation; 2 also turns the support basis to the floor (the sole rolled towards
    level); 3 fixes the support in the world (no sliding, heading held); 4 (in freewalk the
    targets of 3, see freewalk.walking.correct) and 5 (on the flat plane) do as 3."""
    from freewalk.model.skeleton import JOINT_INDEX

    feet = [JOINT_INDEX["LeftFoot"], JOINT_INDEX["RightFoot"]]
    fps = 60
    clips = {c: walk_clip(3.0, fps, vr=parse_schedule(1.2), constraint=c) for c in range(6)}
    coach = clips[0].pose

    def measures(m: Motion) -> tuple[float, float, float, float]:
        """Depth under the floor (m); sliding of the lowest point of a foot on the floor
        (m per frame, mean); turn of a foot in contact (deg per frame, mean); the roll of a
        flat foot 0.2 s after it landed, as a share of its coach's."""
        s = m.pose.sites.reshape(m.frames, 2, 4, 3)
        low = s[..., 2].min(axis=-1)
        lowest = s[..., 2].argmin(axis=-1)[:-1, :, None, None]
        held = (low[:-1] < 1e-3) & (low[1:] < 1e-3)
        step = (np.take_along_axis(s[1:], lowest, axis=-2)
                - np.take_along_axis(s[:-1], lowest, axis=-2))[..., 0, :2]
        slide = float(np.linalg.norm(step, axis=-1)[held].mean())
        toe = s[..., 3, :2] - s[..., 0, :2]
        yaw = np.degrees(np.arctan2(toe[..., 1], toe[..., 0]))
        both = m.pose.contact[:-1] & m.pose.contact[1:]
        turn = float(np.abs((np.diff(yaw, axis=0) + 180.0) % 360.0 - 180.0)[both].mean())
        age = np.zeros(m.pose.contact.shape)
        for k in range(1, m.frames):
            age[k] = np.where(m.pose.contact[k], age[k - 1] + 1.0 / fps, 0.0)
        flat = m.pose.contact & (m.pose.active_support == 2) & (age > 0.2)
        # the z of the foot's lateral axis: sin(roll) cos(pitch), whatever the heading
        roll = np.abs(m.pose.rotations[:, feet, 2, 1])[flat]
        coach_roll = np.abs(coach.rotations[:, feet, 2, 1])[flat]
        return float(-s[..., 2].min()), slide, turn, float(roll.mean() / coach_roll.mean())

    got = {c: measures(m) for c, m in clips.items()}
    depth, slide, turn, roll = (dict(zip(got, x, strict=True)) for x in zip(*got.values(),
                                                                           strict=True))
    assert depth[0] > 0.005  # the coach's feet go under the floor ...
    assert all(depth[c] < 0.001 for c in range(1, 6))  # ... every constraint holds them on it
    # 1 and 2: the foot follows its coach horizontally (it slides); 3-5: it stays put
    assert slide[1] > 0.002 and slide[2] > 0.002
    assert all(slide[c] < 0.0005 for c in (3, 4, 5))
    assert all(turn[c] < 0.3 * min(turn[1], turn[2]) for c in (3, 4, 5))  # heading held
    # 1 keeps its coach's orientation; 2-5 roll the support basis towards the floor's level
    assert roll[1] == pytest.approx(1.0, abs=0.02)
    assert all(roll[c] < 0.7 for c in (2, 3, 4, 5))
    with pytest.raises(FreewalkError, match="constraint"):
        Walker(constraint=6)


def test_walker_steps_keep_feet_planted() -> None:
    w = Walker(vr=1.2)
    sites = []
    for _ in range(240):
        sites.append(w.step(1 / 60).sites)
    s = np.array(sites).reshape(-1, 2, 4, 3)
    low = s[..., 2].min(axis=-1)
    held = (low[:-1] < 0.001) & (low[1:] < 0.001)
    disp = np.linalg.norm(np.diff(s[..., :2], axis=0), axis=-1).min(axis=-1)
    assert disp[held].mean() < 0.5e-3
    assert s[..., 2].min() > -0.002


def test_a_stepped_walker_meets_the_contact_targets_on_a_curve() -> None:
    # the designer's and crowds' code path: frame by frame, the high/low-divergence modes
    from freewalk.paths import Path
    from freewalk.walking.clip import record

    r = contact_measures(record(Walker(vr=1.8, path=Path.circle(2.0)), 5.0))
    assert r.contact_frames > 200
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0
    assert r.penetration_mm <= 1.0 and r.coach_rmse_deg <= 5.0


def test_bad_floors(tmp_path: FsPath) -> None:
    with pytest.raises(FloorError, match="hole"):
        GridFloor(0.0, 0.0, 0.5, np.array([[0.0, np.nan], [0.0, 0.0]]))
    f = tmp_path / "f.json"
    f.write_text(json.dumps({"x0": 0, "y0": 0, "spacing": 0.5, "z": [[0, 0], [0, None]]}))
    with pytest.raises(FloorError):
        load_floor(f)
    g = tmp_path / "g.npz"
    np.savez(g, x=np.arange(3.0), y=np.arange(2.0), z=np.zeros((2, 3)))
    floor = load_floor(g)
    assert floor.height(np.array([1.5, 0.5])) == pytest.approx(0.0)
    # the CLI: one line, non-zero, no file
    out = tmp_path / "w.npz"
    assert main(["walk", "--constraint", "5", "--floor", str(f), "-o", str(out)]) == 2
    assert main(["walk", "--constraint", "3", "--floor", str(g), "-o", str(out)]) == 2
    assert not out.exists()


def test_npz_has_sites_and_support(tmp_path: FsPath) -> None:
    out = tmp_path / "w.npz"
    assert main(["walk", "--vr", "1.2", "--duration", "2", "--style", "proud",
                 "-o", str(out)]) == 0
    d = np.load(out)
    assert d["sites"].shape == (120, 8, 3)
    assert list(d["site_names"]) == ["LeftHeel", "LeftBase", "LeftToe", "LeftExtremity",
                                     "RightHeel", "RightBase", "RightToe", "RightExtremity"]
    assert d["support"].shape == (120, 2)
    assert set(np.unique(d["support"])) <= {0, 1, 2, 3, 4}
    assert list(d["support_names"]) == ["none", "heel", "base", "toe", "extremity"]


def test_corrected_legs_move_smoothly_on_ordinary_paths() -> None:
    from freewalk.paths import Path

    for path in (Path.line(), Path.circle(3.0)):
        m = walk_clip(4.0, 60, vr=parse_schedule(1.2), path=path)
        q = np.degrees(_leg_angles(m))
        # the largest change of a corrected leg angle between two frames at 60 fps
        assert np.abs(np.diff(q, axis=0)).max() < 25.0


@pytest.mark.parametrize("style", ["tired", "proud", "brisk", "limp_left", "sneaking"])
def test_every_style_keeps_its_feet_and_its_personality(style: str) -> None:
    # issue 4's targets with constraint 3 for each shipped style, on the tight circle at a
    # moderate speed and on the line at a fast one (bench/bench_contact.py runs them all)
    from freewalk.paths import Path

    for path, vr in ((Path.circle(2.0), 1.0), (Path.line(), 1.8)):
        m = walk_clip(6.0, 60, vr=parse_schedule(vr), path=path, style=style, constraint=3)
        r = contact_measures(m)
        assert r.sliding_mean_mm <= 0.5, (style, path, r)
        assert r.sliding_max_mm <= 2.0, (style, path, r)
        assert r.penetration_mm <= 1.0, (style, path, r)
        assert r.coach_rmse_deg <= 5.0, (style, path, r)


def test_a_crouched_fast_turn_keeps_the_toes_planted() -> None:
    # sneaking (a crouch) at VR 2.5 on the tight circle: the foot pitches and rolls onto its
    # toes, and its toe segment turns away from the foot's long axis (the leg has no subtalar
    # joint). Its extremity must still come down where it was laid, not slip the toe.
    r = contact_measures(_crouched_fast_turn())
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0, r
    assert r.penetration_mm <= 1.0, r


def _crouched_fast_turn() -> Motion:
    from freewalk.paths import Path

    return walk_clip(6.0, 60, vr=parse_schedule(2.5), path=Path.circle(2.0), style="sneaking",
                     constraint=3)


@pytest.mark.xfail(strict=True, reason="issue 10: the planned correction keeps this walk 6.7 "
                   "deg from its coach (4.93 with the per-frame correction it replaced); "
                   "see docs/correction.md")
def test_a_crouched_fast_turn_keeps_its_coach() -> None:
    # its coach's feet sink 50-117 mm under the floor and slide 10-17 cm in each stance
    assert contact_measures(_crouched_fast_turn()).coach_rmse_deg <= 5.0


def test_mandatory_support_ranges_put_the_feet_on_the_floor(tmp_path: FsPath) -> None:
    # 5.1 E's option: a mandatory cycle range to support or balance. limp_left's coach lands
    # its feet late (above the floor for much of the walk motor's support state); with
    # --supports phases every frame of a support state has the foot on the floor, and no
    # frame of a balance state has it in contact.
    def lowest(m: Motion) -> FloatArray:
        low: FloatArray = m.pose.sites.reshape(m.frames, 2, 4, 3)[..., 2].min(axis=-1)
        return low

    free = walk_clip(6.0, 60, vr=parse_schedule(1.0), style="limp_left", constraint=3)
    assert (lowest(free)[free.pose.support] > 0.01).sum() > 100  # requests: off the floor
    m = walk_clip(6.0, 60, vr=parse_schedule(1.0), style="limp_left", constraint=3,
                  phases=True)
    assert np.array_equal(m.pose.contact, m.pose.support)
    assert lowest(m)[m.pose.support].max() < 0.001
    r = contact_measures(m)
    assert r.sliding_mean_mm <= 0.5 and r.sliding_max_mm <= 2.0 and r.penetration_mm <= 1.0
    out = tmp_path / "w.npz"
    assert main(["walk", "--vr", "1.0", "--duration", "2", "--style", "limp_left",
                 "--supports", "phases", "-o", str(out)]) == 0
    d = np.load(out)
    assert np.array_equal(d["contact"], d["in_support"])
    with pytest.raises(SystemExit) as exc:
        main(["walk", "--supports", "always", "-o", str(tmp_path / "x.npz")])
    assert exc.value.code == 2 and not (tmp_path / "x.npz").exists()


@pytest.mark.parametrize("style", [None, "tired"])
def test_a_landing_foot_comes_down_where_its_coach_does(style: str | None) -> None:
    # At heel strike the corrected foot moves no further than the coach's own foot does in
    # that frame: a foot held clear of the floor at the end of the swing is lifted straight
    # up, not carried forward and then pulled back onto its anchor (that snapped the default
    # gait's foot back by 39-43 mm at every landing at VR 1.0, tired's by 97-101 mm).
    kw: dict[str, Any] = {"vr": parse_schedule(1.0), "style": style}
    m = walk_clip(6.0, 60, constraint=3, **kw)
    coach = walk_clip(6.0, 60, constraint=0, **kw)

    def step(clip: Motion) -> FloatArray:
        s = clip.pose.sites.reshape(clip.frames, 2, 4, 3)[..., :2]
        moved: FloatArray = np.linalg.norm(np.diff(s, axis=0), axis=-1).max(axis=-1)  # (F - 1, 2)
        return moved

    lands = m.pose.contact[1:] & ~m.pose.contact[:-1]
    lands[:30] = False  # after the start-up
    assert lands.sum() >= 8
    excess = (step(m) - step(coach))[lands]
    assert excess.max() < 0.01, excess


def test_a_foot_on_the_floor_rests_on_its_sole() -> None:
    # sneaking on the tight circle: the crouched knee's axis is tilted, and the coach's foot
    # lands rolled by about 12 deg. Held where it landed, it stood on its edge by 10-12 deg
    # through the support; now, once a landed foot has been rolled level (ROLL_EASE), it lies
    # level across on the floor (the subtalar joint, foot inversion, does it).
    from freewalk.model.skeleton import JOINT_INDEX
    from freewalk.paths import Path
    from freewalk.walking.supports import ROLL_EASE

    kw: dict[str, Any] = {"vr": parse_schedule(2.5), "path": Path.circle(2.0),
                          "style": "sneaking"}
    m = walk_clip(6.0, 60, constraint=3, **kw)
    coach = walk_clip(6.0, 60, constraint=0, **kw)
    feet = [JOINT_INDEX["LeftFoot"], JOINT_INDEX["RightFoot"]]

    def roll(clip: Motion) -> FloatArray:
        rolled: FloatArray = np.degrees(np.arcsin(clip.pose.rotations[:, feet, 2, 1]))  # (F, 2)
        return rolled

    c = m.pose.contact
    settled = np.zeros_like(c)
    run = np.zeros(2)
    for f in range(m.frames):  # frames of contact since its start
        run = np.where(c[f], run + 1, 0)
        settled[f] = run > ROLL_EASE * 60 + 1
    settled[:30] = False
    assert settled.sum() > 150  # settled supports over 5 s (2 x 17 supports at VR 2.5)
    landed = c[1:] & ~c[:-1]
    assert np.abs(roll(coach)[1:][landed]).min() > 6.0  # the coach lands rolled (6.5-12)
    assert np.abs(roll(m)[settled]).max() < 3.0
