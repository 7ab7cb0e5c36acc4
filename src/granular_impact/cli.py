"""The ``granular-impact`` command: the pipeline's steps with files in and files out, no DVC."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import params
from .photron import PhotronError
from .physics import PhysicsError


def _check_params(args: argparse.Namespace) -> None:
    config = params.load(args.params)
    print(f"{args.params}: valid; campaign {config.synthesize.campaign!r}")


def _synthesize(args: argparse.Namespace) -> None:
    from .synthesis import synthesize_campaign

    config = params.load(args.params)
    summary = synthesize_campaign(config, args.raw, args.truth)
    print(f"wrote {len(summary)} runs to {args.raw} (truth in {args.truth})")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="granular-impact", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    check = commands.add_parser("check-params", help="validate a params file and exit")
    check.add_argument("params", nargs="?", default="params.yaml")
    check.set_defaults(func=_check_params)

    synth = commands.add_parser(
        "synthesize",
        help="perform the virtual experiment: raw videos, accelerometer records and the truth",
    )
    synth.add_argument("--params", default="params.yaml", help="params file (default: %(default)s)")
    synth.add_argument(
        "--raw",
        default="data/raw",
        help="output folder for what the instruments recorded (default: %(default)s)",
    )
    synth.add_argument(
        "--truth",
        default="data/truth",
        help="output folder for the ground truth (default: %(default)s)",
    )
    synth.set_defaults(func=_synthesize)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; a refused input prints one line naming the file or key and exits 2."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (params.ParamsError, PhotronError, PhysicsError, FileNotFoundError) as err:
        print(f"granular-impact {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
