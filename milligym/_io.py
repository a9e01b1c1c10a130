"""Atomic writes: a crash or a kill mid-write never leaves a truncated file behind.

Every file is written to a temporary name in its folder and renamed into place. Files get
the usual permissions (``0o666`` less the process umask, like ``open()``), not the
``0o600`` of a bare temporary file. JSON is standard JSON: NaN and infinities are written
as ``null`` so that any JSON reader can parse it. :func:`locked` serialises the
read-merge-write of files that several processes update (the reference cache, the tuned
parameters), so none of them drops what another wrote.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

try:  # POSIX; elsewhere files are updated without a lock (one writer at a time)
    import fcntl
except ImportError:  # pragma: no cover - not on the platforms CI runs
    fcntl = None


@contextlib.contextmanager
def locked(path: str | Path):
    """An exclusive lock on ``<path>.lock`` (a sidecar file) while the block runs."""
    if fcntl is None:
        yield
        return
    path = Path(path)
    lock_path = path.with_name(path.name + ".lock")
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    with open(lock_path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float replaced by ``None`` (JSON ``null``)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def atomic_write_json(path: str | Path, data: Any) -> None:
    """Write ``data`` as standard JSON (non-finite numbers as ``null``) atomically."""
    text = json.dumps(json_safe(data), indent=2, default=str, allow_nan=False)
    atomic_write_text(path, text)


def stats_path(model_path: str | Path) -> Path:
    """Where the normalisation statistics of a saved model live (``X.zip`` ->
    ``X.vecnormalize.pkl``)."""
    p = Path(model_path)
    return p.parent / (p.name.removesuffix(".zip") + ".vecnormalize.pkl")


def save_model_atomic(model, path: str | Path, vecnormalize=None) -> Path:
    """Save an SB3 model (and its VecNormalize statistics, written first) by
    write-then-rename; returns ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if vecnormalize is not None:
        stats = stats_path(path)
        tmp_stats = stats.parent / f".{stats.name}.partial"
        vecnormalize.save(str(tmp_stats))
        os.chmod(tmp_stats, 0o666 & ~_umask())
        os.replace(tmp_stats, stats)
    tmp = path.parent / f".{path.name}.partial"
    model.save(str(tmp))
    # SB3 appends ".zip" to a name without that suffix
    written = tmp if tmp.is_file() else tmp.with_name(tmp.name + ".zip")
    os.chmod(written, 0o666 & ~_umask())
    os.replace(written, path)
    return path
