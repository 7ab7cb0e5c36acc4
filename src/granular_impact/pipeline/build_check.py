"""Checks of a finished build that DVC does not make: were the outputs built with the params its
lock records, and do the cache files still hold what their names say.

``params``: every notebook stage keeps the params sections its cells read in its executed
notebook (``params.record_of_reads``). DVC reads the params files again when a stage ends, so a
file edited while the stage ran leaves a lock that records values the outputs were not built
with, and ``dvc status`` then calls the stage up to date. Each value a lock records is compared
with the one the stage read.

``cache``: ``dvc checkout`` restores a corrupted cache file without a word. Every cache entry
the locks name (a folder's listing and each of its files) is hashed again and compared with
its name.

Run as ``python -m granular_impact.pipeline.build_check params|cache [LOCK ...]`` from the
repository root (``scripts/check-build.sh`` runs both); exit 1 lists each mismatch on a line.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml

#: The locks of the two pipelines, relative to the repository root.
LOCKS = ("dvc.lock", "virtual/dvc.lock")
_CHUNK = 2**24


def _stages(lock: Path) -> Iterator[tuple[str, dict]]:
    document = yaml.safe_load(lock.read_text()) or {}
    yield from (document.get("stages") or {}).items()


def _lookup(sections: dict[str, Any], key: str) -> tuple[bool, Any]:
    """The value at dotted ``key`` in ``sections``, and whether the stage read it."""
    value: Any = sections
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return False, None
        value = value[part]
    return True, value


def _equal(a: Any, b: Any) -> bool:
    """Equal as params values: numbers by value, whichever way they are spelled (DVC writes
    2e-05, which a YAML 1.1 reader such as PyYAML takes for text; 1e7 and 10000000.0 alike)."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(map(_equal, a, b))
    x, y = _number(a), _number(b)
    if x is not None and y is not None:
        return x == y
    return a == b


def _number(value: Any) -> float | None:
    """``value`` as a number if it is one or spells one, else None (booleans are not)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return None
    return None


def params_mismatches(root: Path, locks: list[Path]) -> list[str]:
    """Each lock value that differs from what its stage's notebook read, as one line."""
    found = []
    for lock in locks:
        for stage, entry in _stages(lock):
            outs = [root / o["path"] for o in entry.get("outs", [])]
            # A notebook not in the workspace (a stage not built here) has nothing to compare.
            for notebook in (p for p in outs if p.suffix == ".ipynb" and p.is_file()):
                metadata = json.loads(notebook.read_text())["metadata"]
                read = metadata.get("granular_impact", {}).get("params_read", {})
                for file, values in (entry.get("params") or {}).items():
                    for key, locked in values.items():
                        known, used = _lookup(read.get(file, {}), key)
                        if known and not _equal(used, locked):
                            found.append(
                                f"{lock}: stage {stage} was built with {file}: {key} = "
                                f"{json.dumps(used)[:80]}, the lock records "
                                f"{json.dumps(locked)[:80]} (edited while it ran?): run "
                                f"'dvc repro -f {stage}'"
                            )
    return found


def _md5(path: Path) -> str:
    digest = hashlib.md5()  # noqa: S324 - DVC's content address, not a security hash
    with path.open("rb") as file:
        while block := file.read(_CHUNK):
            digest.update(block)
    return digest.hexdigest()


def cache_folder(root: Path) -> Path:
    """The folder of md5-named files of the repository's DVC cache (its config may move it)."""
    from dvc.repo import Repo  # a second to import: only the cache check pays it

    with Repo(str(root)) as repo:
        return Path(repo.cache.local.path)


def _cache_file(cache: Path, md5: str) -> Path:
    return cache / md5[:2] / md5[2:]


def _entries(cache: Path, locks: list[Path]) -> Iterator[tuple[str, str, str]]:
    """(stage, output path, md5) of every cache file the locks' outputs use, folder listings
    expanded."""
    for lock in locks:
        for stage, entry in _stages(lock):
            for out in entry.get("outs", []):
                md5 = out["md5"]
                yield stage, out["path"], md5
                if md5.endswith(".dir"):
                    listing = _cache_file(cache, md5)
                    if listing.is_file():
                        for item in json.loads(listing.read_text()):
                            yield stage, f"{out['path']}/{item['relpath']}", item["md5"]


def cache_mismatches(root: Path, locks: list[Path]) -> list[str]:
    """Each cache file that is missing or whose content does not hash to its name. An output
    kept in git instead (``cache: false``) is hashed in the workspace."""
    found = []
    cache = cache_folder(root)
    for stage, path, md5 in _entries(cache, locks):
        what = f"{stage}: {path}"
        cached = _cache_file(cache, md5)
        if not cached.is_file():
            kept = root / path
            if not (kept.is_file() and _md5(kept) == md5):
                found.append(f"{what}: neither cache file {cached} nor the workspace holds it")
            continue
        actual = _md5(cached)
        # A folder's listing is named by the hash of its text with '.dir' appended.
        if actual != md5.removesuffix(".dir"):
            found.append(f"{what}: cache file {cached} is corrupted (its content hashes {actual})")
    return found


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="build_check", description=__doc__.split("\n\n")[0])
    parser.add_argument("check", choices=("params", "cache"))
    parser.add_argument("locks", nargs="*", type=Path, help="default: " + ", ".join(LOCKS))
    args = parser.parse_args(argv)
    root = Path.cwd()
    locks = args.locks or [root / lock for lock in LOCKS if (root / lock).is_file()]
    check = params_mismatches if args.check == "params" else cache_mismatches
    found = check(root, locks)
    for line in found:
        print(f"build_check {args.check}: {line}", file=sys.stderr)
    if not found:
        print(f"build_check {args.check}: {', '.join(map(str, locks))} agree")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
