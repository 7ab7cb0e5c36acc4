"""Shared fixtures: the repository's params, a small campaign synthesised once per session, and a
small copy of the repository built by ``dvc repro``. Helpers that are not fixtures live in
``tests/helpers.py``.

With ``GRANULAR_IMPACT_NO_SKIP=1`` (CI sets it) a skipped test fails, naming why it would have
been skipped: in CI every prerequisite (TeX, ...) is installed, so a skip is a broken set-up
that would otherwise pass in silence.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import papermill
import pytest

import granular_impact
from granular_impact.checks.config import CheckParams
from tests.helpers import ROOT, copy_repository, dvc, load_params, write_params

if Path(granular_impact.__file__).resolve().parents[1] != ROOT / "src":
    # An editable install of another checkout would test that checkout's code instead.
    raise ImportError(
        f"granular_impact is imported from {granular_impact.__file__}, not from {ROOT / 'src'}; "
        "run scripts/test.sh or put src on PYTHONPATH"
    )


NO_SKIP = os.environ.get("GRANULAR_IMPACT_NO_SKIP") == "1"


def _fail_if_skipped(report: pytest.TestReport | pytest.CollectReport) -> None:
    if NO_SKIP and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"skipped with GRANULAR_IMPACT_NO_SKIP=1: {reason}"


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    outcome = yield
    _fail_if_skipped(outcome.get_result())


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Iterator[None]:
    outcome = yield
    _fail_if_skipped(outcome.get_result())


@pytest.fixture(scope="session")
def repo_params() -> CheckParams:
    """The repository's params: the virtual experiment's sections and the analysis'."""
    return load_params()


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The small campaign, synthesised by running the stage's notebook as DVC would."""
    base = tmp_path_factory.mktemp("small")
    params_path = write_params(base / "params.yaml", synthesize={"campaign": "small"})
    out = base / "executed.ipynb"
    papermill.execute_notebook(
        str(ROOT / "virtual" / "notebooks" / "synthesize.ipynb"),
        str(out),
        kernel_name="granular-impact",
        cwd=str(ROOT / "virtual" / "notebooks"),
        progress_bar=False,
        parameters={
            "params_path": str(params_path),
            "virtual_params_path": str(params_path),
            "raw_dir": str(base / "raw"),
            "truth_dir": str(base / "truth"),
        },
    )
    yield {"params": params_path, "raw": base / "raw", "truth": base / "truth", "notebook": out}
    shutil.rmtree(base, ignore_errors=True)


@pytest.fixture(scope="session")
def built_repo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the repository on the small campaign, every stage built by ``dvc repro``.

    Tests that change it work on a copy (``shutil.copytree(built_repo, ..., symlinks=True)``).
    What the build printed (stdout, then stderr) is kept beside it, in ``repro.log``.
    """
    repo = copy_repository(tmp_path_factory.mktemp("built") / "repo")
    done = dvc(repo, "repro")
    (repo.parent / "repro.log").write_text(done.stdout + done.stderr)
    return repo
