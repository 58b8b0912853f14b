"""Measured gait and the tables fitted to it (Appendix B structure, 3.2 and 3.3 laws).

- :mod:`~freewalk.fitting.measured`: the Schwartz et al. (2008) normative curves and any
  curves CSV, read and checked.
- :mod:`~freewalk.fitting.clinical`: the model's cycle in the data's clinical conventions.
- :mod:`~freewalk.fitting.fit`: :func:`~freewalk.fitting.fit.fit_table`, a control-point
  table fitted to measured curves, in steps: :mod:`~freewalk.fitting.points` (each curve's
  points at each group), :mod:`~freewalk.fitting.laws` (the walk motor's laws, the pelvis
  offset and amplitudes), :mod:`~freewalk.fitting.knots` (the table's rows at every VR
  knot) and :mod:`~freewalk.fitting.carry` (optional carried legs). The table's JSON format
  is :mod:`freewalk.model.trajectories.table`'s.
- :mod:`~freewalk.fitting.command`: ``freewalk fit``.
- :mod:`~freewalk.fitting.validation` and :mod:`~freewalk.fitting.report`: a table against
  the data, in numbers and in a gait-report figure.
"""
