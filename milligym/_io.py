"""Atomic writes: a crash or a kill mid-write never leaves a truncated file behind."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_json(path: str | Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, default=str))


def stats_path(model_path: str | Path) -> Path:
    """Where the normalisation statistics of a saved model live (``X.zip`` ->
    ``X.vecnormalize.pkl``)."""
    p = Path(model_path)
    return p.parent / (p.name.removesuffix(".zip") + ".vecnormalize.pkl")


def save_model_atomic(model, path: str | Path, vecnormalize=None) -> Path:
    """Save an SB3 model (and its VecNormalize statistics) by write-then-rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.partial"
    model.save(str(tmp))
    os.replace(tmp, path)
    if vecnormalize is not None:
        stats = stats_path(path)
        tmp_stats = stats.parent / f".{stats.name}.partial"
        vecnormalize.save(str(tmp_stats))
        os.replace(tmp_stats, stats)
    return path
