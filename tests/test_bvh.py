"""BVH export checked by independent clients: Blender's own BVH importer (the ``bpy`` module,
in a subprocess), the pybvh parser, and scipy's Euler angles; plus bad outputs.

The expected values are recomputed here from the clip's own arrays (positions, local
rotations) with the documented conventions, never with the writer's helpers:
file axes (X, Y, Z) = freewalk (x, z, -y); rotation channels Yrotation Xrotation Zrotation,
R = Ry @ Rx @ Rz (intrinsic, scipy's "YXZ")."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path as FsPath
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from freewalk.checks import FloatArray
from freewalk.errors import OutputError, ParameterError
from freewalk.io import bvh as bvh_module
from freewalk.io.bvh import euler_angles, write_bvh
from freewalk.model.skeleton import END_SITES, JOINT_INDEX, JOINTS, PARENTS
from freewalk.paths import Path
from freewalk.walking.clip import Motion, walk_clip
from freewalk.walking.schedule import Schedule

# freewalk world (z up) -> file (Y up): X = x, Y = z, Z = -y.
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
CHANNELS = ["Y", "X", "Z"]
BLENDER_JOINTS = ("LeftFoot", "RightHand", "Head")
BLENDER_FRAMES = (0, 17, 60, 150)  # and the last one


@pytest.fixture(scope="module")
def clip() -> Motion:
    # A circle of radius 1 m: the heading passes 180 degrees after about 2.4 s. The writer is
    # under test, so the legs are the coach's (constraint 0): on so tight a circle the support
    # correction twists the stance hip fast at push-off (docs/correction.md).
    return walk_clip(3.0, 60, vr=Schedule.constant(1.4), path=Path.circle(1.0), constraint=0)


@pytest.fixture(scope="module")
def bvh_file(clip: Motion, tmp_path_factory: pytest.TempPathFactory) -> FsPath:
    out = write_bvh(clip, tmp_path_factory.mktemp("bvh") / "walk.bvh")
    assert isinstance(out, FsPath) and out.is_file()
    return out


def expected_angles(local: FloatArray) -> FloatArray:
    """(F, J, 3) degrees from scipy, in the file's axes, wrapped to (-180, 180]."""
    in_file = C @ local @ C.T
    flat = Rotation.from_matrix(in_file.reshape(-1, 3, 3)).as_euler("YXZ", degrees=True)
    angles: FloatArray = flat.reshape(*local.shape[:-2], 3)
    return angles


def wrapped(deg: FloatArray) -> FloatArray:
    return (deg + 180.0) % 360.0 - 180.0


def world_end_sites(motion: Motion) -> dict[str, FloatArray]:
    """(F, 3) world position of each End Site, from the clip's world rotations."""
    pose = motion.pose
    return {
        name: pose.positions[:, JOINT_INDEX[name]]
        + pose.rotations[:, JOINT_INDEX[name]] @ motion.skeleton.end_site(name)
        for name in END_SITES
    }


# --------------------------------------------------------------------------- Blender

BLENDER_SCRIPT = r"""
import json, sys
import bpy

path, frames = sys.argv[1], [int(f) for f in sys.argv[2].split(",")]
bpy.ops.wm.read_factory_settings(use_empty=True)
result = bpy.ops.import_anim.bvh(filepath=path, frame_start=1, update_scene_fps=True)
scene = bpy.context.scene
arms = [o for o in scene.objects if o.type == "ARMATURE"]
arm = arms[0]
action = arm.animation_data.action
out = {
    "result": sorted(result),
    "armatures": len(arms),
    "bones": [b.name for b in arm.data.bones],
    "parents": {b.name: (b.parent.name if b.parent else None) for b in arm.data.bones},
    "fps": scene.render.fps / scene.render.fps_base,
    "frame_range": list(action.frame_range),
    "heads": {},
    "tails": {},
}
for f in frames:
    scene.frame_set(1 + f)  # BVH frame f is Blender frame frame_start + f
    mw = arm.matrix_world
    out["heads"][f] = {b.name: list(mw @ b.head) for b in arm.pose.bones}
    out["tails"][f] = {b.name: list(mw @ b.tail) for b in arm.pose.bones}
print("FREEWALK_JSON " + json.dumps(out))
"""


