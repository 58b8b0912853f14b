"""Compiled (numba) support analysis of a chunk at constraints 3-5 (5.1 E,
:func:`freewalk.walking.supports.analyse`) in one call: the passes of
:mod:`freewalk.walking.supports_kernel` that :func:`~freewalk.walking.supports.analyse` makes
one after the other, called here in the same order on the same rows, so without the Python
between them.

:func:`reach_rows` runs the support requests and contacts (``flags_rows``); where no contact
starts in the chunk (no anchor to lay: the Python lays them, on any floor) it goes on with
the anchors carried (``carry_rows``), the points out of reach late in the support
(``unreachable_rows``), the feet that take off there (``cut_rows``) and, where none does and
no foot is blocked, the active support (``active_rows``). It returns how far it went
(:data:`FLAGGED`, :data:`CUT`, :data:`DONE`); the caller takes the rest from there.

Layouts as :mod:`freewalk.walking.supports_kernel`'s (R = F M rows of frames and feet, B = F
walkers' rows): ``local`` (B, J, 3, 3) the joints' local rotations (entry 0 the pelvis's
world orientation), ``root`` (B, 3), ``h`` (B,), ``phase`` (B, 2), ``blocked`` (M,) the
carried blocked flags, ``lost`` (B, 2, 4), ``cut`` (R,).
"""

from __future__ import annotations

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.compiled import jit
from freewalk.walking.supports_kernel import (
    active_rows,
    carry_rows,
    cut_rows,
    flags_rows,
    unreachable_rows,
)

FLAGGED = 0
"""Only the depths, contacts and starts were written: a contact starts in the chunk."""
CUT = 1
"""Also the anchors carried, the lost points and the cut feet: a foot is cut or blocked (the
caller takes the flags again with them)."""
DONE = 2
"""Everything, the active support too."""


@jit
def reach_rows(sites: FloatArray, is_level: bool, level: FloatArray, ground: FloatArray,
               in_support: BoolArray, phases: bool, lift: float, carried: BoolArray,
               anchors0: FloatArray, heading0: FloatArray, start_time0: FloatArray,
               time: FloatArray, world: FloatArray, left: int, right: int, ease: float,
               root: FloatArray, local: FloatArray, hip: FloatArray, h: FloatArray,
               phase: FloatArray, early: float, late: float, reach: FloatArray,
               margin: float, blocked: BoolArray, depth: FloatArray, contact: BoolArray,
               start: BoolArray, anchors: FloatArray, headings: FloatArray,
               since: FloatArray, roll_from: FloatArray, lost: BoolArray, cut: BoolArray,
               support: IntArray, start_time: FloatArray) -> int:
    """The support analysis's passes at constraints 3-5 without phases, in
    :func:`freewalk.walking.supports.analyse`'s order, as far as they go without laying an
    anchor or taking the flags again: :data:`FLAGGED`, :data:`CUT` or :data:`DONE` (see the
    module). The anchors are carried as ``carry_rows`` carries them with anchors laid (none
    starts: each row's the carried foot's, written)."""
    # (no retry: its blocked and cut flags are not read)
    flags_rows(sites, is_level, level, ground, in_support, phases, lift, False, blocked,
               blocked, carried, depth, contact, start)
    for r in range(start.shape[0]):
        if start[r]:
            return FLAGGED
    carry_rows(start, contact, True, anchors, headings, anchors0, heading0, start_time0, time,
               world, left, right, ease, depth, False, phases, lift, anchors, headings, since,
               roll_from, support, start_time)
    unreachable_rows(root, local[:, 0], hip, h, anchors.reshape(lost.shape[0], 2, 4, 3),
                     contact.reshape(lost.shape[0], 2), phase, early, late, reach, margin,
                     lost)
    rows = depth.shape[0]
    flat_lost = lost.reshape(rows, 4)
    cut_rows(depth, flat_lost, lift, cut)
    again = False
    for r in range(rows):
        again = again or cut[r]
    for m in range(blocked.shape[0]):
        again = again or blocked[m]
    if again:
        return CUT
    active_rows(depth, contact, flat_lost, phases, lift, support)
    return DONE
