"""freewalk: real-time design of human walking (Boulic, Magnenat-Thalmann and Thalmann 1990).

The public names below load on first use (PEP 562), so that a command that needs only part
of the package (``freewalk walk`` exports a clip without a ``Crowd`` or a ``Take``) does not
import the rest. :mod:`freewalk.threads` is imported at once: it sets the OpenMP wait policy
before numba can load.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

from freewalk.errors import FreewalkError
from freewalk.threads import set_threads

if TYPE_CHECKING:
    from freewalk.walking.crowd import Crowd, Walker
    from freewalk.walking.options import WalkOptions
    from freewalk.walking.take import Take, TakePlayer, load_take, render_take

__all__ = ["Crowd", "FreewalkError", "Take", "TakePlayer", "WalkOptions", "Walker", "load_take",
           "render_take", "set_threads"]
__version__ = "0.1.0"

_LAZY = {"Crowd": "freewalk.walking.crowd", "Walker": "freewalk.walking.crowd",
         "WalkOptions": "freewalk.walking.options", "Take": "freewalk.walking.take",
         "TakePlayer": "freewalk.walking.take", "load_take": "freewalk.walking.take",
         "render_take": "freewalk.walking.take"}


def __getattr__(name: str) -> Any:
    """The lazily loaded public names (:data:`_LAZY`), kept in the package once loaded."""
    if name not in _LAZY:
        raise AttributeError(f"module 'freewalk' has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
