"""What the budget changes: ``python benchmarks/budget_tradeoff.py``.

The v1 standard suite's episodes (held-out seeds, randomisation off) split into terciles
of the drawn required mean speed D / T. Per tercile: the mean return and success rate of
the robot's cheap run (gait-map optimum), a fast run (its running frequency at 150 V) and
the fastest hop (its hopping frequency at 200 V), and how the planning oracle drives
(share of periods hopping, mean running voltage, energy per mm) on the first
``--oracle-episodes`` of them - loose budgets should favour the cheap gaits, tight ones
the fast, and the best plan should mix them (docs/environment.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from milligym.agents.planning_oracle import PlanningOracle
from milligym.agents.play import play_constant
from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.robot_tasks import V1_ROBOTS
from milligym.envs.suites import STANDARD_SEED_BASE
from milligym.envs.task import TaskConfig
from milligym.envs.vector import MilliGaitVectorEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--robot", action="append")
    parser.add_argument("--oracle-episodes", type=int, default=32)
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
        oracle_usage(robot, list(seeds)[: args.oracle_episodes], edges)


def oracle_usage(robot: str, seeds: list[int], edges: np.ndarray) -> None:
    """The oracle's drives per budget tercile: hop share, running voltage, mJ/mm."""
    kwargs = {"version": "v1", "robot": robot, "obs_mode": "privileged"}
    venv = MilliGaitVectorEnv(num_envs=len(seeds), **kwargs)
    oracle = PlanningOracle(TaskConfig(**kwargs))
    obs, info = venv.reset(seed=seeds)
    oracle.reset(n_envs=len(seeds))
    best = optimal_excitations(robot)
    hop_f = best["hopping"][0]
    done = np.zeros(len(seeds), dtype=bool)
    hops, runs, volts = np.zeros(len(seeds)), np.zeros(len(seeds)), np.zeros(len(seeds))
    energy, dist, speed, ret = (np.zeros(len(seeds)) for _ in range(4))
    while not done.all():
        obs, reward, term, trunc, info = venv.step(oracle.act(obs, info))
        live = ~done
        hop = info["frequency_hz"] < 2 * hop_f
        moving = info["voltage_v"] > 0
        hops += live & hop & moving
        runs += live & ~hop & moving
        volts += np.where(live & ~hop & moving, info["voltage_v"], 0.0)
        ret += np.where(live, reward, 0.0)
        ended = live & (term | trunc)
        energy[ended] = info["episode_energy_j"][ended] * 1e3
        dist[ended] = info["mission_distance_m"][ended] * 1e3
        speed[ended] = dist[ended] / info["budget_s"][ended]
        done |= ended
    print(f"oracle ({len(seeds)} episodes): hop share / mean run voltage / mJ per mm / return")
    cells = []
    for k in range(3):
        g = (speed >= edges[k] - 1e-9) & (speed <= edges[k + 1] + 1e-9)
        if not g.any():
            cells.append("-")
            continue
        share = hops[g].sum() / max(hops[g].sum() + runs[g].sum(), 1)
        volt = volts[g].sum() / max(runs[g].sum(), 1)
        cells.append(
            f"{100 * share:.0f} % / {volt:.0f} V / {energy[g].sum() / dist[g].sum():.2f} / "
            f"{ret[g].mean():.1f}"
        )
    print("| oracle | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
