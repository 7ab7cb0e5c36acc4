#!/usr/bin/env bash
# Rebuild the paper from the raw videos: environment, TeX, then every DVC stage.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/bootstrap.sh
# Params the stages would refuse are refused here, in one line, before the TeX install (within
# dvc repro, the stages `params` and `virtual-params` refuse them before any stage runs).
granular-impact check-params
scripts/install-tex.sh
export SOURCE_DATE_EPOCH=0 FORCE_SOURCE_DATE=1
# Stages start warm, forked from a server that has the libraries imported (pipeline/warm_start;
# it exits a minute after the last stage). GI_WARM_START= (empty) runs each stage cold.
export GI_WARM_START="${GI_WARM_START-${TMPDIR:-/tmp}/granular-impact-warm-$(id -u)}"
dvc repro "$@"
# DVC copies a stage's new outputs into its cache; linking them back keeps one copy of the
# ~7 GB of raw videos on disk instead of two.
dvc checkout --relink --quiet
# DVC records the params files as they are when a stage ends; the stages record what they read.
python -m granular_impact.pipeline.build_check params
