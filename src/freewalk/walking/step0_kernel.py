"""A batch's uncorrected step (constraint 0, one frame, a straight path, the virtual floor)
compiled as one call: each leg's cycle state (5.1 B), the body's arc length and the path's
frame at it (5.1 D), the prediction's pass (5.1 A-D,
:func:`freewalk.model.fused_kernel._pass_serial`), the virtual floor under the path and the
support analysis without anchors (5.1 E, :func:`freewalk.walking.supports_kernel.unlaid_rows`).
It calls the stage kernels' own functions one after the other (no second copy of their
arithmetic), so its values are theirs bit for bit; what was Python between them (the arc
length ``start + dP LEG_FRACTION H``, the floor ``z - TcP H``, the rows' reshapes, the
outputs' allocation) is here, in the same order of operations.
:func:`freewalk.walking.pipeline.step0` is the typed entry point and imports this module on
first use.

Layouts (float64 unless said, C-contiguous; N walkers): per walker ``t`` (t%), ``vr`` (the
gait's VR shape), ``ds`` (Ds%), ``d_pers`` (dP), ``start``, ``h``, ``adduction``,
``opening``, ``tcp``, ``lane`` (N,); ``turn`` (N, 2); the packed table, kept gait curves,
personification tables and skeleton rows as :func:`freewalk.model.fused_kernel._pass_block`
takes them (``gait_trig``: the coach legs' kept sines and cosines); the support state
carried in: ``carried`` (N, 2) bool, ``anchors0``
(N, 2, 4, 3), ``heading0`` and ``start_time0`` (N, 2).
"""

from __future__ import annotations

import math

import numpy as np

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.compiled import jit
from freewalk.model.fused_kernel import _pass_serial
from freewalk.paths.frame_kernel import frame_rows
from freewalk.walking.clock_kernel import cycle_rows
from freewalk.walking.supports_kernel import unlaid_rows

LINE = 0
"""The straight path's kind (:data:`freewalk.paths.frame_kernel.LINE`)."""


@jit
def arc_rows(start: FloatArray, d_pers: FloatArray, fraction: float, h: FloatArray,
             arc: FloatArray) -> bool:
    """Each walker's arc length ``start + d_pers * fraction * h`` (metres; the leg length
    Tj = ``fraction`` H, 5.1 D) into ``arc`` (N,); whether every one is finite (a path's
    frame is refused otherwise)."""
    finite = True
    for r in range(arc.shape[0]):
        arc[r] = start[r] + d_pers[r] * fraction * h[r]
        finite = finite and math.isfinite(arc[r])
    return finite


@jit
def level_rows(position: FloatArray, private: bool, tcp: FloatArray, h: FloatArray,
               z: FloatArray) -> None:
    """The virtual floor (3.6, 4.3) under each walker, ``z`` (N,): the path's height at
    ``position`` (N, 3), less TcP ``tcp`` H on a private path (the floor TcP below it)."""
    for r in range(z.shape[0]):
        z[r] = position[r, 2] - (tcp[r] * h[r]) if private else position[r, 2] - 0.0


@jit
def step0_rows(t: FloatArray, vr: FloatArray, ds: FloatArray, d_pers: FloatArray,
               start: FloatArray, fraction: float, knots: FloatArray, scale: FloatArray,
               curve_t: FloatArray, curve_y: FloatArray, curve_stance: FloatArray,
               points: IntArray, shoulder: FloatArray, keep: bool, gait_key: FloatArray,
               gait_blend: FloatArray, gait_t: FloatArray, gait_y: FloatArray,
               gait_trig: FloatArray, alpha: FloatArray, beta: FloatArray, noise: FloatArray,
               noisy: IntArray,
               adduction: FloatArray, opening: FloatArray, turn: FloatArray,
               parents: IntArray, offsets: FloatArray, site_joint: IntArray,
               site_offsets: FloatArray, h: FloatArray, tj: float, tcp: FloatArray,
               lane: FloatArray, private: bool, phases: bool, lift: float,
               carried: BoolArray, anchors0: FloatArray, heading0: FloatArray,
               start_time0: FloatArray, time: float, left: int, right: int, ease: float
               ) -> tuple[bool, bool, FloatArray, BoolArray, BoolArray, FloatArray,
                          FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                          BoolArray, FloatArray, FloatArray, IntArray, FloatArray]:
    """One step of N walkers (the module doc): returns whether the arc lengths are finite
    (if not, nothing else is computed: the caller takes the checked way, which refuses
    them), whether the anchors and headings were written (:func:`unlaid_rows`; else they
    are the carried ones), then new arrays: the legs' t% (N, 2), their support states
    (N, 2), double support (N,), the arc lengths (N,), the coach legs (N, 2, 7), the local
    rotations (N, J, 3, 3), the world orientations (N, J, 3, 3), the sites (N, S, 3), the
    joints in the world (N, J, 3), the contacts (N, 2), the anchors (N, 2, 4, 3), the
    headings (N, 2), the active supports (N, 2) and the feet's start times (N, 2)."""
    n = t.shape[0]
    joints, nsites = parents.shape[0], site_joint.shape[0]
    phase = np.empty((n, 2))
    support = np.empty((n, 2), dtype=np.bool_)
    both = np.empty(n, dtype=np.bool_)
    arc = np.empty(n)
    q = np.empty((n, 2, 7))
    local = np.empty((n, joints, 3, 3))
    world = np.empty((n, joints, 3, 3))
    sites = np.empty((n, nsites, 3))
    positions = np.empty((n, joints, 3))
    contact = np.empty((n, 2), dtype=np.bool_)
    anchors = np.empty((n, 2, 4, 3))
    headings = np.empty((n, 2))
    active = np.empty((n, 2), dtype=np.intp)
    start_time = np.empty((n, 2))
    if not arc_rows(start, d_pers, fraction, h, arc):
        return (False, False, phase, support, both, arc, q, local, world, sites, positions,
                contact, anchors, headings, active, start_time)
    cycle_rows(t, ds, phase, support, both, np.empty(n, dtype=np.bool_))
    position, heading = np.empty((n, 3)), np.empty((n, 3, 3))
    frame_rows(LINE, 1.0, 1.0, arc, position, heading)
    _pass_serial(knots, scale, curve_t, curve_y, curve_stance, points, shoulder, t, vr, ds,
                 keep, gait_key, gait_blend, gait_t, gait_y, gait_trig, alpha, beta, noise,
                 noisy,
                 adduction, opening, turn, heading, parents, offsets, site_joint,
                 site_offsets, h, tj, tcp, lane, private, position, False, np.zeros(1),
                 np.zeros((1, 3)), q, local, np.empty((1, joints, 3)), world, sites,
                 np.empty((n, 3)), positions)
    z = np.empty(n)
    level_rows(position, private, tcp, h, z)
    feet = 2 * n
    times = np.empty(1)
    times[0] = time
    # (no times since contact nor rolls: a step reads neither)
    wrote = unlaid_rows(
        sites.reshape((feet, 4, 3)), True, z, np.zeros((1, 4)), support.reshape(feet),
        phases, lift, carried.reshape(feet), anchors0.reshape((feet, 4, 3)),
        heading0.reshape(feet), start_time0.reshape(feet), times, world, left, right,
        ease, contact.reshape(feet), anchors.reshape((feet, 4, 3)), headings.reshape(feet),
        np.empty(0), np.empty(0), active.reshape(feet), start_time.reshape(feet))
    return (True, wrote, phase, support, both, arc, q, local, world, sites, positions,
            contact, anchors, headings, active, start_time)
