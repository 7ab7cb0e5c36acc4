"""Where the seconds of a smoothing edit go: every stage it re-runs, under cProfile.

Usage: python benchmarks/profile_edit.py [--width W] [--keep] [--repo PATH] [--top N]
       python benchmarks/profile_edit.py --report DIR   (the report again, from a --keep folder)

In a scratch copy of ``--repo`` (default: this repository; made and built on the small campaign
with ``rebuild.py``'s helpers, in a temporary folder removed at the end unless ``--keep``), builds
everything once, then:

1. sets ``smoothing.width_fraction`` to ``--width`` (default 0.03) and runs `dvc repro` with DVC
   itself under cProfile and, through a ``papermill`` wrapper first on PATH, each stage's papermill
   process under cProfile too (the ``inprocess`` engine runs the notebook's cells in that
   process, so the profile holds the cells' work; a stage's worker processes are seen as waiting);
2. sets the width back and runs `dvc repro --no-run-cache` without profiling: the same stages,
   the wall times of an ordinary edit (cProfile slows Python-heavy code).

It prints, per stage, the unprofiled wall time (DVC's "Running stage" to the next), the
profiled papermill process and its cells, the profile's time by category (CSV parsing, PDF
writing, imports, papermill/nbformat, latexmk, numerical work, ...; each function's own time
goes to the innermost category it runs under, so the categories add up to the process) and the
top functions by cumulative time; then DVC's own time and a summary of the whole edit by category.
"""

from __future__ import annotations

import argparse
import json
import os
import pstats
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from rebuild import ROOT, checkout, edit_smoothing, environment, repro, set_params

#: A function's own time goes to the innermost of these it runs under: (label, path, functions).
CONTEXTS = (
    ("latexmk/subprocess", "subprocess.py", {"run", "communicate", "wait", "check_output"}),
    ("worker processes", "granular_impact/workers.py", {"map_runs"}),
    ("CSV parsing", "pandas/io/parsers/readers.py", {"read_csv", "read_table"}),
    ("CSV writing", "pandas/core/generic.py", {"to_csv"}),
    ("PDF writing (savefig)", "matplotlib/figure.py", {"savefig"}),
    ("inline PNG of figures", "matplotlib_inline/backend_inline.py", {"flush_figures", "show"}),
    ("imports", "<frozen importlib._bootstrap>", {"_find_and_load"}),
    ("IPython shell", "IPython/core/interactiveshell.py", {"run_cell"}),
)
#: Inside cells, own time outside the contexts above, by the package of the function.
CELL_PACKAGES = (
    ("matplotlib", "matplotlib (figures, axes)"),
    ("pandas", "pandas (not CSV)"),
    ("numpy", "numerical work"),
    ("scipy", "numerical work"),
    ("granular_impact", "numerical work"),
    ("<ipython-input", "numerical work"),
    ("/tmp/ipykernel", "numerical work"),
)
#: Outside the cells and imports, by the package of the function.
START_PACKAGES = (
    ("matplotlib", "matplotlib (figures, axes)"),
    ("nbformat", "nbformat (read, validate, write)"),
    ("jsonschema", "nbformat (read, validate, write)"),
    ("papermill", "papermill"),
    ("entrypoints", "papermill"),
    ("IPython", "IPython shell"),
    ("traitlets", "IPython shell"),
)
#: DVC's own time, by the package of the function (the rest is "DVC, other").
DVC_PACKAGES = (
    ("ruamel", "DVC lock/yaml (ruamel)"),
    ("dvc/dvcfile.py", "DVC lock/yaml (ruamel)"),
    ("dvc/parsing", "DVC dvc.yaml parsing"),
    ("dvc_data", "DVC hash/cache"),
    ("dvc_objects", "DVC hash/cache"),
    ("hashlib", "DVC hash/cache"),
    ("networkx", "DVC graph"),
    ("scmrepo", "DVC git (scmrepo)"),
    ("pygit2", "DVC git (scmrepo)"),
    ("dulwich", "DVC git (scmrepo)"),
)
#: Short names of the contexts, for the top functions.
TAGS = {
    "latexmk/subprocess": "subprocess",
    "worker processes": "workers",
    "CSV parsing": "csv",
    "CSV writing": "csv",
    "PDF writing (savefig)": "savefig",
    "inline PNG of figures": "inline png",
    "imports": "import",
    "IPython shell": "ipython",
    "cells": "cell",
}
#: The contexts split by package.
SPLITS = {
    "cells": CELL_PACKAGES,
    "papermill": START_PACKAGES,
    "IPython shell": START_PACKAGES,
}
#: Plumbing that wraps every stage: never listed among the top functions.
PLUMBING = re.compile(
    r"papermill/|click/|IPython/|traitlets/|nbformat/|notebook_engine\.py|importlib|"
    r"<frozen|^~$|<ipython-input|/tmp/ipykernel|threading\.py|cProfile|runpy|profile_shim"
)
#: And in DVC's process: the command line, and waiting for the stages' commands.
DVC_PLUMBING = re.compile(
    PLUMBING.pattern + r"|subprocess\.py|dvc/cli|dvc/commands|dvc/repo/reproduce|dvc/stage/"
    r"(__init__|decorators|run)\.py|funcy/|contextlib"
)
WRAPPER = """#!{python}
\"\"\"papermill under cProfile, from benchmarks/profile_edit.py.\"\"\"
import cProfile, json, sys, time
start = time.perf_counter()
name = next(a for a in sys.argv[1:] if a.endswith(".ipynb")).rsplit("/", 1)[-1][:-6]
profiler, status = cProfile.Profile(), 0
profiler.enable()
try:
    from papermill.__main__ import papermill
    papermill(prog_name="papermill")
except SystemExit as exit:
    status = exit.code
finally:
    profiler.disable()
    profiler.dump_stats("{prof_dir}/" + name + ".prof")
    with open("{prof_dir}/" + name + ".json", "w") as file:
        json.dump({{"wall_s": time.perf_counter() - start}}, file)
sys.exit(status)
"""


