"""``python -m milligym.validate``: compare the paper's numbers with the model's.

An alias of the :mod:`milligym.validation` package (report model, runner, check suites,
figures, Markdown and command line), kept so that this command and ``from milligym import
validate`` keep working; ``python -m milligym.validation`` is the same command.
"""

from __future__ import annotations

from milligym.validation import *  # noqa: F403
from milligym.validation import __all__ as _package_names
from milligym.validation.__main__ import build_parser, main

__all__ = [*_package_names, "build_parser", "main"]

if __name__ == "__main__":
    raise SystemExit(main())
