"""freewalk: real-time design of human walking (Boulic, Magnenat-Thalmann and Thalmann 1990)."""

from freewalk.errors import FreewalkError
from freewalk.threads import set_threads
from freewalk.walking.crowd import Crowd, Walker
from freewalk.walking.options import WalkOptions
from freewalk.walking.take import Take, TakePlayer, load_take, render_take

__all__ = ["Crowd", "FreewalkError", "Take", "TakePlayer", "WalkOptions", "Walker", "load_take",
           "render_take", "set_threads"]
__version__ = "0.1.0"
