"""The manuscript's title, abstract and figure captions, read from ``main.tex`` as HTML.

Not a LaTeX engine: enough of the paper's own markup for a reader (the numbers of
``values.tex`` and the paper's argument-free macros substituted, ``\\ifvirtual`` and
``\\virtualonly``/``\\labonly`` resolved as the build set them, emphasis, dashes, and inline
math as Unicode with sub- and superscripts). A command it does not know keeps its argument and
loses its name, so no backslash reaches the page. The executed notebooks' Markdown formulas are
rendered the same way (``markdown_math``).
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field
from pathlib import Path

#: Math commands as Unicode (inside ``$...$``; outside too, as a value may carry one).
SYMBOLS = {
    "alpha": "α", "beta": "β", "gamma": "γ", "delta": "δ", "Delta": "Δ", "epsilon": "ε",
    "eta": "η", "theta": "θ", "kappa": "κ", "lambda": "λ", "mu": "μ", "nu": "ν", "pi": "π",
    "rho": "ρ", "sigma": "σ", "tau": "τ", "phi": "φ", "chi": "χ", "omega": "ω", "Omega": "Ω",
    "pm": "±", "times": "×", "cdot": "·", "approx": "≈", "sim": "∼", "propto": "∝", "le": "≤",
    "leq": "≤", "ge": "≥", "geq": "≥", "ll": "≪", "gg": "≫", "neq": "≠", "infty": "∞",
    "int": "∫", "sum": "∑", "partial": "∂", "circ": "°", "to": "→", "rightarrow": "→",
    "ldots": "…", "dots": "…", "cdots": "⋯", "sqrt": "√", "prime": "′", "degree": "°",
}  # fmt: skip
#: Commands that only typeset (spacing, sizes, references' labels): dropped with no trace.
DROPPED = ("label", "textstyle", "displaystyle", "centering", "noindent", "left", "right")
#: Commands whose argument is shown in an HTML element.
ELEMENTS = {"emph": "em", "textit": "em", "textbf": "strong", "mathrm": "span", "text": "span"}


@dataclass(frozen=True)
class Figure:
    """A figure environment of the text: its graphics (paths from the paper's folder), its
    label and its caption (LaTeX)."""

    graphics: tuple[str, ...]
    label: str
    caption: str


def argument(text: str, start: int) -> tuple[str, int]:
    """The brace-delimited argument opening at ``text[start]`` and the index after it."""
    if start >= len(text) or text[start] != "{":
        return "", start
    depth = 0
    for index in range(start, len(text)):
        if text[index] == "{" and text[index - 1] != "\\":
            depth += 1
        elif text[index] == "}" and text[index - 1] != "\\":
            depth -= 1
            if depth == 0:
                return text[start + 1 : index], index + 1
    raise ValueError(f"unbalanced braces from: {text[start : start + 60]!r}")


def command_argument(text: str, command: str) -> str:
    """The argument of the first ``\\command{...}`` of ``text``, or '' if there is none."""
    found = re.search(rf"\\{command}\s*(?=\{{)", text)
    return argument(text, found.end())[0] if found else ""


def strip_comments(text: str) -> str:
    """``text`` without its ``%`` comments (an escaped ``\\%`` stays)."""
    return re.sub(r"(?<!\\)%.*", "", text)


def simple_macros(tex: str) -> dict[str, str]:
    """``\\newcommand{\\name}{body}`` definitions without arguments (``values.tex`` holds only
    these; ``main.tex`` its shorthands such as ``\\inth``)."""
    macros = {}
    for found in re.finditer(r"\\(?:re)?newcommand\{\\(\w+)\}(?=\{)", tex):
        macros[found.group(1)] = argument(tex, found.end())[0]
    return macros


def figures(main_tex: str) -> list[Figure]:
    """The figure environments of the text, in its order (``figure`` and ``figure*``)."""
    found = []
    body = strip_comments(main_tex)
    for env in re.finditer(r"\\begin\{figure\*?\}(.*?)\\end\{figure\*?\}", body, re.S):
        block = env.group(1)
        graphics = tuple(re.findall(r"\\includegraphics(?:\[[^\]]*\])?\{([^}]+)\}", block))
        if graphics:
            found.append(Figure(graphics, command_argument(block, "label"), caption_of(block)))
    return found


def caption_of(block: str) -> str:
    """The ``\\caption{...}`` of a figure's block (its optional short form skipped)."""
    found = re.search(r"\\caption\s*(?:\[[^\]]*\])?\s*(?=\{)", block)
    return argument(block, found.end())[0] if found else ""


def abstract(main_tex: str) -> str:
    """The text of the abstract environment."""
    found = re.search(r"\\begin\{abstract\}(.*?)\\end\{abstract\}", strip_comments(main_tex), re.S)
    return found.group(1) if found else ""


def resolve_switches(text: str, virtual: bool) -> str:
    """``\\ifvirtual A \\else B \\fi`` (not nested), ``\\virtualonly{A}`` and ``\\labonly{B}``
    as the build set them."""
    pattern = re.compile(r"\\ifvirtual\b(.*?)(?:\\else\b(.*?))?\\fi\b", re.S)
    text = pattern.sub(lambda m: m.group(1) if virtual else (m.group(2) or ""), text)
    for command, keep in (("virtualonly", virtual), ("labonly", not virtual)):
        while (found := re.search(rf"\\{command}\s*(?=\{{)", text)) is not None:
            inner, end = argument(text, found.end())
            text = text[: found.start()] + (inner if keep else "") + text[end:]
    return text


def expand(text: str, macros: dict[str, str], depth: int = 4) -> str:
    """The macros of ``macros`` substituted, those of their bodies too (``depth`` levels)."""
    pattern = re.compile(r"\\([A-Za-z]+)(?![A-Za-z])(\{\})?")
    for _ in range(depth):
        text = pattern.sub(lambda m: macros.get(m.group(1), m.group(0)), text)
        if not any(f"\\{name}" in text for name in macros):
            break
    return text


@dataclass(frozen=True)
class PaperText:
    """What a passage of the paper needs to be read: the macros it may use (``main.tex``'s
    shorthands, then ``values.tex``'s numbers), whether the build is virtual, and the numbers of
    the labels it may cite (``\\ref``, ``\\eqref``)."""

    macros: dict[str, str]
    virtual: bool
    labels: dict[str, str] = field(default_factory=dict)

    def html(self, tex: str) -> str:
        """A LaTeX passage as an HTML fragment (see the module's docstring for what is kept)."""
        text = expand(resolve_switches(strip_comments(tex), self.virtual), self.macros)
        text = html.escape(" ".join(text.split()), quote=False)
        text = re.sub(r"\$([^$]+)\$", lambda m: _math_span(m.group(1)), text)
        return _commands(_typography(text), self.labels)


#: A formula of a Markdown cell: ``$$...$$`` (display) or ``$...$`` on one line, not ``\$``.
MARKDOWN_MATH = re.compile(r"(?<!\\)\$\$(.+?)\$\$|(?<!\\)\$([^$\n]+)\$", re.DOTALL)


def markdown_math(source: str) -> str:
    """A Markdown cell's formulas as HTML, the way the captions' math is rendered (Unicode with
    sub- and superscripts, no script needed), the rest of the cell left to Markdown."""

    def rendered(found: re.Match[str]) -> str:
        display, inline = found.groups()
        # A span either way: a display formula sits inside the paragraph Markdown makes.
        kind = "math display" if display is not None else "math"
        return _commands(_math_span(html.escape(display or inline, quote=False), kind), {})

    return MARKDOWN_MATH.sub(rendered, source)


def _math_span(math: str, kind: str = "math") -> str:
    """Math (HTML-escaped TeX) in its element, of class ``kind``."""
    return f'<span class="{kind}">{_math(math)}</span>'


def _math(math: str) -> str:
    """Inline math: symbols as Unicode, ``x_{ab}`` and ``x^2`` as sub- and superscripts,
    ``\\frac{a}{b}`` as a/b and dotted letters with combining dots."""
    math = re.sub(r"\\(?:mathrm|text|mathit|operatorname)\{([^{}]*)\}", r"\1", math)
    math = re.sub(r"\\frac\{([^{}]*)\}\{([^{}]*)\}", r"(\1)/(\2)", math)
    for accent, mark in (("ddot", "\u0308"), ("dot", "\u0307")):
        math = re.sub(
            rf"\\{accent}\s*(?:\{{(\w)\}}|(\w))", lambda m, k=mark: (m[1] or m[2]) + k, math
        )
    math = re.sub(r"\\([A-Za-z]+)", lambda m: SYMBOLS.get(m.group(1), m.group(0)), math)
    math = math.replace("\\,", "\u2009").replace("\\;", " ").replace("\\!", "")
    for mark, tag in (("_", "sub"), ("^", "sup")):
        math = re.sub(
            rf"\{mark}(?:\{{([^{{}}]*)\}}|(\\?\w|[^\s{{}}]))",
            lambda m, tag=tag: (
                f"<{tag}>{m.group(1) if m.group(1) is not None else m.group(2)}</{tag}>"
            ),
            math,
        )
    return math


def _typography(text: str) -> str:
    for tex, char in (
        ("---", "—"),
        ("--", "–"),
        ("``", "“"),
        ("''", "”"),
        ("\\%", "%"),
        ("\\&amp;", "&amp;"),
        ("\\_", "_"),
        ("\\#", "#"),
        ("\\,", "\u2009"),
        ("\\ ", " "),
        ("~", "\u00a0"),
        ("\\\\", " "),
    ):
        text = text.replace(tex, char)
    return text


def _commands(text: str, labels: dict[str, str]) -> str:
    """LaTeX commands left after the macros: known ones rendered, others without their name."""
    pattern = re.compile(r"\\([A-Za-z]+)\*?(?:\[[^\]]*\])?")
    out, position = [], 0
    while (found := pattern.search(text, position)) is not None:
        out.append(text[position : found.start()])
        name = found.group(1)
        inner, end = argument(text, found.end())
        position = end
        if name in SYMBOLS:
            out.append(SYMBOLS[name] + inner)
        elif name in ("cite", "citep", "citet"):
            out.append(f"[{', '.join(part.strip() for part in inner.split(','))}]")
        elif name in ("ref", "eqref"):
            number = labels.get(inner, inner)
            out.append(f"({number})" if name == "eqref" else number)
        elif name in ELEMENTS:
            tag = ELEMENTS[name]
            out.append(f"<{tag}>{_commands(inner, labels)}</{tag}>")
        elif name not in DROPPED:
            out.append(_commands(inner, labels))
    out.append(text[position:])
    return "".join(out).replace("{", "").replace("}", "")


def equation_numbers(main_tex: str) -> dict[str, str]:
    """The labels of the main text's numbered equations (before ``\\appendix``, whose numbers
    RevTeX prefixes) -> their numbers: one per ``equation``, one per row of an ``align``."""
    body = strip_comments(main_tex).split("\\appendix", 1)[0]
    numbers: dict[str, str] = {}
    count = 0
    for env in re.finditer(r"\\begin\{(equation|align)\}(.*?)\\end\{\1\}", body, re.S):
        for row in env.group(2).split("\\\\") if env.group(1) == "align" else [env.group(2)]:
            if "\\nonumber" in row or "\\notag" in row:
                continue
            count += 1
            label = command_argument(row, "label")
            if label:
                numbers[label] = str(count)
    return numbers


def heading_numbers(main_tex: str) -> dict[str, str]:
    """The labels of sections and subsections -> their numbers as RevTeX prints a reference:
    sections I, II, ... and subsections "V A"; after ``\\appendix``, A, B, ... and "A 1"."""
    numbers: dict[str, str] = {}
    appendix, section, subsection = False, 0, 0
    pattern = re.compile(r"\\(appendix)\b|\\(section|subsection)\*?(?=[{\[])|\\label\{([^}]+)\}")
    current = ""
    for found in pattern.finditer(strip_comments(main_tex)):
        if found.group(1):
            appendix, section = True, 0
        elif found.group(2) == "section":
            section, subsection = section + 1, 0
            current = chr(ord("A") + section - 1) if appendix else _roman(section)
        elif found.group(2) == "subsection":
            subsection += 1
            sub = str(subsection) if appendix else chr(ord("A") + subsection - 1)
            current = f"{current.split()[0]} {sub}"
        elif found.group(3).startswith(("sec:", "app:")):
            numbers[found.group(3)] = current
    return numbers


def _roman(number: int) -> str:
    digits = ((10, "X"), (9, "IX"), (5, "V"), (4, "IV"), (1, "I"))
    out = ""
    for value, letters in digits:
        while number >= value:
            out, number = out + letters, number - value
    return out


def paper_text(paper_dir: Path) -> PaperText:
    """The paper's macros, its build (``values.tex`` sets ``\\virtualtrue`` or not) and the
    numbers of its equations and sections (figures are numbered by whoever knows which the
    build has)."""
    values = (paper_dir / "values.tex").read_text(encoding="utf-8")
    main = (paper_dir / "main.tex").read_text(encoding="utf-8")
    macros = simple_macros(strip_comments(main))
    macros.update(simple_macros(values))
    labels = {**equation_numbers(main), **heading_numbers(main)}
    return PaperText(macros, "\\virtualtrue" in values, labels)
