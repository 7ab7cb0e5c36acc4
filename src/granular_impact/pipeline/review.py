"""The reviewer's loop: a knob's values against their own baseline, as DVC experiments.

``scripts/review.sh KEY=V1[,V2...] [--campaign small] [--jobs N] [--name review]`` (this
module's ``main``) runs, from the repository's root:

1. the baseline, ``<name>-base``: the campaign (``synthesize.campaign``) with the params as
   committed, as a named experiment in a temporary folder (``dvc exp run --temp``);
2. one queued experiment per value, ``<name>-<i>``, the campaign and ``KEY`` set
   (``dvc exp run --queue -S``), run ``--jobs`` at a time (``dvc exp run --run-all``);
3. one table: a column per experiment with the knob's value, every headline metric that moves
   in any of them (``dvc metrics diff`` against the baseline) and the figures whose PDFs differ
   from the baseline's (``dvc diff``); and a page, ``scratch/review/<name>/index.html``, of
   each figure an experiment changed beside the baseline's (the PNGs of their editions).

Experiments run in DVC's temporary folders, so no committed file is modified; their outputs are
in the cache (``dvc exp apply <name>`` brings one into the workspace). ``KEY`` is a params key as
``dvc exp run -S`` takes it (``virtual/params.yaml:`` for the virtual experiment's file). A bad
argument is one line and exit status 2.
"""

from __future__ import annotations

import argparse
import html
import json
import re
import shutil
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

from granular_impact.io.outputs import staged_directory

#: The key that chooses the campaign of the virtual experiment.
CAMPAIGN_KEY = "virtual/params.yaml:synthesize.campaign"
#: The figures of the paper, by the outputs ``dvc diff`` names.
FIGURES = "paper/figures/"
REFUSED = 2
#: Where the before-and-after pages go, from the repository's root (git-ignored).
BEFORE_AFTER = Path("scratch") / "review"


class ReviewError(RuntimeError):
    """A DVC command failed; the message holds the command and its last line."""


@dataclass(frozen=True)
class Sweep:
    """A params key and the values to try."""

    key: str
    values: tuple[str, ...]

    @classmethod
    def parse(cls, text: str) -> Sweep:
        """``key=v1,v2`` (at least one value; no value may be empty)."""
        key, sep, values = text.partition("=")
        parts = tuple(v.strip() for v in values.split(","))
        if not sep or not key.strip() or not all(parts):
            raise ValueError(f"{text!r}: expected KEY=VALUE[,VALUE...]")
        return cls(key.strip(), parts)


@dataclass(frozen=True)
class Row:
    """One experiment against the baseline."""

    name: str
    value: str
    metrics: dict[str, float]  # every headline metric, as the experiment has it
    figures: tuple[str, ...]  # the figures' PDFs that differ from the baseline's


def dvc(root: Path, *args: str) -> str:
    """``dvc ARGS`` in ``root``; its stdout."""
    done = subprocess.run(
        [sys.executable, "-m", "dvc", *args], cwd=root, capture_output=True, text=True
    )
    if done.returncode != 0:
        last = (done.stderr.strip() or done.stdout.strip()).splitlines()[-1:]
        raise ReviewError(f"dvc {' '.join(args)}: {' '.join(last) or 'failed'}")
    return done.stdout


