"""Walkers stepped in time (5.1 B): the clock, the walk motor's entry points, the live settings.

:class:`Crowd` steps any number of walkers at once with the same vectorized pipeline
(:func:`freewalk.walking.pipeline.pose_at`); :class:`Walker` is a crowd of one. One step from t to
t + dt (5.1):

* B. the walk motor gives the gait for the current entry points (with their priorities,
  4.1); t% and dR are integrated (trapezoid rule) from fc and VR, so a parameter changed
  between steps never makes the pose jump; the cycle state of each leg follows from Ds%.
* C, D, E and 5.2: the prediction then the correction at the new state (the pipeline).

The model (:class:`~freewalk.walking.records.WalkerModel`: table, heights, seeds) is built once;
the settings that may change while walking are the state's
:class:`~freewalk.walking.options.WalkOptions`.
"""

from __future__ import annotations

import copy
from dataclasses import fields, replace
from typing import Any, Unpack

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray, IntArray, as_numbers, check_flag, check_scalar, per_walker
from freewalk.errors import ParameterError, PathError, ShapeError, StyleError
from freewalk.frozen import built, evolve
from freewalk.model.motor import (
    FC_MAX,
    VR_MAX,
    Gait,
    fc_from_dc,
    free_gait,
    gait_from_fc,
    gait_from_lcr,
    gait_from_lcr_fc,
    gait_toward,
)
from freewalk.model.personify import Style
from freewalk.model.pose import Blocks
from freewalk.model.rows import count_nonzero
from freewalk.model.trajectories import ALL_TRAJECTORIES, SIDED_TRAJECTORIES, GaitCurves
from freewalk.paths import Path
from freewalk.walking import batch
from freewalk.walking.clock import advance
from freewalk.walking.options import (
    DEFAULT_VR,
    WalkOptions,
    WalkSettings,
    as_style,
    given_options,
    style_gait,
)
from freewalk.walking.pipeline import ITERATIONS, pose_at
from freewalk.walking.predict import adaptation
from freewalk.walking.records import (
    LastPose,
    Moment,
    Personification,
    Pose,
    WalkerModel,
    WalkerState,
    clock_views,
    same_adaptation,
)
from freewalk.walking.supports import SupportState

CROWD_BLOCKS = 2
"""Freed blocks a crowd keeps, the last freed (:class:`~freewalk.model.pose.Blocks`): a step's
pose is computed while the last one is still held (by the crowd for :meth:`Crowd.pose`, by a
caller's variable), so two blocks of each size take turns, one of each free at a step's start
(the pass's outputs; at a constraint, the corrected sites and joints). A caller holding more
poses takes fresh memory for them; what it drops beyond these two is freed at once."""
CROWD_BLOCK_MIN = 16 << 20
"""Bytes of a step's arrays (4.4 KB a walker at constraint 0, 5 at 3) from which a crowd takes
them from its blocks (from about 4,000 walkers on). Below, the C library keeps freed arrays in
its heap for the next step (glibc: those under its mmap threshold, which rises with the sizes
freed up to 32 MB), and taking a block (a ctypes buffer and a finalizer, 15 us a block) would
cost a Walker's step 30 us of its 125 (constraint 0; 70 of 930 at 3), measured."""
MIN_SUBSTEP = 1.0 / 480.0
"""Shortest step, seconds, that is taken again in halves (5.2's adaptive time increment)."""
SUBSTEP_RESIDUAL = 0.005
"""A walker whose correction error stays above SUBSTEP_RESIDUAL (metres) after a step takes
that step again in two halves."""
START_ITERATIONS = 12
"""Iterations of the start's correction (a step's take 6). Measured on 2,000 walkers (VR 0-3,
H 0.5-2.5 m, lanes +-3 m, line and circle), against 40: at every constraint the same next
frames (the start's solution does not carry), a start pose within 0.15 mm, the residual the
same to 1 um (constraint 5: 0.17 mm instead of 0.03 on the plane; on the 10 % ramp with 3 cm
bumps, 500 walkers, the same 0.30 mm and a start within 0.18 mm)."""
PRECISIONS: dict[str, np.dtype[Any]] = {"float64": np.dtype(np.float64),
                                        "float32": np.dtype(np.float32)}
