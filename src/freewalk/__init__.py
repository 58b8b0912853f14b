"""freewalk: real-time design of human walking (Boulic, Magnenat-Thalmann and Thalmann 1990)."""

from freewalk.errors import FreewalkError
from freewalk.walking.crowd import Crowd, Walker

__all__ = ["Crowd", "FreewalkError", "Walker"]
__version__ = "0.1.0"
