#!/usr/bin/env python
"""Train an agent: ``python train.py --algo ppo`` (the same as the installed
``milligym-train``; ``--help`` for options).

The run folder (default ``runs/<algo>_<env>_seed<seed>``) holds the model, its
normalisation statistics, checkpoints, TensorBoard logs, the resolved configuration and
a summary; evaluate it with ``python evaluate.py --policies naive <run folder>``.
"""

from milligym.cli.train import main

if __name__ == "__main__":
    raise SystemExit(main())
