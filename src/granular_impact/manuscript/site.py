"""The reviewer's edition: ``site/``, a static website of the built paper (stage ``site``).

``python -m granular_impact.manuscript.site [--root .] [--out site]`` writes, from the outputs
of the other stages:

- ``index.html``: the title, the abstract, the PDF (copied beside it) and links to every page;
- ``figures/<name>.html``: per figure of the text, the figure as a PNG (pdftoppm), its caption
  from ``main.tex``, the params its stage read (the executed notebook's ``params_read``), the
  hashes of the stage's inputs from its lock file and a link to the notebook that drew it;
- ``notebooks/<stage>.html``: every executed notebook of ``reports/notebooks`` (nbconvert's lab
  template, its code, tables and plots; without the CDN scripts the template would load, the
  Markdown cells' formulas rendered as the captions' are);
- ``metrics.html`` (``metrics/summary.json`` as a table) and ``plots/index.html`` (``dvc plots
  show`` over the offline page of ``.dvc/plots``).

A lab's build (no ``virtual/``) has no virtual figure or notebook, so it gets no page for one.
Every page links only to files of the site, loads nothing from a network, and holds no date:
two builds give the same bytes. The folder is built beside ``--out`` and swapped in whole.
"""

from __future__ import annotations

import argparse
import dataclasses
import html
import json
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import jinja2
import nbformat
import yaml
from nbconvert import HTMLExporter

from granular_impact.io.outputs import OutputError, atomic_path, staged_directory
from granular_impact.manuscript import tex_html

#: The lock files of the two stage files, from the repository's root (the second is virtual).
LOCKS = ("dvc.lock", "virtual/dvc.lock")
#: Resolution of the figures' PNGs (pixels per inch): a column-wide figure is ~370 px wide.
DPI = 110
#: Exit status for refused input, as the command line's.
REFUSED = 2
STYLE = """body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em;
  line-height: 1.45; color: #222; }
img { max-width: 100%; height: auto; border: 1px solid #ddd; }
table { border-collapse: collapse; margin: 1em 0; }
td, th { border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
code, td.hash { font-family: monospace; }
.math { font-style: italic; }
nav { margin-bottom: 1.5em; }
"""


class SiteError(ValueError):
    """An input the site cannot be built from; the message names it."""


@dataclass(frozen=True)
class FigurePage:
    """One figure of the text, as its page shows it: its PDFs (a figure may have several), the
    stage that drew them and what that stage read."""

    number: int
    pdfs: tuple[Path, ...]
    caption_html: str
    stage: str
    lock: str
    deps: list[dict]
    params: dict[str, object]

    @property
    def name(self) -> str:
        return f"figure-{self.number}"

    def png(self, index: int) -> str:
        """The file name of the PNG of its ``index``-th PDF."""
        return f"{self.name}.png" if len(self.pdfs) == 1 else f"{self.name}-{index + 1}.png"


def page(title: str, body: str, depth: int = 0) -> str:
    """A whole HTML page: UTF-8, the site's style inline, a link home from ``depth`` folders
    down."""
    home = "../" * depth + "index.html"
    return (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"<title>{html.escape(title)}</title>\n<style>\n{STYLE}</style>\n</head>\n<body>\n"
        f'<nav><a href="{home}">Contents</a></nav>\n{body}\n</body>\n</html>\n'
    )


def table(rows: list[tuple[str, ...]], header: tuple[str, ...], hash_column: int = -1) -> str:
    """An HTML table of already-escaped cells; the cells of ``hash_column`` in monospace."""
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join(
        "<tr>"
        + "".join(
            f'<td class="hash">{c}</td>' if i == hash_column else f"<td>{c}</td>"
            for i, c in enumerate(row)
        )
        + "</tr>\n"
        for row in rows
    )
    return f"<table>\n<tr>{head}</tr>\n{body}</table>"


def read_locks(root: Path) -> dict[str, dict]:
    """Stage name -> its lock entry with the lock's path (``_lock``), from the locks present."""
    stages = {}
    for name in LOCKS:
        if (root / name).is_file():
            for stage, entry in yaml.safe_load((root / name).read_text(encoding="utf-8"))[
                "stages"
            ].items():
                stages[stage] = {**entry, "_lock": name}
    return stages


def stage_writing(path: str, stages: dict[str, dict]) -> str:
    """The stage whose outputs hold ``path`` (a path from the root), as the locks say."""
    for name, entry in sorted(stages.items()):
        for out in entry.get("outs", []):
            if path == out["path"] or path.startswith(out["path"].rstrip("/") + "/"):
                return name
    raise SiteError(f"{path}: no stage of {' or '.join(LOCKS)} writes it; run dvc repro")


def flat(mapping: dict, prefix: str = "") -> dict[str, object]:
    """A nested mapping as dotted keys, sorted."""
    out: dict[str, object] = {}
    for key in sorted(mapping):
        value = mapping[key]
        dotted = f"{prefix}{key}"
        out.update(flat(value, f"{dotted}.") if isinstance(value, dict) else {dotted: value})
    return out


