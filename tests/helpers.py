"""What the tests share besides fixtures: the repository's root, a params file with overrides,
the command line in a fresh interpreter, a stage notebook that must refuse, and a small copy of
the repository run by DVC."""

from __future__ import annotations

import hashlib
import math
import os
import re
import resource
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import papermill
import pytest
import yaml

from granular_impact.checks import config as checks_config
from granular_impact.checks.config import CheckParams

ROOT = Path(__file__).resolve().parents[1]
DVC = str(Path(sys.executable).with_name("dvc"))
#: What scripts/rebuild.sh sets for reproducible PDFs, and this interpreter's folder first on
#: PATH, where the stages' commands (python, papermill) are found as scripts/bootstrap.sh puts
#: them (a pytest started without the environment activated).
REBUILD_ENV = {
    **os.environ,
    "SOURCE_DATE_EPOCH": "0",
    "FORCE_SOURCE_DATE": "1",
    "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")]),
}


#: Put on PYTHONPATH, records the params keys a process reads (its docstring says how).
PARAMS_PROBE = ROOT / "tests" / "code" / "params_probe"

#: The repository's two params files: the lab's, and the virtual experiment's.
LAB_PARAMS = ROOT / "params.yaml"
VIRTUAL_PARAMS = ROOT / "virtual" / "params.yaml"


def write_params(path: Path, **overrides: dict) -> Path:
    """One params file holding every section of the repository's two (each loader finds its
    sections in it), with some sections' keys replaced."""
    path.write_text(LAB_PARAMS.read_text() + VIRTUAL_PARAMS.read_text())
    return edit_yaml(path, **overrides)


def load_params(path: Path | None = None) -> CheckParams:
    """Every section the checks read (the virtual experiment's and the analysis'), from the
    repository's two params files or from one file that holds both (``write_params``)."""
    return checks_config.load(path or VIRTUAL_PARAMS, path or LAB_PARAMS)


#: Address space (bytes) for memory probes: a valid run of the small campaign needs under 600 MiB;
#: every blow-up the probes provoke needed gigabytes before its size was checked.
MEMORY_LIMIT = 2**30


def run_cli(
    *args: str, cwd: Path | None = None, memory_limit: int | None = None
) -> subprocess.CompletedProcess:
    """``granular-impact ARGS`` in a fresh interpreter, as a user would run it.

    With ``memory_limit`` its address space is capped (``RLIMIT_AS``), so that a command trying
    to allocate more fails at once instead of swapping the machine; one BLAS thread keeps the
    baseline small.
    """

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))

    return subprocess.run(
        [sys.executable, "-m", "granular_impact.pipeline.cli", *map(str, args)],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        preexec_fn=limit if memory_limit else None,
    )


def campaign_params(campaign: str) -> dict[str, dict]:
    """virtual/params.yaml overrides that run ``campaign``; on the small one the numerics report
    uses a coarse grid (the tests check reproducibility there, not its numbers)."""
    overrides: dict[str, dict] = {"synthesize": {"campaign": campaign}}
    if campaign == "small":
        overrides["numerics"] = {
            "methods": ["RK45", "DOP853"],
            "rtols": [1.0e-6, 1.0e-8],
            "width_fractions": [0.02, 0.025],
            "subsets": 2,
        }
    return overrides


