#!/usr/bin/env python
"""Train an agent on MilliGait-v0: ``python train.py --algo ppo`` (``--help`` for options).

The run folder (default ``runs/<algo>_<env>_seed<seed>``) holds the model, its
normalisation statistics, checkpoints, TensorBoard logs, the resolved configuration and
a summary; evaluate it with ``python evaluate.py --policies naive <run folder>``.
"""

from milligym.training.run import main

if __name__ == "__main__":
    raise SystemExit(main())
