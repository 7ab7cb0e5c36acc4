"""Records which params.yaml keys a stage reads: put this folder on PYTHONPATH and name a log
file in GRANULAR_IMPACT_PARAMS_LOG, and every interpreter started so (a stage's kernel, the
worker processes it forks) appends each dotted key the code reads, once per process.

A key is read when a field of its section's config object is: ``physics.rtol`` when code gets
``PhysicsConfig.rtol``; the mapping sections (``targets``, ``campaigns``) count whole. What
``params.load`` reads while it validates the file does not count: every key is checked there.
"""

from __future__ import annotations

import os


def _install(log_path: str) -> None:
    import dataclasses
    import typing

    from granular_impact import params

    seen: set[str] = set()
    loading = [0]

    def record(key: str) -> None:
        if loading[0] or key in seen:
            return
        seen.add(key)
        with open(log_path, "a") as log:
            log.write(key + "\n")

    def watch(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        sections = {}
        for field in dataclasses.fields(cls):
            kind = hints[field.name]
            if dataclasses.is_dataclass(kind):
                sections[field.name] = kind
                watch(kind, f"{prefix}{field.name}.")
        leaves = {f.name for f in dataclasses.fields(cls)} - set(sections)
        get = cls.__getattribute__

        def getattribute(self, name: str, _get=get, _leaves=leaves, _prefix=prefix):
            if name in _leaves:
                record(_prefix + name)
            return _get(self, name)

        cls.__getattribute__ = getattribute

    watch(params.Params, "")
    load = params.load

    def quiet_load(*args, **kwargs):
        loading[0] += 1
        try:
            return load(*args, **kwargs)
        finally:
            loading[0] -= 1

    params.load = quiet_load


if os.environ.get("GRANULAR_IMPACT_PARAMS_LOG"):
    _install(os.environ["GRANULAR_IMPACT_PARAMS_LOG"])
