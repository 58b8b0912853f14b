"""The designer's live walker: one :class:`~freewalk.walking.crowd.Walker` and the settings
around it.

A :class:`Session` owns the walker that every browser tab sees. :meth:`Session.tick` advances
it on the model's clock (wall time times the *time speed*, nothing while paused);
:meth:`Session.apply` takes a parsed client message and changes the walker through its own
setters (walk-motor entry points with their priorities, 4.1; personification, 4.2; the path,
4.3), entirely or not at all: on any error the previous walker state is restored.

Height and control-table changes rebuild the walker, keeping t%, the covered distance, the
personification and the place on the path. A support constraint (4.3, 5.2) is passed on to
the walker when it offers ``set_constraint``; otherwise the setting is refused.
"""

from __future__ import annotations

import copy
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from freewalk.designer.protocol import (
    CONSTRAINTS,
    NUMBER_PARAMS,
    PROTOCOL_VERSION,
    SUPPORTS,
    Message,
    PathRequest,
    ProtocolError,
    SetRequest,
    parse_export,
    parse_path,
    parse_set,
    parse_style,
)
from freewalk.errors import FreewalkError
from freewalk.fitting.clinical import clinical_cycle
from freewalk.fitting.measured import nearest_group, schwartz_curves
from freewalk.model.motor import LEG_FRACTION, Gait, free_gait, gait_from_lcr_fc
from freewalk.model.personify import (
    ALPHA_RANGE,
    BETA_RANGE_DEG,
    BETA_RANGE_TJ,
    BUILTIN_STYLES,
    NOISE_RANGE_DEG,
    NOISE_RANGE_TJ,
    SMOOTHING_RANGE,
    TRANSLATIONS,
    Style,
    style_from_dict,
)
from freewalk.model.skeleton import JOINTS, PARENTS, SITE_NAMES
from freewalk.model.trajectories import ALL_TRAJECTORIES, BUILTIN_TABLES, SIDED_TRAJECTORIES
from freewalk.paths import Path, SplinePath
from freewalk.walking.crowd import Walker
from freewalk.walking.predict import adaptation
from freewalk.walking.records import Pose, WalkerState
from freewalk.walking.schedule import Schedule
from freewalk.walking.supports import SupportState
from freewalk.walking.take import KEYED_TYPES, Key, Take

log = logging.getLogger("freewalk.designer")

DEFAULT_CONSTRAINT = 3
"""The designer starts with planted feet (constraint 3, as the command line): a corrected
step costs about 9 ms, inside the 60 Hz display budget."""
TRIAL_STEPS = 8
"""Steps of the response filter simulated before a motor change is accepted (over five time
constants: the filtered path from the current gait to the target is checked, not only the
target)."""
PLACE_TOLERANCE = 0.01
"""A walker put more than this (metres of arc length) from where it is forgets its
footplants (see :meth:`Session._place`)."""
LINE_EXTENT = (-20.0, 5000.0)
"""Where the drawn polyline of the straight path starts and ends (metres along x)."""

PLOT_ANGLES = ("pelvis_tilt", "hip_flexion", "knee_flexion", "ankle_dorsiflexion")
"""The clinical curves the page plots (names of
:func:`freewalk.fitting.clinical.clinical_cycle`)."""

_DRIVE_ROLES = {
    "vr": ({"vr"}, set()),
    "lcr": ({"lcr"}, {"fc"}),
    "fc": ({"fc"}, {"lcr"}),
    "lcr+fc": ({"lcr", "fc"}, set()),
}
"""Driven entry point -> (driven quantities, held quantities); the rest is adjusted (4.1)."""


def _f(x: Any, digits: int = 6) -> float | None:
    v = float(x)
    return round(v, digits) if math.isfinite(v) else None


def first(a: Any) -> float:
    """The first walker's value of a per-walker quantity (an array of any shape, or a
    scalar)."""
    return float(np.asarray(a, dtype=np.float64).reshape(-1)[0])


def motor_change(fields: dict[str, Any]) -> bool:
    """Whether a ``set`` message's params change the walk motor's target or response."""
    params = fields.get("params")
    return isinstance(params, dict) and bool(
        set(params) & {"vr", "speed", "lcr", "fc", "dc", "response", "height", "model"})