def params_read(notebook: Path) -> dict[str, object]:
    """``file:key`` -> value of every params key the executed notebook's stage read."""
    meta = json.loads(notebook.read_text(encoding="utf-8"))["metadata"].get("granular_impact", {})
    read = meta.get("params_read", {})
    return {f"{file}:{k}": v for file in sorted(read) for k, v in flat(read[file]).items()}


def figure_pages(root: Path, stages: dict[str, dict]) -> list[FigurePage]:
    """The figures of ``paper/main.tex`` whose files the build has, numbered in the text's
    order (a lab's build drops the virtual figures, as its PDF does)."""
    paper = root / "paper"
    found = [
        figure
        for figure in tex_html.figures((paper / "main.tex").read_text(encoding="utf-8"))
        if all((paper / g).is_file() for g in figure.graphics)
    ]
    text = paper_text(root, found)
    pages: list[FigurePage] = []
    for figure in found:
        pdfs = tuple(paper / g for g in figure.graphics)
        drawn_by = {stage_writing(p.relative_to(root).as_posix(), stages) for p in pdfs}
        if len(drawn_by) != 1:
            raise SiteError(f"{figure.label}: its graphics come from stages {sorted(drawn_by)}")
        (stage,) = drawn_by
        notebook = root / "reports" / "notebooks" / f"{stage}.ipynb"
        pages.append(
            FigurePage(
                number=len(pages) + 1,
                pdfs=pdfs,
                caption_html=text.html(figure.caption),
                stage=stage,
                lock=stages[stage]["_lock"],
                deps=stages[stage].get("deps", []),
                params=params_read(notebook) if notebook.is_file() else {},
            )
        )
    return pages


def paper_text(root: Path, figures: list[tex_html.Figure]) -> tex_html.PaperText:
    """The paper's text helper, its figures' labels numbered as the build has them."""
    text = tex_html.paper_text(root / "paper")
    numbers = {f.label: str(n) for n, f in enumerate(figures, 1) if f.label}
    return dataclasses.replace(text, labels={**text.labels, **numbers})


