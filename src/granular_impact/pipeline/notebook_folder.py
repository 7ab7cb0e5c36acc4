"""The working folder of a stage's notebook: its own folder, wherever it was started from.

A notebook's paths (``../params.yaml``, ``-p tracks_dir ../data/tracks``) count from the folder
that holds it, as Jupyter and dvc.yaml's ``papermill --cwd`` run it. Papermill run by hand starts
the kernel where it was called (``papermill notebooks/kinematics.ipynb out.ipynb`` from the
repository's root), so each notebook's first cell calls :func:`enter` with its folder.
"""

from __future__ import annotations

import os
from pathlib import Path


def enter(folder: str) -> None:
    """Make ``folder`` (the notebook's, relative to the root of the DVC repository holding the
    working directory) the working directory; outside a DVC repository, leave it.

    It prints and returns nothing: the executed copy, a stage output, must not hold the
    machine's absolute paths."""
    here = Path.cwd()
    # The root as params.record_of_reads finds it: the folder with .dvc.
    root = next((p for p in (here, *here.parents) if (p / ".dvc").is_dir()), None)
    if root is not None and (root / folder).is_dir():
        os.chdir(root / folder)
