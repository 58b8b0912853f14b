"""The planned correction (4.3, 5.2): where each foot and the pelvis should be, frame by frame,
continuous in time by construction.

The walk motor knows every coming footfall: when a foot lands, where it is anchored
(:mod:`freewalk.walking.supports`), how it rolls over heel, ball and toes, when it takes off.
Each foot's target is its coach foot (the prediction) moved rigidly: on the floor, about the
point it pivots on, held on its anchor and turned to its anchored heading; in the swing, the
move it had at take-off fading out, so the foot comes down where and when its coach does. The
stages, in order: :func:`_pivot`, :func:`_stance_offset`, :func:`_release`,
:func:`_swing_offset`, :func:`_targets`, :func:`_pelvis`, :func:`_swing_lift`; :func:`plan`
runs them. The correction (:mod:`freewalk.walking.correct`) then solves the legs towards
these targets.
"""

from __future__ import annotations

import math
import sys
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from freewalk.checks import BoolArray, FloatArray
from freewalk.frozen import built, evolve, once
from freewalk.model.floor import FlatFloor, Floor, LevelFloor
from freewalk.model.motor import LEG_FRACTION, PAPER_LAWS
from freewalk.model.rows import broadcast_shape, contiguous, contiguous_rows
from freewalk.walking.ik import DZ_LIMIT, LegGeometry, LegState, leg_fk
from freewalk.walking.predict import Prediction, ride_at, ride_points
from freewalk.walking.smooth import (
    LOOKAHEAD_BINS,
    clip,
    length,
    lookahead,
    lowpass,
    sigmoid,
    smooth_ramp,
    smootherstep,
    smootherstep_of,
    soft_clamp,
    softplus,
    time_steps,
)
from freewalk.walking.supports import (
    LIFT_BINS,
    Supports,
    SupportState,
    anchor_layout,
    heading_of,
    last_index,
)

_Real = TypeVar("_Real", float, FloatArray)
"""A float or a float64 array (the landing glide's scalar and array forms share its terms)."""


_SETS = [0]
"""How many times an attribute of this module has been set or deleted from outside it
(:class:`_Watched`: a with/without test's constant, ``monkeypatch.setattr(plan, ...)``)."""


class _Watched(types.ModuleType):
    """This module's type: setting or deleting one of its attributes counts in
    :data:`_SETS`, so that :class:`_Constants` reads its values again only after one."""

    def __setattr__(self, name: str, value: Any) -> None:
        super().__setattr__(name, value)
        _SETS[0] += 1

    def __delattr__(self, name: str) -> None:
        super().__delattr__(name)
        _SETS[0] += 1


sys.modules[__name__].__class__ = _Watched


class _Constants:
    """Plan constants a compiled pass reads, as one float64 array made from the module's
    *current* values (``values``: a function of no arguments returning them, in the pass's
    order), so that a constant set after import (as the with/without tests in
    ``tests/test_smooth_correction.py`` set them) is the pass's too; the array is made again
    only when a value has changed. The values are read again only after an attribute of the
    module was set (:data:`_SETS`: a Walker's corrected step reads 14 of these, 1-5 us each
    when every call built and compared its tuple)."""

    __slots__ = ("_values", "_made", "_array", "_sets")

    def __init__(self, values: Callable[[], tuple[float, ...]]) -> None:
        self._values = values
        self._made: tuple[float, ...] | None = None
        self._array: FloatArray = np.empty(0)
        self._sets = -1

    def __call__(self) -> FloatArray:
        """The constants' array (the same array while they are unchanged: not to be written)."""
        sets = _SETS[0]
        if sets != self._sets:
            now = self._values()
            if now != self._made:
                self._made = now
                self._array = np.array(now, dtype=np.float64)
            self._sets = sets
        return self._array


class _ByVariant:
    """Plan constants that take one of two sets by a flag of the variant (``flag``: a foot
    laid flat, constraint 4; a height field, constraint 5): a :class:`_Constants` of
    ``values(False)`` and one of ``values(True)``."""

    __slots__ = ("_flag", "_sets")

    def __init__(self, values: Callable[[bool], tuple[float, ...]],
                 flag: Callable[[Variant], bool]) -> None:
        self._flag = flag
        self._sets = (_Constants(lambda: values(False)), _Constants(lambda: values(True)))

    def __call__(self, v: Variant) -> FloatArray:
        """The constants' array of the variant ``v`` (as :meth:`_Constants.__call__`)."""
        return self._sets[self._flag(v)]()

    def at(self, flag: bool) -> FloatArray:
        """The constants' array of the set ``flag`` names."""
        return self._sets[flag]()


def _flat(v: Variant) -> bool:
    return v.flat


def _uneven(v: Variant) -> bool:
    return v.uneven

ROLL_SPAN = 0.04
"""Half the width over which the roll of a foot on the floor follows its slope, metres."""
PIVOT_BAND = 0.12
"""Width (sine of the pitch) over which the point a landed foot pivots about passes from its
heel to its ball and from its ball to its toes' extremity (0.1 before the landing round:
the wider hand-over rolls a landing foot down onto its ball more gently)."""
HEEL_HOLD = 0.03
"""Seconds over which a foot landed on its heel passes from pivoting about its heel alone to
the pitch's blend."""
LET_GO = 0.9
LET_GO_BAND = 0.05
"""A heel or ball further from its hip than LET_GO of its leg's full reach (to LET_GO +
LET_GO_BAND) hands its pivot on to the points ahead, late in the support."""
TOES_UP_MAX = 0.35
"""Largest turn (radians) of a swinging foot's toes up to clear the floor."""
TOES_UP_TIME = 0.04
"""Seconds (the time constant of a critically damped filter) over which a swinging foot's
toes come down again once its coach's toes clear the floor: the lift of the toes follows a
rising need at once and lets go of a falling one through the filter (session 12). The need
falls to zero within a frame as the coach's toes rise past the clearance (7 mm a frame at
VR 1.4); let go at once, the turn ended with a jump of the ankle's rate, the knee's third
difference 14 times its coach's there."""
TOES_UP_SOFTNESS = 0.002
"""Rounding (metres) of the filtered lift's smooth maximum with the need."""
TOES_UP_TIME_SLOW = 0.01
"""TOES_UP_TIME of the slowest walks (session 25): below a cycle frequency fc of
TOES_UP_SLOW_FC[0] Hz, blended by a smootherstep of fc to TOES_UP_TIME by TOES_UP_SLOW_FC[1]
(exactly TOES_UP_TIME from there: VR 0.6 and faster to the bit; :func:`_toes_up_time`;
the compiled form :func:`freewalk.walking.targets_glue_kernel._toes_up_times`). At VR 0.3
the lift held over 0.04 s outlasts the coach's need by many frames. The twelve VR 0.3 clips
at constraint 3 (six styles, line and circle:2, 8 s): 0.04 (TOES_UP_TIME, as before) / 0.03 /
0.02 / 0.015 / 0.01 s 1.4965 / 1.4923 / 1.4868 / 1.4812 / 1.4732 times their coaches'
jitter; at 0.01 s the stepped walkers 1.4671 -> 1.4352, constraint 4 1.6754 -> 1.6638, the
RMSE to the coach 0-0.05 deg lower, the largest jump of the correction 1.40 -> 1.47 deg
(the default gait's 1.08 -> 1.36; issue 10's target is 3), slides as before."""
TOES_UP_SLOW_FC = (0.45, 0.55)
"""Cycle frequencies (Hz, read from the support's share as :func:`_slow_band` reads them) over
which the toes' lift filter's time constant goes from TOES_UP_TIME_SLOW to TOES_UP_TIME."""
TOES_UP_FADE = 0.6
"""Part of the swing (from take-off to LAND_PHASE, :attr:`Release.part`) from which a lift
still held by the filter fades out (a smootherstep) by the planned landing: a foot comes down
to land as its coach does, its toes no more turned up than they need. (Read first from the
cycle's t%, 0.85 to LAND_PHASE: a foot landing late, after the t% wrapped to 0, had its held
lift back and dropped it in the frame it landed, limp_left by 0.2-0.4 mm more than its
coach.)"""
TOES_UP_NEED_FADE = True
"""The toes' lift fades out by the planned landing (TOES_UP_FADE) need and all, not only the
part the filter still holds (session 16; False: never below the need, as before; not under
constraint 4, which lays a landed foot flat): the clearance's lift of the whole foot
(:func:`_targets`) takes over what the toes still need, so a foot comes in to land on its
coach's pitch. In the slowest walks the coach's toes are under the floor in the swing's last
frames (tired at VR 0.3: 6-8 mm; the turn up about the heel lifted them 12-14 mm), and the
foot, turned up to its swing's last frame, turned down onto its coach's pitch in the frame
it landed: its toes came down 12.5 mm there against the coach's 1.9."""
TOES_UP_LEVEL_BAND = 0.003
"""Constraint 4 (session 16): metres of a coach foot's heel's height over its toes' (its
toes down) over which the toes' need, late in the swing (TOES_UP_FADE), fades to what
levels the foot, the pitch it is laid flat at as it lands (0: none). A foot coming in toes
up keeps its need to the landing (faded whole as under constraint 3, the six clips' C4 mean
rose from 1.483 to 1.524 times the coach's jitter). Tired at VR 0.3: its toes, lifted
14 mm by the turn, came down 8.3 mm as it was laid flat in the frame it landed."""
LIFT_AHEAD = 0.15
"""Seconds of a swinging foot's coming need of a whole lift (to its clearance) read ahead
from its swing before (:func:`_ahead`; 0: none)."""
LIFT_AHEAD_TIME = 0.03
"""Time constant (seconds) of the filter run backwards from that coming need (outside the
cycle frequencies of LIFT_AHEAD_TIME_MID)."""
LIFT_AHEAD_TIME_MID = 0.07
"""LIFT_AHEAD_TIME of the middle speeds (session 21; 0.05 s before session 22, whose longer
read-ahead of the landing's hold, LAND_AHEAD_SPAN, the longer filter spreads further:
limp_left at VR 1.4 the landing knee's largest change of correction 3.97 -> 3.71 deg a frame,
the whole grid's jitter means 0.001 lower): between cycle frequencies fc of
LIFT_AHEAD_SLOW_FC[1] and LIFT_AHEAD_FAST_FC[0] Hz, blended by a smootherstep of fc to
LIFT_AHEAD_TIME below LIFT_AHEAD_SLOW_FC[0] and above LIFT_AHEAD_FAST_FC[1] (fc read from the
support's share per frame and walker, as :data:`RELEASE_SPAN_SLOW`'s gate reads it;
:func:`freewalk.walking.targets_kernel.ahead_rates_rows`). The longer read-ahead fills the
dip of the lift at the swing's end, as the coach's heel comes down onto its clearance
(session 20: VR 1.0 and 1.4), but the slowest walks (tired at VR 0.3) lost by it."""
LIFT_AHEAD_SLOW_FC = (0.8, 1.0)
"""Cycle frequencies (Hz) over which the read-ahead's time constant comes in from
LIFT_AHEAD_TIME to LIFT_AHEAD_TIME_MID (a smootherstep)."""
LIFT_AHEAD_FAST_FC = (1.3, 1.45)
"""Cycle frequencies (Hz) over which it goes back to LIFT_AHEAD_TIME."""
LAND_AHEAD = 0.8
"""Share of a landed foot's need (:func:`_landing_need`) the read-ahead (:func:`_ahead`) sees
in its contact (0: none, as before session 18)."""
LAND_AHEAD_SPAN = 0.1
"""Seconds of a contact over which that need fades out (a smootherstep from the strike): the
swing reads ahead of the landing's hold of the heel above its sinking coach's, not of all of
the coach's sinking after it. Session 22 (issue 10, the correction's jumps): 0.05 s before,
so that the read-ahead saw about one frame of that hold and the swinging heel was caught at
its clearance within two frames, its knee's correction changing by up to 5.3 deg a frame
(limp_left at VR 1.4; brisk at VR 2.5 6.0); over 0.1 s the lift comes in over more frames
before the strike (4.0; 4.6). 0.2 s took the jumps a little lower but lifted a swing whose
foot rides a raised pelvis (sneaking on circle:2 at VR 1.8-2.5) by more than its landing
carries: the foot stepped down 2-3 mm in its landing frame (0.6 mm at 0.1 s)."""
LAND_AHEAD_LOWEST: float | None = 0.2
"""Radians: for a foot struck toes first steeper than this (the coach's pitch at the strike,
:func:`_pivot_strike`), the landed foot's need read ahead (:func:`_landing_need`) is how far
its target holds its lowest point above its coach's (the smooth maximum of its four points'
clearances), not its heel's (session 24; None: the heel's for every foot); not at constraint
4 (a foot laid flat). Only limp_left's right foot strikes so (0.57-0.89 rad on its extremity at
VR 1.0-2.5, its coach's heel 0.1 m up; tired's toes-first strikes at VR 0.3 are 0.03 rad, the
others' heel strikes +0.09 to +0.47). Its heel's need was 0: the swing read nothing ahead,
its target held the extremity 6 mm up while its coach's sank 13 mm a frame, and its knee's
correction rose 9 deg in the strike's frame (VR 2.5). With its landing started where the swing
left it at the fast walks (:data:`LAND_MATCH_STEEP`), 5 deg. For every foot (-1.0), tired's
flatter heel strikes (0.1-0.15 rad) read their sinking toes too: small gains (its jumps at VR
1.4 2.72 -> 2.67 deg), but outside the walks meant; this gate keeps them to the bit."""
AHEAD_SOFTNESS = 0.0005
"""Rounding (metres) of that filter's minimum with its input (as DZ_AHEAD_SOFTNESS's)."""
TOES_UP_AT_REST = True
"""The toes' lift filter (TOES_UP_TIME) rests on the need wherever the foot does not swing,
and starts from rest on it in the foot's first frame of swing (session 12): run through the
stance on a need of 0, it met the take-off's need (3.5-5.4 mm in the first frame) as a fall
followed at once, and carried that frame's rate on: the toes' lift kept rising by 1-2 mm
for two frames after the need had gone."""
PIVOT_WEIGHT = 4.0
"""Extra weight of the pivot's target in the correction's least squares."""
FLOOR_SOFTNESS = 0.0012
"""Width (metres) of the smooth maximum that keeps every target point above the floor."""
CLEAR_SOFTNESS = 0.0012
"""Width (metres) of the smooth maximum that lifts a swinging foot clear of the floor."""
HOVER_SOFTNESS = 0.0005
"""Width (metres) of the softplus that holds a landed point on or above the floor (a point
on the floor is left 0.35 mm above it; 0.04 mm before the landing round, where a forefoot
slapping down with its coach stopped at the floor within a frame)."""
PIVOT_HOVER = 0.002
"""Half-width (metres) of the rounding (:func:`~freewalk.walking.smooth.smooth_ramp`) that
holds a landed foot's pivot on or above the floor: on it from 2 mm below, at its coach's
height (or its landing's descent) from 2 mm above (session 8; before, the softplus of
HOVER_SOFTNESS, which a coach's toes sinking by 5 mm a frame at the take-off crossed within
a frame). A pivot on the floor is left 0.3 mm above it. (4 mm was measured first: jitter
0.7 % lower on five clips, but the foot bearing the weight on the bumpy ramp of constraint 5
stood 1.07 mm above the field, median, against 0.91 mm at 2 mm and 0.77 mm before.)"""
LAND_PHASE = 0.97
APPROACH = 0.3
TILT_SOFTNESS = 0.02
"""Width (sine of the pitch) over which the tilt onto a slope sets in (see _slope_tilt)."""
"""Part of the swing (up to LAND_PHASE) over which a swinging foot is turned to the slope
it will land on."""
"""The cycle phase (t%) by which a released foot is back on its coach: its planned landing."""
LANDING_TURN = 0.12
"""Seconds of a contact over which the stretched leg's roll a foot landing on its ball or
toes had in its first frame on the floor is eased in
(:func:`freewalk.walking.stance_parts_kernel.landing_stage`; 0: at once)."""
LANDING_GLIDE = 0.05
"""Seconds over which a landed foot's held pivot comes to rest from the speed its coach's
pivot drifts from its anchor in the contact's first frame (:func:`_landing_glide`; 0, or
LANDING_GLIDE_SLOW 0: held at once). At constraint 4 below FLAT_GLIDE_FC and for a foot
landing on its forefoot (FLAT_GLIDE_TOE); not at 5.
Longer, the glide reaches the frames where the foot is down on the floor at VR 1.0 and
faster: it slides there."""
LANDING_GLIDE_SLOW = 0.065
"""LANDING_GLIDE of the slow walks, below a cycle frequency fc of LANDING_GLIDE_SLOW_FC[0]
Hz, blended by a smootherstep of fc to LANDING_GLIDE by LANDING_GLIDE_SLOW_FC[1] (their
landed foot comes down over more frames)."""
LANDING_GLIDE_SLOW_FC = (0.7, 0.8)
LANDING_GLIDE_SLOWEST = 0.1
"""LANDING_GLIDE of the slowest walks (session 25): below a cycle frequency fc of
LANDING_GLIDE_SLOWEST_FC[0] Hz, blended by a smootherstep of fc to LANDING_GLIDE_SLOW by
LANDING_GLIDE_SLOWEST_FC[1] (exactly LANDING_GLIDE_SLOW from there: VR 0.6 and faster to the
bit). At VR 0.3 the landed pivot comes down over LAND_EASE_SLOW (0.3 s) and the foot's
coach drifts on for longer than 0.065 s. The six styles' VR 0.3 line clips, C3: 0.065 (as
before) / 0.08 / 0.1 / 0.13 / 0.16 s 1.5032 / 1.4986 / 1.4951 / 1.4910 / 1.4882 times their
coaches' jitter, the largest slide 0.04 mm (tired) up to 0.1 s, 0.15 at 0.13 s, 0.35 at 0.16
(0.1 s at VR 0.6 slid limp_left 3.1 mm)."""
LANDING_GLIDE_SLOWEST_FC = (0.45, 0.55)
FOREFOOT_PITCH = (0.1, 0.2)
"""Radians of the coach's pitch below the floor's slope at a strike over which constraint 4
counts a foot as landing on its forefoot (:func:`_forefoot_share`, for FLAT_GLIDE_TOE):
limp_left's short leg strikes at 0.63-0.71 rad; the heel strikes at
+0.1-0.25, tired at VR 0.3 toes a little down at 0.03 (a flat landing, left as it was)."""
FLAT_GLIDE_FC = (1.3, 1.6)
"""Cycle frequencies (Hz; read from Ds% as :func:`_slow_band` reads it) over which constraint
4's heel strikes stop gliding (:func:`_flat_glide_share`): below FLAT_GLIDE_FC[0] every landed
foot glides to rest as constraint 3's (LANDING_GLIDE) and is laid flat on its anchors moved
with its glide; from FLAT_GLIDE_FC[1] only those that struck on their forefoot
(FLAT_GLIDE_TOE). Every style reads 1.06 / 1.22 / 1.48 Hz at VR 1.4 / 1.8 / 2.5: the whole
glide at VR 2.5 slid default / proud / brisk's flat feet 2.6-4.5 mm (issue 4: 2 mm at most),
(1.25, 1.45) held them at once there (the twelve VR 2.5 C4 walks 1.302 times their coaches'
jitter, the largest slide 0.89 mm), (1.3, 1.6) glides them by 0.36 of their drift (1.276,
1.50 mm; (1.4, 1.7): 1.253, 4.02 mm). None: heel strikes held at once, as before session
25."""
FLAT_GLIDE_TOE = True
"""Constraint 4: a foot that struck the floor on its forefoot (its coach's pitch at the strike
below the floor's slope, :func:`_forefoot_share`) glides to rest as constraint 3's does
(LANDING_GLIDE, :func:`_landing_glide`), by that share, at every speed (a heel strike from
FLAT_GLIDE_FC[1] is held at once as before, to the bit). Without it limp_left's short
leg, which lands on its toes on the move and leaves within 4-6 frames, was held where it
struck while its coach's foot went on 8-13 mm a frame: its ankle's third differences
3,700 m/s^3 in the frames after the strike against constraint 3's 250-800 (8 s, line, VR
1.0). False: off, as before session 25."""
LANDING_TURN_HEEL = 2.0
"""The heel's share of the pivot at the strike over which that roll's easing fades out (a
smootherstep of the share over it: a foot landing on its heel, the share 1, eases half of
it). 0.25 before session 21: tired at VR 0.3 lands toes down with 0.33-0.44 of its pivot on
its heel, took its stretched leg's roll at once and its toes came down 3.5 mm further than
its coach's in the frame it landed (with LAND_LOW; 8 s, line, C3: jitter 2.204 -> 2.087 x
its coach's). A foot landing on its heel has no stretched roll to ease at the strike (every
other walk of the grid as before)."""
RELEASE_SPAN = 0.6
"""Part of the swing (from take-off to LAND_PHASE) over which a released foot returns to
its coach (the slow walks': RELEASE_SPAN_SLOW)."""
RELEASE_SPAN_SLOW = 0.9
"""RELEASE_SPAN of the slow walks: between cycle frequencies fc of RELEASE_SLOWEST_FC[1] and
RELEASE_SLOW_FC[0] Hz, blended by a smootherstep of fc to RELEASE_SPAN by RELEASE_SLOW_FC[1]
and, below, by RELEASE_SLOWEST_FC[0] (fc read from the support's share, as
:data:`LEAVE_TOES_SLOW`'s gate reads it; :func:`_release_spans`): the default gait takes all
of it at VR 0.6-0.8, 0.82 of it at VR 1.0, 0.05 at VR 1.2, none at VR 0.3 and from VR 1.3 (to
the bit). Not on a height field (constraint 5). A longer return lets the foot gather its
coach's speed over more of its swing (session 20: the grid's VR 0.6 / 1.0 jitter C3 1.490 /
1.508 -> 1.455 / 1.438, C4 1.535 / 1.672 -> 1.489 / 1.600); the price is the RMSE to the coach,
the foot off it longer (up to +0.48 deg; at VR 0.3 no jitter gain for it, at VR 1.1-1.2 the
RMSE over 5 deg with the gate a band higher)."""
RATE_SPAN_SLOW = 0.18
"""RATE_SPAN of the slow walks, gated as RELEASE_SPAN_SLOW is (0.16: one landing lost, tired
circle:2 VR 1.0; 0.2: a little less of VR 0.6's gain and more RMSE)."""
RELEASE_SLOW_FC = (0.8, 1.0)
"""Cycle frequencies (Hz) over which the release's span and its rate's go from
RELEASE_SPAN_SLOW and RATE_SPAN_SLOW to RELEASE_SPAN and RATE_SPAN (a smootherstep)."""
RELEASE_SLOWEST_FC = (0.4, 0.55)
"""Cycle frequencies (Hz) over which they come in from RELEASE_SPAN and RATE_SPAN (the
slowest walks')."""
MIN_RELEASE = 0.1
"""Shortest part of a cycle over which a released foot returns to its coach."""
REACH = 0.997
"""Fraction of a leg's length (hip to ankle) beyond which the pelvis is lowered."""
DZ_SOFTNESS = 0.016
"""Half-width (metres) of the rounded maximum (:func:`~freewalk.walking.smooth.ramp_max`)
over the legs' needs that plans the pelvis offset. (Session 8: was a square-root smooth
maximum 8 mm wide, which lowers the pelvis by 4 mm where the two needs are equal: at every
landing both legs came within a few millimetres of their reach without needing the pelvis
lower, and it dipped by 3 mm and rose again within 0.2 s; the rounded maximum is exact
beyond its width and lifts by 5/32 of it where they are equal.)"""
DZ_PREFER_SOFTNESS = 0.016
"""Half-width (metres) of the rounded maximum of that and the preference below (6 mm of a
square-root smooth maximum before session 8)."""
LIFT_SPAN = 0.2
"""Part of the release over which a foot leaving the floor is lifted from LIFT_START to
SWING_LIFT (a smootherstep; 0.06 before session 12, less than a frame's progress at VR 1.4)."""
LIFT_SPAN_FIELD = 0.06
"""Part of the release over which a foot leaving a height field is lifted to SWING_LIFT, from
0 (LIFT_START and LIFT_SPAN are for level floors: on the bumpy ramp they let a foot at VR 0.6
slide 2.3 mm within the band as it left)."""
SWING_LIFT = 0.006
"""Clearance (metres) of a swinging foot's every point above the floor."""
TOES_UP_FIELD_SHARE = 0.75
"""On a height field (session 16): share of a swinging foot's toes' need (their clearance,
:func:`_swing_clearance` of its two toe points) met by turning the foot up about its heel;
the whole foot's clearance lifts it by what its points still need (1: all of it turned, as
before). There the need is the ground under the toes as they pass over it (a bump's slope
ahead of them), and turning the foot by all of it traced the bumps' profile in the ankle:
the ankles' excess jitter lay 85-95 % in their own swing. A lift of the whole foot shares it
with the knee and hip, whose lever is longer."""
TOES_UP_FIELD_SPAN = 0.05
"""Part of the swing from its take-off over which that share falls from 1 (a smootherstep):
the toes leave the field turning up, as on a level floor."""
SWING_GROUND = 0.5
"""On a height field (session 24): share of the mean ground's rise between the body and a
swinging foot (the floor averaged as the body rides it, :func:`_swing_ground`) by which the
foot is raised, eased in over its swing: it comes down onto a slope ahead, where its coach's
foot, which rides with the body, sinks below the floor (4 cm at VR 1.4 on the 10 % ramp)
and its clearance caught it within a dozen frames, tracing the ground under its points (the
swing knee's correction changed by 6 deg in a frame). 0: none, as before. Half of it: the
clearance keeps the rest (all of it lifted the swing above its coach's by more than the
floor asks: RMSE to the coach +0.15-0.46 deg, VR 1.8 past 5; 0.25 / 0.75 measured, session
24 in docs/correction.md)."""
SWING_GROUND_LANDING = True
"""On a height field (session 25): the ground a swinging foot is raised to (SWING_GROUND) is
the floor under its landing foreseen from its held heel and the cycle length, over the
ground the body walks on by then (:func:`_landing_ground`; within a few mm of where its
coach's heel struck on the grid's bumpy ramp, the default gait at VR 0.3-2.5), fixed over a
swing but for the body's ground's blend into the landing, so that the lift is smooth in time.
False: session 24's (:func:`_swing_ground_now`), the floor's mean around the coach's ball
blended over the swing's last APPROACH into the floor under its heel, over the body's ground
now: the heel sweeping over the bumps then moved the lift by up to 4 mm a frame (VR 1.0's
pops 1.90 times the coach's, 1.26 with it; six-case jitter mean 2.011 -> 1.988)."""
SWING_GROUND_FAST_FC = (1.3, 1.45)
"""Cycle frequencies fc (Hz, read from the support's share as :func:`_fast_share` reads it)
over which SWING_GROUND falls to 0 (a smootherstep): VR 1.8 walks at 1.22 with all of it, VR
2.5 at 1.48 without it (there it took the bumpy ramp 2.445 -> 2.485 times its coach's jitter
and 6.00 -> 6.09 deg from its coach, its jumps the same)."""
LEAVE_LIFT = 0.00075
"""Metres a foot about to take off is lifted straight up by the end of its support state
(:func:`_leaving`; 0: none, as before session 14: its toes held on the floor to the last
frame, then stepped through the 5 mm contact band). 1.5 mm before session 15's toes' lift
(LEAVE_TOES), which does the rest."""
LEAVE_FIELD = True
"""A foot about to take off from a height field rises first too (:func:`_leaving`, LEAVE_LIFT
and LEAVE_TOES over the ground under its targets; session 24; False: straight from the
field into its swing's clearance, as before). On the bumpy ramp its toes had left the
field in a step: VR 0.3 / 0.6 2.362 / 1.866 -> 2.081 / 1.771 times the coach's jitter,
the other four within 0.01, jumps, slides and landings as before."""
LEAVE_LIFT_FLAT = 0.0015
"""LEAVE_LIFT under constraint 4 (whose flat foot is let go by its own filter, and which keeps
session 14's take-off: the toes' lift, LEAVE_TOES, cost it 1.483 -> 1.500 on the six clips)."""
LEAVE_SPAN = 0.05
"""Share of a cycle before the support state's end over which that lift rises."""
LEAVE_SPAN_FLAT = 0.2
"""LEAVE_SPAN under constraint 4 (LEAVE_SPAN before session 24), whose foot has no toes' lift
(LEAVE_LIFT_FLAT alone): lifted over the last 5 % of the cycle, its toes rose slower than
constraint 3's in the last contact frames and then faster (default gait at VR 0.3: 1.8, 2.8,
2.3 mm a frame over the last contact frame and the first two of the swing, constraint 3's 2.6,
2.6, 2.3). Over 20 % the whole change is in the frames before the take-off (default gait, 8 s:
frames -8..+3 about the take-offs carry 1,600 of the 2,100 m/s^3 the third differences lose
at VR 0.6, 33,900 of 36,600 at VR 2.5). Session 24, the constraint 4 clips, six styles on a
line: VR 0.3 1.735 -> 1.719, VR 0.6 (both paths) 1.408 -> 1.393, VR 1.0-2.5 1.368 -> 1.362
(0.1 / 0.15 / 0.25: 1.368 / 1.364 / 1.363 there); the grid's 72 C4 walks 1.4507 -> 1.4412
(0.15: 1.4424, limp_left on a line at VR 0.3 RMSE 4.94 deg against 4.95 with 0.2)."""
LEAVE_AGE = 0.1
"""Seconds of a contact before which a foot is not lifted so (one landing late in its
support state)."""
LEAVE_TOES = 0.003
"""Metres the toes of a foot about to take off are lifted by (turned up about its heel, as
the swing lifts them first, :func:`_toes_up`) at the top of a smootherstep that rises from
LEAVE_TOES_BEFORE seconds before its support state's end to LEAVE_TOES_AFTER after it; the
foot leaves at the part of it it has reached (0.86 of it, 2.6 mm) and at its rate, so the
swing's lift takes over from toes already rising (session 15; 0: none)."""
LEAVE_TOES_SLOW = 0.005
"""The toes' lift at take-off (LEAVE_TOES) of the slow walks: below a cycle frequency fc
of LEAVE_TOES_SLOW_FC[0] Hz, blended by a smootherstep of fc to LEAVE_TOES by
LEAVE_TOES_SLOW_FC[1] (fc read from the support's share as :func:`_stretch_softness` reads
it: the default gait reads 0.38 Hz at VR 0.3: 5 mm; 0.62 at VR 0.6: 4.2 mm; 0.86 at VR 1.0
and faster: LEAVE_TOES, to the bit). At VR 0.3-0.6 the coach's toes are 30-40 mm
under the floor as the foot leaves and its swing's clearance (LIFT_START of SWING_LIFT,
3.6 mm) is a step up of the toes in the first swing frame; toes lifted higher before it
leave less of a step
(session 19: two helpers found it at VR 0.3, 5 mm best of 4-10, and at VR 0.6, 4-4.5 mm best
of 3-5; one gate joins them: at VR 0.6, 5 s, jitter 1.454 with 3 mm, 1.440 / 1.439 / 1.450
with 4 / 4.5 / 5 mm, 1.438 with this gate). Constraint 3 only."""
LEAVE_TOES_SLOW_FC = (0.55, 0.72)
"""Cycle frequencies (Hz) over which the toes' lift at take-off goes from LEAVE_TOES_SLOW to
LEAVE_TOES (a smootherstep)."""
LEAVE_TOES_FAST = 0.001
"""The toes' lift at take-off (LEAVE_TOES) of the fast walks: above a cycle frequency fc of
LEAVE_TOES_FAST_FC[1] Hz, blended by a smootherstep of fc from LEAVE_TOES at
LEAVE_TOES_FAST_FC[0] (fc read as LEAVE_TOES_SLOW reads it: every style reads 1.06 / 1.22 /
1.48 Hz at VR 1.4 / 1.8 / 2.5; VR 1.4 and slower: LEAVE_TOES, to the bit). At VR 1.8-2.5 the
toes lifted less as the foot leaves take less of a turn into the ankle's last contact frames,
where the support passes from the ball to the extremity (session 25, constraint 3, five
styles on a line and circle:2 at VR 1.8 and 2.5, clips and stepped walkers: jitter -0.011 /
-0.012 on average, at most +0.004; largest jump -0.03; pops +0.014, at most +0.034, brisk
line VR 2.5 0.966 -> 1.000; 0 mm: -0.005 at VR 1.8 and up to +0.010 on sneaking; 0.5 / 1.5 /
2 mm: -0.010 / -0.011 / -0.008). Constraint 3 only."""
LEAVE_TOES_FAST_FC = (1.1, 1.22)
"""Cycle frequencies (Hz) over which the toes' lift at take-off goes from LEAVE_TOES to
LEAVE_TOES_FAST (a smootherstep)."""
LEAVE_TOES_BEFORE = 0.1
"""Seconds before the support state's end from which the toes' lift rises."""
LEAVE_TOES_AFTER = 0.04
"""Seconds after the support state's end at which the toes' lift (cut at the take-off) would
reach LEAVE_TOES."""
LEAVE_HIGH = 0.002
"""Height (metres) of a foot's lowest target point above the floor from which its take-off
lift and toes' lift (:func:`_leaving`) fade out, to none at LEAVE_HIGH + LEAVE_HIGH_SPAN (a
smootherstep): a foot whose coach has left the floor before its support state ends (brisk at
VR 1.0-1.8, 8-19 mm up in its last contact frame) is not lifted further, as the swing's
clearance that the lifts lead into does not lift it either (session 16; the lifts cut at the
take-off were a step there)."""
LEAVE_HIGH_SPAN = 0.006
"""Width (metres) of that fade."""
LIFT_START = 0.6
"""Share of SWING_LIFT a foot leaving the floor is lifted by from its first frame in the swing
(session 12). The lift there is a step by necessity: a foot whose lowest point moves within
the 5 mm band of the floor (``metrics.CONTACT_BAND``) counts as sliding, and the toes leave
at 7-12 mm a frame; 3.6 mm, with the clearance's roundings, takes them out of the band in
that frame in every style at VR 0.3-2.5 on a line and circle:2 (0.5 of it did not: 2.0 mm
slides). Not on a height field (LIFT_SPAN_FIELD). Before, the
whole clearance within the first frame: the toes rose 7 mm there against their coach's 3."""
RATE_SPAN = 0.1
"""Part of a cycle over which a released foot's take-off rate fades."""
STRETCH = 0.99
"""Fraction of a leg's length (hip to ankle) beyond which a foot on the floor rolls further
onto its toes."""
STRETCH_SOFTNESS = 0.01
"""Width (metres) of the smooth onset of that roll (a softplus of the ankle's excess over
the limit), from fc 1.0 Hz as the gate reads it (VR 1.4 walks at 1.055;
:func:`_stretch_softness`)."""
STRETCH_SLOW_SOFTNESS = 0.006
"""That width in the slowest walks' support (session 16): at VR 0.3 the 10 mm softplus's
tail reported 3.7-6.9 mm of excess with the leg within reach, and the roll it asked for
raised the heel as the pivot handed over from it (0.005 took limp_left's RMSE to its coach
past 5 deg under constraint 4)."""
STRETCH_SLOW_FC = (0.7, 1.0)
"""Cycle frequencies fc (Hz) below which the slow width holds, and by which it is blended
(a smootherstep) back to STRETCH_SOFTNESS (VR 0.3 / 0.6 / 1.0 / 1.4 walk at fc 0.407 /
0.575 / 0.743 / 0.879; read back from the support share, as the gate reads it, 0.384 /
0.624 / 0.862 / 1.055 in every style); read as the support's share of the cycle, Ds% =
0.752 - 0.143 fc (3.3), the prediction's ``stance``. Session 20: was (0.5, 0.57), the slow
width at VR 0.3 only; from 0.7 Hz the slow width holds at VR 0.6 too, and VR 1.0 walks
with 8.3 mm (the wide onset's tail lifted the landed heel 8-10 mm over the loading
response there, which the landing knee followed); VR 1.4 and faster keep STRETCH_SOFTNESS
exactly."""
STRETCH_SLOW_RAMP = 0.001
"""Seconds of a contact over which the slow width comes in from the strike (a smootherstep:
the landing frame keeps the wide onset, whose roll holds up a foot that lands flat, as
tired's; 5 mm from the strike itself, tired at VR 0.3 had 3.19 times its coach's jitter,
pops 1.64)."""
STRETCH_SLOW_RAMP_FLAT = 0.03
"""STRETCH_SLOW_RAMP for a foot laid flat (constraint 4, session 20): the narrow onset
brought in at once after the strike let the roll that held up a flat-landing foot go within
a frame, and with the slow width up to 0.7 Hz limp_left's landing knee jerked there at VR 0.6
(1.698 -> 1.851 times its coach's jitter, pops 1.16); over 0.03 s, 1.730 and 1.00. Constraint
3 keeps the 1 ms ramp (0.03 s there, six styles on a line: VR 0.3 / 0.6 1.863 / 1.410 ->
1.901 / 1.419)."""
STRETCH_HOLD_TIME = 0.02
"""Time constant (seconds) of the critically damped filter through which a foot on the floor
lets go of its stretched leg's roll onto its toes in the loading response
(:func:`freewalk.walking.stance_parts_kernel.held_stage`; 0: at once, as before session 13).
0.015-0.04 were measured: within 0.3 % of each other on six clips, the longer ones worse for tired
at VR 2.5."""
STRETCH_HOLD_SOFTNESS = 0.001
"""Rounding (radians) of that filter's smooth maximum with the roll the leg needs (the
smooth maximum's tail leaves the roll about this much above the need while the filter rests
on it: at 0.002, brisk on a line at VR 2.5 slid 0.96 mm, 0.39 without the hold, 0.38 at
0.001; on the six clips 0.0005-0.002 are within 0.1 %)."""
SLAP_TIME = 0.05
"""Time constant (s) of the filter whose lag smooths the coach foot's slap about its heel at
the strike (:func:`freewalk.walking.stance_parts_kernel.slap_stage`; 0: none). 0.015 s before
session 18, whose lag about the heel (SLAP_PIVOT_HEEL) pays with a slower, smaller lag: the
correction's largest change two frames after a strike at VR 1.4 came under 3 deg."""
SLAP_SPAN = 0.15
"""Seconds of a contact over which the coach's pitch acceleration drives it."""
SLAP_SHARE = 0.4
"""The share of the coach's pitch acceleration that the lag answers (0.7 before session
18)."""
SLAP_FIELD_TIME = 0.015
SLAP_FIELD_SHARE = 0.7
"""SLAP_TIME and SLAP_SHARE on a height field (constraint 5; session 18): the slower lag
slid the bumpy ramp's feet (sliding mean at VR 1.4 0.041 -> 0.049 mm a frame, jitter 2.193 ->
2.202 times the coach's over its six speeds); the lag there is main's of session 17."""
SLAP_PIVOT_HEEL = 0.5
"""Share of the way the slap's lag turns the foot about its coach's heel rather than about
the pivot (:func:`freewalk.walking.stance_parts_kernel.slap_held_rows`; 0: about the pivot, as
before session 18)."""
STRETCH_HOLD_FROM = 0.1
STRETCH_HOLD_SPAN = 0.2
"""Seconds of a contact from which the hold fades out (a smootherstep), and over how long:
held into the late support, the roll's hold moved the take-off (on the six clips the
jitter rose from 1.45 to 1.52 times the coach's, the other leg's take-off in the frames
after a strike)."""
FOLLOW_SPAN = 0.4
"""Part of the swing over which a swinging foot comes to follow the pelvis offset."""
CLEAR_PUSH_SOFTNESS = 0.45
"""Metres of width per metre of push (session 24): where the pelvis follow (:func:`_swing_lift`)
pushes a swinging foot down by d, the smooth maximum that lifts it back to its clearance is
CLEAR_SOFTNESS + CLEAR_PUSH_SOFTNESS d wide instead of CLEAR_SOFTNESS, so the foot's lowest
point comes to its clearance as one smooth function of its height there and of the push,
W softplus((x - d) / W) (x its height over the clearance before the follow), not the follow
then a clamp 1.2 mm wide. The coach's heel comes down through the clearance at 6-13 mm a frame
in the swing's last frames while the pelvis is lowered by 2-4 mm: followed, then clamped, the
foot's height stopped within a frame or two (its third difference 100-400 m/s^3 against its
coach's). Wider, the foot stays up to about 1 mm higher at the strike (the landed foot comes
down from the clearance over LAND_EASE as before). Only where the foot last struck on its heel
or its toes (:data:`CLEAR_PUSH_PITCH`). 0: the clamp of CLEAR_SOFTNESS (main before it)."""
CLEAR_PUSH_PITCH = (0.08, 0.14)
"""Radians: :data:`CLEAR_PUSH_SOFTNESS` none where the coach's pitch at the foot's last strike
(:func:`_strike_pitch`, the walk motor's strikes repeat) is under the first in size, all of it
from the second (a smootherstep of its absolute value; a foot's first swing reads the state's
0, none). Tired strikes flat (3-6 deg): widened, its landing knee shook more (VR 1.0 1.253 ->
1.306 x its coach's at 0.6); limp_left's one foot strikes on its toes (-36 deg) and gains."""
PREFER = 1.0
RIDE = 1.0
"""On a height field (constraint 5): share of the coach feet's mean depth under the floor
(:func:`_ride_depth`) by which the pelvis is expected to rise, so that a stretched leg rolls
its foot onto its toes to let it (the body rides over the ground). 0.7 of the feet's deepest
points' mean before session 15; of the mean over their points 0.7 shook least but left the
walk further from its coach (RMSE up to 5.12 deg at VR 1.8), 1.2 turned the correction by
more than 3 deg between frames at VR 0.3."""
RIDE_ROUNDING = 0.02
"""On a height field: width (metres) over which a coach foot's point's depth under the floor
is rounded where it crosses the floor (:func:`_ride_depth`)."""
PREFER_HIGH_SOFTNESS = 0.004
"""On a height field: width (metres) of the smooth maximum of the two ankles' vertical moves
that the pelvis prefers to follow (the higher foot: the one stepping up)."""
PREFER_UNCLEARED = True
"""On a height field (session 16): the ankles' vertical moves that the pelvis prefers to
follow leave out a swinging foot's lift to clear the field (``Targets.raised``): a foot
lifted over a bump is not a foot stepping up, and the pelvis (13 joints ride on it) followed
the clearance's every frame (False: as before)."""