def label(key: tuple[str, int, str]) -> str:
    """``package.module:function`` of a pstats key, short."""
    path, _, func = key
    if path == "~":
        return func.strip("<>").replace("built-in method ", "")
    parts = Path(path).with_suffix("").parts
    tail = parts[parts.index("site-packages") + 1 :] if "site-packages" in parts else parts[-2:]
    return f"{'.'.join(tail).removesuffix('.__init__')}:{func}"


def own_times(stats: dict) -> dict:
    """Each function's own seconds, with a built-in's own time given to its Python callers."""
    own = {key: entry[2] for key, entry in stats.items()}
    for key, (_, _, tt, ct, callers) in stats.items():
        if key[0] == "~" and callers and ct > 0:
            total = sum(c[3] for c in callers.values()) or 1.0
            own[key] = 0.0
            for caller, c in callers.items():
                own[caller] = own.get(caller, 0.0) + tt * c[3] / total
    return own


def context_of(key: tuple[str, int, str]) -> str | None:
    """The context that ``key`` opens (CONTEXTS; a module's body: imports, a cell's: cells)."""
    path, _, func = key
    if func == "<module>" and path not in ("~", "<string>") and not path.endswith("__main__.py"):
        return "cells" if path.startswith("<ipython-input") else "imports"
    return next((name for name, p, funcs in CONTEXTS if p in path and func in funcs), None)


def shares(stats: dict, sweeps: int = 4) -> dict:
    """Per function, the fraction of its time under each context (innermost wins), split over
    its callers by the time each caller's calls took (callers first: by decreasing cumulative
    time, a few sweeps for the cycles; recursive calls are left out)."""
    share: dict = {}
    order = sorted(stats, key=lambda k: stats[k][3], reverse=True)
    for key in order:
        if (opened := context_of(key)) is not None:
            share[key] = {opened: 1.0}
    for _ in range(sweeps):
        for key in order:
            if context_of(key) is not None:
                continue
            result: Counter = Counter()
            known = 0.0
            for caller, c in stats[key][4].items():
                if caller != key and caller in share and c[3] > 0:
                    known += c[3]
                    for name, part in share[caller].items():
                        result[name] += part * c[3]
            share[key] = {n: v / known for n, v in result.items()} if known else {None: 1.0}
    return share


def categories(stats: dict, default: str, by_package: dict[str, tuple]) -> Counter:
    """Seconds per category: own time by innermost context; contexts in ``by_package`` split
    further by the function's package (first matching path fragment, else ``<context>, other``)."""
    own, split, seconds = own_times(stats), shares(stats), Counter()
    for key, fractions in split.items():
        for context, part in fractions.items():
            name = context or default
            if name in by_package:
                packages = by_package[name]
                name = next((n for p, n in packages if p in key[0]), f"{name}, other")
            seconds[name] += own.get(key, 0.0) * part
    return seconds