"""A crowd's ``precision``: the dtype of its poses' joints, rotations, sites and coach legs."""
MAX_DT = 10.0
"""Longest step, seconds."""
MAX_SPEED = 15.0
"""Largest speed a setter accepts before the walk motor's own limit is checked, m/s."""


class Crowd:
    """``n`` walkers stepped together by one vectorized computation.

    Parameters
    ----------
    n : number of walkers.
    vr : initial relative velocity VR, scalar or (n,), in [0, 3]; None: the style's walk-motor
        settings if it has any, else :data:`DEFAULT_VR` (a VR given drives, as a clip's
        schedule does).
    options : the walk's settings (:class:`~freewalk.walking.options.WalkOptions`), or
    **settings : the keyword settings that build them (height, model, path, public_path,
        start, lane, style, seed, constraint, floor, phases, response:
        :class:`~freewalk.walking.options.WalkSettings`).

    ``response`` is the time constant, seconds, with which the gait follows a changed setting
    (the setters set a target; each step moves the motor's entry values towards it by the
    factor 1 - exp(-dt / response)): a slider dragged by an animator never makes the pose
    jump; 0 applies a setting at once.

    ``precision`` "float32" (constraint 0 only) gives poses whose positions, rotations,
    local rotations, sites and coach legs are float32 arrays, half the memory a step writes
    (the prediction computes in float64 as always: within 0.5 mm of the float64 crowd for
    walkers up to 16 km from the origin, 0.25 mm up to 8 km, docs/performance.md "Session
    22"); "float64" (the
    default) is the crowd as without it, bit for bit. A float32 crowd refuses a constraint
    other than 0 (the correction reads and writes the legs in float64).
    """

    def __init__(self, n: int = 1, vr: ArrayLike | None = None, *,
                 options: WalkOptions | None = None, precision: str = "float64",
                 **settings: Unpack[WalkSettings]) -> None:
        self._dtype = _precision(precision)
        """The dtype of the poses' large arrays (``precision``)."""
        options = given_options(n, options, settings)
        _check_narrow(self._dtype, options.constraint)
        self.model = WalkerModel.of(options)
        gait = _start_gait(options, vr)
        person = Personification.from_style(options.style, options.n)
        start_adapt = adaptation(self.model.table, gait, person)
        shape = (options.n,)
        self.state = WalkerState(
            time=0.0, t_pct=np.zeros(shape), d_rel=np.zeros(shape), d_pers=np.zeros(shape),
            vp=gait.vr * start_adapt.lcp_ratio, adapt=start_adapt, person=person,
            person_target=person,
            noise_clock=np.zeros_like(person.noise_rate_table()),
            support=SupportState.empty(shape), gait=gait, target=gait, options=options,
            curves=GaitCurves.empty(self.model.table, options.n),
        )
        self._blocks: Blocks | None = Blocks(keep=CROWD_BLOCKS, least=CROWD_BLOCK_MIN)
        """The memory of the steps' large arrays, kept from step to step (see :meth:`step`)."""
        # Initial correction (5.2): bring the start state onto the constraints.
        self._last = LastPose(0.0, options, self._batch_pose(START_ITERATIONS))
        """The last step's poses: an output kept for :meth:`pose`, not state."""

    @property
    def n(self) -> int:
        return int(self.model.heights.shape[0])

    @property
    def options(self) -> WalkOptions:
        """The live settings."""
        return self.state.options

    @property
    def style(self) -> Style:
        """The personification the walkers move towards (4.2)."""
        return self.state.options.style

    @style.setter
    def style(self, value: Style) -> None:
        self._configure(style=value)

    @property
    def response(self) -> float:
        """Time constant of the response to a changed setting, seconds, in [0, 60]."""
        return self.state.options.response

    @response.setter
    def response(self, value: float) -> None:
        self._configure(response=value)

    # -- the walk motor's entry points (4.1), each may change at every step -------------------
    # Each setter takes a number (every walker) or a sequence of n numbers, checks it and the
    # gait it asks for (VR = LcR fc <= VR_MAX) at the call, and sets the target the gait then
    # follows (see _follow): a refused setting leaves the walker as it was.
    def _walkers(self, name: str, value: ArrayLike, low: float, high: float,
                 unit: str) -> FloatArray:
        return per_walker(name, value, self.n, low, high, unit=unit)

    def set_vr(self, vr: ArrayLike) -> None:
        """VR drives: LcR and Dc follow (free walking)."""
        v = self._walkers("VR", vr, 0.0, VR_MAX, "Tj/s")
        self.state.target = free_gait(v, self.model.table.laws)
        self.state.driven = "vr"

    def set_speed(self, speed_m_s: ArrayLike) -> None:
        """Walking speed in m/s: VR = speed / Tj (at most VR_MAX Tj/s, 3 Tj/s = about
        2.78 m/s for a 1.75 m body)."""
        s = self._walkers("speed", speed_m_s, 0.0, MAX_SPEED, "m/s")
        top = VR_MAX * self.model.leg_lengths
        if (s > top * (1.0 + 1e-12)).any():
            i = int(np.argmax(s > top * (1.0 + 1e-12)))
            raise ParameterError("speed", float(s[i]),
                                 f"a speed in [0, {float(top[i]):.3g}] m/s (VR <= {VR_MAX:g} "
                                 f"for a leg length of {float(self.model.leg_lengths[i]):.3g} m)")
        self.set_vr(np.minimum(s / self.model.leg_lengths, VR_MAX))

    def set_lcr(self, lcr: ArrayLike) -> None:
        """LcR alone: Dc is held, VR adjusted."""
        ln = self._walkers("LcR", lcr, 0.0, self.model.table.laws.lcr_max, "Tj")
        held = self.state.target.fc
        _check_vr("LcR", ln, ln, held)
        self.state.target = gait_from_lcr(ln, held, self.model.table.laws)
        self.state.driven = "lcr"

    def set_fc(self, fc: ArrayLike) -> None:
        """fc alone (0 freezes): LcR is held, VR adjusted."""
        f = self._walkers("fc", fc, 0.0, FC_MAX, "Hz")
        held = self.state.target.lcr
        _check_vr("fc", f, held, f)
        self.state.target = gait_from_fc(f, held, self.model.table.laws)
        self.state.driven = "fc"

    def set_dc(self, dc: ArrayLike) -> None:
        """Dc alone (inf freezes): LcR is held, VR adjusted."""
        d = as_numbers("Dc", dc)
        if d.ndim > 1 or (d.ndim == 1 and d.shape != (self.n,)):
            per_walker("Dc", d, self.n, 0.0, np.inf)  # raises the shape error
        self.set_fc(fc_from_dc(np.broadcast_to(d, (self.n,))))

    def set_lcr_fc(self, lcr: ArrayLike, fc: ArrayLike) -> None:
        """LcR and fc together: VR adjusted."""
        ln = self._walkers("LcR", lcr, 0.0, self.model.table.laws.lcr_max, "Tj")
        f = self._walkers("fc", fc, 0.0, FC_MAX, "Hz")
        _check_vr("LcR", ln, ln, f)
        self.state.target = gait_from_lcr_fc(ln, f, self.model.table.laws)
        self.state.driven = "lcr+fc"

    # -- personification (4.2), continuously modifiable -------------------------------------
    def set_style(self, style: Style | str) -> None:
        """Move every personification value (and the style's motor settings) to a style."""
        sty = as_style(style)
        self.state.options = replace(self.state.options, style=sty)
        self.state.person_target = Personification.from_style(sty, self.n)
        if sty.motor:
            self.state.target = style_gait(sty, self.state.target.vr, self.model.table)
            self.state.driven = "vr" if "vr" in sty.motor else "lcr+fc"

    def set_personification(self, name: str, *, alpha: ArrayLike | None = None,
                            beta: ArrayLike | None = None,
                            noise_amplitude: ArrayLike | None = None,
                            noise_smoothing: ArrayLike | None = None) -> None:
        """Change one trajectory's alpha, beta or noise (for sided trajectories a value or
        [left, right]); checked against the style bounds."""
        from freewalk.model.personify import style_from_dict

        if not isinstance(name, str) or name not in ALL_TRAJECTORIES:
            raise StyleError(f"personification: name={name!r} is not a trajectory; known: "
                             f"{list(ALL_TRAJECTORIES)}")
        entry: dict[str, object] = {}
        current = self.state.person_target.values
        where = f"personification: {name}"
        if alpha is not None:
            entry["alpha"] = _plain(f"{where}.alpha", alpha)
        if beta is not None:
            entry["beta"] = _plain(f"{where}.beta", beta)
        if noise_amplitude is not None or noise_smoothing is not None:
            amp = noise_amplitude if noise_amplitude is not None else current[
                "noise_amplitude"][name][0]
            sm = noise_smoothing if noise_smoothing is not None else current[
                "noise_smoothing"][name][0]
            entry["noise"] = {"amplitude": _plain(f"{where}.noise.amplitude", amp),
                              "smoothing": _plain(f"{where}.noise.smoothing", sm)}
        checked = style_from_dict({"trajectories": {name: entry}}, "personification")
        target = self.state.person_target
        for kind, store in (("alpha", checked.alpha), ("beta", checked.beta),
                            ("noise_amplitude", checked.noise_amplitude),
                            ("noise_smoothing", checked.noise_smoothing)):
            if name in store:
                val = store[name] if name in SIDED_TRAJECTORIES else store[name][0]
                target = target.changed(kind, name, val)
        self.state.person_target = target

    # -- the live settings (WalkOptions that may change while walking) -----------------------
    def set_constraint(self, constraint: int) -> None:
        """Switch the support constraint (0-5) from the next step on."""
        self._configure(constraint=constraint)

    def set_phases(self, phases: bool) -> None:
        """Supports from the walk motor's mandatory support and balance ranges (True) or
        from support requests (False, the default), from the next step on (5.1 E)."""
        self._configure(phases=phases)

    def with_path(self, path: Path, public: bool | None = None) -> None:
        """Follow another path from now on (the distance covered is kept)."""
        if not isinstance(path, Path):  # (None would be the default line: not meant here)
            raise PathError(f"path={path!r}: expected a freewalk.paths.Path (Path.line(), "
                            "Path.circle(r), Path.from_points(...))")
        self._configure(path=path, public_path=self.options.public_path if public is None
                        else check_flag("public", public))

    def set_start(self, start: ArrayLike) -> None:
        """Arc length, metres, at which each walker started on its path: the walkers are put
        at start + the distance they covered (their supports are laid afresh by the caller
        if they moved, see the designer)."""
        self._configure(start=start)

    def _configure(self, **changes: Unpack[WalkSettings]) -> None:
        """Change live settings, each checked by :meth:`WalkOptions.replace` (a float32
        crowd's constraint stays 0)."""
        options = self.state.options.replace(**changes)
        _check_narrow(self._dtype, options.constraint)
        self.state.options = options

    # -- time --------------------------------------------------------------------------------
    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        """Advance every walker by ``dt`` seconds and return their poses (5.1 A-D).

        ``gait`` (optional) is the gait at the end of the step, taken as is; by default the
        gait moves towards the setters' target (see ``response``). The rates are averaged
        over the step (trapezoid rule).

        The pose's large arrays are views of a block of memory the crowd keeps
        (:class:`~freewalk.model.pose.Blocks`, released with the crowd): a step writes the
        block of an earlier step only once no array of that step's pose is held any more. So
        a pose the caller keeps is never overwritten (keeping every pose simply takes fresh
        memory each step), and a caller who drops them (a game loop) writes the same memory
        every step instead of having fresh memory mapped, faulted in and zeroed (above
        glibc's 32 MB mmap threshold: from about 20,000 walkers on)."""
        if not (type(dt) is float and 0.0 <= dt <= MAX_DT):  # (the common case at once)
            check_scalar("dt", dt, 0.0, MAX_DT, unit="s")
        if gait is not None:
            gait = self._own_gait(gait)
        # (constraint 0 corrects nothing: its residual is zero, no step is taken again, so
        # neither the state before the step is kept nor the residual read)
        saved = evolve(self.state) if self.state.options.constraint != 0 else None
        pose = self._advance(dt, gait)
        if saved is not None and dt > MIN_SUBSTEP:
            over = np.asarray(pose.residual) > SUBSTEP_RESIDUAL
            if count_nonzero(over):
                # 5.2: an adaptive time increment resolves corrections too large for one
                # step; only the walkers that need it take the step again, in two halves, so
                # that a walker moves as it would alone whatever crowd it is in
                pose = self._substep(saved, np.flatnonzero(over), dt, gait, pose)
        self._last = built(LastPose, time=self.state.time, options=self.state.options,
                           pose=pose)
        return pose

    def _own_gait(self, gait: Gait) -> Gait:
        """A gait given to :meth:`step`, checked and broadcast to (n,) per walker."""
        if not isinstance(gait, Gait):
            raise ParameterError("gait", gait, "a freewalk.model.motor.Gait (free_gait(vr), ...)")
        try:
            return Gait(*(np.array(np.broadcast_to(np.asarray(getattr(gait, f.name),
                                                              dtype=np.float64), (self.n,)))
                          for f in fields(Gait)))
        except ValueError as exc:
            raise ShapeError("gait", np.shape(gait.vr),
                             f"a gait of one walker or of {self.n}") from exc

    def _substep(self, saved: WalkerState, walkers: IntArray, dt: float, gait: Gait | None,
                 pose: Pose) -> Pose:
        """Take the step from ``saved`` again in two halves for ``walkers`` only; returns the
        crowd's pose with theirs replaced (their state too)."""
        n = self.n
        part = copy.copy(self)
        part._blocks = None  # (its arrays are copied into the crowd's pose: separate ones)
        part.model = batch.take(self.model, walkers, n)
        part.state = batch.take(saved, walkers, n)
        sub_gait = None if gait is None else batch.take(gait, walkers, n)
        part._advance(0.5 * dt, sub_gait)
        sub_pose = part._advance(0.5 * dt, sub_gait)
        self.state = batch.put(self.state, walkers, part.state, n)
        return batch.put(pose, walkers, sub_pose, n)

    def _advance(self, dt: float, gait: Gait | None) -> Pose:
        st = self.state
        before = st.gait
        after = gait if gait is not None else self._follow(before, st.target, dt)
        rates_before = st.person.noise_rate_table()
        person_before = st.person
        if dt > 0 and st.person is not st.person_target:  # (else toward leaves it)
            a = 1.0 if self.response == 0.0 else 1.0 - float(np.exp(-dt / self.response))
            st.person = st.person.toward(st.person_target, a)
        rates_after = rates_before if st.person is person_before else \
            st.person.noise_rate_table()
        adapt_before = st.adapt
        if not same_adaptation(before, after, person_before, st.person):
            st.adapt = adaptation(self.model.table, after, st.person)
        # VP = VR * the LcP ratio (4.3): the state's own where neither the gait nor the
        # adaptation moved (a walk at a gait that holds: the same product of the same arrays)
        vp_after = st.vp if after is before and st.adapt is adapt_before else \
            np.asarray(after.vr * st.adapt.lcp_ratio)
        st.t_pct, st.d_rel, st.d_pers, st.noise_clock = advance(
            dt, st.t_pct, (before.fc, after.fc), st.d_rel, (before.vr, after.vr), st.d_pers,
            (st.vp, vp_after), st.noise_clock, (rates_before, rates_after))
        st.vp = vp_after
        st.time += float(dt)
        st.gait = after
        return self._batch_pose()

    def _follow(self, gait: Gait, target: Gait, dt: float) -> Gait:
        """Move the motor's entry values a step towards the target (first-order response,
        :func:`freewalk.model.motor.gait_toward`): VR itself when the animator drives VR and the
        gait is free (it stays free), else LcR and fc, linearly, with fc limited to
        VR_MAX / LcR so that the gait on the way is always one the motor accepts."""
        if self.response == 0.0 or dt == 0.0:
            return target if dt > 0.0 or self.response == 0.0 else gait
        by_vr = self.state.driven == "vr"
        if gait is target or (by_vr and all(np.array_equal(getattr(gait, f), getattr(target, f))
                                            for f in ("vr", "lcr", "fc"))):
            # arrived: the response's fixed point is its target (VR + a * 0 for a free gait;
            # the motor's laws give every other field from VR, LcR and fc)
            return target
        a = 1.0 - float(np.exp(-dt / self.response))
        return gait_toward(gait, target, a, self.model.table.laws, by_vr=by_vr)

    def pose(self) -> Pose:
        """The poses at the current state, without advancing: the last step's poses, or, after
        a change of the live settings (a path, a constraint, a place on the path), the poses
        computed again at the current state (the support analysis carried between steps is
        left as it was)."""
        last = self._last
        if last is not None and last.options is self.state.options and \
                last.time == self.state.time:
            return last.pose
        support = self.state.support
        pose = self._batch_pose()
        self.state.support = support
        return pose

    def moment(self) -> Moment:
        """Where the walkers are in their walk (the prediction's inputs)."""
        return self._moment(True)

    def _moment(self, clocks: bool) -> Moment:
        """:meth:`moment`; without ``clocks`` the noise clocks' views are left out (None)
        where no walker has noise (the prediction reads them only for a noisy
        personification: 19 views a step saved)."""
        st = self.state
        views = clock_views(st.noise_clock) if clocks or st.person.noisy else None
        return built(Moment, time=np.asarray(st.time), t_pct=st.t_pct, d_pers=st.d_pers,
                     gait=st.gait, person=st.person, noise_clock=views, adapt=st.adapt,
                     curves=st.curves)

    def _batch_pose(self, iterations: int = ITERATIONS) -> Pose:
        st = self.state
        pose, st.support = pose_at(self.model, st.options, self._moment(False), st.support,
                                   iterations=iterations, blocks=self._blocks,
                                   dtype=self._dtype)
        return pose