"""Share of the feet's mean depth under the floor (their coach's) the pelvis is expected to
rise by when a stretched leg's foot is rolled onto its toes."""
"""Share of that mean taken over the feet on the floor only (the rest over both feet)."""
"""Share of the feet's mean vertical move that the pelvis follows where the legs allow."""
DZ_TIME = 0.2
"""Time constant (seconds) of the filter the pelvis offset's preference goes through.
(Session 8, the pelvis at fast speeds: 0.1 s before; at VR 2.5 the preference follows a
take-off foot's release, 50-67 mm above its sunk coach, up by 20-23 mm within 0.15 s, and
the stance leg's reach takes it down again soon after: the slower filter rises less.)"""
DZ_AHEAD = 0.15
"""Seconds ahead over which the pelvis offset is lowered for the legs' coming need, read
from the cycle before (:func:`~freewalk.walking.smooth.lookahead`; 0: none)."""
DZ_AHEAD_TIME = 0.03
"""Time constant (seconds) of the filter run backwards over that coming need."""
DZ_AHEAD_SOFTNESS = 0.0005
"""Half-width (metres) of the tail-less rounding of that filter's minimum with its input."""
DZ_RISE_TIME = 0.03
"""Time constant (seconds) of the filter the pelvis offset rises through."""
DZ_RISE_SOFTNESS = 0.002
"""Width (metres) of the smooth minimum that keeps it below what the legs allow (0.5 mm
before session 8: the pelvis falling with a leg's reach turned within a frame or two, and
the knees, nearly straight, carried the turn many times over)."""
DZ_RISE_TIME_MID = 0.05
"""DZ_RISE_TIME at the slow and middle speeds (session 23; :func:`_rise_time`): between
DZ_RISE_MID_FC[1] and [2] Hz the pelvis offset rises through a filter of 0.05 s, blended by
smootherstep of the cycle frequency to DZ_RISE_TIME below [0] and above [3] (exactly
DZ_RISE_TIME there). The offset's third differences are largest in the loading response and
the push-off, where a leg's need for the pelvis down falls and the offset rises after it:
at VR 0.6-1.4 the knees are 62-89 % of the jitter's excess over the coach's and the 13
joints on the pelvis 8-25 %. Not at VR 0.3 (limp_left there is 4.85-4.98 deg from its coach,
issue 4's bound 5), nor at VR 2.5 (the knee's jumps there rose by 0.9 deg), nor on a height
field (constraint 5)."""
DZ_RISE_MID_FC = (0.45, 0.55, 1.1, 1.3)
"""The cycle frequencies (Hz, read from Ds% as :func:`_slow_band` reads it) of
DZ_RISE_TIME_MID's band: rising from 0 at [0] to 1 by [1], 1 to [2], falling to 0 by [3]."""
DZ_RISE_TIME_FAST = 0.0175
"""DZ_RISE_TIME in a fast walk's push-off (session 25, :func:`_rise_time`): while a foot is
in DZ_RISE_FAST_PHASE of its own cycle (its pivot handed over from the base to the ball,
S+17 / S+18 at VR 2.5) the pelvis offset rises through a filter of 0.0175 s, so that it
follows that stance leg's need down as the need falls (7 -> 0.5 mm in three frames at VR 2.5)
rather than leaving the leg short under a pelvis held low: the knee then flexed 2-2.5 deg a
frame while its coach's straightened 2 deg a frame (the correction's 4-6 deg jump, the most
common one at VR 2.5). Above DZ_RISE_FAST_FC only (exactly DZ_RISE_TIME or DZ_RISE_TIME_MID
below its first bound, and on a height field)."""
DZ_RISE_FAST_FC = (1.3, 1.45)
"""The cycle frequencies (Hz, read from Ds%) over which DZ_RISE_TIME_FAST comes in, by a
smootherstep of fc (VR 1.8 reads 1.22 Hz, VR 2.5 1.48: the middle speeds keep their bits)."""
DZ_RISE_FAST_PHASE = (0.30, 0.33, 0.35, 0.40)
"""A foot's phase of its cycle (t%, 3.3: 0 at its heel strike) over which DZ_RISE_TIME_FAST
comes in: rising by a smootherstep from [0] to [1], whole to [2], gone by [3] (the push-off
band of :func:`_push_off_share`)."""
DZ_SMOOTH_TIME = 0.008
"""Time constant (seconds) of the critically damped low-pass, both ways, the pelvis offset
goes through last (:func:`_pelvis_smoothed`; 0: none). Session 15: the offset's third
differences (8 m/s^3 at VR 0.6) ride on the 13 joints above the hips. 0.01 s merged with
constraint 4's let-go filter (FLAT_TIME) kept proud on circle:2 at VR 2.5 5.001 deg from its
coach at constraint 4 (issue 4's bound 5); 0.008 s: 4.96."""
DZ_SMOOTH_LAG = 0.002
"""How far (metres) that filter may lag above the offset it smooths (a pelvis coming down
for the legs' need follows it within this)."""
DZ_SMOOTH_MARGIN = 0.001
"""How far (metres) below what the legs allow at the frame (their need joined with the
preference, before the look-ahead) the smoothed offset stays."""
DZ_SMOOTH_ROUNDING = 0.004
"""Half-width (metres) of the tail-less rounded minimums that keep it below those two."""
DZ_SMOOTH_EASE = 0.2
"""Seconds from the walk's first frame over which that smoothing comes in (a smootherstep
from the offset itself): the filter starts at rest, and the offset rises a millimetre a frame
in a fast walk's first frames (its lag there slid the planted foot 1 mm; 0: none)."""
DZ_SMOOTH_TIME_SLOW = 0.03
"""DZ_SMOOTH_TIME of the slowest walks (session 25; :func:`_smooth_rows`): below a cycle
frequency fc of DZ_SMOOTH_SLOW_FC[0] Hz, blended by a smootherstep of fc to DZ_SMOOTH_TIME by
DZ_SMOOTH_SLOW_FC[1] (exactly DZ_SMOOTH_TIME from there: VR 0.6 and faster to the bit). A
slow walk's cycle lasts about 2.5 s (the default gait at VR 0.3: 147 frames at 60 fps), and
the offset's turns, which the rise filter (DZ_RISE_TIME, 0.03 s) and the look-ahead follow in
a few frames whatever the cycle's length, are as sharp as a fast walk's: the 13 joints that
ride on the pelvis carried a fifth of the default gait's excess jitter over its coach's at VR
0.3. Smoothed over 0.03 s, they keep 0.6 of that excess and the RMSE to the coach moves by
0.04 deg at most (the rise filter slower instead, 0.05 s: limp_left 4.90 -> 5.21 deg, over
issue 4's 5). Constraint 4 takes it too."""
DZ_SMOOTH_SLOW_FC = (0.45, 0.55)
"""Cycle frequencies (Hz, read from the support's share as :func:`_slow_band` reads them) over
which the smoothing's time constant and margin go from their slow values to DZ_SMOOTH_TIME and
DZ_SMOOTH_MARGIN (a smootherstep; LAND_EASE_SLOW_FC's band)."""
DZ_SMOOTH_MARGIN_SLOW = 0.0
"""DZ_SMOOTH_MARGIN of the slowest walks, gated as DZ_SMOOTH_TIME_SLOW is; not at constraint
4 (there it took the twelve VR 0.3 clips 1.698 -> 1.701 times their coach's jitter). The
margin keeps the smoothed offset a millimetre under what the legs allow; smoothed over 0.03 s
the offset lags into that bound in the frames before each strike (the legs' reach binds as
the swinging foot comes down), and the rounded minimum turns it there: tired at VR 0.3 (8 s,
line) the riders' (the 13 joints on the pelvis, and the hips) excess third differences fell
by 40 % with no margin, all of it in the sixth of the cycle before each strike (session 25:
the twelve VR 0.3 clips at constraint 3 1.515 -> 1.505, tired 1.947 -> 1.904, the RMSE to the
coach 0.01-0.03 deg lower; 0.00025 / 0.0005 m: 1.5045 / 1.5064 on the six line walks against
1.5032)."""
LAND_EASE = 0.15
"""Seconds over which a landed foot comes down from its swing clearance, held in place."""
LAND_EASE_SLOW = 0.3
"""LAND_EASE of the pivot's descent (:func:`freewalk.walking.plan_kernel.pivot_rows`) for the
slowest walks (session 20): below LAND_EASE_SLOW_FC[0] Hz the landed pivot comes down over
0.3 s, blended by a smootherstep of the cycle frequency to LAND_EASE by LAND_EASE_SLOW_FC[1]
(exactly LAND_EASE from there). At VR 0.3 (fc 0.38-0.41 Hz) a descent of 0.15 s stepped the
target ankle's height through the loading response; the landing knee followed it."""
LAND_EASE_SLOW_FLAT = 0.3
"""LAND_EASE_SLOW for a foot laid flat (constraint 4). 0.16 s from session 20 to 23, when the
longer descent raised limp_left's RMSE to its coach at VR 0.3 to 4.99 deg (issue 4's margin);
after sessions 21-23 limp_left on a line at VR 0.3 is at 4.91 deg with 0.16 s and 4.92 with
0.3 s, and the short descent was the largest term of constraint 4's excess over constraint 3
at VR 0.3: the landing ankle held for two frames after the strike and then came down 2.3 mm a
frame (default gait; constraint 3's 0.8-1.1), the landing knee's third differences at frames
+1..+5 391-615 m/s^3 against constraint 3's 12-89 (session 24: the twelve VR 0.3 clips at
constraint 4 1.846 -> 1.778 times their coach's jitter; 0.25 s 1.779, 0.35 / 0.4 s higher)."""
LAND_EASE_SLOW_FC = (0.45, 0.55)
"""The band of cycle frequency (Hz) over which LAND_EASE_SLOW hands over to LAND_EASE (fc read
from the support's share as :func:`_stretch_softness` reads it): VR 0.6 (0.58-0.62 Hz) and
faster keep LAND_EASE."""
LAND_LOW = 0.5
"""Share of how far a landed foot's lowest point lies below its pivot at its strike (the
shares' mean of its heel's, ball's and extremity's heights over the floor, its coach's toes
down) that its pivot's descent is held up by further, eased out with it (session 21;
:func:`freewalk.walking.plan_kernel.pivot_rows`; 0: none). The swing clears the foot by its
lowest point, the descent held its pivot at SWING_LIFT: a foot landing toes down (tired at
VR 0.3: its toes 2.4-4.4 mm below its pivot) stepped down by that much in the frame it landed,
2.8 mm more than its coach's own (the whole of it, 1: the strike held too high, its
following frames stepped instead; 0.5 of it: the landing frame as its coach's). A foot
landing on its heel, its pivot there, has none of it (0, to the bit). Gated as
LAND_EASE_SLOW is (below LAND_EASE_SLOW_FC[0] Hz, blended out by LAND_EASE_SLOW_FC[1]: VR
0.3's walks; limp_left at VR 0.6, whose one foot lands 2-3 mm below its pivot over the 0.15 s
descent, shook more with it, 1.599 -> 1.652 x its coach's). Not on a height field
(constraint 5), nor in a mandatory support range."""
LAND_LOW_FLAT = 0.4
"""LAND_LOW for a foot laid flat (constraint 4), whose descent is LAND_EASE_SLOW_FLAT's."""
LAND_SOFTNESS = 0.003
"""Width (metres) of the smooth maximum of that descent and the coach's own height."""
LAND_HEEL = 0.5
"""Share of a landed heel's own lift that the foot keeps while it comes down (from
LAND_HEEL_TIME after its strike to LAND_EASE), where the pivot's shares' mean of its points'
lifts is less (the coach's heel sunk under the floor while its toes are still up): the mean
let the sunk heel's lift go as the pivot handed over to the ball (session 12; 0: the mean
alone, as before)."""
LAND_HEEL_TIME = 0.015
"""Seconds after the strike over which that share sets in (a smootherstep; session 13: was
HEEL_HOLD, 0.03 s). In the frame after the strike (at 60 fps) the heel's hold has begun to
hand the pivot over and the coach's heel still sinks: the share at 0.57 of itself there
(with its rounding's 5/32 of LAND_HEEL_ROUNDING where the excess is 0) held the heel at 6.15
mm, between 6.24 and 8.35 (6.57 in full), so the landing leg's shortening stopped dead at
the strike and the knee's third difference was 3,000 m/s^3 against its coach's 43 (default
gait, VR 1.4); with the share in full from that frame, 2,200. Not for a foot laid flat
(constraint 4, :func:`_lay_flat`): it is held at the pivot's hover, so the share lifts the
whole flat foot, and the earlier onset did not pay there (six clips 1.651 -> 1.654 x the
coach's jitter, the grid's mean 1.825 -> 1.829, one more case with a pop beyond 1.5 x): it
keeps HEEL_HOLD."""
LAND_HEEL_ROUNDING = 0.01
"""Half-width (metres) of the rounding of that excess of the heel's lift to 0 below."""
LAND_HEEL_SLOW = 0.9
"""LAND_HEEL in the slowest walks (session 21; blended by a smootherstep of the cycle
frequency over LAND_EASE_SLOW_FC, as the pivot's longer descent; not for a foot laid flat,
constraint 4), whose share comes down with the pivot, over LAND_EASE_SLOW: at VR 0.3 the
heel's hold hands the pivot over to the ball in two frames after the strike, the ball held
at its coach's height and the heel 8 mm above its coach's, and LAND_HEEL's half kept the held
point coming down 1.0 mm in the second frame as the stretch's roll came in (VR 0.3's
six line clips, C3, 1.703 / 1.698 times the coach's jitter at 0.75 / 0.9, 1.713 at 1)."""
LAND_HEEL_ROUNDING_SLOW = 0.002
"""LAND_HEEL_ROUNDING in the slowest walks (the same gate): the wide rounding lifts a heel
whose excess is 0 by 5/32 of it, set in at the frame after the strike (0.8 mm in a frame at
LAND_HEEL; with 2 mm at LAND_HEEL_SLOW, 0.3 mm)."""
STRETCH_HEEL_PITCH = 0.05
"""The coach's pitch at the strike (radians, toes up) from which, in the slowest walks (the
same gate), the stretch's gate on the heel's share (:func:`_stretch`'s ``(1 - heel)^2``)
opens no faster than the pivot comes down (the square root of a smootherstep of the contact's
age over LAND_EASE_SLOW: the gate a smootherstep), blended from 0 at a flat strike (session
21; 0: never). At VR 0.3 the heel's hold (HEEL_HOLD, two frames) opened it on the
softplus tail's roll of 0.08-0.1 rad: the foot turned 3 / 9 / 5 mrad in the three frames
after the strike, the target ankle rising 1.2 mm over its coach's and back over five frames.
A foot that lands flat (tired) keeps its roll whole from its landing frame; not for a foot
laid flat (constraint 4)."""
FLATTEN = 1.0
"""Share of a sunk pivot's lift that turning the foot towards flat takes off its ankle."""
FLATTEN_SOFTNESS = 0.01
"""Width (metres) of the smooth onset of that lift."""
FLATTEN_RATE = 0.02
"""Lever (metres) below which the turn is damped (a pivot under the ankle)."""
FLATTEN_MAX = 0.15
"""Largest turn (radians) towards flat (up to FLATTEN_FAST_FC[0])."""
FLATTEN_FAST_MAX = 0.1
"""That largest turn in the fastest walks (session 17): at VR 1.8 the turn reached 0.13 rad
in the last four frames of a contact, the toes' extremity sinking, and the knee's
correction changed by 3.9 deg in a frame at the take-off (0.1: 2.9 deg, jitter 1.277 ->
1.245 times the coach's); at VR 0.6-1.4 the wider turn pays (0.12 everywhere: default 0.6
1.469 -> 1.543)."""
FLATTEN_FAST_FC = (1.08, 1.2)
"""Cycle frequencies fc (Hz) from which the largest turn is blended (a smootherstep of fc)
from FLATTEN_MAX to FLATTEN_FAST_MAX, and by which it is there, read as
:func:`_stretch_softness` reads it (the default gait at VR 1.4 / 1.6 / 1.8 / 2.5 reads
1.055 / 1.142 / 1.223 / 1.476)."""
FLATTEN_CLAMP = 0.5
"""Width (a share of the turn wanted) over which that turn is bounded by the way to flat."""
FLATTEN_PELVIS = 0.75
"""Share of the feet's mean lift the pelvis is expected to rise by (taken off the leg's
shortening)."""
ROLL_KEEP = 0.5
"""Share of its coach's roll a foot on the floor keeps (the rest levels it on the floor; its
support points lie on its long axis, so the roll does not lift them)."""
RISE_LOW = 1.0
"""Share of the slow walks' swinging or landing foot's lowest point's lift read by the
pelvis's expected rise (FLATTEN_PELVIS) instead of its pivot's (0: the pivot's everywhere,
as before session 22; see :data:`RISE_LOW_FC`)."""
RISE_LOW_FC = (0.65, 0.75)
"""Cycle frequencies (Hz) below which the rise reads RISE_LOW of the lowest point's lift in
the swing and the landing's ease, blended out (a smootherstep of fc) by the second."""
SHANK_FOLLOW = 0.4
"""Share of its shank's expected turn from the coach's that a foot on the floor pitches by."""
SHANK_CAP = 0.95
SHANK_CAP_SOFTNESS = 0.02
"""Share of the leg's length at which the two-link estimate's hip-to-ankle distance is
capped, rounded over SHANK_CAP_SOFTNESS of it (session 8: near a straight leg the arccos's
slope is unbounded, and a leg taking off turned its foot by 1.8 deg for one frame)."""
SHANK_KNEE = 0.2
"""Knee bend (radians) from which that pitch sets in, in full from twice as much."""
REST_LEVER = 0.1
"""Lever (metres) that prices a turn of a foot on the floor against a lift of it: turning
is preferred (the pivot stays on its anchor)."""
REST_SOFTNESS = 0.00005
"""Width (metres) over which a point's violation of the floor sets in (a softplus)."""
REST_STIFFNESS = 2000.0
"""Stiffness of the penalty on a point under the floor (per metre: a point on the floor is
left 0.1-0.2 mm above it, a fix of 10 mm leaves 0.005 mm under)."""
REST_NEWTON = 12
"""Newton iterations of that fix."""
FLAT_LAND = 0.05
"""Constraint 4: radians of its coach's pitch above the floor's slope (toes coming down)
within which a landed foot lies flat on its base."""
FLAT_LEAVE = 0.04
"""... and below it (the heel rising)."""
FLAT_LEAVE_FAST = 0.015
"""FLAT_LEAVE of the fastest walks (from FLAT_LEAVE_FAST_FC[1] Hz, blended in by a smootherstep of
fc from FLAT_LEAVE_FAST_FC[0]: :func:`_flat_leave`; FLAT_LEAVE: as before session 24). At VR 1.8
and 2.5 the coach's heel rises at 0.03-0.04 rad a frame and the foot was held flat 0.04 rad
into it, then let go through the heel-rising band and the let-go's filter at once: a narrower
edge lets it go earlier, with its coach. Session 24, the grid's 24 C4 walks at VR 1.8 / 2.5
(8 s): jitter 1.347 / 1.388 -> 1.335 / 1.342 times their coach's (0.04 / 0.03 / 0.02 / 0.01 /
0: 1.347 / 1.339 / 1.335 / 1.337 / 1.344 at VR 1.8, 1.388 / 1.371 / 1.351 / 1.336 / 1.332 at
2.5), jumps under 3 deg 0 -> 2 of 12 at VR 1.8, RMSE to the coach lower (brisk on a line at VR
1.8 3.58 -> 3.25 deg, sneaking on circle:2 5.07 -> 4.98 at VR 1.8 and 6.65 -> 6.54 at 2.5), the
largest slide 0.61 -> 0.38 mm (default on a line at VR 2.5); but limp_left at VR 2.5, already
beyond the pop target, pops more (line 1.71 -> 2.30, circle:2 6.51 -> 7.00 times its coach's;
0.01: 2.41 / 7.09). Wider for the slow walks (0.045 / 0.05 at VR 0.3-0.6: 1.557 -> 1.541 /
1.535) raised limp_left's RMSE at VR 0.3 to 4.97 / 4.99 deg: not taken."""
FLAT_LEAVE_FAST_FC = (1.1, 1.25)
"""Cycle frequencies (Hz; read from Ds% as :func:`_slow_band` reads it) over which the dead
zone's heel-rising edge narrows from FLAT_LEAVE to FLAT_LEAVE_FAST (the default gait reads 1.06
/ 1.22 / 1.48 Hz at VR 1.4 / 1.8 / 2.5; VR 1.4 and slower are as before, to the bit; (1.05,
1.2) measured the same, (1.15, 1.3) 0.004 higher at VR 1.8)."""
FLAT_BAND = 0.05
"""Radians beyond that dead zone over which constraint 3's further pitches and roll come
back."""
FLAT_REACH = 0.99
FLAT_REACH_BAND = 0.01
"""Share of a leg's length (hip to ankle, the foot flat on its anchors) beyond which a
flat foot lets its heel rise (in full FLAT_REACH_BAND further): a leg that cannot reach it
flat rolls it onto its toes, as under constraint 3 (held flat, the pelvis dropped 32 mm at
VR 2.5 and the heel let go 36 mm in a frame)."""
FLAT_REACH_BAND_SLOW = 0.02
"""Share of the leg's length over which the slow walks' flat foot lets its heel rise by its
leg's reach (FLAT_REACH_BAND's width below FLAT_REACH_SLOW_FC[0] Hz, blended by a
smootherstep of fc to FLAT_REACH_BAND by FLAT_REACH_SLOW_FC[1]; fc read from the support's
share as :func:`_stretch_softness` reads it; :func:`_flat_reach_band`). At VR 0.3-0.6 the
landing leg comes to its full length in the loading response: over 0.01 of it the reach's
share fell 0.76 -> 0.21 within four frames while the hand-over's weight rose 0.19 -> 0.96
(default gait at VR 0.6), a pulse of the lay-flat's weight that the landing knee followed
(session 19)."""
FLAT_REACH_SLOW_FC = (0.6, 0.72)
"""Cycle frequencies (Hz) over which the reach's band goes from FLAT_REACH_BAND_SLOW to
FLAT_REACH_BAND (the default gait reads 0.62 Hz at VR 0.6, 0.86 at VR 1.0: VR 1.0 and
faster are as before)."""
FLAT_ROLL_TIME = 0.08
"""Constraint 4: seconds of a contact over which the lay-flat's roll, level across the floor,
comes in (a smootherstep of the contact's time times the lay-flat's weight,
:func:`_flat_roll`; 0: with the weight alone, as before session 17). A forefoot landing
nearly flat (tired) has its weight at once, and its roll went level in its first frame on the
floor: 3-5 deg of foot inversion in a frame (tired on circle:2 at VR 0.6: 4.95 deg, the
correction's largest jump). 0.1 s turned the foot on its base more at VR 1.8 (median 0.124
-> 0.170 deg a frame, tests/test_walking_api.py's measure); 0.08 s leaves it as it was."""
FLAT_TIME = 0.02
"""Seconds: time constant of the critically damped filter through which constraint 4's
lay-flat lets go of a foot by its heel rising and its leg's reach (the shares of FLAT_BAND and
FLAT_REACH_BAND) from FLAT_TIME_FROM of a contact on (:func:`_flat_let_go`; 0: none, as
before session 15): the share's rate starts and ends at 0 instead of crossing its band within
two to three frames. 0.03 and 0.04 gain a little more jitter but move the foot further from
its coach (proud on circle:2 at VR 2.5: RMSE 4.88 -> 5.05 / 5.24 deg, over issue 4's 5)."""
FLAT_TIME_FROM = 0.1
"""Seconds of a contact before which that share is followed at once (the filter rests on it
there, and off the floor): in the loading response its pulse after the strike lagged, the
slow gaits' knee popped at the landing (limp_left at VR 0.3: 1.42 -> 1.58 times its coach's,
filtered from the strike on at 0.015 s)."""
FLAT_EASE = 0.05
"""Seconds of a contact over which the landing side of the dead zone opens under a foot
whose coach's toes are barely up (its width a smootherstep of the contact's time:
:func:`_landing_pitch`)."""
FLAT_EASE_STEEP = 0.1
"""... and under one whose coach's toes are FLAT_EASE_PITCH up or more (in between, a
smootherstep of the pitch; session 13)."""
FLAT_EASE_PITCH = 0.2
"""Radians (see FLAT_EASE_STEEP)."""
FLAT_LAND_BAND = 0.1
"""Radians of a landing foot's pitch, laid flat (:func:`_landing_pitch`), over which
constraint 3's further pitches and roll come back on the dead zone's landing side (FLAT_BAND
beyond FLAT_LAND before session 13)."""
FLAT_LAND_BAND_SLOW = 0.2
"""Radians: FLAT_LAND_BAND's width in the slow walks (below FLAT_LAND_SLOW_FC[0] Hz, blended
by a smootherstep of fc to FLAT_LAND_BAND by FLAT_LAND_SLOW_FC[1]; :func:`_flat_land_band`)."""
FLAT_LAND_SLOW_FC = (0.6, 0.72)
"""Cycle frequencies (Hz) over which the landing band goes from FLAT_LAND_BAND_SLOW to
FLAT_LAND_BAND."""
FLAT_HAND = 0.1
"""Seconds of a contact over which that weight is eased in under a foot whose coach struck
the floor with its toes up (:func:`_flat_hand_over`; 0: not eased, as in session 13, which
handed over within two frames)."""
FLAT_HAND_SLOW = True
"""Constraint 4: in the slowest walks the flat foot's hand-over (FLAT_HAND) and its roll's ease
(FLAT_ROLL_TIME) last as much longer as the landed pivot's descent does (LAND_EASE_SLOW_FLAT
over LAND_EASE below LAND_EASE_SLOW_FC[0] Hz, twice as long; blended by a smootherstep of fc
to exactly as long by LAND_EASE_SLOW_FC[1]: :func:`_flat_slow_scale`; False: as before
session 24). The foot that comes down over 0.3 s was laid flat over the 0.1 s of the faster
walks' hand-over: at VR 0.3 the hand-over's weight rose within six frames of a strike while
the pivot still came down (the twelve VR 0.3 clips at constraint 4 1.778 -> 1.738 times their
coach's jitter; FLAT_HAND alone 0.15 / 0.2 / 0.3 s 1.750 / 1.749 / 1.748 on six of them)."""
FLAT_HAND_TIMED = 0.8
"""Constraint 4: share of a heel strike's lay-flat weight on the dead zone's landing side that
is the contact's time alone (the FLAT_HAND ease, coming to FLAT_HAND_FAST_LEVEL in the fastest
walks; the rest by the pitch the foot keeps times that ease, as before: :func:`_flat_hand_timed`;
0: none, as before session 22). By the pitch the weight stayed near 0 for two frames after a
heel strike and then crossed its band in one (0.01 -> 0.39 -> 0.79 at frames +2..+4, default
gait at VR 1.4, the coach's toes coming down at 0.05 rad a frame): the hand-over from constraint
3's placement to the flat one was packed into the ease's last three frames; by the time it
spreads over all six. Its roll keeps the weight by the pitch (:func:`_lay_flat`): with the
time's weight, sneaking's foot (its toes up 0.1 rad for a third of its stance) was levelled 7
deg within 0.1 s (circle:2 at VR 1.0: the correction's largest change a frame 2.87 -> 4.28
deg). 0.7-0.9 measured alike (the grid's C4 clips 1.5173 / 1.5171 / 1.5174, 1.0: 1.5183; 0.8
and 0.7 take tired on a line at VR 1.4 under 3 deg, 3.07 -> 2.97)."""
FLAT_HAND_TIMED_FC = (1.25, 1.45)
"""Cycle frequencies (Hz) over which the level that weight by time comes to goes from 1 to
FLAT_HAND_FAST_LEVEL, by a smootherstep of fc (:func:`_flat_hand_level`; the default gait reads
1.06 / 1.22 / 1.48 Hz at VR 1.4 / 1.8 / 2.5)."""
FLAT_HAND_FAST_LEVEL = 0.5
"""The level a heel strike's weight by time comes to in the fastest walks (from
FLAT_HAND_TIMED_FC[1] Hz). At VR 2.5 the coach's toes never come down to the floor (0.05 rad at
the least, then up to 0.10 again before the heel rises), and the weight by the pitch rose, dipped
and rose (0.82, 0.16, 0.58 at frames +5, +10, +13, default gait); laid flat in full by time the
foot left its coach (proud on circle:2: RMSE 4.93 -> 5.19 deg, over issue 4's 5). 0.5 keeps the
weight's mean over the contact about as it was (default on a line 0.211 -> 0.204, proud on
circle:2 0.120 -> 0.175), its dip shallow (session 22)."""
FLAT_SWING_LOW = 0.9
"""Constraint 4: share of a lowered pelvis offset (dz < 0) that a swinging foot does not follow
(:func:`_flat_swing_follow`; 0: it follows all of it, as before session 21), in the walks whose
cycle frequency lies within FLAT_SWING_LOW_FC. Its flat trailing foot holds the pelvis 4-6 mm
lower than constraint 3's over the other leg's swing (the dead zone's FLAT_LEAVE under its
rising heel); the swinging foot, lowered with it, met its clearance as its heel came down onto
the floor and was lifted back within two to three frames (default gait at VR 1.0: 0, 3.1, 4.7
mm at 11, 9 and 8 frames before the strike), and the landing knee followed (session 21)."""
FLAT_SWING_LOW_FC = (0.65, 0.8, 1.1, 1.3)
"""Cycle frequencies (Hz): FLAT_SWING_LOW comes in by a smootherstep of fc from the first to the
second, and goes by one from the third to the fourth (the default gait reads 0.62 / 0.86 /
1.06 / 1.22 / 1.48 Hz at VR 0.6 / 1.0 / 1.4 / 1.8 / 2.5: VR 1.0 and 1.4 in full, 0.6 and 2.5
not at all; there the swing's knee bent further from its coach's: RMSE over 5 deg at VR 2.5,
tired's landings at VR 0.6 lost)."""
FLAT_SOFTNESS = 0.005
"""Radians over which the dead zone's edges are rounded."""
FLAT_LEAVE_ROUNDING = 0.05
"""Radians over which the dead zone's heel-rising edge (FLAT_LEAVE) is rounded, a rounding
without a tail (:func:`~freewalk.walking.smooth.smooth_ramp`: exact from FLAT_LEAVE -
FLAT_LEAVE_ROUNDING on; a foot lying flat keeps a little of its coach's pitch: on its base
it turns by 0.033 deg a frame, median, at VR 1.2; 0.08 rad, the first value, let it turn by
0.067, beyond constraint 4's fixed orientation, tests/test_walking_api.py; 0.0025 with the
former softplus). The pops at VR 2.5 with 0.05: 1.33, 1.43 and 1.52 x the coach's (default
line and circle:2, tired circle:2) against 1.28, 1.36, 1.52 with 0.08 and 1.74, 1.86 with
the softplus. (Session 8,
the pelvis at fast speeds: rounded over FLAT_SOFTNESS before, the edge was crossed in two
frames at VR 2.5, where the coach's heel rises by 0.035 rad a frame; the ankle's target
turned up by 5 mm/frame^2 while the stance leg was at its reach, and its knee, nearly
straight, popped: 1.6-1.7 times the coach's largest second difference.)"""
FLAT_TURN_SOFTNESS = 0.05
"""Constraint 4: radians of its coach's pitch over which the point a foot on the floor turns
about goes from its heel (toes up) to its ball (heel rising), a sigmoid of the pitch
(:func:`_flat_turn_heel`), once FLAT_TURN_TIME of the contact has passed (FLAT_SOFTNESS before
session 23, at every time). The coach's pitch crosses 0 at the heel's rise, where the
lay-flat lets go of the foot (:func:`_flat_let_go`) and the foot takes constraint 3's pitches
back: over FLAT_SOFTNESS the point jumped from heel to ball within a frame or two (0.995, 0.35,
0.001 at frames +14..+16 after a strike, default gait at VR 2.5, the coach's heel rising 0.033
rad a frame), the foot's move about it with it, and the stance knee followed (the C4 clip's
third differences over C3's at the let-go, frames -6..+6 about it, 19,400 -> 5,600 m/s^3
summed over the joints; jitter 1.489 -> 1.369 times its coach's). 0.04-0.06 measured alike
(session 23)."""
FLAT_TURN_TIME = 0.07
"""Seconds of a contact over which that softness comes in from FLAT_SOFTNESS (a smootherstep
of the contact's time, :func:`_flat_turn_heel`; 0: FLAT_TURN_SOFTNESS from the strike on). A
foot landing with its toes barely up (tired, brisk and limp_left at VR 0.3-0.6, 0.03-0.09 rad)
turns about its heel as it comes down: soft from the strike (0.04), the point went part way to
its ball in the air, and the landing foot moved more than its coach's (tired on a line at VR
0.6: 0.89 mm, jitter 1.484 -> 1.717). 0.05-0.1 s measured alike (the C4 grid's walks
1.485-1.486 at 0.04), 0.15 s 1.491."""
N_OFFSET = 7
"""A foot's offset from its coach: translation (3), rotation vector (3), roll (1)."""
LET_GO_PHASE = 0.3
"""t% of a leg from which a point out of its reach may hand the pivot on (past mid-support)."""
LET_GO_PHASE_BAND = 0.1
"""Part of the cycle over which that hand-over is eased in."""
STRETCH_ROUNDING = 0.003
"""Metres over which the stretch limit (STRETCH of the leg, or the coach's own stretch) is
rounded where the two are close (a hyperbolic smooth maximum). The coach's reach crosses
STRETCH at 2-4 mm a frame at 60 fps twice a support, 4-5 frames after the strike (where the
roll onto the toes turns from its rise to its fall) and 4-5 frames before the take-off: over
0.002 (before session 14) the limit turned within a frame, and the knee carried the kink.
0.004-0.005 gain a little more on six clips (jitter 1.386 against 1.388 at 0.003) but take
tired's largest correction change at VR 2.5 past 3 deg (2.95 -> 3.02); 1 mm more slack
everywhere instead (STRETCH 0.991) gains nothing."""
STRETCH_MIN_RATE = 0.02
"""Smallest rate of the ankle's distance per radian of extra pitch, in leg lengths (a leg
nearly straight along the foot's roll gets a bounded pitch)."""
STRETCH_MAX_PITCH = 0.6
"""Largest extra pitch onto the toes for a stretched leg, radians."""
REACH_ROUNDING = 0.002
"""Metres over which the reach (REACH of the leg, or the coach's) is rounded."""
MIN_RISE = 0.3
"""The hip stands at least this fraction of the leg's reach above its ankle's target."""
MIN_SWING_LEFT = 0.05
"""Shortest part of a cycle over which a swinging foot follows the pelvis in."""
MAX_RATE_STEP = 0.2
"""Largest change of t% between two frames over which a take-off's rate is measured (a longer
gap is a jump of the clock, not a rate)."""


