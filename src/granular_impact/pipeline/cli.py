"""The ``granular-impact`` command: the pipeline's steps with files in and files out, no DVC.

Every error ends in one line on stderr naming the file, run or key, and exit status 2, with no
output written; an output onto one of the inputs is refused before any work. An unexpected
failure (a bug) ends in one line naming a log file that holds the traceback, and exit status 3.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.metadata
import sys
import tempfile
import traceback
import typing
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from granular_impact import params
from granular_impact.analysis.config import (
    GRAVITY_M_S2,
    CollapseConfig,
    DragConfig,
    SmoothingConfig,
    TrackerConfig,
    TrackingConfig,
    check_gravity,
)
from granular_impact.manuscript.config import FiguresConfig

if typing.TYPE_CHECKING:
    from granular_impact.experiment.config import Experiment

#: Exit status of a refused input, and of an unexpected failure.
REFUSED, FAILED = 2, 3

#: Numeric options and the params.yaml key whose bounds they must meet (None: finite only).
_OPTION_BOUNDS: dict[str, tuple[type, str] | None] = {
    "lost_correlation": (TrackerConfig, "lost_correlation"),
    "contact_row_px": None,
    "width_fraction": (SmoothingConfig, "width_fraction"),
    "max_gap_frames": (SmoothingConfig, "max_gap_frames"),
    "resume_tolerance_cm": (SmoothingConfig, "resume_tolerance_cm"),
    "kp_cutoff": (DragConfig, "kp_cutoff"),
    "min_relative_dk": (DragConfig, "min_relative_dk"),
    "min_runs": (DragConfig, "min_runs"),
    "max_band_fraction": (DragConfig, "max_band_fraction"),
}
#: Numeric options that stand for a column of runs.csv, checked as that column is.
_OPTION_COLUMNS = ("cm_per_px", "mass_kg", "slope")


def _check_options(args: argparse.Namespace) -> None:
    """Refuse a numeric option out of the range its params.yaml key or runs.csv column allows,
    before any work."""
    for dest in (*_OPTION_BOUNDS, *_OPTION_COLUMNS):
        value = getattr(args, dest, None)
        if value is None:
            continue
        option = "--" + dest.replace("_", "-")
        if dest in _OPTION_COLUMNS:
            # Imported here: the runs table needs numpy, and check-params must stay light.
            from granular_impact.io.runs import check_value

            check_value(dest, value, option)
        else:
            params.check_number(value, option, *(_OPTION_BOUNDS[dest] or ()))
    if getattr(args, "g", None) is not None:
        check_gravity(args.g, "--g", params.ParamsError)


@dataclass(frozen=True)
class _LabParams:
    """Every section of the lab's params.yaml (each stage loads only the ones it reads)."""

    constants: params.ConstantsConfig
    tracking: TrackingConfig
    smoothing: SmoothingConfig
    drag: DragConfig
    collapse: CollapseConfig
    figures: FiguresConfig


def _check_params(args: argparse.Namespace) -> None:
    """Every section of the given files (by default the lab's params.yaml and, where it exists,
    virtual/params.yaml), each against its room's schema, and the references between them."""
    from granular_impact.checks import config as checks
    from granular_impact.experiment.config import LAB_PARAMS, VIRTUAL_PARAMS

    paths = args.params or [LAB_PARAMS, *([VIRTUAL_PARAMS] if VIRTUAL_PARAMS.exists() else [])]
    if args.stamp:
        from granular_impact.io.outputs import check_outputs, write_text

        check_outputs([args.stamp], paths)
    lab_sections = {f.name for f in dataclasses.fields(_LabParams)}
    virtual_sections = {f.name for f in dataclasses.fields(checks.CheckParams)} - lab_sections
    found: set[str] = set()
    for path in paths:
        for name in params.names(path):
            if name not in lab_sections | virtual_sections:
                allowed = ", ".join(sorted(lab_sections | virtual_sections))
                raise params.ParamsError(f"{path}: unknown section {name!r}; allowed: {allowed}")
            found.add(name)
    said = []
    if found & lab_sections:
        lab = params.load(_LabParams, *paths)
        said.append("the lab's sections")
    if found & virtual_sections:
        virtual = params.load(checks.CheckParams, *paths)
        said.append(f"the virtual experiment's (campaign {virtual.synthesize.campaign!r})")
        if found & lab_sections:
            _check_selections(virtual, lab.collapse, lab.figures, paths[0])
    checked = ", ".join(map(str, paths))
    print(f"{checked}: valid; {' and '.join(said) or 'no sections'}")
    if args.stamp:
        # The files' names only: a knob's edit re-runs the check, not every stage after it.
        write_text(f"{checked}: valid (granular-impact check-params)\n", args.stamp)


