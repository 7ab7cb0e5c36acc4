"""Copy the columns a plot draws from a stage's output into a small git-tracked file.

The files of the ``plots:`` sections are these copies, under ``reports/plots/`` (``cache:
false`` outputs of the stages ``plot_data`` and ``virtual_plot_data``).

The stage outputs themselves live in DVC's cache, which a fresh clone does not have, so plots
that read them fail there; these copies make ``dvc plots show`` and ``dvc plots diff main
<experiment>`` work from git alone. Six significant digits are finer than a plot resolves, and
keep the files small.

Run as ``python -m granular_impact.manuscript.plot_data SRC OUT COLUMN [COLUMN ...]``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from granular_impact.io.outputs import OutputError, write_csv

#: Exit status of a refused input.
REFUSED = 2


class PlotDataError(ValueError):
    """A source the plot's columns cannot be copied from; the message names it."""


def write_plot_data(src: Path, out: Path, columns: Sequence[str]) -> None:
    """``columns`` of the CSV ``src``, in that order, written to ``out``."""
    try:
        frame = pd.read_csv(src)
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as err:
        raise PlotDataError(f"{src}: not a readable CSV ({err})") from None
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise PlotDataError(f"{src}: no column {', '.join(missing)} (a plot draws it)")
    write_csv(frame[list(columns)], out, float_format="%.6g")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m granular_impact.manuscript.plot_data",
        description=__doc__.splitlines()[0],
    )
    parser.add_argument("src", type=Path, help="a stage's CSV")
    parser.add_argument("out", type=Path, help="the plot's copy (under reports/plots/)")
    parser.add_argument("columns", nargs="+", metavar="COLUMN", help="the columns drawn")
    args = parser.parse_args(argv)
    try:
        write_plot_data(args.src, args.out, args.columns)
    except (PlotDataError, OutputError) as err:
        print(f"plot_data: {err}", file=sys.stderr)
        return REFUSED
    return 0


if __name__ == "__main__":
    sys.exit(main())
