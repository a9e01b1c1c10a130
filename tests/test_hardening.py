"""Hardening: determinism across processes and thread counts, atomic writes, kill +
resume, long runs (the long ones are marked slow: ``python -m pytest -m slow``)."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from milligym import _io as io

ROOT = Path(__file__).resolve().parents[1]

ROLLOUT = """
import hashlib, numpy as np, gymnasium as gym, milligym
venv = gym.make_vec("MilliGait-v0", num_envs=6, course="random", randomize=True)
obs, _ = venv.reset(seed=123)
rng = np.random.default_rng(0)
h = hashlib.sha256(obs.tobytes())
for _ in range(20):
    obs, r, te, tr, _ = venv.step(rng.uniform(-1, 1, (6, 2)).astype(np.float32))
    h.update(obs.tobytes()); h.update(r.tobytes())
print(h.hexdigest())
"""


def _rollout_hash(threads: int) -> str:
    env = {**os.environ, "NUMBA_NUM_THREADS": str(threads)}
    proc = subprocess.run(
        [sys.executable, "-c", ROLLOUT], capture_output=True, text=True, env=env, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.strip().splitlines()[-1]


@pytest.mark.slow
def test_same_results_with_a_cold_numba_cache(tmp_path):
    """A fresh cache directory (everything recompiled) gives the same bits as the warm one."""
    warm = _rollout_hash(2)
    env = {**os.environ, "NUMBA_NUM_THREADS": "2", "NUMBA_CACHE_DIR": str(tmp_path / "cold")}
    proc = subprocess.run(
        [sys.executable, "-c", ROLLOUT], capture_output=True, text=True, env=env, timeout=900
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().splitlines()[-1] == warm


def test_same_seed_same_results_across_processes_and_thread_counts():
    a = _rollout_hash(2)
    b = _rollout_hash(2)
    c = _rollout_hash(1)
    assert a == b == c


def test_atomic_write_keeps_the_old_file_on_failure(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    io.atomic_write_json(target, {"version": 1})

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError):
        io.atomic_write_json(target, {"version": 2})
    assert json.loads(target.read_text()) == {"version": 1}
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]  # no partial file left


@pytest.mark.slow
def test_kill_then_resume_accounts_for_every_timestep(tmp_path):
    cmd = [
        sys.executable,
        str(ROOT / "train.py"),
        "--env-id",
        "MilliGait-v0",
        "--output-dir",
        str(tmp_path),
        "--run-name",
        "k",
        "--n-envs",
        "4",
        "--total-timesteps",
        "4000",
        "--checkpoint-freq",
        "512",
        "--eval-freq",
        "100000",
        "--progress",
        "false",
        "--hp",
        "n_steps=64",
        "batch_size=64",
    ]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    ckpts = tmp_path / "k" / "checkpoints"
    deadline = time.time() + 300
    while time.time() < deadline and not list(ckpts.glob("ckpt_1024.zip")):
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    saved = sorted(ckpts.glob("ckpt_*.zip"), key=lambda p: int(p.stem.split("_")[1]))
    assert saved, "no checkpoint was written before the kill"
    steps_at_kill = int(saved[-1].stem.split("_")[1])
    from stable_baselines3 import PPO

    assert PPO.load(str(saved[-1])).num_timesteps == steps_at_kill  # readable, not truncated
    resumed = subprocess.run(
        cmd + ["--resume", str(tmp_path / "k")],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    summary = json.loads((tmp_path / "k" / "summary.json").read_text())
    assert summary["timesteps"] >= 4000
    assert summary["resumed_from"].endswith(saved[-1].name)


def _rss_mb() -> float:
    with open("/proc/self/status") as handle:
        for line in handle:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) / 1024
    return float("nan")


@pytest.mark.slow
@pytest.mark.parametrize("flavour", ["vector", "sb3"])
def test_million_steps_no_memory_growth_no_slowdown(flavour):
    import gymnasium as gym

    import milligym  # noqa: F401

    n = 250
    if flavour == "vector":
        env = gym.make_vec(
            "MilliGait-v0",
            num_envs=n,
            randomize=True,
            control_period_s=0.05,
            max_episode_steps=40,
            on_simulation_error="truncate",
        )
        task = env.unwrapped.task
        env.reset(seed=0)
        step = env.step
    else:
        from milligym.envs.sb3 import MilliGaitSB3VecEnv

        env = MilliGaitSB3VecEnv(
            num_envs=n,
            seed=0,
            randomize=True,
            control_period_s=0.05,
            max_episode_steps=40,
            on_simulation_error="truncate",
        )
        task = env.task
        env.reset()

        def step(a):
            env.step_async(a)
            return env.step_wait()

    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (16, n, 2)).astype(np.float32)
    total = 1_000_000 // n
    timings = []
    rss = []
    # CPU time of this process (numba's threads included), not wall time: another
    # process loading the machine must not read as a slowdown of the env
    for k in range(total):
        t0 = time.process_time()
        step(actions[k % 16])
        timings.append(time.process_time() - t0)
        if k in (total // 10, total - 1):
            rss.append(_rss_mb())
    first = np.median(timings[total // 10 : total // 5])
    last = np.median(timings[-total // 10 :])
    print(
        f"{flavour}: {total * n} steps, RSS {rss[0]:.0f} -> {rss[1]:.0f} MB, "
        f"median step {first * 1e3:.2f} -> {last * 1e3:.2f} ms CPU, "
        f"{task.error_count} lane-steps truncated by a simulation error"
    )
    assert rss[1] - rss[0] < 50.0
    assert last < 1.5 * first
    assert task.error_count <= 1e-5 * total * n  # rare contact paradoxes, truncated


@pytest.mark.slow
def test_ten_thousand_autoresets_with_randomisation():
    import gymnasium as gym

    import milligym  # noqa: F401

    env = gym.make_vec(
        "MilliGait-v0",
        num_envs=100,
        randomize=True,
        course="random",
        control_period_s=0.01,
        max_episode_steps=2,
    )
    env.reset(seed=1)
    resets = 0
    actions = np.zeros((100, 2), np.float32)
    while resets < 10_000:
        _, _, term, trunc, _ = env.step(actions)
        resets += int(np.sum(term | trunc))
    assert resets >= 10_000
