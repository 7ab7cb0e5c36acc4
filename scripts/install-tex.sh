#!/usr/bin/env bash
# Install the LaTeX toolchain the manuscript stage needs (latexmk, revtex4-1) and poppler's
# pdftotext and pdftoppm (the tests read the built PDF's text; the site renders the figures) from
# Debian's packages, unless they are already there.
set -euo pipefail
if command -v latexmk >/dev/null && kpsewhich revtex4-1.cls >/dev/null 2>&1 \
  && command -v pdftotext >/dev/null && command -v pdftoppm >/dev/null; then
  exit 0
fi
packages=(latexmk texlive-publishers texlive-latex-recommended texlive-latex-extra
          texlive-fonts-recommended texlive-science poppler-utils)
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
echo "install-tex: installing ${packages[*]}" >&2
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${packages[@]}"
