"""Load and validate ``params.yaml``: the one loader every stage and command uses.

Every section is a frozen ``...Config`` dataclass whose field names are the YAML keys, so the
schema, the defaults (only where a key is optional) and the bounds live in one place: beside the
code that reads the section (``analysis/config.py``, ``experiment/config.py``,
``checks/config.py``, ``manuscript/config.py``; ``constants`` here, as every room reads it).
Validation happens before any work and stops at the first problem with a message naming the
dotted key.
"""

from __future__ import annotations

import dataclasses
import re
import reprlib
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from granular_impact.analysis.config import (
    CollapseConfig,
    DragConfig,
    SmoothingConfig,
    TrackingConfig,
)
from granular_impact.checks.config import NumericsConfig
from granular_impact.experiment.config import (
    AccelerometerConfig,
    CameraConfig,
    IntruderConfig,
    PhysicsConfig,
    ScatterConfig,
    SceneConfig,
    SeriesConfig,
    SynthesizeConfig,
    TargetConfig,
)
from granular_impact.manuscript.config import FiguresConfig, ManuscriptConfig
from granular_impact.schema import MAX_FRAMES, bounded, group_label, run_label

DEFAULT_PATH = Path("params.yaml")
#: params.yaml is a page of knobs (8.5 KB, 5 levels, 430 nodes). These limits are far above
#: it and far below what hurts: an 8.7 KB alias bomb expands to billions of nodes, and a nest
#: 100 000 deep exhausts the recursion of any tree walk.
MAX_BYTES = 2**20
MAX_DEPTH = 64
MAX_NODES = 100_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-5`` and ``1.0e7`` as numbers (YAML 1.1 wants ``1.0e+7``)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class ParamsError(ValueError):
    """A params file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class ConstantsConfig:
    """The ``constants`` section: physical constants that the analysis and the virtual
    experiment share."""

    # Standard gravity unless params.yaml says otherwise; at most the 100 g of a centrifuge.
    g_m_s2: float = bounded(9.81, ge=0.0, le=1000.0)


@dataclass(frozen=True)
class Params:
    constants: ConstantsConfig
    synthesize: SynthesizeConfig
    campaigns: dict[str, dict[str, SeriesConfig]]
    intruder: IntruderConfig
    targets: dict[str, TargetConfig]
    physics: PhysicsConfig
    scatter: ScatterConfig
    camera: CameraConfig
    scene: SceneConfig
    accelerometer: AccelerometerConfig
    tracking: TrackingConfig
    smoothing: SmoothingConfig
    drag: DragConfig
    collapse: CollapseConfig
    figures: FiguresConfig
    manuscript: ManuscriptConfig
    numerics: NumericsConfig

    def campaign(self) -> dict[str, SeriesConfig]:
        """The series of the campaign selected by ``synthesize.campaign``."""
        return self.campaigns[self.synthesize.campaign]

    def numerics_runs(self) -> list[str]:
        """``numerics.runs`` of the selected campaign."""
        return self.numerics.runs[self.synthesize.campaign]

    def numerics_groups(self) -> list[str]:
        """``numerics.groups`` of the selected campaign."""
        return self.numerics.groups[self.synthesize.campaign]


def load(path: str | Path = DEFAULT_PATH) -> Params:
    """Read and validate a params file; raise ParamsError naming the key on any problem."""
    path = Path(path)
    raw = _read_yaml(path)
    try:
        params = _build(Params, raw, "")
        _check_references(params)
        _check_record(params)
    except ParamsError as err:
        raise ParamsError(f"{path}: {err}") from None
    return params


def _read_yaml(path: Path) -> Any:
    """The YAML document at ``path``, its size, nesting and expanded size checked first."""
    if not path.is_file():
        raise ParamsError(f"{path}: no such params file")
    if path.stat().st_size > MAX_BYTES:
        raise ParamsError(f"{path}: larger than {MAX_BYTES} bytes, not a params file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParamsError(f"{path}: not UTF-8 text (byte {err.start}); save it as UTF-8") from None
    try:
        _check_shape(text)
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - safe subclass
    except yaml.YAMLError as err:
        raise ParamsError(f"{path}: not valid YAML: {' '.join(str(err).split())}") from None
    except ValueError as err:  # e.g. an integer of more digits than Python converts
        raise ParamsError(f"{path}: not usable YAML: {' '.join(str(err).split())}") from None


def _check_shape(text: str) -> None:
    """Refuse YAML nested deeper than MAX_DEPTH or of more than MAX_NODES nodes once its aliases
    are expanded, from the parser's events alone (nothing is built, nothing recurses)."""
    expanded: dict[str, int] = {}  # anchor -> nodes it stands for
    open_nodes: list[tuple[str | None, int]] = []  # (anchor, nodes so far) of each open collection
    total = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.CollectionStartEvent):
            open_nodes.append((event.anchor, 1))
            if len(open_nodes) > MAX_DEPTH:
                raise ParamsError(f"nested deeper than {MAX_DEPTH} levels")
            total += 1
            continue
        if isinstance(event, yaml.CollectionEndEvent):
            anchor, nodes = open_nodes.pop()
        elif isinstance(event, yaml.ScalarEvent):
            anchor, nodes = event.anchor, 1
            total += 1
        elif isinstance(event, yaml.AliasEvent):
            anchor, nodes = None, expanded.get(event.anchor, 1)
            total += nodes
        else:
            continue
        if anchor is not None:
            expanded[anchor] = nodes
        if open_nodes:
            open_nodes[-1] = (open_nodes[-1][0], open_nodes[-1][1] + nodes)
        if total > MAX_NODES:
            raise ParamsError(f"more than {MAX_NODES} values once its aliases are expanded")


