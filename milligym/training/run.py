"""The training loop behind ``python train.py`` / ``milligym-train`` (options:
:mod:`milligym.training.args`).

Run folder ``<output_dir>/<run_name>/``: ``model.zip`` (final), ``best_model.zip`` (best
periodic evaluation on the periodic-evaluation seeds, :mod:`milligym.seeds`), each with
``*.vecnormalize.pkl`` statistics, ``checkpoints/`` and ``best/`` (see
:mod:`milligym.training.checkpoints`), ``eval/evaluations.npz`` (every periodic
evaluation), ``tb/`` (TensorBoard), ``config.json`` (the resolved configuration) and
``summary.json``. Every file is written atomically.

A start is checked completely - options, hyperparameters, environment arguments, the
model built in memory - before the run folder is created, so a failed start leaves
nothing behind. ``--resume`` continues a run from its newest complete checkpoint (or a
given one) exactly: the same options (a changed one is refused), the evaluation history
and best model as they were at the checkpoint, the training episodes' generators
continued, the wall time summed over sessions. A kill at any instant loses at most the
steps since the last checkpoint; Ctrl-C stops at the end of the current step and saves a
checkpoint there.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from milligym import seeds
from milligym._io import atomic_write_json, save_model_atomic, stats_path
from milligym.agents.sb3_policy import privileged_critic
from milligym.envs.sensing import N_PRIVILEGED_FEATURES, privileged_kwargs
from milligym.training.args import Args
from milligym.training.checkpoints import (
    EvaluationHistory,
    checkpoint_paths,
    load_state,
    remove_partial_files,
    replay_path,
    restore_best,
    state_path,
)
from milligym.training.config import algo_class, check_resume_options, is_milligait, resolve


@dataclass
class Plan:
    """What a start will do, decided before anything is written."""

    config: dict
    run_dir: Path
    resume_from: Path | None = None
    state: Any = None
    replace_existing: bool = False
    warm_start: dict | None = None  # what the warm start measured (a new run only)
    progress: bool = True  # progress bars (the warm start's demonstrations, training)


def make_env(config: dict, *, evaluation: bool = False):
    """The training (or periodic-evaluation) VecEnv: the native adapter for MilliGait ids."""
    env_id, env_kwargs = config["env_id"], config["env_kwargs"]
    if evaluation:
        n, seed = min(config["eval_episodes"], 16), config["eval_seed_base"]
    else:
        n, seed = config["n_envs"], config["train_seed"]
    if is_milligait(env_id):
        from milligym.envs.options import episode_steps
        from milligym.envs.sb3 import MilliGaitSB3VecEnv

        kwargs, steps = task_kwargs(config)
        return MilliGaitSB3VecEnv(
            num_envs=n,
            max_episode_steps=episode_steps(env_id, kwargs, steps),
            seed=seed,
            reseed_on_reset=evaluation,
            **kwargs,
        )
    from stable_baselines3.common.env_util import make_vec_env

    return make_vec_env(env_id, n_envs=n, seed=seed, env_kwargs=env_kwargs)


def task_kwargs(config: dict) -> tuple[dict, int | None]:
    """(task keyword arguments, explicit episode steps) of a MilliGait run: the registered
    ones updated by ``env_kwargs``; a rare simulator failure truncates that lane's episode
    instead of ending the run."""
    import gymnasium as gym

    from milligym.envs.options import split_env_kwargs

    env_id = config["env_id"]
    kwargs, steps = split_env_kwargs(env_id, {**gym.spec(env_id).kwargs, **config["env_kwargs"]})
    if privileged_critic(config):  # the lanes give what the critic sees; the actor slices it
        kwargs = privileged_kwargs(kwargs)
    return {"on_simulation_error": "truncate", **kwargs}, steps


# --------------------------------------------------------------------------- planning
def plan_run(args: Args) -> Plan:
    """Resolve a new run or locate the one to resume; nothing is written."""
    if args.resume:
        return _plan_resume(args)
    config = resolve(args)
    name = args.run_name or f"{args.algo}_{args.env_id}_seed{args.seed}".replace(":", "_")
    run_dir = Path(args.output_dir) / name
    exists = run_dir.exists() and any(run_dir.iterdir())
    if exists and not args.overwrite:
        raise ValueError(
            f"run folder {run_dir} exists; use --resume {run_dir} to continue it, --run-name "
            "for a new one, or --overwrite to move it aside and start afresh"
        )
    if run_dir.exists() and not run_dir.is_dir():
        raise ValueError(f"{run_dir} exists and is not a folder")
    return Plan(
        config=config, run_dir=run_dir, replace_existing=exists, progress=bool(args.progress)
    )


def _plan_resume(args: Args) -> Plan:
    target = Path(args.resume)
    if target.is_dir():
        run_dir = target
        found = checkpoint_paths(run_dir)
        if not found:
            raise ValueError(
                f"--resume {target}: no complete checkpoint in {run_dir / 'checkpoints'}"
                + ("" if (run_dir / "config.json").is_file() else " (and no config.json)")
            )
        resume_from = found[-1][1]
    elif target.is_file():
        if target.suffix != ".zip" or not state_path(target).is_file():
            raise ValueError(
                f"--resume {target}: not a checkpoint (a checkpoints/ckpt_<steps>.zip with its "
                ".state.pkl) or a run folder"
            )
        resume_from = target
        run_dir = target.parent.parent if target.parent.name == "checkpoints" else target.parent
    else:
        raise ValueError(f"--resume {target}: no such run folder or checkpoint")
    config_path = run_dir / "config.json"
    try:
        saved = json.loads(config_path.read_text())
    except (OSError, json.JSONDecodeError) as error:
        raise ValueError(f"--resume {target}: cannot read {config_path}: {error}") from None
    check_resume_options(args, saved)
    state = load_state(resume_from)
    total = args.total_timesteps if "total_timesteps" in args.given else saved["total_timesteps"]
    if total is None or total < 1:
        raise ValueError(f"--total-timesteps must be a positive integer, got {total}")
    if total <= state.steps:
        raise ValueError(
            f"--resume {target}: the checkpoint is at {state.steps} steps and the run's budget "
            f"is {total}; nothing to do (pass --total-timesteps larger than {state.steps} to "
            "train further)"
        )
    config = {**saved, "total_timesteps": int(total)}
    return Plan(
        config=config,
        run_dir=run_dir,
        resume_from=resume_from,
        state=state,
        progress=bool(args.progress),
    )


# --------------------------------------------------------------------------- building
def build(plan: Plan):
    """(model, training env, evaluation env, normalisation) in memory; bad hyperparameters
    raise ``ValueError`` here, before the run folder exists."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from milligym.training import torch_threads

    config = plan.config
    threads = config.get("torch_threads")
    cls = algo_class(config["algo"])
    venv = VecMonitor(make_env(config))
    eval_env = VecMonitor(make_env(config, evaluation=True))
    if threads is not None:  # the wrappers set the threads now and after every step
        venv = torch_threads.HoldTorchThreads(venv, threads)
        eval_env = torch_threads.HoldTorchThreads(eval_env, threads)
    discrete = None
    if is_milligait(config["env_id"]):
        from milligym.training import grid as action_sets
        from milligym.training.callbacks import adapter_of

        task_cfg = adapter_of(venv).task.config
        discrete = action_sets.discrete_actions(config, task_cfg)
        if discrete is not None:
            venv = action_sets.wrap(venv, *discrete)
            eval_env = action_sets.wrap(eval_env, *discrete)
    if plan.state is not None:
        from milligym.training.callbacks import adapter_of

        adapter_of(venv).set_state(plan.state.env_state)
    if config["normalize"]:
        gamma = config["hyperparams"].get("gamma", 0.99)
        if plan.resume_from is not None:
            venv = VecNormalize.load(str(stats_path(plan.resume_from)), venv)
            if plan.state.norm_returns is not None:
                venv.returns = plan.state.norm_returns.copy()
        else:
            venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma)
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    tb = str(plan.run_dir / "tb")
    try:
        if plan.resume_from is not None:
            model = cls.load(str(plan.resume_from), env=venv, device=config["device"])
            model.tensorboard_log = tb
            if replay_path(plan.resume_from).is_file():
                model.load_replay_buffer(str(replay_path(plan.resume_from)))
        else:
            policy, hyperparams = config["policy"], config["hyperparams"]
            if privileged_critic(config):
                from milligym.agents.asymmetric import PrivilegedCriticPolicy

                actor_features = venv.observation_space.shape[0] - N_PRIVILEGED_FEATURES
                policy_kwargs = {
                    **hyperparams.get("policy_kwargs", {}),
                    "actor_features": actor_features,
                }
                policy, hyperparams = (
                    PrivilegedCriticPolicy,
                    {**hyperparams, "policy_kwargs": policy_kwargs},
                )
            model = cls(
                policy,
                venv,
                seed=config["seed"],
                device=config["device"],
                tensorboard_log=tb,
                verbose=0,
                **hyperparams,
            )
    except (AssertionError, TypeError, ValueError) as error:
        overrides = " ".join(f"{k}={v!r}" for k, v in config.get("hp_overrides", {}).items())
        raise ValueError(
            f"cannot build the {config['algo']} model"
            + (f" with --hp {overrides}" if overrides else "")
            + f": {error}"
        ) from None
    norm = venv if config["normalize"] else None
    if plan.resume_from is None and discrete is None:
        initialise_policy_mean(model, venv, config.get("init_action", "none"))
    if plan.resume_from is None and config.get("warm_start") is not None:
        plan.warm_start = _warm_start(model, norm, config, venv, plan.progress)
    return model, venv, eval_env, norm


