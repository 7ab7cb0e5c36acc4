# The virtual experiment (stage synthesize: the recordings a lab would have, in data/raw, and
# the truth, in data/truth) and the checks that read its truth. A lab deletes this folder. The
# stages run from the repository's root (wdir: ..), so their paths are the lab pipeline's;
# `params:` keys without a file are the lab's params.yaml, the rest virtual/params.yaml.
vars:
  - papermill: >-
      mkdir -p reports/notebooks && python -m granular_impact.pipeline.warm_start papermill
      --engine inprocess --log-level WARNING
      --no-progress-bar --cwd virtual/notebooks -k granular-impact
stages:
  virtual-code:
    wdir: ..
    cmd: >-
      python -m granular_impact.pipeline.code_deps virtual/notebooks data/code/virtual
      granular_impact.pipeline.cli granular_impact.manuscript.plot_data
    deps: [src/granular_impact, virtual/notebooks]
    outs: [data/code/virtual]
  # The stages' own checks of both params files and of the references between them, before any
  # stage here runs (so before every lab stage too, all downstream of data/raw): see the lab's
  # stage `params`.
  virtual-params:
    wdir: ..
    cmd: >-
      python -m granular_impact.pipeline.cli check-params params.yaml virtual/params.yaml
      --stamp reports/params/virtual.txt
    deps: [params.yaml, virtual/params.yaml, data/code/virtual/cli.txt]
    outs:
      - reports/params/virtual.txt: {cache: false}
  synthesize:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/synthesize.ipynb reports/notebooks/synthesize.ipynb
      -p raw_dir ../../data/raw -p truth_dir ../../data/truth
    deps: [reports/params/virtual.txt, virtual/notebooks/synthesize.ipynb,
      data/code/virtual/synthesize.txt]
    params:
      - constants
      - virtual/params.yaml: [synthesize, campaigns, intruder, targets, physics, beds, scatter,
          camera, scene, accelerometer]
    outs: [data/raw, data/truth, reports/notebooks/synthesize.ipynb]
  validation:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/validation.ipynb reports/notebooks/validation.ipynb
      -p report_path ../../reports/stages/validation.json
      -p tip_path ../../reports/stages/validation_tip.csv
    deps:
      - reports/params/virtual.txt
      - virtual/notebooks/validation.ipynb
      - data/code/virtual/validation.txt
      - data/raw/runs.csv
      - data/tracks
      - data/truth
      - data/kinematics
      - data/drag
    params: # the families of the collapse stage, not its fits' settings
      [collapse.shape_target, collapse.shape_width_cm, collapse.tip_slope, collapse.width_target,
       collapse.width_slope, collapse.density_slope, collapse.density_width_cm]
    outs:
      - reports/notebooks/validation.ipynb
      - reports/stages/validation.json
      - reports/stages/validation_tip.csv
  numerics:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/numerics.ipynb reports/notebooks/numerics.ipynb
      -p out_dir ../../paper/figures/numerics -p report_path ../../reports/stages/numerics.json
      -p tables_dir ../../reports/tables
    deps:
      - reports/params/virtual.txt
      - virtual/notebooks/numerics.ipynb
      - data/code/virtual/numerics.txt
      - benchmarks/results/timings.json
      - data/raw/runs.csv
      - data/tracks
      - data/truth
    params: # the chain sweeps its own windows (no smoothing.width_fraction); the runs it replays
      - params.yaml: [constants, drag, smoothing.fit_frames, smoothing.max_gap_frames,
          smoothing.resume_tolerance_cm, smoothing.stop_fit_s]
      - virtual/params.yaml: [numerics, physics, beds, intruder.mass_kg, targets, campaigns,
          scatter, synthesize.campaign, synthesize.bed, synthesize.seed, synthesize.fluctuations, synthesize.scatter,
          camera.frame_rate_hz, camera.shutter_s, camera.max_record_s]
    outs:
      - paper/figures/numerics
      - reports/notebooks/numerics.ipynb
      - reports/stages/numerics.json
      - reports/tables/work_precision.csv
      - reports/tables/tracker_timings.csv
      - reports/tables/chain_width.csv
      - reports/tables/chain_frame_rate.csv
      - reports/tables/chain_runs.csv
  stability:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/stability.ipynb reports/notebooks/stability.ipynb
      -p tex_path ../../paper/figures/stability.tex
      -p report_path ../../reports/stages/stability.json
      -p table_path ../../reports/tables/stability.csv
    deps:
      - reports/params/virtual.txt
      - virtual/notebooks/stability.ipynb
      - data/code/virtual/stability.txt
      - data/raw/runs.csv
      - data/raw/videos
      - data/tracks
      - data/truth
    params: # the cases analyse at the lab's settings
      - params.yaml: [constants, tracking.method, smoothing.width_fraction, smoothing.fit_frames,
          smoothing.max_gap_frames, smoothing.resume_tolerance_cm, smoothing.stop_fit_s, drag.dz_cm,
          drag.kp_cutoff, drag.min_relative_dk, drag.h_smoothing_cm, drag.taper_cm, drag.min_runs]
      - virtual/params.yaml: [numerics.runs, intruder.mass_kg, targets, camera.frame_rate_hz,
          synthesize.campaign, synthesize.bed, beds, physics.reference_width_cm,
          physics.reference_density_g_cm3, physics.drag_coefficient, physics.tip_coefficient,
          physics.tip_min_slope, physics.static_saturation_cm,
          physics.cone_friction, physics.container_depth_cm, physics.floor_stiffness_n_m,
          physics.floor_damping_n_s_m, physics.integrator, physics.rtol, physics.atol_m]
    outs:
      - paper/figures/stability.tex
      - reports/notebooks/stability.ipynb
      - reports/stages/stability.json
      - reports/tables/stability.csv
  ensemble:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/ensemble.ipynb reports/notebooks/ensemble.ipynb
      -p table_path ../../reports/tables/ensemble.csv -p beds_path ../../reports/tables/beds.csv
      -p report_path ../../reports/stages/ensemble.json -p tex_path ../../paper/figures/beds.tex
    deps:
      - reports/params/virtual.txt
      - virtual/notebooks/ensemble.ipynb
      - data/code/virtual/ensemble.txt
      - reports/stages/collapse.json
      - data/collapse/tip.csv
      - reports/stages/validation.json
    params: # the replay runs the lab's analysis on the virtual experiment's drops, every bed
      - params.yaml: [constants, smoothing.width_fraction, smoothing.fit_frames,
          smoothing.stop_fit_s, drag, collapse]
      - virtual/params.yaml: [ensemble, beds, synthesize.campaign, synthesize.fluctuations,
          synthesize.scatter, campaigns, intruder.mass_kg, intruder.marker_height_cm,
          intruder.body_height_cm, intruder.band_clearance_cm, targets, physics, scatter,
          camera.frame_rate_hz, camera.cm_per_px, camera.shutter_s, camera.trigger_gate_cm,
          camera.pretrigger_s, camera.min_record_s, camera.rest_after_stop_s,
          camera.record_step_s, camera.max_record_s, camera.roi_width_px, camera.roi_margin_px,
          camera.bed_rows_px, scene.shake_px, scene.shake_hz, scene.shake_decay_s]
    outs:
      - reports/notebooks/ensemble.ipynb
      - reports/tables/ensemble.csv
      - reports/tables/beds.csv
      - reports/stages/ensemble.json
      - paper/figures/beds.tex
  virtual_settings:
    wdir: ..
    cmd: >-
      ${papermill} virtual/notebooks/virtual_settings.ipynb
      reports/notebooks/virtual_settings.ipynb
      -p report_path ../../reports/stages/virtual_experiment.json
    deps: [reports/params/virtual.txt, virtual/notebooks/virtual_settings.ipynb,
      data/code/virtual/virtual_settings.txt]
    params:
      - params.yaml: [collapse.shape_target, collapse.shape_width_cm, constants.g_m_s2]
      - virtual/params.yaml: [targets, synthesize.bed, beds, intruder.mass_kg,
          physics.reference_width_cm, physics.reference_density_g_cm3,
          physics.drag_coefficient, physics.tip_coefficient,
          physics.tip_min_slope, physics.static_saturation_cm,
          physics.cone_friction, physics.fluctuation_amplitude, physics.correlation_grains,
          physics.container_depth_cm, scatter.packing_rel, scatter.tilt_deg, scatter.surface_cm,
          camera.bit_depth, camera.trigger_gate_cm, camera.roi_width_px, camera.flicker_rel, camera.flicker_hz,
          camera.vignetting, camera.prnu_rel, camera.hot_pixels, scene.ejecta_count,
          scene.shake_px, scene.shake_hz, accelerometer.full_scale_g,
          accelerometer.bandwidth_hz, accelerometer.sample_rate_hz]
    outs:
      - reports/notebooks/virtual_settings.ipynb
      - reports/stages/virtual_experiment.json
  # The columns of the plots below, in files git tracks (see the lab's stage plot_data).
  virtual_plot_data:
    wdir: ..
    cmd:
      - >-
        python -m granular_impact.manuscript.plot_data data/kinematics/sand_s0_w3.8_h90_1.csv
        reports/plots/kinematics/sand_s0_w3.8_h90_1.csv t_s z_cm v_m_s a_m_s2
      - >-
        python -m granular_impact.manuscript.plot_data data/drag/sand_s0_w3.8.csv
        reports/plots/drag/sand_s0_w3.8.csv z_cm int_h_kg
      - >-
        python -m granular_impact.manuscript.plot_data data/drag/sand_s2.1_w3.8.csv
        reports/plots/drag/sand_s2.1_w3.8.csv z_cm int_h_kg
      - >-
        python -m granular_impact.manuscript.plot_data data/drag/couscous_s0_w3.8.csv
        reports/plots/drag/couscous_s0_w3.8.csv z_cm int_h_kg
    deps:
      - data/code/virtual/plot_data.txt
      - data/kinematics/sand_s0_w3.8_h90_1.csv
      - data/drag/sand_s0_w3.8.csv
      - data/drag/sand_s2.1_w3.8.csv
      - data/drag/couscous_s0_w3.8.csv
    outs:
      - reports/plots/kinematics/sand_s0_w3.8_h90_1.csv: {cache: false}
      - reports/plots/drag/sand_s0_w3.8.csv: {cache: false}
      - reports/plots/drag/sand_s2.1_w3.8.csv: {cache: false}
      - reports/plots/drag/couscous_s0_w3.8.csv: {cache: false}

