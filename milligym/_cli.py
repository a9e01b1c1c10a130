"""Helpers shared by the command-line tools (train.py, evaluate.py and the ``python -m``
entry points)."""

from __future__ import annotations

import ast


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