def _warm_start(model, norm, config: dict, venv, progress: bool) -> dict:
    from milligym.training.callbacks import adapter_of
    from milligym.training.imitation import warm_start

    spec = config["warm_start"]
    print(
        f"warm start: {spec['teacher']} plays {spec['episodes']} demonstration missions, "
        f"then {spec['epochs']} epochs of cloning ...",
        flush=True,
    )
    kwargs, _ = task_kwargs(config)
    report = warm_start(
        model, norm, config, adapter_of(venv).task.config, kwargs, progress=progress
    )
    print(
        f"warm start: teacher {report['teacher_mean_return']:.1f} mean return, "
        f"{100 * report['teacher_success']:.0f} % success over {report['steps']} steps "
        f"({report['collect_s']:.0f} s); clone agrees on {100 * report['accuracy']:.1f} % "
        f"of them ({report['clone_s']:.0f} s)",
        flush=True,
    )
    for k, done in enumerate(report.get("dagger", []), 1):
        print(
            f"DAgger round {k}: the clone returns {done['student_mean_return']:.1f} "
            f"({100 * done['student_success']:.0f} % success); refitted to {done['steps']} "
            f"oracle labels, agreeing on {100 * done['accuracy']:.1f} % ({done['seconds']:.0f} s)",
            flush=True,
        )
    return report


