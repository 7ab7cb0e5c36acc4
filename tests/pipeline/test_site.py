"""The reviewer's edition (stage ``site``) of the session's small build (``built_repo``).

A page per figure of the text (its caption, the params its stage read, its inputs' hashes from
the lock) and per executed notebook; every local link and image resolves and nothing is loaded
from a network; built again, the same bytes. Headless Chromium (``tests/browser.py``, offline)
loads every page without a console error, exception or failed load, and the index's screenshot
is kept: ``$GRANULAR_IMPACT_ARTEFACTS/site-index.png``, by default under ``scratch/``.
"""

from __future__ import annotations

import json
import os
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

import nbformat
import pytest
import yaml

from granular_impact.manuscript import site, tex_html
from tests import browser
from tests.helpers import ROOT

#: Where the browser test leaves the index's screenshot.
ARTEFACTS = Path(os.environ.get("GRANULAR_IMPACT_ARTEFACTS", ROOT / "scratch" / "artefacts"))


class _References(HTMLParser):
    """Every ``href`` and ``src`` of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.found: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.found += [v for k, v in attrs if k in ("href", "src") and v is not None]


def references(page: Path) -> list[str]:
    parser = _References()
    parser.feed(page.read_text(encoding="utf-8"))
    return parser.found


def broken_references(page: Path, site_dir: Path) -> list[str]:
    """The page's references that leave the site or name a file it does not have (anchors and
    inline ``data:`` images are the page's own)."""
    broken = []
    for ref in references(page):
        parts = urlsplit(ref)
        if parts.scheme == "data" or (not parts.scheme and not parts.netloc and not parts.path):
            continue
        target = (page.parent / unquote(parts.path)).resolve()
        if parts.scheme or parts.netloc or not target.is_relative_to(site_dir.resolve()):
            broken.append(f"{ref} (outside the site)")
        elif not target.is_file():
            broken.append(f"{ref} (missing)")
    return broken


@pytest.fixture(scope="module")
def site_dir(built_repo: Path) -> Path:
    return built_repo / "site"


def _figures_built(repo: Path) -> list[tex_html.Figure]:
    paper = repo / "paper"
    figures = tex_html.figures((paper / "main.tex").read_text())
    return [f for f in figures if all((paper / g).is_file() for g in f.graphics)]


def test_a_page_per_figure_and_per_notebook(built_repo: Path, site_dir: Path) -> None:
    figures = _figures_built(built_repo)
    assert len(figures) >= 10  # the lab's nine and the numerics' (virtual build)
    pages = sorted((site_dir / "figures").glob("*.html"))
    assert [p.stem for p in pages] == sorted(f"figure-{n}" for n in range(1, len(figures) + 1))
    notebooks = {p.stem for p in (built_repo / "reports" / "notebooks").glob("*.ipynb")}
    assert {p.stem for p in (site_dir / "notebooks").glob("*.html")} == notebooks
    index = (site_dir / "index.html").read_text()
    assert all(f'href="notebooks/{name}.html"' in index for name in notebooks)
    assert "Abstract" in index and 'href="main.pdf"' in index and 'href="plots/index.html"' in index
    assert (site_dir / "main.pdf").read_bytes() == (built_repo / "paper/main.pdf").read_bytes()


def test_a_figure_page_has_its_caption_params_and_input_hashes(
    built_repo: Path, site_dir: Path
) -> None:
    page = (site_dir / "figures" / "figure-4.html").read_text()
    assert "Effect of the cone slope" in page and "\\" not in page  # no LaTeX left
    lock = yaml.safe_load((built_repo / "dvc.lock").read_text())["stages"]["figure_4"]
    for dep in lock["deps"]:
        assert dep["path"] in page and dep["md5"] in page
    nb = json.loads((built_repo / "reports/notebooks/figure_4.ipynb").read_text())
    read = nb["metadata"]["granular_impact"]["params_read"]["params.yaml"]
    width = read["collapse"]["shape_width_cm"]
    assert f"<td>params.yaml:collapse.shape_width_cm</td><td>{width}</td>" in page
    assert 'href="../notebooks/figure_4.html"' in page and 'src="figure-4.png"' in page


