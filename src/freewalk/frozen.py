"""Copies of records with some fields changed, without a dataclass's ``__init__``.

:func:`dataclasses.replace` calls the class's ``__init__`` with every field (a support
state has 17): about 6 us a call, several a step of one walker. :func:`evolve` copies the
instance's dictionary instead (under 1 us). It is for dataclasses whose ``__init__`` only
stores its fields: no ``__post_init__``, no ``__slots__``, no ``InitVar``. :class:`once` is
a property computed once an instance, as :class:`functools.cached_property` with fewer calls.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, TypeVar

R = TypeVar("R")
T = TypeVar("T")


def evolve(record: R, **changes: Any) -> R:
    """``record`` (a dataclass instance, frozen or not) with the fields ``changes`` replaced:
    a new instance, ``record`` left as it was; a name that is not a field of it is a
    ``TypeError`` (as :func:`dataclasses.replace` raises). (Two calls a copy: the names are
    tested with ``in``, the dictionary merged by a display and set at once.)"""
    fields = record.__dict__
    for name in changes:
        if name not in fields:
            raise TypeError(f"{type(record).__name__} has no field {name!r}")
    new = object.__new__(type(record))
    object.__setattr__(new, "__dict__", {**fields, **changes})
    return new


def built(cls: type[R], **values: Any) -> R:
    """A new instance of the dataclass ``cls`` whose fields are ``values``, without its
    ``__init__`` (a frozen dataclass's sets each field by ``object.__setattr__``: about 6 us
    for a pose's 14, under 1 us so). For the dataclasses :func:`evolve` is for; the caller
    gives every field, defaults included (the names are not checked: a field left out
    would be missing, a test of each caller holds them)."""
    new = object.__new__(cls)
    object.__setattr__(new, "__dict__", values)
    return new


class once(Generic[T]):  # noqa: N801 (named as the decorator it is, like cached_property)
    """A property computed at its first read of an instance and kept in the instance's
    dictionary (which later reads find first: no call at all), as
    :class:`functools.cached_property` does, without its lock and lookups (three calls fewer a
    first read in Python 3.11). It writes the dictionary directly, so it holds on frozen
    dataclasses; read on an instance only."""

    def __init__(self, compute: Callable[[Any], T]) -> None:
        self.compute = compute
        self.name = compute.__name__
        self.__doc__ = compute.__doc__

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, instance: Any, owner: type | None = None) -> T:
        value = self.compute(instance)
        instance.__dict__[self.name] = value
        return value