def edit_yaml(path: Path, **overrides: dict) -> Path:
    """The params file at ``path`` with some sections' keys replaced (comments are lost)."""
    raw = yaml.safe_load(path.read_text())
    for section, values in overrides.items():
        raw[section].update(values)
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def copy_repository(
    dest: Path, campaign: str = "small", virtual: bool = True, cache: Path | None = None
) -> Path:
    """The repository's own files (no data) in a fresh git repository at ``dest``, with
    ``synthesize.campaign`` set to ``campaign``; without the virtual/ folder (a lab's tree) if
    not ``virtual``. Its DVC cache is ``cache`` if given (copies share the session's), and its
    outputs are hard links into the cache, not second copies."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        if not virtual and name.startswith("virtual/"):
            continue
        if (ROOT / name).is_file():  # a file deleted but not yet staged is still listed
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    if virtual:
        edit_yaml(dest / "virtual" / "params.yaml", **campaign_params(campaign))
    for command in (["init", "-q"], ["add", "-A"]):
        subprocess.run(["git", *command], cwd=dest, check=True)
    link_into_cache(dest, cache)
    return dest


def link_into_cache(repo: Path, cache: Path | None) -> None:
    """``repo``'s outputs as hard links into its DVC cache, ``cache`` if given (a folder its
    copies share) or its own."""
    local = "[cache]\n    type = hardlink\n" + (f"    dir = {cache}\n" if cache else "")
    (repo / ".dvc" / "config.local").write_text(local)


#: Files at least this large are hard-linked by ``linked_copy`` (videos, stills); smaller ones
#: (runs.csv, headers, tracks), which tests edit with ordinary writes, are copied.
LINK_FROM_BYTES = 2**20


def linked_copy(
    source: Path,
    dest: Path,
    edited: tuple[str, ...] = (),
    under: tuple[str, ...] = ("",),
    skip: tuple[str, ...] = (),
) -> Path:
    """``source``'s tree at ``dest`` without the folders ``skip`` (relative to ``source``), its
    large files under one of the folders ``under`` (relative, with a trailing slash)
    hard-linked, every other file copied.

    A hard link is the file itself: writing into it in place (``os.truncate``, ``r+``) would
    change the session's shared data for every later test, so a large file the test edits is
    named in ``edited`` (relative paths) and copied. Replacing or deleting a file is safe.
    """

    def place(src: str, dst: str) -> None:
        name = Path(src).relative_to(source).as_posix()
        linked = name not in edited and any(name.startswith(folder) for folder in under)
        if linked and os.path.getsize(src) >= LINK_FROM_BYTES:
            os.link(src, dst)
        else:
            shutil.copyfile(src, dst)  # writable, whatever the mode of the source

    def skipped(folder: str, names: list[str]) -> set[str]:
        return {n for n in names if (Path(folder) / n).relative_to(source).as_posix() in skip}

    shutil.copytree(source, dest, symlinks=True, copy_function=place, ignore=skipped)
    return dest


def linked_repository(source: Path, dest: Path) -> Path:
    """A copy of a built repository that shares its DVC cache and whose data are hard links
    (``linked_copy``): DVC replaces what it rewrites there, while its own databases, the locks
    and the paper's build files, written in place, are copies."""
    linked_copy(source, dest, under=("data/",), skip=(".dvc/cache",))
    link_into_cache(dest, source / ".dvc" / "cache")
    return dest


def dvc(
    repo: Path, *args: str, check: bool = True, env: dict[str, str] | None = None
) -> subprocess.CompletedProcess:
    """``dvc ARGS`` in ``repo`` with the environment scripts/rebuild.sh sets (and ``env``)."""
    done = subprocess.run(
        [DVC, *args],
        cwd=repo,
        env={**REBUILD_ENV, **(env or {})},
        capture_output=True,
        text=True,
        check=False,
    )
    if check and done.returncode != 0:
        raise AssertionError(f"dvc {' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")
    return done


def probe_env(log: Path) -> dict[str, str]:
    """The environment under which every Python process appends the params keys it reads to
    ``log`` (``PARAMS_PROBE``)."""
    path = os.pathsep.join(filter(None, [str(PARAMS_PROBE), os.environ.get("PYTHONPATH")]))
    return {"PYTHONPATH": path, "GRANULAR_IMPACT_PARAMS_LOG": str(log)}


def outputs_digest(repo: Path) -> dict[str, str]:
    """sha256 of every file of every output recorded in ``repo``'s dvc.lock files, by path."""
    digests = {}
    outs = [
        out
        for lock in (repo / "dvc.lock", repo / "virtual" / "dvc.lock")
        if lock.exists()
        for stage in yaml.safe_load(lock.read_text())["stages"].values()
        for out in stage.get("outs", [])
    ]
    for out in outs:
        path = repo / out["path"]
        for file in sorted(path.rglob("*")) if path.is_dir() else [path]:
            if file.is_file():
                digest = hashlib.sha256(file.read_bytes()).hexdigest()
                digests[str(file.relative_to(repo))] = digest
    return digests


@dataclass(frozen=True)
class NotebookStage:
    """A stage of the repository's dvc.yaml files that runs a notebook, as DVC resolves it."""

    name: str  # the stage's name in its dvc.yaml
    cmd: str
    notebook: str  # relative to the repository
    deps: list[str]  # paths relative to the repository
    params: dict[str, list[str]]  # params file (relative to the repository) -> keys listed


