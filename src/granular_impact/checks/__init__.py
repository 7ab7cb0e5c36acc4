"""Everything that reads the virtual experiment's truth: the validation of the recovered results,
Cramer-Rao bounds, the integrators' work-precision, the analysis chain's accuracy, stiff and
extreme cases, and the numerics report. Nothing a lab runs imports them; their stages are in
virtual/dvc.yaml, their section (``numerics``) in virtual/params.yaml (``config``)."""