def write_page(text: str, path: Path) -> None:
    """A page in UTF-8 (as its meta tag says, whatever the locale), written atomically."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(text.encode("utf-8"))


def render_png(pdf: Path, png: Path) -> None:
    """The PDF's first page as a PNG (pdftoppm writes no date into it)."""
    if shutil.which("pdftoppm") is None:
        raise SiteError("pdftoppm not found: run scripts/install-tex.sh (poppler-utils)")
    with atomic_path(png) as tmp:
        stem = tmp.with_suffix("")
        done = subprocess.run(
            ["pdftoppm", "-png", "-r", str(DPI), "-singlefile", str(pdf), str(stem)],
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            raise SiteError(f"{pdf}: pdftoppm failed: {done.stderr.strip()}")
        stem.with_suffix(".png").replace(tmp)


def figure_html(fig: FigurePage) -> str:
    """A figure's page (one folder down)."""
    deps = [
        (html.escape(d["path"]), html.escape(d.get("md5", d.get("hash", ""))))
        for d in sorted(fig.deps, key=lambda d: d["path"])
    ]
    params = [(html.escape(k), html.escape(json.dumps(v))) for k, v in fig.params.items()]
    body = [
        f"<h1>Figure {fig.number}</h1>",
        *(
            f'<p><img src="{fig.png(i)}" alt="Figure {fig.number}"></p>'
            for i in range(len(fig.pdfs))
        ),
        f"<p>{fig.caption_html}</p>",
        f"<h2>Drawn by stage <code>{html.escape(fig.stage)}</code></h2>",
        f'<p>Its executed notebook: <a href="../notebooks/{fig.stage}.html">'
        f"{html.escape(fig.stage)}.ipynb</a>; the figure as the paper has it: "
        + ", ".join(f"<code>{html.escape(p.name)}</code>" for p in fig.pdfs)
        + ".</p>",
        "<h2>Params the stage read</h2>",
        table(params, ("key", "value")) if params else "<p>None.</p>",
        f"<h2>Its inputs, as <code>{html.escape(fig.lock)}</code> records them</h2>",
        table(deps, ("path", "md5"), hash_column=1),
    ]
    return page(f"Figure {fig.number}", "\n".join(body), depth=1)


def render_notebook(notebook: Path) -> str:
    """An executed notebook as one offline HTML page: nbconvert's lab template (code, outputs
    and images inline) without the scripts it would load from a CDN (require.js, MathJax,
    mermaid, widgets); the Markdown cells' formulas are rendered as HTML beforehand, as the
    captions' are (``tex_html.markdown_math``)."""
    offline = (
        "{%- extends 'lab/index.html.j2' -%}\n"
        "{% block html_head_js %}{% endblock html_head_js %}\n"
        "{% block jupyter_widgets %}{% endblock jupyter_widgets %}\n"
        "{% block html_head_js_mathjax %}{% endblock html_head_js_mathjax %}\n"
        "{% block html_head_js_mermaidjs %}{% endblock html_head_js_mermaidjs %}\n"
        "{% block extra_css %}<style>.math { font-style: italic; } "
        ".display { display: block; text-align: center; }</style>"
        "{% endblock extra_css %}\n"
    )
    exporter = HTMLExporter(
        template_file="offline.html.j2",
        extra_loaders=[jinja2.DictLoader({"offline.html.j2": offline})],
    )
    nb = nbformat.read(notebook, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            cell.source = tex_html.markdown_math(cell.source)
    body, _ = exporter.from_notebook_node(nb, resources={"metadata": {"name": notebook.stem}})
    return body


def metrics_html(summary: Path) -> str:
    """``metrics/summary.json`` as a table (a page at the site's root)."""
    metrics = json.loads(summary.read_text(encoding="utf-8"))
    rows = [
        (f"<code>{html.escape(k)}</code>", html.escape(json.dumps(metrics[k])))
        for k in sorted(metrics)
    ]
    body = (
        "<h1>Headline metrics</h1>\n<p>From <code>metrics/summary.json</code> (the DVC metric; "
        '<a href="summary.json">as JSON</a>).</p>\n' + table(rows, ("metric", "value"))
    )
    return page("Metrics", body)


def plots_page(root: Path, out: Path) -> None:
    """``dvc plots show`` of both stage files into ``out`` (the repository's offline page)."""
    done = subprocess.run(
        [sys.executable, "-m", "dvc", "plots", "show", "-o", str(out)],
        cwd=root,
        capture_output=True,
        text=True,
    )
    if done.returncode != 0 or not (out / "index.html").is_file():
        last = " ".join(done.stderr.strip().splitlines()[-1:])
        raise SiteError(f"dvc plots show failed: {last or 'no index.html'}")


def index_html(
    text: tex_html.PaperText, tex: str, figures: list[FigurePage], notebooks: list[str]
) -> str:
    """The site's front page, from the paper's source ``tex``."""
    title = text.html(tex_html.command_argument(tex_html.strip_comments(tex), "title"))
    items = "".join(
        f'<li><a href="figures/{f.name}.html">Figure {f.number}</a>'
        f" (stage <code>{f.stage}</code>)</li>\n"
        for f in figures
    )
    books = "".join(f'<li><a href="notebooks/{n}.html">{n}</a></li>\n' for n in notebooks)
    body = (
        f"<h1>{title}</h1>\n"
        f'<p><a href="main.pdf">The paper (PDF)</a></p>\n'
        f"<h2>Abstract</h2>\n<p>{text.html(tex_html.abstract(tex))}</p>\n"
        f"<h2>Figures</h2>\n<ul>\n{items}</ul>\n"
        f"<h2>Executed notebooks</h2>\n<ul>\n{books}</ul>\n"
        '<h2>Results</h2>\n<ul>\n<li><a href="metrics.html">Headline metrics</a></li>\n'
        '<li><a href="plots/index.html">Plots</a> (<code>dvc plots show</code>)</li>\n</ul>\n'
    )
    return page(html.unescape(_plain(title)), body)


def _plain(fragment: str) -> str:
    """An HTML fragment's text (for a page's title)."""
    return re.sub(r"<[^>]+>", "", fragment)


def build(root: Path, out: Path) -> Path:
    """Write the site of the repository at ``root`` into the folder ``out``; its index."""
    for needed in ("paper/main.tex", "paper/values.tex", "paper/main.pdf", "metrics/summary.json"):
        if not (root / needed).is_file():
            raise SiteError(f"{root / needed}: missing; run dvc repro")
    stages = read_locks(root)
    figures = figure_pages(root, stages)
    notebooks = sorted(p.stem for p in (root / "reports" / "notebooks").glob("*.ipynb"))
    with staged_directory(out, inputs=[root / "paper", root / "reports"]) as stage:
        shutil.copyfile(root / "paper" / "main.pdf", stage / "main.pdf")
        shutil.copyfile(root / "metrics" / "summary.json", stage / "summary.json")
        for fig in figures:
            for index, pdf in enumerate(fig.pdfs):
                render_png(pdf, stage / "figures" / fig.png(index))
            write_page(figure_html(fig), stage / "figures" / f"{fig.name}.html")
        for name in notebooks:
            notebook = root / "reports" / "notebooks" / f"{name}.ipynb"
            write_page(render_notebook(notebook), stage / "notebooks" / f"{name}.html")
        write_page(metrics_html(root / "metrics" / "summary.json"), stage / "metrics.html")
        plots_page(root, stage / "plots")
        tex = (root / "paper" / "main.tex").read_text(encoding="utf-8")
        front = index_html(paper_text(root, []), tex, figures, notebooks)
        write_page(front, stage / "index.html")
    return out / "index.html"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m granular_impact.manuscript.site", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--root", type=Path, default=Path("."), help="the repository (.)")
    parser.add_argument("--out", type=Path, default=Path("site"), help="the site's folder (site)")
    args = parser.parse_args(argv)
    try:
        index = build(args.root.resolve(), args.out)
    except (SiteError, OutputError) as err:
        print(f"site: {err}", file=sys.stderr)
        return REFUSED
    print(f"site: wrote {index}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