def _prepare_folder(plan: Plan) -> None:
    run_dir = plan.run_dir
    if plan.resume_from is not None:
        remove_partial_files(run_dir)
        restore_best(run_dir, plan.state.evaluations, plan.state.steps)
        plan.state.evaluations.save(run_dir / "eval" / "evaluations.npz")
        return
    if plan.replace_existing:
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        aside = run_dir.with_name(f"{run_dir.name}.replaced-{stamp}")
        shutil.move(str(run_dir), str(aside))
        print(f"--overwrite: the old run folder was moved to {aside}")
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_json(run_dir / "config.json", plan.config)
    if plan.warm_start is not None:
        atomic_write_json(run_dir / "warm_start.json", plan.warm_start)


# --------------------------------------------------------------------------- training
def train(args: Args) -> Path:
    """Train and return the run folder (see module docstring)."""
    from milligym.training import torch_threads
    from milligym.training.callbacks import RunClock, Training, restore_model_state

    session_started = time.perf_counter()
    plan = plan_run(args)
    model, venv, eval_env, norm = build(plan)
    _prepare_folder(plan)
    config, run_dir, state = plan.config, plan.run_dir, plan.state
    if state is not None:
        restore_model_state(model, state)
    clock = RunClock(run_dir, started=session_started)
    callback = Training(
        run_dir,
        eval_env,
        eval_freq=config["eval_freq"],
        eval_episodes=config["eval_episodes"],
        checkpoint_freq=config["checkpoint_freq"],
        norm=norm,
        evaluations=EvaluationHistory() if state is None else state.evaluations,
        next_eval=config["eval_freq"] if state is None else state.next_eval,
        next_checkpoint=config["checkpoint_freq"] if state is None else state.next_checkpoint,
        clock=clock,
        evaluate_at_start=state is None and config.get("warm_start") is not None,
    )
    start_steps = int(model.num_timesteps)
    remaining = int(config["total_timesteps"]) - start_steps
    print(f"run folder: {run_dir}")
    print(
        f"training {config['algo']} on {config['env_id']} with {config['n_envs']} lanes for "
        f"{remaining} steps (from {start_steps}"
        + ("" if plan.resume_from is None else f", resumed from {plan.resume_from.name}")
        + f"); training seeds from {config['train_seed']:,}; {seeds.describe()}"
    )
    learn_started = time.perf_counter()
    model.learn(
        total_timesteps=remaining,
        callback=callback,
        reset_num_timesteps=plan.resume_from is None,
        progress_bar=args.progress,
        tb_log_name="tb",
    )
    learn_s = time.perf_counter() - learn_started
    status = "interrupted" if callback.interrupted else "finished"
    if callback.last_checkpoint_step != model.num_timesteps:
        # the end of training is a rollout boundary (exact); an interruption is not
        path = callback.checkpoint(exact=not callback.interrupted)
        if callback.interrupted:
            print(
                f"\ninterrupted: checkpoint saved to {path}; continue with "
                f"python train.py --resume {run_dir}",
                file=sys.stderr,
            )
    if status == "finished":
        save_model_atomic(model, run_dir / "model.zip", norm)
        if callback.evaluations.best_step is None:
            from milligym.training.checkpoints import save_best

            save_best(model, norm, run_dir, model.num_timesteps)
    history = callback.evaluations
    summary = {
        "status": status,
        "algo": config["algo"],
        "timesteps": int(model.num_timesteps),
        "wall_time_s": clock.total_s,
        "this_session_s": clock.session_s,
        "sessions": len(clock.sessions),
        # training steps over the time of learn() (the session's wall time also holds the
        # start: building the envs and model, a warm start)
        "steps_per_second": (model.num_timesteps - start_steps) / max(learn_s, 1e-9),
        "torch_threads": torch_threads.current(),
        "best_eval_return": history.best_mean,
        "best_eval_step": history.best_step,
        "last_eval_return": float(np.mean(history.results[-1])) if history.results else None,
        "evaluations": len(history.timesteps),
        "resumed_from": str(plan.resume_from) if plan.resume_from else None,
    }
    if (run_dir / "warm_start.json").is_file():
        summary["warm_start"] = json.loads((run_dir / "warm_start.json").read_text())
    clock.record()
    atomic_write_json(run_dir / "summary.json", summary)
    print(json.dumps(summary, indent=2))
    venv.close()
    eval_env.close()
    return run_dir