def test_a_notebook_page_has_its_code_tables_and_plots(site_dir: Path) -> None:
    page = (site_dir / "notebooks" / "kinematics.html").read_text()
    assert "jp-CodeCell" in page and "notebook_folder" in page  # code (highlighted)
    assert "<table" in page and 'src="data:image/png;base64,' in page  # tables and plots
    assert not re.search(r"<script[^>]+src=", page)  # no CDN script (require.js, MathJax)


def test_a_markdown_formula_is_rendered_without_a_script(tmp_path: Path) -> None:
    """Inline and display TeX of a Markdown cell become HTML as the captions' math does (no
    MathJax offline); a code cell's TeX and an escaped dollar stay as written; the same bytes
    twice."""
    notebook = tmp_path / "stage.ipynb"
    markdown = r"Stops at $z_{stop}$ in $\rho_g$ (costs \$2): $$\int h\,dz = \frac{K_i}{g}$$"
    cells = [nbformat.v4.new_markdown_cell(markdown), nbformat.v4.new_code_cell('x = "$z$"')]
    nbformat.write(nbformat.v4.new_notebook(cells=cells), notebook)
    page = site.render_notebook(notebook)
    assert (
        '<p>Stops at <span class="math">z<sub>stop</sub></span> in <span class="math">ρ<sub>g'
        '</sub></span> (costs $2): <span class="math display">∫ h\u2009dz = (K<sub>i</sub>)/(g)'
        "</span></p>"
    ) in page
    assert '<span class="s2">"$z$"</span>' in page  # a code cell's text is code
    assert site.render_notebook(notebook) == page


def test_every_local_link_and_image_resolves(site_dir: Path) -> None:
    pages = sorted(site_dir.rglob("*.html"))
    assert len(pages) > 30
    broken = {
        str(p.relative_to(site_dir)): b for p in pages if (b := broken_references(p, site_dir))
    }
    assert not broken


def test_the_site_is_built_again_byte_for_byte(
    built_repo: Path, site_dir: Path, tmp_path: Path
) -> None:
    again = site.build(built_repo, tmp_path / "site").parent
    files = sorted(p.relative_to(site_dir) for p in site_dir.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    assert [f for f in files if (site_dir / f).read_bytes() != (again / f).read_bytes()] == []


def test_a_repository_without_a_built_paper_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    assert site.main(["--root", str(tmp_path), "--out", str(tmp_path / "site")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "paper/main.tex: missing; run dvc repro" in err
    assert not (tmp_path / "site").exists()


@pytest.mark.skipif(
    browser.executable() is None,
    reason="needs Chromium (Debian's chromium: scripts/install-browser.sh)",
)
def test_chromium_loads_every_page_without_an_error(
    site_dir: Path, tmp_path: Path, record_property
) -> None:
    chromium = browser.Browser(tmp_path / "profile")
    try:
        errors = {}
        for page in sorted(site_dir.rglob("*.html")):
            scripted = "<script" in page.read_text(encoding="utf-8")
            settle = browser.SCRIPTED_SETTLE_S if scripted else browser.SETTLE_S
            if found := chromium.load(page.as_uri(), settle):
                errors[str(page.relative_to(site_dir))] = found
        chromium.load((site_dir / "index.html").as_uri())
        ARTEFACTS.mkdir(parents=True, exist_ok=True)
        shot = chromium.screenshot(ARTEFACTS / "site-index.png")
    finally:
        chromium.close()
    print(f"the index's screenshot: {shot}")
    record_property("screenshot", str(shot))
    assert not errors
    assert shot.read_bytes().startswith(b"\x89PNG") and shot.stat().st_size > 20_000
