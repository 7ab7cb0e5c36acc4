"""A build right after a full one does nothing (two clean builds giving the same bytes is
tests/test_rebuild.py, and CI rebuilds the paper campaign against the committed dvc.lock); the
build printed a few lines per stage and no warning; its metrics are plain numbers.

On a copy of the repository running the small campaign through every stage of dvc.yaml, so a
stage added later is covered without editing this test.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import yaml

from granular_impact.pipeline import build_check
from tests.helpers import dvc, notebook_stages


def test_repro_after_a_full_build_does_nothing(built_repo: Path) -> None:
    locks = [built_repo / "dvc.lock", built_repo / "virtual" / "dvc.lock"]
    before = [lock.read_bytes() for lock in locks]
    done = dvc(built_repo, "repro")
    assert "Running stage" not in done.stdout, done.stdout
    assert json.loads(dvc(built_repo, "status", "--json").stdout) == {}
    assert [lock.read_bytes() for lock in locks] == before


def test_the_build_matches_its_locks_and_cache(built_repo: Path) -> None:
    """Every stage recorded the params it read, and they are the lock's; every cache file the
    locks name hashes to its name."""
    locks = [built_repo / "dvc.lock", built_repo / "virtual" / "dvc.lock"]
    for lock in locks:
        for name, stage in yaml.safe_load(lock.read_text())["stages"].items():
            for out in (o["path"] for o in stage.get("outs", []) if o["path"].endswith(".ipynb")):
                metadata = json.loads((built_repo / out).read_text())["metadata"]
                read = metadata["granular_impact"]["params_read"]
                assert bool(read) == bool(stage.get("params")), (name, read)
    assert build_check.params_mismatches(built_repo, locks) == []
    assert build_check.cache_mismatches(built_repo, locks) == []


def test_repro_prints_a_few_lines_per_stage_and_no_warning(built_repo: Path) -> None:
    """Warnings, tables and figures go to the executed notebooks, not the terminal."""
    # The session builds in steps (synthesis and tracking first), each logged apart.
    logs = sorted(built_repo.parent.glob("repro-*.log"))
    log = [line for path in logs for line in path.read_text().splitlines()]
    output = [line for line in log if not line.startswith("> ")]  # not DVC's echo of a command
    noisy = [line for line in output if re.search(r"WARNING|Warning|Executing Cell", line)]
    assert not noisy, noisy
    stages = [stage.name for stage in notebook_stages(built_repo)]
    # DVC's "Running stage", the command, "Updating lock file", a blank line; the stage's time,
    # a progress bar; and DVC's closing advice, once per step. The two `code` stages print
    # DVC's lines only, `site` one line more.
    limit = 6 * len(stages) + 4 * 3 + 6 * len(logs)
    assert len([line for line in log if line.strip()]) <= limit, "\n".join(log)
    for name in stages:
        assert any(re.fullmatch(rf"{name}: \d+ cells in [0-9.]+ s", line) for line in log), name


def test_metrics_are_finite_numbers_under_plain_keys(built_repo: Path) -> None:
    """What `dvc metrics show` and `dvc exp show` read: flat, numbers only, keys without spaces
    or dots, a handful of them."""
    stages = yaml.safe_load((built_repo / "dvc.yaml").read_text())["stages"]
    files = [next(iter(m)) for s in stages.values() for m in s.get("metrics", [])]
    assert files, "no stage declares a metric"
    count = 0
    for name in files:
        metrics = json.loads((built_repo / name).read_text())
        for key, value in metrics.items():
            assert re.fullmatch(r"[A-Za-z0-9_]+", key), f"{name}: key {key!r}"
            assert type(value) in (int, float) and math.isfinite(value), (
                f"{name}: {key} = {value!r}"
            )
        count += len(metrics)
    assert 0 < count <= 20
