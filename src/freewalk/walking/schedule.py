"""Parameter schedules for the command line: a number, or ``t0:v0,t1:v1,...`` (seconds:value,
linear in between, held before the first and after the last time)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from freewalk.checks import FloatArray
from freewalk.errors import ScheduleError


@dataclass(frozen=True)
class Schedule:
    """A piecewise-linear function of time."""

    times: FloatArray
    values: FloatArray

    def __call__(self, t: ArrayLike) -> FloatArray:
        return np.asarray(np.interp(np.asarray(t, dtype=np.float64), self.times, self.values))

    @staticmethod
    def constant(value: float) -> Schedule:
        return Schedule(np.array([0.0]), np.array([float(value)]))


def parse_schedule(text: str | float, name: str = "schedule") -> Schedule:
    """Parse ``"1.4"`` or ``"0:0.5,5:2.5"``. Times must increase strictly; every number must
    be finite. Raises :class:`ScheduleError` naming the parameter and the bad item."""
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ScheduleError(f"{name}={text!r}: expected a number or t0:v0,t1:v1,... "
                            "(seconds:value)")
    if isinstance(text, int | float):
        try:
            value = float(text)
        except OverflowError as exc:
            raise ScheduleError(f"{name}: the integer is too large for a float") from exc
        if not np.isfinite(value):
            raise ScheduleError(f"{name}={value}: expected a finite number")
        return Schedule.constant(value)
    s = str(text).strip()
    if ":" not in s:
        try:
            value = float(s)
        except ValueError as exc:
            raise ScheduleError(
                f"{name}={s!r}: expected a number or t0:v0,t1:v1,... (seconds:value)"
            ) from exc
        if not np.isfinite(value):
            raise ScheduleError(f"{name}={s!r}: expected a finite number")
        return Schedule.constant(value)
    times: list[float] = []
    values: list[float] = []
    for item in s.split(","):
        parts = item.split(":")
        try:
            if len(parts) != 2:
                raise ValueError
            t, v = float(parts[0]), float(parts[1])
        except ValueError as exc:
            raise ScheduleError(
                f"{name}: item {item!r} is not seconds:value (in {s!r})"
            ) from exc
        if not (np.isfinite(t) and np.isfinite(v)):
            raise ScheduleError(f"{name}: item {item!r} must hold finite numbers")
        if times and t <= times[-1]:
            raise ScheduleError(
                f"{name}: times must increase strictly, got {t:g} after {times[-1]:g}"
            )
        if t < 0:
            raise ScheduleError(f"{name}: times must be >= 0 s, got {t:g}")
        times.append(t)
        values.append(v)
    return Schedule(np.array(times), np.array(values))