def build_path(req: PathRequest) -> Path:
    """The path of a checked ``path`` message (a spline costs milliseconds: it is built off
    the event loop)."""
    if req.kind == "line":
        return Path.line()
    if req.kind == "circle":
        return Path.circle(req.radius)
    return Path.from_points(np.asarray(req.points), tension=req.tension, closed=req.closed,
                            alpha=0.5)


def motor_roles(driven: str) -> dict[str, str]:
    """For each of vr, lcr, fc: ``driven``, ``held`` or ``adjusted`` (walk motor, 4.1)."""
    drv, held = _DRIVE_ROLES.get(driven, ({"vr"}, set()))
    return {q: "driven" if q in drv else "held" if q in held else "adjusted"
            for q in ("vr", "lcr", "fc")}


class WalkerStoppedError(FreewalkError):
    """The walker cannot step and nothing could be undone: the session is paused."""


class ChangeUndoneError(FreewalkError):
    """The walker could not step after the last change, which was undone."""


def _describe(exc: BaseException) -> str:
    """An exception as one line: its message, with its type when that is not one of ours."""
    text = str(exc) or type(exc).__name__
    return text if isinstance(exc, FreewalkError) else f"{type(exc).__name__}: {text}"


@dataclass
class _Snapshot:
    """A walker and its state (with its live options) and the session's own settings."""

    walker: Walker
    state: WalkerState
    settings: dict[str, Any]


MAX_UNDO = 200
"""Changes undo can go back through."""
UNDOABLE = ("set", "path", "style")
"""The messages undo and redo step through (pausing, restarting are not settings)."""
MAX_RECORDED = 100_000
"""Most changes a session records for its take (the rate limits allow about 100 a second)."""


def _start_style(style: Style | str | None) -> str | dict[str, Any]:
    """A session's start style as a take holds it: a shipped style's name or a file, or the
    style itself (its JSON object) when it was given as a :class:`Style`."""
    if style is None:
        return "neutral"
    return style if isinstance(style, str) else style.to_dict()


