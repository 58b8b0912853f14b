"""The prediction's per-walker pass (5.1 A-D) compiled as one kernel: for each batch row, the
trajectories at t% (3.4, 3.5, Appendices A and B), personification (4.2), the coach legs
(5.1 C), the local rotations with the pelvis turned to the path's heading (5.1 D), the
skeleton's forward kinematics (3.1) and its support sites, written into preallocated output
arrays. :func:`freewalk.model.pose.posed` is the typed entry point and imports this module on
first use.

The pass composes the row functions of the stage kernels
(:func:`freewalk.model.trajectories.kernel.gait_row` and ``sample_row``, the two halves of
``evaluate_row``, :func:`freewalk.model.personify_kernel.personify_row`,
:func:`freewalk.model.pose_kernel.pose_quad` (the coach legs and the local rotations of
``coach_row`` and ``local_row`` for four rows at once, each number a vector of the four;
:func:`freewalk.model.pose_kernel.pose_row` row by row for the last rows of a block),
:func:`freewalk.model.fk_kernel.placed_fk_row`,
:func:`freewalk.model.fk_kernel.placed_site_row`): numba
compiles them into this loop, so there is one implementation of each formula and no array
between the stages goes through memory twice.

Layouts (float64, C-contiguous; N rows): the packed table as
:func:`freewalk.model.trajectories.packed` gives it; per row ``tl``, ``vr``, ``ds``; the
gait's part of the trajectories kept per row or not (``keep``; ``gait_key`` (M, 2),
``gait_blend`` (M, 6), ``gait_t`` and ``gait_y`` (M, 6, P), ``gait_trig`` (M, 6):
:class:`freewalk.model.trajectories.GaitCurves`, see :func:`_pass_block`);
``adduction``, ``opening`` (N,), ``turn`` (N, 2), ``heading`` (N, 3, 3); ``alpha``,
``beta``, ``noise`` (N, 19) or (1, 19) (as :mod:`freewalk.model.personify_kernel`);
``noisy`` (19,) int64; the skeleton's ``parents`` (J,) int64, ``offsets`` (J, 3),
``site_joint`` (S,) int64 and ``site_offsets`` (S, 3). Outputs: the coach legs (N, 2, 7),
the local rotations (N, J, 3, 3) (entry 0 the pelvis in the world), the joints' positions
relative to the root (N, J, 3) and world orientations (N, J, 3, 3), the sites (N, S, 3), the
root (N, 3) and the joints in the world (N, J, 3). A row's reference and personified
trajectories stay in its block's scratch (no caller reads them: 0.3 KB a row not written);
so do the relative positions when ``rel`` is one row (1, J, 3) for N > 1 (each block of the
parallel pass then takes its own: 0.5 KB a row not written, where only the placed joints are
read, as without correction).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from freewalk.checks import FloatArray, IntArray
from freewalk.compiled import jit, parallel_jit
from freewalk.model.fk_kernel import borrowed, placed_fk_row, placed_site_row, product_into
from freewalk.model.personify_kernel import personify_row
from freewalk.model.pose_kernel import QUAD_ROWS, pose_quad, pose_row
from freewalk.model.trajectories import COLUMNS, N_COLUMNS
from freewalk.model.trajectories.kernel import gait_row, sample_row
from freewalk.paths.frame_kernel import place_in_frame
from freewalk.threads import run_packed

FORWARD, LATERAL, VERTICAL = COLUMNS["forward"], COLUMNS["lateral"], COLUMNS["vertical"]
"""The translations' columns of a packed trajectory row."""


PARALLEL_ROWS = 1024
"""Rows from which the parallel pass pays: a row costs a few microseconds (every stage),
more than forward kinematics alone, whose threshold is the same
(:data:`freewalk.model.fk_kernel.PARALLEL_ROWS`)."""


@jit
def same_key(key: FloatArray, v: float, d: float) -> bool:
    """Whether a row's kept gait part was computed at VR ``v`` and Ds% ``d``: ``key`` (2,)
    holds the same numbers with the same signs (a NaN never matches)."""
    return (key[0] == v and key[1] == d and math.copysign(1.0, key[0]) == math.copysign(1.0, v)
            and math.copysign(1.0, key[1]) == math.copysign(1.0, d))