def test_blender_import_matches_freewalk_world(clip: Motion, bvh_file: FsPath) -> None:
    if importlib.util.find_spec("bpy") is None:
        pytest.fail(
            "the bpy module (Blender 5.0.1 as a Python module) is required for the BVH "
            "export test and is not installed: pip install 'freewalk[blender]' "
            "(or pip install bpy==5.0.1, Python 3.11)"
        )
    frames = (*BLENDER_FRAMES, clip.frames - 1)
    run = subprocess.run(
        [sys.executable, "-c", BLENDER_SCRIPT, str(bvh_file), ",".join(map(str, frames))],
        capture_output=True, text=True, timeout=600, check=False,
    )
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith("FREEWALK_JSON ")]
    assert run.returncode == 0 and lines, (
        f"Blender import failed (exit {run.returncode}):\n{run.stdout[-3000:]}\n"
        f"{run.stderr[-3000:]}"
    )
    got = json.loads(lines[-1].removeprefix("FREEWALK_JSON "))
    assert got["result"] == ["FINISHED"] and got["armatures"] == 1
    assert got["bones"] == list(JOINTS)
    assert got["parents"] == {
        name: (JOINTS[p] if p >= 0 else None) for name, p in zip(JOINTS, PARENTS, strict=True)
    }
    assert got["fps"] == pytest.approx(clip.fps, rel=1e-9)
    assert got["frame_range"] == [1.0, float(clip.frames)]
    sites = world_end_sites(clip)
    for f in frames:
        heads = got["heads"][str(f)]
        for name in BLENDER_JOINTS:
            np.testing.assert_allclose(
                heads[name], clip.positions[f, JOINT_INDEX[name]], rtol=0, atol=1e-3,
                err_msg=f"{name} at frame {f}",
            )
        # Every joint, and the tips of the leaf bones (the End Sites), to the millimetre.
        all_heads = np.array([heads[name] for name in JOINTS])
        np.testing.assert_allclose(all_heads, clip.positions[f], rtol=0, atol=1e-3)
        for name, site in sites.items():
            np.testing.assert_allclose(got["tails"][str(f)][name], site[f], rtol=0, atol=1e-3)
    # Upright: the head is well above the feet in Blender's z.
    f0 = got["heads"]["0"]
    assert f0["Head"][2] - f0["LeftFoot"][2] > 1.0


# --------------------------------------------------------------------------- pybvh


def read_pybvh(path: FsPath) -> Any:
    """The file as parsed by pybvh (a required client: missing, the test fails)."""
    try:
        import pybvh
    except ImportError:
        pytest.fail("the pybvh parser is required for the BVH tests: pip install "
                    "'freewalk[blender]' (or pip install pybvh==0.9.0)")
    return pybvh.read_bvh_file(path, world_up="+y")


