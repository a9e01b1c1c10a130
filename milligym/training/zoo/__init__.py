"""rl-zoo3 hyperparameters generated from milligym's own per-algorithm files.

``python -m rl_zoo3.train --algo ppo --env MilliGait-v0 --gym-packages milligym
--conf-file milligym.training.zoo.ppo`` (likewise ``sac``, ``td3``, ``a2c``).
"""

from __future__ import annotations

import json
from pathlib import Path

HYPERPARAM_DIR = Path(__file__).resolve().parents[1] / "hyperparams"


def zoo_hyperparams(algo: str) -> dict:
    """``{"MilliGait-v0": {...}}`` in rl-zoo3's format for ``algo``."""
    config = json.loads((HYPERPARAM_DIR / f"{algo}.json").read_text())
    entry = {
        "n_timesteps": float(config["total_timesteps"]),
        "policy": config["policy"],
        "n_envs": config["n_envs"],
        "normalize": bool(config["normalize"]),
    }
    if config.get("action_grid") is not None:
        # the same discrete drive grid train.py uses (see milligym/training/grid.py)
        entry["env_wrapper"] = [
            {"milligym.envs.wrappers.DriveGridActions": {"shape": list(config["action_grid"])}}
        ]
    for key, value in config["kwargs"].items():
        if key == "policy_kwargs":
            args = ", ".join(f"{k}={v!r}" for k, v in value.items())
            entry[key] = f"dict({args})"
        else:
            entry[key] = value
    return {"MilliGait-v0": entry}