def _precision(precision: object) -> np.dtype[Any]:
    """The dtype of a crowd's ``precision``: "float64" or "float32"."""
    if not isinstance(precision, str) or precision not in PRECISIONS:
        raise ParameterError("precision", precision,
                             "'float64' (the default) or 'float32' (a crowd at constraint 0)")
    return PRECISIONS[precision]


def _check_narrow(dtype: np.dtype[Any], constraint: int) -> None:
    """A float32 crowd walks at constraint 0 only: the correction (5.2) reads the
    prediction's joints and writes the corrected legs in float64."""
    if dtype is not PRECISIONS["float64"] and constraint != 0:
        raise ParameterError(
            "constraint", constraint,
            "0 for a crowd of precision='float32' (the correction computes and writes the "
            "legs in float64: use precision='float64' for constraints 1 to 5)")


def _start_gait(options: WalkOptions, vr: ArrayLike | None) -> Gait:
    """The gait the walkers start with: the free gait at ``vr`` if given, else the style's
    walk-motor settings, else the free gait at DEFAULT_VR."""
    table = options.model
    if vr is not None:
        return free_gait(per_walker("VR", vr, options.n, 0.0, VR_MAX, unit="Tj/s"), table.laws)
    return style_gait(options.style, np.full(options.n, DEFAULT_VR), table)


