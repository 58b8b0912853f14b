"""Level 1 of the model, the *walk motor* (paper sections 3.2, 3.3 and 4.1, Fig. 5).

From the relative velocity VR (leg lengths Tj per second) the motor derives the global
characteristics of the gait: the relative cycle length LcR, the relative cycle width lcR, the
foot opening angle Op, the cycle duration Dc (or frequency fc = 1/Dc), and the support,
balance and double-support durations Ds, Db, Dds.

Entry points and their priorities (4.1):

* :func:`free_gait` -- VR alone: it determines LcR and Dc (free walking).
* :func:`gait_from_lcr` -- LcR alone varies: Dc is held, VR is adjusted.
* :func:`gait_from_fc` -- Dc (or fc) alone varies: LcR is held, VR is adjusted.
* :func:`gait_from_lcr_fc` -- LcR and Dc vary together: VR is adjusted.

The last three are not free walking: the paper calls them "a decelerated or accelerated free
gait". freewalk plays them as exactly that: the trajectories are those of the free gait that
has the same cycle length (its velocity ``vr_shape``, by the inverse of the spatial law:
(LcR / 1.346)^2 for the paper's), played at the cycle rate fc, and the gait advances at
VR = LcR * fc. The support fraction Ds/Dc is that of the shape's free gait, so that the
legs' timing, the support states and the pose stay coherent; freezing (fc = 0) therefore
holds the pose exactly.

The cycle frequency is carried rather than the duration so that fc = 0 (Dc infinite) needs no
division by zero anywhere. Every function accepts arrays with any leading batch shape.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import BoolArray, FloatArray, check_height, check_range

LCR_COEF = 1.346
"""LcR = 1.346 sqrt(VR), the normalisation of Inman et al. (3.2): the paper's spatial law."""

LEG_FRACTION = 0.53
"""Tj = 0.53 H, the leg length as a fraction of the body height (3.1)."""

SPINE_FRACTION = 0.58
"""Tc = 0.58 H, the height of the spine origin Oc (3.6)."""

VR_MAX = 3.0
"""Upper limit of the control-point tables (Appendix B, range C)."""

LCR_MAX = LCR_COEF * float(np.sqrt(VR_MAX))
"""The longest cycle whose free gait the paper's tables describe (any table's longest free
cycle is :attr:`MotorLaws.lcr_max`, at most this)."""

FC_MAX = 5.0
"""Highest accepted cycle frequency, Hz (Dc >= 0.2 s)."""


@dataclass(frozen=True)
class MotorLaws:
    """The walk motor's laws of a table: the spatial law of free walking (3.2),
    LcR = c VR^e (the paper: c = 1.346, e = 1/2, so that fc = VR / LcR = VR^(1-e) / c), and
    the temporal law of the support (3.3), Ds = a Dc + b; Db = Dc - Ds and
    Dds = (Ds - Db) / 2 follow, so that Ds + Db = Dc and each of the two double supports lasts
    Dds."""

    ds_slope: float = 0.752
    ds_offset: float = -0.143
    lcr_coef: float = LCR_COEF
    lcr_exponent: float = 0.5

    def stance_fraction(self, fc: FloatArray) -> FloatArray:
        """Ds% = Ds / Dc = a + b fc, written with fc so that fc = 0 is exact."""
        return np.clip(self.ds_slope + self.ds_offset * fc, 0.5, 0.95)

    def lcr(self, vr: ArrayLike) -> FloatArray:
        """LcR of free walking at VR (3.2)."""
        return np.asarray(self.lcr_coef * np.power(np.asarray(vr, np.float64),
                                                   self.lcr_exponent))

    def fc(self, vr: ArrayLike) -> FloatArray:
        """fc = VR / LcR of free walking at VR: VR^(1-e) / c (0 at VR = 0)."""
        return np.asarray(np.power(np.asarray(vr, np.float64), 1.0 - self.lcr_exponent)
                          / self.lcr_coef)

    def vr_of(self, lcr: ArrayLike) -> FloatArray:
        """The VR whose free gait has cycle length LcR (the inverse of :meth:`lcr`)."""
        return np.asarray(np.power(np.asarray(lcr, np.float64) / self.lcr_coef,
                                   1.0 / self.lcr_exponent))

    @property
    def lcr_max(self) -> float:
        """The longest free cycle the table describes, LcR at VR_MAX."""
        return float(self.lcr(VR_MAX))


PAPER_LAWS = MotorLaws()
"""The paper's laws: LcR = 1.346 sqrt(VR) (3.2); Ds = 0.752 Dc - 0.143, Db = 0.248 Dc + 0.143,
Dds = 0.252 Dc - 0.143 (3.3, Murray et al. 1964)."""