def notebook_stages(repo: Path = ROOT) -> list[NotebookStage]:
    """Every notebook stage of ``repo`` (its dvc.yaml and virtual/dvc.yaml), in an order DVC
    could run them."""
    import networkx as nx
    from dvc.dependency.param import ParamsDependency
    from dvc.repo import Repo

    stages = []
    with Repo(str(repo)) as dvc_repo:
        for stage in reversed(list(nx.topological_sort(dvc_repo.index.graph))):
            # A list of commands (virtual_plot_data) runs modules, not a notebook.
            found = isinstance(stage.cmd, str) and re.search(r"(\S+\.ipynb) ", stage.cmd)
            if not found:
                continue
            params = {
                str(Path(d.def_path)): list(d.params)
                for d in stage.deps
                if isinstance(d, ParamsDependency)
            }
            deps = [
                str(Path(d.fs_path).relative_to(repo))
                for d in stage.deps
                if not isinstance(d, ParamsDependency)
            ]
            stages.append(NotebookStage(stage.name, stage.cmd, found.group(1), deps, params))
    return stages


#: The intruders' mass (kg) and gravity (m/s^2) of the exact tracks below.
MASS = 0.101
G = 9.81


def write_track(path: Path, t: np.ndarray, z_m: np.ndarray, quality=None) -> Path:
    """A track CSV as the tracker writes it, at 0.04 cm/px."""
    pd.DataFrame(
        {
            "frame": np.arange(t.size),
            "t_s": t,
            "z_px": z_m * 2500,
            "z_cm": z_m * 100,
            "quality": quality if quality is not None else "ok",
        }
    ).to_csv(path, index=False)
    return path


def constant_drag_track(v_i: float, t_i: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Exact track of constant f and b (eqs. 3 and 4), impact at t_i, 30 kHz."""
    f, b = 6.0, 2.0
    t = np.arange(-0.003, 0.1, 1 / 30000) + 1e-9
    z = np.empty_like(t)
    before = t < t_i
    tau = t[before] - t_i
    z[before] = v_i * tau + 0.5 * G * tau**2
    c = (f - MASS * G) / b
    w = b * np.sqrt(c) / MASS
    t_stop = np.arctan(v_i / np.sqrt(c)) / w
    z_stop = MASS / (2 * b) * np.log(1 + v_i**2 / c)
    tau = np.minimum(t[~before] - t_i, t_stop)
    z[~before] = MASS / b * np.log(np.cos(w * (t_stop - tau)) / np.cos(w * t_stop))
    return t, z, {"t_stop": t_stop, "z_stop": z_stop}


def run_stage_refused(
    stage: str, tmp_path: Path, **parameters: str
) -> papermill.PapermillExecutionError:
    """Execute the stage's notebook (the lab's, or the virtual experiment's) as dvc does; it
    must fail, and its error is returned."""
    folder = ROOT / "notebooks"
    if not (folder / f"{stage}.ipynb").exists():
        folder = ROOT / "virtual" / "notebooks"
    with pytest.raises(papermill.PapermillExecutionError) as info:
        papermill.execute_notebook(
            str(folder / f"{stage}.ipynb"),
            str(tmp_path / f"{stage}.ipynb"),
            kernel_name="granular-impact",
            cwd=str(folder),
            progress_bar=False,
            parameters=parameters,
        )
    assert "\n" not in info.value.evalue, "the refusal must be one line"
    return info.value


#: A values.tex comment naming the metric key of the macro below it (``values.Key.describe``).
KEY_COMMENT = re.compile(
    r"^% (\w+): (\w+)\.json (\S+) times (\S+), (\d+ decimals|general format)\n"
    r"\\newcommand\{\\(\w+)\}\{(.*)\}$",
    re.MULTILINE,
)


def keyed_macros_off_their_keys(values_tex: str, reports: dict[str, dict]) -> list[str]:
    """The macros of ``values_tex`` whose text is not their named key's value (in ``reports``,
    by report name) times its factor, rounded to its decimals or in Python's general format
    ("--" where the key holds null or NaN), each with what it printed and what the key holds;
    also a comment naming another macro than the one below it. Empty: every keyed macro prints
    exactly its key."""
    wrong = []
    for named, report, path, factor, form, macro, text in KEY_COMMENT.findall(values_tex):
        value = reports[report]
        for part in path.split("."):
            value = value[int(part)] if isinstance(value, list) else value[part]
        spec = "g" if form == "general format" else f".{form.split()[0]}f"
        if named != macro:
            wrong.append(f"{named}: its key's comment sits above {macro}")
        elif value is None or not math.isfinite(value):
            if text != "--":
                wrong.append(f"{macro}: printed {text}, its key {path} holds {value}")
        elif text != f"{float(factor) * value:{spec}}":
            wrong.append(f"{macro}: printed {text}, {report}.json {path} = {value} x {factor}")
    return wrong
