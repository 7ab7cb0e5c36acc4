"""What the figures and the manuscript's generated files say, on the small campaign built by
``dvc repro`` (the session's ``built_repo``): not only that they are reproducible bytes.

- Each figure is drawn again by running its stage notebook's code in this process, and every
  series it plots against a column of the stage outputs its dvc.yaml stage names (the x values
  are rows of a column, up to a unit factor) must plot another column of the same rows (up to a
  constant factor: a unit, or a collapse's scale); each figure but the set-up sketch must plot
  at least one such series. Series plotted against anything else (fitted curves on their own
  grid, the sensor's clock, figure 2's means over runs, checked apart) are not judged here.
- Every macro of ``values.tex`` names its sources above it: a number its one key (a stage
  report's dotted path, a params.yaml setting, or a reduction of a stage table), which the
  tests resolve on their own and which it prints exactly at its precision; a clause the keys
  that decided it and those whose values it quotes, which are all the numbers in it; and each
  value printed with its error ends at the error's decimal place.
- ``provenance.tex`` quotes, for each figure, the hashes dvc.lock records for its data, which
  are those of the outputs of the stages that wrote them.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from matplotlib.axes import Axes
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure

from granular_impact.manuscript.build import CODE_DEPS
from tests.helpers import macro_sources, macros_off_their_sources, pairs_off_their_decimals

#: Unit factors between a stage output's column and what a figure plots (cm, ms, per cent).
SCALES = (1.0, 100.0, 0.01, 1000.0, 1e-3)
#: A series needs this many points with distinct x to be data (not a legend handle).
MIN_POINTS = 2


def draw_figure(repo: Path, number: int, out: Path) -> Figure:
    """The figure as its stage notebook draws it, on ``repo``'s data, written under ``out``."""
    notebook = repo / "notebooks" / f"figure_{number}.ipynb"
    cells = [c for c in json.loads(notebook.read_text())["cells"] if c["cell_type"] == "code"]
    at = next(i for i, c in enumerate(cells) if "parameters" in c["metadata"].get("tags", []))
    # From the parameters cell on: the cell before it would move this process into notebooks/.
    code = ["".join(c["source"]) for c in cells[at:]]
    namespace: dict = {}
    exec(code[0], namespace)  # the parameters cell: paths relative to notebooks/
    for name, value in list(namespace.items()):
        if isinstance(value, str) and value.startswith("../"):
            namespace[name] = str((notebook.parent / value).resolve())
    namespace["output"] = str(out / f"fig{number}.pdf")
    for cell in code[1:]:
        exec(cell, namespace)
    return namespace["fig"]


def _axes(fig: Figure) -> Iterator[Axes]:
    todo = list(fig.axes)
    while todo:
        ax = todo.pop()
        todo.extend(ax.child_axes)
        yield ax


def plotted_series(fig: Figure) -> list[tuple[np.ndarray, np.ndarray]]:
    """(x, y) of every line and scatter of the figure with enough points to be data."""
    found = []
    for ax in _axes(fig):
        for line in ax.get_lines():
            found.append((np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)))
        for collection in ax.collections:
            if isinstance(collection, PathCollection):
                offsets = np.asarray(collection.get_offsets(), float)
                found.append((offsets[:, 0], offsets[:, 1]))
    # A guide line (axhline, axvline) has one x or one y for all its points.
    return [
        (x, y)
        for x, y in found
        if np.unique(x[np.isfinite(x)]).size >= MIN_POINTS and np.unique(y[np.isfinite(y)]).size > 1
    ]


def stage_tables(repo: Path, deps: list[str]) -> list[pd.DataFrame]:
    """The numeric columns of every CSV of a stage's data dependencies."""
    tables = []
    for dep in deps:
        path = repo / dep
        for file in sorted(path.rglob("*.csv")) if path.is_dir() else [path]:
            if file.suffix == ".csv":
                tables.append(pd.read_csv(file).select_dtypes("number"))
    return tables


def _rows(column: np.ndarray, x: np.ndarray) -> np.ndarray | None:
    """Increasing rows of ``column`` equal to ``x`` in order, or None."""
    if not (np.isclose(column, x[0], rtol=1e-12, atol=0).any()):
        return None
    rows, j = [], 0
    for value in x:
        while j < column.size and not math.isclose(column[j], value, rel_tol=1e-12):
            j += 1
        if j == column.size:
            return None
        rows.append(j)
        j += 1
    return np.asarray(rows)


def _proportional(y: np.ndarray, column: np.ndarray) -> bool:
    """y is ``column`` times one constant (a unit, or a collapse's scale such as 1 + s^2)."""
    both = np.isfinite(y) & np.isfinite(column) & (column != 0)
    if both.sum() < 2 or not np.array_equal(np.isfinite(y), np.isfinite(column)):
        return False
    factor = np.median(y[both] / column[both])
    return bool(np.allclose(factor * column, y, rtol=1e-9, atol=0, equal_nan=True))


def trace(x: np.ndarray, y: np.ndarray, tables: list[pd.DataFrame]) -> str:
    """'traced': x is rows of a column (up to a unit) and y another column at those rows (up to
    a constant factor); 'mismatch': x is rows of a column but y is none at those rows; 'other':
    x is no column's rows."""
    keep = np.isfinite(x)
    x, y = x[keep], y[keep]
    against_data = False
    for table in tables:
        values = {c: table[c].to_numpy(float) for c in table.columns}
        for cx, column in values.items():
            for sx in SCALES:
                rows = _rows(sx * column, x)
                if rows is None:
                    continue
                against_data = True
                for cy, other in values.items():
                    if cy != cx and _proportional(y, other[rows]):
                        return "traced"
    return "mismatch" if against_data else "other"


