"""Read and check params files: the one loader every room uses for its own sections.

A section is a frozen ``...Config`` dataclass whose field names are the YAML keys, so the
schema, the defaults (only where a key is optional) and the bounds live beside the code that
reads it (``analysis/config.py``, ``manuscript/config.py``, and for the virtual experiment
``experiment/config.py`` and ``checks/config.py``). This module knows none of them: a stage asks
for the sections it reads (``section``, or ``load`` for a dataclass of sections), so loading
``smoothing`` builds no camera schema. ``constants`` is defined here, as every room reads it.
Checking happens before any work and stops at the first problem with a message naming the file
and the dotted key.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import reprlib
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from granular_impact.schema import GRAVITY_M_S2, bounded

#: A params file is a page of knobs (the two together: 8.5 KB, 5 levels, 430 nodes). These
#: limits are far above it and far below what hurts: an 8.7 KB alias bomb expands to billions of
#: nodes, and a nest 100 000 deep exhausts the recursion of any tree walk.
MAX_BYTES = 2**20
MAX_DEPTH = 64
MAX_NODES = 100_000


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads ``1e-5`` and ``1.0e7`` as numbers (YAML 1.1 wants ``1.0e+7``)
    and refuses a key given twice in one mapping (PyYAML keeps the last, DVC refuses the file:
    the two would read different values)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, typing.Hashable) and key in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"key {key!r} appears twice in one mapping (lines {seen[key] + 1} and "
                    f"{key_node.start_mark.line + 1})",
                )
            seen[key] = key_node.start_mark.line
        return super().construct_mapping(node, deep=deep)


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class ParamsError(ValueError):
    """A params file that cannot be used; the message names the file and the key."""


#: Every section this process has read, per params file (``record_of_reads``).
_READS: dict[str, dict[str, Any]] = {}


@dataclass(frozen=True)
class ConstantsConfig:
    """The ``constants`` section: physical constants that the analysis and the virtual
    experiment share."""

    # Standard gravity unless params.yaml says otherwise; the bound is the Earth's surface.
    g_m_s2: float = bounded(9.81, ge=GRAVITY_M_S2[0], le=GRAVITY_M_S2[1])


T = typing.TypeVar("T")


def section(path: str | Path, name: str, tp: Any) -> Any:
    """Section ``name`` of the params file at ``path``, built as ``tp`` (a ``...Config``
    dataclass, or a mapping of them) and checked; raise ParamsError naming the file and key."""
    path = Path(path)
    raw = _sections(path)
    if name not in raw:
        present = ", ".join(sorted(map(str, raw))) or "none"
        raise ParamsError(f"{path}: missing section {name!r} (sections present: {present})")
    try:
        built = _build(tp, raw[name], name)
    except ParamsError as err:
        raise ParamsError(f"{path}: {err}") from None
    _READS.setdefault(_repository_path(path), {})[name] = raw[name]
    return built


def record_of_reads() -> dict[str, dict[str, Any]]:
    """The sections read so far, as ``{file: {section: value as in the file}}``, the files named
    from their DVC repository's root (as ``dvc.lock`` names them). The notebook engine keeps
    it in each executed notebook: what a stage's outputs were built with, whatever the params
    file says by the time DVC writes its lock (``pipeline.params_record`` compares the two)."""
    return {path: dict(sections) for path, sections in sorted(_READS.items())}


def forget_reads() -> None:
    """Start a new record of reads (a process that runs several notebooks, e.g. a test)."""
    _READS.clear()


def _repository_path(path: Path) -> str:
    """``path`` from the root of the DVC repository holding it (the folder with ``.dvc``), or as
    given outside one."""
    resolved = path.resolve()
    for folder in resolved.parents:
        if (folder / ".dvc").is_dir():
            return resolved.relative_to(folder).as_posix()
    return path.as_posix()


def load(cls: type[T], *paths: str | Path) -> T:
    """The dataclass ``cls`` whose fields are sections, each read from the first of ``paths``
    that has it (a room reads its own sections and may read another file's, e.g. constants).

    Sections of the files that ``cls`` does not name are left alone: they belong to other
    rooms, which check them when they load them (``granular-impact check-params`` checks every
    section present). A ``check`` method of ``cls`` may check references between its sections
    (run on load, not on a ``dataclasses.replace`` copy); its ParamsError is given the name of
    the first file.
    """
    files = [Path(p) for p in paths]
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for f in dataclasses.fields(cls):
        where = next((p for p in files if f.name in _sections(p)), files[0])
        kwargs[f.name] = section(where, f.name, hints[f.name])
    built = cls(**kwargs)
    try:
        if hasattr(built, "check"):
            built.check()
    except ParamsError as err:
        raise ParamsError(f"{files[0]}: {err}") from None
    return built


def names(path: str | Path) -> list[str]:
    """The names of the sections of the params file at ``path``, in file order."""
    return [str(name) for name in _sections(Path(path))]


def _sections(path: Path) -> dict:
    """The top-level mapping of the params file at ``path`` (parsed once while it is unchanged:
    a room reads several sections of one file)."""
    try:
        stat = path.stat()
    except OSError:
        raise ParamsError(f"{path}: no such params file") from None
    raw = _parsed(path, path.resolve(), stat.st_mtime_ns, stat.st_size)
    if not isinstance(raw, dict):
        raise ParamsError(f"{path}: top level must be a mapping of sections, got {_shown(raw)}")
    return raw


@functools.lru_cache(maxsize=8)
def _parsed(path: Path, _resolved: Path, _mtime_ns: int, _size: int) -> Any:
    return _read_yaml(path)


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
        try:
            return float(value)
        except OverflowError:  # an integer of hundreds of digits
            raise ParamsError(f"{key} = {_shown(value)} is too large for a number") from None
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