def _check_selections(
    experiment: Experiment, col: CollapseConfig, fig: FiguresConfig, where: Path
) -> None:
    """The families of ``collapse`` and the drops of ``figures`` exist in the virtual campaign,
    so that switching campaigns cannot leave a figure or a collapse without its runs."""
    from granular_impact.experiment.config import drops

    planned = drops(experiment.campaign())
    target, slope, width, height = range(4)  # positions in a planned drop
    wanted = {
        "collapse.shape_target, collapse.shape_width_cm": {
            target: col.shape_target,
            width: col.shape_width_cm,
        },
        "collapse.width_target, collapse.width_slope": {
            target: col.width_target,
            slope: col.width_slope,
        },
        "collapse.density_slope, collapse.density_width_cm": {
            slope: col.density_slope,
            width: col.density_width_cm,
        },
        "figures.trajectory_height_cm (in the shape family of collapse)": {
            target: col.shape_target,
            width: col.shape_width_cm,
            height: fig.trajectory_height_cm,
        },
        "figures.pairs_target, figures.pairs_slope, figures.pairs_width_cm": {
            target: fig.pairs_target,
            slope: fig.pairs_slope,
            width: fig.pairs_width_cm,
        },
    }
    for keys, values in wanted.items():
        if not any(all(drop[i] == v for i, v in values.items()) for drop in planned):
            raise params.ParamsError(
                f"{where}: {keys}: no drop of the virtual campaign "
                f"{experiment.synthesize.campaign!r} (synthesize.campaign) has these values"
            )


def _synthesize(args: argparse.Namespace) -> None:
    from granular_impact.experiment import config as experiment
    from granular_impact.experiment.synthesis import synthesize_campaign

    config = experiment.load(args.params, args.lab_params)
    summary = synthesize_campaign(config, args.raw, args.truth)
    print(f"wrote {len(summary)} runs to {args.raw} (truth in {args.truth})")


def _track(args: argparse.Namespace) -> None:
    from granular_impact.analysis.tracking import Roi, lock_and_track
    from granular_impact.io.outputs import check_outputs, write_csv
    from granular_impact.io.photron import parse_header

    header = parse_header(args.video)
    inputs = [header.header_path, header.mraw_path]
    if args.contact_video:
        still = parse_header(args.contact_video)
        inputs += [still.header_path, still.mraw_path]
    outputs = [args.output, args.preview] if args.preview else [args.output]
    check_outputs(outputs, inputs)
    roi = Roi.parse(args.roi) if args.roi else None
    settings = TrackerConfig(lost_correlation=args.lost_correlation)
    tracked = lock_and_track(
        args.video, args.cm_per_px, roi=roi, settings=settings, reference=args.reference_frame
    )
    track = tracked.track
    contact = ""
    if args.contact_video or args.flat or args.cone:
        from granular_impact.analysis.surface import measure_contact

        still = Path(args.contact_video) if args.contact_video else None
        found = measure_contact(Path(args.video), tracked, still, args.flat, settings)
        contact = (
            f", contact_row_px {found['contact_row_px']:.4f} (kinematics --contact-row-px; "
            f"from {found['contact_source'] or 'nothing'}, the still's "
            f"{found['still_contact_row_px']:.4f})"
        )
    write_csv(track, args.output)
    if args.preview:
        from granular_impact.analysis.preview import save_preview

        save_preview(args.preview, args.video, track, tracked.window, tracked.columns)
    counts = track["quality"].value_counts()
    frames = ", ".join(f"{counts.get(q, 0)} {q}" for q in ("ok", "lost", "edge"))
    if tracked.spliced:
        frames += f", {tracked.spliced} of them resuming away from the motion after a gap"
    z = track["z_cm"]
    drift = (
        f", columns following it {tracked.drift_px:+.1f} px sideways" if tracked.drift_px else ""
    )
    if tracked.shake_px:
        drift += f", camera shake up to {tracked.shake_px:.2f} px taken out of z"
    print(
        f"{args.video}: {len(track)} frames ({frames}), z {z.min():.3f} to {z.max():.3f} cm, "
        f"travel {tracked.travel_px:.1f} px{drift}; {tracked.lock}{contact} -> {args.output}"
    )


