# Each stage is a papermill-run notebook over library code in src/granular_impact.
# `--engine inprocess` (granular_impact.pipeline.notebook_engine) runs the cells in papermill's
# own process, with no kernel to start; it changes no output, so no stage lists it as a
# dependency. The stage's output paths are passed with -p: a notebook run by hand writes into
# the git-ignored scratch/ instead. The executed copy (reports/notebooks/, no timings in it) is
# an output of its stage, so that `dvc checkout` restores the one that goes with the data.
stages:
  synthesize:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/synthesize.ipynb reports/notebooks/synthesize.ipynb
      -p raw_dir ../data/raw -p truth_dir ../data/truth
    deps:
      - notebooks/synthesize.ipynb
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/accelerometer.py
      - src/granular_impact/experiment/camera.py
      - src/granular_impact/experiment/campaign.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/experiment/forces.py
      - src/granular_impact/experiment/scene.py
      - src/granular_impact/experiment/synthesis.py
      - src/granular_impact/geometry.py
      - src/granular_impact/io/memory.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/photron.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/pipeline/workers.py
      - src/granular_impact/schema.py
    params:
      - constants
      - synthesize
      - campaigns
      - intruder
      - targets
      - physics
      - scatter
      - camera
      - scene
      - accelerometer
    outs:
      - data/raw
      - data/truth
      - reports/notebooks/synthesize.ipynb
  track:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/track.ipynb reports/notebooks/track.ipynb
      -p tracks_dir ../data/tracks
    deps:
      - notebooks/track.ipynb
      - data/raw
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/preview.py
      - src/granular_impact/analysis/tracking.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/memory.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/photron.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/pipeline/workers.py
      - src/granular_impact/schema.py
    params:
      - tracking
    outs:
      - data/tracks
      - reports/notebooks/track.ipynb
  kinematics:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/kinematics.ipynb reports/notebooks/kinematics.ipynb
      -p kinematics_dir ../data/kinematics
    deps:
      - notebooks/kinematics.ipynb
      - data/raw/runs.csv
      - data/tracks
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/kinematics.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/pipeline/workers.py
      - src/granular_impact/schema.py
    params:
      - smoothing
      - constants.g_m_s2
    outs:
      - data/kinematics
      - reports/notebooks/kinematics.ipynb
  drag:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/drag.ipynb reports/notebooks/drag.ipynb
      -p drag_dir ../data/drag
    deps:
      - notebooks/drag.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/drag.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - drag
    outs:
      - data/drag
      - reports/notebooks/drag.ipynb
  collapse:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/collapse.ipynb reports/notebooks/collapse.ipynb
      -p collapse_dir ../data/collapse -p report_path ../reports/stages/collapse.json
      -p tables_dir ../reports/tables
    deps:
      - notebooks/collapse.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - data/drag
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse
      - constants.g_m_s2
    outs:
      - data/collapse
      - reports/notebooks/collapse.ipynb
      - reports/stages/collapse.json:
          cache: false
      - reports/tables/fits.csv:
          cache: false
      - reports/tables/stops.csv:
          cache: false
  validation:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/validation.ipynb reports/notebooks/validation.ipynb
      -p report_path ../reports/stages/validation.json -p validation_dir ../data/validation
    deps:
      - notebooks/validation.ipynb
      - data/raw/runs.csv
      - data/tracks
      - data/truth
      - data/kinematics
      - data/drag
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/checks/validation.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.shape_target
      - collapse.shape_width_cm
      - collapse.tip_slope
      - collapse.width_target
      - collapse.width_slope
      - collapse.density_slope
      - collapse.density_width_cm
    outs:
      - data/validation
      - reports/notebooks/validation.ipynb
      - reports/stages/validation.json:
          cache: false
  numerics:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/numerics.ipynb reports/notebooks/numerics.ipynb
      -p out_dir ../paper/figures/numerics -p report_path ../reports/stages/numerics.json
      -p tables_dir ../reports/tables
    deps:
      - notebooks/numerics.ipynb
      - benchmarks/results/timings.json
      - data/raw/runs.csv
      - data/tracks
      - data/truth
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/drag.py
      - src/granular_impact/analysis/kinematics.py
      - src/granular_impact/checks/chain_accuracy.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/checks/numerics_report.py
      - src/granular_impact/checks/validation.py
      - src/granular_impact/checks/work_precision.py
      - src/granular_impact/experiment/accelerometer.py
      - src/granular_impact/experiment/camera.py
      - src/granular_impact/experiment/campaign.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/experiment/forces.py
      - src/granular_impact/experiment/scene.py
      - src/granular_impact/experiment/synthesis.py
      - src/granular_impact/geometry.py
      - src/granular_impact/io/memory.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/photron.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/pipeline/workers.py
      - src/granular_impact/schema.py
    params:
      - numerics
      - constants
      - physics
      - intruder.mass_kg
      - targets
      - campaigns
      - scatter
      - camera.frame_rate_hz
      - camera.shutter_s
      - camera.pretrigger_s
      - camera.record_after_impact_s
      - camera.rest_after_stop_s
      - camera.max_record_after_impact_s
      - synthesize.campaign
      - synthesize.seed
      - synthesize.fluctuations
      - synthesize.scatter
      - smoothing.fit_frames
      - smoothing.max_gap_frames
      - smoothing.stop_fit_s
      - drag
    outs:
      - paper/figures/numerics
      - reports/notebooks/numerics.ipynb
      - reports/stages/numerics.json:
          cache: false
      - reports/tables/work_precision.csv:
          cache: false
      - reports/tables/tracker_timings.csv:
          cache: false
      - reports/tables/chain_width.csv:
          cache: false
      - reports/tables/chain_frame_rate.csv:
          cache: false
      - reports/tables/chain_runs.csv:
          cache: false
  stability:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/stability.ipynb reports/notebooks/stability.ipynb
      -p tex_path ../paper/figures/stability.tex -p report_path ../reports/stages/stability.json
      -p table_path ../reports/tables/stability.csv
    deps:
      - notebooks/stability.ipynb
      - data/raw/runs.csv
      - data/raw/videos
      - data/tracks
      - data/truth
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/drag.py
      - src/granular_impact/analysis/kinematics.py
      - src/granular_impact/analysis/tracking.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/checks/stability.py
      - src/granular_impact/checks/validation.py
      - src/granular_impact/checks/work_precision.py
      - src/granular_impact/experiment/accelerometer.py
      - src/granular_impact/experiment/camera.py
      - src/granular_impact/experiment/campaign.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/experiment/forces.py
      - src/granular_impact/experiment/scene.py
      - src/granular_impact/experiment/synthesis.py
      - src/granular_impact/geometry.py
      - src/granular_impact/io/memory.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/photron.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/pipeline/workers.py
      - src/granular_impact/schema.py
    params:
      - numerics.runs
      - constants
      - physics.drag_coefficient
      - physics.tip_coefficient
      - physics.tip_min_slope
      - physics.bearing_factor
      - physics.static_saturation_cm
      - physics.cone_friction
      - physics.container_depth_cm
      - physics.floor_stiffness_n_m
      - physics.floor_damping_n_s_m
      - physics.integrator
      - physics.rtol
      - physics.atol_m
      - intruder.mass_kg
      - targets
      - camera.frame_rate_hz
      - synthesize.campaign
      - smoothing.width_fraction
      - smoothing.fit_frames
      - smoothing.max_gap_frames
      - smoothing.stop_fit_s
      - drag.dz_cm
      - drag.kp_cutoff
      - drag.min_relative_dk
      - drag.h_smoothing_cm
      - drag.taper_cm
      - drag.min_runs
      - tracking.method
    outs:
      - paper/figures/stability.tex
      - reports/notebooks/stability.ipynb
      - reports/stages/stability.json:
          cache: false
      - reports/tables/stability.csv:
          cache: false
  virtual_settings:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/virtual_settings.ipynb reports/notebooks/virtual_settings.ipynb
      -p report_path ../reports/stages/virtual_experiment.json
    deps:
      - notebooks/virtual_settings.ipynb
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/experiment/settings.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - targets
      - physics.drag_coefficient
      - physics.tip_coefficient
      - physics.tip_min_slope
      - physics.bearing_factor
      - physics.static_saturation_cm
      - physics.cone_friction
      - physics.fluctuation_amplitude
      - physics.correlation_grains
      - physics.container_depth_cm
      - scatter.packing_rel
      - scatter.tilt_deg
      - scatter.surface_cm
      - camera.bit_depth
      - camera.roi_width_px
      - camera.flicker_rel
      - camera.flicker_hz
      - camera.vignetting
      - camera.prnu_rel
      - camera.hot_pixels
      - scene.ejecta_count
      - scene.shake_px
      - scene.shake_hz
      - accelerometer.full_scale_g
      - accelerometer.bandwidth_hz
      - accelerometer.sample_rate_hz
      - collapse.shape_target
      - collapse.shape_width_cm
    outs:
      - reports/notebooks/virtual_settings.ipynb
      - reports/stages/virtual_experiment.json:
          cache: false
  figure_1:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_1.ipynb reports/notebooks/figure_1.ipynb
      -p output ../paper/figures/fig1.pdf
    deps:
      - notebooks/figure_1.ipynb
      - data/raw/runs.csv
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/geometry.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig1_setup.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.shape_target
      - collapse.shape_width_cm
    outs:
      - paper/figures/fig1.pdf
      - reports/notebooks/figure_1.ipynb
  figure_2:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_2.ipynb reports/notebooks/figure_2.ipynb
      -p output ../paper/figures/fig2.pdf
    deps:
      - notebooks/figure_2.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/figures/fig2_dynamics.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/schema.py
    outs:
      - paper/figures/fig2.pdf
      - reports/notebooks/figure_2.ipynb
  figure_3:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_3.ipynb reports/notebooks/figure_3.ipynb
      -p output ../paper/figures/fig3.pdf
    deps:
      - notebooks/figure_3.ipynb
      - data/raw/runs.csv
      - data/raw/accel
      - data/kinematics
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig3_accelerometer.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - constants.g_m_s2
    outs:
      - paper/figures/fig3.pdf
      - reports/notebooks/figure_3.ipynb
  figure_4:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_4.ipynb reports/notebooks/figure_4.ipynb
      -p output ../paper/figures/fig4.pdf
    deps:
      - notebooks/figure_4.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - data/collapse/fits.csv
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig4_shape_stops.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.shape_target
      - collapse.shape_width_cm
      - figures.trajectory_height_cm
      - constants.g_m_s2
    outs:
      - paper/figures/fig4.pdf
      - reports/notebooks/figure_4.ipynb
  figure_5:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_5.ipynb reports/notebooks/figure_5.ipynb
      -p output ../paper/figures/fig5.pdf
    deps:
      - notebooks/figure_5.ipynb
      - data/raw/runs.csv
      - data/kinematics/summary.csv
      - data/drag
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig5_pairs.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - drag.kp_cutoff
      - figures.pairs_target
      - figures.pairs_slope
      - figures.pairs_width_cm
    outs:
      - paper/figures/fig5.pdf
      - reports/notebooks/figure_5.ipynb
  figure_6:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_6.ipynb reports/notebooks/figure_6.ipynb
      -p output ../paper/figures/fig6.pdf
    deps:
      - notebooks/figure_6.ipynb
      - data/raw/runs.csv
      - data/drag
      - data/collapse/tip.csv
      - data/validation/tip.csv
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig6_shape_drag.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - manuscript.validation
      - collapse.shape_target
      - collapse.shape_width_cm
    outs:
      - paper/figures/fig6.pdf
      - reports/notebooks/figure_6.ipynb
  figure_7:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_7.ipynb reports/notebooks/figure_7.ipynb
      -p output ../paper/figures/fig7.pdf
    deps:
      - notebooks/figure_7.ipynb
      - data/raw/runs.csv
      - data/drag
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig7_width.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.width_target
      - collapse.width_slope
    outs:
      - paper/figures/fig7.pdf
      - reports/notebooks/figure_7.ipynb
  figure_8:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_8.ipynb reports/notebooks/figure_8.ipynb
      -p output ../paper/figures/fig8.pdf
    deps:
      - notebooks/figure_8.ipynb
      - data/raw/runs.csv
      - data/kinematics/summary.csv
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig8_density_stops.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.density_slope
      - collapse.density_width_cm
      - collapse.plateau_energy_j
    outs:
      - paper/figures/fig8.pdf
      - reports/notebooks/figure_8.ipynb
  figure_9:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/figure_9.ipynb reports/notebooks/figure_9.ipynb
      -p output ../paper/figures/fig9.pdf
    deps:
      - notebooks/figure_9.ipynb
      - data/raw/runs.csv
      - data/drag
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/figures/fig9_density_drag.py
      - src/granular_impact/manuscript/figures/provenance.py
      - src/granular_impact/manuscript/figures/selection.py
      - src/granular_impact/manuscript/figures/style.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - collapse.density_slope
      - collapse.density_width_cm
    outs:
      - paper/figures/fig9.pdf
      - reports/notebooks/figure_9.ipynb
  manuscript:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine inprocess --log-level WARNING --no-progress-bar --cwd notebooks
      -k granular-impact notebooks/manuscript.ipynb reports/notebooks/manuscript.ipynb
      -p paper_dir ../paper -p summary_path ../metrics/summary.json
    deps:
      - notebooks/manuscript.ipynb
      - paper/main.tex
      - paper/references.bib
      - paper/figures
      - data/raw/runs.csv
      - data/kinematics/summary.csv
      - data/drag/summary.csv
      - data/collapse/fits.csv
      - data/collapse/tip.csv
      - reports/stages
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
      - src/granular_impact/io/runs.py
      - src/granular_impact/io/tables.py
      - src/granular_impact/manuscript/build.py
      - src/granular_impact/manuscript/config.py
      - src/granular_impact/manuscript/values.py
      - src/granular_impact/params.py
      - src/granular_impact/schema.py
    params:
      - manuscript.validation
      - collapse.shape_target
      - smoothing.width_fraction
      - smoothing.stop_fit_s
      - smoothing.max_gap_frames
      - drag
      - collapse.plateau_energy_j
      - collapse.min_energy_ratio
      - collapse.density_slope
      - collapse.density_width_cm
      - collapse.shape_width_cm
      - collapse.tip_slope
      - collapse.width_slope
      - collapse.width_target
    outs:
      - paper/values.tex
      - paper/provenance.tex
      - paper/main.pdf
      - reports/notebooks/manuscript.ipynb
    metrics:
      - metrics/summary.json:
          cache: false

