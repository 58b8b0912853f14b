"""Tabular motion exports: CSV (one row per frame and joint) and NPZ (arrays).

CSV columns: ``frame, time, joint, x, y, z, left_support, right_support`` -- world
positions in metres (shared/DESIGN.md contract), then the support state of each foot
(1 while that leg is in its support state, 5.1 B, 0 in balance).

NPZ arrays: ``positions`` (frames, joints, 3), ``joints``, ``fps``, ``times``, ``phase``
(frames, 2: t%l, t%r), ``in_support`` (frames, 2, bool), ``sites`` (frames, 8, 3) with
``site_names``, and ``support`` (frames, 2, int8) with ``support_names``: the active support
of each foot (5.1 E), 0 none, 1 heel, 2 base, 3 toe, 4 extremity; ``contact`` (frames, 2,
bool): the foot is held by a support request; ``residual`` (frames,): what the correction
could not satisfy, metres.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..correct import SUPPORT_NAMES
from ..motion import Motion, Progress
from ..skeleton import SITE_NAMES
from .atomic import atomic_output


def write_npz(motion: Motion, path: str | Path) -> Path:
    """Write the clip's arrays (see module docstring) atomically."""
    p = Path(path)
    pose = motion.pose
    with atomic_output(p) as tmp, tmp.open("wb") as fh:
        np.savez_compressed(
            fh,
            positions=pose.positions.astype(np.float32),
            joints=np.array(motion.joints),
            fps=np.float64(motion.fps),
            times=motion.times,
            phase=pose.phase,
            in_support=pose.support,
            sites=pose.sites.astype(np.float32),
            site_names=np.array(SITE_NAMES),
            support=np.asarray(pose.active_support, dtype=np.int8),
            contact=pose.contact,
            residual=np.asarray(pose.residual, dtype=np.float32),
            support_names=np.array(SUPPORT_NAMES),
        )
    return p


def write_csv(motion: Motion, path: str | Path, progress: Progress | None = None) -> Path:
    """Write one row per frame and joint (see module docstring) atomically."""
    p = Path(path)
    pose = motion.pose
    frames, joints = motion.frames, len(motion.joints)
    names = np.array(motion.joints, dtype=object)
    sup = pose.support.astype(np.int8)
    chunk = 2000
    with atomic_output(p) as tmp, tmp.open("w", newline="") as fh:
        fh.write("frame,time,joint,x,y,z,left_support,right_support\n")
        for k in range(0, frames, chunk):
            stop = min(frames, k + chunk)
            n = stop - k
            frame = np.repeat(np.arange(k, stop), joints)
            time = np.repeat(motion.times[k:stop], joints)
            xyz = pose.positions[k:stop].reshape(-1, 3)
            s = np.repeat(sup[k:stop], joints, axis=0)
            cols = [
                frame.astype(str),
                np.char.mod("%.6f", time),
                np.tile(names, n).astype(str),
                np.char.mod("%.5f", xyz[:, 0]),
                np.char.mod("%.5f", xyz[:, 1]),
                np.char.mod("%.5f", xyz[:, 2]),
                s[:, 0].astype(str),
                s[:, 1].astype(str),
            ]
            rows = cols[0]
            for c in cols[1:]:
                rows = np.char.add(np.char.add(rows, ","), c)
            fh.write("\n".join(rows.tolist()))
            fh.write("\n")
            if progress is not None:
                progress(stop, frames)
    return p
