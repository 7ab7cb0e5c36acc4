# Each stage is a papermill-run notebook over library code in src/granular_impact.
# Executed notebooks go to reports/notebooks/ (not outputs: papermill stamps them with times).
# `--engine stage` (granular_impact.pipeline.notebook_engine) is papermill's nbclient engine with
# an immediate kernel stop at the end; it changes no output, so no stage lists it as a dependency.
stages:
  synthesize:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/synthesize.ipynb reports/notebooks/synthesize.ipynb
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
  track:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/track.ipynb reports/notebooks/track.ipynb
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
  kinematics:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/kinematics.ipynb reports/notebooks/kinematics.ipynb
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
  drag:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/drag.ipynb reports/notebooks/drag.ipynb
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
  collapse:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/collapse.ipynb reports/notebooks/collapse.ipynb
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
    metrics:
      - metrics/collapse.json:
          cache: false
  validation:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/validation.ipynb reports/notebooks/validation.ipynb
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
    metrics:
      - metrics/validation.json:
          cache: false
  numerics:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/numerics.ipynb reports/notebooks/numerics.ipynb
    deps:
      - notebooks/numerics.ipynb
      - data/raw/runs.csv
      - data/raw/videos
      - data/tracks
      - data/truth
      - src/granular_impact/analysis/collapse.py
      - src/granular_impact/analysis/config.py
      - src/granular_impact/analysis/drag.py
      - src/granular_impact/analysis/kinematics.py
      - src/granular_impact/analysis/tracking.py
      - src/granular_impact/checks/chain_accuracy.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/checks/numerics_report.py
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
      - smoothing.width_fraction
      - smoothing.fit_frames
      - smoothing.max_gap_frames
      - smoothing.stop_fit_s
      - drag
      - tracking.method
    outs:
      - paper/figures/numerics
    metrics:
      - metrics/numerics.json:
          cache: false
  virtual_settings:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/virtual_settings.ipynb reports/notebooks/virtual_settings.ipynb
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
      - physics.static_coefficient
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
    metrics:
      - metrics/virtual_experiment.json:
          cache: false
  figure_1:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_1.ipynb reports/notebooks/figure_1.ipynb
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
  figure_2:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_2.ipynb reports/notebooks/figure_2.ipynb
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
  figure_3:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_3.ipynb reports/notebooks/figure_3.ipynb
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
  figure_4:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_4.ipynb reports/notebooks/figure_4.ipynb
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
  figure_5:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_5.ipynb reports/notebooks/figure_5.ipynb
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
  figure_6:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_6.ipynb reports/notebooks/figure_6.ipynb
    deps:
      - notebooks/figure_6.ipynb
      - data/raw/runs.csv
      - data/drag
      - data/collapse/tip.csv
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
      - collapse.shape_target
      - collapse.shape_width_cm
    outs:
      - paper/figures/fig6.pdf
  figure_7:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_7.ipynb reports/notebooks/figure_7.ipynb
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
  figure_8:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_8.ipynb reports/notebooks/figure_8.ipynb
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
  figure_9:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/figure_9.ipynb reports/notebooks/figure_9.ipynb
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
  manuscript:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --engine stage --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/manuscript.ipynb reports/notebooks/manuscript.ipynb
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
      - metrics
      - src/granular_impact/analysis/config.py
      - src/granular_impact/checks/config.py
      - src/granular_impact/experiment/config.py
      - src/granular_impact/io/outputs.py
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
    outs:
      - paper/values.tex
      - paper/provenance.tex
      - paper/main.pdf

# Key curves for `dvc plots show` / `dvc plots diff` between experiments.
plots:
  - trajectory:
      template: linear
      x: t_s
      y:
        data/kinematics/sand_s0_w3.8_h90_1.csv: z_cm
  - velocity:
      template: linear
      x: t_s
      y:
        data/kinematics/sand_s0_w3.8_h90_1.csv: v_m_s
  - integral_of_drag:
      template: linear
      x: z_cm
      y:
        data/drag/sand_s0_w3.8.csv: int_h_kg
        data/drag/sand_s2.1_w3.8.csv: int_h_kg
        data/drag/couscous_s0_w3.8.csv: int_h_kg
  - stopping_depth:
      template: scatter
      x: K_i_J
      y:
        data/kinematics/summary.csv: z_stop_cm
  - shape_collapse:
      template: linear
      x: slope
      y:
        data/collapse/tip.csv: [h_plateau_kg_m, h_scaled_1_plus_s2_kg_m, h_scaled_with_tip_kg_m]
