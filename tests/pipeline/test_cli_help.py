"""The command line a user expects: --version, help on every option, examples in every --help,
plain text, and an option for every params key a refusal names."""

from __future__ import annotations

import argparse
import ast
import dataclasses

import pytest

from granular_impact import params
from granular_impact.analysis.config import DragConfig, SmoothingConfig, TrackerConfig
from granular_impact.pipeline.cli import build_parser
from tests.helpers import ROOT, run_cli


def test_version() -> None:
    done = run_cli("--version")
    assert done.returncode == 0
    assert done.stdout.startswith("granular-impact 0.")


def test_every_command_has_examples_and_every_option_help() -> None:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    for name, command in commands.choices.items():
        text = command.format_help()
        assert f"examples:\n  granular-impact {name}" in text, name
        for action in command._actions:
            assert action.help, f"{name}: {action.option_strings or action.dest} has no help"


def _commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {"granular-impact": parser, **commands.choices}


def test_help_shows_no_rst_markup() -> None:
    for name, command in _commands().items():
        assert "``" not in command.format_help(), name


#: The module whose refusals each command passes on, and the params sections it may name.
REFUSING = {
    "kinematics": (
        "analysis/kinematics.py",
        {"smoothing": SmoothingConfig, "constants": params.ConstantsConfig},
    ),
    "drag": ("analysis/drag.py", {"drag": DragConfig}),
    "track": ("analysis/tracking.py", {"tracking.method": TrackerConfig}),
}


@pytest.mark.parametrize("name", REFUSING)
def test_every_key_a_refusal_names_has_an_option(name: str) -> None:
    """A params key in a message of the code a command runs is set by an option of that command
    whose help names the key (the refusals themselves: test_command_line.py)."""
    module, sections = REFUSING[name]
    tree = ast.parse((ROOT / "src" / "granular_impact" / module).read_text())
    texts = [n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)]
    keys = [f"{s}.{f.name}" for s, config in sections.items() for f in dataclasses.fields(config)]
    named = [key for key in keys if any(isinstance(t, str) and key in t for t in texts)]
    helps = " ".join(a.help or "" for a in _commands()[name]._actions)
    assert not [key for key in named if key not in helps], named
