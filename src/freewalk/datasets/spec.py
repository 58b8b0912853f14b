"""The ``--vary`` grammar of ``freewalk dataset``: per walk parameter, a constant, a range or a
list of choices, from which each clip's parameters are drawn (docs/datasets.md).

A SPEC is a JSON (or YAML) object whose keys are among :data:`PARAMETERS`; each value is

- a constant: ``1.4``, ``"proud"``;
- ``{"uniform": [LOW, HIGH]}``: uniform on [LOW, HIGH] (numbers only);
- ``{"normal": [MEAN, SD], "clip": [LOW, HIGH]}``: Gaussian, clipped to ``clip`` (optional;
  always clipped to the parameter's allowed range);
- ``{"integers": [LOW, HIGH]}``: an integer uniform on LOW .. HIGH inclusive (integers only);
- ``{"choice": [A, B, ...], "weights": [wA, wB, ...]}``: one of the values (weights optional).

Each parameter of clip ``i`` is drawn from its own generator ``numpy.random.default_rng((seed,
i, k))``, ``k`` the parameter's place in :data:`PARAMETERS`: a clip's parameters depend only on
the seed and its index (a clip is reproducible alone), and adding a parameter to a SPEC does
not change the draws of the others. Every value is checked when the SPEC is read, before any
work: a bad SPEC raises :class:`~freewalk.errors.DatasetError` naming the field and its allowed
form."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from freewalk.errors import DatasetError, FreewalkError


@dataclass(frozen=True)
class Parameter:
    """One walk parameter a SPEC may vary: its kind, allowed range and default."""

    kind: str
    """``float``, ``int`` or ``str``."""
    default: Any
    low: float = -math.inf
    high: float = math.inf
    help: str = ""


PARAMETERS: dict[str, Parameter] = {
    "vr": Parameter("float", 1.4, 0.05, 3.0, "relative velocity VR at the start, Tj/s"),
    "vr_end": Parameter("float", None, 0.05, 3.0,
                        "VR at the end of the clip (linear schedule from vr); default: vr"),
    "height": Parameter("float", 1.75, 0.5, 2.5, "body height H, m"),
    "style": Parameter("str", "none", help="a shipped style name, a style file, or none"),
    "path": Parameter("str", "line", help="line or circle:R (R metres)"),
    "constraint": Parameter("int", 3, 0, 5, "the correction's constraint level (0: none)"),
    "model": Parameter("str", "calibrated", help="calibrated, boulic1990 or a table file"),
}
"""The parameters a SPEC may vary, in drawing order (the order fixes each one's generator)."""

WALK_SEED = len(PARAMETERS)
"""Generator index of the walk's own seed (the styles' noise), drawn like the parameters."""

FORMS = ('a constant, {"uniform": [low, high]}, {"normal": [mean, sd], "clip": [low, high]}, '
         '{"integers": [low, high]} or {"choice": [...], "weights": [...]}')


@dataclass(frozen=True)
class Draw:
    """How one parameter is drawn: ``form`` is constant, uniform, normal, integers or choice."""

    name: str
    form: str
    args: tuple[Any, ...]
    weights: tuple[float, ...] | None = None
    clip: tuple[float, float] | None = None

    def sample(self, rng: np.random.Generator) -> Any:
        """One value drawn from ``rng`` (the constant consumes nothing)."""
        p = PARAMETERS[self.name]
        if self.form == "constant":
            return self.args[0]
        if self.form == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.form == "normal":
            low, high = self.clip if self.clip is not None else (p.low, p.high)
            value = float(rng.normal(self.args[0], self.args[1]))
            return float(min(max(value, low, p.low), high, p.high))
        if self.form == "integers":
            return int(rng.integers(self.args[0], self.args[1], endpoint=True))
        probs = None if self.weights is None else np.asarray(self.weights) / sum(self.weights)
        return self.args[int(rng.choice(len(self.args), p=probs))]


@dataclass(frozen=True)
class Spec:
    """A parsed SPEC: how each parameter is drawn (those absent: their default)."""

    draws: dict[str, Draw]
    source: dict[str, Any]
    """The SPEC as given (JSON-compatible), stored in the dataset to compare on resume."""

    def draw(self, seed: int, index: int) -> dict[str, Any]:
        """The parameters of clip ``index`` (see the module docstring), with ``seed`` the walk's
        own seed."""
        out: dict[str, Any] = {}
        for k, name in enumerate(PARAMETERS):
            d = self.draws.get(name)
            out[name] = PARAMETERS[name].default if d is None else d.sample(
                np.random.default_rng((seed, index, k)))
        if out["vr_end"] is None:
            out["vr_end"] = out["vr"]
        walk = np.random.default_rng((seed, index, WALK_SEED))
        out["seed"] = int(walk.integers(0, 2**31 - 1))
        return out


def _fail(name: str, value: Any, why: str) -> DatasetError:
    p = PARAMETERS.get(name)
    bounds = "" if p is None or p.kind == "str" else f" within [{p.low:g}, {p.high:g}]"
    shown = json.dumps(value)[:80] if _jsonable(value) else repr(value)[:80]
    return DatasetError(f"--vary: {name}={shown}: {why}; expected {FORMS}{bounds}"
                        + (f" ({p.help})" if p is not None and p.help else ""))


def _jsonable(value: Any) -> bool:
    try:
        json.dumps(value)
    except (TypeError, ValueError):
        return False
    return True


def _number(name: str, value: Any, whole: bool = False) -> float:
    """``value`` as a finite number within the parameter's range (an integer if ``whole``)."""
    p = PARAMETERS[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(name, value, "not a number")
    if not math.isfinite(value) or not p.low <= value <= p.high:
        raise _fail(name, value, "out of range")
    if whole and value != int(value):
        raise _fail(name, value, "not an integer")
    return float(value)


def _check_value(name: str, value: Any) -> Any:
    """A constant or choice value checked for its parameter (a style loaded, a path parsed)."""
    p = PARAMETERS[name]
    if p.kind == "float":
        return _number(name, value)
    if p.kind == "int":
        return int(_number(name, value, whole=True))
    if not isinstance(value, str):
        raise _fail(name, value, "not a string")
    try:
        if name == "style" and value != "none":
            from freewalk.model.personify import load_style

            load_style(value)
        elif name == "path":
            if value != "line" and not value.startswith("circle:"):
                raise _fail(name, value, "not line or circle:R")
            from freewalk.paths import parse_path

            parse_path(value)
        elif name == "model":
            from freewalk.model.trajectories import load_table

            load_table(value)
    except DatasetError:
        raise
    except FreewalkError as exc:
        raise _fail(name, value, str(exc)) from exc
    return value


def _pair(name: str, value: Any, field: str) -> tuple[Any, Any]:
    if not isinstance(value, list) or len(value) != 2:
        raise _fail(name, value, f"{field} needs a list of two numbers")
    return value[0], value[1]


def parse_draw(name: str, value: Any) -> Draw:
    """One SPEC entry checked and parsed (see the module docstring)."""
    if name not in PARAMETERS:
        raise DatasetError(f"--vary: unknown parameter {name!r}; allowed: {list(PARAMETERS)}")
    p = PARAMETERS[name]
    if not isinstance(value, dict):
        return Draw(name, "constant", (_check_value(name, value),))
    forms = [k for k in ("uniform", "normal", "integers", "choice") if k in value]
    extra = sorted(set(value) - {"uniform", "normal", "integers", "choice", "clip", "weights"})
    if len(forms) != 1 or extra:
        raise _fail(name, value, f"exactly one form expected, got {forms + extra or 'none'}")
    form = forms[0]
    if ("clip" in value) != (form == "normal") and "clip" in value:
        raise _fail(name, value, "clip goes with normal only")
    if "weights" in value and form != "choice":
        raise _fail(name, value, "weights go with choice only")
    if form == "choice":
        return _parse_choice(name, value)
    if p.kind == "str":
        raise _fail(name, value, f"{form} needs a numeric parameter")
    a, b = _pair(name, value[form], form)
    if form == "integers":
        if p.kind != "int":
            raise _fail(name, value, "integers needs an integer parameter")
        lo, hi = int(_number(name, a, True)), int(_number(name, b, True))
        if lo > hi:
            raise _fail(name, value, "low > high")
        return Draw(name, form, (lo, hi))
    if p.kind != "float":
        raise _fail(name, value, f"{form} needs a real parameter; use integers or choice")
    if form == "uniform":
        low, high = _number(name, a), _number(name, b)
        if low > high:
            raise _fail(name, value, "low > high")
        return Draw(name, form, (low, high))
    mean = _number(name, a)
    if isinstance(b, bool) or not isinstance(b, int | float) or not 0 <= b < math.inf:
        raise _fail(name, value, "the standard deviation must be a finite number >= 0")
    clip = None
    if "clip" in value:
        c0, c1 = _pair(name, value["clip"], "clip")
        clip = (_number(name, c0), _number(name, c1))
        if clip[0] > clip[1]:
            raise _fail(name, value, "clip low > high")
    return Draw(name, form, (mean, float(b)), clip=clip)


def _parse_choice(name: str, value: dict[str, Any]) -> Draw:
    options = value["choice"]
    if not isinstance(options, list) or not options:
        raise _fail(name, value, "choice needs a non-empty list")
    checked = tuple(_check_value(name, v) for v in options)
    weights = value.get("weights")
    if weights is None:
        return Draw(name, "choice", checked)
    if (not isinstance(weights, list) or len(weights) != len(options)
            or any(isinstance(w, bool) or not isinstance(w, int | float) for w in weights)
            or not all(0 <= w < math.inf for w in weights) or sum(weights) <= 0):
        raise _fail(name, value, "weights need one finite number >= 0 per choice, sum > 0")
    return Draw(name, "choice", checked, weights=tuple(float(w) for w in weights))


def parse_spec(source: str | dict[str, Any] | Any) -> Spec:
    """A SPEC from a dict, a JSON/YAML text, or the name of a .json/.yaml/.yml file."""
    data = _read(source) if isinstance(source, str) else source
    if not isinstance(data, dict):
        raise DatasetError(f"--vary: expected an object of parameters {list(PARAMETERS)}, got "
                           f"{type(data).__name__}")
    draws = {name: parse_draw(str(name), value) for name, value in data.items()}
    return Spec(draws=draws, source=json.loads(json.dumps(data)))


def _read(text: str) -> Any:
    """Parse SPEC text: a file's content if ``text`` names a file, JSON, else YAML (if
    pyyaml is installed)."""
    p = Path(text)
    is_file = len(text) < 4096 and p.suffix.lower() in (".json", ".yaml", ".yml")
    if is_file:
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise DatasetError(f"--vary: cannot read {str(p)!r} ({exc.strerror})") from exc
    try:
        return json.loads(text)
    except ValueError as json_exc:
        if is_file and p.suffix.lower() == ".json":
            raise DatasetError(f"--vary: {str(p)!r} is not JSON ({json_exc})") from json_exc
        try:
            import yaml
        except ImportError:
            raise DatasetError(f"--vary: not JSON ({json_exc}); YAML needs pyyaml") from None
        try:
            return yaml.safe_load(text)
        except yaml.YAMLError as exc:
            raise DatasetError(f"--vary: neither JSON nor YAML ({json_exc}; {exc})") from exc