@dataclass(frozen=True)
class Gait:
    """The walk motor's output. Every field has the batch shape of the input.

    Relative quantities are in leg lengths (Tj) and seconds; use :meth:`physical` for metres.
    """

    vr: FloatArray
    """VR, the velocity at which the gait advances, Tj/s."""
    vr_shape: FloatArray
    """The VR of the free gait whose trajectories are played (equal to ``vr`` when free)."""
    lcr: FloatArray
    """LcR, relative cycle (stride) length."""
    fc: FloatArray
    """fc = 1/Dc, cycles per second (0 freezes the motion phase)."""
    stance_fraction: FloatArray
    """Ds% = Ds/Dc, the support part of a leg's cycle."""
    lcr_width: FloatArray
    """lcR = 0.02 VR + 0.05, relative cycle width (step width / Tj)."""
    foot_angle: FloatArray
    """Op = -1.4 VR + 8.5, foot opening angle, degrees (toe-out)."""

    def take(self, index: int | slice) -> Gait:
        """The gait of a part of the batch (an index or a slice of the leading axis)."""
        return Gait(*(np.asarray(getattr(self, f.name))[index] for f in fields(self)))

    @property
    def dc(self) -> FloatArray:
        """Dc, cycle duration, seconds (infinite when frozen)."""
        with np.errstate(divide="ignore"):
            return np.where(self.fc > 0, 1.0 / np.maximum(self.fc, 1e-300), np.inf)

    @property
    def ds(self) -> FloatArray:
        """Ds, support duration of one leg, seconds."""
        return self.stance_fraction * self.dc

    @property
    def db(self) -> FloatArray:
        """Db, balance (swing) duration of one leg, seconds."""
        return (1.0 - self.stance_fraction) * self.dc

    @property
    def dds(self) -> FloatArray:
        """Dds, duration of one of the two double-support phases, seconds."""
        return (self.stance_fraction - 0.5) * self.dc

    def physical(self, height: ArrayLike) -> dict[str, FloatArray]:
        """Speed (m/s), stride (m), cadence (steps/min), step width (m) and leg length Tj (m)
        for a body of height ``height`` metres (Tj = 0.53 H)."""
        tj = LEG_FRACTION * check_height(height)
        return {
            "leg_length_m": tj + 0.0 * self.vr,
            "speed_m_s": self.vr * tj,
            "stride_m": self.lcr * tj,
            "cadence_steps_min": 120.0 * self.fc,
            "step_width_m": self.lcr_width * tj,
        }


def _gait(vr: FloatArray, lcr: FloatArray, fc: FloatArray, laws: MotorLaws) -> Gait:
    vr_shape = laws.vr_of(lcr)
    check_range("VR", vr, 0.0, VR_MAX, unit="Tj/s")
    check_range("VR (free gait of the cycle length)", vr_shape, 0.0, VR_MAX + 1e-9, unit="Tj/s")
    fc_shape = laws.fc(vr_shape)
    return Gait(
        vr=vr,
        vr_shape=vr_shape,
        lcr=lcr,
        fc=fc,
        stance_fraction=laws.stance_fraction(fc_shape),
        lcr_width=0.02 * vr_shape + 0.05,
        foot_angle=-1.4 * vr_shape + 8.5,
    )


def free_gait(vr: ArrayLike, laws: MotorLaws = PAPER_LAWS) -> Gait:
    """Free walking at relative velocity VR (3.2, 3.3): LcR by the table's spatial law (the
    paper's LcR = 1.346 sqrt(VR)), Dc = LcR / VR, so fc = VR / LcR (sqrt(VR) / 1.346 in the
    paper). VR = 0 is standing still (fc = 0)."""
    v = check_range("VR", vr, 0.0, VR_MAX, unit="Tj/s")
    lcr = laws.lcr(v)
    fc = laws.fc(v)
    return _gait(v, lcr, fc, laws)


def check_lcr(lcr: ArrayLike, laws: MotorLaws = PAPER_LAWS) -> FloatArray:
    """LcR within [0, the longest free cycle of the laws] (1.346 sqrt(3) for the paper's)."""
    return check_range("LcR", lcr, 0.0, laws.lcr_max, unit="Tj")


def check_fc(fc: ArrayLike) -> FloatArray:
    """fc within [0, FC_MAX] Hz."""
    return check_range("fc", fc, 0.0, FC_MAX, unit="Hz")