def test_pybvh_reads_hierarchy_and_channels(clip: Motion, bvh_file: FsPath) -> None:
    b = read_pybvh(bvh_file)
    assert b.frame_count == clip.frames
    assert b.frame_time == pytest.approx(1.0 / clip.fps, rel=1e-9)
    assert b.joint_names == list(JOINTS)
    nodes = {n.name: n for n in b.nodes if not n.is_end_site()}
    for j, name in enumerate(JOINTS):
        node = nodes[name]
        parent = node.parent.name if node.parent is not None else None
        assert parent == (JOINTS[PARENTS[j]] if PARENTS[j] >= 0 else None)
        np.testing.assert_allclose(node.offset, C @ clip.skeleton.offsets[j], atol=1e-9)
        assert list(node.rot_channels) == CHANNELS
    assert list(b.root.pos_channels) == ["X", "Y", "Z"]
    ends = {n.parent.name: n for n in b.nodes if n.is_end_site()}
    assert set(ends) == set(END_SITES)
    for name, node in ends.items():
        np.testing.assert_allclose(node.offset, C @ clip.skeleton.end_site(name), atol=1e-9)

    # Channel values: the root position and every joint's three angles.
    np.testing.assert_allclose(b.root_pos, clip.positions[:, 0] @ C.T, rtol=0, atol=1e-6)
    angles = np.degrees(b.joint_angles)
    expect = expected_angles(clip.pose.local)
    assert np.abs(wrapped(angles - expect)).max() < 1e-5
    # Unwrapped over frames: no jumps, and the root's yaw goes on past 180 degrees.
    assert np.abs(np.diff(angles, axis=0)).max() < 30.0
    assert angles[-1, 0, 0] > 180.0

    # pybvh's own forward kinematics lands on freewalk's joints and segment ends.
    np.testing.assert_allclose(b.joint_positions(), clip.positions @ C.T, rtol=0, atol=1e-5)
    nodes_pos = b.node_positions()
    index = {n.parent.name: i for i, n in enumerate(b.nodes) if n.is_end_site()}
    for name, site in world_end_sites(clip).items():
        np.testing.assert_allclose(nodes_pos[:, index[name]], site @ C.T, rtol=0, atol=1e-5)


def test_file_text(clip: Motion, bvh_file: FsPath) -> None:
    text = bvh_file.read_text(encoding="ascii")
    lines = [ln.strip() for ln in text.splitlines()]
    assert lines[0] == "HIERARCHY" and lines[1] == "ROOT Hips"
    assert "CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation" in lines
    assert lines.count("CHANNELS 3 Yrotation Xrotation Zrotation") == len(JOINTS) - 1
    assert lines.count("End Site") == len(END_SITES)
    m = lines.index("MOTION")
    assert lines[m + 1] == f"Frames: {clip.frames}"
    key, value = lines[m + 2].split(":")
    assert key == "Frame Time"
    assert abs(float(value) * clip.fps - 1.0) < 1e-9
    rows = lines[m + 3:]
    assert len(rows) == clip.frames
    assert {len(r.split()) for r in rows} == {6 + 3 * (len(JOINTS) - 1)}
    assert text.endswith("\n") and "nan" not in text.lower()


@pytest.mark.parametrize("fps", [24.0, 29.97, 60.0, 120.0])
def test_frame_time_parses_back(fps: float, tmp_path: FsPath) -> None:
    m = walk_clip(0.5, fps, vr=Schedule.constant(1.0))
    text = write_bvh(m, tmp_path / "a.bvh").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("Frame Time:"))
    assert abs(float(line.split(":")[1]) * fps - 1.0) < 1e-9


# --------------------------------------------------------------------------- Euler angles


@pytest.mark.parametrize("order", ["XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"])
def test_euler_angles_against_scipy(order: str) -> None:
    rot = Rotation.random(2000, random_state=7)
    got = euler_angles(rot.as_matrix().reshape(40, 50, 3, 3), order).reshape(-1, 3)
    assert np.abs(wrapped(got - rot.as_euler(order, degrees=True))).max() < 1e-9
    back = Rotation.from_euler(order, got, degrees=True).as_matrix()
    np.testing.assert_allclose(back, rot.as_matrix(), atol=1e-12)


@pytest.mark.parametrize("middle", [90.0, -90.0, 90.0 - 1e-6, -90.0 + 1e-9, 90.0 - 1e-3])
def test_euler_angles_near_gimbal_lock(middle: float) -> None:
    truth = np.array([[30.0, middle, 50.0], [-170.0, middle, 175.0]])
    mat = Rotation.from_euler("YXZ", truth, degrees=True).as_matrix()
    got = euler_angles(mat, "YXZ")
    assert np.isfinite(got).all()
    back = Rotation.from_euler("YXZ", got, degrees=True).as_matrix()
    np.testing.assert_allclose(back, mat, atol=1e-7)


