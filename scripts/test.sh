#!/usr/bin/env bash
# Run the test suite in the pinned environment (arguments go to pytest).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
source scripts/bootstrap.sh
ruff check .
python -m pytest "$@"