def fc_from_dc(dc: ArrayLike) -> FloatArray:
    """fc = 1 / Dc for Dc in [1/FC_MAX, inf] seconds (Dc = inf freezes)."""
    d = np.asarray(dc, dtype=np.float64)
    if np.isnan(d).any() or (d < 1.0 / FC_MAX).any():
        check_range("Dc", np.where(np.isinf(d), 1.0, d), 1.0 / FC_MAX, np.inf, unit="s")
    with np.errstate(divide="ignore"):
        return np.where(np.isinf(d), 0.0, 1.0 / d)


def gait_from_lcr(lcr: ArrayLike, fc_held: ArrayLike, laws: MotorLaws = PAPER_LAWS) -> Gait:
    """Only LcR varies (4.1): the cycle duration is held, VR = LcR * fc is adjusted."""
    ln, f = np.broadcast_arrays(check_lcr(lcr, laws), check_fc(fc_held))
    return _gait(ln * f, ln, f, laws)


def gait_from_fc(fc: ArrayLike, lcr_held: ArrayLike, laws: MotorLaws = PAPER_LAWS) -> Gait:
    """Only Dc (or fc) varies (4.1): LcR is held, VR = LcR * fc is adjusted. fc = 0 freezes."""
    f, ln = np.broadcast_arrays(check_fc(fc), check_lcr(lcr_held, laws))
    return _gait(ln * f, ln, f, laws)


def gait_from_lcr_fc(lcr: ArrayLike, fc: ArrayLike, laws: MotorLaws = PAPER_LAWS) -> Gait:
    """LcR and Dc vary together (4.1): VR = LcR * fc is adjusted."""
    ln, f = np.broadcast_arrays(check_lcr(lcr, laws), check_fc(fc))
    return _gait(ln * f, ln, f, laws)


LCR_BLEND = 1e-3
"""Leg lengths: below about this LcR the response moves fc linearly rather than as VR / LcR
(see :func:`gait_toward`)."""


def is_free(gait: Gait, laws: MotorLaws = PAPER_LAWS) -> BoolArray:
    """Which walkers of the batch walk a free gait (LcR and fc those of their VR, 3.2)."""
    return np.asarray(np.isclose(gait.lcr, laws.lcr(gait.vr), rtol=1e-6, atol=1e-9)
                      & np.isclose(gait.fc, laws.fc(gait.vr), rtol=1e-6, atol=1e-9))


def gait_toward(gait: Gait, target: Gait, a: float, laws: MotorLaws = PAPER_LAWS,
                by_vr: bool = False) -> Gait:
    """One step of the first-order response from ``gait`` to ``target`` (factor ``a`` in
    [0, 1]: 0 stays, 1 arrives). Every gait on the way is valid and the way is continuous in
    ``a``, whatever the two (valid) ends:

    * with ``by_vr`` (VR drives, the target is free), a walker whose gait is free follows VR
      itself, ``free_gait(VR + a (VR_target - VR))``: it stays free, VR moves monotonically;
    * otherwise VR and LcR each move linearly towards the target and fc = VR / LcR. Along
      the way VR stays between its two ends, LcR too, and fc as well (a ratio of two linear
      functions is monotone), so the gait is valid whenever both ends are. Moving LcR and fc
      linearly instead would not be: their product can overshoot (LcR 2.33 -> 0.1 with
      fc 0.1 -> 5 passes VR = 3.07 at a = 0.5). Where LcR is near 0 (VR = 0, fc undefined
      by the ratio) fc blends with its own linear move, weighted by :data:`LCR_BLEND`, so fc
      is continuous from any start; a last limit fc <= VR_MAX / LcR guards rounding.
    """
    lcr = gait.lcr + a * (target.lcr - gait.lcr)
    vr = gait.vr + a * (target.vr - gait.vr)
    fc_linear = gait.fc + a * (target.fc - gait.fc)
    fc = (vr + LCR_BLEND * fc_linear) / (lcr + LCR_BLEND)
    with np.errstate(divide="ignore"):
        limit = np.where(lcr > 0.0, VR_MAX * (1.0 - 1e-12) / np.maximum(lcr, 1e-300), np.inf)
    moved = gait_from_lcr_fc(np.clip(lcr, 0.0, laws.lcr_max), np.clip(np.minimum(fc, limit), 0.0,
                                                                   FC_MAX), laws)
    if not by_vr:
        return moved
    free = is_free(gait, laws)
    if not free.any():
        return moved
    along = free_gait(np.clip(gait.vr + a * (target.vr - gait.vr), 0.0, VR_MAX), laws)
    if free.all():
        return along
    return Gait(*(np.where(free, getattr(along, f.name), getattr(moved, f.name))
                  for f in fields(Gait)))
