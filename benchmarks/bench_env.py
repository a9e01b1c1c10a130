"""Environment speed: ``python benchmarks/bench_env.py`` (ratios measured in one run).

* ``env.step`` through ``gymnasium.make`` (default wrappers) at a hopping and a running
  action (target >= 5,000 steps/s at running);
* ``make_vec`` native at N = 1, 16, 64, 256 vs ``SyncVectorEnv`` of the single env
  (target >= 10x at N = 64);
* the SB3 adapter vs ``DummyVecEnv`` (N = 16);
* one ``rgb_array`` frame (target <= 5 ms);
* the env's own share of a native vector step at N = 64 for v0 and v1 (target: the env
  adds at most 30 % to the kernel's time, i.e. lane-steps/s within 1.3x of the kernel's
  lane-periods/s; v1 includes its episode resets, which draw a course and a robot).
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


def kernel_share(version: str, n: int = 64, seconds: float = 5.0) -> tuple[float, float]:
    """(lane-steps/s, env time / kernel time) of a native vector env at the running drive:
    ``BatchSimulator.advance`` is timed inside the same steps."""
    from milligym.envs.vector import MilliGaitVectorEnv

    env = MilliGaitVectorEnv(num_envs=n, version=version, on_simulation_error="truncate")
    env.reset(seed=list(range(n)))
    action = env.task.to_normalized(np.array([RUN[0]]), np.array([RUN[1]]))[0]
    actions = np.tile(action.astype(np.float32), (n, 1))
    for _ in range(3):
        env.step(actions)
    sim = env.task.sim
    advance = sim.advance
    kernel = [0.0]

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = advance(*args, **kwargs)
        kernel[0] += time.perf_counter() - t0
        return out

    sim.advance = timed
    t0 = time.perf_counter()
    steps = 0
    while time.perf_counter() - t0 < seconds:
        env.step(actions)
        steps += 1
    total = time.perf_counter() - t0
    env.close()
    return steps * n / total, total / kernel[0]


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
    for version in ("v0", "v1"):
        rate, ratio = kernel_share(version)
        print(
            f"make_vec {version} N=64 env / kernel time:      {ratio:8.2f}x  ({rate:.0f} "
            f"lane-steps/s)  target <= 1.3x  {'PASS' if ratio <= 1.3 else 'MISS'}"
        )
    ms = frame_ms()
    print(
        f"rgb_array frame:                              {ms:8.2f} ms   target <= 5 ms  "
        f"{'PASS' if ms <= 5 else 'MISS'}"
    )


if __name__ == "__main__":
    main()