def _clearance(pts: FloatArray, ground: FloatArray, clear: FloatArray) -> FloatArray:
    """How far (...) to lift each foot (its points (..., P, 3) over ``ground`` (..., P)) so
    that its lowest point is ``clear`` (...) above the floor: a smooth maximum over the
    points (a log-sum-exp of their shortfalls, CLEAR_SOFTNESS wide), then a softplus, so the
    lift varies smoothly and the foot keeps its shape. (Compiled:
    :func:`freewalk.walking.plan_kernel.clearance_parts` and ``clearance_rows``; the
    exponentials and the logarithm in NumPy.)"""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    # (np.shape, np.ascontiguousarray and :func:`~freewalk.model.rows.contiguous` inlined
    # where the arrays are so already: a step of one walker clears its feet twice or three
    # times)
    g = ground if type(ground) is np.ndarray and ground.flags.c_contiguous \
        else np.ascontiguousarray(ground)
    shape, n = g.shape[:-1], (pts.shape if type(pts) is np.ndarray else np.shape(pts))[-2]
    rows = math.prod(shape)
    scaled = np.empty((rows, n))
    top: FloatArray
    out: FloatArray
    top, out = np.empty((2, rows))  # (two rows of one array: one call)
    full = (*shape, n, 3)
    p_r = pts.reshape(rows, n, 3) if type(pts) is np.ndarray and pts.shape == full \
        and pts.flags.c_contiguous else contiguous(pts, full).reshape(rows, n, 3)
    c_r = clear.reshape(rows) if type(clear) is np.ndarray and clear.shape == shape \
        and clear.dtype == np.float64 and clear.flags.c_contiguous \
        else contiguous(clear, shape, np.float64).reshape(rows)
    plan_kernel.clearance_parts(p_r, g.reshape(rows, n), c_r, CLEAR_SOFTNESS, scaled, top)
    # (the exponentials' sums compiled, ``sum_rows``: the reduction's order, P < 8 terms)
    exp = np.exp(scaled, out=scaled)
    plan_kernel.sum_rows(exp, out)
    plan_kernel.clearance_rows(top, np.log(out), CLEAR_SOFTNESS, out)
    return out.reshape(shape)


def _heel_pivot(pts: FloatArray) -> FloatArray:
    """The point under a foot's heel (its points (..., 4, 3)) at its toes' height where they
    are lower (np.minimum's: NaN wins): what the toes turn up about (compiled:
    :func:`freewalk.walking.plan_kernel.heel_pivot_rows`, reading the points where they lie)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    a = pts if type(pts) is np.ndarray and pts.dtype == np.float64 \
        else np.asarray(pts, dtype=np.float64)
    out = np.empty((*a.shape[:-2], 3))
    plan_kernel.heel_pivot_rows(a.reshape(-1, 4, 3), out.reshape(-1, 3))
    return out


def _level(fl: Floor) -> bool:
    """The floor's heights do not depend on where (:class:`~freewalk.model.floor.FlatFloor`,
    :class:`~freewalk.model.floor.LevelFloor`): heights of points of one shape are the same
    array's, whichever points."""
    return type(fl) is LevelFloor or type(fl) is FlatFloor


def _swing_clearance(free: BoolArray, pts: FloatArray, ground: FloatArray, clear: FloatArray
                     ) -> FloatArray:
    """:func:`_clearance` of the swinging feet (``free``, (...)), 0 for the others (all 0,
    without computing it, when no foot swings: double support)."""
    if not _COUNT_NONZERO(free):  # (free.any(), without its Python)
        return np.zeros(free.shape)
    out = np.where(free, _clearance(pts, ground, clear), 0.0)
    return out if type(out) is np.ndarray else np.asarray(out)


_COUNT_NONZERO: Callable[[NDArray[Any]], int] = (
    np.core.multiarray.count_nonzero)  # type: ignore[attr-defined]
"""``np.count_nonzero`` of an array: NumPy's compiled function, without its Python wrapper
and dispatcher."""


