"""Shared fixtures: the repository's params, and the session's small repository: a copy of the
repository on the small campaign, synthesised and tracked once (``small_campaign``), then built
through every stage by ``dvc repro`` (``built_repo``). Helpers that are not fixtures live in
``tests/helpers.py``.

Under pytest-xdist the workers share that repository: whichever needs it first builds it, under
a file lock, and the others wait and read it. It is read-only for the tests: a test that changes
one of its files (a write through a hard link included) fails at teardown, named. Tests that
change data work on ``linked_copy`` / ``linked_repository`` copies.

With ``GRANULAR_IMPACT_NO_SKIP=1`` (CI sets it) a skipped test fails, naming why it would have
been skipped: in CI every prerequisite (TeX, ...) is installed, so a skip is a broken set-up
that would otherwise pass in silence.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from filelock import FileLock

import granular_impact
from granular_impact.checks.config import CheckParams
from tests.helpers import (
    ROOT,
    campaign_params,
    copy_repository,
    dvc,
    load_params,
    probe_env,
    write_params,
)

if Path(granular_impact.__file__).resolve().parents[1] != ROOT / "src":
    # An editable install of another checkout would test that checkout's code instead.
    raise ImportError(
        f"granular_impact is imported from {granular_impact.__file__}, not from {ROOT / 'src'}; "
        "run scripts/test.sh or put src on PYTHONPATH"
    )


NO_SKIP = os.environ.get("GRANULAR_IMPACT_NO_SKIP") == "1"

# Every dvc the tests start would leave a usage report in /tmp that its sender, offline, never
# removes.
os.environ["DVC_NO_ANALYTICS"] = "1"


def _fail_if_skipped(report: pytest.TestReport | pytest.CollectReport) -> None:
    if NO_SKIP and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else report.longrepr
        report.outcome = "failed"
        report.longrepr = f"skipped with GRANULAR_IMPACT_NO_SKIP=1: {reason}"


#: Files the session's tests share read-only: path -> (inode, size, mtime) when shared.
SHARED: dict[Path, tuple[int, int, int]] = {}


def _stamp(path: Path) -> tuple[int, int, int]:
    status = path.stat()
    return status.st_ino, status.st_size, status.st_mtime_ns


def share(folder: Path) -> None:
    """Record every file under ``folder`` as shared: changed by a test, it fails the test."""
    SHARED.update((path, _stamp(path)) for path in folder.rglob("*") if path.is_file())


def _changed_shared_files() -> list[str]:
    return [str(p) for p, stamp in SHARED.items() if not p.exists() or _stamp(p) != stamp]


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo) -> Iterator[None]:
    outcome = yield
    report = outcome.get_result()
    _fail_if_skipped(report)
    if call.when == "teardown" and (changed := _changed_shared_files()):
        for path in map(Path, changed):  # blamed once: later tests are judged from here on
            if path.exists():
                SHARED[path] = _stamp(path)
            else:
                del SHARED[path]
        report.outcome = "failed"
        report.longrepr = (
            f"{item.nodeid} changed files the session's tests share (work on linked_copy or "
            f"linked_repository instead): {', '.join(changed[:5])}"
        )


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector: pytest.Collector) -> Iterator[None]:
    outcome = yield
    _fail_if_skipped(outcome.get_result())


@pytest.fixture(scope="session")
def repo_params() -> CheckParams:
    """The repository's params: the virtual experiment's sections and the analysis'."""
    return load_params()


def _session_folder(factory: pytest.TempPathFactory) -> Path:
    """The base folder every xdist worker of this session sees (a worker's own is inside it)."""
    base = factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


def _once(factory: pytest.TempPathFactory, name: str, build: Callable[[], None]) -> None:
    """``build()`` once per session, by the first worker to ask; the others wait for it."""
    folder = _session_folder(factory)
    with FileLock(str(folder / f".{name}.lock")):
        if not (folder / f".{name}.done").exists():
            build()
            (folder / f".{name}.done").touch()


#: Outputs of the session's build that tests read.
BUILT_OUTPUTS = ("data", "reports", "paper", "metrics", "site")


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The small campaign, synthesised and tracked once per session by ``dvc repro track`` in
    the session's repository (``built_repo`` builds the rest there): its params (one file of
    both), raw folder, truth and tracks. The two stages run under the params probe of
    ``tests/code/params_probe``; what they read is in ``reads/<stage>.keys``."""
    folder = _session_folder(tmp_path_factory) / "small"

    def build() -> None:
        shutil.rmtree(folder, ignore_errors=True)  # what a failed attempt left
        repo = copy_repository(folder / "repo")
        (folder / "reads").mkdir()
        # The params checks first, outside the probe: they read every key of both files, which
        # the probe would put down to the stage that DVC ran them for.
        dvc(repo, "repro", "params", "virtual/dvc.yaml:virtual-params")
        for stage, target in (("synthesize", "virtual/dvc.yaml:synthesize"), ("track", "track")):
            done = dvc(repo, "repro", target, env=probe_env(folder / "reads" / f"{stage}.keys"))
            (folder / f"repro-{stage}.log").write_text(done.stdout + done.stderr)
        write_params(folder / "params.yaml", **campaign_params("small"))  # the repo's, in one

    _once(tmp_path_factory, "small", build)
    campaign = {
        "params": folder / "params.yaml",
        "raw": folder / "repo" / "data" / "raw",
        "truth": folder / "repo" / "data" / "truth",
        "tracks": folder / "repo" / "data" / "tracks",
        "reads": folder / "reads",
    }
    for name in ("raw", "truth", "tracks"):
        share(campaign[name])
    return campaign


@pytest.fixture(scope="session")
def built_repo(small_campaign: dict[str, Path], tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The session's repository on the small campaign, every stage built by ``dvc repro``.

    Read-only: tests that change it work on a ``linked_repository`` copy. What each build step
    printed (stdout, then stderr) is beside it, in ``repro-*.log``; its DVC cache is the one
    the session's other repository copies share (``copy_repository(..., cache=...)``).
    """
    repo = small_campaign["raw"].parents[1]

    def build() -> None:
        done = dvc(repo, "repro")
        (repo.parent / "repro-all.log").write_text(done.stdout + done.stderr)

    _once(tmp_path_factory, "built", build)
    for name in BUILT_OUTPUTS:
        share(repo / name)
    return repo
