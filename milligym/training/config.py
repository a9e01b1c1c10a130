"""A run's configuration: resolved from the command line and the hyperparameter files,
checked completely before any folder is created, and compared on resume.

Everything that can be wrong with a command line is found here or while the environments
and the model are built in memory (:func:`milligym.training.run.train` does both before
it creates the run folder), so a failed start leaves nothing behind.
"""

from __future__ import annotations

import inspect
import json
import platform
from pathlib import Path

from milligym import seeds
from milligym._cli import parse_key_values
from milligym._version import __version__
from milligym.training.args import Args
from milligym.training.imitation import TEACHERS, check_teacher

HYPERPARAM_DIR = Path(__file__).with_name("hyperparams")
#: options that define a run (Args field -> configuration key); a resume must not change
#: them (it would not be the same run)
RESUME_FIXED = {
    "algo": "algo",
    "env_id": "env_id",
    "env_kwargs": "env_kwargs",
    "n_envs": "n_envs",
    "seed": "seed",
    "device": "device",
    "torch_threads": "torch_threads",
    "normalize": "normalize",
    "eval_freq": "eval_freq",
    "eval_episodes": "eval_episodes",
    "checkpoint_freq": "checkpoint_freq",
    "init_action": "init_action",
    "hp": "hp_overrides",
    "robot": "env_kwargs",
    "warm_start": "warm_start",
    "warm_start_episodes": "warm_start",
    "warm_start_epochs": "warm_start",
    "dagger_rounds": "warm_start",
    "critic": "critic",
}
#: what a run saved before an option existed had instead (its configuration lacks the key)
RESUME_DEFAULTS = {"critic": "own"}
#: the same inside the warm start: what a run saved before a warm-start key existed had
WARM_START_DEFAULTS = {"dagger_rounds": 0}
#: warm-start choices of ``--warm-start``: a teacher, or ``none`` (train from scratch)
WARM_STARTS = (*TEACHERS, "none")
#: the feed-forward actor-critics a warm start clones into and a privileged critic splits
ACTOR_CRITIC_ALGOS = ("ppo", "a2c")
#: what ``--critic`` may name: the value network sees the policy's own observation, or the
#: privileged one (:mod:`milligym.agents.asymmetric`)
CRITICS = ("own", "privileged")


def task_version(env_id: str) -> str | None:
    """``"v0"`` / ``"v1"`` for a MilliGait id, ``None`` for any other env."""
    if not is_milligait(env_id):
        return None
    from milligym.envs.task import TaskConfig
    from milligym.registration import registered_kwargs

    return TaskConfig(**registered_kwargs(env_id)).version


def load_hyperparams(
    algo: str, env_id: str | None = None, robot: str | None = None, obs_mode: str | None = None
) -> dict:
    """The hyperparameter file of ``algo`` for ``env_id``'s task: ``<algo>_v1.json`` for
    MilliGait-v1 ids where it exists, else ``<algo>.json``; its ``"robots"`` section
    (per-robot defaults) merged in for ``robot``, then its ``"sensing"`` section
    (per-observation-mode defaults, e.g. the warm start's teacher) for ``obs_mode``
    (``None``: v1's default, ``tracked``)."""
    version = task_version(env_id) if env_id is not None else None
    path = HYPERPARAM_DIR / f"{algo}.json"
    if (
        version is not None
        and version != "v0"
        and (HYPERPARAM_DIR / f"{algo}_{version}.json").is_file()
    ):
        path = HYPERPARAM_DIR / f"{algo}_{version}.json"
    if not path.is_file():
        raise ValueError(f"no hyperparameter file for {algo!r} ({path})")
    hp = json.loads(path.read_text())
    per_robot = hp.pop("robots", {})
    per_sensing = hp.pop("sensing", {})
    from milligym.envs.config import V1_DEFAULTS

    sensing = per_sensing.get(obs_mode or V1_DEFAULTS["obs_mode"], {})
    for row in (per_robot.get(robot or "biped", {}), sensing):
        for key, value in row.items():
            if isinstance(value, dict) and isinstance(hp.get(key), dict):
                hp[key] = {**hp[key], **value}
            else:
                hp[key] = value
    hp["file"] = path.name
    return hp


def env_robot(args: Args) -> str | None:
    """The robot a run trains (``--robot`` or ``robot=`` in ``--env-kwargs``)."""
    kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    given = kwargs.get("robot")
    if args.robot is not None and given is not None and given != args.robot:
        raise ValueError(
            f"--robot {args.robot} and --env-kwargs robot={given!r} disagree; give one"
        )
    robot = args.robot if args.robot is not None else given
    if robot is not None and not isinstance(robot, str):
        raise ValueError(f"--robot must be a robot name, got {robot!r}")
    return robot


def env_obs_mode(args: Args) -> str | None:
    """The observation mode a run trains with (``obs_mode=`` in ``--env-kwargs``, or
    ``None`` for the task's default)."""
    return parse_key_values(args.env_kwargs, "--env-kwargs").get("obs_mode")