def initial_action(venv, which: str):
    """The env action of the robot's optimal running / hopping excitation."""
    from milligym.training.callbacks import adapter_of

    task = getattr(adapter_of(venv), "task", None)
    if task is None or which == "none":
        return None
    from milligym.analysis.gait_map import optimal_excitations

    best = optimal_excitations(task.config.robot.name, task.config.robot)
    f, v = best["running" if which == "run" else "hopping"]
    return task.actions.encode(f, v)


def initialise_policy_mean(model, venv, which: str) -> None:
    """Start the policy's mean action at a known gait (exploration prior).

    The resonant running band is narrow (about 195-240 Hz, 3 % of the log-frequency axis)
    and the fast fixed hop is a strong local optimum: started at mean 0 (20 Hz, 100 V),
    PPO's exploration noise collapses onto that hop before it finds running. Zero-ish
    weights and a bias at the optimal running action make the initial policy run
    everywhere while keeping its full exploration noise.
    """
    import torch

    target = initial_action(venv, which)
    if target is None:
        return
    policy = model.policy
    head = getattr(policy, "action_net", None)
    if head is None:  # SAC / TD3: the actor's last layer
        actor = getattr(policy, "actor", None)
        head = getattr(actor, "mu", None)
        if isinstance(head, torch.nn.Sequential):
            head = [m for m in head if isinstance(m, torch.nn.Linear)][-1]
        target = np.arctanh(np.clip(target, -0.999, 0.999))  # squashed (tanh) actors
    if not isinstance(head, torch.nn.Linear):
        return
    with torch.no_grad():
        head.weight.mul_(0.01)
        head.bias.copy_(torch.as_tensor(target, dtype=head.bias.dtype))


def main(argv: list[str] | None = None) -> int:
    from milligym.training.args import parse_args

    args = parse_args(argv)
    try:
        train(args)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

__all__ = ["Args", "main", "plan_run", "train"]
