"""Records which params.yaml keys a stage reads: put this folder on PYTHONPATH and name a log
file in GRANULAR_IMPACT_PARAMS_LOG, and every interpreter started so (a stage's kernel, the
worker processes it forks) appends each dotted key the code reads, once per process.

A key is read when its field is read from a config object that ``params.load`` returned (its
mark travels with it to worker processes), or from a ``dataclasses.replace`` copy of one that
carried the field over unchanged; the mapping sections (``targets``, ``campaigns``) count whole.
What ``params.load`` reads while it validates the file, and what ``dataclasses.replace`` reads
to copy, do not count.
"""

from __future__ import annotations

import os

#: Attribute holding, on a marked config object, the fields whose reads are recorded.
MARK = "_params_probe_fields"


def _install(log_path: str) -> None:
    import dataclasses
    import typing

    from granular_impact import params

    seen: set[str] = set()
    quiet = [0]

    def record(key: str) -> None:
        if quiet[0] or key in seen:
            return
        seen.add(key)
        with open(log_path, "a") as log:
            log.write(key + "\n")

    def watch(cls: type, prefix: str) -> None:
        """Record reads of the leaf fields of ``cls`` (and of its nested config classes)."""
        hints = typing.get_type_hints(cls)
        nested = {
            f.name for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])
        }
        for name in nested:
            watch(hints[name], f"{prefix}{name}.")
        get = cls.__getattribute__

        def getattribute(self, name: str, _get=get, _nested=nested, _prefix=prefix):
            if name not in _nested and name in _get(self, "__dict__").get(MARK, ()):
                record(_prefix + name)
            return _get(self, name)

        cls.__getattribute__ = getattribute

    def mark(obj: object, fields) -> None:
        object.__setattr__(obj, MARK, frozenset(fields))

    def mark_tree(obj: object) -> None:
        names = [f.name for f in dataclasses.fields(obj)]
        mark(obj, names)
        for name in names:
            value = object.__getattribute__(obj, name)
            if dataclasses.is_dataclass(value):
                mark_tree(value)

    watch(params.Params, "")
    load, replace = params.load, dataclasses.replace

    def recorded_load(*args, **kwargs):
        quiet[0] += 1
        try:
            loaded = load(*args, **kwargs)
        finally:
            quiet[0] -= 1
        mark_tree(loaded)
        return loaded

    def recorded_replace(obj, /, **changes):
        quiet[0] += 1
        try:
            copy = replace(obj, **changes)
        finally:
            quiet[0] -= 1
        carried = object.__getattribute__(obj, "__dict__").get(MARK)
        if carried is not None:
            mark(copy, carried - set(changes))
        return copy

    params.load = recorded_load
    dataclasses.replace = recorded_replace


if os.environ.get("GRANULAR_IMPACT_PARAMS_LOG"):
    _install(os.environ["GRANULAR_IMPACT_PARAMS_LOG"])
