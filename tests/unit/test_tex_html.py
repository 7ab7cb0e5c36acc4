"""The paper's captions and abstract as HTML (``granular_impact.manuscript.tex_html``)."""

from __future__ import annotations

from granular_impact.manuscript import tex_html
from tests.helpers import ROOT

TEX = r"""
\newcommand{\inth}{\textstyle\int h\,\dd z}
\newcommand{\dd}{\mathrm{d}}
\section{Intro}\label{sec:intro}
\begin{equation} a = b \label{eq:one} \end{equation}
\begin{align} c &= d \label{eq:two}\\ e &= f \nonumber\\ g &= h \label{eq:three} \end{align}
\section{Model}
\subsection{Details}\label{sec:details}
\begin{figure}
\includegraphics[width=\columnwidth]{figures/fig1.pdf}
\caption[short]{Drag $\inth$ of $\rho_g^{1/2}t_{\mathrm{stop}}$ and $\dot z$, see
  Eq.~\eqref{eq:three} and Sec.~\ref{sec:details}% a comment
  \ifvirtual (virtual)\else (lab)\fi\virtualonly{ on the truth}\labonly{ measured} --- \emph{done}
  \cite{a, b} \unknown{kept} 5\,\%.}
\label{fig:one}
\end{figure}
\appendix
\section{Numerics}\label{app:numerics}
\begin{equation} x = y \label{eq:appendix} \end{equation}
"""


def _text(virtual: bool) -> tex_html.PaperText:
    macros = {**tex_html.simple_macros(TEX), "Spread": "2.5"}
    labels = {**tex_html.equation_numbers(TEX), **tex_html.heading_numbers(TEX)}
    return tex_html.PaperText(macros, virtual, labels)


def test_a_caption_reads_as_html_with_numbers_and_no_latex() -> None:
    (figure,) = tex_html.figures(TEX)
    assert figure.graphics == ("figures/fig1.pdf",) and figure.label == "fig:one"
    html = _text(virtual=True).html(figure.caption)
    assert "\\" not in html and "{" not in html and "comment" not in html
    assert '<span class="math">∫ h\u2009d z</span>' in html
    assert "ρ<sub>g</sub><sup>1/2</sup>t<sub>stop</sub>" in html and "z\u0307" in html
    assert "Eq.\u00a0(3)" in html and "Sec.\u00a0II A" in html
    assert "(virtual) on the truth — <em>done</em> [a, b] kept 5\u2009%." in html


def test_the_lab_build_reads_the_lab_wording() -> None:
    html = _text(virtual=False).html(tex_html.figures(TEX)[0].caption)
    assert "(lab) measured" in html and "virtual" not in html and "truth" not in html


def test_equations_and_headings_are_numbered_as_revtex_prints_them() -> None:
    assert tex_html.equation_numbers(TEX) == {"eq:one": "1", "eq:two": "2", "eq:three": "3"}
    assert tex_html.heading_numbers(TEX) == {
        "sec:intro": "I",
        "sec:details": "II A",
        "app:numerics": "A",
    }


def test_every_caption_and_the_abstract_of_the_paper_leave_no_latex() -> None:
    tex = (ROOT / "paper" / "main.tex").read_text()
    macros = tex_html.simple_macros(tex)
    labels = {**tex_html.equation_numbers(tex), **tex_html.heading_numbers(tex)}
    for virtual in (True, False):
        text = tex_html.PaperText(macros, virtual, labels)
        passages = [tex_html.abstract(tex), *(f.caption for f in tex_html.figures(tex))]
        for passage in passages:
            html = text.html(passage)
            assert "\\" not in html and "$" not in html, html