def algo_class(algo: str):
    from milligym.agents.sb3_policy import algorithm_class

    return algorithm_class(algo)


def is_milligait(env_id: str) -> bool:
    import gymnasium as gym

    import milligym  # noqa: F401  (registration)

    try:
        spec = gym.spec(env_id)
    except gym.error.Error as error:
        raise ValueError(f"env id {env_id!r} is not registered: {error}") from None
    return str(spec.entry_point).startswith("milligym.")


def check_hyperparams(algo: str, kwargs: dict) -> None:
    """Refuse hyperparameters the algorithm does not take (values are checked when the
    model is built)."""
    cls = algo_class(algo)
    params = inspect.signature(cls.__init__).parameters
    allowed = sorted(p for p in params if p not in ("self", "policy", "env", "kwargs", "args"))
    unknown = sorted(set(kwargs) - set(allowed))
    if unknown:
        raise ValueError(
            f"--hp: {', '.join(unknown)} is not a hyperparameter of {cls.__name__}; "
            f"allowed: {', '.join(allowed)}"
        )


def resolve(args: Args) -> dict:
    """The full configuration of a new run (every option checked)."""
    if args.device not in ("cpu", "auto") and not args.device.startswith("cuda"):
        raise ValueError(f"--device must be cpu, auto or cuda[:N], got {args.device!r}")
    for name in ("n_envs", "total_timesteps", "eval_freq", "torch_threads"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be a positive integer, got {value}")
    if not 0 <= args.seed <= seeds.MAX_TRAIN_SEED:
        raise ValueError(f"--seed must be in 0..{seeds.MAX_TRAIN_SEED}, got {args.seed}")
    if args.init_action not in ("run", "hop", "none"):
        raise ValueError(f"--init-action must be run, hop or none, got {args.init_action!r}")
    if not 1 <= args.eval_episodes <= seeds.MAX_EVAL_EPISODES:
        raise ValueError(
            f"--eval-episodes must be in 1..{seeds.MAX_EVAL_EPISODES}, got {args.eval_episodes}"
        )
    if args.checkpoint_freq < 1:
        raise ValueError(
            f"--checkpoint-freq must be a positive integer, got {args.checkpoint_freq}"
        )
    hp = load_hyperparams(args.algo, args.env_id, env_robot(args), env_obs_mode(args))
    options = run_options(args, hp)
    check_hyperparams(args.algo, options["hp_overrides"])
    task_kwargs = None
    if is_milligait(args.env_id):
        from milligym.envs.options import split_env_kwargs

        task_kwargs, _ = split_env_kwargs(args.env_id, options["env_kwargs"])
    if options["n_envs"] >= seeds.DEMONSTRATION_OFFSET:
        raise ValueError(
            f"--n-envs must be below {seeds.DEMONSTRATION_OFFSET}, got {options['n_envs']}"
        )
    if options["warm_start"] is not None:
        if task_version(args.env_id) != "v1" or hp.get("action_palette") is None:
            raise ValueError(
                f"--warm-start {options['warm_start']['teacher']} needs a MilliGait-v1 env and "
                f"a hyperparameter file with an action_palette; {args.env_id} with "
                f"{hp['file']} has none (pass --warm-start none)"
            )
        from milligym.envs.options import task_config_for

        check_teacher(
            options["warm_start"]["teacher"], task_config_for(args.env_id, task_kwargs).obs_mode
        )
        if args.algo not in ACTOR_CRITIC_ALGOS:
            raise ValueError(
                f"--warm-start clones into a feed-forward actor-critic (ppo, a2c), not "
                f"{args.algo}; pass --warm-start none"
            )
        for key in ("episodes", "epochs"):
            value = options["warm_start"].get(key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"warm_start {key} must be a positive integer, got {value!r}")
        rounds = options["warm_start"].get("dagger_rounds", 0)
        if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
            raise ValueError(f"--dagger-rounds must be a non-negative integer, got {rounds!r}")
        if rounds and options["warm_start"]["teacher"] != "oracle":
            raise ValueError(
                f"--dagger-rounds {rounds}: DAgger's labels come from the oracle, the warm start "
                f"is from {options['warm_start']['teacher']!r} (use --warm-start oracle)"
            )
    if options["critic"] == "privileged":
        check_privileged_critic(args, task_kwargs, hp["policy"])
    return {
        **options,
        "total_timesteps": args.total_timesteps or hp["total_timesteps"],
        "policy": hp["policy"],
        "hyperparameter_file": hp["file"],
        "action_grid": hp.get("action_grid"),
        "action_palette": hp.get("action_palette"),
        "hyperparams": {**hp["kwargs"], **options["hp_overrides"]},
        "train_seed": seeds.training_seed(args.seed),
        "eval_seed_base": seeds.EVAL_SEED_BASE,
        "held_out_seed_base": seeds.HELD_OUT_SEED_BASE,
        "versions": versions(),
    }


def check_privileged_critic(args: Args, task_kwargs: dict | None, policy: str) -> None:
    """``ValueError`` unless a run can train with ``--critic privileged``: a feed-forward
    actor-critic on a MilliGait-v1 task whose policy observes the tracked features (the
    privileged observation is the tracked one with more features appended)."""
    if task_version(args.env_id) != "v1":
        raise ValueError(
            f"--critic privileged needs a MilliGait-v1 env (its privileged observation), got "
            f"{args.env_id}"
        )
    from milligym.envs.options import task_config_for

    obs_mode = task_config_for(args.env_id, task_kwargs).obs_mode
    if obs_mode != "tracked":
        raise ValueError(
            "--critic privileged needs a policy that observes obs_mode='tracked' (the privileged "
            f"observation begins with the tracked one), got {obs_mode!r}"
        )
    if args.algo not in ACTOR_CRITIC_ALGOS or policy != "MlpPolicy":
        raise ValueError(
            "--critic privileged splits the network of a feed-forward actor-critic (ppo or a2c "
            f"with MlpPolicy), not {args.algo} with {policy}; pass --critic own"
        )


def run_options(args: Args, hp: dict) -> dict:
    """The options that define a run (:data:`RESUME_FIXED`), resolved against the
    algorithm's hyperparameter file ``hp``."""
    env_kwargs = {**hp.get("env_kwargs", {}), **parse_key_values(args.env_kwargs, "--env-kwargs")}
    robot = env_robot(args)
    if robot is not None:
        env_kwargs["robot"] = robot
    if args.warm_start is not None and args.warm_start not in WARM_STARTS:
        raise ValueError(
            f"--warm-start must be one of {', '.join(WARM_STARTS)}, got {args.warm_start!r}"
        )
    warm = hp.get("warm_start")
    if args.warm_start == "none":
        warm = None
    elif args.warm_start is not None:
        if warm is None:
            raise ValueError(
                f"--warm-start {args.warm_start}: {hp['file']} has no warm_start section (it "
                "names the demonstration episodes and epochs); use a MilliGait-v1 env"
            )
        warm = {**warm, "teacher": args.warm_start}
    sizes = {
        "episodes": args.warm_start_episodes,
        "epochs": args.warm_start_epochs,
        "dagger_rounds": args.dagger_rounds,
    }
    given_sizes = {k: v for k, v in sizes.items() if v is not None}
    if given_sizes and warm is None:
        raise ValueError(
            "--warm-start-episodes / --warm-start-epochs / --dagger-rounds need a warm start "
            "(a MilliGait-v1 run, not --warm-start none)"
        )
    if warm is not None:
        warm = {**warm, **given_sizes}
    critic = args.critic if args.critic is not None else hp.get("critic", "own")
    if critic not in CRITICS:
        raise ValueError(f"--critic must be one of {', '.join(CRITICS)}, got {critic!r}")
    return {
        "algo": args.algo,
        "env_id": args.env_id,
        "env_kwargs": env_kwargs,
        "warm_start": warm,
        "critic": critic,
        "n_envs": args.n_envs or hp["n_envs"],
        "seed": args.seed,
        "device": args.device,
        "torch_threads": args.torch_threads or hp.get("torch_threads"),
        "normalize": hp["normalize"] if args.normalize is None else args.normalize,
        "eval_freq": args.eval_freq or hp["eval_freq"],
        "eval_episodes": args.eval_episodes,
        "checkpoint_freq": args.checkpoint_freq,
        "init_action": args.init_action,
        "hp_overrides": parse_key_values(args.hp, "--hp"),
    }


def check_resume_options(args: Args, saved: dict) -> None:
    """Refuse options given with ``--resume`` that would make it a different run."""
    given = [name for name in RESUME_FIXED if name in args.given]
    if not given:
        return
    saved_kwargs = saved.get("env_kwargs", {})
    hp = load_hyperparams(
        saved["algo"], saved["env_id"], saved_kwargs.get("robot"), saved_kwargs.get("obs_mode")
    )
    fresh = run_options(args, hp)
    for name in given:
        key = RESUME_FIXED[name]
        started_with = saved.get(key, RESUME_DEFAULTS.get(key))
        if _with_defaults(key, fresh[key]) != _with_defaults(key, started_with):
            raise ValueError(
                f"--{name.replace('_', '-')} cannot change when resuming (the run was started "
                f"with {started_with!r}, given {fresh[key]!r}); start a new run with "
                "--run-name to train differently"
            )


def _with_defaults(key: str, value: object) -> object:
    """A run option with the keys its saved form may lack filled in, for comparison."""
    if key == "warm_start" and isinstance(value, dict):
        return {**WARM_START_DEFAULTS, **value}
    return value


def versions() -> dict:
    out = {"milligym": __version__, "python": platform.python_version()}
    for name in ("stable_baselines3", "sb3_contrib", "torch", "gymnasium", "numpy", "numba"):
        try:
            out[name] = __import__(name).__version__
        except ImportError:
            pass
    return out
