#!/usr/bin/env bash
# Run the test suite in the pinned environment, over one pytest-xdist worker per core.
#   scripts/test.sh          the fast tier: every module's unit tests and one end-to-end build
#   scripts/test.sh --full   every test (CI): second builds, hostile inputs, fuzzing besides
# Other arguments go to pytest (a path or -k selects within the tier).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/bootstrap.sh
tier=(-m "not full")
if [ "${1:-}" = "--full" ]; then
  tier=()
  shift
fi
ruff check .
# --dist loadfile: a test file's module fixtures (a second build, a lab's tree) are made once.
python -m pytest -n auto --dist loadfile "${tier[@]}" "$@"
