"""Tuned baseline parameters shipped as data (``milligym/data/tuned_v1.json``).

The file is written by ``python -m milligym.agents.tune`` (training seeds only) and holds,
per policy, robot, sensing (``tracked``: tracked and privileged modes; ``onboard``) and
randomisation (``nominal`` / ``randomized``), the tuned parameters, the tuning score and
the exact command that produced them.
"""

from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path
from typing import Any

TUNED_PATH = Path(__file__).resolve().parents[1] / "data" / "tuned_v1.json"


def task_key(config: Any) -> tuple[str, str, str]:
    """(robot, sensing, randomisation) key of a resolved v1 config."""
    sensing = "onboard" if config.obs_mode == "onboard" else "tracked"
    return config.robot.name, sensing, "randomized" if config.randomize else "nominal"


@lru_cache(maxsize=4)
def _load(path: str) -> dict:
    p = Path(path)
    if not p.is_file():
        return {}
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{p} is not valid JSON: {error}") from error


def tuned_entry(policy: str, config: Any, path: Path | str = TUNED_PATH) -> dict | None:
    """The shipped entry of ``policy`` for ``config`` (``None`` if there is none)."""
    robot, sensing, randomization = task_key(config)
    data = _load(str(path))
    return data.get(policy, {}).get(robot, {}).get(sensing, {}).get(randomization)


def tuned_parameters(policy: str, config: Any, path: Path | str = TUNED_PATH) -> dict:
    """The tuned parameters of ``policy`` for ``config`` ({} if none are shipped)."""
    entry = tuned_entry(policy, config, path)
    return dict(entry["parameters"]) if entry else {}
