"""Two builds of the small campaign from clean, made the two ways a reader can make them, and
what each stage reads of params.yaml.

Build A is `dvc repro` (the session's ``built_repo``, notebooks run in papermill's process by the
``inprocess`` engine). Build B runs every stage's notebook top to bottom in a Jupyter kernel of
the project (``granular-impact``), as a reviewer would, in the stages' order, given only the
output paths that dvc.yaml passes (without them a hand run writes into scratch/). Every DVC
output of the two (executed notebooks aside) must be byte-identical: the notebooks read the
params.yaml values, and nothing depends on the engine or the run.

Build B runs under ``tests/code/params_probe``, which records every params.yaml key each stage's
code reads (its kernel and the workers it forks): each stage's ``params:`` in dvc.yaml must be
exactly those keys, as its src deps must be exactly the modules it imports
(``tests/code/test_stage_deps.py``). A key missing from the list leaves stale outputs when it is
edited; one listed but not read re-runs the stage for nothing.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import nbformat
import pytest
import yaml
from nbclient import NotebookClient

from granular_impact.pipeline.code_deps import write_manifests
from tests.helpers import ROOT, copy_repository, notebook_stages, outputs_digest

PROBE = ROOT / "tests" / "code" / "params_probe"
#: Mappings of named entries read as a whole: the probe records the mapping itself.
MAPPINGS = ("targets", "campaigns", "numerics.runs", "numerics.groups")
#: Keys a stage reads only on data the small campaign does not have, so listed but not read
#: here (stage -> key -> why).
_BAND_ONLY = (
    "compared only where int h dz has a band; the small campaign's two-run groups have none"
)
READ_ON_OTHER_DATA = {
    "collapse": {
        "collapse.min_energy_ratio": "compared only in a group with 3 distinct K_i or more; "
        "the small campaign's have 2",
    },
    "drag": {"drag.max_band_fraction": _BAND_ONLY},
    "numerics": {"drag.max_band_fraction": _BAND_ONLY},
}

pytestmark = pytest.mark.skipif(
    shutil.which("latexmk") is None, reason="needs TeX (scripts/install-tex.sh)"
)


@pytest.fixture(scope="module")
def by_hand(built_repo: Path, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    """Build B, and the params keys each stage read, as (params file, dotted key)."""
    repo = copy_repository(tmp_path_factory.mktemp("hand"))
    for lock in ("dvc.lock", "virtual/dvc.lock"):  # the locks a checkout carries
        shutil.copy2(built_repo / lock, repo / lock)
    # What the `code` stages write (no notebook): the manifests the stages depend on.
    for folder in ("notebooks", "virtual/notebooks"):
        out = repo / "data" / "code" / ("lab" if folder == "notebooks" else "virtual")
        write_manifests(repo / folder, out, repo / "src")
    logs = tmp_path_factory.mktemp("params-reads")
    reads = {}
    for stage in notebook_stages(repo):
        notebook = repo / stage.notebook
        nb = nbformat.read(notebook, as_version=4)
        # The output paths dvc.yaml passes, in a cell after the parameters cell (papermill's way).
        passed = re.findall(r"-p (\w+) (\S+)", stage.cmd)
        cell = nbformat.v4.new_code_cell("\n".join(f"{k} = {v!r}" for k, v in passed))
        at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
        nb.cells.insert(at + 1, cell)
        log = logs / f"{stage.name}.keys"
        with pytest.MonkeyPatch.context() as env:
            env.setenv(
                "PYTHONPATH",
                os.pathsep.join(filter(None, [str(PROBE), os.environ.get("PYTHONPATH")])),
            )
            env.setenv("GRANULAR_IMPACT_PARAMS_LOG", str(log))
            NotebookClient(nb, kernel_name="granular-impact", timeout=600).execute(
                cwd=str(notebook.parent)
            )
        lines = log.read_text().splitlines() if log.exists() else []
        reads[stage.name] = {
            (str(Path(file).relative_to(repo)), key)
            for file, key in (line.split("\t") for line in lines)
        }
    return repo, reads


def test_hand_run_notebooks_rebuild_the_same_bytes(built_repo: Path, by_hand) -> None:
    executed = "reports/notebooks/"  # papermill and a kernel stamp them differently
    built = {k: v for k, v in outputs_digest(built_repo).items() if not k.startswith(executed)}
    hand = {k: v for k, v in outputs_digest(by_hand[0]).items() if not k.startswith(executed)}
    assert built.keys() == hand.keys()
    differing = [path for path in built if built[path] != hand[path]]
    assert not differing, f"the notebooks run by hand differ from dvc repro in {differing}"


def listed_keys(entries: list[str], raw: dict) -> set[str]:
    """The dotted leaf keys of a params file that a stage's ``params:`` entries name (a mapping
    section stands for itself)."""
    keys = set()
    for entry in entries:
        if entry.split(".")[0] in MAPPINGS:
            keys.add(entry)
            continue
        node = raw
        for part in entry.split("."):
            node = node[part]
        todo = [(entry, node)]
        while todo:
            key, node = todo.pop()
            if isinstance(node, dict) and key not in MAPPINGS:
                todo.extend((f"{key}.{k}", v) for k, v in node.items())
            else:
                keys.add(key)
    return keys


def test_each_stage_lists_the_params_it_reads(by_hand) -> None:
    repo, reads = by_hand
    problems = []
    for stage in notebook_stages(repo):
        listed = {
            (file, key)
            for file, entries in stage.params.items()
            for key in listed_keys(entries, yaml.safe_load((repo / file).read_text()))
        }
        read = reads[stage.name]
        other_data = {("params.yaml", key) for key in READ_ON_OTHER_DATA.get(stage.name, {})}
        if read - listed:
            problems.append(f"{stage.name}: reads but does not list {sorted(read - listed)}")
        if listed - read - other_data:
            unread = sorted(listed - read - other_data)
            problems.append(f"{stage.name}: lists but does not read {unread}")
    assert not problems, "\n".join(problems)
