"""Compile every numba kernel of freewalk into its on-disk cache, then check that none is missing.

    python scripts/compile_kernels.py

``make test`` runs this beside the lint (two cores: mypy takes one, numba's compiler the
other), so that the tests load the kernels' machine code instead of compiling it inside
whichever test calls a kernel first. A second run, nothing changed, loads every kernel from
the cache (seconds).

How the kernels are found and compiled. numba compiles a kernel for the argument types of
its calls, which only the calling code knows (the same kernel takes readonly and writeable
arrays, a literal ``0`` and an ``int64``), so the kernels are compiled by running the
package's public paths once (:data:`STEPS`: walkers and crowds at constraints 0, 3, 4 and 5,
clips with a style, a VR ramp, a path, a floor, the exports, streamed and whole), once with
the kernels' parallel thresholds as they are (small batches: the serial loops) and once with
every ``*PARALLEL_ROWS`` of the kernel modules set to 1 (the ``prange`` loops, on two
threads). What may be missed is then checked, not trusted: every dispatcher that every
``*kernel.py`` module defines (:func:`freewalk.compiled.uncached`, the modules found from
the package's files, not listed here) must have machine code in the cache afterwards; a
new kernel no step reaches fails the run, naming it. Progress: a rich progress bar on a
terminal, a line per step otherwise.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

import numpy as np

from freewalk.compiled import dispatchers, kernel_modules, uncached
from freewalk.threads import get_threads, max_threads, set_threads

LOW_ROWS = 1
"""Every parallel threshold during the parallel pass: any batch runs the ``prange`` loop."""
SHORT_CHUNK = 50
"""Frames of a chunk in the chunk-by-chunk clip (the real chunks are 4,096 frames)."""
CROWD = 24
"""Walkers of the crowd steps (a batch, not a single walker's rows)."""


def _walkers(constraint: int) -> None:
    """A walker (VR changed mid-walk, on the bumpy ramp at constraint 5) and a crowd of
    :data:`CROWD` (VR changed) at ``constraint``, a few frames each; at constraint 0 a
    float32 crowd too (``precision``: the pass's float32 outputs)."""
    from freewalk.model.floor import ramp_and_bumps
    from freewalk.walking.crowd import Crowd, Walker

    floor = ramp_and_bumps() if constraint == 5 else None
    walker = Walker(1.2, constraint=constraint, seed=5, floor=floor)
    crowd = Crowd(CROWD, vr=np.linspace(0.3, 2.5, CROWD), lane=np.arange(CROWD) * 0.8,
                  constraint=constraint, seed=3)
    for k in range(30):
        if k == 15:
            walker.set_vr(2.0)
            crowd.set_vr(1.1)
        walker.step(1 / 60)
        crowd.step(1 / 60)
    walker.pose()
    if constraint == 0:
        narrow = Crowd(CROWD, vr=np.linspace(0.3, 2.5, CROWD), constraint=0, seed=3,
                       precision="float32")
        for _ in range(3):
            narrow.step(1 / 60)


def _clips(constraint: int) -> None:
    """Clips at ``constraint``: on a circle, tired on a VR ramp (and the floor at 5), limp_left
    (whose right foot lands on its ball: :func:`freewalk.walking.plan._landing_turn`), and one
    computed chunk by chunk into the whole clip's arrays (chunks of :data:`SHORT_CHUNK`)."""
    from freewalk.model.floor import ramp_and_bumps
    from freewalk.paths.parsing import parse_path
    from freewalk.walking import clip
    from freewalk.walking.clip import walk_clip
    from freewalk.walking.schedule import parse_schedule

    floor = ramp_and_bumps() if constraint == 5 else None
    walk_clip(2.0, 60.0, constraint=constraint, path=parse_path("circle:2"), floor=floor)
    walk_clip(2.0, 60.0, constraint=constraint, style="tired",
              vr=parse_schedule("0:0.5,2:2.3"))
    walk_clip(2.0, 60.0, constraint=constraint, style="limp_left")  # feet landing on their ball
    chunk = clip.CHUNK_FRAMES
    clip.CHUNK_FRAMES = SHORT_CHUNK  # a clip of more chunks than one pass: chunk by chunk
    try:
        walk_clip((clip.WHOLE_CLIP_CHUNKS * SHORT_CHUNK + 1) / 60.0, 60.0,
                  vr=parse_schedule("0:0.8,5:1.6"), constraint=constraint)
    finally:
        clip.CHUNK_FRAMES = chunk


def _exports() -> None:
    """BVH and GLB of a clip in memory and of a stream, and a fixed-decimals table."""
    from freewalk.io.bvh import write_bvh
    from freewalk.io.fixed_text import format_rows, format_table
    from freewalk.io.gltf import write_glb
    from freewalk.walking.clip import walk_chunks, walk_clip

    clip = walk_clip(2.0, 60.0, constraint=3)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        write_bvh(clip, out / "a.bvh")
        write_glb(clip, out / "a.glb")
        write_bvh(walk_chunks(2.0, 60.0, constraint=3), out / "b.bvh")
        write_glb(walk_chunks(2.0, 60.0, constraint=3), out / "b.glb")
    format_rows(np.array([[0.5, -2.0]]))
    format_table(np.array([[0.5, -2.0]]), [2, 3])


def _library() -> None:
    """The library's functions that no walk runs: forward kinematics updating a few joints,
    placed points, periodic Hermite curves, the body formulas, the pelvis and leg rotations
    from a batch's trajectories and angles, and the IK solve of a batch of legs."""
    from freewalk.model import skeleton as sk
    from freewalk.model.pose import pelvis_rotation, set_legs
    from freewalk.model.trajectories import body, evaluate
    from freewalk.model.trajectories.hermite import periodic_hermite
    from freewalk.walking import ik
    from freewalk.walking.correct import LEG_GEOMETRY
    from freewalk.walking.crowd import Walker

    skeleton = sk.make_skeleton()
    n, joints = 4, len(sk.PARENTS)
    local = np.broadcast_to(np.eye(3), (n, joints, 3, 3)).copy()
    pos, rot = sk.forward_kinematics(skeleton, local, np.zeros((n, 3)))
    sk.forward_kinematics(skeleton, local, np.zeros((n, 3)), (pos, rot, (3, 4)))
    sk.placed(pos, np.zeros((n, 3)), np.full(n, 1.7))
    t = np.linspace(0.0, 1.0, 9)
    periodic_hermite(t, [0.1, 0.5, 0.8], [0.0, 1.0, -1.0])
    for formula in (body.vertical, body.lateral, body.pelvis_tilt, body.pelvis_list,
                    body.pelvis_torsion):
        formula(t, 1.2)
    body.forward(t, 1.2, 0.6)
    body.shoulder_flexion(t, 1.2)
    traj = evaluate(Walker(1.2).model.table, t, 1.2)
    pelvis_rotation(traj)
    set_legs(local, np.zeros((n, 2, 7)))
    legs = np.zeros((n, 2, 7))
    legs[..., 3] = 0.7
    heading = np.zeros((n, 2))
    lateral = np.stack([-np.sin(heading), np.cos(heading), np.zeros((n, 2))], axis=-1)
    tasks = ik.Tasks(point=np.zeros((n, 2, 4, 3)), point_w=np.ones((n, 2, 4)),
                     height=np.zeros((n, 2, 4)), height_w=np.ones((n, 2, 4)),
                     pitch=np.zeros((n, 2)), pitch_w=np.ones((n, 2)), lateral=lateral,
                     yaw_w=np.ones((n, 2)), toe_yaw=np.zeros((n, 2)), roll=np.zeros((n, 2)),
                     roll_w=np.ones((n, 2)))
    ik.solve(LEG_GEOMETRY, np.tile([0.0, 0.0, 0.9], (n, 1)),
             np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.full(n, 1.75), legs, tasks,
             np.ones((n, 2)))


def _tested_only() -> None:
    """The kernels no package code calls, only their tests (the root of each row in its path
    frame, the contacts from their triggers, the Hermite bases of
    :func:`freewalk.walking.smooth.hermite_basis`: ``plan._swing_offset``'s before session 17,
    the solve's task errors and weights of one row: the solve's own passes write them in two
    parts since session 20), with the tests' argument types."""
    from freewalk.model import fused_kernel
    from freewalk.model.trajectories import N_COLUMNS
    from freewalk.walking import ik_kernel, smooth_kernel, supports_kernel

    n = 2
    fused_kernel.root_rows(np.zeros((n, N_COLUMNS)), np.full(n, 1.7), 0.5, np.full(n, 0.4),
                           np.zeros(n), False, np.zeros((n, 3)),
                           np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.empty((n, 3)))
    frames = np.zeros(3, dtype=bool)[:, None]
    supports_kernel.contact_rows(frames, frames, np.zeros(1, dtype=bool),
                                 np.empty((3, 1), dtype=bool), np.empty((3, 1), dtype=bool))
    smooth_kernel.hermite_rows(np.zeros(n), np.empty(n), np.empty(n))
    ik_kernel.residuals_row(np.zeros((2, 4, 3)), np.zeros((2, 3, 3)), np.zeros((2, 4, 3)),
                            np.zeros((2, 4, 3)), np.zeros((2, 3)), np.zeros((2, 6)),
                            np.ones(2), np.empty((2, 19)), np.empty((2, 19)))


STEPS: list[tuple[str, Callable[[], None]]] = [
    *((f"walkers C{c}", lambda c=c: _walkers(c)) for c in (0, 3, 4, 5)),
    *((f"clips C{c}", lambda c=c: _clips(c)) for c in (0, 3, 4, 5)),
    ("exports", _exports),
    ("library functions", _library),
    ("kernels only tests call", _tested_only),
]
"""The public paths run in each pass, with their labels."""


@contextmanager
def parallel_everywhere(modules: list[ModuleType]) -> Iterator[None]:
    """Every ``*PARALLEL_ROWS`` threshold of ``modules`` at :data:`LOW_ROWS` and two threads,
    both restored afterwards."""
    saved = {(m, name): value for m in modules for name, value in vars(m).items()
             if name.endswith("PARALLEL_ROWS") and isinstance(value, int)}
    threads = get_threads()
    for (m, name) in saved:
        setattr(m, name, LOW_ROWS)
    set_threads(2)
    try:
        yield
    finally:
        for (m, name), value in saved.items():
            setattr(m, name, value)
        set_threads(threads)


def _passes(modules: list[ModuleType]) -> list[tuple[str, Callable[[], None]]]:
    """The steps of both passes (the parallel one only where numba allows two threads)."""

    def parallel(step: Callable[[], None]) -> Callable[[], None]:
        def run() -> None:
            with parallel_everywhere(modules):
                step()
        return run

    serial = [(f"serial {label}", step) for label, step in STEPS]
    if max_threads() < 2:
        return serial
    return serial + [(f"parallel {label}", parallel(step)) for label, step in STEPS]


def _run_steps(steps: list[tuple[str, Callable[[], None]]]) -> None:
    """Each step, shown: a rich progress bar on a terminal, else a line with its time."""
    if sys.stdout.isatty():
        from rich.progress import Progress

        with Progress() as bar:
            task = bar.add_task("compiling kernels", total=len(steps))
            for label, step in steps:
                bar.update(task, description=label)
                step()
                bar.advance(task)
        return
    for k, (label, step) in enumerate(steps, 1):
        start = time.perf_counter()
        step()
        print(f"  [{k}/{len(steps)}] {label}: {time.perf_counter() - start:.1f} s", flush=True)


def main() -> int:
    """Compile, check, report; 1 if a kernel has no machine code in the cache after it all."""
    wall, cpu = time.perf_counter(), time.process_time()
    modules = kernel_modules()
    _run_steps(_passes(modules))
    missing = uncached(modules)
    took = f"{time.perf_counter() - wall:.0f} s ({time.process_time() - cpu:.0f} s CPU)"
    if missing:
        print(f"compile_kernels: {len(missing)} kernels not reached by any step "
              f"(add a step to scripts/compile_kernels.py): " + ", ".join(missing))
        return 1
    count = sum(len(dispatchers(m)) for m in modules)
    print(f"compile_kernels: {count} kernels of {len(modules)} modules cached in {took}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