def test_continuous_through_gimbal_lock_and_turns(clip: Motion, tmp_path: FsPath) -> None:
    """A root that spins (yaw 0..1080 degrees) while its middle angle sits exactly at +-90
    (gimbal lock) for runs of frames, and an arm whose middle angle swings past +-90: the
    file's angles still give the matrices, and they are continuous, over several chunks."""
    f = clip.frames
    t = np.linspace(0.0, 1.0, f)
    swing = 120.0 * np.sin(4 * np.pi * t)
    spins = {}
    for j, middle in ((0, np.clip(swing, -90.0, 90.0)), (JOINT_INDEX["LeftArm"], swing)):
        truth = np.stack([1080.0 * t, middle, 40.0 + 200.0 * t], axis=-1)
        spins[j] = Rotation.from_euler("YXZ", truth, degrees=True).as_matrix()
    assert (np.abs(swing) >= 90.0).sum() > 20
    local = clip.pose.local.copy()
    for j, spin in spins.items():
        local[:, j] = C.T @ spin @ C  # world-axes matrix whose file-axes angles are `truth`
    motion = dataclasses.replace(clip, pose=dataclasses.replace(clip.pose, local=local))
    mp = pytest.MonkeyPatch()
    mp.setattr(bvh_module, "CHUNK_FRAMES", 37)
    try:
        out = write_bvh(motion, tmp_path / "spin.bvh")
    finally:
        mp.undo()
    angles = np.degrees(read_pybvh(out).joint_angles)
    for j, spin in spins.items():
        back = Rotation.from_euler("YXZ", angles[:, j], degrees=True).as_matrix()
        np.testing.assert_allclose(back, spin, atol=1e-6)
        step = np.abs(np.diff(angles[:, j], axis=0)).max(axis=0)
        assert (step < 10.0).all(), step
        assert angles[-1, j, 0] == pytest.approx(1080.0, abs=1e-4)


# --------------------------------------------------------------------------- outputs


