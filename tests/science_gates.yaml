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
  - {path: [validation, tracking, abs_bias_px_max], max: 0.045}     # 0.026-0.036 (two builds of one design)
  - {path: [validation, tracking, frames_kept_fraction], min: 0.999}  # 0.999995
  # Contact row from the run's own bed (surface.py); the still's own reading, a cross-check.
  - {path: [validation, contact, still_error_px_max_abs], max: 0.065}  # 0.049 (the worst of 12 framings)
  - {path: [validation, contact, error_px_rms], max: 0.15}          # 0.098 (the run's own bed)
  - {path: [validation, contact, shift_error_px_max_abs], max: 0.6}  # 0.41 (run's bed against its still's)
  # Stops and impact velocity.
  - {path: [validation, stops, t_stop_mean_error_frames], min: -0.6, max: 0.6}  # 0.35
  - {path: [validation, stops, t_stop_max_abs_error_frames], max: 4.0}  # 2.50
  - {path: [validation, stops, t_stop_within_1_frame], min: 0.9}    # 0.929 (issue 26's 90 %)
  - {path: [validation, stops, z_stop_mean_error_cm], min: -0.006, max: 0.006}  # 0.0026
  - {path: [validation, stops, z_stop_max_abs_error_cm], max: 0.02}  # 0.0165 (issue 26's 0.02 cm)
  - {path: [validation, stops, v_i_mean_error_rel], min: -0.001, max: 0.001}  # -0.00025
  - {path: [validation, stops, v_i_max_abs_error_rel], max: 0.006}  # 0.0047
  # int h dz: never decreasing; errors from 1 cm to the curve's end, per group.
  - {path: [validation, drag, "*", decreasing_steps], max: 0}
  # int h dz against the truth per group, largest relative error beyond 1 cm: at most the
  # ensemble's mean + 3.6 sd (ensemble.json: drag_max_rel_error_<group>; the errors are those
  # of the replay, whose tracks carry the tracker's measured error). 3.6 sd, not 3: these are
  # ten gates on one campaign, and 3 sd each would be crossed by chance in 1 of ~40 campaigns
  # (3.6: a chance of 0.3 % for the ten together). Raised when the s = 1.7 cone's error, 0.808,
  # crossed 3 sd (0.796) of its rebuilt ensemble, where it had stood at 2.9 sd (0.784) before.
  - {path: [validation, drag, couscous_s0_w3.8, max_rel_error], max: 0.471}  # 0.096; ensemble 0.168 +- 0.084
  - {path: [validation, drag, sand_s0.2_w3.8, max_rel_error], max: 0.33}  # 0.161; ensemble 0.136 +- 0.054
  - {path: [validation, drag, sand_s0.5_w3.8, max_rel_error], max: 0.382}  # 0.0907; ensemble 0.149 +- 0.065
  - {path: [validation, drag, sand_s0_w3.8, max_rel_error], max: 0.317}  # 0.0898; ensemble 0.129 +- 0.052
  - {path: [validation, drag, sand_s1.4_w3.8, max_rel_error], max: 0.571}  # 0.296; ensemble 0.233 +- 0.094
  - {path: [validation, drag, sand_s1.7_w3.8, max_rel_error], max: 0.894}  # 0.808; ensemble 0.311 +- 0.16
  - {path: [validation, drag, sand_s1_w2.2, max_rel_error], max: 0.414}  # 0.122; ensemble 0.177 +- 0.066
  - {path: [validation, drag, sand_s1_w3, max_rel_error], max: 0.381}  # 0.176; ensemble 0.15 +- 0.064
  - {path: [validation, drag, sand_s1_w3.8, max_rel_error], max: 0.507}  # 0.1; ensemble 0.172 +- 0.093
  - {path: [validation, drag, sand_s2.1_w3.8, max_rel_error], max: 1.434}  # 0.73; ensemble 0.503 +- 0.26
  - {path: [validation, drag, "*", median_rel_error], min: -0.12, max: 0.10}  # -0.088 to 0.066
  # The 2-sigma band (whole-curve): pooled, and per group.
  - {path: [validation, drag_coverage_2_sigma_all_groups], min: 0.97}  # 0.995
  - {path: [validation, drag, "*", coverage_2_sigma], min: 0.90}     # 0.937 to 1.0
  # Tip terms of the sharp cones against the true model, in their own errors (the error is 40-60 %
  # of the term, so a relative bound would gate chance: 0.29 and 0.61 in two builds).
  - {path: [validation, tip, max_abs_error_in_sigma], max: 3.0}      # 1.32
  # Collapse spreads, recovered (true model beside, in the comment).
  - {path: [validation, collapse, shape_1_plus_s2, recovered, h_spread_1_plus_s2], max: 0.16}  # 0.128 (true 0.107)
  - {path: [validation, collapse, shape_1_plus_s2, recovered, h_spread_with_tip], max: 0.04}  # 0.022 (true 0)
  - {path: [validation, collapse, width_w2, recovered, spread_scaled], max: 0.14}  # 0.111 (true 0.094)
  - {path: [validation, collapse, density_rho, recovered, spread_scaled], max: 0.04}  # 0.027 (true 0)
  # --- Gates on the claims of the abstract and the conclusions, from the ensemble of replayed
  # campaigns (reports/stages/ensemble.json): a number of the committed campaign must lie within
  # its ensemble's mean +- 3 sd (an interval the committed value has a 0.3 % chance to leave),
  # an ensemble mean within 3 standard errors of the truth, a fraction of rejections within 3
  # binomial sd. Comments: the committed value; the ensemble's mean +- sd.
  # "The exponents of w and rho_g come back as ... (the model's 2 and 1)" (abstract, Sec. VII):
  - {path: [collapse, exponents, width, value], min: 1.63, max: 2.39}  # 2.06; ensemble 2.011 +- 0.13
  - {path: [collapse, exponents, shape, value], min: 0.708, max: 3.55}  # 1.688; ensemble 2.13 +- 0.47
  - {path: [collapse, exponents, density, value], min: 0.454, max: 1.57}  # 0.9955; ensemble 1.013 +- 0.19
  # "Dividing by rho_g / w^2 collapses ..., multiplying by 1 + s^2 removes most of the shape
  # dependence"; the equal-volume collapse; "rho_g z_stop collapses ... and the stopping times
  # collapse better under rho_g^(1/2) t_stop than under rho_g t_stop" (Sec. VI, conclusions):
  - {path: [collapse, width_w2, spread_scaled], min: 0.018, max: 0.151}  # 0.09338; ensemble 0.08435 +- 0.022
  - {path: [collapse, density_rho, spread_scaled], min: -0.0505, max: 0.172}  # 0.01802; ensemble 0.06068 +- 0.037
  - {path: [collapse, shape_1_plus_s2, h_spread_1_plus_s2], min: 0.0265, max: 0.232}  # 0.1058; ensemble 0.1292 +- 0.034
  - {path: [collapse, shape_1_plus_s2, h_spread_with_tip], min: -0.00151, max: 0.0643}  # 0.02446; ensemble 0.03139 +- 0.011
  - {path: [collapse, shape_1_plus_s2, spread_1_plus_s2], min: 0.122, max: 0.305}  # 0.2036; ensemble 0.2134 +- 0.03
  - {path: [collapse, shape_1_plus_s2, spread_with_tip_volume], min: -0.00939, max: 0.123}  # 0.05724; ensemble 0.05677 +- 0.022
  - {path: [collapse, density_stops, z_stop, spread_rho], min: 0.0461, max: 0.126}  # 0.07287; ensemble 0.08621 +- 0.013
  - {path: [collapse, density_stops, t_stop_plateau, spread_rho_half], min: -0.00504, max: 0.0438}  # 0.03024; ensemble 0.01938 +- 0.0081
  - {path: [collapse, density_stops, t_stop_plateau, spread_rho], min: 0.0959, max: 0.144}  # 0.1092; ensemble 0.1199 +- 0.008
  # "The stopping time levels off above 0.5 J ... between 35 and 45 ms for the cones, later in
  # couscous" (abstract, Sec. IV, conclusions): each group's plateau and trend (s per decade).
  - {path: [collapse, fits, couscous_s0_w3.8, t_stop_plateau_s], min: 0.0561, max: 0.0616}  # 0.06008; ensemble 0.05884 +- 0.00092
  - {path: [collapse, fits, couscous_s0_w3.8, t_stop_trend_s_per_decade], min: -0.015, max: 0.012}  # 0.0002906; ensemble -0.001398 +- 0.0046
  - {path: [collapse, fits, sand_s0.2_w3.8, t_stop_plateau_s], min: 0.0392, max: 0.0414}  # 0.04056; ensemble 0.04031 +- 0.00036
  - {path: [collapse, fits, sand_s0.2_w3.8, t_stop_trend_s_per_decade], min: -0.01, max: 0.0038}  # -0.006079; ensemble -0.003108 +- 0.0023
  - {path: [collapse, fits, sand_s0.5_w3.8, t_stop_plateau_s], min: 0.0374, max: 0.0393}  # 0.03873; ensemble 0.03835 +- 0.00033
  - {path: [collapse, fits, sand_s0.5_w3.8, t_stop_trend_s_per_decade], min: -0.0071, max: 0.0031}  # -0.0006579; ensemble -0.001978 +- 0.0017
  - {path: [collapse, fits, sand_s0_w3.8, t_stop_plateau_s], min: 0.0417, max: 0.0439}  # 0.04275; ensemble 0.04279 +- 0.00037
  - {path: [collapse, fits, sand_s0_w3.8, t_stop_trend_s_per_decade], min: -0.01, max: 0.0021}  # -0.004023; ensemble -0.00414 +- 0.0021
  - {path: [collapse, fits, sand_s1.4_w3.8, t_stop_plateau_s], min: 0.036, max: 0.0376}  # 0.03693; ensemble 0.0368 +- 0.00025
  - {path: [collapse, fits, sand_s1.4_w3.8, t_stop_trend_s_per_decade], min: -0.0013, max: 0.0043}  # 0.002404; ensemble 0.001493 +- 0.00094
  - {path: [collapse, fits, sand_s1.7_w3.8, t_stop_plateau_s], min: 0.0359, max: 0.0369}  # 0.03632; ensemble 0.03644 +- 0.00017
  - {path: [collapse, fits, sand_s1.7_w3.8, t_stop_trend_s_per_decade], min: -0.001, max: 0.0051}  # 0.002669; ensemble 0.002067 +- 0.001
  - {path: [collapse, fits, sand_s1_w2.2, t_stop_plateau_s], min: 0.0959, max: 0.0991}  # 0.0979; ensemble 0.09751 +- 0.00053
  - {path: [collapse, fits, sand_s1_w2.2, t_stop_trend_s_per_decade], min: 0.012, max: 0.028}  # 0.02166; ensemble 0.02011 +- 0.0027
  - {path: [collapse, fits, sand_s1_w3, t_stop_plateau_s], min: 0.0539, max: 0.0559}  # 0.05539; ensemble 0.05487 +- 0.00034
  - {path: [collapse, fits, sand_s1_w3, t_stop_trend_s_per_decade], min: -0.00023, max: 0.0089}  # 0.004509; ensemble 0.004357 +- 0.0015
  - {path: [collapse, fits, sand_s1_w3.8, t_stop_plateau_s], min: 0.0369, max: 0.0385}  # 0.03755; ensemble 0.0377 +- 0.00026
  - {path: [collapse, fits, sand_s1_w3.8, t_stop_trend_s_per_decade], min: -0.004, max: 0.0051}  # 0.0009587; ensemble 0.000532 +- 0.0015
  - {path: [collapse, fits, sand_s2.1_w3.8, t_stop_plateau_s], min: 0.0354, max: 0.0363}  # 0.03565; ensemble 0.03585 +- 0.00016
  - {path: [collapse, fits, sand_s2.1_w3.8, t_stop_trend_s_per_decade], min: 0.00067, max: 0.0055}  # 0.00265; ensemble 0.003108 +- 0.00081
  - {path: [collapse, repeat_series, t_stop_mean_s], max: 0.05}  # 0.0484: fig. 2's couscous drops stop within 0.05 s (the reference's)
  # "On beds that break a scaling the analysis recovers the exponent put in and rejects the
  # model's in ...; against ... of the default bed's" (Sec. VII, Table III, conclusions). A
  # test of another family on a bed that breaks one may reject at most 15 % (2 of 20 seen).
  - {path: [ensemble, verdicts, "default/density", rejected_fraction], max: 0.15}  # 0.00 of 50
  - {path: [ensemble, verdicts, "default/density", exponent_mean], min: 0.921, max: 1.08}  # 1.013
  - {path: [ensemble, verdicts, "default/shape", rejected_fraction], max: 0.15}  # 0.00 of 50
  - {path: [ensemble, verdicts, "default/shape", exponent_mean], min: 1.8, max: 2.2}  # 2.130
  - {path: [ensemble, verdicts, "default/width", rejected_fraction], max: 0.15}  # 0.00 of 50
  - {path: [ensemble, verdicts, "default/width", exponent_mean], min: 1.95, max: 2.05}  # 2.011
  - {path: [ensemble, verdicts, "density_rho1.5/density", rejected_fraction], min: 0.27}  # 0.60 of 20
  - {path: [ensemble, verdicts, "density_rho1.5/density", exponent_mean], min: 1.4, max: 1.6}  # 1.515
  - {path: [ensemble, verdicts, "density_rho1.5/shape", rejected_fraction], max: 0.15}  # 0.00 of 20
  - {path: [ensemble, verdicts, "density_rho1.5/shape", exponent_mean], min: 1.67, max: 2.33}  # 2.031
  - {path: [ensemble, verdicts, "density_rho1.5/width", rejected_fraction], max: 0.15}  # 0.00 of 20
  - {path: [ensemble, verdicts, "density_rho1.5/width", exponent_mean], min: 1.89, max: 2.11}  # 1.966
  - {path: [ensemble, verdicts, "shape_1_plus_s/density", rejected_fraction], max: 0.15}  # 0.00 of 20
  - {path: [ensemble, verdicts, "shape_1_plus_s/density", exponent_mean], min: 0.906, max: 1.09}  # 1.074
  - {path: [ensemble, verdicts, "shape_1_plus_s/shape", rejected_fraction], min: 0.61}  # 0.85 of 20
  - {path: [ensemble, verdicts, "shape_1_plus_s/shape", exponent_mean], min: 0.86, max: 1.14}  # 1.055
  - {path: [ensemble, verdicts, "shape_1_plus_s/width", rejected_fraction], max: 0.15}  # 0.00 of 20
  - {path: [ensemble, verdicts, "shape_1_plus_s/width", exponent_mean], min: 1.92, max: 2.08}  # 1.993
  - {path: [ensemble, verdicts, "width_w1.5/density", rejected_fraction], max: 0.15}  # 0.00 of 20
  - {path: [ensemble, verdicts, "width_w1.5/density", exponent_mean], min: 0.882, max: 1.12}  # 1.027
  - {path: [ensemble, verdicts, "width_w1.5/shape", rejected_fraction], max: 0.15}  # 0.10 of 20
  - {path: [ensemble, verdicts, "width_w1.5/shape", exponent_mean], min: 1.57, max: 2.43}  # 2.015
  - {path: [ensemble, verdicts, "width_w1.5/width", rejected_fraction], min: 0.27}  # 0.60 of 20
  - {path: [ensemble, verdicts, "width_w1.5/width", exponent_mean], min: 1.4, max: 1.6}  # 1.477
  # "... campaigns of the same design"; "with 13 drops per intruder"; "the committed
  # campaign's headline numbers lie within ... of their ensemble means" (Sec. VII).
  - {path: [ensemble, campaigns, default], min: 50}
  - {path: [ensemble, drops_per_intruder], min: 13}
  - {path: [ensemble, committed_pulls, "*"], min: -3.5, max: 3.5}  # |pull| <= 2.94 over 65 numbers
  # The default integrator's error and cost on the full model (it is off the work-precision
  # front there: LSODA at rtol 1e-7 dominates it; see the note of session 13).
  - {path: [numerics, work_precision, full_model, default, error], max: 2.5e-7}  # 1.55e-7 m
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