def check_number(value: float, key: str, section: type | None = None, name: str = "") -> float:
    """``value`` checked as params.yaml checks ``section.name``: a finite number within its bounds.

    For numbers given elsewhere (command-line options); the message names ``key``.
    """
    number = _scalar(float, value, key)
    if section is not None:
        meta = next(f.metadata for f in dataclasses.fields(section) if f.name == name)
        _check_bounds(meta, number, key)
    return number


def _check_record(params: Params) -> None:
    """A synthesised record must fit the frame bound a real camera's memory sets."""
    cam = params.camera
    frames = cam.frame_rate_hz * (cam.pretrigger_s + cam.max_record_after_impact_s)
    if frames > MAX_FRAMES:
        raise ParamsError(
            f"camera.frame_rate_hz x (camera.pretrigger_s + camera.max_record_after_impact_s) = "
            f"{frames:.3g} frames per record, more than the {MAX_FRAMES} a camera holds"
        )


def _check_references(params: Params) -> None:
    if params.synthesize.campaign not in params.campaigns:
        raise ParamsError(
            f"synthesize.campaign = {params.synthesize.campaign!r} is not one of the campaigns "
            f"({', '.join(sorted(params.campaigns))})"
        )
    for name, series in params.campaigns.items():
        if not series:
            raise ParamsError(f"campaigns.{name} has no series")
        for sname, cfg in series.items():
            for target in cfg.targets:
                if target not in params.targets:
                    raise ParamsError(
                        f"campaigns.{name}.{sname}.targets: {target!r} is not defined under "
                        f"targets ({', '.join(sorted(params.targets))})"
                    )
    for name, campaign in params.campaigns.items():  # so that switching campaigns cannot fail
        _check_numerics(params, name, _drops(campaign))
    if params.manuscript.validation:  # in lab mode the runs come from a lab's runs.csv
        _check_selections(params, _drops(params.campaign()))


#: A planned drop: target, slope, width (cm), release height (cm), repeat.
_Drop = tuple[str, float, float, float, int]


def _drops(campaign: dict[str, SeriesConfig]) -> list[_Drop]:
    """Every drop the series of ``campaign`` plan (a drop asked by two series twice)."""
    return [
        (target, slope, width, height, repeat)
        for s in campaign.values()
        for target in s.targets
        for width in s.widths_cm
        for slope in s.slopes
        for height in s.heights_cm
        for repeat in range(1, s.repeats + 1)
    ]


