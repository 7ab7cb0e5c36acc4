#!/usr/bin/env bash
# Install Debian's Chromium, which tests/pipeline/test_site.py drives headless to load every page
# of the edition (site/), unless a Chromium is already on PATH. Without it that test is skipped
# (and fails under GRANULAR_IMPACT_NO_SKIP=1, as in CI, which runs this script first).
set -euo pipefail
if command -v chromium >/dev/null || command -v chromium-browser >/dev/null \
  || command -v google-chrome >/dev/null; then
  exit 0
fi
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-browser: installing chromium" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends chromium
