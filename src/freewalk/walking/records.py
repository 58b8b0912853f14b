"""The records of walking (5.1): what does not change (:class:`WalkerModel`), what evolves
(:class:`WalkerState`, with the live :class:`~freewalk.walking.options.WalkOptions`), where a
batch is in its walk (:class:`Moment`, the prediction's inputs) and what comes out (:class:`Pose`).

Model and state are apart (pinocchio's model/data rule): a :class:`WalkerModel` is built once
from the options and never replaced; the settings that may change while walking (the path, the
constraint, a place on the path, the style) live in the state's options.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import BoolArray, FloatArray, IntArray
from freewalk.frozen import evolve
from freewalk.model.motor import LEG_FRACTION, Gait
from freewalk.model.personify import Style, style_arrays
from freewalk.model.trajectories import (
    ALL_TRAJECTORIES,
    COLUMNS,
    SIDED_TRAJECTORIES,
    ControlTable,
    GaitCurves,
    PackedTrajectories,
    packed_array,
)
from freewalk.walking.adapt import Adaptation
from freewalk.walking.options import WalkOptions
from freewalk.walking.supports import SupportState


@dataclass(frozen=True)
class WalkerModel:
    """What does not change while walking (model data), taken from the options a crowd is
    built with."""

    table: ControlTable
    heights: FloatArray
    """(n,) body heights H, metres."""
    seeds: IntArray
    """(n,) noise seed of each walker (the style's seed plus the seed plus the walker's index)."""

    @staticmethod
    def of(options: WalkOptions) -> WalkerModel:
        return WalkerModel(table=options.model, heights=options.height, seeds=options.seeds)

    @property
    def leg_lengths(self) -> FloatArray:
        """Tj = 0.53 H of each walker, metres (3.1)."""
        return np.asarray(LEG_FRACTION * self.heights)


KINDS = ("alpha", "beta", "noise_amplitude", "noise_smoothing")
"""The personification values of each trajectory (4.2)."""


@dataclass(frozen=True)
class Personification:
    """Personification values of a batch (4.2), one packed table (..., 19) per kind (alpha,
    beta, noise_amplitude and noise_smoothing, seconds), its columns those of
    :class:`~freewalk.model.trajectories.PackedTrajectories`. ``values[kind][trajectory]`` is
    a view of it: (...) for the scalar trajectories and (..., 2) for the sided ones."""

    tables: dict[str, FloatArray]

    @cached_property
    def values(self) -> dict[str, PackedTrajectories]:
        """``values[kind][trajectory]``: views of :attr:`tables`."""
        return {k: PackedTrajectories(t) for k, t in self.tables.items()}

    def packed(self, kind: str) -> FloatArray:
        """The table (..., 19) of ``kind``."""
        return self.tables[kind]

    @staticmethod
    def from_style(style: Style, n: int | None = None) -> Personification:
        arrays = style_arrays(style)
        tables = {k: packed_array(arrays[k]) for k in KINDS}
        if n is not None:
            tables = {k: np.broadcast_to(t, (n, *t.shape)).copy() for k, t in tables.items()}
        return Personification(tables)

    def toward(self, target: Personification, a: float) -> Personification:
        """A step of the first-order response towards ``target`` (``target`` itself once
        there: the step leaves the values as they are)."""
        if self is target:
            return self
        moved = {k: v + a * (target.tables[k] - v) for k, v in self.tables.items()}
        if all(np.array_equal(v, target.tables[k]) for k, v in moved.items()):
            return target
        return Personification(moved)

    def changed(self, kind: str, name: str, value: ArrayLike, index: ArrayLike | None = None
                ) -> Personification:
        """A copy with ``values[kind][name]`` set (for walkers ``index``, default all)."""
        tables = dict(self.tables)
        tables[kind] = tables[kind].copy()
        view = PackedTrajectories(tables[kind])[name]
        if index is None:
            view[...] = value
        else:
            view[np.asarray(index)] = value
        return Personification(tables)

    def noise_rates(self) -> dict[str, FloatArray]:
        """d tau / dt = 1 / smoothing of every trajectory's noise clock, (..., sides)."""
        return clock_views(self.noise_rate_table())

    def noise_rate_table(self) -> FloatArray:
        """d tau / dt of every column's noise clock, (..., 19) (computed once per record:
        a crowd's step reads it for a personification that has not moved)."""
        return self._noise_rates

    @cached_property
    def _noise_rates(self) -> FloatArray:
        return np.asarray(1.0 / self.tables["noise_smoothing"])

    @cached_property
    def noisy(self) -> bool:
        """Whether any walker has noise on any trajectory (4.2: an amplitude above 0)."""
        return bool((self.tables["noise_amplitude"] > 0).any())