# Curves of named virtual runs and groups, to compare experiments (paths from this folder).
plots:
  - trajectory:
      title: "Depth of the flat intruder in sand (90 cm drop)"
      template: depth_linear
      x: t_s
      x_label: "t after impact (s)"
      y_label: "z, downward (cm)"
      y:
        ../reports/plots/kinematics/sand_s0_w3.8_h90_1.csv: z_cm
  - velocity:
      title: "Velocity of the flat intruder in sand (90 cm drop)"
      template: marked_linear
      x: t_s
      x_label: "t after impact (s)"
      y_label: "v, downward (m/s)"
      y:
        ../reports/plots/kinematics/sand_s0_w3.8_h90_1.csv: v_m_s
  - acceleration:
      title: "Acceleration of the flat intruder in sand (90 cm drop)"
      template: marked_linear
      x: t_s
      x_label: "t after impact (s)"
      y_label: "a, downward (m/s^2)"
      y:
        ../reports/plots/kinematics/sand_s0_w3.8_h90_1.csv: a_m_s2
  - integral_of_drag:
      title: "Integral of h dz per intruder and target"
      template: marked_linear
      x: z_cm
      x_label: "z, downward (cm)"
      y_label: "int h dz (kg)"
      y:
        ../reports/plots/drag/sand_s0_w3.8.csv: int_h_kg
        ../reports/plots/drag/sand_s2.1_w3.8.csv: int_h_kg
        ../reports/plots/drag/couscous_s0_w3.8.csv: int_h_kg