def _check_numerics(params: Params, campaign: str, drops: list[_Drop]) -> None:
    """``numerics.runs`` and ``numerics.groups`` of ``campaign`` name its drops and groups."""
    planned = {
        "runs": {run_label(*drop) for drop in drops},
        "groups": {group_label(*drop[:3]) for drop in drops},
    }
    for key, names in planned.items():
        per_campaign: dict[str, list[str]] = getattr(params.numerics, key)
        for name in per_campaign:
            if name not in params.campaigns:
                raise ParamsError(
                    f"numerics.{key}.{name}: no such campaign ({', '.join(params.campaigns)})"
                )
        if campaign not in per_campaign:
            raise ParamsError(f"numerics.{key} has no entry for campaign {campaign!r}")
        missing = [name for name in per_campaign[campaign] if name not in names]
        if missing:
            raise ParamsError(
                f"numerics.{key}.{campaign}: {', '.join(missing)} not in campaign {campaign!r} "
                f"(its {len(names)} {key} include {', '.join(sorted(names)[:3])}, ...)"
            )


def _check_selections(params: Params, drops: list[_Drop]) -> None:
    """The families of ``collapse`` and the drops of ``figures`` exist in the chosen campaign."""
    col, fig = params.collapse, params.figures
    target, slope, width, height = range(4)  # positions in a _Drop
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
        if not any(all(drop[i] == v for i, v in values.items()) for drop in drops):
            raise ParamsError(
                f"{keys}: no drop of campaign {params.synthesize.campaign!r} (synthesize.campaign) "
                "has these values"
            )


def _build(tp: Any, value: Any, key: str) -> Any:
    """Convert a YAML value to the annotated type ``tp``, checking it on the way."""
    if dataclasses.is_dataclass(tp):
        return _build_dataclass(tp, value, key)
    origin = typing.get_origin(tp)
    if origin is dict:
        _, item_tp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ParamsError(f"{key or 'top level'} must be a mapping, got {_shown(value)}")
        return {str(k): _build(item_tp, v, _join(key, str(k))) for k, v in value.items()}
    if origin is list:
        (item_tp,) = typing.get_args(tp)
        if not isinstance(value, list) or not value:
            raise ParamsError(f"{key} must be a non-empty list, got {_shown(value)}")
        return [_build(item_tp, v, f"{key}[{i}]") for i, v in enumerate(value)]
    return _scalar(tp, value, key)


def _build_dataclass(cls: Any, value: Any, key: str) -> Any:
    if not isinstance(value, dict):
        raise ParamsError(f"{key or 'top level'} must be a mapping, got {_shown(value)}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
    for name in value:
        if name not in fields:
            raise ParamsError(
                f"unknown key {_join(key, str(name))!r}; allowed here: {', '.join(fields)}"
            )
    kwargs = {}
    for name, f in fields.items():
        sub = _join(key, name)
        if name not in value:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ParamsError(f"missing key {sub!r}")
            continue
        built = _build(hints[name], value[name], sub)
        for item, item_key in _leaves(built, sub):
            _check_bounds(f.metadata, item, item_key)
        kwargs[name] = built
    return cls(**kwargs)


def _leaves(value: Any, key: str) -> list[tuple[Any, str]]:
    if isinstance(value, list):
        return [(v, f"{key}[{i}]") for i, v in enumerate(value)]
    return [(value, key)]


def _scalar(tp: Any, value: Any, key: str) -> Any:
    if tp is bool:
        if not isinstance(value, bool):
            raise ParamsError(f"{key} must be true or false, got {_shown(value)}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ParamsError(f"{key} must be an integer, got {_shown(value)}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ParamsError(f"{key} must be a number, got {_shown(value)}")
        if value != value or value in (float("inf"), float("-inf")):
            raise ParamsError(f"{key} must be finite, got {_shown(value)}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ParamsError(f"{key} must be a string, got {_shown(value)}")
        return value
    raise TypeError(f"unsupported field type for {key}: {tp}")


def _shown(value: Any) -> str:
    """``value`` for a message: short, whatever its size."""
    return reprlib.repr(value)


def _check_bounds(meta: Any, value: Any, key: str) -> None:
    choices = meta.get("choices")
    if choices and value not in choices:
        raise ParamsError(f"{key} = {_shown(value)} is not allowed; choose one of {list(choices)}")
    checks = [
        ("gt", lambda b: value > b, ">"),
        ("ge", lambda b: value >= b, ">="),
        ("lt", lambda b: value < b, "<"),
        ("le", lambda b: value <= b, "<="),
    ]
    for name, ok, symbol in checks:
        bound = meta.get(name)
        if bound is not None and not ok(bound):
            raise ParamsError(f"{key} = {value!r} is out of range; it must be {symbol} {bound}")


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name
