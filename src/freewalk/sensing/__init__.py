"""Sensing outputs for research (issue 14): the body's segments as rigid bodies
(:mod:`.segments`) and the radar return of a walk (:mod:`.radar`)."""

from freewalk.sensing.radar import RadarReturn, radar
from freewalk.sensing.segments import SEGMENT_NAMES, Segments, segments

__all__ = ["SEGMENT_NAMES", "RadarReturn", "Segments", "radar", "segments"]
