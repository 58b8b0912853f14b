"""Walking through time (paper 5): the clock, the prediction (5.1), the support plan and the
correction (5.2), the pipeline that runs them in order, the stepped crowd and the clip."""
