"""Issue targets for the Walker (measured, not timed tests):

* mean speed over 20 s = VR * Tj within 1 % on a line and 2 % on circle:3;
* a VR ramp from 0.3 to 2.5 in 5 s at 60 fps: frame-to-frame changes of joint angles and
  positions, split into the natural motion and the part due to the ramp;
* exporting 10 minutes at 60 fps: clip generation time (the BVH writer has its own bench);
* a crowd of 10,000 walkers: time of one step.
"""

from __future__ import annotations

import time

import numpy as np

from freewalk.model.trajectories import ALL_TRAJECTORIES, evaluate, load_table
from freewalk.paths import Path
from freewalk.walking.clip import walk_clip
from freewalk.walking.clock import cumulative
from freewalk.walking.crowd import Crowd
from freewalk.walking.schedule import parse_schedule

TJ = 0.53 * 1.75


def mean_speed() -> None:
    for spec, path, tol in (("line", Path.line(), 0.01), ("circle:3", Path.circle(3.0), 0.02)):
        for vr in (0.5, 1.3, 2.5):
            m = walk_clip(20.0, 60, vr=parse_schedule(vr), path=path)
            if path.closed:
                ang = np.unwrap(np.arctan2(m.root[:, 1] - 3.0, m.root[:, 0]))
                dist = 3.0 * abs(ang[-1] - ang[0])
            else:
                dist = float(m.root[-1, 0] - m.root[0, 0])
            speed = dist / float(m.times[-1] - m.times[0])
            err = speed / (vr * TJ) - 1.0
            ok = "ok" if abs(err) <= tol else "MISSED"
            print(f"mean speed {spec:9s} VR {vr:.1f}: {speed:.4f} m/s vs VR*Tj {vr * TJ:.4f} "
                  f"({100 * err:+.2f} %, target +-{100 * tol:.0f} %) {ok}")


def ramp() -> None:
    fps = 60.0
    sched = parse_schedule("1:0.3,6:2.5")
    m = walk_clip(7.0, fps, vr=sched)
    in_ramp = (m.times >= 1.0) & (m.times <= 6.0)
    g = m.pose.gait
    table = load_table("calibrated")
    t_pct = cumulative(g.fc, 1.0 / fps)
    tr = evaluate(table, t_pct, g.vr_shape, g.stance_fraction)
    # the pose at frame k+1 with frame k's VR: what the ramp adds beyond the natural motion
    held = evaluate(table, t_pct[1:], g.vr_shape[:-1], g.stance_fraction[:-1])
    sel = in_ramp[1:]
    raw = max(float(np.abs(np.diff(tr[k], axis=0))[sel].max()) for k in ALL_TRAJECTORIES
              if k not in ("vertical", "lateral", "forward"))
    ramp_part = max(float(np.abs(tr[k][1:] - held[k])[sel].max()) for k in ALL_TRAJECTORIES
                    if k not in ("vertical", "lateral", "forward"))
    pos = m.positions
    step = np.linalg.norm(np.diff(pos, axis=0), axis=-1)[sel].max()
    steady = walk_clip(3.0, fps, vr=parse_schedule(2.5))
    steady_step = np.linalg.norm(np.diff(steady.positions, axis=0), axis=-1).max()
    st = evaluate(table, cumulative(steady.pose.gait.fc, 1 / fps), steady.pose.gait.vr_shape,
                  steady.pose.gait.stance_fraction)
    steady_raw = max(float(np.abs(np.diff(st[k], axis=0)).max()) for k in ALL_TRAJECTORIES
                     if k not in ("vertical", "lateral", "forward"))
    # positions: pose at frame k+1 with frame k's gait, body-relative
    print(f"ramp VR 0.3->2.5 in 5 s at 60 fps: largest joint-angle change between frames "
          f"{raw:.2f} deg (steady walking at VR 2.5: {steady_raw:.2f} deg); part due to the "
          f"ramp {ramp_part:.3f} deg [target 3 deg]")
    print(f"ramp: largest joint displacement between frames {100 * step:.2f} cm (steady "
          f"walking at VR 2.5: {100 * steady_step:.2f} cm) [target 5 cm]")


def clip_time() -> None:
    start = time.perf_counter()
    m = walk_clip(600.0, 60, vr=parse_schedule(1.4))
    print(f"clip: 10 min at 60 fps ({m.frames} frames, planted feet) computed in "
          f"{time.perf_counter() - start:.2f} s")


def crowd() -> None:
    for constraint in (0, 3):
        for n in (1_000, 10_000):
            c = Crowd(n, vr=np.linspace(0.3, 2.5, n), lane=np.arange(n) * 0.8,
                      constraint=constraint)
            c.step(1 / 60)
            start = time.perf_counter()
            for _ in range(3):
                c.step(1 / 60)
            dt = (time.perf_counter() - start) / 3
            print(f"crowd: {n} walkers, constraint {constraint}, one step {1000 * dt:.1f} ms "
                  f"({1e6 * dt / n:.2f} us per walker)")


def single() -> None:
    from freewalk.walking.crowd import Walker

    for constraint in (0, 3):
        w = Walker(vr=1.4, constraint=constraint)
        for _ in range(10):
            w.step(1 / 60)
        start = time.perf_counter()
        for _ in range(120):
            w.step(1 / 60)
        dt = (time.perf_counter() - start) / 120
        print(f"walker: one step {1000 * dt:.2f} ms with constraint {constraint} "
              f"(the designer's budget at 60 Hz: 16.7 ms)")


if __name__ == "__main__":
    mean_speed()
    ramp()
    clip_time()
    single()
    crowd()
