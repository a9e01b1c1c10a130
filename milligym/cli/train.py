"""``milligym-train`` / ``python train.py``: train an agent (``--help`` for options)."""

from __future__ import annotations

from milligym.training.run import main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
