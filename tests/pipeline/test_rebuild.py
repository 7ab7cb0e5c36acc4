"""Two builds of the small campaign, made the two ways a reader can make them, and what each
stage reads of params.yaml.

Build A is `dvc repro` (the session's ``built_repo``, notebooks run in papermill's process by the
``inprocess`` engine). Build B runs every stage's notebook after tracking top to bottom in a
Jupyter kernel of the project (``granular-impact``), as a reviewer would, in the stages' order,
given only the output paths that dvc.yaml passes (without them a hand run writes into
scratch/). It starts from build A's recordings and tracks: the session synthesises and tracks
once, and the track notebook run in a kernel is compared with build A's tracks byte for byte in
``test_command_line.py``. Every DVC output of the two (executed notebooks aside) must be
byte-identical: the notebooks read the params.yaml values, and nothing depends on the engine or
the run.

Build B runs under ``tests/code/params_probe``, which records every params.yaml key each stage's
code reads (its kernel and the workers it forks), as build A's synthesis and tracking did: each
stage's ``params:`` in dvc.yaml must be exactly those keys, as its src deps must be exactly the
modules it imports (``tests/code/test_stage_deps.py``). A key missing from the list leaves stale
outputs when it is edited; one listed but not read re-runs the stage for nothing.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import nbformat
import pytest
import yaml
from nbclient import NotebookClient

from granular_impact.pipeline.code_deps import write_manifests
from tests.helpers import (
    copy_repository,
    linked_copy,
    notebook_stages,
    outputs_digest,
    probe_env,
)

#: Mappings of named entries read as a whole: the probe records the mapping itself.
MAPPINGS = (
    "targets",
    "campaigns",
    "beds",
    "numerics.runs",
    "numerics.groups",
    "ensemble.campaigns",
)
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
    "ensemble": {
        "drag.max_band_fraction": _BAND_ONLY,
        "collapse.min_energy_ratio": "compared only in a group with 3 distinct K_i or more",
    },
    "numerics": {"drag.max_band_fraction": _BAND_ONLY},
}

pytestmark = [
    pytest.mark.full,
    pytest.mark.skipif(
        shutil.which("latexmk") is None, reason="needs TeX (scripts/install-tex.sh)"
    ),
]


#: Stages that run a module of the package (``python -m ...``), not a notebook, each after
#: the notebooks whose outputs it reads (the site is not compared).
MODULE_STAGES = {"params", "virtual-params", "plot_data", "virtual_plot_data"}
#: Stages whose outputs build B takes from build A (hard links): the session synthesises and
#: tracks the small campaign once, under the params probe (``small_campaign``).
TAKEN_FROM_A = {"synthesize": ("data/raw", "data/truth"), "track": ("data/tracks",)}


def _read_keys(log: Path, repo: Path) -> set[tuple[str, str]]:
    """(params file relative to ``repo``, dotted key) for each line of a probe's log."""
    lines = log.read_text().splitlines() if log.exists() else []
    return {
        (str(Path(file).relative_to(repo)), key)
        for file, key in (line.split("\t") for line in lines)
    }


@pytest.fixture(scope="module")
def by_hand(
    built_repo: Path, small_campaign: dict, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[tuple[Path, dict]]:
    """Build B, and the params keys each stage read, as (params file, dotted key)."""
    base = tmp_path_factory.mktemp("hand")
    repo = copy_repository(base / "repo", cache=built_repo / ".dvc" / "cache")
    for lock in ("dvc.lock", "virtual/dvc.lock"):  # the locks a checkout carries
        shutil.copy2(built_repo / lock, repo / lock)
    for outputs in TAKEN_FROM_A.values():
        for out in outputs:
            linked_copy(built_repo / out, repo / out)
    # What the `code` stages write (no notebook): the manifests the stages depend on, the
    # site's module's among them (the modules its command names after the two folders).
    for folder, stage, yaml_file in (
        ("notebooks", "code", "dvc.yaml"),
        ("virtual/notebooks", "virtual-code", "virtual/dvc.yaml"),
    ):
        out = repo / "data" / "code" / ("lab" if folder == "notebooks" else "virtual")
        cmd = yaml.safe_load((repo / yaml_file).read_text())["stages"][stage]["cmd"]
        modules = tuple(cmd.split("code_deps", 1)[1].split()[2:])
        write_manifests(repo / folder, out, repo / "src", modules)
    logs = base / "params-reads"
    logs.mkdir()
    reads = {
        stage: _read_keys(small_campaign["reads"] / f"{stage}.keys", built_repo)
        for stage in TAKEN_FROM_A
    }
    for stage in notebook_stages(repo):
        if stage.name in TAKEN_FROM_A:
            continue
        notebook = repo / stage.notebook
        nb = nbformat.read(notebook, as_version=4)
        # The output paths dvc.yaml passes, in a cell after the parameters cell (papermill's way).
        passed = re.findall(r"-p (\w+) (\S+)", stage.cmd)
        cell = nbformat.v4.new_code_cell("\n".join(f"{k} = {v!r}" for k, v in passed))
        at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
        nb.cells.insert(at + 1, cell)
        log = logs / f"{stage.name}.keys"
        with pytest.MonkeyPatch.context() as env:
            for name, value in probe_env(log).items():
                env.setenv(name, value)
            NotebookClient(nb, kernel_name="granular-impact", timeout=600).execute(
                cwd=str(notebook.parent)
            )
        reads[stage.name] = _read_keys(log, repo)
    # The stages that run a module after the notebooks': the params stamps and the plots'
    # copies (the committed ones are the paper campaign's).
    for yaml_file in ("dvc.yaml", "virtual/dvc.yaml"):
        stages = yaml.safe_load((repo / yaml_file).read_text())["stages"]
        for name in MODULE_STAGES.intersection(stages):
            cmds = stages[name]["cmd"]
            for cmd in [cmds] if isinstance(cmds, str) else cmds:
                subprocess.run([sys.executable, *shlex.split(cmd)[1:]], cwd=repo, check=True)
    yield repo, reads
    shutil.rmtree(base)


def test_hand_run_notebooks_rebuild_the_same_bytes(built_repo: Path, by_hand) -> None:
    # Papermill and a kernel stamp the executed notebooks differently; the site (no notebook,
    # not run by hand) renders them.
    executed = ("reports/notebooks/", "site/")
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
