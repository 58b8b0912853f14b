"""Copies of records with some fields changed, without a dataclass's ``__init__``.

:func:`dataclasses.replace` calls the class's ``__init__`` with every field (a support
state has 17): about 6 us a call, several a step of one walker. :func:`evolve` copies the
instance's dictionary instead (under 1 us). It is for dataclasses whose ``__init__`` only
stores its fields: no ``__post_init__``, no ``__slots__``, no ``InitVar``.
"""

from __future__ import annotations

from typing import Any, TypeVar

R = TypeVar("R")


def evolve(record: R, **changes: Any) -> R:
    """``record`` (a dataclass instance, frozen or not) with the fields ``changes`` replaced:
    a new instance, ``record`` left as it was; a name that is not a field of it is a
    ``TypeError`` (as :func:`dataclasses.replace` raises)."""
    fields = vars(record)
    new = object.__new__(type(record))
    state = vars(new)
    state.update(fields)
    state.update(changes)
    if len(state) != len(fields):  # (a name that is not a field added one)
        unknown = sorted(changes.keys() - fields.keys())[0]
        raise TypeError(f"{type(record).__name__} has no field {unknown!r}")
    return new
