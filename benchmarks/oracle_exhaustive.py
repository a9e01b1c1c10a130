"""The planning oracle against exhaustive search: ``python benchmarks/oracle_exhaustive.py``.

On a short course (a 45 mm biped mission with a 0.6 mm barrier and a rough stretch, a
budget of 4 control periods), every sequence of the oracle's whole drive palette
(12^4 sequences) is simulated exactly from the episode's start; prints, per seed, the
oracle's return, the best sequence's return, the best constant drive's and the share of
sequences the oracle beats (docs/environment.md).
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import milligym  # noqa: F401
from milligym.agents.planning_oracle import PlanningOracle, exhaustive_search
from milligym.envs.course import Course, Obstacle, RoughStretch

COURSE = Course(
    goal_m=0.045,
    obstacles=(Obstacle(0.02, 0.6e-3, 2e-3),),
    rough=(RoughStretch(0.028, 0.01, 60e-6),),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--budget-s", type=float, default=2.0)
    args = parser.parse_args()
    print("| seed | oracle | exhaustive best | best constant | sequences below the oracle |")
    print("|---|---|---|---|---|")
    for seed in range(args.seeds):
        env = gym.make("MilliGait-v1", course=COURSE, budget_s=args.budget_s, obs_mode="privileged")
        oracle = PlanningOracle(env.unwrapped.config)
        obs, info = env.reset(seed=seed)
        start = info["privileged_state"]
        oracle.reset(n_envs=1)
        ret = 0.0
        while True:
            obs, reward, term, trunc, info = env.step(oracle.act(obs, info))
            ret += reward
            if term or trunc:
                break
        drives = np.c_[oracle.freqs, oracle.volts]
        started = time.perf_counter()
        best, _, values = exhaustive_search(env.unwrapped.config, start, drives)
        k = len(drives)
        constants = values[[i * (len(values) - 1) // (k - 1) for i in range(k)]]
        print(
            f"| {seed} | {ret:.2f} | {best:.2f} | {constants.max():.2f} | "
            f"{100 * np.mean(values <= ret + 1e-9):.2f} % ({len(values)} in "
            f"{time.perf_counter() - started:.0f} s) |",
            flush=True,
        )


if __name__ == "__main__":
    main()
