"""A game engine loads the exports (issue 13): Debian's Godot 3 imports the GLBs (the default
rig, a rig preset, an in-place loop) and its own skeleton, posed by its AnimationPlayer,
puts every bone where freewalk puts the joint, within 1 mm.

Godot runs headless in two steps: the editor (``godot3 --editor --quit`` under a virtual X
server) imports the assets into ``.import/``; its ``--quit`` can hang after the import is
written, so the test waits for the imported scenes and ends that process group itself. Then
``godot3-server -s check.gd`` loads each imported scene, seeks its animation ``walk`` to the
asked times and prints the bones' world positions (``Skeleton.get_bone_global_pose`` in the
skeleton's global transform). A fresh HOME per run keeps editor state out.

Import settings: ``animation/fps`` = the clip's rate and ``animation/optimizer/enabled=false``
(docs/export.md, "Game engines"); one asset keeps Godot's defaults (15 fps resampling,
optimizer on) to measure what they do to the planted feet."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from freewalk.checks import FloatArray
from freewalk.io.gltf import write_glb
from freewalk.io.placement import placed
from freewalk.io.rigs import RigOptions, make_layout, rigged
from freewalk.paths import parse_path
from freewalk.walking.clip import Motion, walk_clip, walk_cycles
from freewalk.walking.schedule import Schedule

FPS = 60.0
MM = 1e-3
IMPORT_TIMEOUT = 240.0
"""Longest wait for Godot's editor to import the assets, seconds (about 10 s here)."""
SETTLE = 2.0
"""Seconds left to the editor after the imported files appear (it writes them in turn)."""
LOOP_OVERSAMPLING = 8
"""A loop's rate is not a whole number (N cycles fit exactly: 60.14 Hz for one cycle at VR
1.3), and Godot resamples at a whole ``animation/fps``: 8 times the rate keeps the keys it
makes well within 1 mm of the clip's (at the rate itself, 1.3 mm off; 4 times, 0.9 mm:
measured by this test)."""
TO_GLTF = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])

PROJECT = 'config_version=4\n\n[application]\n\nconfig/name="freewalk-check"\n'
IMPORT = """[remap]

importer="scene"

[params]

animation/fps={fps}
animation/optimizer/enabled={optimizer}
"""

CHECK = r"""extends SceneTree

func _find(node, cls):
	if node.is_class(cls):
		return node
	for c in node.get_children():
		var f = _find(c, cls)
		if f != null:
			return f
	return null

func _init():
	var fh = File.new()
	fh.open("res://check.json", File.READ)
	var ask = parse_json(fh.get_as_text())
	fh.close()
	var out = {}
	for name in ask.keys():
		var scene = load("res://" + name + ".glb").instance()
		get_root().add_child(scene)
		var sk = _find(scene, "Skeleton")
		var player = _find(scene, "AnimationPlayer")
		var anim = player.get_animation("walk")
		var got = {"bones": [], "parents": [], "length": anim.get_length(),
			"tracks": anim.get_track_count(), "poses": []}
		for i in range(sk.get_bone_count()):
			got["bones"].append(sk.get_bone_name(i))
			got["parents"].append(sk.get_bone_parent(i))
		player.play("walk")
		for t in ask[name]:
			player.seek(t, true)
			var pos = []
			for i in range(sk.get_bone_count()):
				var m = sk.global_transform * sk.get_bone_global_pose(i)
				pos.append([m.origin.x, m.origin.y, m.origin.z])
			got["poses"].append(pos)
		out[name] = got
		scene.queue_free()
	print("FREEWALK_JSON " + to_json(out))
	quit()
"""


def _godot() -> tuple[str, str, str]:
    tools = [shutil.which(t) for t in ("godot3", "godot3-server", "xvfb-run")]
    if None in tools:
        pytest.fail("Godot 3 is required for the game-engine test: apt-get install -y godot3 "
                    "godot3-server xvfb (make test installs them)", pytrace=False)
    return tools[0] or "", tools[1] or "", tools[2] or ""


