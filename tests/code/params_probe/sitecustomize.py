"""Records which params keys a stage reads: put this folder on PYTHONPATH and name a log file in
GRANULAR_IMPACT_PARAMS_LOG, and every interpreter started so (a stage's kernel, the worker
processes it forks) appends ``<params file>\\t<dotted key>`` for each key the code reads, once
per process (the file as an absolute path).

A key is read when its field is read from a config object that ``params.section`` returned (its
mark travels with it to worker processes), or from a ``dataclasses.replace`` copy of one that
carried the field over unchanged; a mapping section (``targets``, ``campaigns``) counts whole
when it is read from the dataclass of sections that ``params.load`` built. What the loader reads
while it checks the files, and what ``dataclasses.replace`` reads to copy, do not count.
"""

from __future__ import annotations

import os

#: Attribute holding, on a marked config object, (file, key prefix, fields recorded); and, on a
#: dataclass of sections, its mapping sections' files by name.
MARK = "_params_probe_mark"
MAPS = "_params_probe_maps"


def _install(log_path: str) -> None:
    import dataclasses
    from pathlib import Path

    from granular_impact import params

    seen: set[tuple[str, str]] = set()
    quiet = [0]
    watched: set[type] = set()
    maps_watched: set[type] = set()

    def record(file: str, key: str) -> None:
        if quiet[0] or (file, key) in seen:
            return
        seen.add((file, key))
        with open(log_path, "a") as log:
            log.write(f"{file}\t{key}\n")

    def watch(cls: type) -> None:
        """Record reads of the marked fields of instances of ``cls``."""
        if cls in watched:
            return
        watched.add(cls)
        get = cls.__getattribute__

        def getattribute(self, name: str, _get=get):
            mark = _get(self, "__dict__").get(MARK)
            if mark is not None and name in mark[2]:
                record(mark[0], mark[1] + name)
            return _get(self, name)

        cls.__getattribute__ = getattribute

    def mark(obj: object, file: str, prefix: str, fields) -> None:
        watch(type(obj))
        object.__setattr__(obj, MARK, (file, prefix, frozenset(fields)))

    def mark_tree(obj: object, file: str, prefix: str) -> None:
        """Leaf fields count; a nested config's reads count under its own prefix."""
        leaves = []
        for f in dataclasses.fields(obj):
            value = object.__getattribute__(obj, f.name)
            if dataclasses.is_dataclass(value):
                mark_tree(value, file, f"{prefix}{f.name}.")
            else:
                leaves.append(f.name)
        mark(obj, file, prefix, leaves)

    section, load, replace = params.section, params.load, dataclasses.replace
    origin: dict[int, str] = {}  # id of a mapping section -> its file

    def recorded_section(path, name, tp):
        quiet[0] += 1
        try:
            built = section(path, name, tp)
        finally:
            quiet[0] -= 1
        file = str(Path(path).resolve())
        if dataclasses.is_dataclass(built):
            mark_tree(built, file, f"{name}.")
        else:
            origin[id(built)] = file
        return built

    def recorded_load(cls, *paths):
        quiet[0] += 1
        try:
            built = load(cls, *paths)
        finally:
            quiet[0] -= 1
        # The mapping sections count when read from the dataclass of sections.
        maps = {
            f.name: origin.get(id(object.__getattribute__(built, f.name)), "?")
            for f in dataclasses.fields(built)
            if not dataclasses.is_dataclass(object.__getattribute__(built, f.name))
        }
        if maps:
            watch_maps(type(built))
            built.__dict__[MAPS] = maps
        return built

    def recorded_replace(obj, /, **changes):
        quiet[0] += 1
        try:
            copy = replace(obj, **changes)
        finally:
            quiet[0] -= 1
        carried = object.__getattribute__(obj, "__dict__").get(MARK)
        if carried is not None:
            mark(copy, carried[0], carried[1], carried[2] - set(changes))
        return copy

    def watch_maps(cls: type) -> None:
        """Record reads of the mapping sections of instances of ``cls``."""
        if cls in maps_watched:
            return
        maps_watched.add(cls)
        get = cls.__getattribute__

        def getattribute(self, name: str, _get=get):
            maps = object.__getattribute__(self, "__dict__").get(MAPS, {})
            if name in maps:
                record(maps[name], name)
            return _get(self, name)

        cls.__getattribute__ = getattribute

    params.section = recorded_section
    params.load = recorded_load
    dataclasses.replace = recorded_replace


if os.environ.get("GRANULAR_IMPACT_PARAMS_LOG"):
    _install(os.environ["GRANULAR_IMPACT_PARAMS_LOG"])