def test_progress_per_chunk(
    clip: Motion, tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(bvh_module, "CHUNK_FRAMES", 64)
    calls: list[tuple[int, int]] = []
    write_bvh(clip, tmp_path / "p.bvh", progress=lambda d, n: calls.append((d, n)))
    assert calls == [(min(k + 64, clip.frames), clip.frames) for k in range(0, clip.frames, 64)]


def test_chunked_file_equals_single_chunk(
    clip: Motion, bvh_file: FsPath, tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(bvh_module, "CHUNK_FRAMES", 7)
    assert write_bvh(clip, tmp_path / "c.bvh").read_bytes() == bvh_file.read_bytes()


@pytest.mark.parametrize("name", ["walk.txt", "walk", "walk.bvh.tmp", "walk.glb"])
def test_unknown_extension(clip: Motion, tmp_path: FsPath, name: str) -> None:
    with pytest.raises(OutputError, match="extension"):
        write_bvh(clip, tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_missing_or_bad_folder(clip: Motion, tmp_path: FsPath) -> None:
    with pytest.raises(OutputError, match="does not exist"):
        write_bvh(clip, tmp_path / "nowhere" / "walk.bvh")
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError):
        write_bvh(clip, tmp_path / "file" / "walk.bvh")
    (tmp_path / "dir.bvh").mkdir()
    with pytest.raises(OutputError, match="folder"):
        write_bvh(clip, tmp_path / "dir.bvh")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.bvh", "file"]


def test_unwritable_folder(clip: Motion, tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch) -> None:
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    if os.geteuid() == 0:  # root writes anywhere: make the folder read-only to the check
        real = os.access
        monkeypatch.setattr(
            "freewalk.io.atomic.os.access",
            lambda p, mode: False if FsPath(p) == ro and mode & os.W_OK else real(p, mode),
        )
    try:
        with pytest.raises(OutputError, match="not writable"):
            write_bvh(clip, ro / "walk.bvh")
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o755)


def test_failure_mid_write_leaves_no_partial_file(
    clip: Motion, tmp_path: FsPath, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(bvh_module, "CHUNK_FRAMES", 50)
    target = tmp_path / "walk.bvh"

    def boom(done: int, total: int) -> None:
        if done > 50:
            raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        write_bvh(clip, target, progress=boom)
    assert list(tmp_path.iterdir()) == []
    # An existing file is left as it was.
    target.write_text("old")
    with pytest.raises(RuntimeError):
        write_bvh(clip, target, progress=boom)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.bvh"]


def test_non_finite_motion_is_refused(clip: Motion, tmp_path: FsPath) -> None:
    local = clip.pose.local.copy()
    local[5, 3, 0, 0] = np.nan
    bad = dataclasses.replace(clip, pose=dataclasses.replace(clip.pose, local=local))
    with pytest.raises(ParameterError, match="finite"):
        write_bvh(bad, tmp_path / "walk.bvh")
    assert list(tmp_path.iterdir()) == []


def test_ten_minutes_export_writes_every_frame(tmp_path: FsPath) -> None:
    # (its time is bench/bench_export_bvh.py's figure, not a test's.) The writer is under
    # test, so the legs are the coach's (constraint 0, as the module's clip): the default
    # constraint's ten minutes took 20 s of CPU to plan and correct, the writer 0.4 s
    m = walk_clip(600.0, 60, vr=Schedule.constant(1.4), constraint=0)
    assert m.frames == 36000
    out = write_bvh(m, tmp_path / "long.bvh")
    with out.open() as fh:
        lines = [ln.strip() for ln in fh]
    at = lines.index("MOTION")
    assert lines[at + 1] == "Frames: 36000"
    rows = lines[at + 3:]  # (after the Frame Time line)
    assert len(rows) == 36000
    assert {len(r.split()) for r in rows} == {6 + 3 * (len(JOINTS) - 1)}


def test_forward_turns_the_walk_to_the_file_axis(tmp_path: FsPath) -> None:
    # issue 13: --forward +z (glTF's and many engines' convention) for BVH too: the Hips'
    # position channels (the file's X Y Z, Y up) advance along +Z instead of +X
    from freewalk.cli import main

    def hips(extra: list[str]) -> FloatArray:
        out = tmp_path / f"w{len(extra)}.bvh"
        assert main(["walk", "--vr", "1.2", "--duration", "3", "--constraint", "0", "-o",
                     str(out), *extra]) == 0
        rows = out.read_text().split("Frame Time:")[1].strip().splitlines()[1:]
        return np.array([[float(v) for v in r.split()[:3]] for r in rows])

    x, z = hips([]), hips(["--forward", "+z"])
    assert (x[-1] - x[0])[0] > 2.5 and abs((z[-1] - z[0])[0]) < 0.05
    assert (z[-1] - z[0])[2] == pytest.approx((x[-1] - x[0])[0], abs=1e-3)
    np.testing.assert_allclose(z[:, 1], x[:, 1], atol=1e-4)


def test_file_rotations_are_the_change_of_basis_bit_for_bit() -> None:
    # The writer gathers C @ R @ C.T entry by entry; the matrix product is the reference,
    # with exact zeros of both signs (one-axis joints have many) and a reordering of joints.
    rng = np.random.default_rng(3)
    local = rng.normal(size=(40, 21, 3, 3))
    local[rng.random(local.shape) < 0.4] = 0.0
    local[rng.random(local.shape) < 0.2] = -0.0
    joints = rng.permutation(21)[:17]
    c = bvh_module.FILE_FROM_WORLD
    want = c @ local[:, joints] @ c.T
    got = bvh_module._file_rotations(local, joints)
    assert got.shape == want.shape
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    # (the compiled gather reads no index outside the joints it is given)
    for bad in ([21], [-1], [0, 30]):
        with pytest.raises(ParameterError, match="joints"):
            bvh_module._file_rotations(local, np.array(bad))


def _same_bits(got: FloatArray, want: FloatArray) -> bool:
    return bool(np.array_equal(np.asarray(got).view(np.int64), np.asarray(want).view(np.int64)))


# Edges of the kernel's cheap remainder (a tiny negative that rounds to 360 on the way up,
# -360, 720, zeros of both signs) and values beyond it.
WRAP_EDGES = [-1e-14, -0.0, 0.0, -180.0, 180.0, 360.0, 540.0 - 1e-13, 1e-300, 720.0, -360.0,
              179.99999999999997, -180.00000000000003, -540.0, 539.9, -540.0000000000001,
              540.0, 900.0, 1e6, -1e6, 0.5, 90.0, -90.0, 270.0]


def test_angle_wrapping_is_numpys_remainder_bit_for_bit() -> None:
    # The compiled wrapped difference, unwrapping step and distance against NumPy's own
    # formulas (numpy.mod; numpy.unwrap's step), at the edges and beyond them.
    from freewalk.io import angles_kernel as k

    rng = np.random.default_rng(5)
    for d in (np.array(WRAP_EDGES), rng.uniform(-540.0, 900.0, 3000),
              rng.uniform(-300.0, 400.0, 3000)):
        want = (d + 180.0) % 360.0 - 180.0
        assert _same_bits(np.array([k.wrapped(v) for v in d]), want)
        ddmod = np.mod(d - -180.0, 360.0) + -180.0
        np.copyto(ddmod, 180.0, where=(ddmod == -180.0) & (d > 0))
        fix = ddmod - d
        np.copyto(fix, 0.0, where=np.abs(d) < 180.0)
        assert _same_bits(np.array([k.unwrap_step(v) for v in d]), fix)
    x = rng.uniform(-180.0, 360.0, (300, 3))
    y = rng.uniform(-180.0, 360.0, (300, 3))
    want = np.abs((x - y + 180.0) % 360.0 - 180.0).sum(axis=-1)
    assert _same_bits(np.array([k.distance(*a, *b) for a, b in zip(x, y, strict=True)]), want)


def _numpy_continuous(ang: FloatArray) -> FloatArray:
    """The independent reference of AngleStream's steps (2) and (3) on a whole clip's
    principal angles (F, J, 3): NumPy's vectorized formulas, numpy.unwrap itself."""
    alt = ang + np.array([180.0, 0.0, 180.0])
    alt[..., 1] = 180.0 - ang[..., 1]

    def dist(x: FloatArray, y: FloatArray) -> FloatArray:
        return np.asarray(np.abs(np.mod(x - y + 180.0, 360.0) - 180.0).sum(axis=-1))

    switch = np.zeros(ang.shape[:-1], dtype=np.int64)
    switch[1:] = dist(alt[1:], ang[:-1]) < dist(ang[1:], ang[:-1])
    use_alt = np.cumsum(switch, axis=0) % 2 == 1
    chosen = np.where(use_alt[..., None], alt, ang)
    return np.asarray(np.unwrap(chosen, period=360.0, axis=0))


_edge_angle = st.sampled_from([-180.0, 180.0, -90.0, 90.0, 0.0, -0.0, 1e-14, -1e-14,
                               179.99999999999997, -179.99999999999997, 89.99999999999999])


@settings(max_examples=300, deadline=None)
@given(frames=st.integers(1, 40), joints=st.integers(1, 3), seed=st.integers(0, 2**32 - 1),
       edges=st.lists(_edge_angle, min_size=0, max_size=60),
       cuts=st.lists(st.integers(1, 12), min_size=0, max_size=8))
def test_continuous_angles_kernel_is_numpys_formulas_bit_for_bit(
        frames: int, joints: int, seed: int, edges: list[float], cuts: list[int]) -> None:
    # Principal triples (a, c in [-180, 180], b in [-90, 90]) with jumps, edge values
    # planted, fed to the kernel in chunks: the same bits as the whole clip's NumPy formulas.
    from freewalk.io.angles_kernel import continue_angles

    rng = np.random.default_rng(seed)
    ang = rng.uniform(-180.0, 180.0, (frames, joints, 3))
    ang[..., 1] /= 2.0
    walk = np.cumsum(rng.normal(0.0, 40.0, (frames, joints, 3)), axis=0)
    smooth = rng.random((frames, joints, 3)) < 0.6
    ang = np.where(smooth, (walk + 180.0) % 360.0 - 180.0, ang)
    ang[..., 1] = np.clip(ang[..., 1], -90.0, 90.0)
    flat = ang.reshape(-1)
    for e, at in zip(edges, rng.integers(0, flat.size, len(edges)), strict=False):
        flat[at] = e if at % 3 != 1 else np.clip(e, -90.0, 90.0)
    want = _numpy_continuous(ang)
    state = [np.zeros((joints, 3)), np.zeros(joints, dtype=np.int64), np.zeros((joints, 3)),
             np.zeros((joints, 3))]
    bounds = [0, *np.cumsum(cuts)[np.cumsum(cuts) < frames].tolist(), frames]
    parts = []
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        out = np.empty((b - a, joints, 3))
        continue_angles(np.ascontiguousarray(ang[a:b]), a > 0, state[0], state[1], state[2],
                        state[3], out)
        parts.append(out)
    assert _same_bits(np.concatenate(parts), want)


def test_angle_stream_is_numpys_formulas_on_a_clip(clip: Motion) -> None:
    # The whole stream (principal angles, then the compiled steps) on a walk's rotations in
    # chunks of 37 frames: the reference's bits on the same principal angles.
    ix = np.asarray(bvh_module._depth_first(tuple(clip.skeleton.parents)))
    rot = bvh_module._file_rotations(clip.pose.local, ix)
    want = _numpy_continuous(euler_angles(rot))
    stream = bvh_module.AngleStream()
    got = np.concatenate([stream.feed(rot[k:k + 37], final=k + 37 >= clip.frames)[0]
                          for k in range(0, clip.frames, 37)])
    assert np.abs(np.diff(want, axis=0)).max() > 1.0  # the walk turns its joints
    np.testing.assert_allclose(got, want, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("order", ["YXZ", "ZYX", "XZY"])
def test_principal_angles_are_numpys_formulas_bit_for_bit(clip: Motion, order: str) -> None:
    # The compiled gather of the entries and the compiled conversion to degrees against
    # NumPy's expressions on contiguous copies (hypot, arctan2, degrees of the stack): a
    # walk's rotations, random ones, a strided view, and gimbal-locked frames.
    ix = np.asarray(bvh_module._depth_first(tuple(clip.skeleton.parents)))
    walk = bvh_module._file_rotations(clip.pose.local, ix)
    random = Rotation.random(3000, random_state=7).as_matrix().reshape(100, 30, 3, 3)
    i, j, k, e = bvh_module._order_axes(order)
    for r in (walk, random, random[:, ::3]):
        def entry(a: int, b: int, s: float = 1.0, r: FloatArray = r) -> FloatArray:
            return np.ascontiguousarray(s * r[..., a, b])
        cos_b = np.hypot(entry(i, i), entry(i, j))
        want = np.degrees(np.stack([np.arctan2(entry(j, k, -e), entry(k, k)),
                                    np.arctan2(entry(i, k, e), cos_b),
                                    np.arctan2(entry(i, j, -e), entry(i, i))], axis=-1))
        got, lock = bvh_module._euler(r, order)
        assert _same_bits(got, want)
        assert not lock.any()
    locked = Rotation.from_euler(order, [[30.0, 90.0, -40.0], [10.0, -90.0, 5.0]],
                                 degrees=True).as_matrix()
    got, lock = bvh_module._euler(locked, order)
    assert lock.all()
    np.testing.assert_allclose(got[:, 2], 0.0, atol=1e-12)  # the third taken as 0
    back = Rotation.from_euler(order, got, degrees=True).as_matrix()
    np.testing.assert_allclose(back, locked, atol=1e-6)