def _import(project: Path, names: list[str], home: Path) -> None:
    """Godot's editor imports the project's assets; its process group is ended once every
    imported scene is written (or the wait times out)."""
    editor, _, xvfb = _godot()
    env = {**os.environ, "HOME": str(home)}
    proc = subprocess.Popen([xvfb, "-a", editor, "--path", str(project), "--editor", "--quit"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + IMPORT_TIMEOUT
        while time.monotonic() < deadline and proc.poll() is None:
            if all(list((project / ".import").glob(f"{n}.glb-*.md5")) for n in names):
                time.sleep(SETTLE)
                break
            time.sleep(0.5)
    finally:
        if proc.poll() is None:  # (the group this test started: the editor and its X server)
            os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=30)
    missing = [n for n in names if not list((project / ".import").glob(f"{n}.glb-*.scn"))]
    assert not missing, f"Godot did not import {missing}"


def _check(project: Path, ask: dict[str, list[float]], home: Path) -> dict[str, dict[str, Any]]:
    _, server, _ = _godot()
    (project / "check.json").write_text(json.dumps(ask))
    (project / "check.gd").write_text(CHECK)
    r = subprocess.run([server, "--path", str(project), "-s", "check.gd"], capture_output=True,
                       text=True, check=False, timeout=300, env={**os.environ,
                                                                 "HOME": str(home)})
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("FREEWALK_JSON ")]
    assert r.returncode == 0 and lines, r.stdout[-3000:] + r.stderr[-3000:]
    out: dict[str, dict[str, Any]] = json.loads(lines[-1].removeprefix("FREEWALK_JSON "))
    return out


def _bones(clip: Motion, rig: RigOptions) -> tuple[tuple[str, ...], FloatArray]:
    """The bone names and their freewalk positions (F, B, 3) in glTF axes: the rig's bones
    on freewalk's joints (:mod:`freewalk.io.rigs`, checked against the joints in
    tests/test_rigs.py)."""
    layout = make_layout(clip.skeleton, rig)
    posed = rigged(clip, layout)
    assert isinstance(posed, Motion)
    return layout.names, posed.positions @ TO_GLTF.T


