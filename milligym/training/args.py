"""``Args`` of train.py: a dataclass whose field docstrings become ``--help``."""

from __future__ import annotations

import argparse
import ast
import inspect
import textwrap
from dataclasses import MISSING, dataclass, field, fields
from typing import get_type_hints

ALGOS = ("ppo", "sac", "td3", "a2c", "recurrentppo")
#: Args fields that are not command-line options
NOT_OPTIONS = ("given",)
#: boolean options that are plain flags (no value), like evaluate.py's
PLAIN_FLAGS = ("overwrite",)


@dataclass
class Args:
    """Train a stable-baselines3 agent on MilliGait-v1 (or any registered env id)."""

    algo: str = "ppo"
    """algorithm: ppo, sac, td3, a2c (stable-baselines3) or recurrentppo (sb3-contrib)"""
    env_id: str = "MilliGait-v1"
    """Gymnasium env id; MilliGait ids train on the native batched SB3 adapter (v1 runs
    take hyperparams/<algo>_v1.json where it exists: the gait palette, randomisation on
    and a warm start from a tuned switcher)"""
    env_kwargs: list[str] = field(default_factory=list)
    """env keyword arguments as key=value (Python literals), e.g. course='random'"""
    robot: str | None = None
    """robot to train (biped, quadruped, hexapod; the same as --env-kwargs robot=...);
    MilliGait-v1 runs take that robot's defaults from the hyperparameter file"""
    warm_start: str | None = None
    """start the policy as a copy of a teacher: the tuned hand-coded reactive or planner
    switcher, the planning oracle (tracked students are shown what it saw of the tracked
    features, privileged ones all it saw; not onboard ones), or none (default: the
    hyperparameter file's, see milligym/training/imitation.py)"""
    critic: str | None = None
    """what the value network sees while training: 'own' (the policy's observation) or
    'privileged' (the course ahead and the realised robot too; the policy still acts on
    the tracked features alone - MilliGait-v1 tracked runs, see
    milligym/agents/asymmetric.py; default: the config file's, else own)"""
    warm_start_episodes: int | None = None
    """demonstration missions the warm start's teacher plays (default: config file)"""
    warm_start_epochs: int | None = None
    """passes of cloning over the demonstrations (default: config file)"""
    dagger_rounds: int | None = None
    """rounds of DAgger after the oracle's warm start: the clone plays as many missions
    again, the oracle labels the states it reached, and it is fitted again to every
    label so far (default: config file, else 0)"""
    n_envs: int | None = None
    """parallel lanes (default: the algorithm's config file)"""
    total_timesteps: int | None = None
    """training budget in env steps (default: the algorithm's config file)"""
    seed: int = 0
    """seed of the model and of the training lanes"""
    device: str = "cpu"
    """torch device: cpu, cuda, cuda:1, auto"""
    torch_threads: int | None = None
    """torch's CPU threads (torch.set_num_threads, held for the whole run; default: the
    config file's, else torch's own - measured here, 1 or 2 threads differ by about five
    per cent)"""
    output_dir: str = "runs"
    """folder under which the run folder is created"""
    run_name: str | None = None
    """name of the run folder (default: <algo>_<env>_seed<seed>)"""
    resume: str | None = None
    """continue from a run folder or checkpoint .zip (same timestep accounting)"""
    hp: list[str] = field(default_factory=list)
    """hyperparameter overrides as key=value, e.g. learning_rate=1e-4 n_steps=64"""
    eval_freq: int | None = None
    """evaluate on held-out seeds every this many env steps (default: config file)"""
    eval_episodes: int = 32
    """episodes per periodic evaluation"""
    checkpoint_freq: int = 100_000
    """save a checkpoint every this many env steps (the last 3 are kept)"""
    normalize: bool | None = None
    """observation and reward normalisation (VecNormalize; default: config file)"""
    init_action: str = "run"
    """continuous-action algorithms on MilliGait ids: initial policy mean 'run' (the
    robot's optimal running excitation, the paper's default operating point), 'hop' or
    'none' (mean 0); ignored with an action grid (see milligym/training/grid.py)"""
    progress: bool = True
    """show a progress bar"""
    overwrite: bool = False
    """start afresh although the run folder exists: the old folder is moved aside to
    <name>.replaced-<UTC time>, never deleted"""
    given: frozenset[str] = frozenset()
    """(set by the parser, not an option) the options given on the command line"""


def field_docs(cls: type) -> dict[str, str]:
    """Attribute docstrings (the string literal after each field) of a dataclass."""
    source = textwrap.dedent(inspect.getsource(cls))
    tree = ast.parse(source).body[0]
    docs: dict[str, str] = {}
    body = tree.body
    for node, nxt in zip(body, body[1:]):
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            if (
                isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                docs[node.target.id] = nxt.value.value.strip()
    return docs


def _bool(text: str) -> bool:
    lowered = text.lower()
    if lowered in ("1", "true", "yes", "on"):
        return True
    if lowered in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected a boolean (true/false), got {text!r}")


def build_parser(defaults: bool = True) -> argparse.ArgumentParser:
    """train.py's parser; ``defaults=False`` leaves options that are not given out of the
    namespace (how :func:`parse_args` finds the given ones)."""
    parser = argparse.ArgumentParser(
        prog="python train.py",
        description=Args.__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    docs = field_docs(Args)
    hints = get_type_hints(Args)
    for f in fields(Args):
        if f.name in NOT_OPTIONS:
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not MISSING else f.default_factory()  # type: ignore
        hint = str(hints[f.name])
        kwargs: dict = {
            "default": default if defaults else argparse.SUPPRESS,
            "help": docs.get(f.name, ""),
        }
        if f.name == "algo":
            kwargs["choices"] = ALGOS
        if "list" in hint:
            kwargs["nargs"] = "*"
        elif f.name in PLAIN_FLAGS:
            kwargs["action"] = "store_true"
        elif "bool" in hint:
            kwargs["type"] = _bool
            kwargs["metavar"] = "BOOL"
        elif "int" in hint:
            kwargs["type"] = int
        parser.add_argument(flag, **kwargs)
    return parser


def parse_args(argv: list[str] | None = None) -> Args:
    """Parse a command line; ``Args.given`` records which options it set."""
    namespace = build_parser().parse_args(argv)
    given = frozenset(vars(build_parser(defaults=False).parse_args(argv)))
    return Args(**vars(namespace), given=given)
