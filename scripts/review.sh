#!/usr/bin/env bash
# The reviewer's loop: a knob's values against their own baseline, as named DVC experiments in
# temporary folders (no committed file is modified), then one table of the knob beside the
# headline metrics it moves and the figures that changed. For example:
#   scripts/review.sh smoothing.width_fraction=0.02,0.03 --jobs 2
# Options: --campaign (small), --jobs (1), --name (review). granular_impact.pipeline.review.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/bootstrap.sh
granular-impact check-params
scripts/install-tex.sh
export SOURCE_DATE_EPOCH=0 FORCE_SOURCE_DATE=1
# Stages start warm, as in scripts/rebuild.sh (docs/pipeline.md, "Warm starts").
export GI_WARM_START="${GI_WARM_START-${TMPDIR:-/tmp}/granular-impact-warm-$(id -u)}"
exec python -m granular_impact.pipeline.review "$@"
