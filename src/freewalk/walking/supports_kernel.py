"""Compiled (numba) kernels of the support analysis's flags (5.1 E,
:mod:`freewalk.walking.supports`), one foot at a time over the frames of a chunk: the contact
as a Schmitt trigger of the requests, and the active support from the support points' depths.
:mod:`freewalk.walking.supports` holds the rules' documentation and imports this module on
first use.

Layouts (C-contiguous; F frames, M feet of the batch flattened): ``on``, ``off`` (F, M)
bool; ``carried`` (M,) bool; ``depth`` (F * M, 4) float64 (floor height minus the point's
height, heel, base, toe, extremity); ``contact`` (F * M,) bool; ``lost`` (F * M, 4) bool.
"""

from __future__ import annotations

import math

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.compiled import jit


@jit
def contact_rows(on: BoolArray, off: BoolArray, carried: BoolArray, contact: BoolArray,
                 start: BoolArray) -> None:
    """``contact`` (F, M): a foot is in contact from a frame with ``on`` until a frame with
    ``off`` (``off`` wins in a frame with both), ``carried`` before the chunk; ``start``
    (F, M): the frames where a contact begins."""
    for m in range(on.shape[1]):
        c = carried[m]
        for k in range(on.shape[0]):
            before = c
            if off[k, m]:
                c = False
            elif on[k, m]:
                c = True
            contact[k, m] = c
            start[k, m] = c and not before


@jit
def active_rows(depth: FloatArray, contact: BoolArray, lost: BoolArray, phases: bool,
                lift: float, out: IntArray) -> None:
    """``out`` (F * M,) the active support of each foot: 0 out of contact, else 2 (base) for a
    flat foot (its base requested, or its heel with its toe or extremity), else 1 + the
    deepest requested point (1 heel when none is). A point is requested when the foot is in
    contact, the point within ``lift`` of the floor (of its foot lowered onto the floor with
    ``phases``) and of its foot's deepest point, and not ``lost``
    (:data:`freewalk.walking.supports.LIFT`)."""
    for r in range(depth.shape[0]):
        if not contact[r]:
            out[r] = 0
            continue
        deepest = depth[r, 0]
        for p in range(1, 4):
            deepest = max(deepest, depth[r, p])
        lowered = max(-deepest, 0.0) if phases else 0.0
        req0 = req1 = req2 = req3 = False
        best = -math.inf
        first = 0
        for p in range(4):
            d = depth[r, p]
            asked = d + lowered > -lift and d > deepest - lift and not lost[r, p]
            if asked and d > best:
                best = d
                first = p
            if p == 0:
                req0 = asked
            elif p == 1:
                req1 = asked
            elif p == 2:
                req2 = asked
            else:
                req3 = asked
        out[r] = 2 if req1 or (req0 and (req2 or req3)) else 1 + first
