# Science gates: bounds on the validation and numerics reports (reports/stages/<report>.json)
# that a change must not cross. Each bound is set from what the code achieved, with a margin
# (the achieved value is in the comment), and is tightened when the code improves. A path is a
# list of keys; "*" stands for every key at that level. Checked by
#   python -m granular_impact.checks.gates tests/science_gates.yaml reports/stages --campaign paper
# in CI after the paper rebuild, and on the small campaign by tests/pipeline/test_science_gates.py.

paper:
  # Tracking against the rendered marker (the Cramer-Rao bound of the band is about 0.006 px).
  - {path: [validation, tracking, rms_px_median], max: 0.0080}      # 0.0068
  - {path: [validation, tracking, rms_px_max], max: 0.0090}         # 0.0074
  - {path: [validation, tracking, abs_bias_px_max], max: 0.035}     # 0.026
  - {path: [validation, tracking, frames_kept_fraction], min: 0.999}  # 0.999995
  # Contact row from the still (the run's own bed level scatters by 0.1 mm = 0.25 px).
  - {path: [validation, contact, still_error_px_max_abs], max: 0.045}  # 0.031
  - {path: [validation, contact, error_px_rms], max: 0.40}          # 0.34
  # Stops and impact velocity.
  - {path: [validation, stops, t_stop_mean_error_frames], min: -0.6, max: 0.6}  # 0.35
  - {path: [validation, stops, t_stop_max_abs_error_frames], max: 11.0}  # 9.43
  - {path: [validation, stops, t_stop_within_1_frame], min: 0.43}   # 0.49
  - {path: [validation, stops, z_stop_mean_error_cm], min: -0.006, max: 0.006}  # 0.0026
  - {path: [validation, stops, z_stop_max_abs_error_cm], max: 0.055}  # 0.043
  - {path: [validation, stops, v_i_mean_error_rel], min: -0.001, max: 0.001}  # -0.00025
  - {path: [validation, stops, v_i_max_abs_error_rel], max: 0.006}  # 0.0047
  # int h dz: never decreasing; errors from 1 cm to the curve's end, per group.
  - {path: [validation, drag, "*", decreasing_steps], max: 0}
  - {path: [validation, drag, couscous_s0_w3.8, max_rel_error], max: 0.20}  # 0.16
  - {path: [validation, drag, sand_s0_w3.8, max_rel_error], max: 0.08}      # 0.055
  - {path: [validation, drag, sand_s0.2_w3.8, max_rel_error], max: 0.06}    # 0.037
  - {path: [validation, drag, sand_s0.5_w3.8, max_rel_error], max: 0.23}    # 0.18
  - {path: [validation, drag, sand_s1_w3.8, max_rel_error], max: 0.34}      # 0.27
  - {path: [validation, drag, sand_s1_w3, max_rel_error], max: 0.30}        # 0.24
  - {path: [validation, drag, sand_s1_w2.2, max_rel_error], max: 0.17}      # 0.13
  - {path: [validation, drag, sand_s1.4_w3.8, max_rel_error], max: 0.55}    # 0.45 (tip entry)
  - {path: [validation, drag, sand_s1.7_w3.8, max_rel_error], max: 0.80}    # 0.65 (tip entry)
  - {path: [validation, drag, sand_s2.1_w3.8, max_rel_error], max: 0.43}    # 0.35 (tip entry)
  - {path: [validation, drag, "*", median_rel_error], min: -0.12, max: 0.10}  # -0.088 to 0.066
  # The 2-sigma band (whole-curve): pooled, and per group.
  - {path: [validation, drag_coverage_2_sigma_all_groups], min: 0.97}  # 0.995
  - {path: [validation, drag, "*", coverage_2_sigma], min: 0.90}     # 0.937 to 1.0
  # Tip terms of the sharp cones against the true model: relative, and in their own errors
  # (with nine drops a cone the error is 40-75 % of the term; the largest miss is chance).
  - {path: [validation, tip, max_abs_rel_error], max: 0.35}          # 0.29
  - {path: [validation, tip, max_abs_error_in_sigma], max: 2.0}      # 0.73
  # Collapse spreads, recovered (true model beside, in the comment).
  - {path: [validation, collapse, shape_1_plus_s2, recovered, h_spread_1_plus_s2], max: 0.16}  # 0.128 (true 0.107)
  - {path: [validation, collapse, shape_1_plus_s2, recovered, h_spread_with_tip], max: 0.04}  # 0.022 (true 0)
  - {path: [validation, collapse, width_w2, recovered, spread_scaled], max: 0.14}  # 0.111 (true 0.094)
  - {path: [validation, collapse, density_rho, recovered, spread_scaled], max: 0.04}  # 0.027 (true 0)
  # The default integrator's error and cost on the full model (it is off the work-precision
  # front there: LSODA at rtol 1e-7 dominates it; see the note of session 13).
  - {path: [numerics, work_precision, full_model, default, error], max: 2.0e-7}  # 1.42e-7 m
  - {path: [numerics, work_precision, full_model, default, evaluations], max: 3000}  # 2680

small:
  # Two drops per intruder: no drag band, no tip term and noisy collapses; what is gated is what
  # two drops measure.
  - {path: [validation, tracking, rms_px_max], max: 0.0095}        # 0.0077
  - {path: [validation, tracking, abs_bias_px_max], max: 0.03}     # 0.014
  - {path: [validation, tracking, frames_kept_fraction], min: 0.999}  # 1.0
  - {path: [validation, contact, still_error_px_max_abs], max: 0.03}  # 0.018
  - {path: [validation, contact, error_px_rms], max: 0.35}         # 0.24
  - {path: [validation, stops, t_stop_mean_error_frames], min: -0.5, max: 0.5}  # -0.009
  - {path: [validation, stops, t_stop_max_abs_error_frames], max: 7.0}  # 5.7
  - {path: [validation, stops, z_stop_max_abs_error_cm], max: 0.03}  # 0.019
  - {path: [validation, stops, v_i_mean_error_rel], min: -0.0005, max: 0.0005}  # -0.00005
  - {path: [validation, stops, v_i_max_abs_error_rel], max: 0.002}  # 0.0013
  - {path: [validation, drag, "*", decreasing_steps], max: 0}
  - {path: [validation, drag, sand_s0_w3.8, max_rel_error], max: 0.09}    # 0.069
  - {path: [validation, drag, sand_s1_w2.2, max_rel_error], max: 0.25}    # 0.195
  - {path: [validation, collapse, density_rho, recovered, spread_scaled], max: 0.22}  # 0.17