def top_functions(stats: dict, count: int, exclude: re.Pattern = PLUMBING) -> list[tuple]:
    """The ``count`` costliest functions by cumulative time, outside the plumbing, each not
    merely a layer of one already listed (at least 90 % of its time from listed ones)."""
    covered: set = set()
    listed: list[tuple] = []
    total = max(entry[3] for entry in stats.values())
    for key in sorted(stats, key=lambda k: stats[k][3], reverse=True):
        _, nc, _, ct, callers = stats[key]
        inside = sum(c[3] for caller, c in callers.items() if caller in covered)
        if callers and inside >= 0.9 * ct:
            covered.add(key)
            continue
        if exclude.search(key[0]) or key[2] == "<module>" or ct >= 0.95 * total:
            continue
        listed.append((key, nc, ct))
        covered.add(key)
        if len(listed) == count:
            break
    return listed


def summary_line(seconds: Counter, limit: int = 7) -> str:
    """``name s | name s | ...`` by decreasing seconds, small ones folded into ``rest``."""
    items = seconds.most_common()
    shown = [f"{name} {s:.1f}" for name, s in items[:limit] if s >= 0.05]
    rest = sum(s for _, s in items[limit:])
    return " | ".join(shown + ([f"rest {rest:.1f}"] if rest >= 0.05 else []))


def print_top(
    stats: dict, count: int, exclude: re.Pattern = PLUMBING, default: str = "start-up"
) -> None:
    """Two or three lines of ``function xcalls seconds [context it mostly runs under]``."""
    split = shares(stats)
    entries = []
    for key, nc, ct in top_functions(stats, count, exclude):
        context = max(split[key].items(), key=lambda item: item[1])[0]
        tag = TAGS.get(context) or default
        entries.append(f"{label(key)}{f' x{nc}' if nc > 1 else ''} {ct:.2f} [{tag}]")
    for start in range(0, len(entries), 3):
        print(("  top: " if start == 0 else "       ") + " · ".join(entries[start : start + 3]))


def write_wrapper(bin_dir: Path, prof_dir: Path) -> None:
    """A ``papermill`` command in ``bin_dir`` that runs papermill under cProfile."""
    bin_dir.mkdir(parents=True)
    wrapper = bin_dir / "papermill"
    wrapper.write_text(WRAPPER.format(python=sys.executable, prof_dir=prof_dir))
    wrapper.chmod(0o755)


def stage_key(stage: str) -> str:
    """The notebook name of a DVC stage (``virtual/dvc.yaml:validation`` -> ``validation``)."""
    return stage.rpartition(":")[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--width", type=float, default=0.03, help="the edited width_fraction")
    parser.add_argument("--keep", action="store_true", help="keep the scratch folder")
    parser.add_argument("--repo", type=Path, default=ROOT, help="the checkout to profile")
    parser.add_argument("--top", type=int, default=8, help="functions listed per stage")
    parser.add_argument(
        "--report", type=Path, metavar="DIR", help="only print the report of a kept folder"
    )
    args = parser.parse_args()
    if args.report:
        report(args.report / "profiles", args.top)
        return
    workdir = Path(tempfile.mkdtemp(prefix="profile-edit-"))
    try:
        measure(args, workdir)
        report(workdir / "profiles", args.top)
    finally:
        if args.keep:
            print(f"kept {workdir}")
        else:
            shutil.rmtree(workdir, ignore_errors=True)


def measure(args: argparse.Namespace, workdir: Path) -> None:
    """Build, profile the edit, time it again without the profiler: profiles/ and run.json."""
    repo, prof_dir = workdir / "repo", workdir / "profiles"
    repo.mkdir()
    prof_dir.mkdir()
    checkout(args.repo.resolve(), repo)
    set_params(repo, ["synthesize.campaign=small"])
    original = re.search(r"\n  width_fraction: ([0-9.]+)", (repo / "params.yaml").read_text())
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=args.repo, capture_output=True, text=True
    ).stdout.strip()
    head = (
        f"{args.repo} at {commit}, small campaign, width_fraction {original[1]} -> {args.width}"
        f" (profiled), back (timed), load average {os.getloadavg()[0]:.1f}, "
        f"{os.cpu_count()} cores"
    )
    print(head, flush=True)
    start = time.perf_counter()
    full, _, _ = repro(repo)
    print(f"full build {full:.1f} s", flush=True)
    write_wrapper(workdir / "bin", prof_dir)
    env = environment(repo, warm=False)  # the cProfile wrapper of papermill must run each stage
    env["PATH"] = f"{workdir / 'bin'}{os.pathsep}{env['PATH']}"
    edit_smoothing(repo, args.width)
    cprofile = (sys.executable, "-m", "cProfile", "-o", str(prof_dir / "dvc.prof"))
    profiled = repro(repo, python=cprofile, env=env)
    print(f"profiled edit {profiled[0]:.1f} s", flush=True)
    edit_smoothing(repo, float(original[1]))
    lines: list[str] = []
    plain = repro(repo, "--no-run-cache", lines=lines)
    cells = dict(re.findall(r"^(\S+): \d+ cells in ([0-9.]+) s", "".join(lines), re.M))
    run = {
        "head": head,
        "full_s": full,
        "whole_run_s": time.perf_counter() - start,
        "profiled": {"wall_s": profiled[0], "stages": profiled[2]},
        "plain": {"wall_s": plain[0], "stages": plain[2], "cells": cells},
    }
    (prof_dir / "run.json").write_text(json.dumps(run, indent=1))


