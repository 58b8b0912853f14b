"""freewalk: real-time design of human walking (Boulic, Magnenat-Thalmann and Thalmann 1990)."""

from freewalk.errors import FreewalkError
from freewalk.threads import set_threads
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.options import WalkOptions

__all__ = ["Crowd", "FreewalkError", "WalkOptions", "Walker", "set_threads"]
__version__ = "0.1.0"
