"""Which constant drive wins at which budget: ``python benchmarks/budget_tradeoff.py``.

The v1 standard suite's episodes (held-out seeds, randomisation off) split into terciles
of the drawn required mean speed D / T; per tercile, the mean return and success rate of
the robot's cheap run (gait-map optimum), a fast run (its running frequency at 150 V) and
the fastest hop (its hopping frequency at 200 V) - loose budgets should favour the cheap
drive, tight ones the fast, and no constant drive should win everywhere
(docs/environment.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from milligym.agents.play import play_constant
from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.robot_tasks import V1_ROBOTS
from milligym.envs.suites import STANDARD_SEED_BASE


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--robot", action="append")
    args = parser.parse_args()
    seeds = range(STANDARD_SEED_BASE, STANDARD_SEED_BASE + args.episodes)
    for robot in args.robot or V1_ROBOTS:
        best = optimal_excitations(robot)
        drives = {
            "cheap run": best["running"],
            "fast run": (best["running"][0], 150.0),
            "fastest hop": (best["hopping"][0], 200.0),
        }
        res = play_constant(list(drives.values()), {"robot": robot}, seeds)
        any_ep = next(iter(res.values()))
        speed = any_ep.mission_mm / any_ep.budget_s
        edges = np.quantile(speed, [0, 1 / 3, 2 / 3, 1])
        groups = [(speed >= edges[k]) & (speed <= edges[k + 1]) for k in range(3)]
        print(f"\n{robot}: mean return (success) by required speed D / T, {args.episodes} episodes")
        labels = [f"{edges[k]:.0f}-{edges[k + 1]:.0f} mm/s" for k in range(3)]
        print("| drive | " + " | ".join(labels) + " | all |")
        print("|---" * 5 + "|")
        for (name, drive), episodes in zip(drives.items(), res.values()):
            cells = [
                f"{episodes.returns[g].mean():.1f} ({100 * episodes.success[g].mean():.0f} %)"
                for g in groups
            ]
            cells.append(f"{episodes.returns.mean():.1f} ({100 * episodes.success.mean():.0f} %)")
            print(f"| {name} ({drive[0]:.4g} Hz / {drive[1]:g} V) | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
