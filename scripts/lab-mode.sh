#!/usr/bin/env bash
# Turn this repository into a lab's: the pipeline runs from data/raw alone. Removes the virtual
# experiment's stages (synthesize, virtual_settings and the checks that read data/truth,
# validation, numerics and stability) from dvc.yaml and dvc.lock, deletes what they wrote apart
# from data/raw, and sets manuscript.validation: false, so that the paper quotes only runs.csv
# and the analysis. Then track the recordings (`dvc add data/raw`, or `dvc import` / `dvc pull`
# them) and run `dvc repro`. Uses the dvc of .venv when there is one (scripts/bootstrap.sh builds it).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -x .venv/bin/dvc ]; then PATH="$PWD/.venv/bin:$PATH"; fi
dvc remove synthesize virtual_settings validation numerics stability
rm -rf data/truth data/validation paper/figures/numerics paper/figures/stability.tex
# Figure 6 draws the true tip terms beside the recovered ones only in the virtual build.
sed -i '/^ *- data\/validation\/tip.csv$/d' dvc.yaml
rm -f reports/stages/virtual_experiment.json reports/stages/validation.json \
  reports/stages/numerics.json reports/stages/stability.json
# The numerics tables (the collapse stage's fits.csv and stops.csv stay: a lab stage wrote them).
rm -f reports/tables/work_precision.csv reports/tables/tracker_timings.csv \
  reports/tables/chain_width.csv reports/tables/chain_frame_rate.csv \
  reports/tables/chain_runs.csv reports/tables/stability.csv
# The only key named `validation` at this depth is manuscript.validation.
sed -i 's/^\(  validation:\) true/\1 false/' params.yaml
if ! grep -q '^  validation: false' params.yaml; then
  echo "lab-mode: could not set manuscript.validation: false in params.yaml; set it by hand" >&2
  exit 1
fi
echo "lab-mode: the virtual experiment is out; now dvc add data/raw (or dvc pull) and dvc repro" >&2