def experiment_commit(root: Path, name: str) -> str:
    """The commit of the experiment ``name`` (its ref, ``refs/exps/.../<name>``)."""
    refs = subprocess.run(
        ["git", "for-each-ref", "--format=%(refname) %(objectname)", "refs/exps"],
        cwd=root,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    found = [sha for ref, sha in (line.split() for line in refs) if ref.rsplit("/", 1)[1] == name]
    if len(found) != 1:
        raise ReviewError(f"experiment {name}: {len(found)} refs found, expected one")
    return found[0]


def metrics_of(root: Path, base: str, commit: str) -> dict[str, float]:
    """Every headline metric of ``commit`` (``dvc metrics diff --all`` against ``base``)."""
    diff = json.loads(dvc(root, "metrics", "diff", "--all", "--json", base, commit))
    return {
        key: entry["new"]
        for file in sorted(diff)
        for key, entry in sorted(diff[file].items())
        if isinstance(entry.get("new"), int | float)
    }


def figures_changed(root: Path, base: str, commit: str) -> tuple[str, ...]:
    """The figures' PDFs (``paper/figures/...``) that differ between ``base`` and ``commit``."""
    diff = json.loads(dvc(root, "diff", "--json", base, commit) or "{}")
    paths = {entry["path"] for kind in ("modified", "added") for entry in diff.get(kind, [])}
    return tuple(sorted(p for p in paths if p.startswith(FIGURES) and p.endswith(".pdf")))


def moved(rows: Sequence[Row], base: dict[str, float]) -> list[str]:
    """The metrics that differ from the baseline's in at least one row, sorted."""
    return sorted(k for k in base if any(row.metrics.get(k) != base[k] for row in rows))


def table(key: str, base: dict[str, float], rows: Sequence[Row]) -> str:
    """A plain-text table, a column per experiment (the baseline's first): the knob's value,
    then every metric that moves, then the figures that changed. Experiments are few and the
    metrics many, so they go across and down."""
    metrics = moved(rows, base)
    columns = [
        ["baseline", "(committed)", *(_number(base[m]) for m in metrics), "-"],
        *(
            [
                row.name,
                row.value,
                *(_number(row.metrics.get(m)) for m in metrics),
                " ".join(Path(f).stem for f in row.figures) or "none",
            ]
            for row in rows
        ),
    ]
    names = ["experiment", key, *metrics, "figures changed"]
    lines = zip(names, *columns, strict=True)
    widths = [max(len(cell) for cell in column) for column in (names, *columns)]
    return "\n".join(
        "  ".join(cell.ljust(width) for cell, width in zip(line, widths, strict=True)).rstrip()
        for line in lines
    )


def _number(value: float | None) -> str:
    return "-" if value is None else f"{value:.4g}"


def site_figures(root: Path, commit: str) -> dict[str, Path]:
    """The figures' PNGs of ``commit``'s edition (``site/figures/*.png``), by file name, as
    files of the DVC cache (the lock of ``commit`` names the folder's listing)."""
    lock = yaml.safe_load(
        subprocess.run(
            ["git", "show", f"{commit}:dvc.lock"], cwd=root, capture_output=True, check=True
        ).stdout
    )
    (listing,) = (o["md5"] for o in lock["stages"]["site"]["outs"] if o["path"] == "site")
    cache = Path(dvc(root, "cache", "dir").strip()) / "files" / "md5"
    entries = json.loads((cache / listing[:2] / listing[2:]).read_text())
    return {
        Path(e["relpath"]).name: cache / e["md5"][:2] / e["md5"][2:]
        for e in entries
        if e["relpath"].startswith("figures/") and e["relpath"].endswith(".png")
    }


def write_before_after(root: Path, base: str, commits: dict[str, str], out: Path) -> Path:
    """``out/index.html``: for each experiment of ``commits`` (name -> commit), every figure
    whose PNG in its edition differs from the baseline's, the baseline's beside it (the PNGs
    copied into ``out``: the page is offline and stands alone)."""
    before = site_figures(root, base)
    sections = []
    with staged_directory(out) as stage:
        for name, commit in commits.items():
            after = site_figures(root, commit)
            # A cache file is named by its hash: another path is other bytes.
            changed = sorted(f for f in after if f in before and after[f] != before[f])
            cells = []
            for figure in changed:
                for side, source in (("baseline", before[figure]), (name, after[figure])):
                    (stage / side).mkdir(exist_ok=True)
                    shutil.copyfile(source, stage / side / figure)
                cells.append(
                    f"<h3>{html.escape(figure)}</h3>\n<table><tr><th>baseline</th>"
                    f"<th>{html.escape(name)}</th></tr>\n<tr>"
                    f'<td><img src="baseline/{figure}" alt="baseline {figure}"></td>'
                    f'<td><img src="{name}/{figure}" alt="{name} {figure}"></td></tr></table>'
                )
            sections.append(
                f"<h2>{html.escape(name)}</h2>\n"
                + ("\n".join(cells) or "<p>No figure changed.</p>")
            )
        page = (
            '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            "<title>Before and after</title>\n<style>img { max-width: 100%; } "
            "td { vertical-align: top; width: 50%; }</style>\n</head>\n<body>\n"
            "<h1>The figures each experiment changed, beside the baseline's</h1>\n"
            + "\n".join(sections)
            + "\n</body>\n</html>\n"
        )
        (stage / "index.html").write_bytes(page.encode("utf-8"))
    return out / "index.html"


def run(root: Path, sweep: Sweep, campaign: str, jobs: int, name: str) -> str:
    """The baseline and the sweep as experiments, then their table."""
    campaign_set = f"{CAMPAIGN_KEY}={campaign}"
    base_name = f"{name}-base"
    names = [f"{name}-{i + 1}" for i in range(len(sweep.values))]
    # A name is kept by one experiment: a previous loop's go first (absent ones are no error).
    for exp in (base_name, *names):
        subprocess.run(
            [sys.executable, "-m", "dvc", "exp", "remove", exp], cwd=root, capture_output=True
        )
    dvc(root, "exp", "run", "--temp", "-n", base_name, "-S", campaign_set)
    for exp, value in zip(names, sweep.values, strict=True):
        dvc(
            root,
            "exp",
            "run",
            "--queue",
            "-n",
            exp,
            "-S",
            campaign_set,
            "-S",
            f"{sweep.key}={value}",
        )
    dvc(root, "exp", "run", "--run-all", "-j", str(jobs))
    base = experiment_commit(root, base_name)
    base_metrics = metrics_of(root, base, base)
    rows = []
    for exp, value in zip(names, sweep.values, strict=True):
        commit = experiment_commit(root, exp)
        rows.append(
            Row(exp, value, metrics_of(root, base, commit), figures_changed(root, base, commit))
        )
    commits = {exp: experiment_commit(root, exp) for exp in names}
    page = write_before_after(root, base, commits, root / BEFORE_AFTER / name)
    return f"{table(sweep.key, base_metrics, rows)}\n\nbefore and after: {page}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="scripts/review.sh", description=__doc__.splitlines()[0])
    parser.add_argument("sweep", help="KEY=V1[,V2...], e.g. smoothing.width_fraction=0.02,0.03")
    parser.add_argument("--campaign", default="small", help="synthesize.campaign (small)")
    parser.add_argument("--jobs", type=int, default=1, help="experiments at a time (1)")
    parser.add_argument("--name", default="review", help="the experiments' prefix (review)")
    args = parser.parse_args(argv)
    try:
        sweep = Sweep.parse(args.sweep)
        if args.jobs < 1:
            raise ValueError(f"--jobs {args.jobs}: must be at least 1")
        # The name prefixes the experiments' refs and the before-and-after folders.
        if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_-]*", args.name):
            raise ValueError(f"--name {args.name!r}: letters, digits, _ and - only")
    except ValueError as err:
        print(f"review: {err}", file=sys.stderr)
        return REFUSED
    try:
        print(run(Path.cwd(), sweep, args.campaign, args.jobs, args.name))
    except ReviewError as err:
        print(f"review: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