def clock_views(table: FloatArray) -> dict[str, FloatArray]:
    """A packed table of noise clocks (..., 19) as each trajectory's clock (..., sides):
    views, the scalar trajectories with a last axis of one."""
    return {name: table[where] for name, where in _CLOCK_COLUMNS}


_CLOCK_COLUMNS = tuple(
    (name, (Ellipsis, slice(COLUMNS[name],
                            COLUMNS[name] + (2 if name in SIDED_TRAJECTORIES else 1))))
    for name in ALL_TRAJECTORIES)
"""Each trajectory's columns of a packed table, as an index of its last axis."""


def same_adaptation(g0: Gait, g1: Gait, p0: Personification, p1: Personification) -> bool:
    """Whether the primary adaptation of (g1, p1) is that of (g0, p0): it depends on the gait
    only through the free gait of its cycle length (VR shape) and on the style's alpha and
    beta (4.3)."""
    if p0 is p1:
        # (the same array: a step whose gait has not moved)
        return g0.vr_shape is g1.vr_shape or np.array_equal(g0.vr_shape, g1.vr_shape)
    return np.array_equal(g0.vr_shape, g1.vr_shape) and all(
        np.array_equal(p0.tables[k], p1.tables[k]) for k in ("alpha", "beta"))


@dataclass
class WalkerState:
    """What evolves while walking (one entry per walker)."""

    time: float
    t_pct: FloatArray
    """Unwrapped relative time t% of the left leg, cycles (integral of fc)."""
    d_rel: FloatArray
    """Covered relative distance dR, leg lengths (integral of VR)."""
    d_pers: FloatArray
    """Covered personified distance dP, leg lengths (integral of VP, 4.3)."""
    vp: FloatArray
    """VP, the personified velocity at ``time``, Tj/s."""
    adapt: Adaptation
    """The primary adaptation at ``time`` (LcP ratio, TcP)."""
    person: Personification
    person_target: Personification
    noise_clock: FloatArray
    """Noise clock of every column of the packed trajectories (..., 19): integral of
    dt / smoothing (:func:`clock_views` gives each trajectory's)."""
    support: SupportState
    """The support analysis and correction carried from step to step (5.1 E, 5.2)."""
    gait: Gait
    """The walk motor's output at ``time``."""
    target: Gait
    """The gait the animator's last settings ask for; ``gait`` follows it (see Crowd)."""
    options: WalkOptions
    """The live settings (path, constraint, place on the path, style, ...)."""
    driven: str = "vr"
    """The last entry point the animator drove: vr, lcr, fc or lcr+fc (4.1)."""
    curves: GaitCurves | None = None
    """What each walker's trajectories take from its gait alone, kept while the gait holds
    (a cache of the prediction's pass, recomputed for a walker whose gait changed; None:
    computed at every step)."""


