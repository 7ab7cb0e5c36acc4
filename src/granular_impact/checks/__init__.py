"""Everything that reads the virtual experiment's truth: the validation of the recovered results,
Cramer-Rao bounds, the integrators' work-precision, the analysis chain's accuracy, stiff and
extreme cases, and the numerics report. Nothing in io/, analysis/, experiment/ or manuscript/
imports them (only params.py, for their section of params.yaml)."""
