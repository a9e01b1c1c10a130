"""The training loop behind ``python train.py`` (see :mod:`milligym.training.args`).

Run folder ``<output_dir>/<run_name>/``: ``model.zip`` (final), ``best_model.zip`` (best
periodic evaluation on held-out seeds), each with ``*.vecnormalize.pkl`` statistics,
``checkpoints/``, ``tb/`` (TensorBoard), ``config.json`` (resolved configuration) and
``summary.json``. Every file is written atomically (write, then rename). Ctrl-C saves a
checkpoint; ``--resume`` continues from the newest checkpoint with the timestep count
carried over.
"""

from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from milligym._cli import parse_key_values
from milligym._io import atomic_write_json, save_model_atomic, stats_path
from milligym._version import __version__
from milligym.training.args import ALGOS, Args

HYPERPARAM_DIR = Path(__file__).with_name("hyperparams")
TRAIN_SEED_STRIDE = 100_000  # training lanes use seeds seed * stride + lane + episode draws
EVAL_SEED_BASE = 900_000  # periodic evaluation during training
HELD_OUT_SEED_BASE = 1_000_000  # evaluate.py's held-out seeds (disjoint from both)


def load_hyperparams(algo: str) -> dict:
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; allowed: {', '.join(ALGOS)}")
    return json.loads((HYPERPARAM_DIR / f"{algo}.json").read_text())


def algo_class(algo: str):
    if algo == "recurrentppo":
        from sb3_contrib import RecurrentPPO

        return RecurrentPPO
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "a2c": sb3.A2C}[algo]


def is_milligait(env_id: str) -> bool:
    import gymnasium as gym

    import milligym  # noqa: F401  (registration)

    try:
        spec = gym.spec(env_id)
    except gym.error.Error as error:
        raise ValueError(f"env id {env_id!r} is not registered: {error}") from None
    return str(spec.entry_point).startswith("milligym.")


def make_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict, *, reseed: bool = False):
    """The training (or evaluation) VecEnv: the native adapter for MilliGait ids."""
    import gymnasium as gym

    if is_milligait(env_id):
        from milligym.envs.sb3 import MilliGaitSB3VecEnv
        from milligym.envs.task import DEFAULT_HORIZON_STEPS

        spec = gym.spec(env_id)
        # a rare simulator failure truncates that lane's episode instead of ending the run
        kwargs = {"on_simulation_error": "truncate", **spec.kwargs, **env_kwargs}
        steps = kwargs.pop("max_episode_steps", spec.max_episode_steps or DEFAULT_HORIZON_STEPS)
        return MilliGaitSB3VecEnv(
            num_envs=n_envs, max_episode_steps=steps, seed=seed, reseed_on_reset=reseed, **kwargs
        )
    from stable_baselines3.common.env_util import make_vec_env

    return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs)


