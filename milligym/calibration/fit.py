"""The optimiser: a cross-entropy method in the unit cube of the (log-)scaled parameters.

Each generation samples a population around the elite mean, evaluates all candidates x
points x seeds as one sweep of the kernel (chunks on ``--backend local`` or ``ray``,
:mod:`milligym.backends`), and refits to the best quarter. Chaotic points are averaged
over ``seeds`` realisations with common random numbers: the same seeds for every
candidate, so that comparisons are not dominated by noise.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from milligym import _checks as check
from milligym._progress import counter_bar
from milligym.calibration.dataset import Dataset
from milligym.calibration.objective import evaluate_points, objective
from milligym.physics.batch import BatchSimulator
from milligym.physics.families import Parameter
from milligym.physics.robot import Robot


@dataclass
class FitResult:
    """Outcome of :func:`fit`."""

    family: str
    dataset: str
    parameters: dict[str, float]
    objective: float
    breakdown: list[dict]
    history: list[float]
    evaluations: int
    seconds: float
    seeds: list[int]

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)


def fit(
    family: Callable[..., Robot],
    parameters: Sequence[Parameter],
    dataset: Dataset,
    *,
    generations: int = 12,
    population: int = 24,
    seeds: Sequence[int] = tuple(range(6)),
    window_s: float = 1.0,
    rng: int = 0,
    progress: bool = True,
    family_name: str = "custom",
    start: dict[str, float] | None = None,
    initial_spread: float = 0.25,
    backend: Any = None,
) -> FitResult:
    """Cross-entropy fit of ``family(**params)`` to ``dataset`` (see module docstring).

    ``start`` overrides the parameters' defaults as the initial mean (e.g. a previous
    fit); ``initial_spread`` is the initial sampling sd in the unit cube. ``backend``:
    where each generation's lanes run (:mod:`milligym.backends`; default local); the fit
    is the same on every backend.
    """
    from milligym.backends import using_backend

    with using_backend(backend) as runner:
        return _fit(
            family,
            parameters,
            dataset,
            generations=generations,
            population=population,
            seeds=seeds,
            window_s=window_s,
            rng=rng,
            progress=progress,
            family_name=family_name,
            start=start,
            initial_spread=initial_spread,
            backend=runner,
        )


def _fit(
    family: Callable[..., Robot],
    parameters: Sequence[Parameter],
    dataset: Dataset,
    *,
    generations: int,
    population: int,
    seeds: Sequence[int],
    window_s: float,
    rng: int,
    progress: bool,
    family_name: str,
    start: dict[str, float] | None,
    initial_spread: float,
    backend: Any,
) -> FitResult:
    generations = check.integer("generations", generations, 1, 10_000)
    population = check.integer("population", population, 4, 100_000)
    gen = np.random.default_rng(rng)
    dim = len(parameters)
    start = start or {}
    unknown = set(start) - {p.name for p in parameters}
    if unknown:
        raise ValueError(
            f"start has unknown parameters {sorted(unknown)}; "
            f"allowed: {[p.name for p in parameters]}"
        )
    mean = np.array([p.to_unit(start.get(p.name, p.default)) for p in parameters])
    sd = np.full(dim, check.in_range("initial_spread", initial_spread, 0.0, 1.0, low_open=True))
    n_elite = max(2, population // 4)
    best_u = mean.copy()
    best_j = math.inf
    best_breakdown: list[dict] = []
    history: list[float] = []
    start = time.perf_counter()
    evaluations = 0
    bar = counter_bar(generations, "calibrating", "gen", progress, plain_every=1)
    for g in range(generations):
        cand = np.clip(mean + sd * gen.standard_normal((population, dim)), 0.0, 1.0)
        cand[0] = best_u  # re-evaluate the incumbent with the same seeds (elitism)
        robots = []
        for u in cand:
            values = {p.name: p.from_unit(x) for p, x in zip(parameters, u)}
            robots.append(_build(family, values))
        valid = [r is not None for r in robots]
        table = evaluate_points(
            [r for r in robots if r is not None], dataset.points, seeds, window_s, backend
        )
        evaluations += sum(valid)
        j_valid, _ = objective(dataset, table)
        j = np.full(population, np.inf)
        j[np.flatnonzero(valid)] = j_valid
        order = np.argsort(j)
        if j[order[0]] < best_j:
            best_j = float(j[order[0]])
            best_u = cand[order[0]].copy()
        elite = cand[order[:n_elite]]
        mean = elite.mean(axis=0)
        sd = np.maximum(0.7 * elite.std(axis=0) + 0.3 * sd * 0.7, 0.01)
        history.append(best_j)
        bar(1, close=g + 1 == generations, note=f"best J = {best_j:.4g}")
    best_values = {p.name: p.from_unit(x) for p, x in zip(parameters, best_u)}
    final_table = evaluate_points([family(**best_values)], dataset.points, seeds, window_s, backend)
    final_j, best_breakdown = objective(dataset, final_table)
    return FitResult(
        family=family_name,
        dataset=dataset.name,
        parameters=best_values,
        objective=float(final_j[0]),
        breakdown=best_breakdown,
        history=history,
        evaluations=evaluations,
        seconds=time.perf_counter() - start,
        seeds=list(seeds),
    )


def _build(family: Callable[..., Robot], values: dict[str, float]) -> Robot | None:
    """The family member, or None if these parameters give an ill-posed robot."""
    try:
        robot = family(**values)
        BatchSimulator([robot], parallel=False)  # contact well-posedness checks
        return robot
    except ValueError:
        return None
