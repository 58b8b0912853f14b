"""Paths to walk along: cardinal splines, adaptive sampling and arc length (paper 4.3, 5.1 D).

The paper (5.1 D) projects the covered distance dP onto "the desired path": the path "is
modelled using cardinal splines which have the advantages of passing through the control
points. It is then transformed in a sequence of line segments using an adaptative sampling
algorithm (Koparkar and Mudur 1983). The incremental process for making correspondence
between the curvilinear abscissa with the distance dP is then trivial." The tangent gives the
forward direction x_body, and "an extra vector (normal to the forward direction) for the
vertical" places the body and the virtual floor on the path. Section 4.3 calls a path "a 3D
trajectory associated with a vector defining the vertical direction"; whether it is followed
by the body (a *private* path) or by the virtual floor (a *public* path) is the walker's
choice, not the path's.

The package, in the order of that sentence:

* :mod:`~freewalk.paths.geometry`: :class:`Path`, the interface (:meth:`Path.frame` maps arc
  lengths ``s`` of any shape to the frame (position, forward, left, up) with no Python loop
  over the samples); the exact :meth:`Path.line` and :meth:`Path.circle`; and
  :class:`PathCursor`, the incremental lookup for walkers that advance monotonically;
* :mod:`~freewalk.paths.cardinal`: the cardinal spline's cubic pieces;
* :mod:`~freewalk.paths.sampling`: the adaptive sampling into a polyline that carries arc
  length and spline parameter, and the arc-length lookups on it;
* :mod:`~freewalk.paths.spline`: :class:`SplinePath` (:meth:`Path.from_points`), which joins
  the three into frames;
* :mod:`~freewalk.paths.parsing`: :func:`parse_path`, the command line's ``--path`` and the
  CSV / JSON path files;
* :mod:`~freewalk.paths.checks`: the input checks all of them share.

Conventions: metres; world frame right-handed with z up; the frame is (forward, left, up)
with ``left = up x forward``, an orthonormal right-handed triple; every path starts heading
along its first tangent (+x for the built-ins). Bad input raises
:class:`~freewalk.errors.PathError` naming the point, the index or the value at fault.
"""

from freewalk.paths.cardinal import TENSION_RANGE
from freewalk.paths.checks import MAX_COORDINATE
from freewalk.paths.geometry import MIN_RADIUS, CirclePath, LinePath, Path, PathCursor, PathFrame
from freewalk.paths.parsing import parse_path
from freewalk.paths.sampling import DEFAULT_TOLERANCE
from freewalk.paths.spline import SplinePath

__all__ = [
    "DEFAULT_TOLERANCE",
    "MAX_COORDINATE",
    "MIN_RADIUS",
    "TENSION_RANGE",
    "CirclePath",
    "LinePath",
    "Path",
    "PathCursor",
    "PathFrame",
    "SplinePath",
    "parse_path",
]
