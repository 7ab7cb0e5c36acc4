"""`dvc plots diff` draws this repository's plots offline and tells its revisions apart.

The workspace holds this repository's DVC config, its templates (``.dvc/plots``) and the plots
sections of its two dvc.yaml files, and a four-row CSV, committed to git, for each file they
name; the CSVs are then edited, so `dvc plots diff` compares two revisions (HEAD, workspace)
without a build.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from collections import defaultdict
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
import pytest
import yaml

from tests.helpers import ROOT, VIRTUAL_PARAMS, dvc

PLOTS_FILES = ("dvc.yaml", "virtual/dvc.yaml")
TEMPLATES = ROOT / ".dvc" / "plots"
#: Plots coloured by something other than the revision: the stopping depths by group (target,
#: slope and width, so that widths at one slope differ), their revisions by shape alone.
COLOURED_BY = {"stopping_depth": "group"}


def _columns(workspace: Path) -> dict[Path, set[str]]:
    """Each file the plots name (in ``workspace``) -> the columns they read from it."""
    columns: dict[Path, set[str]] = defaultdict(set)
    for name in PLOTS_FILES:
        for entry in yaml.safe_load((ROOT / name).read_text())["plots"]:
            ((_, plot),) = entry.items()
            for file, fields in plot["y"].items():
                path = Path(os.path.normpath(workspace / name / ".." / file))
                columns[path] |= {plot["x"], *([fields] if isinstance(fields, str) else fields)}
    return columns


def _write_csvs(columns: dict[Path, set[str]], scale: float) -> None:
    for path, names in columns.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        frame = pd.DataFrame({name: [scale * v for v in (-1.0, 0.0, 1.0, 2.0)] for name in names})
        # What the stopping depths' template reads besides x and y (reports/tables/stops.csv).
        frame["group"] = ["sand_s1_w2.2", "sand_s1_w3.8"] * 2
        frame["run"] = [f"run_{i}" for i in range(len(frame))]
        frame.to_csv(path, index=False)


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("plots")
    shutil.copytree(TEMPLATES, root / ".dvc" / "plots")
    shutil.copy(ROOT / ".dvc" / "config", root / ".dvc" / "config")
    for name in PLOTS_FILES:
        (root / name).parent.mkdir(exist_ok=True)
        plots = yaml.safe_load((ROOT / name).read_text())["plots"]
        (root / name).write_text(yaml.safe_dump({"plots": plots}))
    columns = _columns(root)
    _write_csvs(columns, 1.0)
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
    for args in (["init", "-q"], ["add", "."], ["commit", "-q", "-m", "plots"]):
        subprocess.run([*git, *args], cwd=root, check=True)
    _write_csvs(columns, 2.0)
    return root


@pytest.fixture(scope="module")
def page(workspace: Path) -> str:
    out = workspace / "out"
    dvc(workspace, "plots", "diff", "HEAD", "-o", str(out))
    return (out / "index.html").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def specs(workspace: Path) -> dict[str, dict]:
    """Plot id -> its filled Vega-Lite spec."""
    shown = json.loads(dvc(workspace, "plots", "diff", "HEAD", "--json").stdout)
    return {plot_id: content["content"] for plot_id, (content,) in shown["data"].items()}


def _encodings(spec: dict) -> Iterator[dict]:
    """Every ``encoding`` of ``spec``, its layers' included."""
    if "encoding" in spec:
        yield spec["encoding"]
    for layer in spec.get("layer", []):
        yield from _encodings(layer)


def test_the_page_is_the_repositorys_template_with_vega_inline(page: str) -> None:
    template = (TEMPLATES / "page.html").read_text(encoding="utf-8")
    head, libraries, tail = re.split(r"\{refresh_tag\}|\{plot_divs\}", template)
    assert page.startswith(head) and libraries in page and page.endswith(tail)
    assert '<meta charset="utf-8">' in head
    assert libraries.count("<script>") == 3  # Vega, Vega-Lite, Vega-Embed
    # Every script is inline: none is fetched, from a CDN or anywhere else.
    assert not re.search(r"<script[^>]*\bsrc\b", page)
    assert "cdn." not in page.lower()
    assert "vegaEmbed('#acceleration'" in page


