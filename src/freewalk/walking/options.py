"""The settings of a walk as one record, checked once: :class:`WalkOptions`.

Everything a walk needs besides the walk motor's entry values (VR, LcR, fc: a crowd's setters,
a clip's schedule, 4.1) is here: the control-point table (Appendix B), the body heights, the
path and how it is followed (4.3, 5.1 D), the personification (4.2) and its noise seed, the
support constraint, the world floor and what puts a foot on it (4.3, 5.1 E), and the time
constant of the response to a changed setting. :class:`~freewalk.walking.crowd.Crowd`,
:class:`~freewalk.walking.crowd.Walker`, :func:`~freewalk.walking.clip.walk_clip`, the command
line and the designer each build one with :meth:`WalkOptions.make` (the keyword arguments of
:class:`WalkSettings`) and change it with :meth:`WalkOptions.replace`; each field is checked
by its one converter in :data:`CONVERTERS`, so no caller re-lists or re-checks a field.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypedDict, Unpack

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import (
    HEIGHT_RANGE,
    FloatArray,
    IntArray,
    check_flag,
    check_int,
    check_scalar,
    per_walker,
)
from freewalk.errors import FloorError, ParameterError, PathError, StyleError, TableError
from freewalk.model.floor import Floor
from freewalk.model.motor import LEG_FRACTION, Gait, free_gait, gait_from_lcr_fc
from freewalk.model.personify import Style, load_style
from freewalk.model.trajectories import ControlTable, load_table
from freewalk.paths import Path

CONSTRAINTS = range(6)
"""The support constraints of 4.3: 0 (none) to 5 (a world height field); see
:mod:`freewalk.walking.correct`."""
DEFAULT_CONSTRAINT = 3
"""Planted feet (4.3's constraint 3): each support point fixed in the world."""
SEED_MAX = 2**31 - 1
"""Largest noise seed (NumPy's legacy seeds are 32-bit; walker i of a crowd uses seed + i)."""
START_LIMIT = 1e9
"""Largest start arc length, metres, either way (a bound against typing errors)."""
LANE_LIMIT = 1e6
"""Largest sideways offset from the path, metres, either way."""
DEFAULT_RESPONSE = 0.3
"""Time constant, seconds, with which the gait follows a changed setting: a slider dragged by
an animator moves the gait smoothly, yet a change is complete within about a second."""
MAX_RESPONSE = 60.0
"""Longest response time constant, seconds."""
DEFAULT_VR = 1.0
"""VR of a walk given none and a style without walk-motor settings, Tj/s (a slow walk)."""


class WalkSettings(TypedDict, total=False):
    """The keyword arguments that build or change a :class:`WalkOptions` (every field of it,
    each in the forms its converter accepts)."""

    height: ArrayLike
    model: str | os.PathLike[str] | ControlTable
    path: Path | None
    public_path: bool
    start: ArrayLike
    lane: ArrayLike
    style: Style | str | os.PathLike[str] | None
    seed: int
    constraint: int
    floor: Floor | None
    phases: bool
    response: float


@dataclass(frozen=True)
class WalkOptions:
    """Every setting of a batch of walkers but the walk motor's entry values, checked.

    Per-walker fields (``height``, ``start``, ``lane``) are (n,) arrays; the others are shared
    by the batch. Build with :meth:`make` (defaults in :data:`DEFAULTS`); fields given to the
    constructor directly are taken as checked."""

    height: FloatArray
    """(n,) body heights H, metres, in [0.5, 2.5]."""
    model: ControlTable
    """The control-point table of the trajectories (Appendix B) and of the walk motor's laws."""
    path: Path
    """The path walked along (5.1 D)."""
    public_path: bool
    """The virtual floor follows the path (True) or the body's average position does (4.3)."""
    start: FloatArray
    """(n,) arc length, metres, at which each walker starts on the path."""
    lane: FloatArray
    """(n,) sideways offset from the path, metres, positive to the left."""
    style: Style
    """The personification (4.2); its walk-motor settings apply when no VR is given."""
    seed: int
    """Added to the style's seed for the noise; walker i uses style seed + seed + i."""
    constraint: int
    """The support constraint of 4.3, 0 (none) to 5."""
    floor: Floor | None
    """A world height field for constraint 5; None is the virtual floor under the path."""
    phases: bool
    """Supports from the walk motor's support and balance ranges instead of support requests
    (5.1 E)."""
    response: float
    """Time constant, seconds, with which a stepped walker's gait follows a changed setting;
    0 applies a setting at once."""

    @staticmethod
    def make(n: int = 1, **settings: Unpack[WalkSettings]) -> WalkOptions:
        """The options of ``n`` walkers from keyword settings (defaults for the others), each
        checked by its converter: a bad value raises a typed error naming it."""
        count = check_int("n", n, 1, MAX_WALKERS)
        given: dict[str, Any] = {**DEFAULTS, **settings}
        return WalkOptions(**{name: CONVERTERS[name](given[name], count) for name in FIELDS})

    def replace(self, **changes: Unpack[WalkSettings]) -> WalkOptions:
        """A copy with ``changes`` checked (the walkers' count stays)."""
        checked = {name: CONVERTERS[name](value, self.n) for name, value in changes.items()}
        return dataclasses.replace(self, **checked)

    @property
    def n(self) -> int:
        """Number of walkers."""
        return int(self.height.shape[0])

    @property
    def table(self) -> ControlTable:
        """The control-point table (the ``model`` setting)."""
        return self.model

    @property
    def leg_lengths(self) -> FloatArray:
        """Tj = 0.53 H of each walker, metres (3.1)."""
        return np.asarray(LEG_FRACTION * self.height)

    @property
    def seeds(self) -> IntArray:
        """(n,) noise seed of each walker: the style's seed plus ``seed`` plus its index."""
        return np.asarray(self.style.seed + self.seed + np.arange(self.n), dtype=np.intp)


MAX_WALKERS = 10_000_000
"""Largest crowd."""


def given_options(n: int, options: WalkOptions | None, settings: WalkSettings) -> WalkOptions:
    """The options a walk was given: ``options`` as they are (of ``n`` walkers, with no other
    settings beside them), else built from the keyword ``settings``."""
    if options is None:
        return WalkOptions.make(n, **settings)
    if settings or options.n != n:
        walkers = "one walker" if n == 1 else f"{n} walkers"
        raise ParameterError("options", f"{options.n} walkers",
                             f"the options of {walkers}, without other settings")
    return options


def check_constraint(constraint: object) -> int:
    """The support constraints are 0 (none) to 5 (4.3)."""
    if isinstance(constraint, bool) or not isinstance(constraint, int | np.integer) or (
            int(constraint) not in CONSTRAINTS):
        raise ParameterError("constraint", constraint, "an integer from 0 (none) to 5")
    return int(constraint)


def as_table(model: object) -> ControlTable:
    """A table given by name, JSON file or as itself."""
    if isinstance(model, ControlTable):
        return model
    if isinstance(model, str | os.PathLike):
        return load_table(model)
    raise TableError(f"model={model!r}: expected a built-in table name, a JSON file or a "
                     "ControlTable")


def as_path(path: object) -> Path:
    """A path (None: the line along +x)."""
    if path is None:
        return Path.line()
    if isinstance(path, Path):
        return path
    raise PathError(f"path={path!r}: expected a freewalk.paths.Path (Path.line(), "
                    "Path.circle(r), Path.from_points(...)); parse_path('line') reads a spec")


def as_floor(floor: object) -> Floor | None:
    """A world floor, or None for the virtual floor."""
    if floor is None or isinstance(floor, Floor):
        return floor
    raise FloorError(f"floor={floor!r}: expected a freewalk.model.floor.Floor (GridFloor, "
                     "load_floor(file), ...) or None")


def as_style(style: object) -> Style:
    """A style given as itself, by a shipped style's name or a JSON file (None: neutral)."""
    if style is None:
        return Style()
    if isinstance(style, Style):
        return style
    if not isinstance(style, str | os.PathLike):
        raise StyleError(f"style={style!r}: expected a Style, a shipped style name or a JSON "
                         "file")
    return load_style(style)


CONVERTERS: dict[str, Callable[[Any, int], Any]] = {
    "height": lambda v, n: per_walker("height", v, n, *HEIGHT_RANGE, unit="m"),
    "model": lambda v, n: as_table(v),
    "path": lambda v, n: as_path(v),
    "public_path": lambda v, n: check_flag("public_path", v),
    "start": lambda v, n: per_walker("start", v, n, -START_LIMIT, START_LIMIT, unit="m"),
    "lane": lambda v, n: per_walker("lane", v, n, -LANE_LIMIT, LANE_LIMIT, unit="m"),
    "style": lambda v, n: as_style(v),
    "seed": lambda v, n: check_int("seed", v, 0, SEED_MAX),
    "constraint": lambda v, n: check_constraint(v),
    "floor": lambda v, n: as_floor(v),
    "phases": lambda v, n: check_flag("phases", v),
    "response": lambda v, n: check_scalar("response", v, 0.0, MAX_RESPONSE, unit="s"),
}
"""The one check of each field: (value, walker count) -> the checked value."""
FIELDS = tuple(f.name for f in dataclasses.fields(WalkOptions))
DEFAULTS: dict[str, Any] = {
    "height": 1.75, "model": "calibrated", "path": None, "public_path": True, "start": 0.0,
    "lane": 0.0, "style": None, "seed": 0, "constraint": DEFAULT_CONSTRAINT, "floor": None,
    "phases": False, "response": DEFAULT_RESPONSE,
}
"""The settings of a walk nobody configured: a 1.75 m body on the calibrated table walking the
line along +x, neutral, with planted feet."""


def style_gait(style: Style, vr: ArrayLike, table: ControlTable) -> Gait:
    """The gait a style asks for (its walk-motor settings, 4.1), else the free gait at ``vr``."""
    m = style.motor
    v = np.asarray(vr, dtype=np.float64)
    if "vr" in m:
        return free_gait(np.full(v.shape, m["vr"]), table.laws)
    if "lcr" in m or "fc" in m:
        base = free_gait(v, table.laws)
        lcr = np.full(v.shape, m["lcr"]) if "lcr" in m else base.lcr
        fc = np.full(v.shape, m["fc"]) if "fc" in m else base.fc
        return gait_from_lcr_fc(lcr, fc, table.laws)
    return free_gait(v.copy(), table.laws)