def _kinematics(args: argparse.Namespace) -> None:
    import pandas as pd

    from granular_impact.analysis.kinematics import kinematics
    from granular_impact.io.outputs import check_outputs, write_csv

    check_outputs([args.output, *([args.events] if args.events else [])], [args.track])
    config = SmoothingConfig(
        width_fraction=args.width_fraction,
        max_gap_frames=args.max_gap_frames,
        resume_tolerance_cm=args.resume_tolerance_cm,
    )
    contact_cm = None
    if args.contact_row_px is not None:
        contact_cm = args.contact_row_px * _track_scale(args.track)
    frame, summary = kinematics(args.track, args.mass_kg, args.slope, config, args.g, contact_cm)
    write_csv(frame, args.output)
    if args.events:
        write_csv(pd.DataFrame([{"run": Path(args.output).stem, **summary}]), args.events)
    print(", ".join(f"{k} = {_shown(v)}" for k, v in summary.items()))


def _shown(value: float | bool) -> str:
    """A value of the kinematics summary as printed: a flag as the events CSV writes it
    (``True``), not as a number."""
    return str(value) if isinstance(value, bool) else f"{value:.6g}"


def _track_scale(path: str | Path) -> float:
    """cm per px of a track CSV (its z_cm over its z_px, as the tracker wrote them), to convert
    a contact row in px, the unit the track stage's summary.csv records it in."""
    import numpy as np

    from granular_impact.io.tables import read_table

    track = read_table(Path(path), ("z_px", "z_cm"), ValueError, "track")
    z_px = track["z_px"].to_numpy(float)
    z_cm = track["z_cm"].to_numpy(float)
    usable = np.isfinite(z_px) & np.isfinite(z_cm) & (np.abs(z_px) > 1e-9)
    if not usable.any():
        raise ValueError(f"{path}: no frame with z_px and z_cm to convert --contact-row-px with")
    return float(np.median(z_cm[usable] / z_px[usable]))


def _drag(args: argparse.Namespace) -> None:
    from granular_impact.analysis.drag import (
        DragError,
        check_impact_energies,
        group_drag,
        read_events,
        read_kinematics,
    )
    from granular_impact.io.outputs import check_outputs, write_csv

    check_outputs([args.output], [*args.kinematics, *args.events])
    runs = [Path(p).stem for p in args.kinematics]
    repeated = sorted({r for r in runs if runs.count(r) > 1})
    if repeated:
        raise DragError(f"run {repeated[0]!r}: more than one kinematics file (runs are file stems)")
    events = read_events([Path(p) for p in args.events], runs)
    check_impact_energies(events, args.mass_kg, ", ".join(args.events), "--mass-kg")
    kinematics = [read_kinematics(p) for p in args.kinematics]
    config = DragConfig(
        kp_cutoff=args.kp_cutoff,
        min_relative_dk=args.min_relative_dk,
        min_runs=args.min_runs,
        max_band_fraction=args.max_band_fraction,
    )
    table, stats = group_drag(kinematics, events, args.mass_kg, config)
    write_csv(table, args.output)
    print(", ".join(f"{k} = {v}" for k, v in stats.items()))