def report(prof_dir: Path, top: int) -> None:
    """Per stage: times, categories, top functions; then DVC's own time and the summary."""
    run = json.loads((prof_dir / "run.json").read_text())
    plain, profiled = run["plain"], run["profiled"]
    print(
        f"edit: {plain['wall_s']:.1f} s without the profiler ({len(plain['stages'])} stages), "
        f"{profiled['wall_s']:.1f} s under cProfile; full build {run['full_s']:.1f} s; "
        f"whole run {run['whole_run_s']:.0f} s\n"
    )
    if list(plain["stages"]) != list(profiled["stages"]):
        print(f"stages differ: profiled {list(profiled['stages'])}, timed {list(plain['stages'])}")
    total = Counter()
    for stage, stage_s in plain["stages"].items():
        name = stage_key(stage)
        path = prof_dir / f"{name}.prof"
        if not path.exists():
            print(f"{name}: {stage_s:.1f} s (no papermill profile)")
            continue
        stats = pstats.Stats(str(path)).stats
        wall = json.loads((prof_dir / f"{name}.json").read_text())["wall_s"]
        by = categories(stats, "papermill", SPLITS)
        by = Counter({n.replace("papermill, other", "start-up, other"): v for n, v in by.items()})
        total.update(by)
        print(
            f"{name}: {stage_s:.1f} s, cells {float(plain['cells'].get(name, 0)):.1f} s "
            f"(unprofiled) | profiled: papermill {wall:.1f} s of "
            f"{profiled['stages'].get(stage, 0.0):.1f} s in DVC"
        )
        print(f"  {summary_line(by)}")
        print_top(stats, top)

    dvc_stats = pstats.Stats(str(prof_dir / "dvc.prof")).stats
    dvc_by = categories(dvc_stats, "DVC", {"DVC": DVC_PACKAGES})
    dvc_by.pop("latexmk/subprocess", None)  # waiting for the stages' commands: counted above
    dvc_by = Counter({n if n.startswith("DVC") else f"DVC {n}": s for n, s in dvc_by.items()})
    print(f"\nDVC's own process (profiled {sum(dvc_by.values()):.1f} s):")
    print(f"  {summary_line(dvc_by)}")
    print_top(dvc_stats, top, DVC_PLUMBING, "dvc")
    total.update(dvc_by)
    profiled_sum = sum(total.values())
    scale = plain["wall_s"] / profiled_sum if profiled_sum else 1.0
    print(
        f"\nthe edit by category: profiled s (stages and DVC, {profiled_sum:.1f} s) and scaled "
        f"to the unprofiled {plain['wall_s']:.1f} s (x{scale:.2f}):"
    )
    for name, seconds in total.most_common():
        if seconds >= 0.05:
            print(f"  {name:<34}{seconds:>7.1f}{seconds * scale:>7.1f}")


if __name__ == "__main__":
    main()
