"""freewalk.frozen.once: a property computed at its first read and kept, as
functools.cached_property keeps it, on a frozen dataclass too."""

from __future__ import annotations

import dataclasses

import pytest

from freewalk.frozen import evolve, once


@dataclasses.dataclass(frozen=True)
class _Record:
    x: int
    reads: list[int]

    @once
    def doubled(self) -> int:
        """Twice x."""
        self.reads.append(self.x)
        return 2 * self.x


def test_once_computes_at_the_first_read_only_and_keeps_the_value() -> None:
    r = _Record(3, [])
    assert r.doubled == 6 and r.doubled == 6
    assert r.reads == [3]  # computed once
    assert vars(r)["doubled"] == 6  # kept in the instance's dictionary
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.x = 4  # type: ignore[misc]


def test_once_is_per_instance_and_keeps_its_docstring() -> None:
    a, b = _Record(1, []), _Record(5, [])
    assert (a.doubled, b.doubled) == (2, 10)
    assert vars(_Record)["doubled"].__doc__ == "Twice x."


def test_evolve_copies_a_kept_value_with_the_fields() -> None:
    # (evolve copies the instance's dictionary: a value kept by once goes with it, as
    # dataclasses.replace would not; the plan's Chunk is never evolved)
    r = _Record(2, [])
    assert r.doubled == 4
    new = evolve(r, reads=[])
    assert new.x == 2 and new.reads == [] and vars(new)["doubled"] == 4
