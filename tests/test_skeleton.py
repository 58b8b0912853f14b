"""The standard skeleton against the reference body proportions, and batched FK against a
second, loop-based implementation of the chain rule."""

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.errors import ParameterError
from freewalk.model.motor import free_gait
from freewalk.model.pose import local_rotations, root_offset
from freewalk.model.rotations import rot_x, rot_y, rot_z
from freewalk.model.skeleton import (
    JOINT_INDEX,
    JOINTS,
    PARENTS,
    forward_kinematics,
    make_skeleton,
    site_positions,
)
from freewalk.model.trajectories import evaluate, load_table

H = 1.8


def rest_positions(height: float) -> FloatArray:
    skel = make_skeleton(height)
    rot = np.broadcast_to(np.eye(3), (21, 3, 3))
    pos, _ = forward_kinematics(skel, rot, np.array([0, 0, skel.spine_height]))
    return pos


def test_joint_names_and_parents() -> None:
    assert len(JOINTS) == 21 and JOINTS[0] == "Hips"
    assert all(p < i for i, p in enumerate(PARENTS) if i)


@pytest.mark.parametrize(
    ("joint", "fraction"),
    [("LeftUpLeg", 0.530), ("LeftLeg", 0.285), ("LeftFoot", 0.039), ("RightFoot", 0.039),
     ("LeftArm", 0.818), ("Head", 0.870), ("Hips", 0.58)],
)
def test_rest_heights_follow_reference_proportions(joint: str, fraction: float) -> None:
    assert rest_positions(H)[JOINT_INDEX[joint], 2] == pytest.approx(fraction * H)


def test_segment_lengths_and_widths() -> None:
    p = rest_positions(H)
    j = JOINT_INDEX
    d: Callable[[str, str], np.floating[Any]] = lambda a, b: np.linalg.norm(p[j[a]] - p[j[b]])  # noqa: E731
    assert d("LeftUpLeg", "LeftLeg") == pytest.approx(0.245 * H)
    assert d("LeftLeg", "LeftFoot") == pytest.approx(0.246 * H)
    assert d("LeftArm", "LeftForeArm") == pytest.approx(0.186 * H)
    assert d("LeftForeArm", "LeftHand") == pytest.approx(0.146 * H)
    assert d("LeftArm", "RightArm") == pytest.approx(0.259 * H)
    assert p[j["LeftUpLeg"], 1] > 0 > p[j["RightUpLeg"], 1]  # y is to the left
    assert make_skeleton(H).leg_length == pytest.approx(0.53 * H)


def test_fk_matches_loop_implementation() -> None:
    rng = np.random.default_rng(3)
    skel = make_skeleton(H)
    ang = rng.normal(0, 40, (2, 3, 21, 3))
    rot = rot_z(ang[..., 0]) @ rot_x(ang[..., 1]) @ rot_y(ang[..., 2])
    root = rng.normal(0, 1, (2, 3, 3))
    pos, world = forward_kinematics(skel, rot, root)
    for a in range(2):
        for b in range(3):
            # 4x4 homogeneous transforms, multiplied along each chain from the root
            for j in range(21):
                chain = []
                k = j
                while k >= 0:
                    chain.append(k)
                    k = PARENTS[k]
                m = np.eye(4)
                for k in reversed(chain):
                    t = np.eye(4)
                    t[:3, :3] = rot[a, b, k]
                    t[:3, 3] = root[a, b] if k == 0 else skel.offsets[k]
                    m = m @ t
                np.testing.assert_allclose(pos[a, b, j], m[:3, 3], atol=1e-12)
                np.testing.assert_allclose(world[a, b, j], m[:3, :3], atol=1e-12)


def test_hip_flexion_moves_the_knee_forward() -> None:
    skel = make_skeleton(H)
    table = load_table("boulic1990")
    g = free_gait(1.2)
    tr = evaluate(table, np.array([0.9]), g.vr_shape)  # left hip flexed ~25 deg
    rot = local_rotations(skel, tr, g.lcr_width, g.foot_angle)
    pos, _ = forward_kinematics(skel, rot, root_offset(skel, tr))
    j = JOINT_INDEX
    thigh = pos[0, j["LeftLeg"]] - pos[0, j["LeftUpLeg"]]
    assert thigh[0] > 0  # knee ahead of the hip
    angle = np.degrees(np.arctan2(thigh[0], -thigh[2]))
    # the thigh against the vertical: hip flexion less the anterior tilt (= -paper tilt)
    assert angle == pytest.approx(tr["hip_flexion"][0, 0] + tr["pelvis_tilt"][0], abs=1.5)


def test_bad_height() -> None:
    for bad in (0.4, 2.6, np.nan):
        with pytest.raises(ParameterError, match=r"height=.*\[0.5, 2.5\]"):
            make_skeleton(bad)


