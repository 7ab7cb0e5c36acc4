"""A figure's PDF and its provenance: no dates, and metadata naming the notebook that drew it and
a digest of the data it read, so that a figure drawn from other data differs in bytes too."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

from matplotlib.figure import Figure

from granular_impact.io.outputs import write_pdf


def input_digest(paths: Iterable[str | Path]) -> str:
    """SHA-256 over the names and bytes of the files (directories walked in sorted order)."""
    digest = hashlib.sha256()
    for root in sorted(Path(p) for p in paths):
        files = sorted(f for f in root.rglob("*") if f.is_file()) if root.is_dir() else [root]
        for path in files:
            name = path.relative_to(root.parent).as_posix()
            digest.update(name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def save(fig: Figure, path: str | Path, notebook: str, inputs: Iterable[str | Path]) -> None:
    """Write the figure as a PDF without dates, cropped to its drawing; its metadata names the
    notebook and the digest of the inputs. The figure is closed in pyplot (see ``write_pdf``)."""
    metadata = {
        "Creator": notebook,
        "Producer": None,
        "CreationDate": None,
        "Subject": f"inputs sha256 {input_digest(inputs)}",
    }
    write_pdf(fig, path, metadata, bbox_inches="tight", pad_inches=0.02)