# Key curves for `dvc plots show` / `dvc plots diff` between experiments. Where the y axis is a
# depth, it points down (z grows into the bed): the templates in .dvc/plots/ are DVC's own
# `linear` and `scatter` with the y scale reversed, the scatter coloured by target and cone
# slope (the `target_slope` column of reports/tables/stops.csv).
plots:
  - trajectory:
      title: "Depth of the flat intruder in sand (90 cm drop)"
      template: depth_linear
      x: t_s
      x_label: "t after impact (s)"
      y_label: "z, downward (cm)"
      y:
        data/kinematics/sand_s0_w3.8_h90_1.csv: z_cm
  - velocity:
      title: "Velocity of the flat intruder in sand (90 cm drop)"
      template: linear
      x: t_s
      x_label: "t after impact (s)"
      y_label: "v, downward (m/s)"
      y:
        data/kinematics/sand_s0_w3.8_h90_1.csv: v_m_s
  - integral_of_drag:
      title: "Integral of h dz per intruder and target"
      template: linear
      x: z_cm
      x_label: "z, downward (cm)"
      y_label: "int h dz (kg)"
      y:
        data/drag/sand_s0_w3.8.csv: int_h_kg
        data/drag/sand_s2.1_w3.8.csv: int_h_kg
        data/drag/couscous_s0_w3.8.csv: int_h_kg
  - stopping_depth:
      title: "Stopping depth against impact energy, by target and cone slope"
      template: depth_scatter_grouped
      x: K_i_J
      x_label: "K_i (J)"
      y_label: "z_stop, downward (cm)"
      y:
        reports/tables/stops.csv: z_stop_cm
  - shape_collapse:
      title: "Plateau drag against cone slope: raw, / (1 + s^2), with the tip term"
      template: linear
      x: slope
      x_label: "cone slope s"
      y_label: "h (kg/m)"
      y:
        data/collapse/tip.csv: [h_plateau_kg_m, h_scaled_1_plus_s2_kg_m, h_scaled_with_tip_kg_m]
