"""Environment speed: ``python benchmarks/bench_env.py`` (ratios measured in one run).

* ``env.step`` through ``gymnasium.make`` (default wrappers) at a hopping and a running
  action (target >= 5,000 steps/s at running);
* ``make_vec`` native at N = 1, 16, 64, 256 vs ``SyncVectorEnv`` of the single env
  (target >= 10x at N = 64);
* the SB3 adapter vs ``DummyVecEnv`` (N = 16);
* one ``rgb_array`` frame (target <= 5 ms).
Each timing is the best of 3 repeats.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import milligym  # noqa: F401

RUN = (216.0, 60.0)
HOP = (11.7, 170.0)


def best(fn, repeats=3):
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        n = fn()
        out.append(n / (time.perf_counter() - t0))
    return max(out)


def steps_per_s(env, action, steps: int, lanes: int = 1) -> float:
    """Best-of-3 env steps per second (``lanes`` steps per call), after one warm-up pass."""

    def go():
        for _ in range(steps):
            env.step(action)
        return steps * lanes

    go()
    return best(go)


def single(drive, steps=400):
    env = gym.make("MilliGait-v0", course="flat", max_episode_steps=10**6)
    env.reset(seed=0)
    return steps_per_s(env, env.unwrapped.to_normalized(*drive), steps)


def vector(n, native, steps=60, drive=RUN):
    if native:
        venv = gym.make_vec("MilliGait-v0", num_envs=n, course="flat", max_episode_steps=10**6)
    else:
        venv = gym.vector.SyncVectorEnv(
            [lambda: gym.make("MilliGait-v0", course="flat", max_episode_steps=10**6)] * n
        )
    venv.reset(seed=0)
    probe = gym.make("MilliGait-v0")
    return steps_per_s(venv, np.tile(probe.unwrapped.to_normalized(*drive), (n, 1)), steps, n)


def sb3(n=16, steps=60, dummy=False):
    from stable_baselines3.common.vec_env import DummyVecEnv

    from milligym.envs.sb3 import MilliGaitSB3VecEnv

    if dummy:
        venv = DummyVecEnv(
            [lambda: gym.make("MilliGait-v0", course="flat", max_episode_steps=10**6)] * n
        )
    else:
        venv = MilliGaitSB3VecEnv(num_envs=n, seed=0, course="flat", max_episode_steps=10**6)
    venv.reset()
    probe = gym.make("MilliGait-v0")
    return steps_per_s(venv, np.tile(probe.unwrapped.to_normalized(*RUN), (n, 1)), steps, n)


def frame_ms():
    env = gym.make("MilliGait-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    env.render()
    t = []
    for _ in range(30):
        t0 = time.perf_counter()
        env.render()
        t.append(time.perf_counter() - t0)
    return 1e3 * min(t)


def main() -> None:
    hop = single(HOP)
    run = single(RUN)
    print(f"gym.make env.step, hopping (11.7 Hz/170 V):   {hop:8.0f} steps/s")
    print(
        f"gym.make env.step, running (216 Hz/60 V):     {run:8.0f} steps/s   target >= 5000  "
        f"{'PASS' if run >= 5000 else 'MISS'}"
    )
    for n in (1, 16, 64, 256):
        native = vector(n, True)
        line = f"make_vec native N={n:<4d} (running):          {native:8.0f} steps/s"
        if n in (16, 64):
            sync = vector(n, False)
            ratio = native / sync
            line += f"   SyncVectorEnv {sync:7.0f}/s, ratio {ratio:5.1f}x"
            if n == 64:
                line += f"  target >= 10x  {'PASS' if ratio >= 10 else 'MISS'}"
        print(line)
    adapter, dummy = sb3(), sb3(dummy=True)
    print(
        f"SB3 adapter N=16 vs DummyVecEnv:              {adapter:8.0f} vs {dummy:.0f} steps/s "
        f"({adapter / dummy:.1f}x)"
    )
    ms = frame_ms()
    print(
        f"rgb_array frame:                              {ms:8.2f} ms   target <= 5 ms  "
        f"{'PASS' if ms <= 5 else 'MISS'}"
    )


if __name__ == "__main__":
    main()
