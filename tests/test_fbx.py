"""FBX export through Blender's exporter (issue 13): the file Blender writes is imported back
into Blender and its bones' world positions compared with freewalk's joints."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from freewalk.errors import OutputError
from freewalk.io import fbx as fbx_mod
from freewalk.io.fbx import write_fbx
from freewalk.model.skeleton import JOINT_INDEX
from freewalk.walking.clip import walk_clip
from freewalk.walking.schedule import Schedule

READ = r"""
import json, sys
import bpy
path, fps, frames, bones = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3]), \
    json.loads(sys.argv[4])
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = round(fps)
scene.render.fps_base = round(fps) / fps
bpy.ops.import_scene.fbx(filepath=path)
arm = [o for o in bpy.data.objects if o.type == "ARMATURE"][0]
out = {"bones": len(arm.data.bones), "heads": {}}
for f in frames:
    scene.frame_set(f + 1)  # Blender's FBX importer starts the action at frame 1
    out["heads"][str(f)] = {b: list(arm.matrix_world @ arm.pose.bones[b].head) for b in bones}
print("FREEWALK_JSON " + json.dumps(out))
"""


def test_fbx_round_trip_through_blender(tmp_path: Path) -> None:
    try:
        fbx_mod.check_fbx_support()
    except OutputError as exc:  # the suite installs the 'blender' group: fail, do not skip
        pytest.fail(f"{exc} (make test installs it)")
    m = walk_clip(3.0, 60, vr=Schedule.constant(1.3), constraint=3)
    out = write_fbx(m, tmp_path / "walk.fbx")
    assert out.is_file() and out.read_bytes()[:18] == b"Kaydara FBX Binary"
    assert [p.name for p in tmp_path.iterdir()] == ["walk.fbx"]  # no part file left
    frames, bones = [0, 37, 101, m.frames - 1], ["Hips", "LeftFoot", "RightToeBase", "Head"]
    r = subprocess.run([sys.executable, "-c", READ, str(out), "60", json.dumps(frames),
                        json.dumps(bones)], capture_output=True, text=True, check=False,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads([ln for ln in r.stdout.splitlines()
                      if ln.startswith("FREEWALK_JSON ")][0].split(" ", 1)[1])
    assert got["bones"] == 21
    for f in frames:
        for b in bones:
            np.testing.assert_allclose(got["heads"][str(f)][b], m.positions[f, JOINT_INDEX[b]],
                                       atol=1e-3, err_msg=f"{b} at frame {f}")


def test_fbx_without_blender_names_the_extra(tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(importlib.util, "find_spec", lambda name: None)
    m = walk_clip(0.5, 60, vr=Schedule.constant(1.0), constraint=0)
    with pytest.raises(OutputError, match=r"pip install 'freewalk\[fbx\]'"):
        write_fbx(m, tmp_path / "walk.fbx")
    assert not list(tmp_path.iterdir())