def test_every_plot_tells_revisions_apart_by_colour_and_shape(specs: dict[str, dict]) -> None:
    assert {"trajectory", "velocity", "acceleration"} <= specs.keys()
    for plot_id, spec in specs.items():
        encodings = list(_encodings(spec))
        shapes = [e["shape"] for e in encodings if "shape" in e]
        # The curves' lines are stroked by revision, their markers filled by it (color).
        colours = [e[channel] for e in encodings for channel in ("color", "stroke") if channel in e]
        assert shapes and all(shape.get("field") == "rev" for shape in shapes), plot_id
        wanted = COLOURED_BY.get(plot_id, "rev")
        assert colours and all(colour.get("field") == wanted for colour in colours), plot_id


def test_the_acceleration_is_plotted_like_the_velocity(specs: dict[str, dict]) -> None:
    velocity, acceleration = specs["velocity"], specs["acceleration"]
    assert {d["rev"] for d in acceleration["data"]["values"]} == {"HEAD", "workspace"}
    assert acceleration["encoding"]["y"]["field"] == "a_m_s2"
    assert acceleration["encoding"]["x"] == velocity["encoding"]["x"]


def test_the_palette_has_a_colour_for_every_group_of_every_campaign() -> None:
    palettes = {
        json.dumps(json.loads(path.read_text())["config"]["range"])
        for path in TEMPLATES.glob("*.json")
    }
    (palette,) = palettes  # one palette for every template
    colours = json.loads(palette)["category"]
    assert len(set(colours)) == len(colours)
    campaigns = yaml.safe_load(VIRTUAL_PARAMS.read_text())["campaigns"]
    for name, campaign in campaigns.items():
        groups = {
            (target, slope, width)
            for series in campaign.values()
            for target in series["targets"]
            for slope in series["slopes"]
            for width in series["widths_cm"]
        }
        assert len(groups) <= len(colours), name


def _tracked(paths: list[Path]) -> list[Path]:
    """Those of ``paths`` (in this repository) that git tracks."""
    names = [str(p.relative_to(ROOT)) for p in paths]
    done = subprocess.run(
        ["git", "ls-files", "--", *names], cwd=ROOT, capture_output=True, text=True, check=True
    )
    return [ROOT / name for name in done.stdout.splitlines()]


def test_the_plots_draw_in_a_fresh_clone_without_the_cache(tmp_path: Path) -> None:
    """What a clone has before any build, nothing in DVC's cache: the files git tracks. Every
    file a plot reads is among them (a ``cache: false`` output), so every plot has its data."""
    plotted = sorted(_columns(ROOT))
    tracked = _tracked([ROOT / ".dvc", *(ROOT / name for name in PLOTS_FILES), *plotted])
    assert [p for p in plotted if p not in tracked] == [], "plots of files git does not track"
    clone = tmp_path / "clone"
    for path in tracked:
        (clone / path.relative_to(ROOT)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(path, clone / path.relative_to(ROOT))
    git = ["git", "-c", "user.name=test", "-c", "user.email=test@example.org"]
    for args in (["init", "-q"], ["add", "."], ["commit", "-q", "-m", "clone"]):
        subprocess.run([*git, *args], cwd=clone, check=True)
    done = dvc(clone, "plots", "show", "--json")
    assert "failed to load" not in done.stderr + done.stdout
    shown = json.loads(done.stdout)
    assert not shown.get("errors"), shown.get("errors")
    for name in PLOTS_FILES:
        for entry in yaml.safe_load((ROOT / name).read_text())["plots"]:
            ((plot_id, _),) = entry.items()
            (content,) = shown["data"][plot_id]
            assert content["content"]["data"]["values"], plot_id