def _sole_pitch(sites: FloatArray) -> FloatArray:
    """The sine of the rise of a foot's sole line, heel to extremity (its points (..., 4, 3);
    compiled: :func:`freewalk.walking.plan_kernel.sole_pitch_rows`)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    a = sites if type(sites) is np.ndarray and sites.dtype == np.float64 \
        and sites.flags.c_contiguous else np.ascontiguousarray(sites, dtype=np.float64)
    shape = a.shape[:-2]
    out = np.empty(shape)
    plan_kernel.sole_pitch_rows(a.reshape(-1, 4, 3), out.reshape(-1))
    return out


def _slope_tilt(slope: FloatArray, pitch: FloatArray) -> FloatArray:
    """How far (the sine of the angle) to tilt a coach foot of ``pitch`` (the sine of its
    long axis's rise) onto a floor of ``slope``: by the slope where its coach's foot lies
    between level and the slope (it lies on the floor) or pitches away from the slope's side
    (a heel rising on a rise: relative to the floor), not at all where it pitches beyond the
    slope (a heel striking a rise keeps its coach's pitch; tilted by the slope as well, it
    landed dorsiflexed by the slope more than its coach)."""
    lo, hi = np.minimum(slope, 0.0), np.maximum(slope, 0.0)
    return np.asarray(slope - soft_clamp(pitch, lo, hi, TILT_SOFTNESS))


def _approach(sites: FloatArray, ball: FloatArray, foot_x: FloatArray,
              phase: FloatArray, r_phase: FloatArray, h: FloatArray, fl: Floor) -> FloatArray:
    """The offset (..., 7) that tilts a swinging foot, about its heel, onto the slope of the
    floor it is coming down on (the sole's pitch of anchors laid through its heel, as far as
    :func:`_slope_tilt` tilts a foot on the floor), eased in over the last APPROACH of its
    swing: it lands already tilted. Zero on flat ground."""
    heading = heading_of(foot_x)
    laid = anchor_layout(np.zeros(heading.shape, dtype=np.intp), sites[..., 0, :], heading,
                          h[..., None], fl)
    slope = _sole_pitch(laid)
    whole = clip(np.mod(phase - r_phase, 1.0) / np.maximum(LAND_PHASE - r_phase, 0.05),
                    0.0, 1.0)
    ease = np.where(r_phase < 0.0, 0.0,
                    smootherstep(clip((whole - 1.0 + APPROACH) / APPROACH, 0.0, 1.0)))
    lateral = _lateral(heading)
    tilt = _slope_tilt(slope, _sole_pitch(sites))
    rot = -(ease * np.arcsin(clip(tilt, -1.0, 1.0)))[..., None] * lateral
    arm = sites[..., 0, :] - ball
    shift = arm - _rotated(rot, np.zeros(3), arm, np.zeros(3))
    return np.concatenate([shift, rot, np.zeros((*heading.shape, 1))], axis=-1)


def _rest_fix(x: FloatArray, deficit: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The smallest rigid fix (lift L, pitch theta) (...) of a foot's points (..., 4) at
    signed distances ``x`` ahead of its pivot, so that each rises by L + theta x to cover
    its ``deficit`` (how far it is under the floor): min L^2 + (REST_LEVER
    theta)^2, the constraints by a stiff penalty on a softplus of their violation (so the fix
    varies smoothly as points come and go), by Newton's method (the problem is convex).
    (Compiled: :func:`freewalk.walking.plan_kernel.rest_step`; the logistic's hyperbolic
    tangent in NumPy.)"""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    shape, n = deficit.shape[:-1], deficit.shape[-1]
    rows = math.prod(shape)
    xs = contiguous(x, deficit.shape, np.float64).reshape(rows, n)
    ds = np.ascontiguousarray(deficit, dtype=np.float64).reshape(rows, n)
    lam, th = np.zeros(rows), np.zeros(rows)
    r, arg = np.empty((rows, n)), np.empty((rows, n))
    consts = np.array([REST_SOFTNESS, REST_STIFFNESS, REST_LEVER ** 2])
    plan_kernel.rest_step(xs, ds, r, r, True, consts, lam, th, arg)
    for _ in range(int(REST_NEWTON)):
        plan_kernel.rest_step(xs, ds, r, np.tanh(arg), False, consts, lam, th, arg)
    return lam.reshape(shape), th.reshape(shape)


def _rest_rigid(sites: FloatArray, ball: FloatArray, pivot: FloatArray, d_s: FloatArray,
                rot_s: FloatArray, headings: FloatArray, fl: Floor, contact: BoolArray
                ) -> tuple[FloatArray, FloatArray]:
    """The rigid move (``d_s`` of the ball, rotation vector ``rot_s``) of each foot on the
    floor, turned about the image of its ``pivot`` by a pitch (and lifted by what turning
    cannot do, see :func:`_rest_fix`) so that none of its points is under the floor: on a
    bump the sole rests on the points that carry it, the foot keeps its shape (per-point
    maxima would bend it, and the legs could not follow). Two rounds (the ground is read
    again where the first one moved the points)."""
    fwd = np.stack([np.cos(headings), np.sin(headings)], axis=-1)
    lateral = _lateral(headings)
    on = contact.astype(np.float64)
    for _ in range(2):
        pts = _rotated_points(rot_s, ball + d_s, sites, ball)
        piv = _rotated(rot_s, ball + d_s, pivot, ball)
        x = np.add.reduce((pts - piv[..., None, :])[..., :2] * fwd[..., None, :], axis=-1)
        deficit = fl.height(pts) - pts[..., 2]
        lam, th = _rest_fix(x, deficit)
        lam, th = lam * on, th * on

        fix_rot = -th[..., None] * lateral
        moved = _rotated(fix_rot, piv, ball + d_s, piv)
        moved[..., 2] += lam
        d_s = moved - ball
        rot_s = _composed(fix_rot, rot_s)
    return d_s, rot_s


@dataclass(frozen=True)
class Variant:
    """What a constraint (and the support mode) asks of the planned targets."""

    hold: bool = True
    """The foot on the floor is held on its anchors, at its anchored heading (constraints
    3-5); else it follows its coach horizontally, only its height is corrected (1, 2)."""
    tilt: bool = True
    """The foot on the floor is tilted to the sole's slope and rolled level on it (all but
    constraint 1, which keeps its coach's orientation)."""
    uneven: bool = False
    """The floor is a height field (constraint 5): the rigid foot rests on the points that
    carry it, turns to the slope it lands on, and the body rides over the ground."""
    phases: bool = False
    """The walk motor's support states are mandatory (5.1 E): a foot in its support state
    is on the floor from its first frame, however high its coach holds it."""
    flat: bool = False
    """The foot's whole orientation is fixed while it bears weight on its base (constraint
    4): laid flat on the floor at its anchored heading, as its coach's comes flat, until
    its coach's heel leaves (see :func:`_lay_flat`)."""


@dataclass(frozen=True)
class Chunk:
    """What every stage of the plan reads: a chunk of frames (axis 0) of the prediction, its
    support analysis, the state carried from the chunk before, the constraint's variant, and
    the coach legs' forward kinematics."""

    geo: LegGeometry
    pred: Prediction
    sup: Supports
    state: SupportState
    variant: Variant
    st: LegState
    """The coach legs (5.1 C): their sites, joints and foot axes."""
    anchors: FloatArray
    """(F, ..., 2, 4, 3) the points the feet on the floor are held to."""
    headings: FloatArray
    """(F, ..., 2) the heading they are held at, radians."""

    @staticmethod
    def of(geo: LegGeometry, pred: Prediction, sup: Supports, state: SupportState,
           variant: Variant) -> Chunk:
        st = leg_fk(geo, pred.root, pred.local[..., 0, :, :], pred.q_coach, pred.heights)
        anchors, headings = sup.anchors, sup.headings
        if not variant.hold:
            # (constraints 1 and 2: the foot's anchors are its coach's points on the floor,
            # at every frame, its heading its coach's: only the heights are corrected)
            anchors = st.sites.copy()
            anchors[..., 2] = pred.floor.height(st.sites)
            headings = heading_of(st.foot_x)
        # (every field given, without the frozen dataclass's __init__)
        return built(Chunk, geo=geo, pred=pred, sup=sup, state=state, variant=variant, st=st,
                     anchors=anchors, headings=headings)

    @once
    def sites(self) -> FloatArray:
        """(F, ..., 2, 4, 3) the coach feet's support points. (This and :attr:`contact`:
        cached, as the stages read them a dozen times a chunk, each a call as a property.)"""
        return self.st.sites

    @once
    def ball(self) -> FloatArray:
        """(F, ..., 2, 3) the coach feet's balls (the point a swinging foot turns about).
        (This and the joints below: C-contiguous copies, made once a chunk, as the kernels
        take them.)"""
        return np.ascontiguousarray(self.st.sites[..., 2, :])

    @once
    def hip(self) -> FloatArray:
        return np.ascontiguousarray(self.st.pivots[..., 0, :])

    @once
    def ankle(self) -> FloatArray:
        return np.ascontiguousarray(self.st.pivots[..., 4, :])

    @once
    def coach_heading(self) -> FloatArray:
        """(F, ..., 2) the heading of each coach foot's long axis, radians."""
        return heading_of(self.st.foot_x)

    @once
    def lateral(self) -> FloatArray:
        """(F, ..., 2, 3) the horizontal axis across each foot at its held heading, pointing
        left (:func:`_lateral`)."""
        return _lateral(self.headings)

    @once
    def full(self) -> FloatArray:
        """(F, ..., 2) each leg's full length, hip to ankle, metres."""
        g = self.geo
        return np.asarray(g.leg * self.pred.heights[..., None])

    @once
    def contact(self) -> BoolArray:
        """(F, ..., 2) the feet in contact (the support analysis's)."""
        return self.sup.contact

    @property
    def landed(self) -> FloatArray:
        """(F, ..., 2) 0 at the start of a contact, rising to 1 over LAND_EASE."""
        return smootherstep(clip(self.sup.since / LAND_EASE, 0.0, 1.0))

    @once
    def steps(self) -> FloatArray:
        """(F,) the frames' time steps for the plan's filters (:func:`time_steps`, once a
        chunk: each filter call would compute them again)."""
        return time_steps(self.pred.time, self.pred.time.shape[0], self.state.last_time)


@dataclass(frozen=True)
class Pivot:
    """The point a foot on the floor pivots about: heel, ball or toes' extremity, blended."""

    weights: FloatArray
    """(F, ..., 2, 3, 1) the shares of heel, ball and extremity."""
    tilt: FloatArray
    """(F, ..., 2) the sine of the slope the foot is tilted to."""
    untilted: FloatArray
    """(F, ..., 2) the slope the coach's pitch is read against."""
    at: FloatArray
    """(F, ..., 2, 3) the pivot on the coach foot."""
    held: FloatArray
    """(F, ..., 2, 3) where it is held: on its anchors (hovering as a landed foot comes
    down)."""
    swung: BoolArray
    """(F, ..., 2) the foot has been off the floor before, from a contact it left or from the
    walk's start (its landing comes down from a swing)."""
    low: FloatArray = field(default_factory=lambda: np.zeros(2))
    """(..., 2) how far each foot's descent is held up further at its last strike, its lowest
    point below its pivot (LAND_LOW of it; carried)."""
    strike: FloatArray | None = None
    """(F, ..., 2) the coach's pitch at the strike of each foot's contact
    (:func:`_pivot_strike`; None: the state's, a pivot made without it)."""
    stretch_weights: FloatArray | None = None
    """(F, ..., 2, 3) the shares the stretch reads (:func:`_stretch`): the pivot's, the heel's
    held back in a slow walk's loading response (STRETCH_HEEL_PITCH; None: the pivot's)."""
    glide: FloatArray | None = None
    """(F, ..., 2, 3) how far the landing glide (:func:`_landing_glide`) moved ``held`` (None:
    not moved): constraint 4 lays the foot flat on its anchors moved as far
    (:func:`_lay_flat`)."""

    @property
    def stretch_shares(self) -> FloatArray:
        """(F, ..., 2, 3) :attr:`stretch_weights`, else the pivot's own shares."""
        return self.weights[..., 0] if self.stretch_weights is None else self.stretch_weights

    def strike_or(self, carried: FloatArray) -> FloatArray:
        """(..., 2) the strike's pitch of the chunk's last frame, else ``carried``."""
        return np.asarray(carried, dtype=np.float64) if self.strike is None else self.strike[-1]

    @property
    def heel(self) -> FloatArray:
        return self.weights[..., 0, 0]

    @property
    def ball(self) -> FloatArray:
        return self.weights[..., 1, 0]

    @property
    def extremity(self) -> FloatArray:
        return self.weights[..., 2, 0]


def _pivot_weights(ch: Chunk, foot: tuple[int, int, int], anchor_rows: FloatArray
                   ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """The tilt, the untilted slope (the slope the coach's pitch is read against), the
    height above which the coach's heel lands on it (:func:`_pivot`) and the coach's heel
    height, each (F, B, 2) (``foot``), with the logistic shares of the pivot's heel and
    extremity (2, F, B, 2), their ``tanh`` taken: the heel while the coach's toes are up,
    then the ball, then the extremity (the coach's pitch is the target's pitch on the floor:
    the target is the coach foot tilted by the sole's slope). Compiled:
    :func:`freewalk.walking.pivot_kernel.pivot_front`, then NumPy's ``np.tanh`` (the shares'
    ``sigmoid``), finished by ``pivot_rest``."""
    import freewalk.walking.pivot_kernel as pivot_kernel  # numba loads on first use

    st, uneven, tilted = ch.st, ch.variant.uneven, ch.variant.tilt
    mode, tilt_in = pivot_kernel.TILT_SLOPE if tilted else pivot_kernel.TILT_NONE, _NO_TILT
    if uneven and tilted:
        # (on a height field, a heel striking a rise keeps its coach's pitch: see
        # _slope_tilt; its rounded clamp NumPy's logaddexp)
        tilt_in = _rows(_slope_tilt(_sole_pitch(ch.anchors), _sole_pitch(ch.sites)),
                        ch.contact.shape)
        mode = pivot_kernel.TILT_GIVEN
    c = ch.contact.shape
    foot_x, toe_x = _coach_rows(st.foot_x, c), _coach_rows(st.toe_x, c)
    tilt, untilted, level, heel_z = np.empty((4, *foot))  # (four of one array: one call)
    args = np.empty((2, *foot))
    pivot_kernel.pivot_front(anchor_rows, foot_x, toe_x, mode, tilt_in, uneven, PIVOT_BAND,
                             tilt, untilted, level, heel_z, args)
    np.tanh(args, out=args)  # (the shares' sigmoid: NumPy's, as it took it)
    return tilt, untilted, level, heel_z, args


_NO_TILT = np.zeros((1, 1, 2))
""":func:`_pivot_weights`'s given tilt where the kernel reads none (a level floor)."""


def _coach_rows(x: FloatArray, shape: tuple[int, ...]) -> FloatArray:
    """A coach foot's point ``x`` (F, ..., 2, 3) as (F, B, 2, 3) rows, where it lies (any
    strides: the coach's points are views of its joints) where its axes are so already."""
    if shape[2:] and not shape[3:] and x.shape == (*shape, 3):
        return x
    if not shape[2:] and x.shape == (*shape, 3):
        return x[:, None]
    return _rows(x, shape, (3,))


def _rows(x: NDArray[Any], shape: tuple[int, ...], tail: tuple[int, ...] = ()) -> NDArray[Any]:
    """``x`` broadcast to ``shape`` + ``tail`` (``shape`` a chunk's (F, ..., 2) per foot),
    C-contiguous, as the kernels take it: (F, B, 2) + ``tail``, B the walkers."""
    full = (*shape, *tail)
    # (:func:`~freewalk.model.rows.contiguous`'s test inlined: ``x`` itself, without the
    # call, where it is already so; a step of one walker asks for about 30 of these)
    a = x if type(x) is np.ndarray and x.shape == full and x.flags.c_contiguous \
        else contiguous(x, full)
    # (the number of axes by slices, not len()'s call)
    if shape[2:] and not shape[3:]:  # (one batch axis: the rows' shape already)
        return a
    if not shape[2:]:  # (one walker: a batch of one, the view by indexing, not a call)
        return a[:, None]
    return a.reshape(shape[0], math.prod(shape[1:-1]), shape[-1], *tail)


def _rows_many(shape: tuple[int, ...], tail: tuple[int, ...], *xs: NDArray[Any]
               ) -> list[NDArray[Any]]:
    """:func:`_rows` of each of ``xs``, in one call (its test inlined: a kernel of the plan
    takes a dozen of these)."""
    full = (*shape, *tail)
    if shape[2:] and not shape[3:]:  # (one batch axis: (F, B, 2), the rows' shape already)
        return [x if type(x) is np.ndarray and x.shape == full and x.flags.c_contiguous
                else contiguous(x, full) for x in xs]
    if not shape[2:]:  # (no batch axis: (F, 2))
        return [(x if type(x) is np.ndarray and x.shape == full and x.flags.c_contiguous
                 else contiguous(x, full))[:, None] for x in xs]
    return [_rows(x, shape, tail) for x in xs]


def _pivot(ch: Chunk) -> Pivot:
    """The pivot of each foot and where it is held (4.3: a support point fixed in the
    world). The shares of :func:`_pivot_weights`; a foot that lands on its heel pivots about
    it alone as it lands (the logistic hands over to the ball over HEEL_HOLD of its
    contact); late in the support, a heel or ball its leg can no longer reach hands the
    pivot on to the points ahead (the foot rolls onto them), smoothly with the distance. A
    landed point comes down from the swing's clearance over LAND_EASE, held in place (not
    the first contact of a walk: that one has no swing before it), keeping a share of its
    heel's own lift as the pivot hands over (LAND_HEEL). Compiled:
    :mod:`freewalk.walking.pivot_kernel`'s ``pivot_front`` and ``pivot_rest`` (about
    :func:`freewalk.walking.plan_kernel.pivot_rows` and ``held_rows``, the hover's power
    inside: session 18), around NumPy's ``tanh`` of the shares."""
    import freewalk.walking.pivot_kernel as pivot_kernel  # numba loads on first use

    fl, anchors, contact, state, geo = ch.pred.floor, ch.anchors, ch.contact, ch.state, ch.geo
    frames = contact.shape[0]
    walkers = contact.shape[1] if contact.shape[2:] and not contact.shape[3:] \
        else math.prod(contact.shape[1:-1])  # (one batch axis: without math.prod's call)
    foot = (frames, walkers, 2)
    c = contact.shape
    anchor_rows, site_rows = _rows_many(c, (4, 3), anchors, ch.sites)
    tilt, untilted, level, heel_z, sig = _pivot_weights(ch, foot, anchor_rows)
    strike = _pivot_strike(ch, untilted.reshape(c))
    strike_r = _rows(strike, c)
    stretch_w = np.empty((*foot, 3))
    # (measured from the floor: on a height field an anchor may stand above it, where the
    # rigid sole rests on other points)
    sites = ch.sites
    ground_sites = fl.height(sites)
    ground_anc = ground_sites if _level(fl) else fl.height(anchors)
    weights, at, held = np.empty((3, *foot, 3))  # (three of one array: one call)
    swung = np.empty(foot, dtype=np.bool_)
    since_r, phase_r, contact_r = _rows_many(c, (), ch.sup.since, ch.pred.cycle.phase, contact)
    stance_r = _rows(ch.pred.stance[..., None], c)  # (the support's share, per foot)
    ground_s, ground_a = _rows_many(c, (4,), ground_sites, ground_anc)
    was_on, was_swung = _rows_many((1, *c[1:]), (), state.contact[None], state.swung[None])
    # (the landing's lift below the pivot at each foot's last strike: carried in and out)
    low = np.array(state.land_low, dtype=np.float64).reshape(walkers, 2)
    # (the heights (F, ...) as (F, B) rows, one per walker: the array itself where it is so,
    # else broadcast over the feet and one foot's taken)
    heights = ch.pred.heights
    if not (type(heights) is np.ndarray and heights.shape == c[:-1]
            and heights.dtype == np.float64 and heights.flags.c_contiguous):
        heights = np.ascontiguousarray(_rows(np.asarray(heights)[..., None], c)[..., 0])
    # (a mandatory support range puts the foot on the floor at once, in every frame: no
    # hover, ``ramp`` False)
    ramp = not ch.variant.phases
    # (a landed foot coming down, from LAND_HEEL_TIME after its strike to LAND_EASE: see
    # LAND_HEEL; a foot laid flat, constraint 4, from the end of its heel's hold)
    pivot_kernel.pivot_rest(
        anchor_rows, site_rows, heel_z, sig, level, since_r, phase_r, stance_r,
        heights.reshape(frames, walkers), geo.heel_ball_reach, _rows(ch.st.pivots, c, (7, 3)),
        ground_s, ground_a, contact_r, was_on[0], was_swung[0], _PIVOT_CONSTS(ch.variant),
        strike_r, ramp, PIVOT_HOVER, _EASE_CONSTS_FLAT if ch.variant.flat else _EASE_CONSTS,
        _HELD_CONSTS, _SLOW_HEEL_CONSTS(ch.variant), weights, at, swung, held, stretch_w,
        _land_low(ch.variant, fl), low)
    return built(Pivot, weights=weights.reshape(*c, 3, 1), tilt=tilt.reshape(c),
                 untilted=untilted.reshape(c), at=at.reshape(*c, 3), held=held.reshape(*c, 3),
                 swung=swung.reshape(c), low=low.reshape(state.land_low.shape), strike=strike,
                 stretch_weights=stretch_w.reshape(*c, 3), glide=None)


def _land_low(v: Variant, fl: Floor) -> float:
    """LAND_LOW (a foot laid flat: LAND_LOW_FLAT) where it holds, on a level floor out of a
    mandatory support range; else 0."""
    if v.phases or v.uneven or not _level(fl):
        return 0.0
    return LAND_LOW_FLAT if v.flat else LAND_LOW


def _landing_glide(ch: Chunk, pv: Pivot) -> tuple[Pivot, NDArray[np.float32]]:
    """The held pivot of a landed foot glides on at the horizontal velocity v its coach's
    pivot drifted from its anchor over the contact's first frame after the strike, and comes
    to rest over T (LANDING_GLIDE; the slow walks' LANDING_GLIDE_SLOW, the slowest walks'
    LANDING_GLIDE_SLOWEST, :func:`_glide_span`):
    by v T phi(since / T), phi(u) the integral of one less a smootherstep (phi'(0) = 1,
    phi(1) = 1/2), so the landing foot leaves its swing at its coach's speed instead of
    stopping in a frame. A coach foot that lands at rest (a heel strike) glides by as much
    as it drifts: next to nothing. The velocity is kept to float32, as it is carried
    (``SupportState.glide``; NaN where none is measured: off the floor, in the strike's
    frame, a contact whose first frames were not planned here). Returns the pivot with its
    held points moved (and, at constraint 4, how far: the lay-flat's anchors move with them)
    and that velocity after the chunk. At constraint 4 by :func:`_flat_glide_share` (the
    slower walks' feet and those that struck on their forefoot); not on a height field (the
    approach tilts the foot) or with the mandatory support ranges (the foot is put on the
    floor at once: it would slide)."""
    c = ch.contact.shape
    v = ch.variant
    if not min(LANDING_GLIDE, LANDING_GLIDE_SLOW) > 0.0 or v.uneven or v.phases \
            or v.flat and not FLAT_GLIDE_TOE and FLAT_GLIDE_FC is None:
        return pv, np.full((*c[1:], 2), np.nan, dtype=np.float32)
    share = None
    if v.flat:
        # (constraint 4: by :func:`_flat_glide_share`; none where it is 0, every foot's
        # drift where it is 1)
        flat_share = _flat_glide_share(ch, pv)
        if isinstance(flat_share, float) and flat_share == 0.0 \
                or not _COUNT_NONZERO(np.asarray(flat_share)):
            return pv, np.full((*c[1:], 2), np.nan, dtype=np.float32)
        if not (isinstance(flat_share, float) and flat_share == 1.0):
            share = np.asarray(np.broadcast_to(flat_share, c))
    if ch.contact.size == 2:  # (one walker's step, one frame: its two feet as Python floats)
        one = _landing_glide_one(ch, pv)
        if one is not None:
            return one
    since = ch.sup.since
    on = ch.contact & pv.swung
    on &= since > 0.0
    if not _COUNT_NONZERO(on):
        return pv, np.full((*c[1:], 2), np.nan, dtype=np.float32)
    velocity = _glide_velocity(ch, pv, on, share)
    stance = np.asarray(ch.pred.stance, dtype=np.float64)
    span = _glide_span(_fast_share(stance, LANDING_GLIDE_SLOW_FC), stance)[..., None]
    glide = _glide_distance(span, clip(since / span, 0.0, 1.0))
    held = pv.held.copy()
    # (``velocity`` is NaN off ``on``: its own test is the landed feet's)
    moved = np.where(velocity == velocity, glide[..., None] * velocity, 0.0)
    held[..., :2] += moved
    return (evolve(pv, held=held, glide=_glide_moved(moved) if v.flat else None),
            velocity[-1].astype(np.float32))


def _glide_moved(moved: FloatArray) -> FloatArray:
    """(..., 3) the glide's horizontal moves ``moved`` (..., 2) of the held points, level."""
    return np.concatenate((moved, np.zeros((*moved.shape[:-1], 1))), axis=-1)


def _flat_glide_share(ch: Chunk, pv: Pivot) -> FloatArray | float:
    """Constraint 4: how much (F, ..., 2) of its coach's drift a landed foot glides on at
    (:func:`_landing_glide`): every foot below FLAT_GLIDE_FC[0] Hz, none from FLAT_GLIDE_FC[1]
    (a smootherstep of fc between, :func:`_shared_band`), but the whole of it for a foot that
    struck on its forefoot (:func:`_forefoot_share`, FLAT_GLIDE_TOE). A float where every
    foot shares one value (1.0: every walk below the band, the forefoot not read)."""
    heel = 0.0 if FLAT_GLIDE_FC is None else _shared_band(ch, 0.0, 1.0, FLAT_GLIDE_FC)
    if not FLAT_GLIDE_TOE or isinstance(heel, float) and heel == 1.0:
        return heel
    return np.maximum(heel, _forefoot_share(_strike_pitch(ch, _coach_pitch(ch, pv)), pv.swung))


def _landing_glide_one(ch: Chunk, pv: Pivot) -> tuple[Pivot, NDArray[np.float32]] | None:
    """:func:`_landing_glide` of one walker's step (one frame, two feet) in Python floats, the
    same operations in the same order (the same bits): each landed foot (on the floor, swung
    to it, after its strike's frame) moved by its carried velocity v times T phi(since / T),
    the other foot's held point plus 0 (as the array form adds it). None where a landed
    foot has no carried velocity (the contact's first frame after the strike, where it is
    measured: the array form)."""
    since = ch.sup.since.reshape(2).tolist()
    on = [bool(c and s and t > 0.0) for c, s, t in
          zip(ch.contact.reshape(2).tolist(), pv.swung.reshape(2).tolist(), since,
              strict=True)]
    if not any(on):
        return pv, np.full((*ch.contact.shape[1:], 2), np.nan, dtype=np.float32)
    carried = np.asarray(ch.state.glide).reshape(2, 2).tolist()
    if any(o and vx != vx for o, (vx, _) in zip(on, carried, strict=True)):
        return None
    stance = float(np.asarray(ch.pred.stance, dtype=np.float64).reshape(-1)[0])
    span = _glide_span(_fast_share(stance, LANDING_GLIDE_SLOW_FC), stance)
    held = pv.held.reshape(2, 3).tolist()
    moved = [[0.0, 0.0], [0.0, 0.0]]
    for k in range(2):
        dx = dy = 0.0
        if on[k]:
            glide = _glide_distance(span, min(max(since[k] / span, 0.0), 1.0))
            dx, dy = glide * carried[k][0], glide * carried[k][1]
        else:
            carried[k] = [np.nan, np.nan]
        held[k][0] += dx
        held[k][1] += dy
        moved[k] = [dx, dy]
    glide_moved = _glide_moved(np.array(moved)).reshape(pv.held.shape) if ch.variant.flat \
        else None
    return (evolve(pv, held=np.array(held).reshape(pv.held.shape), glide=glide_moved),
            np.array(carried, dtype=np.float32).reshape(*ch.contact.shape[1:], 2))


def _glide_span(fast: _Real, stance: _Real) -> _Real:
    """The landing glide's time T: LANDING_GLIDE_SLOW blended to LANDING_GLIDE by the walk's
    ``fast`` share (:func:`_fast_share` of LANDING_GLIDE_SLOW_FC), and to LANDING_GLIDE_SLOWEST
    below LANDING_GLIDE_SLOWEST_FC (read from the support's share ``stance``; 0 added from
    its upper edge: the same bits there). A float for a float."""
    span = LANDING_GLIDE_SLOW + (LANDING_GLIDE - LANDING_GLIDE_SLOW) * fast
    slowest = 1.0 - _fast_share(stance, LANDING_GLIDE_SLOWEST_FC)
    return span + (LANDING_GLIDE_SLOWEST - LANDING_GLIDE_SLOW) * slowest


def _glide_distance(span: _Real, u: _Real) -> _Real:
    """T phi(u), u = since / T clipped to [0, 1]: phi(u) = u - u^4 (5/2 - 3 u + u^2), the
    integral of one less a smootherstep (phi'(0) = 1, phi(1) = 1/2): the glide's distance
    per unit of its velocity."""
    return span * (u - u ** 4 * (2.5 + u * (u - 3.0)))


def _glide_velocity(ch: Chunk, pv: Pivot, on: BoolArray, share: FloatArray | None = None
                    ) -> FloatArray:
    """The landing glide's velocity (F, ..., 2, 2) of :func:`_landing_glide`: measured in the
    contact's first frame after the strike (``on``: the landed feet, after it), the one whose
    frame before had none, where that is at most a frame's step after it (else NaN: a contact
    whose first frames were not planned here), times ``share`` (F, ..., 2) where given
    (constraint 4's forefoot strikes); then carried to the contact's end; NaN off the
    floor."""
    c = ch.contact.shape
    since = ch.sup.since
    carried = np.asarray(ch.state.glide, dtype=np.float64)
    step = ch.steps.reshape((-1,) + (1,) * (len(c) - 1))
    if c[0] == 1:  # (one frame, a walker's or a crowd's step)
        velocity = np.array(np.broadcast_to(carried, (*c, 2)))
        new = on & (velocity[..., 0] != velocity[..., 0])
        if _COUNT_NONZERO(new):  # (the drift of the feet measured now only: each its own)
            velocity[new] = _drift(pv.at[new], pv.held[new], since[new],
                                   np.broadcast_to(since <= 1.5 * step, c)[new],
                                   None if share is None else share[new])
        velocity[~on] = np.nan
        return velocity
    first = np.concatenate((np.broadcast_to(carried[..., 0] != carried[..., 0], c[1:])[None],
                            ~on[:-1]), axis=0)
    value = _drift(pv.at, pv.held, since, on & (since <= 1.5 * step), share)
    frame = np.arange(c[0]).reshape(step.shape)
    last = np.maximum.accumulate(np.where(~on | first, frame, -1), axis=0)
    velocity = np.where((last >= 0)[..., None],
                        np.take_along_axis(value, np.maximum(last, 0)[..., None], axis=0),
                        np.broadcast_to(carried, (*c, 2)))
    velocity[~on] = np.nan
    return np.asarray(velocity)


def _drift(at: FloatArray, held: FloatArray, since: FloatArray, ok: BoolArray,
           share: FloatArray | None = None) -> FloatArray:
    """The horizontal velocity (..., 2) of each coach pivot ``at`` (..., 3) drifting from its
    held point ``held`` (..., 3) ``since`` seconds after the strike (the pivot's
    (F, ..., 2, 3), or some of its feet gathered), times ``share`` (...) where given, kept to
    float32 (as it is carried), where ``ok``, else NaN."""
    d = (at[..., :2] - held[..., :2]) / np.where(ok, since, 1.0)[..., None]
    if share is not None:
        d = d * share[..., None]
    return np.where(ok[..., None], _float32_of(d), np.nan)


def _pivot_strike(ch: Chunk, untilted: FloatArray) -> FloatArray:
    """(F, ..., 2) the coach's pitch above the slope it is read against (``untilted``, the
    pivot's) in the first frame of each foot's current (or last) contact
    (:func:`_strike_pitch` of :func:`_coach_pitch`'s pitch; carried in
    ``SupportState.strike_pitch``): the stretch's gate of a slow walk
    (STRETCH_HEEL_PITCH). Zero for a foot laid flat (constraint 4 finds its own)."""
    contact, state = ch.contact, ch.state
    if ch.variant.flat:
        return np.zeros(contact.shape)
    # (a step in which no contact begins, most of a stepped walker's: the carried pitch,
    # without the pitch's arcsines)
    carried = np.asarray(state.strike_pitch, dtype=np.float64)
    if contact.shape[0] == 1:
        new = contact[0] > state.contact
        if not _COUNT_NONZERO(new):
            return carried[None] if carried.shape == contact.shape[1:] \
                else np.broadcast_to(carried, contact.shape)
        # (one frame, a crowd's step: the pitch of the feet whose contact begins only, the
        # others' carried; :func:`_at_strike`'s result, each value its own)
        out = np.array(np.broadcast_to(carried, contact.shape[1:]))
        out[new] = _float32_of(_coach_pitch_of(ch.st.foot_x[0][new], untilted[0][new]))
        return out[None]
    return _strike_pitch(ch, _coach_pitch_of(ch.st.foot_x, untilted))


def _pivot_values(flat: bool) -> tuple[float, ...]:
    """The pivot's constants as :func:`freewalk.walking.plan_kernel.pivot_rows` takes them
    (a foot laid flat, constraint 4: LAND_EASE_SLOW_FLAT)."""
    slow = LAND_EASE_SLOW_FLAT if flat else LAND_EASE_SLOW
    return (HEEL_HOLD, LET_GO_PHASE, LET_GO_PHASE_BAND, LET_GO, LET_GO_BAND, LAND_EASE,
            SWING_LIFT, LAND_SOFTNESS, _STANCE_AT_REST, _STANCE_PER_FC, LAND_EASE_SLOW_FC[0],
            LAND_EASE_SLOW_FC[1] - LAND_EASE_SLOW_FC[0], slow - LAND_EASE,
            0.0 if flat else STRETCH_HEEL_PITCH)


_PIVOT_CONSTS = _ByVariant(_pivot_values, _flat)
"""The pivot's constants of a variant (read at each call)."""


_HELD_CONSTS = np.array([LAND_HEEL, LAND_HEEL_ROUNDING])
"""... and :func:`freewalk.walking.plan_kernel.held_rows`."""
_EASE_CONSTS = np.array([LAND_EASE, LAND_HEEL_TIME])
"""... and :func:`freewalk.walking.plan_kernel.land_ease_rows` (the onset LAND_HEEL_TIME; a
foot laid flat, constraint 4: HEEL_HOLD, :data:`_EASE_CONSTS_FLAT`)."""
_EASE_CONSTS_FLAT = np.array([LAND_EASE, HEEL_HOLD])
_SLOW_HEEL_CONSTS = _ByVariant(
    lambda flat: (0.0, 0.0, 0.0) if flat else (
        LAND_EASE_SLOW - LAND_EASE, LAND_HEEL_SLOW - LAND_HEEL,
        LAND_HEEL_ROUNDING_SLOW - LAND_HEEL_ROUNDING), _flat)
"""... and the slowest walks' more, times their share (:func:`freewalk.walking.plan_kernel.
land_ease_rows`, ``held_rows``; read at each call): LAND_EASE_SLOW less LAND_EASE (the
heel's share of its lift comes down with the pivot), LAND_HEEL_SLOW less LAND_HEEL,
LAND_HEEL_ROUNDING_SLOW less LAND_HEEL_ROUNDING; 0 for a foot laid flat (constraint 4)."""


def _lateral(headings: FloatArray) -> FloatArray:
    """(..., 3) the horizontal axis across a foot at ``headings``, pointing left (compiled:
    :func:`freewalk.walking.plan_kernel.lateral_rows`)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    h = headings if type(headings) is np.ndarray and headings.dtype == np.float64 \
        else np.asarray(headings, dtype=np.float64)
    out = np.empty((*h.shape, 3))
    flat = h.reshape(-1) if h.flags.c_contiguous else np.ascontiguousarray(h).reshape(-1)
    plan_kernel.lateral_rows(flat, out.reshape(-1, 3))
    return out


def _rotated(rot: FloatArray, a: FloatArray, p: FloatArray, c: FloatArray) -> FloatArray:
    """The point ``p`` of a foot turned by the rotation vectors ``rot`` about ``c``, which
    goes to ``a`` (compiled: :func:`freewalk.walking.plan_kernel.rotated_rows`)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    shape = broadcast_shape(*[x.shape if type(x) is np.ndarray else np.shape(x)
                              for x in (rot, a, p, c)])  # (np.shape inlined for arrays)
    out = np.empty(shape)
    rot_r, a_r, p_r, c_r = contiguous_rows(shape, (-1, 3), rot, a, p, c)
    plan_kernel.rotated_rows(rot_r, a_r, p_r, c_r, out.reshape(-1, 3))
    return out



def _rotated_points(rot: FloatArray, a: FloatArray, p: FloatArray, c: FloatArray
                    ) -> FloatArray:
    """A foot's points ``p`` (..., P, 3) turned by its rotation vector ``rot`` about ``c``,
    which goes to ``a`` (rot, a, c: (..., 3), one per foot): :func:`_rotated` of each point,
    the rotation's matrix computed once per foot (compiled:
    :func:`freewalk.walking.plan_kernel.rotated_points_rows`)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    rot_s, a_s, p_s, c_s = [x.shape if type(x) is np.ndarray else np.shape(x)
                            for x in (rot, a, p, c)]  # (np.shape inlined for arrays)
    feet = broadcast_shape(rot_s, a_s, c_s, p_s[:-2] + (3,))
    shape = (*feet[:-1], p_s[-2], 3)
    out = np.empty(shape)
    rot_r, a_r, c_r = contiguous_rows(feet, (-1, 3), rot, a, c)
    p_r, = contiguous_rows(shape, (-1, shape[-2], 3), p)
    plan_kernel.rotated_points_rows(rot_r, a_r, p_r, c_r, out.reshape(-1, shape[-2], 3))
    return out

def _composed(first: FloatArray, then: FloatArray) -> FloatArray:
    """The rotation vectors (..., 3) of the rotations ``then`` followed by ``first`` (rotation
    vectors (..., 3)), as scipy's ``Rotation.from_matrix`` of the product of their matrices
    gives them (compiled: :func:`freewalk.walking.plan_kernel.compose_rows`; the product of
    two rotation matrices passes scipy's orthogonality check, so it is never projected)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    shape = broadcast_shape(*[x.shape if type(x) is np.ndarray else np.shape(x)
                              for x in (first, then)])  # (np.shape inlined for arrays)
    out = np.empty(shape)
    first_r, then_r = contiguous_rows(shape, (-1, 3), first, then)
    plan_kernel.compose_rows(first_r, then_r, out.reshape(-1, 3))
    return out


def _turn_and_flatten(ch: Chunk, pv: Pivot) -> tuple[FloatArray, FloatArray]:
    """The foot on the floor turned to its anchored heading and tilted to the sole's slope,
    and, where its coach foot sinks into the floor, turned towards lying flat about its
    pivot (as far as the floor requires to bring its ankle down by FLATTEN of the pivot's
    lift, never past flat) rather than lifted whole: the ankle turns, the leg keeps its
    coach's bend. The turn is bounded by the leg's shortening (a leg stretched to its anchor
    keeps its ankle up), less the pelvis's expected rise (the mean of the feet's lifts, over
    both feet, on the floor or not: a foot leaving the floor is still that deep); it bends
    smoothly to flat, and smoothly to nothing where the coach's foot is already past flat (a
    hard stop there would jerk the ankle twice in every support, as the coach's foot pitch
    crosses flat), saturates at the largest turn (FLATTEN_MAX up to a cycle frequency fc of
    FLATTEN_FAST_FC[0], blended by a smootherstep of fc to FLATTEN_FAST_MAX by
    FLATTEN_FAST_FC[1]: session 17, in the fastest walks the turn's growth in a contact's
    last frames was the knee's largest change between frames at the take-off; fc read from
    the support's share of the cycle, a smooth function of VR), and is eased in over
    LAND_EASE of a contact, as the landed foot comes down.

    Then the foot pitches with SHANK_FOLLOW of its shank's expected turn from the coach's (a
    two-link leg from the hip, raised as the pelvis is expected to be, to the ankle so
    turned, its length capped short of straight, where arccos's slope is unbounded), so that
    its ankle keeps nearer its coach's angle: on bent knees only (from SHANK_KNEE, in full
    from twice that), eased in as the flattening.

    Returns the rotation vectors (F, ..., 2, 3) and the pivot's lift (F, ..., 2). (Compiled,
    one call: :func:`freewalk.walking.turn_kernel.turn_flatten`; only where a turn passes
    0.9 of its limit, NumPy's ``tanh`` and
    :func:`freewalk.walking.turn_kernel.saturated_finish`.)"""
    import freewalk.walking.turn_kernel as turn_kernel  # numba loads on first use

    contact = ch.contact
    shape = contact.shape
    foot = (shape[0], math.prod(shape[1:-1]), 2)
    rot, work = np.empty((*foot, 3)), np.empty((*foot, turn_kernel.WORK))
    up, bend = np.empty((2, *foot))  # (two of one array: one call)
    headings, coach, untilted, tilt, since, on = _rows_many(
        shape, (), ch.headings, ch.coach_heading, pv.untilted, pv.tilt, ch.sup.since, contact)
    lateral, held, at = _rows_many(shape, (3,), ch.lateral, pv.held, pv.at)
    sites, anchors = _rows_many(shape, (4, 3), ch.sites, ch.anchors)
    stance, heights = _walker_rows(shape, ch.pred.stance, ch.pred.heights)
    consts, geo = _TURN_CONSTS(), ch.geo
    if turn_kernel.turn_flatten(
            headings, coach, sites, untilted, tilt, lateral, held, at,
            _rows(pv.weights, shape, (3, 1)), _rows(ch.st.pivots, shape, (7, 3)), anchors,
            stance, heights, _rows(ch.pred.q_coach, shape, (7,)), since, on, geo.thigh,
            geo.shank, consts, rot, up, bend, work):
        turn_kernel.saturated_finish(_saturation_tanh(bend), work, since, on, lateral, consts,
                                     rot)
    if foot == shape:  # (one batch axis: the rows are the chunk's shape)
        return rot, up
    return rot.reshape(*shape, 3), up.reshape(shape)


def _saturation_tanh(bend: FloatArray) -> FloatArray:
    """NumPy's ``tanh`` of the turns towards flat that pass 0.9 of their limit (``bend``
    nonzero, or NaN), ``bend`` itself (a zero) elsewhere: the values
    :func:`freewalk.walking.turn_kernel.saturated_finish` reads, the same bits as the whole
    array's ``np.tanh`` (each element's tangent its own; 2-3 % of a crowd's feet saturate)."""
    some = bend != 0.0
    out = bend.copy()
    out[some] = np.tanh(bend[some])
    return out


_TURN_CONSTS = _Constants(lambda: (
    -FLATTEN, FLATTEN_RATE ** 2, FLATTEN_SOFTNESS, FLATTEN_PELVIS, FLATTEN_CLAMP, LAND_EASE,
    _STANCE_AT_REST, _STANCE_PER_FC, FLATTEN_FAST_FC[0], FLATTEN_FAST_FC[1], FLATTEN_MAX,
    FLATTEN_FAST_MAX, SHANK_CAP, SHANK_CAP_SOFTNESS, SHANK_KNEE, SHANK_FOLLOW, RISE_LOW,
    RISE_LOW_FC[0], RISE_LOW_FC[1] - RISE_LOW_FC[0]))
"""The turn's constants as :func:`freewalk.walking.turn_kernel.turn_flatten` takes them."""


def _walker_rows(shape: tuple[int, ...], *xs: NDArray[Any]) -> list[NDArray[Any]]:
    """Each of ``xs`` (F, ...), a value per walker of a chunk of ``shape`` (F, ..., 2),
    broadcast, C-contiguous, as (F, B) rows."""
    walkers = shape[:-1]
    rows = (walkers[0], math.prod(walkers[1:]))
    out = [x if type(x) is np.ndarray and x.shape == walkers and x.flags.c_contiguous
           else contiguous(x, walkers) for x in xs]
    return out if rows == walkers else [x.reshape(rows) for x in out]


def _ride_depth(sites: FloatArray, fl: Floor) -> FloatArray:
    """(F, ...) the coach feet's mean depth under a height field, which the pelvis is
    expected to rise by (RIDE): over the two feet's points (..., 2, 4, 3), each point's depth
    under the floor rounded tail-less over RIDE_ROUNDING (:func:`smooth_ramp`), so that the
    depth changes smoothly as points of a foot pass through the floor (the deepest point of
    each foot, a maximum 1.2 mm wide, handed over from heel to toes and crossed the floor
    within a frame or two: session 15)."""
    depth = smooth_ramp(fl.height(sites) - sites[..., 2], RIDE_ROUNDING)
    return np.asarray(np.add.reduce(depth, axis=(-2, -1)) / (depth.shape[-2] * depth.shape[-1]))


def _stretch(ch: Chunk, pv: Pivot, rot_s: FloatArray, least: FloatArray | None = None
             ) -> tuple[FloatArray, FloatArray]:
    """A leg that runs out of length late in the support rolls its foot further onto its
    toes: a pitch about the ball (the toes' extremity staying on the floor by the toe joint,
    or about the extremity once the foot has rolled onto it) that brings the ankle back
    within STRETCH of the leg, or ``least`` (F, ..., 2, radians) where that is more
    (:func:`freewalk.walking.stance_parts_kernel.held_stage`). Returns the foot's translation (of
    its ball) and rotation (compiled: :func:`freewalk.walking.plan_kernel.stretch_rows`)."""
    import freewalk.walking.plan_kernel as plan_kernel  # numba loads on first use

    shape = ch.contact.shape
    vectors = (rot_s, pv.held, pv.at, ch.ankle, ch.ball, ch.sites[..., 3, :], _hip_up(ch),
               ch.hip, ch.lateral)
    rot_r, held, at, ankle, ball, tip, up_r, hip, lateral = contiguous_rows(
        (*shape, 3), (-1, 3), *vectors, dtype=_F64)
    full = contiguous(ch.full, shape).reshape(-1)
    weights = contiguous(pv.stretch_shares, (*shape, 3)).reshape(-1, 3)
    soft = contiguous(_stretch_softness(ch), shape).reshape(-1)
    d_s, rot = np.empty((*shape, 3)), np.empty((*shape, 3))
    plan_kernel.stretch_rows(rot_r, held, at, ankle, ball, tip, up_r, hip, lateral, full,
                             weights, soft,
                             _NO_LEAST if least is None else contiguous(least, shape).reshape(-1),
                             _STRETCH_CONSTS, d_s.reshape(-1, 3), rot.reshape(-1, 3))
    return d_s, rot


def _hip_up(ch: Chunk) -> FloatArray:
    """(F, ..., 2, 3) the hip the stretch reads its leg's reach from (:func:`_stretch`): the
    coach's, raised on a height field as the pelvis is expected to be where the floor stands
    above the coach's feet (RIDE of their depth), so that the trailing foot rolls onto its
    toes and the body can ride up."""
    if not ch.variant.uneven:
        return ch.hip
    hip_up = ch.hip.copy()
    hip_up[..., 2] += RIDE * _ride_depth(ch.sites, ch.pred.floor)[..., None]
    return hip_up


def _stretch_softness(ch: Chunk) -> FloatArray:
    """The width (F, ..., 2, metres) of the stretch roll's onset (:func:`_stretch`):
    STRETCH_SLOW_SOFTNESS where the walk's cycle frequency fc is below STRETCH_SLOW_FC[0],
    blended (a smootherstep of fc) to STRETCH_SOFTNESS by STRETCH_SLOW_FC[1], from the
    frame after the strike (STRETCH_SLOW_RAMP; a foot laid flat, constraint 4, over
    STRETCH_SLOW_RAMP_FLAT). fc is read from the support's share of the
    cycle, the prediction's ``stance`` (the paper's temporal law Ds% = a + b fc, 3.3,
    inverted; a table with other laws reads its own share as the paper's fc), a smooth
    function of VR: a VR ramp moves the width without a step. Where fc reaches
    STRETCH_SLOW_FC[1] the width is STRETCH_SOFTNESS exactly."""
    # (compiled: :func:`freewalk.walking.stance_offset_kernel.stretch_softness_rows`)
    import freewalk.walking.stance_offset_kernel as stance_kernel  # numba loads on first use

    shape = ch.contact.shape
    stance, since = contiguous_rows(shape, (-1,), ch.pred.stance[..., None], ch.sup.since,
                                    dtype=_F64)
    out = np.empty(shape)
    stance_kernel.stretch_softness_rows(stance, since, _SOFTNESS_CONSTS(ch.variant),
                                        out.reshape(-1))
    return out


_STANCE_AT_REST: float = PAPER_LAWS.ds_slope
_STANCE_PER_FC: float = -PAPER_LAWS.ds_offset
"""Ds% = a + b fc (3.3, the paper's a and b): the support's share of the cycle at fc = 0,
and what it loses per Hz."""
def _softness_values(flat: bool) -> tuple[float, ...]:
    """The stretch's onset's constants as
    :func:`freewalk.walking.stance_offset_kernel.stretch_softness_rows` takes them, the slow
    width brought in over STRETCH_SLOW_RAMP seconds from the strike (a foot laid ``flat``,
    constraint 4: STRETCH_SLOW_RAMP_FLAT)."""
    ramp = STRETCH_SLOW_RAMP_FLAT if flat else STRETCH_SLOW_RAMP
    return (_STANCE_AT_REST, _STANCE_PER_FC, STRETCH_SLOW_FC[0],
            STRETCH_SLOW_FC[1] - STRETCH_SLOW_FC[0], ramp, STRETCH_SOFTNESS,
            STRETCH_SOFTNESS - STRETCH_SLOW_SOFTNESS)


_SOFTNESS_CONSTS = _ByVariant(_softness_values, _flat)
"""The stretch's onset's constants of a variant (read at each call)."""


_NO_LEAST = np.zeros(0)
"""No least pitch (:func:`freewalk.walking.plan_kernel.stretch_rows` takes its leg's own)."""


_HOLD_CONSTS = _Constants(lambda: (HEEL_HOLD, STRETCH_HOLD_FROM, STRETCH_HOLD_SPAN))
"""The hold's constants as :func:`freewalk.walking.hold_kernel.stretch_hold_rows` takes them
(read at each call)."""


_SLAP_CONSTS = _Constants(lambda: (SLAP_SPAN, SLAP_SHARE * SLAP_TIME ** 2))
"""The slap's constants as :func:`freewalk.walking.stance_offset_kernel.slap_drive_rows`
takes them: SLAP_SPAN and the gain (-k p'' / w^2, p'' = d2 / dt^2)."""
_SLAP_CONSTS_FIELD = _Constants(lambda: (SLAP_SPAN, SLAP_FIELD_SHARE * SLAP_FIELD_TIME ** 2))
"""... and on a height field (SLAP_FIELD_TIME, SLAP_FIELD_SHARE)."""


def _slap_filter(v: Variant) -> tuple[float, FloatArray]:
    """The slap's time constant (SLAP_TIME; on a height field SLAP_FIELD_TIME) and its
    drive's constants (:data:`_SLAP_CONSTS`, :data:`_SLAP_CONSTS_FIELD`) for the variant
    ``v``."""
    if v.uneven:
        return SLAP_FIELD_TIME, _SLAP_CONSTS_FIELD()
    return SLAP_TIME, _SLAP_CONSTS()


_STRETCH_CONSTS = np.array([STRETCH, STRETCH_ROUNDING, STRETCH_MIN_RATE, STRETCH_MAX_PITCH])
"""The stretched leg's constants as :func:`freewalk.walking.plan_kernel.stretch_rows` takes
them."""

def _roll(ch: Chunk) -> FloatArray:
    """The foot's roll on the floor (F, ..., 2): the coach's at landing, eased to the floor's
    across the foot (constraint 1: the coach's)."""
    st = ch.st
    if not ch.variant.tilt:
        return np.asarray(st.foot_y[..., 2])
    # (the floor's points and the roll from its heights there in compiled passes:
    # :func:`freewalk.walking.stance_offset_kernel.roll_points_rows` and ``roll_rows``; the
    # heights the floor's own)
    import freewalk.walking.stance_offset_kernel as stance_kernel  # numba loads on first use

    shape = ch.contact.shape
    anchors, = contiguous_rows((*shape, 4, 3), (-1, 4, 3), ch.anchors, dtype=_F64)
    lateral, coach = contiguous_rows((*shape, 3), (-1, 3), ch.lateral, st.foot_y,
                                     dtype=_F64)
    pts = np.empty((2, *shape, 2))
    stance_kernel.roll_points_rows(anchors, lateral, ROLL_SPAN, pts[0].reshape(-1, 2),
                                   pts[1].reshape(-1, 2))
    left, right, roll_from = _roll_heights(ch, pts)
    roll = np.empty(shape)
    stance_kernel.roll_rows(left, right, roll_from, coach, _ROLL_CONSTS(), roll.reshape(-1))
    return roll


def _roll_heights(ch: Chunk, pts: FloatArray) -> list[FloatArray]:
    """The floor's heights (R,) at the roll's two points ``pts`` (2, F, ..., 2, 2) across
    each foot (:func:`freewalk.walking.stance_offset_kernel.roll_points_rows`'s), the floor's
    own, with the roll it starts from (``Supports.roll_from``), as
    :func:`freewalk.walking.stance_offset_kernel.roll_rows` takes them."""
    fl = ch.pred.floor
    return contiguous_rows(ch.contact.shape, (-1,), fl.height(pts[0]), fl.height(pts[1]),
                           ch.sup.roll_from, dtype=_F64)


_ROLL_CONSTS = _Constants(lambda: (ROLL_SPAN, ROLL_KEEP))
"""The roll's constants as :func:`freewalk.walking.stance_offset_kernel.roll_rows` takes
them."""


def _stance_offset(ch: Chunk, pv: Pivot
                   ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray,
                              FloatArray]:
    """The move (F, ..., 2, 7) of each coach foot onto its place on the floor: translation
    of its ball, rotation vector, roll; with the stretch roll's hold, the slap's lag,
    constraint 4's strike pitch and its let-go filter and the landing's eased roll to carry
    (:func:`freewalk.walking.stance_parts_kernel.held_stage`,
    :func:`freewalk.walking.stance_parts_kernel.slap_stage`: the landed foot turned about its pivot,
    the heel as it lands, by the lag, and the held point moved so that the lag turns it in part
    about its coach's heel, :func:`freewalk.walking.stance_parts_kernel.slap_held_rows`;
    :func:`_lay_flat`, the carried ones where the foot is not laid flat;
    :func:`freewalk.walking.stance_parts_kernel.landing_stage`)."""
    rot_s, _ = _turn_and_flatten(ch, pv)
    # (the slap, the stretch and its hold, the landing turn and the roll's floor points in one
    # compiled call, :func:`freewalk.walking.stance_parts_kernel.stance_parts`; the stages'
    # own functions above are the same passes, one call each)
    import freewalk.walking.stance_parts_kernel as parts  # numba loads on first use

    state, v, contact = ch.state, ch.variant, ch.contact
    shape = contact.shape
    cols = shape[1:]
    slap_time, slap_consts = _slap_filter(v)
    slap_on = slap_time > 0.0
    hold_on = STRETCH_HOLD_TIME > 0.0 and not v.flat
    landing_on = LANDING_TURN > 0.0 and not v.uneven and not v.flat
    # (each array in the chunk's shape, C-contiguous: the kernel makes them rows)
    vec = (*shape, 3)
    rot_r, foot_x, lateral, held, at, ankle, ball_r, up_r, hip, weights = \
        contiguous_rows(vec, vec, rot_s, ch.st.foot_x, ch.lateral, pv.held, pv.at, ch.ankle,
                        ch.ball, _hip_up(ch), ch.hip, pv.stretch_shares, dtype=_F64)
    sites, anchors = contiguous_rows((*shape, 4, 3), (*shape, 4, 3), ch.sites, ch.anchors,
                                     dtype=_F64)
    full, stance, since = contiguous_rows(shape, shape, ch.full, ch.pred.stance[..., None],
                                          ch.sup.since, dtype=_F64)
    on, swung = contiguous_rows(shape, shape, contact, pv.swung, dtype=_BOOL)
    contact0, = contiguous_rows(cols, cols, state.contact, dtype=_BOOL)
    landing0, = contiguous_rows(cols, cols, state.landing_turn, dtype=_F64)
    slap0, = contiguous_rows((*cols, 4), (*cols, 4), state.slap, dtype=_F64)
    hold0, = contiguous_rows((*cols, 2), (*cols, 2), state.stretch_hold, dtype=_F64)
    d_s, rot_s = np.empty((2, *vec))
    slap, hold, landing = np.empty((*cols, 4)), np.empty((*cols, 2)), np.empty(cols)
    pts = np.empty((2, *shape, 2))
    parts.stance_parts_of(
        rot_r, foot_x, lateral, held, at, ankle, ball_r, sites, up_r, hip, anchors, full,
        weights, stance, since, on, swung, contact0, ch.steps, slap0, hold0, landing0,
        slap_on, hold_on, landing_on, 1.0 / slap_time if slap_on else 0.0, SLAP_PIVOT_HEEL,
        1.0 / STRETCH_HOLD_TIME if hold_on else 0.0, STRETCH_HOLD_SOFTNESS, slap_consts,
        _SOFTNESS_CONSTS(v), _STRETCH_CONSTS, _HOLD_CONSTS(), _LANDING_TURN_CONSTS(), ROLL_SPAN,
        d_s, rot_s, slap, hold, landing, pts)
    if not slap_on:
        slap = state.slap
    if not hold_on:
        hold = state.stretch_hold
    if not landing_on:
        landing = state.landing_turn
    fl, ball = ch.pred.floor, ch.ball
    if v.phases:
        # (a mandatory support range: the foot in its support state stands on the floor, its
        # lowest point on it, however its coach holds it: a foot its leg rolls or turns
        # about a pivot between its points is set down on them)
        pts_s = _rotated_points(rot_s, ball + d_s, ch.sites, ball)
        low = np.minimum.reduce(pts_s[..., 2] - fl.height(pts_s), axis=-1)
        d_s = d_s.copy()
        d_s[..., 2] -= np.where(contact, np.maximum(low, 0.0), 0.0)
    if v.uneven:
        # on uneven ground the rigid foot is turned about its pivot (and lifted where
        # turning cannot do it) until no point is under the floor: it rests on the points
        # that carry it
        d_s, rot_s = _rest_rigid(ch.sites, ball, pv.at, d_s, rot_s, ch.headings, fl, contact)
    move = np.empty((*shape, 7))
    coach, d_r, rot_r = contiguous_rows(vec, (-1, 3), ch.st.foot_y, d_s, rot_s,
                                        dtype=_F64)
    if v.tilt and not v.flat:
        # (the roll from the floor's heights at its points and the move's rows in one
        # compiled call: :func:`freewalk.walking.stance_parts_kernel.roll_move`)
        left, right, roll_from = _roll_heights(ch, pts)
        parts.roll_move(left, right, roll_from, coach, _ROLL_CONSTS(), d_r, rot_r,
                        move.reshape(-1, 7))
        return move, hold, slap, pv.strike_or(state.strike_pitch), state.flat_filter, landing
    roll = _roll(ch)
    strike, flat = pv.strike_or(state.strike_pitch), state.flat_filter
    if v.flat:
        d_s, rot_s, roll, strike, flat = _lay_flat(ch, pv, d_s, rot_s, roll)
        d_r, rot_r = contiguous_rows((*shape, 3), (-1, 3), d_s, rot_s, dtype=_F64)
    # (the move's rows in one compiled pass:
    # :func:`freewalk.walking.stance_offset_kernel.stance_move_rows`)
    import freewalk.walking.stance_offset_kernel as stance_kernel  # numba loads on first use

    roll_r, = contiguous_rows(shape, (-1,), roll, dtype=_F64)
    stance_kernel.stance_move_rows(d_r, rot_r, roll_r, coach, move.reshape(-1, 7))
    return move, hold, slap, strike, flat, landing


_LANDING_TURN_CONSTS = _Constants(lambda: (LANDING_TURN, LANDING_TURN_HEEL))


TOES_ROLL = 0.15
"""Radians a held foot is pitched further, heel up about its target's extremity, ahead of
its take-off (:func:`_toes_roll`), at the top of a smootherstep rising over seconds from
TOES_ROLL_BEFORE before its support state's end (Ds%, 3.3) to TOES_ROLL_AFTER after it, cut
at the take-off: the foot leaves with half of it (4.3 deg) and its rate, which the release
carries into the swing and fades (session 23). In the contact's last frames the coach's
extremity, 30 mm under the floor, starts forward while the held one stays 7-9 cm behind it
(the coach's stance foot slides); held, the leg lengthens against its coach's by up to 7.5 mm
a frame at VR 1.8 and its knee's correction changes by 3.3-4.1 deg in the last contact
frame. Rolled further over the held toes, the ankle comes forward and up along its arc about
them (they do not slide) and the leg shortens with its coach's. 0: none."""
TOES_ROLL_FIELD = True
"""The roll on a height field too (constraint 5; session 24; False: level floors only, as
before). On the bumpy ramp only VR 1.8 walks in TOES_ROLL_FC: its RMSE to the coach 4.95 ->
4.84 deg (issue 4's 5), jitter 1.859 -> 1.853 times its coach's, jump 6.01 -> 5.94 deg;
pops, slides and landings the same."""
TOES_ROLL_BEFORE = 0.15
"""Seconds before the support state's end from which that roll rises."""
TOES_ROLL_AFTER = 0.15
"""Seconds after the support state's end at which it would reach TOES_ROLL."""
TOES_ROLL_FC = (1.06, 1.16, 1.3, 1.45)
"""Cycle frequencies (Hz; read from the support's share, as :func:`_fast_share` reads it)
between which the roll comes in (a smootherstep from 0 at the first to all of it at the
second: the default gait reads 0.86 Hz at VR 1.0, 1.055 at 1.4, none of it) and goes out
again (all of it at the third, none at the fourth: 1.22 at VR 1.8, 1.48 at 2.5). Slower, the
held foot's take-off is not where the knee jumps and the roll cost jitter (VR 0.6-1.0: +0.02
to +0.04 of the coach's); from 0.9 Hz (VR 1.4 in it) it also took brisk's and sneaking's
jumps on circle:2 at VR 1.4 under 3 deg but raised the other leg's landing knee by 0.12-0.14
deg for the default, proud and brisk gaits there (the rolled foot's rise is carried into the
pelvis's preference); at VR 2.5 it raised brisk's inversion in the first swing frames on
circle:2 (4.6 -> 6.0 deg) and proud's pops."""


def _toes_roll(ch: Chunk, off_s: FloatArray) -> FloatArray:
    """The stance move ``off_s`` (F, ..., 2, 7) with each foot about to take off rolled further
    over its held toes (TOES_ROLL): the moved foot turned, heel up, about the horizontal axis
    across its heading through its target's extremity, by TOES_ROLL times a share that rises
    over seconds (the toes' lift's form, :func:`_leaving`: over TOES_ROLL_BEFORE and
    TOES_ROLL_AFTER about the support state's end, not in a contact younger than LEAVE_AGE)
    and is gated by the cycle frequency (TOES_ROLL_FC). The extremity stays where it is held
    (the paper's support, 5.2: only the foot's pitch about its supporting point moves); the
    release (:func:`_release`) takes the rolled move and its rate at take-off, so no state is
    added. Level floors, constraint 3, and a height field under constraint 5
    (TOES_ROLL_FIELD); not a foot laid flat or a mandatory support range. Compiled:
    :func:`freewalk.walking.toes_roll_kernel.toes_roll_rows`, one pass."""
    v = ch.variant
    field = TOES_ROLL_FIELD and v.uneven
    if TOES_ROLL == 0.0 or v.flat or v.phases or not (field or not v.uneven
                                                      and _level(ch.pred.floor)):
        return off_s
    stance_all = np.asarray(ch.pred.stance)
    # (one walker's step: its one value, without a reduction's call)
    most, least = ((float(stance_all.item()),) * 2 if stance_all.size == 1
                   else (float(stance_all.max()), float(stance_all.min())))
    fc_lo = (_STANCE_AT_REST - most) / _STANCE_PER_FC
    fc_hi = (_STANCE_AT_REST - least) / _STANCE_PER_FC
    if fc_hi <= TOES_ROLL_FC[0] or fc_lo >= TOES_ROLL_FC[3]:
        return off_s  # (every walk outside the gate: the kernel's pass would copy the move)
    import freewalk.walking.toes_roll_kernel as roll_kernel  # numba loads on first use

    shape = ch.contact.shape
    rows = (shape[0], math.prod(shape[1:]))
    vec, vec_r = (*shape, 3), (*rows, 3)
    phase, since = contiguous_rows(shape, rows, ch.pred.cycle.phase, ch.sup.since,
                                   dtype=_F64)
    contact, = contiguous_rows(shape, rows, ch.contact, dtype=_BOOL)
    stance, = contiguous_rows(shape[:-1], (shape[0], -1), ch.pred.stance, dtype=_F64)
    last, = contiguous_rows(shape[1:], (rows[1],), ch.state.last_phase, dtype=_F64)
    steps, = contiguous_rows((shape[0],), (shape[0],), ch.steps, dtype=_F64)
    sites, = contiguous_rows((*shape, 4, 3), (*rows, 4, 3), ch.sites, dtype=_F64)
    ahead, = contiguous_rows(vec, vec_r, ch.st.foot_x, dtype=_F64)
    off, = contiguous_rows((*shape, 7), (*rows, 7), off_s, dtype=_F64)
    out = np.empty((*shape, 7))
    roll_kernel.toes_roll_rows(phase, stance, last, steps, contact, since, off, sites, ahead,
                               _TOES_ROLL_CONSTS(), out.reshape(*rows, 7))
    return out


_TOES_ROLL_CONSTS = _Constants(lambda: (
    LEAVE_AGE, TOES_ROLL_BEFORE, TOES_ROLL_BEFORE + TOES_ROLL_AFTER, TOES_ROLL,
    _STANCE_AT_REST, _STANCE_PER_FC, TOES_ROLL_FC[0], TOES_ROLL_FC[1] - TOES_ROLL_FC[0],
    TOES_ROLL_FC[2], TOES_ROLL_FC[3] - TOES_ROLL_FC[2]))
"""The constants of :func:`freewalk.walking.toes_roll_kernel.toes_roll_rows`."""
"""The landing turn's constants as
:func:`freewalk.walking.stance_offset_kernel.landing_turn_rows` takes them."""


def _lay_flat(ch: Chunk, pv: Pivot, d_s: FloatArray, rot_s: FloatArray, roll: FloatArray
              ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Constraint 4 (4.3: the orientation of the support basis fixed in the world): the move
    of constraint 3 (``d_s``, ``rot_s``, ``roll``) with the foot laid along its anchors
    (their heading and the floor's slope) while its coach's sole is within a dead zone of the
    floor's slope: up to FLAT_LAND above it (toes still coming down: the pitch left to the
    foot, :func:`_landing_pitch`, comes to rest as its toes reach the floor, the zone opened
    over FLAT_EASE to FLAT_EASE_STEEP of the contact, so the landing does not jump) and
    FLAT_LEAVE below it (the heel rising). Outside it the foot pitches with its coach less
    the dead zone's width (at its coach's rate: the offset fades in the swing as any
    take-off's), and constraint 3's further pitches (flattening, shank follow, the stretched
    leg's roll onto the toes) and its roll come back as the foot's pitch rises over
    FLAT_LAND_BAND (landing side; after a heel strike the flat foot's weight is eased in over
    FLAT_HAND, :func:`_flat_hand_over`, and by FLAT_HAND_TIMED of it taken by that ease alone,
    :func:`_flat_hand_timed`; the roll keeps the weight by the pitch) or the coach's falls
    over FLAT_BAND beyond FLAT_LEAVE: no switch inside a frame. The foot turns about its heel
    while its toes are up, about its ball as its heel rises, the point handed from one to the
    other over a band of its coach's pitch once landed (:func:`_flat_turn_heel`); its roll
    comes level across
    the floor over FLAT_ROLL_TIME of a contact (:func:`_flat_roll`). Returns the move, the
    coach's pitch at each foot's last strike (:func:`_strike_pitch`, its last frame) and the
    let-go filter's carry (:func:`_flat_let_go`)."""
    st, lateral = ch.st, ch.lateral
    # (the anchors moved as far as the landing glide moved the held pivot)
    anchors = ch.anchors if pv.glide is None or not _COUNT_NONZERO(pv.glide) \
        else ch.anchors + pv.glide[..., None, :]
    sole = anchors[..., 3, :] - anchors[..., 0, :]
    u_t = sole / np.maximum(length(sole), 1e-9)[..., None]
    u_c = st.foot_x / np.maximum(length(st.foot_x), 1e-9)[..., None]
    axis = np.cross(u_c, u_t)
    sin_a = length(axis)
    rot_f = axis * (np.arctan2(sin_a, np.add.reduce(u_c * u_t, axis=-1))
                    / np.maximum(sin_a, 1e-12))[..., None]  # the coach's axis onto the sole's
    pitch = _coach_pitch(ch, pv)
    landing = _landing_pitch(pitch, ch.sup.since)
    edge = _flat_leave(ch)
    dead = pitch + smooth_ramp(-edge - pitch, FLAT_LEAVE_ROUNDING) - landing
    hover = pv.held[..., 2] - np.add.reduce(pv.weights[..., 0] * anchors[..., [0, 2, 3], 2],
                                            axis=-1)
    ball_f = anchors[..., 2, :].copy()
    ball_f[..., 2] += hover
    # (a leg that could not reach its ankle with the foot flat lets its heel rise: the foot
    # leaves its base over FLAT_REACH_BAND of the leg's length beyond FLAT_REACH; that share
    # and the heel-rising side's are let go through a filter, :func:`_flat_let_go`)
    reach = length(_rotated(rot_f, ball_f, ch.ankle, ch.ball) - ch.hip) / ch.full
    strike = _strike_pitch(ch, pitch)
    leave, flat = _flat_let_go(ch, (
        (1.0 - smootherstep(clip((-pitch - edge) / FLAT_BAND, 0.0, 1.0)))
        * (1.0 - smootherstep(clip((reach - FLAT_REACH) / _flat_reach_band(ch), 0.0, 1.0)))))
    scale = _flat_slow_scale(ch)
    hand = FLAT_HAND * scale
    by_pitch = _flat_hand_over(landing, ch.sup.since, strike, _flat_land_band(ch), hand)
    timed = _flat_hand_timed(strike)
    land = by_pitch if isinstance(timed, float) else (
        (1.0 - timed) * by_pitch
        + timed * _flat_hand_level(ch) * _flat_ease_in(ch.sup.since, hand))
    w = land * leave * ch.contact
    # constraint 3's pitch from flat (the coach's and its further ones), and what else its
    # move turns the foot by
    dev = rot_s - rot_f
    pitch_3 = -np.add.reduce(dev * lateral, axis=-1)
    other = dev + pitch_3[..., None] * lateral
    pitch_4 = pitch - dead + (1.0 - w) * (pitch_3 - pitch)
    rot_4 = rot_f + (1.0 - w)[..., None] * other - pitch_4[..., None] * lateral
    # (the point it turns about: heel or ball, where constraint 3 has it, or, flat, the ball
    # on its anchor at the height the pivot hovers at while a landed foot comes down)
    heel = _flat_turn_heel(pitch, ch.sup.since)[..., None]
    about = ch.ball + heel * (ch.sites[..., 0, :] - ch.ball)
    fixed = ((1.0 - w)[..., None] * _rotated(rot_s, ch.ball + d_s, about, ch.ball)
             + w[..., None] * _rotated(rot_f, ball_f, about, ch.ball))
    d_4 = _rotated(rot_4, fixed, ch.ball, about) - ch.ball
    centre = 0.5 * (anchors[..., 0, :2] + anchors[..., 3, :2])
    fl = ch.pred.floor
    across = 0.5 * (fl.height(centre + ROLL_SPAN * lateral[..., :2])
                    - fl.height(centre - ROLL_SPAN * lateral[..., :2])) / ROLL_SPAN
    level = across / np.sqrt(1.0 + across * across)
    w_roll = _flat_roll(by_pitch * leave * ch.contact, ch.sup.since, scale)
    return (d_4, np.asarray(rot_4), np.asarray(roll + w_roll * (level - roll)), strike[-1],
            flat)


def _flat_leave(ch: Chunk) -> FloatArray | float:
    """Constraint 4: the dead zone's heel-rising edge (F, ..., 2, radians of the coach's pitch
    below the floor's slope): FLAT_LEAVE below FLAT_LEAVE_FAST_FC[0] Hz, FLAT_LEAVE_FAST from
    FLAT_LEAVE_FAST_FC[1], by a smootherstep of fc between (:func:`_shared_band`: a float
    where the walks share one value, one walker's step or every walk below the band)."""
    return _shared_band(ch, FLAT_LEAVE_FAST, FLAT_LEAVE, FLAT_LEAVE_FAST_FC)


def _forefoot_share(strike: FloatArray, swung: BoolArray) -> FloatArray:
    """Constraint 4: how far (F, ..., 2; 0 to 1) a foot struck the floor on its forefoot, a
    smootherstep of its coach's ``strike`` pitch (:func:`_strike_pitch`) between
    -FOREFOOT_PITCH[0] (0: a heel strike, a foot landing level or its toes a little down) and
    -FOREFOOT_PITCH[1] radians (1); 0 where the foot did not swing to its contact
    (``swung``: the walk's first, a foot that begins it on the floor)."""
    lo, hi = FOREFOOT_PITCH
    return np.asarray(np.where(swung, smootherstep(clip((-strike - lo) / (hi - lo), 0.0, 1.0)),
                               0.0))


def _flat_turn_heel(pitch: FloatArray, since: FloatArray) -> FloatArray:
    """Constraint 4: the heel's share (F, ..., 2) of the point a foot turns about (its ball's
    the rest), a sigmoid of its coach's ``pitch`` (toes up: heel) over a softness that comes
    in from FLAT_SOFTNESS to FLAT_TURN_SOFTNESS over FLAT_TURN_TIME of its contact (``since``,
    seconds; a smootherstep): sharp where a foot lands, so that a foot coming down turns about
    its heel on the floor; soft where the heel rises, so that the point moves over the frames
    in which the lay-flat lets the foot go (FLAT_TURN_SOFTNESS = FLAT_SOFTNESS: the share as
    before session 23, to the bit)."""
    soft: FloatArray | float = FLAT_TURN_SOFTNESS
    if FLAT_TURN_TIME > 0.0:
        soft = FLAT_SOFTNESS + (FLAT_TURN_SOFTNESS - FLAT_SOFTNESS) * smootherstep(
            clip(since / FLAT_TURN_TIME, 0.0, 1.0))
    return sigmoid(pitch / soft)


def _flat_reach_band(ch: Chunk) -> FloatArray:
    """Constraint 4: the width (F, ..., 2, a share of the leg's length) of the band beyond
    FLAT_REACH over which a flat foot lets its heel rise by its leg's reach: FLAT_REACH_BAND_SLOW
    where the walk's cycle frequency is below FLAT_REACH_SLOW_FC[0], FLAT_REACH_BAND from
    FLAT_REACH_SLOW_FC[1] (:func:`_slow_band`)."""
    return _slow_band(ch, FLAT_REACH_BAND, FLAT_REACH_BAND_SLOW, FLAT_REACH_SLOW_FC)


def _flat_land_band(ch: Chunk) -> FloatArray:
    """Constraint 4: the width (F, ..., 2, radians of a landing foot's pitch) of the band
    over which the lay-flat's weight comes in on the dead zone's landing side
    (:func:`_flat_hand_over`): FLAT_LAND_BAND_SLOW where the walk's cycle frequency is below
    FLAT_LAND_SLOW_FC[0], FLAT_LAND_BAND from FLAT_LAND_SLOW_FC[1] (:func:`_slow_band`)."""
    return _slow_band(ch, FLAT_LAND_BAND, FLAT_LAND_BAND_SLOW, FLAT_LAND_SLOW_FC)


def _slow_band(ch: Chunk, fast: float, slow_width: float, fcs: tuple[float, float]
               ) -> FloatArray:
    """A band's width (F, ..., 2) gated by the walk's cycle frequency fc (Ds% = a + b fc,
    3.3, inverted from the prediction's ``stance``): ``slow_width`` below ``fcs[0]`` Hz,
    blended by a smootherstep of fc to ``fast`` by ``fcs[1]`` (exactly ``fast`` from there):
    the NumPy form of :func:`freewalk.walking.plan_kernel.slow_share`, for constraint 4's
    NumPy lay-flat (:func:`_flat_reach_band`, :func:`_flat_land_band`). One walker's one
    frame takes the float form of :func:`_shared_band`, filled in (a Walker's corrected step
    asks for five bands)."""
    band = _shared_band(ch, fast, slow_width, fcs, uniform=False)
    return np.full(ch.contact.shape, band) if isinstance(band, float) else band


def _shared_band(ch: Chunk, fast: float, slow_width: float, fcs: tuple[float, float],
                 uniform: bool = True) -> FloatArray | float:
    """:func:`_slow_band`'s band (F, ..., 2), or a float where it is the same for every walk:
    where ``fast`` is ``slow_width``, for one walker's one frame (a single float64 ``stance``:
    :func:`_band_of`'s float form, the same operations) and, with ``uniform``, where every
    walk's band has one value (every walk on one side of ``fcs``), so that its users keep
    their float arithmetic (constraint 4's :func:`_flat_leave`, :func:`_flat_slow_scale`)."""
    if fast == slow_width:
        return fast
    stance = ch.pred.stance
    if type(stance) is np.ndarray and stance.size == 1 and stance.dtype is _F64:
        return float(_band_of(stance.item(), fast, slow_width, fcs))
    band = _band_of(np.asarray(stance)[..., None], fast, slow_width, fcs)
    if uniform and band.size and not _COUNT_NONZERO(band != band.flat[0]):
        return float(band.flat[0])
    return np.asarray(np.broadcast_to(band, ch.contact.shape))


def _band_of(stance: _Real, fast: float, slow_width: float, fcs: tuple[float, float]
             ) -> _Real:
    """:func:`_slow_band`'s width at the support's share ``stance`` (a float for a float)."""
    return fast + (slow_width - fast) * (1.0 - _fast_share(stance, fcs))


def _fast_share(stance: _Real, fcs: tuple[float, float]) -> _Real:
    """0 below a cycle frequency fc of ``fcs[0]`` Hz, rising by a smootherstep of fc to 1 by
    ``fcs[1]``, fc read from the support's share ``stance`` (Ds% = a + b fc, 3.3). (A float
    for a float, the same operations: one walker's step.)"""
    lo, hi = fcs
    fc = (_STANCE_AT_REST - stance) / _STANCE_PER_FC
    u = (fc - lo) / (hi - lo)
    if isinstance(u, float):
        # (smootherstep's expression in Python floats: no NumPy scalar's operations)
        return smootherstep_of(min(max(u, 0.0), 1.0))
    return smootherstep(clip(u, 0.0, 1.0))


def _flat_roll(w: FloatArray, since: FloatArray, scale: FloatArray | float = 1.0
               ) -> FloatArray:
    """Constraint 4: the share (F, ..., 2) of the roll that levels a foot across the floor:
    the lay-flat's weight ``w`` times a smootherstep of its contact's time ``since`` (seconds)
    over FLAT_ROLL_TIME (times ``scale``, :func:`_flat_slow_scale`), so that a foot landing
    flat (its weight 1 at once) turns from its coach's roll to level with a rate starting at 0
    (FLAT_ROLL_TIME = 0: ``w`` itself)."""
    if FLAT_ROLL_TIME <= 0.0:
        return w
    time = FLAT_ROLL_TIME * scale
    return np.asarray(w * smootherstep(clip(since / time, 0.0, 1.0)))


def _flat_slow_scale(ch: Chunk) -> FloatArray | float:
    """Constraint 4: how many times longer (F, ..., 2) the slowest walks' hand-over and roll
    ease in (FLAT_HAND_SLOW): the landed pivot's descent over LAND_EASE, LAND_EASE_SLOW_FLAT /
    LAND_EASE below LAND_EASE_SLOW_FC[0] Hz, blended by a smootherstep of fc (read from Ds% as
    :func:`_slow_band` reads it) to exactly 1 from LAND_EASE_SLOW_FC[1], as the pivot's own
    descent is blended (:func:`freewalk.walking.plan_kernel.pivot_rows`). 1.0 (a float) where
    FLAT_HAND_SLOW is off; a float where the walks share one value (:func:`_shared_band`: one
    walker's step, or every walk above the band: 1.0): the eases' bits as before."""
    if not FLAT_HAND_SLOW:
        return 1.0
    return _shared_band(ch, 1.0, LAND_EASE_SLOW_FLAT / LAND_EASE, LAND_EASE_SLOW_FC)


def _flat_let_go(ch: Chunk, share: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Constraint 4: the lay-flat's ``share`` (F, ..., 2) by the heel rising and the leg's
    reach, through a critically damped filter over FLAT_TIME
    (:func:`~freewalk.walking.smooth.lowpass`) from FLAT_TIME_FROM of a contact on (before
    it and off the floor the filter rests on the share), so that the foot's heel rises with a
    rate that starts and ends at 0 (session 14 measured tired's heel-rising share going
    0.87, 0.08, 0 within two frames). Returns it with the filter's carry
    (``SupportState.flat_filter``); FLAT_TIME = 0: the share as it is."""
    if FLAT_TIME <= 0.0:
        return share, ch.state.flat_filter
    return lowpass(share, ch.pred.time, ch.state.flat_filter, ch.state.last_time, FLAT_TIME,
                   steps=ch.steps, restart=~ch.contact | (ch.sup.since < FLAT_TIME_FROM))


def _coach_pitch(ch: Chunk, pv: Pivot) -> FloatArray:
    """(F, ..., 2) the coach foot's pitch above the floor's slope, radians (toes up: > 0)."""
    return _coach_pitch_of(ch.st.foot_x, pv.untilted)


def _coach_pitch_of(foot_x: FloatArray, untilted: FloatArray) -> FloatArray:
    """(...) the pitch of coach feet whose long axes are ``foot_x`` (..., 3) above the slopes
    whose sines are ``untilted`` (...), radians (toes up: > 0)."""
    return np.asarray(np.arcsin(clip(foot_x[..., 2], -1.0, 1.0))
                      - np.arcsin(clip(untilted, -1.0, 1.0)))


def _float32_of(values: FloatArray) -> FloatArray:
    """``values`` kept to float32, as float64 (a value as the state carries it)."""
    return values.astype(np.float32).astype(np.float64)


def _strike_pitch(ch: Chunk, pitch: FloatArray) -> FloatArray:
    """(F, ..., 2) the coach's ``pitch`` in the first frame of each foot's current (or last)
    contact: that frame's in the chunk, else the one carried (``SupportState.strike_pitch``).
    Causal: a stepped walker has the same. Kept to float32, as it is carried (the walker's
    state within 4,096 bytes: session 21), in the frame it is read as in the steps after."""
    return _at_strike(ch, _float32_of(pitch), ch.state.strike_pitch)


def _at_strike(ch: Chunk, values: FloatArray, carried: FloatArray) -> FloatArray:
    """(F, ..., 2) ``values`` (F, ..., 2) in the first frame of each foot's current (or
    last) contact: that frame's in the chunk, else ``carried`` (..., 2), the state's value
    of the chunk before. Causal: a stepped walker has the same."""
    contact, state = ch.contact, ch.state
    before = np.concatenate([np.broadcast_to(state.contact, contact.shape[1:])[None],
                             contact[:-1]])
    k = last_index(contact & ~before, -1)
    at = np.take_along_axis(values, np.maximum(k, 0), axis=0)
    return np.asarray(np.where(k >= 0, at, np.asarray(carried)[None]))


def _flat_hand_over(landing: FloatArray, since: FloatArray, strike: FloatArray,
                    band: FloatArray | float, hand: FloatArray | float | None = None
                    ) -> FloatArray:
    """Constraint 4: the lay-flat's weight on the dead zone's landing side, ``since`` seconds into a
    contact: by the pitch the foot keeps (``landing``, :func:`_landing_pitch`) over ``band`` radians
    (:func:`_flat_land_band`), eased in over ``hand`` seconds (FLAT_HAND where None; the slowest
    walks' longer, :func:`_flat_slow_scale`) for a foot whose coach struck the floor with its
    toes up (``strike``, its pitch then, :func:`_strike_pitch`; in full from FLAT_EASE_PITCH):
    the weight's rate starts at 0 there. By the pitch alone (session 13, FLAT_HAND = 0) the coach's
    toes coming down at 0.05 rad a frame crossed the band within two frames (0, 0.47, 0.86 in the
    frames after a heel strike, default gait on circle:2 at VR 1.0; its knee popped 1.56 times its
    coach's); a foot landing nearly flat (tired's forefoot, 0.03 rad at VR 0.6) is still laid flat
    at once."""
    by_pitch = 1.0 - smootherstep(clip(landing / band, 0.0, 1.0))
    if FLAT_HAND <= 0.0:
        return np.asarray(by_pitch)
    late = _heel_strike(strike) * (1.0 - _flat_ease_in(since, hand))
    return np.asarray(by_pitch * (1.0 - late))


def _heel_strike(strike: FloatArray) -> FloatArray:
    """Constraint 4: how much a contact began as a heel strike (F, ..., 2): a smootherstep of
    its coach's pitch then (``strike``, :func:`_strike_pitch`) over FLAT_EASE_PITCH (0 for a
    foot landing flat or toes down)."""
    return smootherstep(clip(strike / FLAT_EASE_PITCH, 0.0, 1.0))


def _flat_ease_in(since: FloatArray, hand: FloatArray | float | None = None) -> FloatArray:
    """Constraint 4: the hand-over's ease after a heel strike, a smootherstep of the contact's
    time ``since`` (seconds) over ``hand`` (FLAT_HAND where None; the slowest walks' longer:
    :func:`_flat_slow_scale`; 1 where FLAT_HAND is 0)."""
    if FLAT_HAND <= 0.0:
        return np.ones_like(since)
    return smootherstep(clip(since / (FLAT_HAND if hand is None else hand), 0.0, 1.0))


def _flat_hand_timed(strike: FloatArray) -> FloatArray | float:
    """Constraint 4: the share (F, ..., 2) of the landing side's weight that is the contact's
    time alone (:func:`_flat_ease_in`, rising from the strike with a rate starting at 0, to
    :func:`_flat_hand_level`) rather than the pitch the foot keeps (:func:`_flat_hand_over`):
    FLAT_HAND_TIMED times how much the contact began as a heel strike (:func:`_heel_strike`). By
    the pitch alone the weight held at 0 for two frames after a heel strike and then rose within
    three; by the time alone it rises over all six. 0 (a float) where FLAT_HAND_TIMED or
    FLAT_HAND is 0: the weight's bits as before."""
    if FLAT_HAND_TIMED <= 0.0 or FLAT_HAND <= 0.0:
        return 0.0
    return np.asarray(FLAT_HAND_TIMED * _heel_strike(strike))


def _flat_hand_level(ch: Chunk) -> FloatArray:
    """Constraint 4: the level (F, ..., 1) the landing side's weight by time comes to: 1 below
    FLAT_HAND_TIMED_FC[0] Hz (exactly), FLAT_HAND_FAST_LEVEL from FLAT_HAND_TIMED_FC[1], by a
    smootherstep of fc between (fc read from Ds% as :func:`_slow_band` reads it)."""
    return np.asarray(_band_of(np.asarray(ch.pred.stance, dtype=np.float64)[..., None],
                               FLAT_HAND_FAST_LEVEL, 1.0, FLAT_HAND_TIMED_FC))


def _landing_pitch(pitch: FloatArray, since: FloatArray) -> FloatArray:
    """Constraint 4: the pitch (radians above the floor's slope) a landing foot keeps of its
    coach's ``pitch`` on the dead zone's landing side, ``since`` seconds into its contact:
    p^2 / (p + c), p the coach's pitch's positive part (a softplus, FLAT_SOFTNESS wide), c the
    zone's width, FLAT_LAND times a smootherstep of since / T, T from FLAT_EASE (toes barely
    up: a forefoot slapping down is met at once) to FLAT_EASE_STEEP (toes FLAT_EASE_PITCH up
    or more: a heel strike). It is p at the strike (c = 0), p - c for a pitch far above the
    zone, and it comes to flat with a slope of 0 as the coach's toes come down: the foot
    slows to rest on its base at its coach's pace rather than stopping at the zone's edge
    within a frame (session 13: with the zone's edge a softplus of p - c, the foot's pitch
    fell 0.114 rad in the frame before it and 0.039 in it, default gait at VR 1.4)."""
    p = softplus(pitch, FLAT_SOFTNESS)
    ease = FLAT_EASE + (FLAT_EASE_STEEP - FLAT_EASE) * smootherstep(
        clip(p / FLAT_EASE_PITCH, 0.0, 1.0))
    c = FLAT_LAND * smootherstep(clip(since / ease, 0.0, 1.0))
    return np.asarray(p * p / (p + c))


@dataclass(frozen=True)
class Release:
    """A foot's take-off and the fading of its move over the swing."""

    offset: FloatArray
    """(F, ..., 2, 7) the move at the last frame in contact."""
    rate: FloatArray
    """(F, ..., 2, 7) its rate then, per cycle."""
    phase: FloatArray
    """(F, ..., 2) t% at that frame (-1: no contact yet)."""
    progress: FloatArray
    """(F, ..., 2) how far the fading has come, 0 at take-off to 1."""
    seen: BoolArray
    """(F, ..., 2) a contact in this chunk up to the frame."""
    part: FloatArray
    """(F, ..., 2) how much of the swing is done, from its take-off (0) to its planned landing
    (1, LAND_PHASE; and after it, a foot landing late: the cycle's t% wraps to 0 at 1, this
    does not): the t% since take-off over LAND_PHASE's, at least MIN_SWING_LEFT."""


def _release(ch: Chunk, off_s: FloatArray) -> Release:
    """The take-off of each foot, from its last frame in contact: the move and its rate per
    cycle then (from the frame before), and how much of the swing is done (compiled:
    :func:`freewalk.walking.release_kernel.release_rows`, one pass)."""
    import freewalk.walking.release_kernel as release_kernel  # numba loads on first use

    state, shape = ch.state, ch.contact.shape
    rows, feet = _release_rows(shape), shape[1:]
    carried = rows[1:]
    phase, = contiguous_rows(shape, rows, ch.pred.cycle.phase, dtype=_F64)
    stance, = contiguous_rows(shape[:-1], rows[:2], ch.pred.stance, dtype=_F64)
    off_r, = contiguous_rows((*shape, 7), (*rows, 7), off_s, dtype=_F64)
    on, = contiguous_rows(shape, rows, ch.contact, dtype=_BOOL)
    last_offset, release_offset, release_rate = contiguous_rows(
        (*feet, 7), (*carried, 7), state.last_offset, state.release_offset, state.release_rate,
        dtype=_F64)
    last_phase, release_phase = contiguous_rows(feet, carried, state.last_phase,
                                                state.release_phase, dtype=_F64)
    last_on, = contiguous_rows(feet, carried, state.contact, dtype=_BOOL)
    consts = _RELEASE_CONSTS(ch.variant)
    moves, values = np.empty((2, *shape, 7)), np.empty((3, *shape))
    seen = np.empty(shape, dtype=np.bool_)
    if rows == shape:  # (one batch axis: the rows' shape already)
        release_kernel.release_rows(off_r, phase, stance, on, last_offset, last_phase, last_on,
                                    release_offset, release_rate, release_phase,
                                    consts, moves, values, seen)
    else:
        release_kernel.release_rows(off_r, phase, stance, on, last_offset, last_phase, last_on,
                                    release_offset, release_rate, release_phase,
                                    consts, moves.reshape(2, *rows, 7),
                                    values.reshape(3, *rows), seen.reshape(rows))
    return built(Release, offset=moves[0], rate=moves[1], phase=values[0],
                 progress=values[1], seen=seen, part=values[2])


def _release_rows(shape: tuple[int, ...]) -> tuple[int, int, int]:
    """A chunk's (F, ..., 2) as the release's kernels take it: (F, B, 2), B the walkers."""
    if shape[2:] and not shape[3:]:
        return (shape[0], shape[1], shape[2])
    return (shape[0], math.prod(shape[1:-1]), shape[-1])


_F64, _BOOL = np.dtype(np.float64), np.dtype(np.bool_)


def _release_spans(field: bool) -> tuple[float, ...]:
    """The slow walks' release as the release's kernels take it
    (:func:`freewalk.walking.plan_kernel.release_share`): the support's share at fc = 0 and
    its loss per Hz (Ds% = a + b fc, 3.3), RELEASE_SLOW_FC[0], its band, RELEASE_SLOWEST_FC[0],
    its band, RELEASE_SPAN_SLOW - RELEASE_SPAN and RATE_SPAN_SLOW - RATE_SPAN (both 0 on a height
    ``field``, constraint 5: its feet slid 0.2 -> 2.3 mm at VR 0.6 with the longer release)."""
    (lo, hi), (lo_in, hi_in) = RELEASE_SLOW_FC, RELEASE_SLOWEST_FC
    gate = (_STANCE_AT_REST, _STANCE_PER_FC, lo, hi - lo, lo_in, hi_in - lo_in)
    if field:
        return (*gate, 0.0, 0.0)
    return (*gate, RELEASE_SPAN_SLOW - RELEASE_SPAN, RATE_SPAN_SLOW - RATE_SPAN)


def _release_gate(ch: Chunk) -> FloatArray:
    """How much (F, ..., 2) of the slow walks' longer release each walk takes: the NumPy form
    of :func:`freewalk.walking.plan_kernel.release_share` (two of :func:`_slow_band`'s gates:
    1 below RELEASE_SLOW_FC, times 1 above RELEASE_SLOWEST_FC), for the tests' NumPy
    expressions of the release."""
    return np.asarray(_slow_band(ch, 0.0, 1.0, RELEASE_SLOW_FC)
                      * (1.0 - _slow_band(ch, 0.0, 1.0, RELEASE_SLOWEST_FC)))


def _take_off_consts(field: bool) -> tuple[float, ...]:
    """The take-off's constants as :func:`freewalk.walking.release_kernel.release_rows` takes
    them (on a height ``field`` or not)."""
    return (MAX_RATE_STEP, RELEASE_SPAN, LAND_PHASE, MIN_RELEASE, *_release_spans(field)[:7],
            MIN_SWING_LEFT)


_RELEASE_CONSTS = _ByVariant(_take_off_consts, _uneven)
"""The take-off's constants of a variant (on a height field, today's spans at every speed)."""


def _swing_offset(ch: Chunk, rel: Release) -> FloatArray:
    """The move of a swinging foot (F, ..., 2, 7): the take-off's, fading along a quintic over
    the swing (from its offset and rate to rest), so the foot comes down where and when its
    coach does. It leaves at the rate it had (a short-lived term of the take-off's rate, so
    that a held point does not start at the coach's speed), fading smoothly over RATE_SPAN of
    a cycle, so that the foot gathers its coach's speed over that time. (Compiled:
    :func:`freewalk.walking.release_kernel.swing_rows`; on an uneven floor
    :func:`_approach`'s tilt added, NumPy's.)"""
    import freewalk.walking.release_kernel as release_kernel  # numba loads on first use

    shape = rel.progress.shape
    rows = _release_rows(shape)
    progress, r_phase = contiguous_rows(shape, rows, rel.progress, rel.phase, dtype=_F64)
    stance, = contiguous_rows(shape[:-1], rows[:2], ch.pred.stance, dtype=_F64)
    r_off, r_rate = contiguous_rows((*shape, 7), (*rows, 7), rel.offset, rel.rate, dtype=_F64)
    off_w = np.empty((*shape, 7))
    consts = _SWING_CONSTS(ch.variant)
    release_kernel.swing_rows(progress, r_phase, stance, r_off, r_rate, consts,
                              off_w if rows == shape else off_w.reshape(*rows, 7))
    if ch.variant.uneven:
        # (coming in to land on a slope, the foot takes on the slope it will land on, turned
        # about its heel, as it does on the floor: the landing does not tilt it in one frame)
        off_w = off_w + _approach(ch.sites, ch.ball, ch.st.foot_x, ch.pred.cycle.phase,
                                  rel.phase, ch.pred.heights, ch.pred.floor)
        if SWING_GROUND > 0.0 and not _level(ch.pred.floor):
            # (on a level floor, the virtual one too, the mean ground is the same everywhere)
            off_w[..., 2] += _swing_ground(ch, rel)
    return np.asarray(off_w)


def _swing_ground(ch: Chunk, rel: Release) -> FloatArray:
    """On a height field (constraint 5): how far (F, ..., 2) a swinging foot is raised to the
    ground it comes down on: SWING_GROUND of that ground's height over the ground its coach
    walks on, eased in along a smootherstep of the swing's part (0 at take-off, where the
    release's move holds the foot on its anchor, all of it at the planned landing); none in
    the fastest walks (SWING_GROUND_FAST_FC). A foot ahead of the body on a rise comes down
    onto the slope along its swing, not caught by its clearance in the last frames. The
    ground: the floor under the landing foreseen from the held feet, over the body's ground
    there (:func:`_landing_ground`; SWING_GROUND_LANDING), or the floor around the coach's
    ball now blended into the floor under its heel, over the body's ground now
    (:func:`_swing_ground_now`)."""
    ground, body = _landing_ground(ch, rel) if SWING_GROUND_LANDING \
        else _swing_ground_now(ch, rel)
    part = clip(rel.part, 0.0, 1.0)
    share = SWING_GROUND * (1.0 - _fast_share(np.asarray(ch.pred.stance)[..., None],
                                              SWING_GROUND_FAST_FC))
    return np.asarray(np.where(rel.phase < 0.0, 0.0, share * smootherstep(part) * (ground - body)))


def _landing_ground(ch: Chunk, rel: Release) -> tuple[FloatArray, FloatArray]:
    """(F, ..., 2) twice (session 25): the floor under each foot's landing foreseen from its
    held heel (its anchor, where it took off, moved on along the body's forward by the cycle
    length LcP H, the prediction's ``stride``), fixed over a swing at a steady speed (the
    anchors are); and the ground its coach walks on under the body by then: on a public path
    the floor's mean, as the body rides it (:func:`~freewalk.walking.predict.ride_at`),
    about the midpoint between that landing and the other foot's anchor, blended over the
    swing's last APPROACH into the body's ground at the frame (the prediction's ``ride``),
    so that the lift comes into the landing as before it (a gait whose body is not midway
    between its feet at the strike, tired, limp_left, came down onto the floor from above
    it without the blend: pops 2.2 -> 2.7 / 2.0 -> 3.2 times the coach's); on a private path
    the level below the body (``ride``)."""
    pred = ch.pred
    held = ch.anchors[..., 0, :]
    other = held[..., ::-1, :]
    fwd = pred.frame.forward[..., None, :]
    stride, ride = pred.stride, pred.ride
    assert stride is not None and ride is not None  # (a height field is a world floor)
    land = held + np.asarray(stride)[..., None, None] * fwd
    now = np.asarray(ride)[..., None]
    fl = pred.floor
    if not pred.riding:
        return fl.height(land), now
    ahead = ride_at(fl, 0.5 * (land + other), np.broadcast_to(fwd, land.shape))
    return fl.height(land), ahead + _approach_share(rel) * (now - ahead)


def _approach_share(rel: Release) -> FloatArray:
    """(F, ..., 2) a smootherstep over the swing's last APPROACH of its part: 0 before, 1 at
    the planned landing (the blends into the landing of :func:`_swing_ground`'s grounds)."""
    return smootherstep(clip((clip(rel.part, 0.0, 1.0) - 1.0 + APPROACH) / APPROACH, 0.0, 1.0))


def _swing_ground_now(ch: Chunk, rel: Release) -> tuple[FloatArray, FloatArray]:
    """(F, ..., 2) twice (session 24's, SWING_GROUND_LANDING False): the floor's height
    averaged around each coach's ball (as the body's,
    :func:`~freewalk.walking.predict.ride_at`), blended over the swing's last APPROACH (a
    smootherstep, as :func:`_approach` tilts it) to the floor under its coach's heel; and the
    height of the ground its coach walks on under the body now (the prediction's ``ride``:
    the floor's mean the body rides on, or on a private path the level below it)."""
    ride = ch.pred.ride
    assert ride is not None  # (a height field is a world floor: predict keeps its ride)
    # (the floor's heights around the coach's balls and under its heels in one call:
    # :func:`~freewalk.walking.predict.ride_at`'s mean of the first)
    parts = (ride_points(ch.ball, ch.pred.frame.forward[..., None, :]), ch.sites[..., 0, :])
    heights = ch.pred.floor.height(np.concatenate([x.reshape(-1, 3) for x in parts]))
    ball_h, heel_h = np.split(heights, [parts[0].size // 3])
    mean = np.mean(ball_h.reshape(parts[0].shape[:-1]), axis=-1)
    heel = heel_h.reshape(parts[1].shape[:-1])
    return mean + _approach_share(rel) * (heel - mean), np.asarray(ride)[..., None]


_SWING_CONSTS = _ByVariant(lambda field: (RELEASE_SPAN, LAND_PHASE, MIN_RELEASE, RATE_SPAN,
                                          *_release_spans(field)), _uneven)
"""The swing's constants as :func:`freewalk.walking.release_kernel.swing_rows` takes them,
of a variant (on a height field, today's spans)."""


@dataclass
class Targets:
    """The feet's targets of a chunk: the coach feet moved by their offsets, cleared above
    the floor."""

    points: FloatArray
    """(F, ..., 2, 4, 3) the support sites' targets."""
    ankles: FloatArray
    """(F, ..., 2, 3) the ankles' targets."""
    ground: FloatArray
    """(F, ..., 2, 4) the floor under the targets."""
    offset: FloatArray
    """(F, ..., 2, 7) the move of each coach foot."""
    heading: FloatArray
    """(F, ..., 2) the heading of each moved foot (its coach's turned by the move), radians."""
    clear: FloatArray
    """(F, ..., 2) how far a swinging foot's lowest point must stay above the floor."""
    raised: FloatArray
    """(F, ..., 2) how far a swinging foot was lifted to clear it."""
    free: BoolArray
    """(F, ..., 2) the foot swings (neither in contact nor before its first one)."""
    toes_carry: FloatArray
    """(..., 2, 2) the toes' lift filter's carry after the chunk (:func:`_toes_up`)."""
    lift_table: FloatArray
    """(..., 2, LIFT_BINS) the table of the lift's need after the chunk (:func:`_ahead`)."""
    lift_last: FloatArray
    """(..., 2, 2) its last frame's t% and need."""


def _targets(ch: Chunk, off: FloatArray, rel: Release, lowest: BoolArray) -> Targets:
    """The targets: the coach foot moved by the offset (about its ball in the swing, about
    the pivot on the floor: the same move). A foot leaving the floor is lifted to clear it by
    LIFT_START of SWING_LIFT at once (after rising by LEAVE_LIFT in its contact's last
    frames, :func:`_leaving`), by all of it over LIFT_SPAN of its release; toes
    lower than that are lifted first by turning the foot up about its heel, as an ankle
    dorsiflexing, then the whole foot by what its lowest point still needs (a smooth maximum
    over its points, so the foot keeps its shape)."""
    if _level(ch.pred.floor) and LIFT_AHEAD > 0.0 and TOES_UP_TIME > 0.0 \
            and off.shape == (*ch.contact.shape, 7):
        return _targets_level(ch, off, rel, lowest)
    return _targets_staged(ch, off, rel, lowest)


def _targets_staged(ch: Chunk, off: FloatArray, rel: Release, lowest: BoolArray) -> Targets:
    """:func:`_targets` stage by stage, each its own function (its compiled pass and the NumPy
    between): on a height field, and the form :func:`_targets_level`'s one call replaced."""
    fl, contact, ball = ch.pred.floor, ch.contact, ch.ball
    # (the foot turned rigidly: compiled, :func:`_rotated_points`, the same bits as the matrices'
    # products by ``np.einsum``)
    turn = off[..., 3:6]
    base = ball + off[..., :3]
    # (the ankle turned with the foot's points, as a fifth point: the same matrix, the same
    # bits as :func:`_rotated` of it, in one call)
    foot = np.empty((*ch.sites.shape[:-2], 5, 3))
    foot[..., :4, :] = ch.sites
    foot[..., 4, :] = ch.ankle
    foot = _rotated_points(turn, base, foot, ball)
    pts = foot[..., :4, :]
    # (on a height field as before session 12: there the toes may leave over a bump's slope)
    clear, swinging, heading_c = _swing_clear(ch, off, rel)
    ground = fl.height(pts)
    need = _swing_clearance(swinging, pts[..., 2:, :], ground[..., 2:], clear)
    if TOES_UP_FIELD_SHARE != 1.0 and not _level(fl):
        u = smootherstep(clip(rel.part / TOES_UP_FIELD_SPAN, 0.0, 1.0))
        need = need * (1.0 - (1.0 - TOES_UP_FIELD_SHARE) * u)
    toes_up, toes_carry = _toes_up(ch, need, swinging, rel, pts[..., 0, 2] - pts[..., 3, 2])
    leaving = ((_level(fl) or LEAVE_FIELD) and max(LEAVE_LIFT, LEAVE_LIFT_FLAT, LEAVE_TOES) > 0.0
               and not ch.variant.phases)
    if leaving:
        leave_up, leave_tilt = _leaving(ch, np.min(pts[..., 2] - ground, -1))
        toes_up = toes_up + leave_tilt
    # (about the point under the heel at the toes' height: the toes rise straight up, not
    # forward, when the foot is steep, as it leaves the floor)
    heel_p = _heel_pivot(pts)
    foot = _rotated_points(_toes_tilt(pts, heel_p, toes_up, heading_c), heel_p, foot, heel_p)
    pts, ankle_t = np.ascontiguousarray(foot[..., :4, :]), foot[..., 4, :].copy()
    if not _level(fl):
        ground = fl.height(pts)
    raise_by = _swing_clearance(swinging, pts, ground, clear)
    raise_by, lift_table, lift_last = _ahead(ch, raise_by, swinging, lowest)
    # (a foot about to take off rises first; not in a mandatory support range, whose feet
    # stand on the floor to its last frame)
    raise_by = _raised(contact, pts, ankle_t, ground, raise_by, leave_up if leaving else None)
    return Targets(points=pts, ankles=ankle_t, ground=ground, offset=off, heading=heading_c,
                   clear=clear, raised=raise_by, free=swinging, toes_carry=toes_carry,
                   lift_table=lift_table, lift_last=lift_last)


def _targets_level(ch: Chunk, off: FloatArray, rel: Release, lowest: BoolArray) -> Targets:
    """:func:`_targets` on a level floor (the floor's heights the same whichever points), its
    lift read ahead and its toes' filter on, in one compiled call:
    :func:`freewalk.walking.targets_glue_kernel.targets_of`, the stages of :func:`_swing_clear`,
    :func:`_swing_clearance`, :func:`_toes_up`, :func:`_leaving`, :func:`_toes_tilt`,
    :func:`_ahead` (with :func:`_landing_need`) and :func:`_raised` in their order, the same
    passes and NumPy's functions as numba's (the same bits)."""
    import freewalk.walking.targets_glue_kernel as glue  # numba loads on first use

    state, v, contact = ch.state, ch.variant, ch.contact
    shape = contact.shape
    cols = shape[1:]
    f64, flag = _FLOAT64, _BOOL
    # (each array in the chunk's shape, C-contiguous: the kernel makes them rows)
    sites, = contiguous_rows((*shape, 4, 3), (*shape, 4, 3), ch.sites, dtype=f64)
    ground, = contiguous_rows((*shape, 4), (*shape, 4), ch.pred.floor.height(sites),
                              dtype=f64)
    ankle, ball = contiguous_rows((*shape, 3), (*shape, 3), ch.ankle, ch.ball, dtype=f64)
    off_r, = contiguous_rows((*shape, 7), (*shape, 7), off, dtype=f64)
    leaving = max(LEAVE_LIFT, LEAVE_LIFT_FLAT, LEAVE_TOES) > 0.0 and not v.phases
    land = LAND_AHEAD > 0.0
    progress, coach, part, phase, since = contiguous_rows(
        shape, shape, rel.progress, ch.coach_heading, rel.part, ch.pred.cycle.phase,
        ch.sup.since, dtype=f64)
    seen, support, on = contiguous_rows(shape, shape, rel.seen, ch.pred.cycle.support,
                                        contact, dtype=flag)
    stance, = contiguous_rows(shape[:-1], shape[:-1], np.asarray(ch.pred.stance), dtype=f64)
    release, last_phase = contiguous_rows(cols, cols, state.release_phase, state.last_phase,
                                          dtype=f64)
    toes0, last0 = contiguous_rows((*cols, 2), (*cols, 2), state.toes_up, state.lift_last,
                                   dtype=f64)
    table0, = contiguous_rows((*cols, LIFT_BINS), (*cols, LIFT_BINS), state.lift_table,
                              dtype=f64)
    steps, = contiguous_rows(shape[:1], shape[:1], ch.steps, dtype=f64)
    by_lowest, = contiguous_rows(shape, shape, lowest, dtype=flag)
    pts, ankle_t = np.empty((*shape, 4, 3)), np.empty((*shape, 3))
    clear, heading, raised = np.empty((3, *shape))  # (rows of one array: one call)
    swinging = np.empty(shape, dtype=bool)
    toes_carry, lift_last = np.empty((2, *cols, 2))
    lift_table = np.empty((*cols, LIFT_BINS))
    glue.targets_of(sites, ankle, ball, off_r, ground, progress, seen, release, support, on,
                    coach, part, phase, stance, last_phase, since, by_lowest, steps, toes0,
                    table0,
                    last0, leaving, land, v.phases, TOES_UP_AT_REST, _toes_mode(ch),
                    _TARGETS_CONSTS(v), pts, ankle_t,
                    clear, swinging, heading, raised, toes_carry, lift_table, lift_last)
    return Targets(points=pts, ankles=ankle_t, ground=ground, offset=off, heading=heading,
                   clear=clear, raised=raised, free=swinging, toes_carry=toes_carry,
                   lift_table=lift_table, lift_last=lift_last)


_FLOAT64 = np.dtype(np.float64)
_BOOL = np.dtype(np.bool_)


def _targets_constants(flat: bool) -> tuple[float, ...]:
    """The constants of :func:`freewalk.walking.targets_glue_kernel.targets_rows` (a foot
    laid flat, constraint 4: ``flat``), in its order: those of :data:`_SWING_CLEAR_CONSTS`,
    :func:`_leave_values`, :data:`_TOES_LIFT_CONSTS`, the landing
    hold's, :data:`_FLOOR_CONSTS`, then the filters' and the tilt's."""
    return (LIFT_START, LIFT_SPAN, SWING_LIFT, *_leave_values(flat),
            TOES_UP_FADE, 1.0 - TOES_UP_FADE, TOES_UP_LEVEL_BAND,
            SWING_LIFT, LAND_AHEAD, LAND_AHEAD_SPAN, CLEAR_SOFTNESS, LAND_EASE,
            CLEAR_SOFTNESS, HOVER_SOFTNESS, FLOOR_SOFTNESS,
            1.0 / TOES_UP_TIME, float(TOES_UP_SOFTNESS), LIFT_AHEAD_TIME,
            float(AHEAD_SOFTNESS), 1e-9, float(LIFT_AHEAD), TOES_UP_MAX, CLEAR_SOFTNESS,
            *_lift_ahead_gate(), *_toes_up_gate())


def _toes_up_gate() -> tuple[float, ...]:
    """The gate of the toes' lift filter's time constant as
    :func:`freewalk.walking.targets_glue_kernel._toes_lifted` takes it: TOES_UP_TIME,
    TOES_UP_TIME_SLOW - TOES_UP_TIME, Ds% at fc = 0 and its loss per Hz (3.3),
    TOES_UP_SLOW_FC[0] and its band."""
    lo, hi = TOES_UP_SLOW_FC
    return (TOES_UP_TIME, TOES_UP_TIME_SLOW - TOES_UP_TIME, _STANCE_AT_REST, _STANCE_PER_FC,
            lo, hi - lo)


def _toes_up_time(ch: Chunk) -> FloatArray | float:
    """The toes' lift filter's time constant (F, ..., 2), or a float where it is the same for
    every walk: TOES_UP_TIME_SLOW below TOES_UP_SLOW_FC[0] Hz, blended by a smootherstep of fc
    to TOES_UP_TIME by TOES_UP_SLOW_FC[1] (:func:`_shared_band`; the NumPy form of
    :func:`freewalk.walking.targets_glue_kernel._toes_up_times`)."""
    return _shared_band(ch, TOES_UP_TIME, TOES_UP_TIME_SLOW, TOES_UP_SLOW_FC)


def _lift_ahead_gate() -> tuple[float, ...]:
    """The gate of the lift's read-ahead time constant as
    :func:`freewalk.walking.targets_kernel.ahead_rates_rows` takes it: Ds% at fc = 0 and its
    loss per Hz (3.3), LIFT_AHEAD_SLOW_FC[0] and its band, LIFT_AHEAD_FAST_FC[0] and its band,
    LIFT_AHEAD_TIME_MID - LIFT_AHEAD_TIME."""
    (lo, lo_end), (hi, hi_end) = LIFT_AHEAD_SLOW_FC, LIFT_AHEAD_FAST_FC
    return (_STANCE_AT_REST, _STANCE_PER_FC, lo, lo_end - lo, hi, hi_end - hi,
            LIFT_AHEAD_TIME_MID - LIFT_AHEAD_TIME)


def _lift_ahead_time(ch: Chunk) -> FloatArray | float:
    """The lift's read-ahead time constant (F, ..., 2) by the walk's cycle frequency: the NumPy
    form of :func:`freewalk.walking.targets_kernel.ahead_rates_rows`'s (two of
    :func:`_slow_band`'s gates, as :func:`_release_gate`), for :func:`_targets_staged`;
    LIFT_AHEAD_TIME itself where LIFT_AHEAD_TIME_MID is the same."""
    more = LIFT_AHEAD_TIME_MID - LIFT_AHEAD_TIME
    if more == 0.0:
        return LIFT_AHEAD_TIME
    share = (_slow_band(ch, 0.0, 1.0, LIFT_AHEAD_FAST_FC)
             * (1.0 - _slow_band(ch, 0.0, 1.0, LIFT_AHEAD_SLOW_FC)))
    return np.asarray(LIFT_AHEAD_TIME + more * share)


_TARGETS_CONSTS = _ByVariant(_targets_constants, _flat)
""":func:`_targets_constants` of a variant as one array."""


def _raised(contact: BoolArray, pts: FloatArray, ankles: FloatArray, ground: FloatArray,
            raise_by: FloatArray, leave_up: FloatArray | None) -> FloatArray:
    """The targets' last lift (:func:`_targets`), in place: each foot's ``raise_by`` (F, ...,
    2), its clearance's, plus a leaving foot's ``leave_up`` (where not None), added to its
    ankle's target's height (``ankles`` (F, ..., 2, 3)) and its points' (``pts`` (F, ..., 2,
    P, 3), C-contiguous), then the points kept above the ``ground`` (F, ..., 2, P) by the
    softplus, HOVER_SOFTNESS wide in ``contact`` (a foot on the floor rests on it: a sharper
    maximum), FLOOR_SOFTNESS out of it. Returns the lift. (Compiled:
    :func:`freewalk.walking.swing_lift_kernel.raise_arg_rows` and ``floor_rows`` about NumPy's
    ``logaddexp``, the NumPy expressions' operations in their order.)"""
    import freewalk.walking.swing_lift_kernel as swing_lift_kernel  # numba loads on first use

    shape = contact.shape
    rows, n = math.prod(shape), pts.shape[-2]
    assert pts.flags.c_contiguous and ankles.flags.c_contiguous  # (written in place)
    p_r, a_r = pts.reshape(rows, n, 3), ankles.reshape(rows, 3)
    on, = contiguous_rows(shape, (-1,), contact, dtype=np.bool_)
    rb, = contiguous_rows(shape, (-1,), raise_by, dtype=np.float64)
    up, = (rb,) if leave_up is None else contiguous_rows(shape, (-1,), leave_up,
                                                         dtype=np.float64)
    g_r, = contiguous_rows((*shape, n), (rows, n), ground, dtype=np.float64)
    raised = np.empty(shape)
    arg = np.empty((rows, n))
    swing_lift_kernel.raise_arg_rows(p_r, g_r, rb, up, leave_up is not None, on,
                                     _FLOOR_CONSTS(), raised.reshape(-1), a_r, arg)
    swing_lift_kernel.floor_rows(g_r, on, np.logaddexp(0.0, arg, out=arg), _FLOOR_CONSTS(),
                                 p_r)
    return raised


def _swing_clear(ch: Chunk, off: FloatArray, rel: Release
                 ) -> tuple[FloatArray, BoolArray, FloatArray]:
    """The swing's clearance (F, ..., 2) of each foot (SWING_LIFT, eased in from LIFT_START
    over LIFT_SPAN of its release; on a height field from 0 over LIFT_SPAN_FIELD) where it
    swings, the feet swinging (not in contact, nor never released: no contact yet, the
    coach cleared only while the walk motor swings the leg) and the targets' headings (the
    coach's and the offset's yaw). (Compiled:
    :func:`freewalk.walking.targets_kernel.swing_clear_rows`, the NumPy expressions'
    operations in their order: the same bits.)"""
    import freewalk.walking.targets_kernel as targets_kernel  # numba loads on first use

    shape = rel.progress.shape
    rows = (shape[0], math.prod(shape[1:]))
    progress, seen, support, contact, coach = contiguous_rows(
        shape, rows, rel.progress, rel.seen, ch.pred.cycle.support, ch.contact,
        ch.coach_heading)
    release, = contiguous_rows(shape[1:], (rows[1],), ch.state.release_phase)
    off_r, = contiguous_rows((*shape, off.shape[-1]), (*rows, off.shape[-1]), off)
    clear: FloatArray
    heading: FloatArray
    clear, heading = np.empty((2, *shape))  # (two rows of one array: one call)
    swinging = np.empty(shape, dtype=bool)
    targets_kernel.swing_clear_rows(progress, seen, release, support, contact, coach, off_r,
                                _SWING_CLEAR_CONSTS() if _level(ch.pred.floor)
                                else _SWING_CLEAR_CONSTS_FIELD(), clear.reshape(rows),
                                swinging.reshape(rows), heading.reshape(rows))
    return clear, swinging, heading


_SWING_CLEAR_CONSTS = _Constants(lambda: (LIFT_START, LIFT_SPAN, SWING_LIFT))
"""The constants of :func:`freewalk.walking.targets_kernel.swing_clear_rows` (on a height
field: :data:`_SWING_CLEAR_CONSTS_FIELD()`)."""
_SWING_CLEAR_CONSTS_FIELD = _Constants(lambda: (0.0, LIFT_SPAN_FIELD, SWING_LIFT))


def _toes_tilt(pts: FloatArray, heel: FloatArray, toes_up: FloatArray, heading: FloatArray
               ) -> FloatArray:
    """The rotation vectors (..., 3) turning each foot's toes up by ``toes_up`` (...) about
    ``heel`` (..., 3), the point under its heel (:func:`_heel_pivot`; the toes rise straight
    up, not forward, when the foot is steep, as it leaves the floor): the lift over the arm
    from the pivot to its extremity (``pts`` (..., 4, 3)), at least 1 mm, clipped to
    TOES_UP_MAX, about the foot's lateral axis at ``heading`` (...) (compiled:
    :func:`freewalk.walking.targets_kernel.toes_tilt_rows`, the same bits as the NumPy
    expression ``-clip(toes_up / max(distance, 1e-3), 0, TOES_UP_MAX) lateral``)."""
    import freewalk.walking.targets_kernel as targets_kernel  # numba loads on first use

    shape = broadcast_shape(toes_up.shape, heading.shape, heel.shape[:-1], pts.shape[:-2])
    pts_r, = contiguous_rows((*shape, 4, 3), (-1, 4, 3), pts)
    heel_r, = contiguous_rows((*shape, 3), (-1, 3), heel)
    up_r, heading_r = contiguous_rows(shape, (-1,), toes_up, heading)
    out = np.empty((*shape, 3))
    targets_kernel.toes_tilt_rows(pts_r, heel_r, up_r, heading_r, TOES_UP_MAX,
                                  out.reshape(-1, 3))
    return out


def _leaving(ch: Chunk, height: FloatArray) -> tuple[FloatArray, FloatArray]:
    """How far (F, ..., 2) a foot about to take off is lifted straight up in its contact's
    last LEAVE_SPAN of a cycle (LEAVE_SPAN_FLAT under constraint 4; a smootherstep to LEAVE_LIFT
    at its support state's end, Ds%), and how far its toes are lifted (:data:`LEAVE_TOES`,
    over seconds: the same number of frames at every speed), so that its swing lift starts
    from a rising foot, not a step.
    Not in a contact younger than LEAVE_AGE (a foot landing late in its support state), nor
    for a foot whose lowest target point is ``height`` (F, ..., 2) above the floor beyond
    LEAVE_HIGH (faded out over LEAVE_HIGH_SPAN)."""
    import freewalk.walking.targets_kernel as targets_kernel  # numba loads on first use

    # (compiled: :func:`freewalk.walking.targets_kernel.leaving_rows`, the toes' lift over
    # each leg's t% per second from the frame before; the NumPy expressions' operations, the
    # same bits)
    phase = ch.pred.cycle.phase
    shape = phase.shape
    rows = (shape[0], math.prod(shape[1:]))
    stance = np.asarray(ch.pred.stance)
    phase_r, contact_r, since_r, height_r = contiguous_rows(
        shape, rows, phase, ch.contact, ch.sup.since, height)
    stance_r, = contiguous_rows(shape[:-1], (shape[0], -1), stance)
    last_r, = contiguous_rows(shape[1:], (rows[1],), ch.state.last_phase)
    steps_r, = contiguous_rows((shape[0],), (shape[0],), ch.steps)
    up: FloatArray
    tilt: FloatArray
    up, tilt = np.empty((2, *shape))  # (two rows of one array: one call)
    targets_kernel.leaving_rows(phase_r, stance_r, last_r, steps_r, contact_r, since_r,
                                height_r, _LEAVE_CONSTS(ch.variant), up.reshape(rows),
                                tilt.reshape(rows))
    return up, tilt


def _leave_toes_slow(flat: bool) -> tuple[float, float, float, float, float]:
    """The slowest walks' toes' lift at take-off as
    :func:`freewalk.walking.targets_kernel.leaving_rows` takes it: the support's share at
    fc = 0 and its loss per Hz (Ds% = a + b fc, 3.3), LEAVE_TOES_SLOW_FC[0], its band, and
    LEAVE_TOES_SLOW - LEAVE_TOES (0 for a foot laid flat, constraint 4: no toes' lift)."""
    lo, hi = LEAVE_TOES_SLOW_FC
    return (_STANCE_AT_REST, _STANCE_PER_FC, lo, hi - lo,
            0.0 if flat else LEAVE_TOES_SLOW - LEAVE_TOES)


def _leave_toes_fast(flat: bool) -> tuple[float, float, float]:
    """The fastest walks' toes' lift at take-off as
    :func:`freewalk.walking.targets_kernel.leaving_rows` takes it: LEAVE_TOES_FAST_FC[0], its
    band, and LEAVE_TOES_FAST - LEAVE_TOES (0 for a foot laid flat, constraint 4)."""
    lo, hi = LEAVE_TOES_FAST_FC
    return (lo, hi - lo, 0.0 if flat else LEAVE_TOES_FAST - LEAVE_TOES)


def _leave_values(flat: bool) -> tuple[float, ...]:
    """The constants of :func:`freewalk.walking.targets_kernel.leaving_rows` (a foot laid
    ``flat``, constraint 4: LEAVE_LIFT_FLAT over LEAVE_SPAN_FLAT, no toes' lift)."""
    return (LEAVE_HIGH, LEAVE_HIGH_SPAN, LEAVE_AGE, LEAVE_LIFT_FLAT if flat else LEAVE_LIFT,
            LEAVE_SPAN_FLAT if flat else LEAVE_SPAN, 0.0 if flat else LEAVE_TOES, LEAVE_TOES_BEFORE,
            LEAVE_TOES_BEFORE + LEAVE_TOES_AFTER, *_leave_toes_slow(flat),
            *_leave_toes_fast(flat))


_LEAVE_CONSTS = _ByVariant(_leave_values, _flat)
""":func:`_leave_values` of a variant as one array."""


def _landing_need(ch: Chunk, lowest: BoolArray) -> FloatArray:
    """How far (F, ..., 2) a landed foot's target holds its heel (its lowest point where
    ``lowest`` (F, ..., 2), :func:`_land_lowest`) above its coach's as it comes down
    (:func:`_clearance` of the coach's points to the landing's descent: SWING_LIFT eased out
    over LAND_EASE of the contact, :attr:`Chunk.landed`, as :func:`_pivot` lands it; on the
    floor at once in a mandatory support range), LAND_AHEAD of it, in contact; 0 out of it."""
    heel = ch.sites[..., :1, :]
    down = np.zeros(ch.contact.shape) if ch.variant.phases else SWING_LIFT * (1.0 - ch.landed)
    need = _clearance(heel, ch.pred.floor.height(heel), down)
    if _COUNT_NONZERO(lowest):
        need = np.where(lowest, _clearance(ch.sites, ch.pred.floor.height(ch.sites), down),
                        need)
    fade = 1.0 - smootherstep(clip(ch.sup.since / LAND_AHEAD_SPAN, 0.0, 1.0))
    return np.where(ch.contact, LAND_AHEAD * fade * need, 0.0)


def _land_lowest(ch: Chunk, pv: Pivot) -> BoolArray:
    """The feet (F, ..., 2) whose landed hold the swing reads at their lowest point
    (:data:`LAND_AHEAD_LOWEST`: struck toes first more steeply than it, the pivot's strike
    pitch; none for a foot laid flat, constraint 4, or where it is None)."""
    if LAND_AHEAD_LOWEST is None or ch.variant.flat or pv.strike is None:
        return np.zeros(ch.contact.shape, dtype=bool)
    return np.asarray(np.broadcast_to(pv.strike < -LAND_AHEAD_LOWEST, ch.contact.shape))


def _ahead(ch: Chunk, need: FloatArray, swinging: BoolArray, lowest: BoolArray
           ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """A swinging foot's lift to its clearance (F, ..., 2), read ahead: the walk motor's swing
    repeats, so the ``need`` (:func:`_swing_clearance`) of the coming LIFT_AHEAD seconds is
    read from the foot's swing before, by its own t% (a table carried in the state,
    :func:`~freewalk.walking.smooth.lookahead`), and run backwards in time through a critically
    damped filter (LIFT_AHEAD_TIME, LIFT_AHEAD_TIME_MID at the middle speeds:
    :func:`_lift_ahead_time`): the lift rises ahead of a coming need, never below the
    frame's own, and follows a fall at once (the landing's last frame in the swing is lifted as
    before). Coming in to land, the heel then slows over more frames than the two in which its
    clearance stopped it (its coach's comes down at 0.4-0.8 m/s; session 12). In contact the
    table holds the landed foot's need (:func:`_landing_need`, LAND_AHEAD of it; session 18):
    the swing's lift rises ahead of the landing's hold of the heel above its sinking coach's,
    not only of the swing's last frame. Returns it with
    the new table and last frame. Causal: a stepped walker does the same; its first swing reads
    nothing ahead. Not on a height field (there the need changes with the ground ahead)."""
    state = ch.state
    if LIFT_AHEAD <= 0.0 or not _level(ch.pred.floor):
        return need, state.lift_table, state.lift_last
    # (the need joined with nothing: a preference of -1 m, below every need, exactly;
    # np.full's array without its Python)
    nothing = np.empty(need.shape)
    nothing.fill(-1.0)
    coming = need if LAND_AHEAD <= 0.0 else np.where(swinging, need, _landing_need(ch, lowest))
    ahead, table, last = lookahead(coming, nothing, ch.pred.cycle.phase,
                                   ch.pred.time, state.lift_table, state.lift_last,
                                   state.last_time, _lift_ahead_time(ch), AHEAD_SOFTNESS, 1e-9,
                                   LIFT_AHEAD, steps=ch.steps, bins=LIFT_BINS)
    return np.where(swinging, -ahead, 0.0), table, last


def _toes_up(ch: Chunk, need: FloatArray, swinging: BoolArray, rel: Release,
             level: FloatArray) -> tuple[FloatArray, FloatArray]:
    """How far (F, ..., 2) a swinging foot's toes are lifted (turned up about its heel): the
    toes' ``need`` (their :func:`_clearance`) followed at once where it rises and let go of
    through a filter (TOES_UP_TIME) where it falls, so that the turn ends with the foot's
    rate, not in a frame; late in the swing the lift fades out by the planned landing
    (TOES_UP_FADE), the need with it (TOES_UP_NEED_FADE: the whole foot's clearance lift
    takes it over; under constraint 4 the held part, and of the need what a coach foot
    coming in toes down does not need to lie level, ``level`` its heel's height less its
    toes' extremity's, F, ..., 2: TOES_UP_LEVEL_BAND). Returns it
    with the filter's carry (the filter runs on the negated need, whose value never exceeds
    its input; it rests on it where the foot does not swing, TOES_UP_AT_REST). Not on a
    height field: there the need changes with the ground the toes pass over (a bump's crest),
    not with the coach's swing alone, and a lift held beyond a crest turned the foot up by
    5 cm at VR 2.5 on the bumpy ramp (its toes' second difference 6.7 times its coach's)."""
    if not _level(ch.pred.floor):
        return need, ch.state.toes_up
    held, carry = lowpass(-need, ch.pred.time, ch.state.toes_up, ch.state.last_time,
                          _toes_up_time(ch), below=TOES_UP_SOFTNESS, steps=ch.steps,
                          restart=~swinging if TOES_UP_AT_REST else None)
    # (the fade and the lift after the filter compiled,
    # :func:`freewalk.walking.targets_kernel.toes_lift_rows`: the NumPy expressions'
    # operations in their order, the same bits)
    import freewalk.walking.targets_kernel as targets_kernel  # numba loads on first use

    mode = _toes_mode(ch)
    shape = broadcast_shape(need.shape, held.shape, rel.part.shape, level.shape,
                            swinging.shape)
    need_r, held_r, part_r, level_r = contiguous_rows(shape, (-1,), need, held, rel.part,
                                                      level)
    swinging_r, = contiguous_rows(shape, (-1,), swinging)
    out = np.empty(shape)
    targets_kernel.toes_lift_rows(need_r, held_r, part_r, level_r, swinging_r, mode,
                                  _TOES_LIFT_CONSTS(), out.reshape(-1))
    return out, carry


def _toes_mode(ch: Chunk) -> int:
    """The toes' lift's form after its filter
    (:func:`freewalk.walking.targets_kernel.toes_lift_rows`' ``mode``)."""
    if TOES_UP_NEED_FADE and not ch.variant.flat:
        return 0  # (the need faded)
    if TOES_UP_LEVEL_BAND > 0.0 and ch.variant.flat:
        # (constraint 4 lays a landed foot flat: a coach foot coming in toes down keeps of
        # the need only what levels it, its heel's height over its toes', by the landing)
        return 1
    return 2  # (the need, or the held value faded)


_TOES_LIFT_CONSTS = _Constants(lambda: (TOES_UP_FADE, 1.0 - TOES_UP_FADE, TOES_UP_LEVEL_BAND))
"""The constants of :func:`freewalk.walking.targets_kernel.toes_lift_rows`."""


_PELVIS_ROWS_CONSTS = _Constants(lambda: (
    REACH, REACH_ROUNDING, MIN_RISE, PREFER_HIGH_SOFTNESS, -PREFER, DZ_LIMIT * LEG_FRACTION,
    DZ_TIME, DZ_SOFTNESS, DZ_PREFER_SOFTNESS, DZ_AHEAD_TIME, DZ_AHEAD_SOFTNESS, DZ_AHEAD,
    DZ_RISE_TIME, DZ_RISE_SOFTNESS, DZ_SMOOTH_TIME, DZ_SMOOTH_MARGIN, DZ_SMOOTH_LAG,
    DZ_SMOOTH_ROUNDING, DZ_SMOOTH_EASE))
"""The constants of :func:`freewalk.walking.pelvis_kernel.need_ahead_rows` and
``offset_rows``, in this order."""


def _pelvis(ch: Chunk, tg: Targets) -> tuple[FloatArray, FloatArray, FloatArray,
                                               tuple[FloatArray, FloatArray], FloatArray,
                                               FloatArray]:
    """The pelvis offset (F, ...): lowered by what the legs need to reach their ankles'
    targets, and otherwise raised or lowered with the feet, so that the legs keep their
    coach's bend: a preference, followed through a critically damped low-pass filter
    (DZ_TIME: it never shakes the upper body); it rises through a filter (DZ_RISE_TIME;
    DZ_RISE_TIME_MID at the slow and middle speeds, :func:`_rise_time`),
    never above what the legs allow (released by a leg that takes off, it rises over
    DZ_RISE_TIME), saturated within DZ_LIMIT of the leg's share of the height.

    The legs' need (per leg): how far the pelvis must come down for the leg to reach its
    ankle's target (at most REACH of its full length, or its coach's hip-ankle distance where
    longer, rounded over REACH_ROUNDING; its hip at least MIN_RISE of that above the target;
    the leg may be as straight as its coach's: a coach walking on nearly straight knees keeps
    them), the two legs' joined by a rounded maximum (DZ_SOFTNESS). The preference's input:
    -PREFER times the mean of the ankles' vertical moves (on a height field the higher of
    the two, PREFER_HIGH_SOFTNESS, less the clearance's lift: PREFER_UNCLEARED), joined with
    the legs' need (DZ_PREFER_SOFTNESS). The walk motor's cycle repeats, so the legs' need of
    the coming DZ_AHEAD seconds is read from the cycle before
    (:func:`~freewalk.walking.smooth.lookahead`, carried in the state: causal, the same
    stepped frame by frame), and the pelvis comes down ahead of it, as a filter run
    backwards from it would (session 9; not on a height field).

    Last (where the look-ahead is on and DZ_SMOOTH_TIME > 0), the offset goes through a
    critically damped low-pass both ways (DZ_SMOOTH_TIME; DZ_SMOOTH_TIME_SLOW in the slowest
    walks, :func:`_smooth_rows`), kept below the smaller of dz +
    DZ_SMOOTH_LAG and what the legs allow at the frame (their need joined with the
    preference, before the look-ahead) less DZ_SMOOTH_MARGIN (DZ_SMOOTH_MARGIN_SLOW), by
    tail-less rounded minimums
    (DZ_SMOOTH_ROUNDING): the rise filter and the look-ahead each follow one direction at
    once, so the offset carries the legs' need's sharp turns; this smooths them where the
    legs leave room, and a pelvis that must come down still does, within DZ_SMOOTH_LAG. It
    comes in over the walk's first DZ_SMOOTH_EASE seconds (a smootherstep from the offset
    itself, from the time carried in ``SupportState.dz_smooth_since``): the filter starts at
    rest.

    Returns the offset with the three filters' carried states (the smoothing's with its
    start), the look-ahead's table and last frame. Compiled (session 18) in two calls about
    NumPy's ``tanh`` of the saturations: :func:`freewalk.walking.pelvis_kernel.
    need_ahead_rows` and ``offset_rows``, the NumPy expressions' operations in their order
    (the same bits)."""
    import freewalk.walking.pelvis_kernel as pelvis_kernel  # numba loads on first use

    state, shape = ch.state, ch.contact.shape
    frames, batch = shape[0], shape[1:-1]
    walkers = math.prod(batch)
    # (the kernels' rows (F, B, 2): a Walker's and a Crowd's arrays are so already, one batch
    # axis, without a reshape's call; :data:`_F64` compared by identity)
    feet = (frames, walkers, 2)
    hip, ankle, ankle_t = contiguous_rows((*shape, 3), (*feet, 3), ch.hip, ch.ankle,
                                          tg.ankles, dtype=_F64)
    full, raised, phase = contiguous_rows(shape, feet, ch.full, tg.raised,
                                          ch.pred.cycle.phase, dtype=_F64)
    heights, = contiguous_rows(shape[:-1], feet[:2], ch.pred.heights, dtype=_F64)
    filt, last_in, rise_in, smooth_in = contiguous_rows(
        (*batch, 2), (walkers, 2), state.dz_filter, state.need_last, state.dz_rise,
        state.dz_smooth, dtype=_F64)
    table_in, = contiguous_rows((*batch, LOOKAHEAD_BINS), (walkers, LOOKAHEAD_BINS),
                                state.need_table, dtype=_F64)
    (t,) = contiguous_rows((frames,), (frames,), ch.pred.time, dtype=_F64)
    uneven = ch.variant.uneven
    ahead = DZ_AHEAD > 0.0 and not uneven
    smooth = DZ_SMOOTH_TIME > 0.0 and ahead
    consts = _PELVIS_ROWS_CONSTS()
    dt = ch.steps
    arg = np.empty((2, frames * walkers))  # (the saturations' arguments, then tangents)
    keep = np.empty((3, frames * walkers))  # (soft, now, limit: from one pass to the next)
    carry = np.empty((4, *batch, 2))
    table = np.empty((*batch, LOOKAHEAD_BINS))
    dz = np.empty(shape[:-1])
    since = np.array(state.dz_smooth_since, dtype=_F64)
    one = len(batch) == 1
    carry_r = carry if one else carry.reshape(4, walkers, 2)
    pelvis_kernel.need_ahead_rows(hip, ankle, ankle_t, full, raised, heights, phase, dt,
                                  filt, last_in, rise_in, smooth_in, table_in, consts, uneven,
                                  PREFER_UNCLEARED and uneven, ahead, keep, arg, carry_r,
                                  table if one else table.reshape(walkers, LOOKAHEAD_BINS))
    rise_time, = contiguous_rows(shape[:-1], (frames, walkers), _rise_time(ch), dtype=_F64)
    smooth_time, margin = contiguous_rows(shape[:-1], (frames, walkers), *_smooth_rows(ch),
                                          dtype=_F64)
    pelvis_kernel.offset_rows(keep, np.tanh(arg, out=arg), t, dt,
                              since if since.ndim == 1 else since.reshape(-1), consts,
                              rise_time, smooth_time, margin, smooth, carry_r,
                              dz if one else dz.reshape(frames, walkers))
    looked = (table, carry[1]) if ahead else (state.need_table, state.need_last)
    rise = carry[2] if DZ_RISE_TIME > 0.0 else state.dz_rise
    smoothed = (carry[3], since) if smooth else (state.dz_smooth, state.dz_smooth_since)
    return dz, carry[0], rise, smoothed, looked[0], looked[1]


def _rise_time(ch: Chunk) -> FloatArray:
    """The time constant (F, ...) seconds of the pelvis offset's rise filter
    (:func:`_pelvis`): DZ_RISE_TIME, towards DZ_RISE_TIME_MID by the gate of the walk's cycle
    frequency over DZ_RISE_MID_FC (:func:`_fc_band`; exactly DZ_RISE_TIME outside it, and on
    a height field: there the pelvis lower a little longer took the bumpy ramp at VR 1.8 to
    5.03 deg from its coach, over issue 4's 5); above DZ_RISE_FAST_FC, towards
    DZ_RISE_TIME_FAST by the share of the cycle frequency times a foot's push-off
    (:func:`_push_off_share`, session 25)."""
    stance = np.asarray(ch.pred.stance, dtype=np.float64)
    if ch.variant.uneven:
        return np.full(stance.shape, DZ_RISE_TIME)
    gate = _fc_band(stance, DZ_RISE_MID_FC)
    tau = np.asarray(DZ_RISE_TIME + (DZ_RISE_TIME_MID - DZ_RISE_TIME) * gate)
    if stance.size == 1:  # (one walker's frame: floats, the same operations)
        fast_one = _fast_share(stance.item(), DZ_RISE_FAST_FC)
        if fast_one == 0.0:
            return tau  # (a walk below DZ_RISE_FAST_FC keeps its bits)
        left, right = np.asarray(ch.pred.cycle.phase, dtype=np.float64).reshape(-1).tolist()
        share = max(_push_off_of(left), _push_off_of(right))
        return np.asarray(tau + (DZ_RISE_TIME_FAST - tau) * (fast_one * share))
    # (a crowd: only its walkers faster than DZ_RISE_FAST_FC[0] are read, the others keep
    # their bits: fc > lo where Ds% < Ds% at rest less its loss per Hz times lo, 3.3)
    on = np.flatnonzero(stance.reshape(-1)
                        < _STANCE_AT_REST - _STANCE_PER_FC * DZ_RISE_FAST_FC[0])
    if on.size == 0:
        return tau
    fast = _fast_share(stance.reshape(-1)[on], DZ_RISE_FAST_FC)
    phase = np.asarray(ch.pred.cycle.phase, dtype=np.float64).reshape(-1, 2)[on]
    out = np.array(np.broadcast_to(tau, stance.shape), dtype=np.float64).reshape(-1)
    t = out[on]
    out[on] = t + (DZ_RISE_TIME_FAST - t) * (fast * _push_off_share(phase))
    return out.reshape(stance.shape)


def _push_off_share(phase: FloatArray) -> FloatArray:
    """(...) how far a foot is in its push-off, DZ_RISE_FAST_PHASE of its own cycle's
    ``phase`` (..., 2) (t%, 3.3): the larger of the two feet's bands (they are half a cycle
    apart, so at most one is in its band; each a smootherstep in and out, so the share is
    smooth in time with the phase, carried by the walk motor, 3.3; no state of its own)."""
    lo_in, hi_in, lo_out, hi_out = DZ_RISE_FAST_PHASE
    band = (smootherstep(clip((phase - lo_in) / (hi_in - lo_in), 0.0, 1.0))
            * (1.0 - smootherstep(clip((phase - lo_out) / (hi_out - lo_out), 0.0, 1.0))))
    return np.asarray(band.max(axis=-1))


def _push_off_of(phase: float) -> float:
    """:func:`_push_off_share`'s band of one foot's phase, as a float (the same operations)."""
    lo_in, hi_in, lo_out, hi_out = DZ_RISE_FAST_PHASE
    if not lo_in < phase < hi_out:
        return 0.0
    rise = smootherstep_of(min(max((phase - lo_in) / (hi_in - lo_in), 0.0), 1.0))
    return rise * (1.0 - smootherstep_of(min(max((phase - lo_out) / (hi_out - lo_out), 0.0),
                                                1.0)))


def _smooth_rows(ch: Chunk) -> tuple[FloatArray, FloatArray]:
    """The pelvis offset's smoothing (:func:`_pelvis`) per frame and walker (F, ...): its time
    constant, DZ_SMOOTH_TIME towards DZ_SMOOTH_TIME_SLOW, and its margin below what the legs
    allow, DZ_SMOOTH_MARGIN towards DZ_SMOOTH_MARGIN_SLOW, by the gate of the walk's cycle
    frequency over DZ_SMOOTH_SLOW_FC (:func:`_band_of`; exactly DZ_SMOOTH_TIME and
    DZ_SMOOTH_MARGIN from its upper edge; constraint 4 keeps DZ_SMOOTH_MARGIN)."""
    stance = np.asarray(ch.pred.stance, dtype=np.float64)
    margin = DZ_SMOOTH_MARGIN if ch.variant.flat else DZ_SMOOTH_MARGIN_SLOW
    if stance.size == 1:  # (one walker's step: the float form, the same operations, filled in)
        one = stance.item()
        return (np.full(stance.shape, _band_of(one, DZ_SMOOTH_TIME, DZ_SMOOTH_TIME_SLOW,
                                               DZ_SMOOTH_SLOW_FC)),
                np.full(stance.shape, _band_of(one, DZ_SMOOTH_MARGIN, margin, DZ_SMOOTH_SLOW_FC)))
    return (np.asarray(_band_of(stance, DZ_SMOOTH_TIME, DZ_SMOOTH_TIME_SLOW, DZ_SMOOTH_SLOW_FC)),
            np.asarray(_band_of(stance, DZ_SMOOTH_MARGIN, margin, DZ_SMOOTH_SLOW_FC)))


def _swing_lift(ch: Chunk, tg: Targets, rel: Release, dz: FloatArray,
                pitch: FloatArray | None = None) -> tuple[FloatArray, FloatArray]:
    """A swinging foot follows the pelvis offset in mid-swing (its leg keeps its coach's
    bend), not at take-off or landing, and never below the floor; a foot that lands so
    lifted comes down onto its anchor over LAND_EASE (held in place): the lift of its last
    frame in the swing, fading. Moves the targets; returns the swing's lift and the lift
    carried into the contact. (On an uneven floor the swing's lift is less what the
    clearance already lifted the foot by: a foot lifted over a bump does not rise again with
    the pelvis, the pelvis rises to spare its leg. Lowered with the pelvis, a swinging foot
    still clears the floor: :func:`_swing_clearance`, its smooth maximum widened by the push
    where the foot last struck steep: ``pitch`` (F, ..., 2), the coach's at each foot's last
    strike, :data:`CLEAR_PUSH_SOFTNESS`; None: not widened. Under constraint 4 :func:`plan` passes
    the offset :func:`_flat_swing_follow` gives: around VR 1.0-1.4 a swinging foot follows little
    of a lowered pelvis.)

    Compiled: :func:`freewalk.walking.swing_lift_kernel.swing_lift_rows`, one call (session
    17's passes ``lift_rows``, ``floor_arg_rows`` and ``floor_rows``, with the clearance's
    exponentials and logarithm and the floor's softplus ``logaddexp`` taken between them, as
    NumPy took them: the same bits, session 18)."""
    import freewalk.walking.swing_lift_kernel as swing_lift_kernel  # numba loads on first use

    contact, pts = ch.contact, tg.points
    shape = contact.shape
    rows, n = math.prod(shape), pts.shape[-2]
    full = (*shape, n)
    own = type(pts) is np.ndarray and pts.dtype is _F64 and pts.flags.c_contiguous \
        and pts.flags.writeable
    p_r = (pts if own else np.ascontiguousarray(pts, dtype=_F64)).reshape(rows, n, 3)
    on, free = contiguous_rows(shape, (-1,), contact, tg.free, dtype=_BOOL)
    # (``raised`` read only where ``uneven``)
    phase, part, since, clear, raised = contiguous_rows(
        shape, (-1,), rel.phase, rel.part, ch.sup.since, tg.clear, tg.raised, dtype=_F64)
    carried, = contiguous_rows(shape[1:], (-1,), ch.state.swing_lift, dtype=_F64)
    dz_r, = contiguous_rows(shape[:-1], (shape[0], -1), dz, dtype=_F64)
    g_r, = contiguous_rows(full, (rows, n), tg.ground, dtype=_F64)
    lifts = np.empty((2, *shape))  # (the swing's and the landed lift: one call)
    swing_lift_kernel.swing_lift_rows(
        on, phase, part, dz_r, raised, carried, since, free, g_r, clear,
        _strike_rows(shape, pitch), ch.variant.uneven, ch.variant.phases,
        _SWING_LIFT_CONSTS(), _FLOOR_CONSTS(), p_r, lifts[0].reshape(-1), lifts[1].reshape(-1))
    if not own:
        pts[...] = p_r.reshape(pts.shape)
    return lifts[0], lifts[1]


def _landed_pitch(ch: Chunk, pv: Pivot) -> FloatArray:
    """(F, ..., 2) the coach's pitch at each foot's last landing (:func:`_swing_lift`'s
    :data:`CLEAR_PUSH_PITCH`): the pivot's strike pitch (constraint 4's pivot has zeros there:
    read again from its coach), 0 where the foot's current (or last) contact is the one it
    stood in as the walk began (at its time 0: no landing; its pitch there, in the push-off,
    is not how the walk strikes)."""
    pitch = _strike_pitch(ch, _coach_pitch(ch, pv)) if ch.variant.flat or pv.strike is None \
        else pv.strike
    time = np.asarray(ch.pred.time, dtype=np.float64)
    began = time.reshape(time.shape + (1,) * (ch.contact.ndim - time.ndim)) - ch.sup.since
    return np.asarray(np.where(began > 0.0, pitch, 0.0))


def _strike_rows(shape: tuple[int, ...], pitch: FloatArray | None) -> FloatArray:
    """(R,) rows of ``shape`` (F, ..., 2) of the strike's ``pitch`` (F, ..., 2), zeros where
    None (:func:`_swing_lift`'s clearance not widened)."""
    if pitch is None:
        return np.zeros(math.prod(shape))
    rows, = contiguous_rows(shape, (-1,), pitch, dtype=_F64)
    return rows


LAND_MATCH = True
"""A landed foot starts its descent where its swing left it (session 21; :func:`_landing_match`):
the swing's last frame holds the foot's lowest point at the clearance's softplus of the
pelvis's follow (a lowered pelvis pushes the foot into its clearance: 0.55 mm above
SWING_LIFT at VR 0.3), the landing's descent at its own smooth maximum (0.28 mm above it):
the foot stepped down 0.28 mm in its strike's frame, after rising 0.3-0.4 mm a frame over its
coach's into it. The contact's lift at the strike is the swing's last lowest height less the
landed foot's, eased out over LAND_EASE (before: the follow, where positive). Gated by cycle
frequency (LAND_MATCH_FC: VR 1.0 and faster shook more with it) and by the strike's pitch (a
flat or toes-first strike keeps the follow). Not on a height field, at constraint 4, or in
a mandatory support range."""
LAND_MATCH_FC = (0.65, 0.75)
"""Hz: :data:`LAND_MATCH` whole below the first, blended out by the second (a smootherstep)."""
LAND_MATCH_RAISED: tuple[float, float] | None = (0.02, 0.03)
"""Metres: :data:`LAND_MATCH` at any speed where the foot swings or lands riding a raised
pelvis, its follow's lift (the swing's, in a contact the one it landed with) above the first,
whole from the second (a smootherstep; the larger of this share and the speed's; session 22,
None: none). Sneaking on circle:2 at VR 1.8-2.5 lands its foot 30 mm over its coach's: the
swing's read-ahead (LAND_AHEAD_SPAN) lifted it a little more in its last frames than the
follow the landing carries, and the foot stepped down 0.6-0.8 mm in its landing frame."""


LAND_MATCH_STEEP: tuple[float, float] | None = (0.2, 0.4)
"""Radians: :data:`LAND_MATCH` whole, the strike's own lift included, for a foot struck toes
first steeper than the second (a smootherstep of the strike's pitch below minus the first; the
larger of this share and the others; None: none), at the fast walks
(:data:`LAND_MATCH_STEEP_FC`); session 24. Only limp_left's right foot strikes so (0.57-0.89
rad on its extremity; tired's toes-first strikes at VR 0.3 are 0.03 rad). Its swing, read
ahead of the landed extremity's hold (:data:`LAND_AHEAD_LOWEST`), comes in 10-20 mm over the
floor; landing at the descent's 6 mm, it stepped down 2.4 mm beyond its coach and popped 2.5x
its coach (VR 2.5 on a line)."""
LAND_MATCH_STEEP_FC = (1.3, 1.45)
"""Hz: :data:`LAND_MATCH_STEEP` from 0 at the first to whole by the second (a smootherstep,
VR 1.8 to 2.5): at VR 1.8 the read-ahead's lift is small, and the landing matched to the swing
shook more (limp_left on circle:2, jitter 1.196 -> 1.288 x coach)."""


LAND_MATCH_STEEP_FROM = 0.5
"""Seconds of the walk's clock before :data:`LAND_MATCH_STEEP` applies: a walk's first contact
is laid where it begins, at its start's pitch, and the swing out of it carried that pitch
(tired's stepped walker at VR 2.5 starts on its right toes, 0.61 rad; its first swing carried
the match, and its heel strike at 0.43 s then stepped down 1.0 mm beyond its coach's)."""


def _steep_share(ch: Chunk, pitch: FloatArray) -> FloatArray | None:
    """:data:`LAND_MATCH_STEEP`'s share (F, ..., 2) of each foot by the strike's ``pitch``
    (..., 2) and the walk's cycle frequency (:func:`_slow_band`), from LAND_MATCH_STEEP_FROM
    of the walk's clock; None where no foot is struck so steeply or the walk is slower (the
    other shares stand, the same bits)."""
    if LAND_MATCH_STEEP is None:
        return None
    lo, hi = LAND_MATCH_STEEP
    if not _COUNT_NONZERO(np.asarray(pitch) < -lo):
        return None
    time = np.asarray(ch.pred.time)
    if not _COUNT_NONZERO(time >= LAND_MATCH_STEEP_FROM):
        return None
    fast = _slow_band(ch, 1.0, 0.0, LAND_MATCH_STEEP_FC)
    if not _COUNT_NONZERO(fast):
        return None
    late = (time >= LAND_MATCH_STEEP_FROM).reshape(
        time.shape + (1,) * (ch.contact.ndim - time.ndim))
    return np.asarray(late * fast
                      * smootherstep(clip((-np.asarray(pitch) - lo) / (hi - lo), 0.0, 1.0)))


def _landing_match(ch: Chunk, tg: Targets, lifts: tuple[FloatArray, FloatArray], dz: FloatArray,
                   strike: tuple[FloatArray, BoolArray]) -> FloatArray | None:
    """:data:`LAND_MATCH`'s lift of the landed feet's targets (in place), after
    :func:`_swing_lift`'s ``lifts`` (the swing's follow s and the landed lift; ``strike``: the
    strike's pitch, :func:`_stance_offset`'s, and the feet that swung, the pivot's), in a share g
    (F, ..., 2) of the walk by its cycle frequency (1 below LAND_MATCH_FC[0] Hz,
    :func:`_slow_band`; None where g is 0 throughout: the kernel's lifts stand). Returns the
    lift carried (F, ..., 2), the swing's and the landed one alike: where the foot swings, the
    follow's positive part m = max(s, 0) moved by g towards the foot's lowest height over the
    floor (a contact read only m before: the same where g is 0); in a contact, its lift: at
    its strike, that carried value less g of the landed foot's lowest height then (before this
    lift), times p, a smootherstep of the strike's pitch ``strike`` over STRETCH_HEEL_PITCH
    (a foot struck flat or toes first, tired's, whose lowest point is not its pivot, keeps the
    follow, read as the pelvis offset ``dz``'s positive part then); eased out over LAND_EASE
    as before."""
    swing_lift, landed_lift = lifts
    pitch, swung = strike
    c, since, pts = ch.contact, ch.sup.since, tg.points
    g = _raised_share(c, swing_lift, landed_lift, _slow_band(ch, 0.0, 1.0, LAND_MATCH_FC))
    steep = _steep_share(ch, pitch)
    if steep is not None:
        g = np.asarray(np.maximum(g, steep))
    if not _COUNT_NONZERO(g):  # (a faster walk: the kernel's lifts, the same motion)
        return None
    low = np.min(pts[..., 2] - tg.ground, axis=-1)
    ease = 1.0 - smootherstep(clip(since / LAND_EASE, 0.0, 1.0))
    old = np.maximum(landed_lift, 0.0) * ease  # (the kernel's lift of a contact)
    m = np.maximum(swing_lift, 0.0)
    carry = m + g * (low - m)
    carried = np.broadcast_to(np.asarray(ch.state.swing_lift, dtype=np.float64), c.shape[1:])
    was_on = np.broadcast_to(ch.state.contact, c.shape[1:])
    if c.shape[0] == 1:
        # (one frame, a crowd's step: the strike's value of the feet that strike only, the
        # carried one elsewhere; :func:`_at_strike`'s result, each value its own)
        new = c[0] & ~was_on
        struck = new & swung[0]
        value = np.where(new, 0.0, carried)
        if _COUNT_NONZERO(struck):
            g_s, low_s, old_s, pitch_s, raised_s = (
                np.broadcast_to(a, c.shape)[0][struck] for a in (
                    g, low, old, pitch, np.maximum(dz, 0.0)[..., None]))
            value[struck] = _struck_lift(
                carried[struck], g_s, low_s, old_s, pitch_s, raised_s,
                None if steep is None else np.broadcast_to(steep, c.shape)[0][struck])
        lift = np.where(c & swung, value[None], 0.0)
    else:
        before = np.concatenate((carried[None], carry[:-1]), axis=0)
        struck = c & ~np.concatenate((was_on[None], c[:-1])) & swung
        at = np.where(struck, _struck_lift(before, g, low, old, pitch,
                                           np.maximum(dz, 0.0)[..., None], steep), 0.0)
        # (the strike's value carried through its contact: a first contact, not swung to, is
        # masked next)
        lift = np.where(c & swung, _at_strike(ch, at, carried), 0.0)
    pts[..., 2] += np.where(c, lift * ease - old, 0.0)[..., None]
    return np.asarray(np.where(c, lift, carry))


def _raised_share(contact: BoolArray, swing_lift: FloatArray, landed_lift: FloatArray,
                  g: FloatArray) -> FloatArray:
    """:func:`_landing_match`'s share ``g`` (F, ..., 2) joined by the larger with
    :data:`LAND_MATCH_RAISED`'s: a smootherstep of the follow's lift a foot rides (the swing's
    out of ``contact``, the landed one in it) over the band; ``g`` itself where None."""
    if LAND_MATCH_RAISED is None:
        return g
    lo, hi = LAND_MATCH_RAISED
    lifted = np.where(contact, landed_lift, swing_lift)
    if not _COUNT_NONZERO(lifted > lo):  # (no foot rides that high: ``g``, no passes)
        return g
    return np.asarray(np.maximum(g, smootherstep(clip((lifted - lo) / (hi - lo), 0.0, 1.0))))


def _struck_lift(before: FloatArray, g: FloatArray, low: FloatArray, old: FloatArray,
                 pitch: FloatArray, raised: FloatArray, steep: FloatArray | None = None
                 ) -> FloatArray:
    """:func:`_landing_match`'s lift at a strike: the value carried ``before`` less ``g`` of
    the landed foot's lowest height ``low`` (before the kernel's lift ``old``), moved by
    ``g`` times one less a smootherstep of the strike's ``pitch`` over STRETCH_HEEL_PITCH
    (times one less ``steep``, :func:`_steep_share`, where given: a steep toes-first strike
    matches whole) towards the pelvis offset's positive part ``raised`` (the arrays broadcast
    together)."""
    full = before - g * (low - old)
    keep = g * (1.0 - smootherstep(clip(pitch / STRETCH_HEEL_PITCH, 0.0, 1.0)))
    if steep is not None:
        keep = keep * (1.0 - steep)
    return np.asarray(full + keep * (raised - full))


def _flat_swing_follow(ch: Chunk, dz: FloatArray) -> FloatArray:
    """Constraint 4: the pelvis offset (F, ...) a swinging foot follows (:func:`plan` gives it
    to :func:`_swing_lift`): ``dz`` less FLAT_SWING_LOW of its negative part, times the walk's
    gate by cycle frequency (FLAT_SWING_LOW_FC, read from Ds% as :func:`_slow_band` reads it:
    0 outside its ends, so there the offset as it is). A raised pelvis is followed as before (a
    foot that lands so lifted comes down over LAND_EASE); a lowered one mostly not: the foot
    stays near its own target, whose clearance it would meet at the swing's end."""
    if FLAT_SWING_LOW <= 0.0:
        return dz
    stance = np.asarray(ch.pred.stance, dtype=np.float64)
    gate: float | FloatArray = (_flat_swing_gate(float(stance.reshape(-1)[0]))
                                if stance.size == 1 else _flat_swing_gate(stance))
    if not np.any(gate):
        # (``dz`` less FLAT_SWING_LOW times +0 times its negative part, np.minimum(dz, 0):
        # less -0 where dz < 0, less +0 elsewhere (np.minimum(-0, 0) is +0): dz's own bits)
        return dz
    return np.asarray(dz - FLAT_SWING_LOW * gate * np.minimum(dz, 0.0))


def _flat_swing_gate(stance: _Real) -> _Real:
    """:func:`_flat_swing_follow`'s gate by cycle frequency at the support's share
    ``stance``: 0 below FLAT_SWING_LOW_FC[0] Hz, rising to 1 by [1], 1 to [2], falling to 0
    by [3] (never -0: both bands are at least +0)."""
    return _fc_band(stance, FLAT_SWING_LOW_FC)


def _fc_band(stance: _Real, fcs: tuple[float, float, float, float]) -> _Real:
    """A band of cycle frequency at the support's share ``stance``: 0 below ``fcs[0]`` Hz,
    rising by a smootherstep to 1 by [1], 1 to [2], falling to 0 by [3] (never -0: both
    edges are at least +0)."""
    lo_in, hi_in, lo_out, hi_out = fcs
    return (_band_of(stance, 1.0, 0.0, (lo_in, hi_in))
            * _band_of(stance, 0.0, 1.0, (lo_out, hi_out)))


_SWING_LIFT_CONSTS = _Constants(lambda: (FOLLOW_SPAN, LAND_EASE, CLEAR_SOFTNESS,
                                          CLEAR_PUSH_SOFTNESS, *CLEAR_PUSH_PITCH))
"""The constants of :func:`freewalk.walking.swing_lift_kernel.lift_rows`."""
_FLOOR_CONSTS = _Constants(lambda: (CLEAR_SOFTNESS, HOVER_SOFTNESS, FLOOR_SOFTNESS))
"""The constants of :func:`freewalk.walking.swing_lift_kernel.floor_arg_rows` and
``floor_rows``."""


@dataclass(frozen=True)
class Plan:
    """The planned correction of a chunk: the targets, the pelvis offset, and what is
    carried to the next chunk."""

    targets: Targets
    weights: FloatArray
    """(F, ..., 2, 3, 1) the pivot's shares (the pivot counts most in the solve)."""
    dz: FloatArray
    """(F, ...) the pelvis offset, metres."""
    state: SupportState


def plan(ch: Chunk) -> Plan:
    """The correction as a plan, continuous in time by construction (4.3, 5.2).

    Each foot's target is its coach foot moved rigidly. On the floor, the move keeps the
    point the foot pivots about on its anchor (:func:`_pivot`) and turns the foot to its
    anchored heading and the sole's slope (:func:`_stance_offset`); in the swing, the move
    made at take-off fades out over the swing (:func:`_swing_offset`). Every target point
    stays above the floor by a smooth maximum (:func:`_targets`). The pelvis offset is
    planned from the targets (:func:`_pelvis`), not left free per frame. The constraints are
    variants of these targets (:class:`Variant`)."""
    pv, glide = _landing_glide(ch, _pivot(ch))
    off_s, stretch_hold, slap, strike, flat, landing = _stance_offset(ch, pv)
    off_s = _toes_roll(ch, off_s)
    rel = _release(ch, off_s)
    off = np.where(ch.contact[..., None], off_s, _swing_offset(ch, rel))
    tg = _targets(ch, off, rel, _land_lowest(ch, pv))
    dz, dz_filter, dz_rise, (dz_smooth, since), need_table, need_last = _pelvis(ch, tg)
    v = ch.variant
    swing_lift, landed_lift = _swing_lift(ch, tg, rel,
                                          _flat_swing_follow(ch, dz) if v.flat else dz,
                                          _landed_pitch(ch, pv))
    if LAND_MATCH and not (v.uneven or v.phases or v.flat):
        matched = _landing_match(ch, tg, (swing_lift, landed_lift), dz, (strike, pv.swung))
        if matched is not None:
            swing_lift = landed_lift = matched
    c, phase = ch.contact, ch.pred.cycle.phase
    state = evolve(ch.state, swing_lift=np.where(c[-1], landed_lift[-1], swing_lift[-1]),
                    dz_filter=dz_filter, dz_rise=dz_rise, dz_smooth=dz_smooth,
                    dz_smooth_since=since, need_table=need_table,
                    toes_up=tg.toes_carry, stretch_hold=stretch_hold, slap=slap,
                    lift_table=tg.lift_table, lift_last=tg.lift_last, need_last=need_last,
                    strike_pitch=strike.astype(np.float32), flat_filter=flat, landing_turn=landing,
                    last_time=np.asarray(ch.pred.time[-1], dtype=float), swung=pv.swung[-1],
                    land_low=pv.low.astype(np.float32), glide=glide,
                    last_offset=off_s[-1], last_phase=phase[-1],
                    release_offset=rel.offset[-1], release_rate=rel.rate[-1],
                    release_phase=rel.phase[-1])
    return built(Plan, targets=tg, weights=pv.weights, dz=dz, state=state)
