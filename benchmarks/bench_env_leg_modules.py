"""Lane-steps/s of the native vector env with the leg-module robots, against the biped.

``python benchmarks/bench_env_leg_modules.py [--num-envs 16] [--seconds 20]``

Each robot in its own process is clean to compare; in one process (this script) the
robots run one after another: ``gym.make_vec("MilliGait-v1", num_envs=N, robot=R)``,
reset on seeds 0..N-1, one drive held (autoresets included), 5 warm-up steps, then
``env.step`` for ``--seconds``; lane-steps over wall time and over this process's CPU time.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import milligym  # noqa: F401  (registers the envs)

#: (robot, frequency Hz, voltage V): a moderate run of each robot
DRIVES = (
    ("biped_modules", 216.4, 60.0),
    ("quadruped_modules", 400.0, 60.0),
    ("hexapod_modules", 400.0, 60.0),
    ("biped", 216.4, 60.0),
)


def lane_steps_per_s(robot: str, f_hz: float, v: float, n: int, seconds: float) -> tuple:
    """(lane-steps per wall second, per CPU second) of ``robot`` held at one drive."""
    env = gym.make_vec("MilliGait-v1", num_envs=n, robot=robot)
    env.reset(seed=list(range(n)))
    action = np.repeat(env.task.to_normalized(f_hz, v)[None].astype(np.float32), n, axis=0)
    for _ in range(5):
        env.step(action)
    wall, cpu, steps = time.perf_counter(), time.process_time(), 0
    while time.perf_counter() - wall < seconds:
        env.step(action)
        steps += n
    return steps / (time.perf_counter() - wall), steps / (time.process_time() - cpu)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()
    for robot, f_hz, v in DRIVES:
        wall, cpu = lane_steps_per_s(robot, f_hz, v, args.num_envs, args.seconds)
        print(
            f"{robot:18s} {f_hz:g} Hz / {v:g} V, N = {args.num_envs}: {wall:6.0f} "
            f"lane-steps/s wall, {cpu:6.0f} per CPU second"
        )


if __name__ == "__main__":
    main()
