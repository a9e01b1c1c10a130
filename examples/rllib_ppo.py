"""Train ``MilliGait-v0`` with RLlib's PPO (new API stack) on a local or multi-node Ray cluster.

RLlib builds the environment itself, by its Gymnasium id, inside every *env runner*. An env
runner is one Ray actor, i.e. one process, that holds ``--envs-per-runner`` copies of the
env (a synchronous ``gymnasium`` vector env) and steps them with the current policy; the
PPO learner runs in this (the driver's) process and, after each iteration, sends the new
weights to the runners. More runners sample in parallel, one CPU each.

The env id passed to RLlib is ``"milligym:MilliGait-v0"``: the ``module:`` prefix makes
``gymnasium.make`` import :mod:`milligym` (which registers ``MilliGait-v0``) in each
env-runner process before looking the id up. A plain ``"MilliGait-v0"`` fails there with
``NameNotFound``, since the runners never import milligym otherwise. Nothing is pickled from
this script, so the same code runs on remote nodes as long as milligym is installed there.

``--env-kwargs`` (JSON) goes to ``gymnasium.make`` as ``env_config``, on top of
``{"on_simulation_error": "truncate"}`` (as ``train.py`` does: a rare contact paradox ends
that episode instead of crashing the runner). PPO hyperparameters follow
``milligym/training/hyperparams/ppo.json`` where RLlib has an equivalent (continuous actions
here, no action grid, no observation normalisation).

Run on a fresh local Ray instance (the default, ``--address local``)::

    python examples/rllib_ppo.py --iterations 20 --env-runners 1 --envs-per-runner 4

On a local cluster that outlives the script (its dashboard stays up at
http://127.0.0.1:8265)::

    ray start --head
    python examples/rllib_ppo.py --address auto --env-runners 1 --checkpoint runs/rllib_ppo
    ray stop

On a multi-node cluster, install milligym (same version) in the same Python environment on
every node, then::

    ray start --head --port=6379                  # on the head node
    ray start --address=HEAD_IP:6379              # on each worker node
    python examples/rllib_ppo.py --address auto --env-runners 16 --envs-per-runner 4

run on the head node (it hosts the driver and the learner; runners spread over the nodes).
Ray reserves no CPU for the learner: keep ``--env-runners`` below the cluster's CPU count
(or start the head node with one ``--num-cpus`` fewer). ``--checkpoint`` is a directory on
the driver's node (RLlib copies the runners' part back) or a ``pyarrow`` URI (``s3://...``).

Each iteration prints the iteration number, the env steps sampled so far, RLlib's
``env_runners/episode_return_mean`` (``n/a`` for an iteration in which no episode finished:
episodes last up to 56 steps, so use a train batch of several times 56 steps) and the
iteration's wall time. :func:`main` returns a summary of the metrics.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

ENV_ID = "milligym:MilliGait-v0"
DEFAULT_ENV_KWARGS: dict[str, Any] = {"on_simulation_error": "truncate"}
LEARNER_KEYS = ("total_loss", "policy_loss", "vf_loss", "entropy", "mean_kl_loss")


def _json_object(text: str) -> dict[str, Any]:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError('must be a JSON object, e.g. \'{"course": "flat"}\'')
    return value


def _int_at_least(minimum: int):
    def parse(text: str) -> int:
        value = int(text)
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    parse.__name__ = "int"  # argparse names the type in its "invalid int value" message
    return parse


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    """The command line of this example."""
    parser = argparse.ArgumentParser(
        description="Train MilliGait-v0 with RLlib PPO (new API stack).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument(
        "--address",
        default="local",
        help="Ray cluster to join: 'local' starts a new local instance, 'auto' joins the "
        "running one (RAY_ADDRESS or the last `ray start` on this machine), or HOST:PORT. "
        "Ignored if Ray is already initialised in this process.",
    )
    parser.add_argument(
        "--iterations", type=_int_at_least(1), default=50, help="training iterations"
    )
    parser.add_argument(
        "--env-runners",
        type=_int_at_least(0),
        default=1,
        help="env-runner processes, one CPU each (0: sample in this process)",
    )
    parser.add_argument(
        "--envs-per-runner",
        type=_int_at_least(1),
        default=4,
        help="env copies stepped by each runner",
    )
    parser.add_argument(
        "--train-batch-size",
        type=_int_at_least(1),
        default=4096,
        help="env steps sampled per iteration",
    )
    parser.add_argument(
        "--minibatch-size", type=_int_at_least(1), default=512, help="SGD minibatch size"
    )
    parser.add_argument(
        "--num-epochs", type=_int_at_least(1), default=10, help="SGD passes per iteration"
    )
    parser.add_argument("--lr", type=float, default=3e-4, help="Adam learning rate")
    parser.add_argument("--seed", type=int, default=0, help="seed of RLlib and the envs")
    parser.add_argument(
        "--env-kwargs",
        type=_json_object,
        default={},
        metavar="JSON",
        help='keyword arguments of gymnasium.make, e.g. \'{"course": "random", '
        '"randomize": true}\'',
    )
    parser.add_argument(
        "--checkpoint",
        metavar="DIR",
        default=None,
        help="save the algorithm here at the end (Algorithm.save_to_path)",
    )
    args = parser.parse_args(argv)
    if args.minibatch_size > args.train_batch_size:
        parser.error("--minibatch-size must not exceed --train-batch-size")
    return args


def build_config(args: argparse.Namespace):
    """The :class:`~ray.rllib.algorithms.ppo.PPOConfig` for ``args``."""
    from ray.rllib.algorithms.ppo import PPOConfig

    return (
        PPOConfig()
        .environment(ENV_ID, env_config={**DEFAULT_ENV_KWARGS, **args.env_kwargs})
        .env_runners(
            num_env_runners=args.env_runners,
            num_envs_per_env_runner=args.envs_per_runner,
        )
        .training(
            train_batch_size_per_learner=args.train_batch_size,
            minibatch_size=args.minibatch_size,
            num_epochs=args.num_epochs,
            lr=args.lr,
            gamma=0.99,
            lambda_=0.95,
            clip_param=0.2,
            grad_clip=0.5,
            # Returns are O(100) (reward = mm of progress - energy): RLlib's default
            # vf_clip_param=10 would clip almost every value-function error.
            vf_clip_param=1e6,
        )
        .rl_module(model_config={"fcnet_hiddens": [64, 64]})
        .debugging(seed=args.seed)
    )


def _float(value: Any) -> float | None:
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def summarize(result: dict[str, Any]) -> dict[str, Any]:
    """The few numbers of an ``Algorithm.train()`` result this example reports.

    ``episode_return_mean`` is ``None`` when no episode finished in that iteration.
    """
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.rllib.utils.metrics import (
        ENV_RUNNER_RESULTS,
        EPISODE_LEN_MEAN,
        EPISODE_RETURN_MEAN,
        LEARNER_RESULTS,
        NUM_ENV_STEPS_SAMPLED_LIFETIME,
        NUM_EPISODES_LIFETIME,
    )

    runners = result.get(ENV_RUNNER_RESULTS, {})
    learner = result.get(LEARNER_RESULTS, {}).get(DEFAULT_MODULE_ID, {})
    steps = result.get(NUM_ENV_STEPS_SAMPLED_LIFETIME, runners.get(NUM_ENV_STEPS_SAMPLED_LIFETIME))
    episode_return = _float(runners.get(EPISODE_RETURN_MEAN))
    if episode_return is not None and math.isnan(episode_return):
        episode_return = None
    return {
        "training_iteration": int(result["training_iteration"]),
        "num_env_steps_sampled_lifetime": int(steps or 0),
        "num_episodes_lifetime": int(runners.get(NUM_EPISODES_LIFETIME, 0)),
        "episode_return_mean": episode_return,
        "episode_len_mean": _float(runners.get(EPISODE_LEN_MEAN)),
        "learner": {key: _float(learner[key]) for key in LEARNER_KEYS if key in learner},
        "time_this_iter_s": float(result["time_this_iter_s"]),
        "time_total_s": float(result["time_total_s"]),
    }


def _format(row: dict[str, Any]) -> str:
    ret = row["episode_return_mean"]
    ret_text = "n/a" if ret is None else f"{ret:9.2f}"
    return (
        f"iter {row['training_iteration']:4d}  env steps {row['num_env_steps_sampled_lifetime']:9d}"
        f"  return mean {ret_text:>9}  time {row['time_this_iter_s']:6.2f} s"
        f" (total {row['time_total_s']:7.1f} s)"
    )


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Train, print one line per iteration, optionally checkpoint; return the summary.

    The summary is :func:`summarize` of the last result plus ``history`` (the summary of
    every iteration) and ``checkpoint`` (the saved path or ``None``). Joins Ray if it is
    already initialised in this process (and leaves it running), else initialises it from
    ``--address`` and shuts it down at the end.
    """
    args = parse_args(argv)
    import ray

    started_ray = not ray.is_initialized()
    if started_ray:
        ray.init(address=args.address)
    algo = None
    try:
        algo = build_config(args).build_algo()
        history = []
        for _ in range(args.iterations):
            row = summarize(algo.train())
            history.append(row)
            print(_format(row), flush=True)
        checkpoint = None
        if args.checkpoint is not None:
            target = args.checkpoint
            if "://" not in target:
                target = str(Path(target).expanduser().resolve())
            checkpoint = algo.save_to_path(target)
            print(f"checkpoint: {checkpoint}", flush=True)
        return {**history[-1], "history": history, "checkpoint": checkpoint}
    finally:
        if algo is not None:
            algo.stop()
        if started_ray:
            ray.shutdown()


if __name__ == "__main__":
    main()
