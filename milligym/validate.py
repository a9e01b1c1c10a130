"""``python -m milligym.validate``: compare the paper's numbers with the model's.

An alias of the :mod:`milligym.validation` package (report model, runner, check suites,
figures, Markdown and command line), kept so that this command and ``from milligym import
validate`` keep working; ``python -m milligym.validation`` is the same command.
"""

from __future__ import annotations

from milligym.validation import (
    REASONS,
    VALIDATORS,
    Check,
    Context,
    Ensemble,
    Figure,
    Integrity,
    Section,
    Settings,
    default_robots,
    number_check,
    point_duration,
    range_check,
    run_lanes,
    run_validation,
)
from milligym.validation.__main__ import build_parser, main

__all__ = [
    "REASONS",
    "VALIDATORS",
    "Check",
    "Context",
    "Ensemble",
    "Figure",
    "Integrity",
    "Section",
    "Settings",
    "build_parser",
    "default_robots",
    "main",
    "number_check",
    "point_duration",
    "range_check",
    "run_lanes",
    "run_validation",
]

if __name__ == "__main__":
    raise SystemExit(main())