def _check_vr(name: str, value: FloatArray, lcr: FloatArray, fc: FloatArray) -> None:
    """The gait a setter asks for must be one the motor accepts: VR = LcR fc <= VR_MAX."""
    vr = np.asarray(lcr * fc)
    over = vr > VR_MAX
    if over.any():
        i = int(np.argmax(over))
        raise ParameterError(
            name, float(value[i]),
            f"a value for which VR = LcR * fc <= {VR_MAX:g} Tj/s (here LcR={float(lcr[i]):g} "
            f"Tj and fc={float(fc[i]):g} Hz give VR={float(vr[i]):.4g})")


def _plain(where: str, value: ArrayLike) -> float | list[float]:
    """A personification value as a style holds it: a number or a list of numbers (the
    style's checks then give the allowed count and range)."""
    try:
        arr = as_numbers(where, value)
    except ParameterError as exc:
        raise StyleError(f"{where}: expected a number or [left, right], got "
                         f"{_show_value(value)}") from exc
    if arr.ndim > 1:
        raise StyleError(f"{where}: expected a number or [left, right], got an array of shape "
                         f"{arr.shape}")
    return float(arr) if arr.ndim == 0 else [float(x) for x in arr]


def _show_value(value: object, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Walker(Crowd):
    """One walker: a :class:`Crowd` of one, whose :meth:`step` returns its own pose
    (positions (21, 3))."""

    def __init__(self, vr: ArrayLike | None = None, *, options: WalkOptions | None = None,
                 **settings: Unpack[WalkSettings]) -> None:
        if "precision" in settings:  # (a crowd's option: one walker's step would not gain)
            raise ParameterError("precision", settings["precision"],  # type: ignore[typeddict-item]
                                 "no precision for a Walker (float64); precision='float32' "
                                 "is a Crowd's option")
        super().__init__(1, vr, options=options, **settings)

    def step(self, dt: float, gait: Gait | None = None) -> Pose:
        return super().step(dt, gait).take(0)

    def pose(self) -> Pose:
        return super().pose().take(0)
