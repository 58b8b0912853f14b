"""Measured gait and the tables fitted to it: Schwartz et al. (2008) normative curves, the
clinical conventions, the fit of a control-point table (Appendix B), validation and reports."""
