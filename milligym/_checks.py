"""Argument checks shared by every public entry point.

Each helper raises :class:`ValueError` (or :class:`TypeError` for a wrong type) whose
message names the parameter, the offending value and what is allowed, so that a bad
input is reported before any simulation work starts.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from numbers import Real

import numpy as np


def real_number(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise if it is not a finite real number."""
    if type(value) is float and math.isfinite(value):
        return value  # the common case, without the ABC isinstance checks below
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number, got {value!r} ({type(value).__name__})")
    as_float = float(value)
    if not math.isfinite(as_float):
        raise ValueError(f"{name} must be finite, got {as_float!r}")
    return as_float


def positive(name: str, value: object, unit: str = "") -> float:
    """A finite number > 0."""
    as_float = real_number(name, value)
    if as_float <= 0.0:
        raise ValueError(f"{name} must be > 0{_unit(unit)}, got {as_float!r}")
    return as_float


def non_negative(name: str, value: object, unit: str = "") -> float:
    """A finite number >= 0."""
    as_float = real_number(name, value)
    if as_float < 0.0:
        raise ValueError(f"{name} must be >= 0{_unit(unit)}, got {as_float!r}")
    return as_float


def in_range(
    name: str,
    value: object,
    low: float,
    high: float,
    unit: str = "",
    *,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """A finite number inside ``[low, high]`` (either end optionally open)."""
    as_float = real_number(name, value)
    below = as_float <= low if low_open else as_float < low
    above = as_float >= high if high_open else as_float > high
    if below or above:
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        raise ValueError(
            f"{name} must be in {left}{low:g}, {high:g}{right}{_unit(unit)}, got {as_float!r}"
        )
    return as_float


def friction(name: str, value: object) -> float:
    """A Coulomb coefficient: finite >= 0, or ``inf`` for no-slip contact."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise TypeError(f"{name} must be a real number or inf, got {value!r}")
    as_float = float(value)
    if math.isnan(as_float) or as_float < 0.0:
        raise ValueError(f"{name} must be >= 0 (inf for no slip), got {as_float!r}")
    return as_float


def choice(name: str, value: object, allowed: Iterable[str]) -> str:
    """One of a fixed set of names."""
    options = tuple(allowed)
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}; got {value!r}")
    return value


def integer(name: str, value: object, low: int | None = None, high: int | None = None) -> int:
    """An integer inside optional bounds (bool is refused)."""
    if type(value) is int and (low is None or value >= low) and (high is None or value <= high):
        return value  # the common case
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {value!r} ({type(value).__name__})")
    as_int = int(value)
    if (low is not None and as_int < low) or (high is not None and as_int > high):
        bounds = f"[{'-inf' if low is None else low}, {'inf' if high is None else high}]"
        raise ValueError(f"{name} must be an integer in {bounds}, got {as_int}")
    return as_int


def seed(name: str, value: object) -> int | None:
    """``None`` or a non-negative integer seed."""
    if value is None:
        return None
    return integer(name, value, low=0)


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""
