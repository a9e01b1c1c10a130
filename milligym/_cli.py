"""Helpers shared by the command-line tools (train.py, evaluate.py and the ``python -m``
entry points)."""

from __future__ import annotations

import ast
import os
import tempfile
from pathlib import Path


def parse_key_values(items: list[str], what: str) -> dict:
    """``["a=1", "b='x'"]`` -> ``{"a": 1, "b": "x"}`` (Python literals, else strings)."""
    out: dict = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"{what} entries must look like key=value, got {item!r}")
        key, raw = item.split("=", 1)
        key = key.strip()
        if not key.isidentifier():
            raise ValueError(f"{what}: {key!r} is not a valid keyword name")
        try:
            value = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            value = raw
        out[key] = value
    return out


def _probe_folder(folder: Path, what: str) -> None:
    """Create ``folder`` (and parents) if needed, write and delete a probe file, then
    remove the folders this created: nothing is left behind, but a later write will work."""
    created: list[Path] = []
    probe_target = folder
    while not probe_target.exists():
        created.append(probe_target)
        probe_target = probe_target.parent
    if not probe_target.is_dir():
        raise ValueError(f"{what} {folder}: {probe_target} exists and is not a folder")
    try:
        for path in reversed(created):
            path.mkdir()
        fd, name = tempfile.mkstemp(prefix=".milligym-probe-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as error:
        raise ValueError(f"{what} {folder} is not writable: {error}") from None
    finally:
        for path in created:
            try:
                path.rmdir()
            except OSError:
                pass


def check_output_folder(path: str | Path, what: str = "--out") -> Path:
    """Refuse an output folder that cannot be created or written (before any work)."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"{what} {folder} exists and is not a folder")
    _probe_folder(folder, what)
    return folder


def check_output_file(path: str | Path, what: str = "--out", suffix: str = ".png") -> Path:
    """The file an output path means (a name without a suffix gets ``suffix``), checked
    writable before any work; an existing folder is refused."""
    target = Path(path)
    if target.suffix == "":
        target = target.with_name(target.name + suffix)
    if target.exists() and target.is_dir():
        raise ValueError(f"{what} {target} is a folder; give a file name ending in {suffix}")
    _probe_folder(target.parent if str(target.parent) else Path("."), what)
    return target
