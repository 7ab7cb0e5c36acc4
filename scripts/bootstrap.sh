#!/usr/bin/env bash
# Create or refresh the project's virtual environment (.venv) from the exact pins in
# requirements.lock, with JupyterLab (the package's notebooks extra) and the notebooks' kernel
# (granular-impact), then put it first on PATH. Sourced by scripts/rebuild.sh and scripts/test.sh.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
python_bin="$(command -v python3.11 || command -v python3)"
# 3.11.5 at least: some pins in requirements.lock (soupsieve) require it; Debian 12 ships 3.11.2.
if ! "$python_bin" -c 'import sys; sys.exit(not (3, 11, 5) <= sys.version_info[:3] < (3, 12))'; then
  echo "bootstrap: Python 3.11.5 or a later 3.11 is required, found" \
    "$("$python_bin" --version 2>&1) at $python_bin" >&2
  exit 1
fi
stamp="$venv/.requirements.sha256"
wanted="$(cat "$root/requirements.lock" "$root/pyproject.toml" | sha256sum | cut -d' ' -f1)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$wanted" ]; then
  echo "bootstrap: installing the pinned environment into $venv" >&2
  "$python_bin" -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$root/requirements.lock"
  # --no-deps: requirements.lock pins every dependency, the notebooks extra's too.
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
    -e "$root[notebooks]"
  # The project's kernel, inside the venv (--sys-prefix): Jupyter started from .venv/bin, and
  # the notebooks' kernelspec, run this Python and no other.
  "$venv/bin/python" -m ipykernel install --sys-prefix --name granular-impact \
    --display-name "Python (granular-impact)" >/dev/null
  echo "$wanted" > "$stamp"
fi
export PATH="$venv/bin:$PATH"
export VIRTUAL_ENV="$venv"