@pytest.fixture(scope="module")
def godot_run(tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    _godot()
    project = tmp_path_factory.mktemp("godot")
    home = tmp_path_factory.mktemp("home")
    (project / "project.godot").write_text(PROJECT)
    walk = walk_clip(2.0, FPS, vr=Schedule.constant(1.3), constraint=3)
    loop = walk_cycles(1, FPS, vr=1.3)
    loop_in_place = placed(loop, parse_path("line"), in_place=True)
    assert isinstance(loop_in_place, Motion)
    rate = round(FPS)
    assets = {"walk": (walk, RigOptions(), rate), "mixamo": (walk, RigOptions(rig="mixamo"), rate),
              "ue5": (walk, RigOptions(rig="ue5"), rate),
              "loop": (loop_in_place, RigOptions(), LOOP_OVERSAMPLING * rate),
              "loop_at_rate": (loop_in_place, RigOptions(), rate),
              "optimizer": (walk, RigOptions(), rate), "defaults": (walk, RigOptions(), None)}
    for name, (clip, rig, fps) in assets.items():
        write_glb(clip, project / f"{name}.glb", rig=rig)
        if fps is not None:
            (project / f"{name}.glb.import").write_text(IMPORT.format(
                fps=fps, optimizer=str(name == "optimizer").lower()))
    _import(project, list(assets), home)
    ask = {n: [float(t) for t in c.times] for n, (c, _, _) in assets.items()}
    return {"assets": assets, "got": _check(project, ask, home)}


def _same(name: str) -> str:
    """A bone name as Godot's importer spells it, for comparison (it writes snake case and
    drops the colon and leading zeros: ``mixamorig:LeftForeArm`` -> ``mixamorig_left_fore_arm``,
    ``spine_01`` -> ``spine_1``)."""
    return "".join(c for c in name.lower() if c.isalnum() and c != "0")


def _engine_order(got: dict[str, Any], names: tuple[str, ...]) -> list[int]:
    """For each of freewalk's bones, its index in Godot's skeleton (matched by name)."""
    index = {_same(n): k for k, n in enumerate(got["bones"])}
    assert sorted(index) == sorted(_same(n) for n in names), got["bones"]
    return [index[_same(n)] for n in names]


@pytest.mark.parametrize("name", ["walk", "mixamo", "ue5", "loop"])
def test_engine_bones_match_freewalk(godot_run: dict[str, Any], name: str) -> None:
    clip, rig, _ = godot_run["assets"][name]
    got = godot_run["got"][name]
    names, want = _bones(clip, rig)
    layout = make_layout(clip.skeleton, rig)
    order = _engine_order(got, names)
    parents = [got["parents"][k] for k in order]  # the rig's tree, in Godot's skeleton
    assert parents == [order[p] if p >= 0 else -1 for p in layout.parents]
    assert got["tracks"] == len(names)  # one transform track per bone
    assert got["length"] == pytest.approx(float(clip.times[-1]), abs=1e-6)
    engine = np.array(got["poses"])[:, order]
    err = np.abs(engine - want).max(axis=(0, 2))
    print(f"godot {name}: largest bone error {1000 * err.max():.4f} mm")
    assert err.max() < MM, dict(zip(names, 1000 * err, strict=True))


def test_the_loop_wraps_without_a_jump(godot_run: dict[str, Any]) -> None:
    # in place, the loop's last frame is its first: played in a loop, no bone jumps at the wrap
    engine = np.array(godot_run["got"]["loop"]["poses"])
    jump = float(np.linalg.norm(engine[-1] - engine[0], axis=-1).max())
    print(f"godot loop: largest bone jump at the wrap {1000 * jump:.3f} mm")
    assert jump < MM


def _planted_feet_error(godot_run: dict[str, Any], name: str) -> float:
    """The largest distance (m) of a foot or toe joint in Godot from freewalk's, over the
    frames of that leg's support."""
    clip, rig, _ = godot_run["assets"][name]
    names, want = _bones(clip, rig)
    engine = np.array(godot_run["got"][name]["poses"])[:, _engine_order(godot_run["got"][name],
                                                                        names)]
    slide = 0.0
    for foot, leg in (("LeftFoot", 0), ("RightFoot", 1), ("LeftToeBase", 0),
                      ("RightToeBase", 1)):
        k = names.index(foot)
        stance = clip.pose.support[:, leg]
        slide = max(slide, float(np.linalg.norm(engine[stance, k] - want[stance, k],
                                                axis=-1).max()))
    return slide


def test_godot_defaults_make_planted_feet_slide(godot_run: dict[str, Any]) -> None:
    # What resampling on import does: Godot's defaults (15 fps, optimizer on) move the feet
    # of the support phases off freewalk's positions (the figure quoted in docs/export.md).
    slides = {name: _planted_feet_error(godot_run, name) for name in ("defaults", "optimizer")}
    print(f"godot defaults (15 fps, optimizer on): planted feet off by up to "
          f"{1000 * slides['defaults']:.1f} mm; at {round(FPS)} fps with the optimizer on: "
          f"{1000 * slides['optimizer']:.1f} mm")
    assert slides["defaults"] > 2 * MM
    loop, rig, _ = godot_run["assets"]["loop_at_rate"]
    names, want = _bones(loop, rig)
    at_rate = np.array(godot_run["got"]["loop_at_rate"]["poses"])[
        :, _engine_order(godot_run["got"]["loop_at_rate"], names)]
    print(f"godot loop at {loop.fps:.2f} Hz imported at animation/fps={round(FPS)}: off by "
          f"up to {1000 * np.abs(at_rate - want).max():.2f} mm")
