"""freewalk: real-time design of human walking (Boulic, Magnenat-Thalmann and Thalmann 1990)."""

from .errors import FreewalkError

__all__ = ["FreewalkError"]
__version__ = "0.1.0"
