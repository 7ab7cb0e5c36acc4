"""What the tests share besides fixtures: the repository's root, a params file with overrides,
the command line in a fresh interpreter, a stage notebook that must refuse, and a small copy of
the repository run by DVC."""

from __future__ import annotations

import hashlib
import json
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


#: A macro of values.tex with the comments above it that name its sources
#: (``values.source_lines``): (comments, macro, text).
MACRO = re.compile(r"((?:^% \w+: .*\n)*)^\\newcommand\{\\(\w+)\}\{(.*)\}$", re.MULTILINE)
#: The comments' key kinds (``values.Key``, ``ParamKey``, ``TableKey``), read here on their
#: own so that the tests resolve each key without the code that printed it.
REPORT_KEY = re.compile(
    r"(\w+)\.json (\S+)(?: (count|min|max|argmin)( of absolute values)?( of names)?"
    r"(?: of items (\S+) (.+?))?)? times (\S+), (.+)"
)
PARAM_KEY = re.compile(r"params\.yaml (\S+) times (\S+), (.+)")
TABLE_KEY = re.compile(
    r"table (\S+)(?: join (\S+))? column (\S+) (\w+)(?: where (.+?))? times (\S+), (.+)"
)
COMPARE = {"<": float.__lt__, "<=": float.__le__}


def _in_report(data: object, path: str) -> object:
    """The item at a dotted path; a name holding dots (``sand_s0_w3.8``) is the longest that
    is there."""
    parts = path.split(".") if path else []
    while parts:
        if isinstance(data, list):
            data, parts = data[int(parts[0])], parts[1:]
            continue
        n = next(n for n in range(len(parts), 0, -1) if ".".join(parts[:n]) in data)
        data, parts = data[".".join(parts[:n])], parts[n:]
    return data


def _report_value(match: re.Match, root: Path) -> object:
    report, path, reduce, absolute, names, op, operand = match.groups()[:7]
    data = json.loads((root / "reports" / "stages" / f"{report}.json").read_text())
    if not reduce:
        return _in_report(data, path)
    head, tail = path.split("*")
    mapping = _in_report(data, head.rstrip("."))
    if reduce == "argmin":
        held = {k: _in_report(v, tail.lstrip(".")) for k, v in mapping.items()}
        held = {k: v for k, v in held.items() if v is not None and not math.isnan(v)}
        return min(held, key=held.get) if held else None
    if names:
        items = list(mapping) if reduce == "count" else [float(k) for k in mapping]
    else:
        items = [_in_report(v, tail.lstrip(".")) for v in mapping.values()]
    items = [abs(v) if absolute else v for v in items if v is not None and v == v]
    if op:
        wanted = yaml.safe_load(operand)
        if op == "==":
            items = [v for v in items if v == wanted]
        elif op == "!=":
            items = [v for v in items if v != wanted]
        else:
            items = [v for v in items if COMPARE[op](float(v), float(wanted))]
    if reduce == "count":
        return len(items)
    return (min if reduce == "min" else max)(items) if items else None


def _table_value(match: re.Match, root: Path) -> object:
    table, join, column, reduce, where = match.groups()[:5]
    frame = pd.read_csv(root / table)
    if join:
        frame = frame.merge(pd.read_csv(root / join), on="run")
    if where:
        frame = frame.query(where, engine="python")
    if reduce == "count":
        return len(frame)
    if reduce == "distinct":
        return len(frame.drop_duplicates(column.split(",")))
    cells = frame[column]
    if reduce == "list":
        return cells.tolist()
    if reduce == "sorted":
        return sorted(set(cells))
    if cells.empty:
        return None
    if reduce == "first":
        return cells.iloc[0]
    if reduce == "reciprocal":
        return 1.0 / cells.iloc[0]
    return getattr(cells, reduce)()


def _shown(value: object, factor: float, form: str) -> str:
    """How values.tex prints a key's value: text with spaces for underscores, lists item by
    item, numbers times ``factor`` in ``form``, nothing measured as a dash."""
    if isinstance(value, str):
        return value.replace("_", " ")
    if isinstance(value, list):
        return ", ".join(_shown(v, factor, form) for v in value)
    if value is None or not math.isfinite(value):
        return "--"
    x = factor * float(value)
    if form == "scientific":
        mantissa, exponent = f"{x:.1e}".split("e")
        return f"{mantissa}\\times 10^{{{int(exponent)}}}"
    if form == "thousands":
        return f"{x:,.0f}".replace(",", "\\,")
    if form == "ceiling":
        return str(math.ceil(x))
    return f"{x:g}" if form == "general format" else f"{x:.{form.split()[0]}f}"