@jit
def gait_scratch(curve_t: FloatArray
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """One row of the pass's gait part (key, blend, times, values, the coach legs' kept
    sines and cosines) as a block's scratch, its keys NaN (computed at the block's first
    row)."""
    return (np.full((1, 2), np.nan), np.empty((1, 6)), np.empty((1, *curve_t.shape[:2])),
            np.empty((1, *curve_t.shape[:2])), np.full((1, 6), np.nan))


@jit
def pass_scratch() -> tuple[FloatArray, FloatArray, FloatArray]:
    """A block's scratch of :func:`_pass_block`: ``rows``, ``mats``, ``vecs`` (the four rows'
    kept cosines and sines in ``rows[2]``: a fourth array passed to the block cost 2 us a
    call, docs/performance.md "Session 24")."""
    return np.empty((3, QUAD_ROWS, N_COLUMNS)), np.empty((1, 3, 3)), np.empty((3, 3))


@jit
def _pass_block(lo: int, hi: int, knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                shoulder: FloatArray, tl: FloatArray, vr: FloatArray, ds: FloatArray,
                keep: bool, gait_key: FloatArray, gait_blend: FloatArray,
                gait_t: FloatArray, gait_y: FloatArray, gait_trig: FloatArray,
                alpha: FloatArray, beta: FloatArray,
                noise: FloatArray, noisy: IntArray, adduction: FloatArray, opening: FloatArray,
                turn: FloatArray,
                heading: FloatArray, parents: IntArray, offsets: FloatArray,
                site_joint: IntArray, site_offsets: FloatArray, h: FloatArray, tj: float,
                tcp: FloatArray, lane: FloatArray, private: bool, position: FloatArray,
                ride: bool, rise: FloatArray, up: FloatArray, q: FloatArray,
                local: FloatArray, rel: FloatArray, world: FloatArray, sites: FloatArray,
                root: FloatArray, positions: FloatArray, rows: FloatArray, mats: FloatArray,
                vecs: FloatArray) -> None:
    """Rows ``lo`` to ``hi`` of the pass (see the module doc), four at a time, with the
    scratch ``rows`` (3, 4, 19) (the four rows' reference and personified trajectories,
    which no caller reads: not written out, and in ``rows[2, :, :6]`` their kept cosines and
    sines), ``mats`` (1, 3, 3) and ``vecs`` (3, 3), allocated by the caller. Of four rows,
    the trajectories are computed row by row, then the coach legs and local rotations of
    the four at once (:func:`freewalk.model.pose_kernel.pose_quad`, the same bits as
    :func:`freewalk.model.pose_kernel.pose_row` row by row, which takes the last rows of a
    block of fewer than four), then each row's root, forward kinematics and sites.

    The part of the trajectories that depends on a row's gait alone (its VR shape and support
    fraction: :func:`freewalk.model.trajectories.kernel.gait_row`) is in ``gait_blend`` (M, 6),
    ``gait_t`` and ``gait_y`` (M, 6, P), computed at the VR and Ds% in ``gait_key`` (M, 2):
    with ``keep`` each row's own (M = N, a crowd's, kept from step to step), else one row of
    scratch for the block (M = 1); it is computed again only for a row whose VR or Ds% is not
    its key's (the same bits, a NaN key never matches), so a walker whose gait holds, or a
    clip's frames at one gait, interpolate the Appendix B control points once. ``gait_trig``
    (M, 6), kept the same way, holds the cosines and sines of the coach legs' adduction and
    opening yaw (:func:`freewalk.model.pose_kernel.held_cos_sin`: computed again only for a
    row whose angles are not those kept). Every array is
    borrowed
    (:func:`freewalk.model.fk_kernel.borrowed`: its views and the row functions it is passed
    to count no references)."""
    knots, scale, curve_t, curve_y = (borrowed(knots), borrowed(scale), borrowed(curve_t),
                                      borrowed(curve_y))
    curve_stance, points, shoulder = borrowed(curve_stance), borrowed(points), borrowed(shoulder)
    alpha, beta, noise, noisy = borrowed(alpha), borrowed(beta), borrowed(noise), borrowed(noisy)
    turn, heading = borrowed(turn), borrowed(heading)
    parents, offsets = borrowed(parents), borrowed(offsets)
    site_joint, site_offsets = borrowed(site_joint), borrowed(site_offsets)
    q, local, rows = borrowed(q), borrowed(local), borrowed(rows)
    references, trajs, quads = rows[0], rows[1], rows[2, :, :6]
    rel, world, sites = borrowed(rel), borrowed(world), borrowed(sites)
    position, up = borrowed(position), borrowed(up)
    root, positions = borrowed(root), borrowed(positions)
    gait_key, gait_blend = borrowed(gait_key), borrowed(gait_blend)
    gait_t, gait_y, gait_trig = borrowed(gait_t), borrowed(gait_y), borrowed(gait_trig)
    mats, vecs = borrowed(mats), borrowed(vecs)
    pelvis = mats[0]
    scratch, origin, offset = vecs[0], vecs[1], vecs[2]
    for a in range(3):
        origin[a] = 0.0
    # a table of one row is every row's (r % 1 = 0; else r % N = r): no division a row
    each_alpha, each_beta, each_noise = alpha.shape[0] > 1, beta.shape[0] > 1, noise.shape[0] > 1
    each_rel = rel.shape[0] > 1
    for lo4 in range(lo, hi, QUAD_ROWS):
        n4 = min(QUAD_ROWS, hi - lo4)
        for w in range(n4):
            r = lo4 + w
            g, v, d = r if keep else 0, vr[r], ds[r]
            if not same_key(gait_key[g], v, d):
                gait_row(knots, scale, curve_t, curve_y, curve_stance, points, v, d,
                         gait_blend[g], gait_t[g], gait_y[g])
                gait_key[g, 0], gait_key[g, 1] = v, d
            sample_row(points, shoulder, tl[r], v, d, gait_blend[g], gait_t[g], gait_y[g],
                       references[w])
            personify_row(references[w], alpha[r if each_alpha else 0],
                          beta[r if each_beta else 0], noise[r if each_noise else 0], noisy,
                          trajs[w])
        # the coach legs (their thighs relative to the pelvis kept as the UpLeg joints) and
        # the local rotations of the four rows at once
        if n4 == QUAD_ROWS:
            pose_quad(trajs, references, adduction, opening, turn, q, local, gait_trig, lo4,
                      keep, quads)
        for w in range(n4):
            r = lo4 + w
            traj = trajs[w]
            if n4 < QUAD_ROWS:
                pose_row(traj, references[w], adduction[r], opening[r], turn[r], q[r],
                         local[r], pelvis, scratch, gait_trig[r if keep else 0])
            # the pelvis turned to the path's frame: heading @ pelvis in place
            product_into(heading[r], local[r, 0])
            # the root on the path (5.1 D), raised by the world floor's ride; the joints
            # (placed on a body of the row's height as they are computed) and the sites,
            # placed so
            root_row(traj, h[r], tj, tcp[r], lane[r], private, position[r], heading[r],
                     offset, root[r])
            if ride:
                for a in range(3):
                    root[r, a] = root[r, a] + rise[r] * up[r, a]
            kr = r if each_rel else 0
            placed_fk_row(parents, offsets, local[r], origin, h[r], root[r], rel[kr],
                          world[r], positions[r])
            placed_site_row(site_joint, site_offsets, rel[kr], world[r], h[r], root[r],
                            sites[r])


@jit
def _pass_serial(knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                 curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                 shoulder: FloatArray, tl: FloatArray, vr: FloatArray, ds: FloatArray,
                 keep: bool, gait_key: FloatArray, gait_blend: FloatArray,
                 gait_t: FloatArray, gait_y: FloatArray, gait_trig: FloatArray,
                alpha: FloatArray, beta: FloatArray,
                 noise: FloatArray, noisy: IntArray, adduction: FloatArray,
                 opening: FloatArray, turn: FloatArray, heading: FloatArray,
                 parents: IntArray, offsets: FloatArray, site_joint: IntArray,
                 site_offsets: FloatArray, h: FloatArray, tj: float,
                 tcp: FloatArray, lane: FloatArray, private: bool, position: FloatArray,
                 ride: bool, rise: FloatArray, up: FloatArray, q: FloatArray,
                 local: FloatArray, rel: FloatArray,
                 world: FloatArray, sites: FloatArray, root: FloatArray, positions: FloatArray
                 ) -> None:
    if not keep:
        gait_key, gait_blend, gait_t, gait_y, gait_trig = gait_scratch(curve_t)
    rows, mats, vecs = pass_scratch()
    _pass_block(0, tl.shape[0], knots, scale, curve_t, curve_y, curve_stance, points,
                shoulder, tl, vr, ds, keep, gait_key, gait_blend, gait_t, gait_y, gait_trig,
                alpha, beta,
                noise, noisy, adduction, opening, turn,
                heading, parents, offsets, site_joint, site_offsets, h, tj, tcp, lane,
                private, position, ride, rise, up, q, local, rel, world,
                sites, root, positions, rows, mats, vecs)


@parallel_jit
def _pass_parallel(blocks: int, knots: FloatArray, scale: FloatArray, curve_t: FloatArray,
                   curve_y: FloatArray, curve_stance: FloatArray, points: IntArray,
                   shoulder: FloatArray, tl: FloatArray, vr: FloatArray, ds: FloatArray,
                   keep: bool, gait_key: FloatArray, gait_blend: FloatArray,
                   gait_t: FloatArray, gait_y: FloatArray, gait_trig: FloatArray,
                alpha: FloatArray, beta: FloatArray,
                   noise: FloatArray, noisy: IntArray, adduction: FloatArray,
                   opening: FloatArray, turn: FloatArray, heading: FloatArray,
                   parents: IntArray, offsets: FloatArray, site_joint: IntArray,
                   site_offsets: FloatArray, h: FloatArray, tj: float,
                   tcp: FloatArray, lane: FloatArray, private: bool, position: FloatArray,
                   ride: bool, rise: FloatArray, up: FloatArray, q: FloatArray,
                   local: FloatArray, rel: FloatArray,
                   world: FloatArray, sites: FloatArray, root: FloatArray,
                   positions: FloatArray) -> None:
    n = tl.shape[0]
    for b in numba.prange(blocks):
        lo, hi = b * n // blocks, (b + 1) * n // blocks
        # (the relative positions not kept: each block's own row of scratch)
        own_rel = rel if rel.shape[0] == n else np.empty(rel.shape)
        if keep:
            key, blend, kt, ky, trig = gait_key, gait_blend, gait_t, gait_y, gait_trig
        else:
            key, blend, kt, ky, trig = gait_scratch(curve_t)
        rows, mats, vecs = pass_scratch()
        _pass_block(lo, hi, knots, scale, curve_t, curve_y, curve_stance, points, shoulder,
                    tl, vr, ds, keep, key, blend, kt, ky, trig, alpha, beta, noise, noisy,
                    adduction, opening, turn,
                    heading, parents, offsets, site_joint, site_offsets, h, tj, tcp, lane,
                    private, position, ride, rise, up, q, local, own_rel, world,
                    sites, root, positions, rows, mats, vecs)


@jit
def root_row(traj: FloatArray, hr: float, tj: float, tcp: float, lane: float, private: bool,
             position: FloatArray, heading: FloatArray, offset: FloatArray, out: FloatArray
             ) -> None:
    """One row's root in the world (5.1 D), ``out`` (3,): the personified translations
    ``traj`` (a packed row: forward, lateral, vertical, in leg lengths ``tj`` of the unit
    skeleton) of a body of height ``hr``, raised by TcP ``tcp`` (a fraction of H) on a public
    path (not on a private one, whose floor is TcP below it) and moved ``lane`` metres to the
    left, placed in the path's frame (``position``, ``heading``:
    :func:`freewalk.paths.frame_kernel.place_in_frame`); ``offset`` (3,) is scratch."""
    offset[0] = hr * (tj * traj[FORWARD])
    offset[1] = hr * (tj * traj[LATERAL]) + lane
    offset[2] = hr * (tcp + tj * traj[VERTICAL])
    if private:
        offset[2] -= tcp * hr
    place_in_frame(position, heading, offset, out)


@jit
def root_rows(traj: FloatArray, h: FloatArray, tj: float, tcp: FloatArray, lane: FloatArray,
              private: bool, position: FloatArray, heading: FloatArray, out: FloatArray
              ) -> None:
    """The root in the world (5.1 D) of every row, ``out`` (N, 3) (:func:`root_row`; the
    pass places it so itself)."""
    offset = np.empty(3)
    traj, position, heading, out = (borrowed(traj), borrowed(position), borrowed(heading),
                                    borrowed(out))
    for r in range(traj.shape[0]):
        root_row(traj[r], h[r], tj, tcp[r], lane[r], private, position[r], heading[r],
                 offset, out[r])


def pass_rows(rows: int, *args: FloatArray | IntArray | float | bool) -> None:
    """Every one of the ``rows`` rows of the pass (N, the caller's: no shape read here),
    serially or split between threads (:func:`freewalk.threads.run`; the arguments of
    :func:`_pass_serial`)."""
    run_packed(_pass_serial, _pass_parallel, rows, PARALLEL_ROWS, args)
