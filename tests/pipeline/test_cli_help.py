"""The command line a user expects: --version, help on every option, examples in every --help."""

from __future__ import annotations

import argparse

from granular_impact.pipeline.cli import build_parser
from tests.helpers import run_cli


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