@dataclass(frozen=True)
class Pose:
    """A pose of a batch of walkers (leading axes ``...``: walkers, or frames of a clip)."""

    time: FloatArray
    positions: FloatArray
    """(..., 21, 3) world joint positions, metres."""
    rotations: FloatArray
    """(..., 21, 3, 3) world joint orientations."""
    local: FloatArray
    """(..., 21, 3, 3) joint rotations relative to the parent; entry 0 is the root's world
    orientation (as a BVH or glTF file stores them)."""
    sites: FloatArray
    """(..., 8, 3) world positions of the support sites (skeleton.SITE_NAMES)."""
    phase: FloatArray
    """(..., 2) t%l and t%r in [0, 1)."""
    support: BoolArray
    """(..., 2) True while the leg is in its support state."""
    double_support: BoolArray
    """(...) True in double support."""
    gait: Gait
    contact: BoolArray = field(default_factory=lambda: np.zeros(2, dtype=bool))
    """(..., 2) the foot is in contact (a support request holds it, 5.1 E)."""
    active_support: IntArray = field(default_factory=lambda: np.zeros(2, dtype=np.intp))
    """(..., 2) the active support: 0 none, 1 heel, 2 base, 3 toe, 4 extremity."""
    residual: FloatArray = field(default_factory=lambda: np.zeros(()))
    """(...) largest constraint error the correction could not remove, metres."""
    coach: FloatArray = field(default_factory=lambda: np.zeros((2, 7)))
    """(..., 2, 7) the coach legs (5.1 C), radians, before the correction."""
    progress: FloatArray = field(default_factory=lambda: np.zeros(()))
    """(...) distance along the path of the body's average position, metres (what an engine's
    root motion carries; :mod:`freewalk.io.placement` takes it out for in-place cycles)."""

    def take(self, index: int) -> Pose:
        """The pose of one walker of the batch."""
        return evolve(
            self,
            positions=self.positions[index],
            rotations=self.rotations[index],
            local=self.local[index],
            sites=self.sites[index],
            phase=self.phase[index],
            support=self.support[index],
            double_support=self.double_support[index],
            gait=_gait_row(self.gait, index),
            contact=self.contact[index],
            active_support=self.active_support[index],
            residual=_row(self.residual, index),
            coach=self.coach[index],
            progress=_row(self.progress, index),
        )


_GAIT_FIELDS = tuple(f.name for f in fields(Gait))
"""The gait's fields in the order of its ``__init__``."""

_held_row: tuple[Gait, int, Gait] | None = None
"""The last batch gait a pose's row was taken of, the row's index and its gait."""


def _gait_row(gait: Gait, index: int) -> Gait:
    """``gait.take(index)``'s values (without its dataclass ``fields()`` and ``asarray``
    calls, each array's row inlined, in one comprehension): the last call's gait where
    ``gait`` and ``index`` are the same (a Walker at a gait that holds: a gait's records are
    replaced, never written, and a row's values are NumPy scalars, which nothing writes)."""
    global _held_row
    held = _held_row
    if held is not None and held[0] is gait and held[1] == index:
        return held[2]
    g = gait.__dict__
    row = Gait(*[a[index] if type(a) is np.ndarray else _row(a, index)
                 for a in [g[name] for name in _GAIT_FIELDS]])
    _held_row = (gait, index, row)
    return row


def _row(a: ArrayLike, index: int) -> FloatArray:
    """``np.asarray(a)[index]`` (its own value for an array: no ``asarray`` call)."""
    return a[index] if type(a) is np.ndarray else np.asarray(a)[index]  # type: ignore[no-any-return]


@dataclass(frozen=True)
class Moment:
    """Where a batch is in its walk: the prediction's inputs (5.1 B). Leading axes ``...``:
    walkers (a crowd's step) or the frames of one walker (a clip's chunk)."""

    time: FloatArray
    """(...) seconds."""
    t_pct: FloatArray
    """(...) unwrapped relative time t% of the left leg, cycles (integral of fc)."""
    d_pers: FloatArray
    """(...) covered personified distance dP, leg lengths (integral of VP, 4.3)."""
    gait: Gait
    person: Personification
    noise_clock: dict[str, FloatArray] | None
    """Noise clock of each trajectory (..., sides): integral of dt / smoothing (None: not
    given, where no walker has noise and only the prediction reads it)."""
    adapt: Adaptation
    """The primary adaptation (LcP ratio, TcP, 4.3)."""
    curves: GaitCurves | None = None
    """A crowd's kept gait part of the trajectories (:attr:`WalkerState.curves`), one row per
    walker; None for a clip's chunk."""


@dataclass(frozen=True)
class LastPose:
    """The poses of a crowd's last step, with the time and options they were computed at."""

    time: float
    options: WalkOptions
    pose: Pose
