#!/usr/bin/env python
"""Benchmark policies on held-out seeds: ``python evaluate.py --policies naive run hop ...``
(the same as the installed ``milligym-evaluate``; ``--help`` for options)."""

from milligym.cli.evaluate import main

if __name__ == "__main__":
    raise SystemExit(main())
