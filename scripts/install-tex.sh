#!/usr/bin/env bash
# Install the LaTeX toolchain the manuscript stage needs (latexmk, revtex4-1) from Debian's
# packages, unless it is already there.
set -euo pipefail
if command -v latexmk >/dev/null && kpsewhich revtex4-1.cls >/dev/null 2>&1; then
  exit 0
fi
packages=(latexmk texlive-publishers texlive-latex-recommended texlive-latex-extra
          texlive-fonts-recommended texlive-science)
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-tex: installing ${packages[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${packages[@]}"
