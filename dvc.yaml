# Each stage is a papermill-run notebook over library code in src/granular_impact.
# Executed notebooks go to reports/notebooks/ (not outputs: papermill stamps them with times).
stages:
  synthesize:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/synthesize.ipynb reports/notebooks/synthesize.ipynb
    deps:
      - notebooks/synthesize.ipynb
      - src/granular_impact/accelerometer.py
      - src/granular_impact/camera.py
      - src/granular_impact/campaign.py
      - src/granular_impact/geometry.py
      - src/granular_impact/outputs.py
      - src/granular_impact/parallel.py
      - src/granular_impact/params.py
      - src/granular_impact/settings.py
      - src/granular_impact/photron.py
      - src/granular_impact/physics.py
      - src/granular_impact/synthesis.py
    params:
      - synthesize
      - campaigns
      - intruder
      - targets
      - physics
      - scatter
      - camera
      - accelerometer
    outs:
      - data/raw
      - data/truth
  track:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/track.ipynb reports/notebooks/track.ipynb
    deps:
      - notebooks/track.ipynb
      - data/raw
      - src/granular_impact/outputs.py
      - src/granular_impact/parallel.py
      - src/granular_impact/params.py
      - src/granular_impact/runs.py
      - src/granular_impact/settings.py
      - src/granular_impact/photron.py
      - src/granular_impact/tracking.py
    params:
      - tracking
    outs:
      - data/tracks
  kinematics:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/kinematics.ipynb reports/notebooks/kinematics.ipynb
    deps:
      - notebooks/kinematics.ipynb
      - data/raw/runs.csv
      - data/tracks
      - src/granular_impact/kinematics.py
      - src/granular_impact/outputs.py
      - src/granular_impact/params.py
      - src/granular_impact/runs.py
      - src/granular_impact/settings.py
    params:
      - smoothing
      - physics.g_m_s2
    outs:
      - data/kinematics
  drag:
    cmd: >-
      mkdir -p reports/notebooks &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/drag.ipynb reports/notebooks/drag.ipynb
    deps:
      - notebooks/drag.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - src/granular_impact/drag.py
      - src/granular_impact/outputs.py
      - src/granular_impact/params.py
      - src/granular_impact/runs.py
      - src/granular_impact/settings.py
    params:
      - drag
    outs:
      - data/drag
  collapse:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/collapse.ipynb reports/notebooks/collapse.ipynb
    deps:
      - notebooks/collapse.ipynb
      - data/raw/runs.csv
      - data/kinematics
      - data/drag
      - src/granular_impact/collapse.py
      - src/granular_impact/drag.py
      - src/granular_impact/outputs.py
      - src/granular_impact/params.py
      - src/granular_impact/runs.py
      - src/granular_impact/settings.py
    params:
      - collapse
      - physics.g_m_s2
    outs:
      - data/collapse
    metrics:
      - metrics/collapse.json:
          cache: false
  validation:
    cmd: >-
      mkdir -p reports/notebooks metrics &&
      papermill --cwd notebooks --log-output --no-progress-bar -k python3
      notebooks/validation.ipynb reports/notebooks/validation.ipynb
    deps:
      - notebooks/validation.ipynb
      - data/raw/runs.csv
      - data/truth
      - data/kinematics
      - data/drag
      - src/granular_impact/collapse.py
      - src/granular_impact/drag.py
      - src/granular_impact/outputs.py
      - src/granular_impact/validation.py
      - src/granular_impact/params.py
      - src/granular_impact/runs.py
      - src/granular_impact/settings.py
    params:
      - collapse
    metrics:
      - metrics/validation.json:
          cache: false