@pytest.fixture(scope="module")
def figures(built_repo: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    out = tmp_path_factory.mktemp("figures")
    stages = yaml.safe_load((built_repo / "dvc.yaml").read_text())["stages"]
    drawn = {}
    for number in range(1, 10):
        deps = [
            d
            for d in stages[f"figure_{number}"]["deps"]
            if d.startswith("data/") and not d.startswith(CODE_DEPS)
        ]
        drawn[number] = (draw_figure(built_repo, number, out), stage_tables(built_repo, deps))
    return drawn


@pytest.mark.parametrize("number", range(1, 10))
def test_figure_plots_its_stage_outputs(figures: dict, number: int) -> None:
    fig, tables = figures[number]
    verdicts = [trace(x, y, tables) for x, y in plotted_series(fig)]
    assert "mismatch" not in verdicts, (
        f"figure {number}: {verdicts.count('mismatch')} series plotted against a stage output "
        f"whose values are no output at those rows"
    )
    # The set-up sketch draws shapes from runs.csv; figure 2 draws means over runs (checked
    # by the next test): neither plots an output's rows.
    if number not in (1, 2):
        assert "traced" in verdicts, f"figure {number} plots none of its stage outputs"


def test_figure_2_is_the_mean_of_the_repeated_drops(built_repo: Path, figures: dict) -> None:
    """Figure 2 plots means over runs: each of its curves is the mean of one kinematics column
    over the repeatability series' runs, on their common clock."""
    runs = pd.read_csv(built_repo / "data" / "raw" / "runs.csv")
    repeated = runs[runs["series"].str.split("+").apply(lambda s: "repeatability" in s)]
    tables = [pd.read_csv(built_repo / "data" / "kinematics" / f"{r}.csv") for r in repeated.run]
    fig, _ = figures[2]
    matched = set()
    for x, y in plotted_series(fig):
        for column in ("z_cm", "v_m_s", "a_m_s2"):
            mean = np.mean([np.interp(x, t["t_s"], t[column]) for t in tables], axis=0)
            if np.allclose(mean, y, rtol=1e-9, atol=1e-12):
                matched.add(column)
    assert matched == {"z_cm", "v_m_s", "a_m_s2"}


def test_every_macro_prints_exactly_its_own_sources(built_repo: Path) -> None:
    """Every macro of values.tex names where it comes from in the comments above it, and the
    tests resolve each named key themselves (reports/stages/, params.yaml, the stage tables by
    pandas): a number macro prints exactly its key's value at its precision (not any value that
    rounds alike), a clause holds exactly the values it quotes and no other number. A macro
    added without a key fails here."""
    values_tex = (built_repo / "paper" / "values.tex").read_text()
    sources = macro_sources(values_tex)
    kinds = {source.split()[0] for _, lines in sources.values() for source in lines}
    # Report keys (collapse.json and the virtual checks'), params.yaml, the tables, clauses.
    assert {"collapse.json", "validation.json", "params.yaml", "table", "decided"} <= kinds
    assert len(sources) > 200, "values.tex quotes the campaign, the fits and the checks"
    assert macros_off_their_sources(values_tex, built_repo) == []


def test_each_value_and_its_error_end_at_the_same_decimal(built_repo: Path) -> None:
    """A value printed with its error (``\\A\\pm\\B`` in main.tex) ends where its error does."""
    main_tex = (built_repo / "paper" / "main.tex").read_text()
    values_tex = (built_repo / "paper" / "values.tex").read_text()
    assert pairs_off_their_decimals(main_tex, values_tex) == []


def test_provenance_quotes_the_hashes_of_the_data_drawn(built_repo: Path) -> None:
    """Each figure's note quotes, for every data input, the first 8 digits of the hash dvc.lock
    records for it, and that hash is the data's: a file's md5, or for a folder the hash the
    stage that wrote it recorded."""
    lock = yaml.safe_load((built_repo / "dvc.lock").read_text())["stages"]
    written = {out["path"]: out["md5"] for stage in lock.values() for out in stage.get("outs", [])}
    text = (built_repo / "paper" / "provenance.tex").read_text().replace("\\_", "_")
    notes = dict(re.findall(r"\\@namedef\{provenance@(\d+)\}\{(.*)\}", text))
    assert sorted(notes, key=int) == [str(n) for n in range(1, 10)]
    for number in range(1, 10):
        deps = [
            d
            for d in lock[f"figure_{number}"]["deps"]
            if d["path"].startswith("data/") and not d["path"].startswith(CODE_DEPS)
        ]
        assert deps, f"figure {number} reads no data"
        for dep in deps:
            assert f"{dep['path']} {dep['md5'][:8]}" in notes[str(number)], (number, dep)
            path = built_repo / dep["path"]
            if path.is_file():
                assert dep["md5"] == hashlib.md5(path.read_bytes()).hexdigest(), dep["path"]
            elif dep["path"] in written:  # a folder inside one (data/raw/accel): dvc status
                assert dep["md5"] == written[dep["path"]], dep["path"]