class _Parser(argparse.ArgumentParser):
    """argparse with its usage errors in one line, like every other refusal."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(REFUSED, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


class _Help(argparse.HelpFormatter):
    """Help wrapped to the terminal, except the examples, which keep their lines."""

    def _fill_text(self, text: str, width: int, indent: str) -> str:
        if text.startswith("examples:"):
            return text
        return super()._fill_text(text, width, indent)


def _examples(*lines: str) -> dict[str, typing.Any]:
    """The keywords that end a command's --help with examples."""
    text = "\n".join(f"  granular-impact {line}" for line in lines)
    return {"epilog": f"examples:\n{text}", "formatter_class": _Help}


def _add_check_params(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the check-params subcommand and its options."""
    check = commands.add_parser(
        "check-params",
        help="validate params files and exit",
        description="Validate params files: every section present, every key, bound and "
        "cross-reference (the virtual campaign has the runs and groups that numerics.*, "
        "figures.* and collapse.* name). Without FILE: params.yaml and, where it exists, "
        "virtual/params.yaml.",
        **_examples("check-params", "check-params my-params.yaml virtual/params.yaml"),
    )
    check.add_argument("params", nargs="*", type=Path, metavar="FILE", help="params files")
    check.add_argument(
        "--stamp",
        type=Path,
        metavar="PATH",
        help="once valid, write PATH, whose bytes name the files but not their values (the "
        "output of the DVC stage that checks the params before the stages that read them)",
    )
    check.set_defaults(func=_check_params)


def _add_synthesize(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the synthesize subcommand and its options."""
    synth = commands.add_parser(
        "synthesize",
        help="perform the virtual experiment: raw videos, accelerometer records and the truth",
        **_examples(
            "synthesize",
            "synthesize --params virtual/params.yaml --raw /tmp/raw --truth /tmp/truth",
        ),
    )
    synth.add_argument(
        "--params",
        default="virtual/params.yaml",
        help="the virtual experiment's params file (default: %(default)s)",
    )
    synth.add_argument(
        "--lab-params",
        default="params.yaml",
        help="the params file with the constants (default: %(default)s)",
    )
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


def _add_track(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the track subcommand and its options."""
    track = commands.add_parser(
        "track",
        help="sub-pixel vertical position of a marker in every frame of a Photron video",
        description="Track a rigid marker (rod band, ball, intruder edge) moving mostly "
        "vertically. Writes frame, t_s (from the trigger frame), z_px, z_cm (down) and quality "
        "(ok | lost | edge), match (normalised correlation) and residual (fit residual) per "
        "frame; positions of flagged frames are left empty. Prints one line: frames ok, lost "
        "and edge, the z range and travel, how far the columns read followed a marker "
        "drifting sideways, the camera shake taken out of z (measured on a static edge), and "
        "where it locked (in which frame): the rows and columns of the "
        "moving edges it chose, their score (in noise levels) and the runner-up's. Without "
        "--roi, an ambiguous choice (another structure moving in other columns, one cut by the "
        "frame's edge, a surface that only shifted) is refused, listing the candidates and the "
        "--roi that picks each.",
        **_examples(
            "track run07.cihx --cm-per-px 0.04 -o run07_track.csv",
            "track run07.cih --cm-per-px 0.04 --roi 0:400,300:340 -o run07_track.csv",
            "track run07.cihx --cm-per-px 0.04 -o run07_track.csv --preview run07.png",
        ),
    )
    track.add_argument("video", help="the .cih or .cihx header (the .mraw sits beside it)")
    track.add_argument("--cm-per-px", type=float, required=True, help="image scale")
    track.add_argument(
        "--roi",
        help="region to analyse, 'row0:row1,col0:col1' (default: the "
        "whole frame; the marker is found automatically)",
    )
    track.add_argument(
        "--reference-frame",
        type=int,
        help="frame to find the marker in, all in view (default: the first of frames 0, 1/8, "
        "1/4 and 3/8 into the record in which it is)",
    )
    track.add_argument(
        "--lost-correlation",
        type=float,
        default=TrackerConfig.lost_correlation,
        help="match below this flags the frame as lost, tracking.method.lost_correlation "
        "(default: %(default)s)",
    )
    track.add_argument(
        "--contact-video",
        metavar="STILL",
        help="header of a still of the intruder resting with its tip on the bed, in the same "
        "framing (runs.csv's contact_video): prints the run's contact row, contact_row_px "
        "(the band's height above the cone's tip in the opening frames, or else the still's, "
        "moved to this run's bed surface)",
    )
    shape = track.add_mutually_exclusive_group()
    shape.add_argument(
        "--flat",
        action="store_true",
        help="the intruder has a flat face (slope 0): the face's bottom edge in the opening "
        "frames gives the band's height above contact (the still's only where none shows)",
    )
    shape.add_argument(
        "--cone",
        action="store_true",
        help="the intruder is a cone (slope > 0): its apex in the opening frames, where lines "
        "fitted to its two flanks meet, gives the band's height above contact, with or "
        "without --contact-video (the still's only where the frames show no apex)",
    )
    track.add_argument("-o", "--output", required=True, help="output CSV")
    track.add_argument(
        "--preview",
        metavar="PNG",
        help="also draw the first frame with the locked marker window, and the track",
    )
    track.set_defaults(func=_track)


def _add_kinematics(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the kinematics subcommand and its options."""
    kin = commands.add_parser(
        "kinematics",
        help="velocity, acceleration, impact and stop from a track",
        description="Smooth z(t) of a track CSV (frame, t_s, z_cm, quality) into v(t), a(t); "
        "locate impact and stop. Writes every frame of the record, the free fall before the "
        "impact included: t_s and z_cm counted from the impact (negative before it), v_m_s, "
        "a_m_s2, quality (ok | bridged). Prints t_impact_s (on the track's clock, from the "
        "trigger frame), v_i_m_s, K_i_J, t_stop_s (from the impact), z_stop_cm (below the "
        "impact), stopped, sigma_frames. An option whose help names a params.yaml key sets "
        "that key.",
        **_examples(
            "kinematics run07_track.csv --mass-kg 0.101 -o run07_kin.csv",
            "kinematics run07_track.csv --mass-kg 0.101 --slope 2.1 --contact-row-px 212.37 "
            "-o run07_kin.csv --events run07_events.csv",
        ),
    )
    kin.add_argument("track", help="track CSV from 'granular-impact track'")
    kin.add_argument("--mass-kg", type=float, required=True, help="intruder mass, kg")
    kin.add_argument("--slope", type=float, default=0.0, help="cone slope s (0: flat)")
    kin.add_argument(
        "--contact-row-px",
        type=float,
        help="the marker's row (px) with the tip resting on the bed surface, as the track "
        "stage's summary.csv records it (contact_row_px; 'track --contact-video' prints it); "
        "without it the impact is where the track leaves free fall",
    )
    kin.add_argument(
        "--width-fraction",
        type=float,
        default=SmoothingConfig.width_fraction,
        help="Gaussian window / record length, smoothing.width_fraction (default: %(default)s)",
    )
    kin.add_argument(
        "--max-gap-frames",
        type=int,
        default=SmoothingConfig.max_gap_frames,
        help="longest run of lost frames bridged by a straight line, smoothing.max_gap_frames "
        "(0: refuse any; default: %(default)s)",
    )
    kin.add_argument(
        "--resume-tolerance-cm",
        type=float,
        default=SmoothingConfig.resume_tolerance_cm,
        help="farthest a bridged gap's first frames may land from where the motion before it "
        "leads, cm, smoothing.resume_tolerance_cm (default: %(default)s)",
    )
    kin.add_argument(
        "--g",
        type=float,
        default=params.ConstantsConfig.g_m_s2,
        help=f"gravity, m/s^2, {GRAVITY_M_S2[0]:g} to {GRAVITY_M_S2[1]:g}, constants.g_m_s2 "
        "(default: %(default)s)",
    )
    kin.add_argument("-o", "--output", required=True, help="output kinematics CSV")
    kin.add_argument("--events", help="also write the events as a one-row CSV (run = output stem)")
    kin.set_defaults(func=_kinematics)


def _add_drag(commands: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the drag subcommand and its options."""
    drag = commands.add_parser(
        "drag",
        help="integral of h dz from pairs of runs of one intruder in one target",
        description="Pair the kinematics CSVs of runs of one intruder in one target (file stem = "
        "run id in the summary CSV with K_i_J, t_stop_s, z_stop_cm) into int h dz = "
        "-(m/2) ln K_p. Writes z_cm, int_h_kg with its standard error int_h_std_kg and "
        "whole-curve 2-sigma band int_h_band_kg, n_runs, dof, h_kg_m with h_std_kg_m and "
        "h_band_kg_m, kp, the pairs' kp_pairs_mean, kp_pairs_std and n_pairs. An option whose help "
        "names a params.yaml key sets that key.",
        **_examples(
            "drag run07_kin.csv run08_kin.csv --events run07_events.csv run08_events.csv "
            "--mass-kg 0.101 -o drag.csv",
        ),
    )
    drag.add_argument("kinematics", nargs="+", help="kinematics CSVs, at least two")
    drag.add_argument(
        "--events",
        nargs="+",
        required=True,
        help="events CSVs of those runs ('kinematics --events', or the stage's summary.csv)",
    )
    drag.add_argument("--mass-kg", type=float, required=True, help="intruder mass, kg")
    drag.add_argument(
        "--kp-cutoff",
        type=float,
        default=DragConfig.kp_cutoff,
        help="K_p below this is not used, drag.kp_cutoff (default: %(default)s)",
    )
    drag.add_argument(
        "--min-relative-dk",
        type=float,
        default=DragConfig.min_relative_dk,
        help="a pair of runs is used if their K_i differ by this fraction of their mean, "
        "drag.min_relative_dk (default: %(default)s)",
    )
    drag.add_argument(
        "--min-runs",
        type=int,
        default=DragConfig.min_runs,
        help="the curves end where fewer runs remain, drag.min_runs (default: %(default)s)",
    )
    drag.add_argument(
        "--max-band-fraction",
        type=float,
        default=DragConfig.max_band_fraction,
        help="the curves also end where the 2-sigma band exceeds this fraction of int h dz, "
        "drag.max_band_fraction (default: %(default)s)",
    )
    drag.add_argument("-o", "--output", required=True, help="output CSV of int h dz against z")
    drag.set_defaults(func=_drag)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="granular-impact",
        description=__doc__.replace("``", ""),  # the docstring's literals, without their RST
        **_examples("check-params", "track run07.cihx --cm-per-px 0.04 -o run07_track.csv"),
    )
    version = importlib.metadata.version("granular-impact")
    parser.add_argument("--version", action="version", version=f"%(prog)s {version}")
    commands = parser.add_subparsers(dest="command", required=True)

    _add_check_params(commands)
    _add_synthesize(commands)
    _add_track(commands)
    _add_kinematics(commands)
    _add_drag(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; a refused input prints one line naming the file or key and exits 2, a bug
    one line naming the log of its traceback and exits 3."""
    args = build_parser().parse_args(argv)
    prefix = f"granular-impact {args.command}: error:"
    try:
        _check_options(args)
        args.func(args)
    except ValueError as err:  # every refusal of the library is one (PhotronError, RunsError...)
        print(f"{prefix} {_one_line(str(err))}", file=sys.stderr)
        return REFUSED
    except OSError as err:  # unreadable input, unwritable output, a full disk
        where = f"{err.filename}: " if err.filename else ""
        print(f"{prefix} {where}{_one_line(err.strerror or str(err))}", file=sys.stderr)
        return REFUSED
    except Exception as err:  # a bug: keep its traceback in a log, still end in one line
        log = _log_traceback()
        print(
            f"{prefix} unexpected {type(err).__name__} ({_one_line(str(err))[:200]}); "
            f"please report it with the traceback in {log}",
            file=sys.stderr,
        )
        return FAILED
    return 0


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _log_traceback() -> str:
    """Write the current exception's traceback to a fresh log file; return its path."""
    with tempfile.NamedTemporaryFile(
        "w", prefix="granular-impact-", suffix=".log", delete=False
    ) as log:
        traceback.print_exc(file=log)
    return log.name


if __name__ == "__main__":
    sys.exit(main())
