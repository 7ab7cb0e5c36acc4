"""The ``granular-impact`` command: the pipeline's steps with files in and files out, no DVC."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from . import params
from .photron import PhotronError
from .physics import PhysicsError
from .tracking import TrackingError


def _check_params(args: argparse.Namespace) -> None:
    config = params.load(args.params)
    print(f"{args.params}: valid; campaign {config.synthesize.campaign!r}")


def _synthesize(args: argparse.Namespace) -> None:
    from .synthesis import synthesize_campaign

    config = params.load(args.params)
    summary = synthesize_campaign(config, args.raw, args.truth)
    print(f"wrote {len(summary)} runs to {args.raw} (truth in {args.truth})")


def _track(args: argparse.Namespace) -> None:
    from .outputs import write_csv
    from .tracking import Roi, TrackerSettings, track_video

    roi = Roi.parse(args.roi) if args.roi else None
    settings = TrackerSettings(lost_correlation=args.lost_correlation)
    track = track_video(args.video, args.cm_per_px, roi=roi, settings=settings)
    write_csv(track, args.output)
    counts = track["quality"].value_counts().to_dict()
    print(f"{args.video}: {len(track)} frames -> {args.output} ({counts})")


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

    track = commands.add_parser(
        "track",
        help="sub-pixel vertical position of a marker in every frame of a Photron video",
        description="Track a rigid marker (rod band, ball, intruder edge) moving mostly "
        "vertically. Writes frame, t_s (from the trigger frame), z_px, z_cm (down) and quality "
        "(ok | lost | edge); positions of flagged frames are left empty.",
    )
    track.add_argument("video", help="the .cih or .cihx header (the .mraw sits beside it)")
    track.add_argument("--cm-per-px", type=float, required=True, help="image scale")
    track.add_argument(
        "--roi",
        help="region to analyse, 'row0:row1,col0:col1' (default: the "
        "whole frame; the marker is found automatically)",
    )
    track.add_argument(
        "--lost-correlation",
        type=float,
        default=0.6,
        help="match below this flags the frame as lost (default: %(default)s)",
    )
    track.add_argument("-o", "--output", required=True, help="output CSV")
    track.set_defaults(func=_track)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; a refused input prints one line naming the file or key and exits 2."""
    args = build_parser().parse_args(argv)
    try:
        args.func(args)
    except (
        params.ParamsError,
        PhotronError,
        PhysicsError,
        TrackingError,
        FileNotFoundError,
        ValueError,
    ) as err:
        print(f"granular-impact {args.command}: error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
