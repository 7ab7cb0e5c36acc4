"""Science gates: thresholds on the validation and numerics reports that a change must not cross.

CI compares the rebuilt outputs with the committed ``dvc.lock`` byte for byte, which only says
that a build is reproducible; a change that worsens the recovered drag or the stopping times
would be committed with its new lock and pass. The gates file (``tests/science_gates.yaml``)
lists, per campaign, a report path and the bound its value must respect, set from what the code
achieves with a stated margin. ``python -m granular_impact.checks.gates`` checks a build's
``reports/stages`` against them; the tests run it on the small campaign, CI on the paper one.

A path is a list of keys into ``reports/stages/<first key>.json``; ``"*"`` stands for every
key at that level (every group), so one gate bounds them all. A yes/no value counts as 1 or 0.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

#: A gates file larger than this is not a gates file.
MAX_GATES_BYTES = 1_000_000


class GateError(ValueError):
    """A gates file that cannot be read, or a path missing from the reports."""


@dataclass(frozen=True)
class Gate:
    """One bound: ``path`` into the reports, and the lowest and/or highest value allowed."""

    path: tuple[str, ...]
    low: float | None
    high: float | None

    @property
    def name(self) -> str:
        return ".".join(self.path)


def load_gates(path: str | Path, campaign: str) -> list[Gate]:
    """The gates of ``campaign`` in a gates file; refuses unknown keys and empty bounds."""
    path = Path(path)
    if path.stat().st_size > MAX_GATES_BYTES:
        raise GateError(f"{path}: larger than {MAX_GATES_BYTES} bytes")
    document = yaml.safe_load(path.read_text()) or {}
    if campaign not in document:
        raise GateError(f"{path}: no gates for campaign {campaign!r} (has {sorted(document)})")
    gates = []
    for i, entry in enumerate(document[campaign]):
        where = f"{path}: {campaign}[{i}]"
        if not isinstance(entry, dict) or set(entry) - {"path", "min", "max"}:
            raise GateError(f"{where}: a gate is a mapping of path, min and/or max")
        if "min" not in entry and "max" not in entry:
            raise GateError(f"{where}: a gate needs min or max")
        keys = entry.get("path")
        if not (isinstance(keys, list) and keys and all(isinstance(k, str) for k in keys)):
            raise GateError(f"{where}: path must be a list of keys")
        bounds = [entry.get(k) for k in ("min", "max")]
        if any(b is not None and not isinstance(b, int | float) for b in bounds):
            raise GateError(f"{where}: min and max must be numbers")
        gates.append(Gate(tuple(keys), *bounds))
    return gates


def _values(tree: object, keys: tuple[str, ...], trail: tuple[str, ...]) -> Iterator[tuple]:
    """(path, value) of every leaf the keys reach, ``"*"`` expanded."""
    if not keys:
        yield trail, tree
        return
    if not isinstance(tree, dict):
        raise GateError(f"{'.'.join(trail)} is not a mapping in the reports")
    head, rest = keys[0], keys[1:]
    names = sorted(tree) if head == "*" else [head]
    for name in names:
        if name not in tree:
            raise GateError(f"{'.'.join((*trail, name))} is missing from the reports")
        yield from _values(tree[name], rest, (*trail, name))


def check(gates: list[Gate], reports_dir: str | Path) -> list[str]:
    """One line per value that crosses its bound (or is not a finite number); empty if none."""
    reports: dict[str, object] = {}
    failures = []
    for gate in gates:
        report = Path(reports_dir) / f"{gate.path[0]}.json"
        if gate.path[0] not in reports:
            if not report.exists():
                raise GateError(f"{report} is missing (gate {gate.name})")
            reports[gate.path[0]] = json.loads(report.read_text())
        for trail, value in _values(reports[gate.path[0]], gate.path[1:], gate.path[:1]):
            name = ".".join(trail)
            if isinstance(value, bool):  # a yes/no check (on the Pareto front): 1 or 0
                value = float(value)
            if not isinstance(value, int | float):
                failures.append(f"{name} = {value!r}: not a number")
            elif not math.isfinite(value):
                failures.append(f"{name} = {value}: not finite")
            elif gate.low is not None and value < gate.low:
                failures.append(f"{name} = {value:.6g} is below its gate {gate.low:g}")
            elif gate.high is not None and value > gate.high:
                failures.append(f"{name} = {value:.6g} is above its gate {gate.high:g}")
    return failures


def main(argv: Sequence[str] | None = None) -> int:
    """Check a build's reports against a campaign's gates: exit 0, or 1 listing every crossing."""
    parser = argparse.ArgumentParser(prog="python -m granular_impact.checks.gates")
    parser.add_argument("gates", help="gates file, e.g. tests/science_gates.yaml")
    parser.add_argument("reports", help="the build's reports/stages folder")
    parser.add_argument("--campaign", required=True, help="which campaign's gates (paper, small)")
    args = parser.parse_args(argv)
    try:
        gates = load_gates(args.gates, args.campaign)
        failures = check(gates, args.reports)
    except (GateError, OSError, yaml.YAMLError, json.JSONDecodeError) as err:
        print(f"gates: error: {err}", file=sys.stderr)
        return 2
    for line in failures:
        print(f"gates: FAIL {line}", file=sys.stderr)
    print(f"gates: {len(gates)} gates, {len(failures)} crossed ({args.campaign})")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