def source_text(key: str, root: Path) -> str:
    """What the key a values.tex comment names holds in the built repository ``root``
    (reports/stages/, params.yaml, the tables), as a macro prints it."""
    if match := PARAM_KEY.fullmatch(key):
        path, factor, form = match.groups()
        value = _in_report(yaml.safe_load((root / "params.yaml").read_text()), path)
    elif match := TABLE_KEY.fullmatch(key):
        value, factor, form = _table_value(match, root), *match.groups()[5:]
    elif match := REPORT_KEY.fullmatch(key):
        value, factor, form = _report_value(match, root), *match.groups()[7:]
    else:
        raise AssertionError(f"values.tex names no key kind the tests know: {key}")
    return _shown(value, float(factor), form)


def macro_sources(values_tex: str) -> dict[str, tuple[str, list[str]]]:
    """Each macro of ``values_tex``: its text and the comments above it, each without the
    leading ``% Name: `` (which must name that macro)."""
    out = {}
    for comments, macro, text in MACRO.findall(values_tex):
        lines = comments.splitlines()
        named = [line[2:].split(": ", 1) for line in lines]
        assert all(name == macro for name, _ in named), f"{macro}: comments {lines}"
        out[macro] = (text, [source for _, source in named])
    return out


def macros_off_their_sources(values_tex: str, root: Path) -> list[str]:
    """What is wrong with the sources of the macros of ``values_tex`` (the repository built at
    ``root``): a macro without a comment; a number macro whose text is not its key's value; a
    quoted key whose value is not in its clause's text; a clause with a digit that none of its
    quoted values and fixed pieces accounts for. Empty: every number traces to its own key."""
    wrong = []
    for macro, (text, sources) in macro_sources(values_tex).items():
        clause = ("decided by ", "quotes ", "fixed text ", "a constant of the text")
        direct = [s for s in sources if not s.startswith(clause)]
        if not sources:
            wrong.append(f"{macro}: no comment says where {text!r} comes from")
        for key in direct:
            if text != (held := source_text(key, root)):
                wrong.append(f"{macro}: printed {text!r}, its key {key} holds {held!r}")
        for key in (s.removeprefix("decided by ") for s in sources if s.startswith("decided")):
            source_text(key, root)  # a deciding key must exist
        if direct:
            continue
        rest = text
        for piece in (s.removeprefix("fixed text ") for s in sources if s.startswith("fixed")):
            rest = rest.replace(piece, " ", 1)
        for key in (s.removeprefix("quotes ") for s in sources if s.startswith("quotes ")):
            held = re.escape(source_text(key, root))
            rest, found = re.subn(rf"(?<![\d.]){held}(?![\d.])", " ", rest, count=1)
            if not found:
                wrong.append(f"{macro}: quotes {key}, whose value is not in {text!r}")
        if re.search(r"\d", rest):
            wrong.append(f"{macro}: {text!r} holds a number that no key it names gives")
    return wrong


def pairs_off_their_decimals(main_tex: str, values_tex: str) -> list[str]:
    """The value +- error pairs of ``main_tex`` (``\\A\\pm\\B``, also with ``\\B`` in
    ``\\virtualonly``) whose two macros end at different decimal places in ``values_tex``; a
    dash (nothing measured, as an error a campaign too small cannot give) has no place."""
    texts = {m: t for _, m, t in MACRO.findall(values_tex)}
    pairs = re.findall(r"\\([A-Za-z]+)(?:\\virtualonly\{)?\\pm\\([A-Za-z]+)", main_tex)

    def places(text: str) -> int:
        return len(text.partition(".")[2])

    return [
        f"{a} = {texts[a]} +- {b} = {texts[b]}"
        for a, b in sorted(set(pairs))
        if a in texts
        and b in texts
        and "--" not in (texts[a], texts[b])
        and places(texts[a]) != places(texts[b])
    ]
