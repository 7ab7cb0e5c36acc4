#!/usr/bin/env bash
# After a build: the outputs were built with the params the locks record (a params file edited
# while a stage ran is caught), and every cache file the locks use hashes to its name (a
# corrupted cache file, which `dvc checkout` restores without a word, is caught). Exit 1 lists
# each mismatch. CI runs it after the rebuild; scripts/rebuild.sh runs the params half.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/bootstrap.sh
python -m granular_impact.pipeline.build_check params
python -m granular_impact.pipeline.build_check cache
