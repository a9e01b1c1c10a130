"""Tune the v1 hand-coded baselines on training seeds: ``python -m milligym.agents.tune``.

Cross-entropy search (CEM) over a policy's parameter box with common random numbers:
every candidate plays the same training episodes (seeds ``TUNING_SEED_BASE + k``,
2^39 + k: :mod:`milligym.seeds` keeps every evaluation below 2^39 and training from
2^40), and the objective is the mean return.
The first generation includes the policy's warm starts (for the reactive switcher:
constant runs that never hop, so the tuned switcher starts at the fixed drives). The best
distinct candidates and the warm starts are then replayed on validation seeds (training
seeds ``TUNING_SEED_BASE + 10,000 + k``), and the best there is written into
``milligym/data/tuned_v1.json`` under (policy, robot, sensing, randomisation) with both
scores and the command line; the policies read it (:mod:`milligym.agents.tuned`).

Examples::

    python -m milligym.agents.tune --policy reactive --robot biped --obs-mode tracked
    python -m milligym.agents.tune --all --write      # every policy, robot and task
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass

import numpy as np

from milligym._io import atomic_write_json, locked
from milligym.agents.budget import PLANNER_SPACE, PLANNER_WARM_STARTS, BudgetPlanner
from milligym.agents.play import play
from milligym.agents.reactive import REACTIVE_SPACE, ReactiveSwitcher, reactive_warm_starts
from milligym.agents.tuned import TUNED_PATH, _load, task_key, tuned_parameters
from milligym.envs.robot_tasks import ROBOT_TASKS, V1_ROBOTS
from milligym.envs.task import TaskConfig
from milligym.seeds import TUNING_SEED_BASE

POLICIES = {
    "reactive": (ReactiveSwitcher, REACTIVE_SPACE, reactive_warm_starts),
    "planner": (BudgetPlanner, PLANNER_SPACE, PLANNER_WARM_STARTS),
}
#: the validation seeds (training seeds too, disjoint from the search's)
VALIDATION_OFFSET = 10_000
SENSING = ("tracked", "onboard")


@dataclass(frozen=True)
class TuneResult:
    policy: str
    key: tuple[str, str, str]
    parameters: dict
    score: float
    search_score: float
    evaluations: int
    seconds: float


def encode(space: dict, params: dict) -> np.ndarray:
    """The unit-cube point of ``params``."""
    return np.array([(params[k] - lo) / (hi - lo) for k, (lo, hi) in space.items()])


def decode(space: dict, unit: np.ndarray) -> dict:
    """Parameters from a point of the unit cube (integer ranges are rounded)."""
    out = {}
    for (name, (lo, hi)), u in zip(space.items(), np.clip(unit, 0.0, 1.0)):
        value = lo + float(u) * (hi - lo)
        out[name] = int(round(value)) if isinstance(lo, int) and isinstance(hi, int) else value
    return out


def tune(
    policy: str,
    env_kwargs: dict,
    *,
    episodes: int = 48,
    generations: int = 8,
    population: int = 16,
    elite_fraction: float = 0.25,
    validation_episodes: int = 64,
    finalists: int = 5,
    seed: int = 0,
    progress: bool = True,
) -> TuneResult:
    """CEM over ``policy``'s parameter box on ``episodes`` training seeds, then the
    ``finalists`` best distinct candidates and the policy's warm starts replayed on
    ``validation_episodes`` other training seeds; the best there wins (the search's own
    best is optimistic: it was picked on the seeds it is scored on)."""
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}, got {policy!r}")
    for name, value, low in (
        ("episodes", episodes, 1),
        ("generations", generations, 1),
        ("population", population, 2),
        ("validation_episodes", validation_episodes, 1),
        ("finalists", finalists, 1),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if not 0.0 < elite_fraction <= 1.0:
        raise ValueError(f"elite_fraction must be in (0, 1], got {elite_fraction!r}")
    cls, space, warm = POLICIES[policy]
    config = TaskConfig(**{"version": "v1", **env_kwargs}).resolved()
    warm = list(warm(config) if callable(warm) else warm)  # per-robot warm starts
    # the shipped parameters are a warm start too (missing names: the policy's defaults),
    # so a retune - e.g. after a physics change - can only improve on them in validation
    shipped = tuned_parameters(policy, config)
    if shipped:
        defaults = cls(config).params
        warm.insert(0, {k: shipped.get(k, defaults[k]) for k in space})
    seeds = range(TUNING_SEED_BASE, TUNING_SEED_BASE + episodes)
    rng = np.random.default_rng(seed)
    dim = len(space)
    mean, sd = np.full(dim, 0.5), np.full(dim, 0.3)
    n_elite = max(1, int(round(elite_fraction * population)))
    seen: list[tuple[float, dict]] = []
    started = time.perf_counter()
    for generation in range(generations):
        units = np.clip(rng.normal(mean, sd, (population, dim)), 0.0, 1.0)
        if generation == 0:
            # (warm starts beyond the first generation's room still reach validation)
            starts = [encode(space, w) for w in warm][: population - 1]
            units[0] = 0.5
            units[1 : 1 + len(starts)] = starts
        scores = np.empty(population)
        for k, unit in enumerate(units):
            params = decode(space, unit)
            scores[k] = play(cls(config, **params), env_kwargs, seeds).mean_return
            seen.append((float(scores[k]), params))
        elite = units[np.argsort(scores)[::-1][:n_elite]]
        mean = 0.7 * elite.mean(axis=0) + 0.3 * mean
        sd = np.maximum(0.7 * elite.std(axis=0) + 0.3 * sd, 0.02)
        if progress:
            print(
                f"  generation {generation + 1}/{generations}: best {scores.max():.1f}, "
                f"mean {scores.mean():.1f}, best so far {max(s for s, _ in seen):.1f}",
                flush=True,
            )
    ranked = sorted(seen, key=lambda item: -item[0])
    candidates: list[tuple[float, dict]] = []
    for score, params in ranked:
        if all(params != p for _, p in candidates):
            candidates.append((score, params))
        if len(candidates) == finalists:
            break
    for params in warm:
        exact = decode(space, encode(space, params))
        if all(exact != p for _, p in candidates):
            candidates.append((float("nan"), exact))
    start = TUNING_SEED_BASE + VALIDATION_OFFSET
    validation = range(start, start + validation_episodes)
    best = None
    for search_score, params in candidates:
        value = play(cls(config, **params), env_kwargs, validation).mean_return
        if best is None or value > best[0]:
            best = (value, search_score, params)
    if progress:
        print(f"  validation: best {best[0]:.1f} of {len(candidates)} candidates", flush=True)
    return TuneResult(
        policy=policy,
        key=task_key(config),
        parameters=best[2],
        score=best[0],
        search_score=best[1],
        evaluations=len(seen) + len(candidates),
        seconds=time.perf_counter() - started,
    )


def write(results: list[TuneResult], command: str, path=TUNED_PATH) -> None:
    """Merge ``results`` into the file (under its lock, atomically): read afresh, so the
    entries other tuners wrote meanwhile are kept."""
    with locked(path):
        _load.cache_clear()
        data = json.loads(json.dumps(_load(str(path))))  # a deep copy of the file now
        _merge(data, results, command)
        atomic_write_json(path, data)
    _load.cache_clear()


def _merge(data: dict, results: list[TuneResult], command: str) -> None:
    for res in results:
        robot, sensing, randomization = res.key
        entry = data.setdefault(res.policy, {}).setdefault(robot, {}).setdefault(sensing, {})
        entry[randomization] = {
            "parameters": res.parameters,
            "validation_mean_return": res.score,
            "search_mean_return": res.search_score,
            "evaluations": res.evaluations,
            "command": command,
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m milligym.agents.tune",
        description="Tune the v1 reactive switcher and budget planner on training seeds.",
    )
    parser.add_argument("--policy", choices=tuple(POLICIES), action="append")
    parser.add_argument("--robot", choices=tuple(ROBOT_TASKS), action="append")
    parser.add_argument("--obs-mode", choices=SENSING, action="append")
    parser.add_argument("--randomize", choices=("off", "on"), action="append")
    parser.add_argument("--all", action="store_true", help="every policy, robot and task")
    parser.add_argument("--episodes", type=int, default=48)
    parser.add_argument("--generations", type=int, default=8)
    parser.add_argument("--population", type=int, default=16)
    parser.add_argument("--validation-episodes", type=int, default=64)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--write", action="store_true", help=f"merge into {TUNED_PATH}")
    args = parser.parse_args(argv)
    policies = args.policy or (tuple(POLICIES) if args.all else ("reactive",))
    robots = args.robot or (V1_ROBOTS if args.all else ("biped",))
    modes = args.obs_mode or (SENSING if args.all else ("tracked",))
    randomize = args.randomize or (("off", "on") if args.all else ("off",))
    command = "python -m milligym.agents.tune " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    results = []
    for policy in policies:
        for robot in robots:
            for mode in modes:
                for rand in randomize:
                    kwargs = {"robot": robot, "obs_mode": mode, "randomize": rand == "on"}
                    print(f"{policy} / {robot} / {mode} / randomize {rand}", flush=True)
                    res = tune(
                        policy,
                        kwargs,
                        episodes=args.episodes,
                        generations=args.generations,
                        population=args.population,
                        validation_episodes=args.validation_episodes,
                        seed=args.seed,
                    )
                    print(
                        f"  -> {res.parameters} (validation mean return {res.score:.1f}, "
                        f"{res.evaluations} evaluations, {res.seconds:.0f} s)",
                        flush=True,
                    )
                    results.append(res)
                    if args.write:
                        write([res], command)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
