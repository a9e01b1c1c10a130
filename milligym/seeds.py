"""Which episode seeds serve what: training, periodic evaluation and held-out evaluation
never share a seed, by construction.

Every episode of a MilliGait env is drawn from one integer seed (the robot's fabrication
realisation, the course, the noise):

========================  ==================================================  =========
use                       seeds                                               who
========================  ==================================================  =========
held-out evaluation       ``seed_base + k``, default base 1,000,000           evaluate
periodic evaluation       900,000 .. 900,000 + episodes - 1                   training
baseline tuning           2^39 + k (search), 2^39 + 10,000 + k (validation)   agents.tune
training lanes            2^40 + seed x 2^20 + lane (episodes then continue   training
                          each lane's generator)
warm-start demonstrations 2^40 + seed x 2^20 + 2^19 + k                       training
========================  ==================================================  =========

Evaluation seeds must lie below 2^39, and outside the periodic-evaluation block, so no
choice of ``--seed``, ``--n-envs`` or ``--seed-base`` can make a held-out episode a
training, tuning or model-selection episode.
"""

from __future__ import annotations

HELD_OUT_SEED_BASE = 1_000_000
EVAL_SEED_BASE = 900_000
#: periodic evaluation uses at most this many episodes (seeds 900,000 .. 999,999)
MAX_EVAL_EPISODES = HELD_OUT_SEED_BASE - EVAL_SEED_BASE
TRAIN_SEED_BASE = 2**40
#: the hand-coded baselines' tuning episodes start here (below training, above evaluation)
TUNING_SEED_BASE = 2**39
#: lanes per training seed (the largest ``n_envs``)
TRAIN_SEED_STRIDE = 2**20
#: training seeds 0 .. MAX_TRAIN_SEED
MAX_TRAIN_SEED = 2**19 - 1
#: the upper half of each training seed's block holds its warm-start demonstrations, so
#: lanes (``n_envs``) stay below it
DEMONSTRATION_OFFSET = TRAIN_SEED_STRIDE // 2


def _integer(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    return int(value)


def training_seed(seed: int, lane: int = 0) -> int:
    """The first-episode seed of training lane ``lane`` of run seed ``seed``."""
    seed = _integer("seed", seed)
    lane = _integer("lane", lane)
    if not 0 <= seed <= MAX_TRAIN_SEED:
        raise ValueError(f"seed must be in 0..{MAX_TRAIN_SEED}, got {seed}")
    if not 0 <= lane < TRAIN_SEED_STRIDE:
        raise ValueError(f"lane must be in 0..{TRAIN_SEED_STRIDE - 1} (n_envs), got {lane}")
    return TRAIN_SEED_BASE + seed * TRAIN_SEED_STRIDE + lane


def demonstration_seed(seed: int, episode: int) -> int:
    """The seed of warm-start demonstration episode ``episode`` of run seed ``seed`` (in
    the run's training block, above every lane's first-episode seed)."""
    episode = _integer("episode", episode)
    if not 0 <= episode < TRAIN_SEED_STRIDE - DEMONSTRATION_OFFSET:
        raise ValueError(
            f"episode must be in 0..{TRAIN_SEED_STRIDE - DEMONSTRATION_OFFSET - 1}, got {episode}"
        )
    return training_seed(seed) + DEMONSTRATION_OFFSET + episode


def check_evaluation_seeds(seed_base: int, episodes: int, what: str = "--seed-base") -> None:
    """Refuse an evaluation seed range that reaches training or model-selection seeds."""
    seed_base = _integer(what, seed_base)
    episodes = _integer("episodes", episodes)
    if episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes}")
    last = seed_base + episodes - 1
    if seed_base < 0:
        raise ValueError(f"{what} must be >= 0, got {seed_base}")
    if last >= TUNING_SEED_BASE:
        raise ValueError(
            f"{what}={seed_base} with {episodes} episodes reaches seed {last}; evaluation seeds "
            f"must stay below {TUNING_SEED_BASE:,} (2^39, where the baselines' tuning seeds "
            "begin; training seeds begin at 2^40)"
        )
    if seed_base < HELD_OUT_SEED_BASE and last >= EVAL_SEED_BASE:
        raise ValueError(
            f"{what}={seed_base} with {episodes} episodes overlaps the periodic-evaluation "
            f"seeds {EVAL_SEED_BASE:,}..{HELD_OUT_SEED_BASE - 1:,} that chose best_model.zip; "
            f"allowed: ranges below {EVAL_SEED_BASE:,} or from {HELD_OUT_SEED_BASE:,}"
        )


def describe() -> str:
    """One line for the command-line tools."""
    return (
        f"training uses seeds >= 2^40, baseline tuning >= 2^39, periodic evaluation "
        f"{EVAL_SEED_BASE:,}..{HELD_OUT_SEED_BASE - 1:,}"
    )