def test_fk_update_recomputes_only_the_given_joints() -> None:
    """Updating a leg in place gives the full computation's result, and leaves the other
    joints as they were (also through a non-contiguous result, written back)."""
    rng = np.random.default_rng(5)
    skel = make_skeleton(H)
    ang = rng.normal(0, 40, (4, 21, 3))
    rot = rot_z(ang[..., 0]) @ rot_x(ang[..., 1]) @ rot_y(ang[..., 2])
    root = rng.normal(0, 1, (4, 3))
    pos, world = forward_kinematics(skel, rot, root)
    leg = tuple(JOINT_INDEX["Left" + n] for n in ("UpLeg", "Leg", "Foot", "ToeBase"))
    changed = rot.copy()
    changed[:, list(leg)] = rot_y(rng.normal(0, 30, (4, 4)))
    want_pos, want_rot = forward_kinematics(skel, changed, root)
    forward_kinematics(skel, changed, root, (pos, world, leg))
    np.testing.assert_allclose(pos, want_pos, atol=1e-12)
    np.testing.assert_allclose(world, want_rot, atol=1e-12)
    # every other row of a larger result: a strided view, updated through a copy
    big_pos, big_rot = np.zeros((8, 21, 3)), np.zeros((8, 21, 3, 3))
    big_pos[::2], big_rot[::2] = forward_kinematics(skel, rot, root)
    forward_kinematics(skel, changed, root, (big_pos[::2], big_rot[::2], leg))
    np.testing.assert_allclose(big_pos[::2], want_pos, atol=1e-12)
    np.testing.assert_allclose(big_rot[::2], want_rot, atol=1e-12)
    assert not big_pos[1::2].any() and not big_rot[1::2].any()


def test_site_positions_are_the_foot_offsets_turned_by_their_joint() -> None:
    skel = make_skeleton(H)
    rng = np.random.default_rng(6)
    ang = rng.normal(0, 40, (3, 21, 3))
    rot = rot_z(ang[..., 0]) @ rot_x(ang[..., 1]) @ rot_y(ang[..., 2])
    pos, world = forward_kinematics(skel, rot, rng.normal(0, 1, (3, 3)))
    sites = site_positions(skel, pos, world)
    idx, offs = skel.site_offsets()
    for k, (j, off) in enumerate(zip(idx, offs, strict=True)):
        for r in range(3):
            np.testing.assert_allclose(sites[r, k], pos[r, j] + world[r, j] @ off, atol=1e-12)
    # the heel is a quarter foot behind and an ankle height below the ankle at rest
    rest = np.broadcast_to(np.eye(3), (21, 3, 3))
    p0, w0 = forward_kinematics(skel, rest, np.zeros(3))
    heel = site_positions(skel, p0, w0)[0] - p0[JOINT_INDEX["LeftFoot"]]
    np.testing.assert_allclose(heel, [-0.152 / 4 * H, 0.0, -0.039 * H], atol=1e-12)


def test_local_rotations_follow_the_documented_mapping() -> None:
    """Each joint's rotation against its product of axis rotations (freewalk.model.pose's table),
    built here with freewalk.model.rotations, and the coach hip against the thigh it must hold."""
    from reference_ik import leg_rotations

    from freewalk.model.pose import coach_legs, hip_adduction

    skel = make_skeleton(1.0)
    g = free_gait(np.array([0.4, 1.3, 2.4]))
    table = load_table("calibrated")
    tr = evaluate(table, np.array([0.1, 0.45, 0.8]), g.vr_shape)
    styled = {k: 1.2 * v + 3.0 for k, v in tr.items()}
    turn = np.array([[0.1, -0.2], [0.0, 0.3], [-0.4, 0.0]])
    rot = local_rotations(skel, styled, g.lcr_width, g.foot_angle, tr, turn=turn)
    q = coach_legs(skel, styled, g.lcr_width, g.foot_angle, turn=turn)
    j = JOINT_INDEX
    for r in range(3):
        t = {k: v[r] for k, v in styled.items()}
        ref = {k: v[r] for k, v in tr.items()}
        pelvis = rot_z(t["pelvis_torsion"]) @ rot_x(-t["pelvis_list"]) @ rot_y(-t["pelvis_tilt"])
        ref_pelvis = (rot_z(ref["pelvis_torsion"]) @ rot_x(-ref["pelvis_list"])
                      @ rot_y(-ref["pelvis_tilt"]))
        np.testing.assert_allclose(rot[r, j["Hips"]], pelvis, atol=1e-12)
        np.testing.assert_allclose(rot[r, j["Spine"]], ref_pelvis.T, atol=1e-12)
        np.testing.assert_allclose(rot[r, j["Chest"]], rot_z(t["thorax_torsion"]), atol=1e-12)
        np.testing.assert_allclose(rot[r, j["Neck"]], rot_z(-t["thorax_torsion"]), atol=1e-12)
        np.testing.assert_allclose(rot[r, j["Head"]], np.eye(3), atol=0)
        legs = leg_rotations(q[r])
        add = float(hip_adduction(skel, g.lcr_width[r]))
        for k, (side, s) in enumerate((("Left", 1.0), ("Right", -1.0))):
            np.testing.assert_allclose(rot[r, j[side + "Arm"]],
                                       rot_y(-t["shoulder_flexion"][k]), atol=1e-12)
            np.testing.assert_allclose(rot[r, j[side + "ForeArm"]],
                                       rot_y(-t["elbow_flexion"][k]), atol=1e-12)
            for name, m in zip(("UpLeg", "Leg", "Foot", "ToeBase"), legs, strict=True):
                np.testing.assert_allclose(rot[r, j[side + name]], m[k], atol=1e-12)
            # the thigh in the body frame: tilted pelvis, adduction, flexion, opening + turn
            thigh = (rot_y(-t["pelvis_tilt"]) @ rot_x(-s * add) @ rot_y(-t["hip_flexion"][k])
                     @ rot_z(s * g.foot_angle[r] + np.degrees(turn[r, k])))
            np.testing.assert_allclose(pelvis @ rot[r, j[side + "UpLeg"]], thigh, atol=1e-12)
            np.testing.assert_allclose(np.degrees(q[r, k, 3:6]),
                                       [t["knee_flexion"][k], t["ankle_flexion"][k],
                                        t["toe_flexion"][k]], atol=1e-12)