class Session:
    """The designer's one walker and its live settings (shared by every client)."""

    def __init__(
        self,
        height: float = 1.75,
        vr: float = 1.0,
        model: str = "calibrated",
        style: Style | str | None = None,
        seed: int = 0,
        constraint: int = DEFAULT_CONSTRAINT,
        response: float = 0.3,
        walker: Walker | None = None,
    ) -> None:
        """``walker``: go on with this walker (one walker, as it is: its settings are the
        session's start and the other arguments are not used) instead of a new one."""
        if walker is not None:
            if walker.n != 1:
                raise ProtocolError(f"walker: a session drives one walker, got {walker.n}")
            o = walker.options
            seed, height, model = int(o.seed), first(walker.model.heights), o.model.name
            vr, style, response = first(walker.state.target.vr), o.style, float(o.response)
            constraint = int(o.constraint)
        self.seed = seed
        self.walker = walker if walker is not None else self._new_walker(
            height, vr, model, Path.line(), True, style, response, constraint)
        self.time_scale = 1.0
        self.paused = False
        self.loop = True
        self.rev = 0
        """Revision of the settings: +1 at every accepted change."""
        self.seq = 0
        """Number of the last frame computed."""
        self.path_rev = 0
        self.lap = 0
        self.path_request = PathRequest(kind="line")
        self.last = self.walker.pose()
        self.start = {"height": height, "vr": vr, "model": model,
                      "style": _start_style(style), "seed": seed,
                      "constraint": constraint, "response": response}
        """The settings the session started from (a take's ``start``)."""
        self.recording: list[Key] = []
        """Every accepted change that a take keys, at the model time it was applied."""
        self.history: list[dict[str, Any]] = []
        """The settings before each accepted change, oldest first (what undo goes back to)."""
        self.redo_stack: list[dict[str, Any]] = []
        """The settings undone, for redo (cleared by a new change)."""
        self._replaying = False

    # -- the walker ------------------------------------------------------------------------
    @property
    def constraint(self) -> int:
        """The walker's support constraint (4.3)."""
        return self.walker.options.constraint

    @property
    def model_name(self) -> str:
        """The name of the walker's control-point table."""
        return self.walker.options.model.name

    @property
    def supports(self) -> str:
        """Support requests, or the walk motor's mandatory ranges (5.1 E), as the walker
        has them."""
        return SUPPORTS[1] if self.walker.options.phases else SUPPORTS[0]

    @property
    def height(self) -> float:
        return first(self.walker.model.heights)

    def _new_walker(self, height: float, vr: float, model: str, path: Path, public: bool,
                    style: Style | str | None, response: float, constraint: int) -> Walker:
        return Walker(vr, height=height, model=model, path=path, public_path=public,
                      style=style, seed=self.seed, response=response, constraint=constraint)

    def _arc_length(self) -> float:
        """Where the walker is on its path, metres of arc length."""
        o, st = self.walker.options, self.walker.state
        return first(o.start) + first(st.d_pers) * LEG_FRACTION * first(o.height)

    def _place(self, s: float) -> None:
        """Put the walker at arc length ``s`` of its path (keeping the distance counters).
        A walker moved elsewhere (a new lap, a restart, a new path) lays its footplants
        afresh: the anchors of where it was are forgotten."""
        st = self.walker.state
        moved = abs(s - self._arc_length()) > PLACE_TOLERANCE
        self.walker.set_start(s - st.d_pers * LEG_FRACTION * self.walker.model.heights)
        if moved:
            st.support = SupportState.empty(np.shape(st.t_pct))

    def tick(self, wall_dt: float) -> Pose:
        """Advance the walker by ``wall_dt`` seconds of wall time times the time speed (at
        most 0.1 s of wall time: a stalled server does not jump).

        If the walker cannot take the step, its state before the step is restored and the
        last change of the motor and personification settings is undone (see
        :meth:`_undo_settings`); the exception is raised for the server to report. If it
        still cannot step, the session pauses (and the exception says so)."""
        dt = 0.0 if self.paused else min(max(wall_dt, 0.0), 0.1) * self.time_scale
        self.seq += 1
        if dt > 0.0:
            before = replace(self.walker.state)  # a step reassigns, never mutates
            try:
                self.last = self.walker.step(dt)
            except Exception as exc:
                self.walker.state = before
                if not self._undo_settings():
                    self.paused = True
                    raise WalkerStoppedError(f"the walker stopped: {_describe(exc)}") from exc
                raise ChangeUndoneError("the walker could not step after the last change "
                                   f"({_describe(exc)}); the change was undone") from exc
            path = self.walker.options.path
            if self.loop and not path.closed and math.isfinite(path.length) \
                    and self._arc_length() > path.length:
                self._place(0.0)
                self.lap += 1
                self.last = self.walker.pose()
        return self.last

    def _undo_settings(self) -> bool:
        """Put back the motor target, drive, response and personification target of the
        settings before the last accepted change (keeping time, t% and distance). False
        when there is nothing to undo or the walker fails with those settings too."""
        snap, self.undo = self.undo, None
        if snap is None:
            return False
        w = self.walker
        w.state.target, w.state.driven = snap.state.target, snap.state.driven
        w.state.person_target = snap.state.person_target
        w.response, w.style = snap.state.options.response, snap.state.options.style
        self.rev += 1
        try:
            self.check_walker()
        except FreewalkError:
            w.state.target, w.state.driven = w.state.gait, snap.state.driven
            return False
        return True

    # -- messages --------------------------------------------------------------------------
    def costly_part(self, msg: Message) -> Callable[[], Any] | None:
        """For a costly message (a height or table change, a spline path): a function that
        computes its expensive part from values captured now, safe to run in a worker thread
        (it touches nothing of the session); :meth:`apply` then takes its result. None for
        any other message (or one that does not parse: :meth:`apply` reports that)."""
        try:
            if msg.type == "path":
                preq = parse_path(msg.fields)
                return None if preq.kind == "line" else (lambda: build_path(preq))
            if msg.type != "set":
                return None
            req = parse_set(msg.fields)
        except FreewalkError:
            return None
        if "height" not in req.numbers and req.model is None:
            return None
        w = self.walker
        args = (req.numbers.get("height", self.height), first(w.state.target.vr),
                req.model or self.model_name, w.options.path, bool(w.options.public_path),
                w.style, w.response, 0)
        # (built uncorrected: its first pose is not kept, _rebuild carries the supports over
        # and sets the constraint, which saves the 40 IK iterations of a new walker's start)
        return lambda: self._new_walker(*args)

    def apply(self, msg: Message, prepared: Any = None) -> dict[str, Any] | None:
        """Apply a client message. Returns a reply for the sender alone (or None); a change
        of the settings increments :attr:`rev` (the server then broadcasts the state).
        Raises :class:`ProtocolError` or another :class:`FreewalkError` on bad input, with
        the walker as it was."""
        t = msg.type
        if t == "ping":
            return {"type": "pong", "t": self.walker.state.time, "seq": self.seq}
        if t == "state":
            return self.state_message()
        if t == "export":
            fmt, seconds = parse_export(msg.fields)
            return {"type": "export", "format": fmt, "seconds": seconds,
                    "url": f"/api/export?format={fmt}&seconds={seconds:g}"}
        if t in ("pause", "resume", "restart", "undo", "redo") and msg.fields:
            raise ProtocolError(f"{t}: takes no fields, got {sorted(msg.fields)}")
        if t in ("undo", "redo"):
            self._step_history(t)
            return None
        before = self._settings() if t in UNDOABLE and not self._replaying else None
        snap = self._snapshot()
        try:
            if t == "set":
                self.apply_set(parse_set(msg.fields), prepared)
            elif t == "path":
                self.apply_path(parse_path(msg.fields), prepared)
            elif t == "style":
                self.apply_style(msg.fields)
            elif t == "pause":
                self.paused = True
            elif t == "resume":
                self.paused = False
            elif t == "restart":
                self._place(0.0)
                self.path_rev += 1
            if t == "style" or (t == "set" and motor_change(msg.fields)):
                self.check_walker()
            self.last = self.walker.pose()
        except FreewalkError:
            self._restore(snap)
            raise
        except Exception as exc:
            self._restore(snap)
            if not isinstance(exc, ValueError | TypeError):
                log.exception("designer: %s message failed", t)
            raise ProtocolError(f"{t}: {_describe(exc)}") from exc
        self.undo = snap
        self.rev += 1
        if before is not None:
            self.history = [*self.history[-(MAX_UNDO - 1):], before]
            self.redo_stack = []
        if t in KEYED_TYPES and len(self.recording) < MAX_RECORDED:
            self.recording.append(Key(t=float(self.walker.state.time),
                                      message={"type": t, **msg.fields}))
        return None

    # -- undo and redo ---------------------------------------------------------------------
    def _settings(self) -> dict[str, Any]:
        """What undo puts back: the body, table, response, constraint, supports, the style
        (personification and motor target) and the path; not the walker's time or place."""
        return {"height": self.height, "model": self.model_name,
                "response": float(self.walker.response), "constraint": self.constraint,
                "supports": self.supports, "style": self.current_style().to_dict(),
                "path": self.path_request}

    def _messages_to(self, target: dict[str, Any]) -> list[Message]:
        """The designer messages that take the settings from now to ``target``: applied as
        any change, so the walker moves there with its usual response (no jump)."""
        now = self._settings()
        params = {k: target[k] for k in ("height", "model", "response", "constraint",
                                         "supports")
                  if target[k] is not None and target[k] != now[k]}
        out = [Message(type="set", fields={"params": params})] if params else []
        if target["style"] != now["style"]:
            out.append(Message(type="style", fields={"style": target["style"], "motor": True}))
        path: PathRequest = target["path"]
        if path != now["path"]:
            fields: dict[str, Any] = (
                {"preset": "line"} if path.kind == "line"
                else {"preset": f"circle:{path.radius:g}"} if path.kind == "circle"
                else {"points": [list(p) for p in path.points], "tension": path.tension,
                      "closed": path.closed})
            out.append(Message(type="path", fields=fields))
        return out

    def _step_history(self, kind: str) -> None:
        """``undo``: back to the settings before the last change (the change kept for
        ``redo``); ``redo``: the change again."""
        source, sink = ((self.history, self.redo_stack) if kind == "undo"
                        else (self.redo_stack, self.history))
        if not source:
            raise ProtocolError(f"{kind}: nothing to {kind}")
        target = source[-1]
        now = self._settings()
        self._replaying = True
        try:
            for m in self._messages_to(target):
                self.apply(m)
        finally:
            self._replaying = False
        source.pop()
        sink.append(now)
        self.rev += 1

    def take(self) -> Take:
        """The session so far as a take (:mod:`freewalk.walking.take`): its start settings and every
        recorded change, up to the walker's time now."""
        now = max(float(self.walker.state.time), 1.0 / 60.0)
        return Take(duration=now, start=dict(self.start),
                    keys=tuple(k for k in self.recording if k.t <= now))

    def check_walker(self) -> None:
        """Refuse motor settings the walker could not walk with: the walker's own response
        filter is run on a copy from the current gait towards the target, :data:`TRIAL_STEPS`
        steps over five time constants, and each gait on the way is checked (the target
        alone is not enough: the filter's path may leave the motor's range). Raises
        :class:`ProtocolError` naming what failed; the walker itself is not touched. (Any
        other failure shows at the next step, where :meth:`tick` undoes the change.)"""
        w = self.walker
        follow = getattr(w, "_follow", None)
        try:
            gait, target = w.state.gait, w.state.target
            if follow is not None and w.response > 0.0:
                dt = 5.0 * w.response / TRIAL_STEPS
                for _ in range(TRIAL_STEPS):
                    gait = follow(gait, target, dt)
                    gait.physical(self.height)
            target.physical(self.height)
            self.gait_info()
        except Exception as exc:
            raise ProtocolError("refused: the walker could not walk from its current gait to "
                                f"these settings ({_describe(exc)})") from exc

    undo: _Snapshot | None = None
    """The settings before the last accepted change (what :meth:`tick` puts back if the
    walker cannot step after it)."""

    def _snapshot(self) -> _Snapshot:
        w = self.walker
        # a shallow copy: a step and every setter reassign the state's fields, never mutate
        return _Snapshot(walker=w, state=replace(w.state),
                         settings={k: getattr(self, k) for k in (
                             "time_scale", "paused", "loop", "path_request", "path_rev")})

    def _restore(self, snap: _Snapshot) -> None:
        self.walker = snap.walker
        self.walker.state = snap.state
        for k, v in snap.settings.items():
            setattr(self, k, v)

    def apply_set(self, req: SetRequest, prepared: Any = None) -> None:
        """Apply checked ``set`` parameters: body and table, motor, personification, rest
        (``prepared``: the new walker of a height or table change, from :meth:`costly_part`)."""
        n = req.numbers
        if "height" in n or req.model is not None:
            self._rebuild(n.get("height", self.height), req.model or self.model_name,
                          prepared if isinstance(prepared, Walker) else None)
        w = self.walker
        if "vr" in n:
            w.set_vr(n["vr"])
        elif "speed" in n:
            w.set_speed(n["speed"])
        else:
            fc = n.get("fc", 1.0 / n["dc"] if "dc" in n else None)
            if "lcr" in n and fc is not None:
                w.set_lcr_fc(n["lcr"], fc)
            elif "lcr" in n:
                w.set_lcr(n["lcr"])
            elif fc is not None:
                w.set_fc(fc)
        for name, entry in req.trajectories.items():
            noise = entry.get("noise", {})
            w.set_personification(name, alpha=entry.get("alpha"), beta=entry.get("beta"),
                                  noise_amplitude=noise.get("amplitude"),
                                  noise_smoothing=noise.get("smoothing"))
        if "time_scale" in n:
            self.time_scale = n["time_scale"]
        if "response" in n:
            w.response = n["response"]
        if req.loop is not None:
            self.loop = req.loop
        if req.public_path is not None:
            s = self._arc_length()
            w.with_path(w.options.path, public=req.public_path)
            self._place(s)
        if req.constraint is not None:
            w.set_constraint(req.constraint)
        if req.supports is not None:
            w.set_phases(req.supports == SUPPORTS[1])

    def _rebuild(self, height: float, model: str, new: Walker | None = None) -> None:
        """A walker of another height or table that goes on where this one is: same t%,
        distance, personification, motor settings, live settings and place on the path.
        ``new``: that walker built beforehand (its live settings are brought up to date
        here, in case they changed meanwhile)."""
        old = self.walker
        st, was = old.state, old.options
        s = self._arc_length()
        if new is None:
            new = self._new_walker(height, first(st.target.vr), model, was.path,
                                   was.public_path, was.style, was.response, 0)
        options = new.options.replace(path=was.path, public_path=was.public_path,
                                      style=was.style, response=was.response,
                                      constraint=was.constraint, phases=was.phases)
        temporal = new.model.table.laws

        def same(g: Gait) -> Gait:
            if st.driven == "vr":
                return free_gait(g.vr, temporal)
            return gait_from_lcr_fc(g.lcr, g.fc, temporal)

        gait, target = same(st.gait), same(st.target)
        adapt = adaptation(new.model.table, gait, st.person)
        new.state = replace(copy.deepcopy(st), gait=gait, target=target,
                            adapt=adapt, vp=gait.vr * adapt.lcp_ratio, options=options)
        self.walker = new
        self._place(s)

    def apply_path(self, req: PathRequest, prepared: Any = None) -> None:
        """Follow a new path from its start (``prepared``: that path, built beforehand)."""
        path = prepared if isinstance(prepared, Path) else build_path(req)
        self.walker.with_path(path)
        self._place(0.0)
        self.path_request = req
        self.path_rev += 1

    def apply_style(self, fields: dict[str, Any]) -> None:
        """A ``style`` message (:func:`~freewalk.designer.protocol.parse_style`)."""
        self.set_style(parse_style(fields))

    def set_style(self, style: Style) -> None:
        self.walker.set_style(style)

    # -- what the clients see --------------------------------------------------------------
    def current_style(self) -> Style:
        """The personification the walker is heading to, and its motor drive, as a style
        (the format of ``--style`` files; what "save style" downloads)."""
        w = self.walker
        values = w.state.person_target.values
        traj: dict[str, dict[str, Any]] = {}
        for name in ALL_TRAJECTORIES:
            def plain(kind: str, name: str = name) -> float | list[float]:
                a = np.asarray(values[kind][name], dtype=np.float64).reshape(-1)
                if name in SIDED_TRAJECTORIES:
                    return [float(x) for x in a[:2]]
                return float(a[0])

            entry: dict[str, Any] = {}
            alpha, beta = plain("alpha"), plain("beta")
            if np.any(np.asarray(alpha) != 1.0):
                entry["alpha"] = alpha
            if np.any(np.asarray(beta) != 0.0):
                entry["beta"] = beta
            amp = plain("noise_amplitude")
            if np.any(np.asarray(amp) > 0.0):
                entry["noise"] = {"amplitude": amp, "smoothing": plain("noise_smoothing")}
            if entry:
                traj[name] = entry
        target = w.state.target
        if w.state.driven == "vr":
            motor = {"vr": first(target.vr)}
        else:
            motor = {"lcr": first(target.lcr), "fc": first(target.fc)}
        base = w.style
        return style_from_dict({
            "name": base.name if base.name else "designed",
            "description": base.description,
            "seed": base.seed,
            "motor": {k: round(v, 6) for k, v in motor.items()},
            "trajectories": traj,
        }, "designer")

    def path_info(self, polyline: bool = True) -> dict[str, Any]:
        """The path: its kind, control points and (for drawing) the sampled polyline, metres."""
        path = self.walker.options.path
        req = self.path_request
        out: dict[str, Any] = {"kind": req.kind, "closed": bool(path.closed),
                               "length": _f(path.length), "rev": self.path_rev,
                               "points": [list(p) for p in req.points],
                               "public": bool(self.walker.options.public_path)}
        if req.kind == "circle":
            out["radius"] = req.radius
        if not polyline:
            return out
        if req.kind == "line":
            poly = np.array([[LINE_EXTENT[0], 0.0, 0.0], [LINE_EXTENT[1], 0.0, 0.0]])
        elif isinstance(path, SplinePath):
            poly = np.asarray(path.vertices)
            if len(poly) > 2000:
                poly = poly[np.linspace(0, len(poly) - 1, 2000).round().astype(int)]
        else:
            s = np.linspace(0.0, path.length, 181)
            poly = path.position(s)
        out["polyline"] = np.round(poly, 4).tolist()
        return out

    def gait_info(self, pose: Pose | None = None) -> dict[str, Any]:
        """The walk motor's current output (and the target it is heading to)."""
        st = self.walker.state
        g = (pose or self.last).gait
        phys = g.physical(self.height)
        tgt = st.target
        return {
            "vr": _f(g.vr), "vr_shape": _f(g.vr_shape), "lcr": _f(g.lcr), "fc": _f(g.fc),
            "dc": _f(g.dc), "ds": _f(g.ds), "db": _f(g.db), "dds": _f(g.dds),
            "stance_fraction": _f(g.stance_fraction), "lcr_width": _f(g.lcr_width),
            "foot_angle_deg": _f(g.foot_angle),
            "lcr_max": self.walker.model.table.laws.lcr_max,
            "speed_m_s": _f(phys["speed_m_s"]), "stride_m": _f(phys["stride_m"]),
            "cadence_steps_min": _f(phys["cadence_steps_min"]),
            "step_width_m": _f(phys["step_width_m"]), "leg_length_m": _f(phys["leg_length_m"]),
            "driven": st.driven, "roles": motor_roles(st.driven),
            "target": {"vr": _f(first(tgt.vr)), "lcr": _f(first(tgt.lcr)), "fc": _f(first(tgt.fc))},
        }

    def frame(self) -> dict[str, Any]:
        """The ``frame`` message of the last computed pose."""
        p = self.last
        pos = np.round(p.positions, 4).tolist()
        sites = np.round(p.sites, 4).tolist()
        return {
            "type": "frame",
            "seq": self.seq,
            "rev": self.rev,
            "t": round(float(p.time), 5),
            "paused": self.paused,
            "phase": {"left": _f(p.phase[0]), "right": _f(p.phase[1])},
            "support": {"left": bool(p.support[0]), "right": bool(p.support[1])},
            "double_support": bool(p.double_support),
            "joints": dict(zip(JOINTS, pos, strict=True)),
            "sites": dict(zip(SITE_NAMES, sites, strict=True)),
            "s": _f(self._arc_length(), 4),
            "lap": self.lap,
            "path_rev": self.path_rev,
            "gait": self.gait_info(p),
        }

    def personification(self) -> dict[str, dict[str, Any]]:
        """The personification targets: ``{trajectory: {alpha, beta, noise_amplitude,
        noise_smoothing}}``, [left, right] for sided trajectories."""
        v = self.walker.state.person_target.values
        out: dict[str, dict[str, Any]] = {}
        for name in ALL_TRAJECTORIES:
            entry = {}
            for kind in ("alpha", "beta", "noise_amplitude", "noise_smoothing"):
                a = np.asarray(v[kind][name], dtype=np.float64).reshape(-1)
                entry[kind] = [float(x) for x in a[:2]] if name in SIDED_TRAJECTORIES \
                    else float(a[0])
            out[name] = entry
        return out

    def state(self, full: bool = True) -> dict[str, Any]:
        """Every live setting and the path; ``full`` adds the path's polyline and the metadata
        the page builds its controls from (``hello``, ``/api/state``), which ``state`` messages
        leave out (a changed path comes in a ``path`` message)."""
        out = {
            "version": PROTOCOL_VERSION,
            "rev": self.rev,
            "paused": self.paused,
            "time_scale": self.time_scale,
            "response": self.walker.response,
            "loop": self.loop,
            "height": self.height,
            "model": self.model_name,
            "constraint": self.constraint,
            "constraint_supported": True,  # (a key of the protocol: every walker has them)
            "supports": self.supports,
            "style": {"name": self.walker.style.name,
                      "description": self.walker.style.description},
            "gait": self.gait_info(),
            "personification": self.personification(),
            "path": self.path_info(polyline=full),
        }
        if full:
            out["meta"] = {
                "joints": list(JOINTS), "parents": list(PARENTS), "sites": list(SITE_NAMES),
                "styles": list(BUILTIN_STYLES), "models": list(BUILTIN_TABLES),
                "trajectories": list(ALL_TRAJECTORIES), "sided": list(SIDED_TRAJECTORIES),
                "translations": list(TRANSLATIONS),
                "ranges": {
                    **{k: [lo, hi] for k, (lo, hi, _) in NUMBER_PARAMS.items()},
                    "alpha": list(ALPHA_RANGE), "beta_deg": list(BETA_RANGE_DEG),
                    "beta_tj": list(BETA_RANGE_TJ), "noise_deg": list(NOISE_RANGE_DEG),
                    "noise_tj": list(NOISE_RANGE_TJ), "smoothing": list(SMOOTHING_RANGE),
                    "constraint": list(CONSTRAINTS),
                },
                "supports": list(SUPPORTS),
            }
        return out

    def state_message(self) -> dict[str, Any]:
        return {"type": "state", **self.state(full=False)}

    def path_message(self) -> dict[str, Any]:
        return {"type": "path", **self.path_info()}

    def cycle(self, points: int = 101) -> dict[str, Any]:
        """One cycle of the clinical curves for the current gait (the free gait of the same
        cycle length, whose trajectories are played), the same with the personification's
        alpha and beta applied (left side, noise left out), and the measured normal band of
        the nearest speed group (Schwartz et al. 2008)."""
        w = self.walker
        vr = first(w.state.gait.vr_shape)
        table = w.model.table
        ref = clinical_cycle(table, vr, self.height, points)
        v = w.state.person_target.values
        p = table.pelvis_tilt_offset

        def ab(name: str) -> tuple[float, float]:
            a = np.asarray(v["alpha"][name]).reshape(-1)
            b = np.asarray(v["beta"][name]).reshape(-1)
            return float(a[0]), float(b[0])

        # The clinical mappings of freewalk.fitting.clinical, with personified = alpha * model +
        # beta:
        # pelvis_tilt = P - tilt, hip = hip + P, knee and ankle unchanged (left leg).
        a, b = ab("pelvis_tilt")
        tilt = p - (a * (p - ref["pelvis_tilt"]) + b)
        a, b = ab("hip_flexion")
        hip = a * (ref["hip_flexion"] - p) + b + p
        a, b = ab("knee_flexion")
        knee = a * ref["knee_flexion"] + b
        a, b = ab("ankle_flexion")
        ankle = a * ref["ankle_dorsiflexion"] + b
        personified = {"pelvis_tilt": tilt, "hip_flexion": hip, "knee_flexion": knee,
                       "ankle_dorsiflexion": ankle}
        group = nearest_group(vr, self.height)
        measured = schwartz_curves()[group]
        band = {name: {"mean": np.round(measured.angles[name][0], 3).tolist(),
                       "sd": np.round(measured.angles[name][1], 3).tolist()}
                for name in PLOT_ANGLES if name in measured.angles}
        return {
            "vr": vr, "height": self.height, "model": self.model_name, "rev": self.rev,
            "angles": list(PLOT_ANGLES),
            "cycle": np.round(ref["cycle"], 4).tolist(),
            "model_curves": {k: np.round(ref[k], 3).tolist() for k in PLOT_ANGLES},
            "personified": {k: np.round(personified[k], 3).tolist() for k in PLOT_ANGLES},
            "measured": {"group": group, "cycle": np.round(measured.cycle, 4).tolist(),
                         "angles": band},
        }

    def export_settings(self) -> dict[str, Any]:
        """What an export needs, captured now (the clip is computed elsewhere)."""
        w = self.walker
        # (a clip walks its path from the start: the live place on the path is left out)
        return {"vr": first(w.state.target.vr), "name": w.style.name or "designed",
                "options": w.options.replace(start=0.0, style=self.current_style())}


def export_clip(settings: dict[str, Any], seconds: float, fps: float = 60.0) -> Any:
    """The current motion as a clip (:func:`freewalk.walking.clip.walk_clip`) at the current VR,
    height, table, path, personification and support constraint."""
    from freewalk.walking.clip import walk_clip

    return walk_clip(seconds, fps=fps, vr=Schedule.constant(settings["vr"]),
                     options=settings["options"])
