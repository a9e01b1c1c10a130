"""Where a PPO training step's time goes: ``python benchmarks/profile_training.py``.

Builds the run ``train.py`` would build (its configuration, env, wrappers and model;
no warm start, no run folder), then trains ``--steps`` environment steps and splits the
wall time into:

* ``env``: the vector env's ``step`` (the batched kernel, the task's Python, the SB3
  adapter's info dicts, the action-palette and VecNormalize wrappers);
* ``update``: PPO's ``train()`` (the gradient epochs over the rollout);
* ``rollout other``: the rest of the rollout loop (policy inference, the rollout buffer,
  callbacks).

Each ``--n-envs`` x ``--torch-threads`` combination runs in this process one after the
other, so the ratios between them are measured in one run, e.g.
``python benchmarks/profile_training.py --n-envs 16 32 64 --torch-threads 1 2``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def profile(env_id: str, robot: str, n_envs: int, threads: int, steps: int, hp: list[str]):
    from milligym.training.args import parse_args
    from milligym.training.config import resolve
    from milligym.training.run import Plan, build

    argv = ["--env-id", env_id, "--robot", robot, "--n-envs", str(n_envs), "--warm-start", "none"]
    argv += ["--torch-threads", str(threads)]
    if hp:
        argv += ["--hp", *hp]
    args = parse_args(argv)
    config = resolve(args)
    import tempfile
    from pathlib import Path

    plan = Plan(config=config, run_dir=Path(tempfile.mkdtemp(prefix="profile_training_")))
    model, venv, eval_env, _ = build(plan)
    timers = {"env": 0.0, "update": 0.0}

    original_step = venv.step

    def timed_step(actions):
        t = time.perf_counter()
        out = original_step(actions)
        timers["env"] += time.perf_counter() - t
        return out

    venv.step = timed_step
    original_train = model.train

    def timed_train():
        t = time.perf_counter()
        original_train()
        timers["update"] += time.perf_counter() - t

    model.train = timed_train
    rollout = n_envs * config["hyperparams"]["n_steps"]
    model.learn(total_timesteps=rollout)  # warm-up: compile, allocate
    timers.update(env=0.0, update=0.0)
    started = time.perf_counter()
    model.learn(total_timesteps=max(steps, rollout), reset_num_timesteps=False)
    wall = time.perf_counter() - started
    done = int(np.ceil(max(steps, rollout) / rollout) * rollout)
    venv.close()
    eval_env.close()
    return {
        "n_envs": n_envs,
        "threads": threads,
        "steps": done,
        "wall_s": wall,
        "steps_per_s": done / wall,
        "env_s": timers["env"],
        "update_s": timers["update"],
        "other_s": wall - timers["env"] - timers["update"],
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env-id", default="MilliGait-v1")
    parser.add_argument("--robot", default="biped")
    parser.add_argument("--n-envs", type=int, nargs="+", default=[16])
    parser.add_argument("--torch-threads", type=int, nargs="+", default=[2])
    parser.add_argument("--steps", type=int, default=32768)
    parser.add_argument("--hp", nargs="*", default=[], help="hyperparameter overrides key=value")
    args = parser.parse_args(argv)
    print("| lanes | torch threads | steps/s | env | update | rollout other |")
    print("|---|---|---|---|---|---|")
    for n in args.n_envs:
        for threads in args.torch_threads:
            r = profile(args.env_id, args.robot, n, threads, args.steps, args.hp)
            w = r["wall_s"]
            print(
                f"| {n} | {threads} | {r['steps_per_s']:,.0f} | {100 * r['env_s'] / w:.0f} % | "
                f"{100 * r['update_s'] / w:.0f} % | {100 * r['other_s'] / w:.0f} % |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