def resolve(args: Args) -> dict:
    """The full configuration of a run (checked before any work starts)."""
    hp = load_hyperparams(args.algo)
    overrides = parse_key_values(args.hp, "--hp")
    kwargs = {**hp["kwargs"], **overrides}
    env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    if args.device not in ("cpu", "auto") and not args.device.startswith("cuda"):
        raise ValueError(f"--device must be cpu, auto or cuda[:N], got {args.device!r}")
    for name in ("n_envs", "total_timesteps", "eval_freq"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be a positive integer, got {value}")
    if args.init_action not in ("run", "hop", "none"):
        raise ValueError(f"--init-action must be run, hop or none, got {args.init_action!r}")
    if args.eval_episodes < 1 or args.checkpoint_freq < 1:
        raise ValueError("--eval-episodes and --checkpoint-freq must be positive integers")
    return {
        "algo": args.algo,
        "env_id": args.env_id,
        "env_kwargs": env_kwargs,
        "n_envs": args.n_envs or hp["n_envs"],
        "total_timesteps": args.total_timesteps or hp["total_timesteps"],
        "seed": args.seed,
        "device": args.device,
        "normalize": hp["normalize"] if args.normalize is None else args.normalize,
        "eval_freq": args.eval_freq or hp["eval_freq"],
        "eval_episodes": args.eval_episodes,
        "checkpoint_freq": args.checkpoint_freq,
        "init_action": args.init_action,
        "policy": hp["policy"],
        "action_grid": hp.get("action_grid"),
        "hyperparams": kwargs,
        "train_seed": args.seed * TRAIN_SEED_STRIDE,
        "eval_seed_base": EVAL_SEED_BASE,
        "held_out_seed_base": HELD_OUT_SEED_BASE,
        "versions": _versions(),
    }


def _versions() -> dict:
    out = {"milligym": __version__, "python": platform.python_version()}
    for name in ("stable_baselines3", "sb3_contrib", "torch", "gymnasium", "numpy", "numba"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            pass
    return out


def latest_checkpoint(run_dir: Path) -> Path | None:
    ckpts = sorted(
        (run_dir / "checkpoints").glob("ckpt_*.zip"), key=lambda p: int(p.stem.split("_")[1])
    )
    return ckpts[-1] if ckpts else None


def train(args: Args) -> Path:
    """Train and return the run folder (see module docstring)."""
    from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    resume_from: Path | None = None
    if args.resume:
        resume_path = Path(args.resume)
        if resume_path.is_dir():
            run_dir = resume_path
            resume_from = latest_checkpoint(run_dir) or (
                run_dir / "model.zip" if (run_dir / "model.zip").is_file() else None
            )
            if resume_from is None:
                raise ValueError(f"--resume {args.resume}: no checkpoint or model.zip in it")
        elif resume_path.is_file():
            resume_from = resume_path
            run_dir = (
                resume_path.parent.parent
                if resume_path.parent.name == "checkpoints"
                else resume_path.parent
            )
        else:
            raise ValueError(f"--resume {args.resume}: no such run folder or checkpoint")
        saved = json.loads((run_dir / "config.json").read_text())
        config = saved
        config["total_timesteps"] = args.total_timesteps or saved["total_timesteps"]
    else:
        config = resolve(args)
        name = args.run_name or f"{args.algo}_{args.env_id}_seed{args.seed}".replace(":", "_")
        run_dir = Path(args.output_dir) / name
        if run_dir.exists() and any(run_dir.iterdir()) and not args.overwrite:
            raise ValueError(
                f"run folder {run_dir} exists; use --resume {run_dir} to continue "
                "it, --run-name for a new one, or --overwrite"
            )
        run_dir.mkdir(parents=True, exist_ok=True)
        atomic_write_json(run_dir / "config.json", config)

    cls = algo_class(config["algo"])
    venv = make_env(config["env_id"], config["n_envs"], config["train_seed"], config["env_kwargs"])
    eval_env = make_env(
        config["env_id"],
        min(config["eval_episodes"], 16),
        config["eval_seed_base"],
        config["env_kwargs"],
        reseed=True,
    )
    venv = VecMonitor(venv)
    eval_env = VecMonitor(eval_env)
    grid = config.get("action_grid")
    if grid is not None and is_milligait(config["env_id"]):
        from milligym.training import grid as action_grid

        task_cfg = venv.venv.task.config
        venv = action_grid.wrap(venv, task_cfg, grid)
        eval_env = action_grid.wrap(eval_env, task_cfg, grid)
    if config["normalize"]:
        gamma = config["hyperparams"].get("gamma", 0.99)
        if resume_from is not None and stats_path(resume_from).is_file():
            venv = VecNormalize.load(str(stats_path(resume_from)), venv)
        else:
            venv = VecNormalize(venv, norm_obs=True, norm_reward=True, gamma=gamma)
        eval_env = VecNormalize(eval_env, norm_obs=True, norm_reward=False, training=False)
    if resume_from is not None:
        model = cls.load(
            str(resume_from), env=venv, device=config["device"], tensorboard_log=str(run_dir / "tb")
        )
    else:
        model = cls(
            config["policy"],
            venv,
            seed=config["seed"],
            device=config["device"],
            tensorboard_log=str(run_dir / "tb"),
            verbose=0,
            **config["hyperparams"],
        )
    if resume_from is None and grid is None:
        initialise_policy_mean(model, venv, config.get("init_action", "none"))
    start_steps = int(model.num_timesteps)
    remaining = max(0, int(config["total_timesteps"]) - start_steps)

    norm = venv if config["normalize"] else None

    class MilliGaitLogger(BaseCallback):
        """TensorBoard: episode energy, cost of transport, success, steps per second."""

        def _on_training_start(self) -> None:
            self._t0 = time.perf_counter()
            self._steps0 = self.num_timesteps

        def _on_step(self) -> bool:
            for info, done in zip(self.locals.get("infos", []), self.locals.get("dones", [])):
                if done:
                    energy = info.get("episode_energy_j", np.nan)
                    dist = info.get("distance_m", np.nan)
                    self.logger.record_mean("milligym/episode_energy_mj", energy * 1e3)
                    self.logger.record_mean("milligym/episode_distance_mm", dist * 1e3)
                    if dist and dist > 0:
                        self.logger.record_mean(
                            "milligym/energy_per_mm_mj", energy * 1e3 / (dist * 1e3)
                        )
                    self.logger.record_mean("milligym/success", float(info.get("is_success", 0)))
            elapsed = time.perf_counter() - self._t0
            if elapsed > 0:
                self.logger.record(
                    "milligym/steps_per_second", (self.num_timesteps - self._steps0) / elapsed
                )
            return True

    class Checkpoints(BaseCallback):
        """Atomic checkpoints (model + normalisation), the last ``keep`` kept."""

        def __init__(self, every: int, keep: int = 3) -> None:
            super().__init__()
            self.every, self.keep = every, keep
            self._next = (start_steps // every + 1) * every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self._next:
                self._next += self.every
                save_checkpoint(self.model, norm, run_dir, self.num_timesteps)
                ckpts = sorted(
                    (run_dir / "checkpoints").glob("ckpt_*.zip"),
                    key=lambda p: int(p.stem.split("_")[1]),
                )
                for old in ckpts[: -self.keep]:
                    old.unlink(missing_ok=True)
                    stats_path(old).unlink(missing_ok=True)
            return True

    class SaveBestStats(BaseCallback):
        def _on_step(self) -> bool:
            save_model_atomic(self.model, run_dir / "best_model.zip", norm)
            return True

    eval_cb = EvalCallback(
        eval_env,
        eval_freq=max(1, config["eval_freq"] // config["n_envs"]),
        n_eval_episodes=config["eval_episodes"],
        deterministic=True,
        verbose=0,
        best_model_save_path=None,
        callback_on_new_best=SaveBestStats(),
        log_path=str(run_dir / "eval"),
    )
    callbacks = CallbackList([MilliGaitLogger(), Checkpoints(config["checkpoint_freq"]), eval_cb])
    t0 = time.perf_counter()
    status = "finished"
    print(f"run folder: {run_dir}")
    print(
        f"training {config['algo']} on {config['env_id']} with {config['n_envs']} lanes for "
        f"{remaining} steps (from {start_steps}); training seeds from {config['train_seed']}, "
        f"evaluation seeds from {config['eval_seed_base']}"
    )
    try:
        model.learn(
            total_timesteps=remaining,
            callback=callbacks,
            reset_num_timesteps=resume_from is None,
            progress_bar=args.progress,
            tb_log_name="tb",
        )
    except KeyboardInterrupt:
        status = "interrupted"
        path = save_checkpoint(model, norm, run_dir, model.num_timesteps)
        print(
            f"\ninterrupted: checkpoint saved to {path}; continue with "
            f"python train.py --resume {run_dir}",
            file=sys.stderr,
        )
    seconds = time.perf_counter() - t0
    if status == "finished":
        save_model_atomic(model, run_dir / "model.zip", norm)
        if not (run_dir / "best_model.zip").exists():
            save_model_atomic(model, run_dir / "best_model.zip", norm)
    previous = {}
    if (run_dir / "summary.json").is_file():
        previous = json.loads((run_dir / "summary.json").read_text())
    summary = {
        "status": status,
        "algo": config["algo"],
        "timesteps": int(model.num_timesteps),
        "wall_time_s": seconds + previous.get("wall_time_s", 0.0) * (resume_from is not None),
        "this_session_s": seconds,
        "steps_per_second": (model.num_timesteps - start_steps) / max(seconds, 1e-9),
        "best_eval_return": float(eval_cb.best_mean_reward),
        "last_eval_return": float(eval_cb.last_mean_reward),
        "resumed_from": str(resume_from) if resume_from else None,
    }
    atomic_write_json(run_dir / "summary.json", summary)
    print(json.dumps(summary, indent=2))
    venv.close()
    eval_env.close()
    return run_dir


def initial_action(venv, which: str):
    """The normalised action of the robot's optimal running / hopping excitation."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    inner = venv
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    task = getattr(inner, "task", None)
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


def save_checkpoint(model, norm, run_dir: Path, steps: int) -> Path:
    return save_model_atomic(model, run_dir / "checkpoints" / f"ckpt_{int(steps)}.zip", norm)


def main(argv: list[str] | None = None) -> int:
    from milligym.training.args import parse_args

    args = parse_args(argv)
    try:
        train(args)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


__all__ = ["Args", "asdict", "main", "train"]
