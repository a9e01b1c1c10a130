"""Normalised scores, headroom and the suite table of ``MilliGait-v1``.

As Atari's human-normalised score, a policy's mean return R is placed between two
references measured on the same episodes:

* ``normalized_score = (R - R_best_fixed) / (R_oracle - R_best_fixed)``: 0 is the best
  constant drive of the whole action grid (searched, :func:`best_fixed_drive`), 1 the
  planning oracle;
* ``headroom = (R_oracle - R_best_hand_coded) / (R_oracle - R_best_fixed)``: the share of
  that range the best hand-coded policy leaves to a learner - the best of the naive
  switcher, the tuned reactive switcher, the budget planner *and the best fixed drive*
  (a constant drive is a hand-coded policy too: where no switcher beats it, headroom is
  1, and the switchers add nothing).

Confidence intervals are paired bootstrap intervals over episodes: every policy plays the
same seeds, so an episode is resampled with all its policies' returns together.
``python -m milligym.agents.scores --suite standard`` measures the whole table.
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym._io import atomic_write_json
from milligym.agents.play import Episodes, play, play_constant
from milligym.agents.reference_cache import ReferenceCache
from milligym.agents.registry import make_policy
from milligym.analysis.gait_map import load_optimal, optimal_excitations
from milligym.envs.actions import grid_values
from milligym.envs.suites import SUITES, SuiteEntry, get_suite
from milligym.envs.task import TaskConfig

#: the hand-coded baselines of the headroom
HAND_CODED = ("naive", "reactive", "planner")
#: the action grid searched for the best fixed drive (the training grid, ppo.json)
FIXED_GRID = (32, 11)
CI_LEVEL = 0.95


def normalized_score(r: float, r_best_fixed: float, r_oracle: float) -> float:
    """``(r - r_best_fixed) / (r_oracle - r_best_fixed)`` (NaN if the references tie)."""
    span = r_oracle - r_best_fixed
    return float((r - r_best_fixed) / span) if span != 0 else float("nan")


def headroom(r_oracle: float, r_best_hand_coded: float, r_best_fixed: float) -> float:
    """``(r_oracle - r_best_hand_coded) / (r_oracle - r_best_fixed)``."""
    span = r_oracle - r_best_fixed
    return float((r_oracle - r_best_hand_coded) / span) if span != 0 else float("nan")


def _as_array(name: str, values) -> np.ndarray:
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a non-empty 1-D array of finite returns")
    return arr


def bootstrap_ci(
    statistic, *samples: np.ndarray, n_boot: int = 2000, seed: int = 0, level: float = CI_LEVEL
) -> tuple[float, float]:
    """Paired percentile bootstrap interval of ``statistic(*means)`` over episodes."""
    n = len(samples[0])
    if any(len(s) != n for s in samples):
        raise ValueError("paired samples need one return per episode each (equal lengths)")
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n, (n_boot, n))
    means = [np.asarray(s)[idx].mean(axis=1) for s in samples]
    values = np.array([statistic(*m) for m in zip(*means)])
    values = values[np.isfinite(values)]
    if values.size == 0:
        return float("nan"), float("nan")
    tail = 100 * (1 - level) / 2
    return float(np.percentile(values, tail)), float(np.percentile(values, 100 - tail))


def normalized_score_ci(returns, fixed_returns, oracle_returns, **kw) -> dict[str, float]:
    """The normalised score of per-episode ``returns`` with its paired bootstrap CI."""
    r = _as_array("returns", returns)
    f = _as_array("fixed_returns", fixed_returns)
    o = _as_array("oracle_returns", oracle_returns)
    low, high = bootstrap_ci(normalized_score, r, f, o, **kw)
    return {"value": normalized_score(r.mean(), f.mean(), o.mean()), "ci_low": low, "ci_high": high}


def headroom_ci(oracle_returns, hand_coded: dict[str, Any], fixed_returns, **kw):
    """Headroom against the best (by mean) of ``hand_coded`` per-episode returns, with
    its paired bootstrap CI (the best baseline is re-chosen in every resample)."""
    o = _as_array("oracle_returns", oracle_returns)
    f = _as_array("fixed_returns", fixed_returns)
    names = list(hand_coded)
    hands = [_as_array(f"hand_coded[{k!r}]", hand_coded[k]) for k in names]

    def stat(o_m, f_m, *h_m):
        return headroom(o_m, max(h_m), f_m)

    low, high = bootstrap_ci(stat, o, f, *hands, **kw)
    best = names[int(np.argmax([h.mean() for h in hands]))]
    value = headroom(o.mean(), hand_coded_mean := max(h.mean() for h in hands), f.mean())
    return {
        "value": value,
        "ci_low": low,
        "ci_high": high,
        "best_hand_coded": best,
        "best_hand_coded_return": hand_coded_mean,
    }


def mean_ci(values) -> dict[str, float]:
    v = _as_array("values", values)
    half = 1.96 * v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else float("nan")
    return {
        "mean": float(v.mean()),
        "ci_low": float(v.mean() - half),
        "ci_high": float(v.mean() + half),
        "n": int(v.size),
    }


def fixed_grid(config: TaskConfig, shape: tuple[int, int] = FIXED_GRID) -> np.ndarray:
    """Every drive of the action grid (log-spaced frequency x linear voltage; 0 V only
    once), ``(k, 2)`` in Hz and V."""
    freqs, volts = grid_values(config, shape)
    drives = [(freqs[0], 0.0)] if volts[0] == 0.0 else []
    drives += [(f, v) for f in freqs for v in volts if v > 0.0]
    return np.array(drives)


def gait_map_drives(config: TaskConfig) -> np.ndarray:
    """The drives a fixed gait would use besides the grid: every local maximum of the
    robot's gait map (both regimes) and voltage ladders (every 10 V) at its optimal
    running and hopping frequencies - the running gait lives in a narrow frequency band
    the log-spaced grid can miss."""
    robot = config.robot
    best = optimal_excitations(robot.name, robot)
    summary = load_optimal(robot.name) or {}
    drives = [tuple(d) for d in best.values()]
    for regime in (summary.get("local_maxima") or {}).values():
        drives += [(e["frequency_hz"], e["voltage_v"]) for e in regime]
    v_lo, v_hi = config.voltage_range_v
    ladder = np.arange(10.0, v_hi + 1e-9, 10.0)
    for f in (best["running"][0], best["hopping"][0]):
        drives += [(f, float(v)) for v in ladder if v >= v_lo]
    return np.unique(np.array(drives, dtype=float), axis=0)


def best_fixed_drive(
    env_kwargs: dict,
    seeds,
    *,
    shape: tuple[int, int] = FIXED_GRID,
    screen_episodes: int = 16,
    finalists: int = 12,
    extra_drives: tuple[tuple[float, float], ...] = (),
) -> tuple[tuple[float, float], Episodes, dict]:
    """The best constant drive on ``seeds`` (by mean return) of the whole action grid,
    the robot's gait-map drives (:func:`gait_map_drives`) and ``extra_drives``.

    Every candidate plays the first ``screen_episodes`` seeds; the ``finalists`` best then
    play all seeds and the best of those wins. Returns (drive, its episodes, a summary of
    the search).
    """
    seeds = list(seeds)
    config = TaskConfig(**{"version": "v1", **env_kwargs}).resolved()
    drives = np.concatenate(
        [
            fixed_grid(config, shape),
            gait_map_drives(config),
            np.asarray(extra_drives, dtype=float).reshape(-1, 2),
        ]
    )
    screen = play_constant(drives, env_kwargs, seeds[:screen_episodes])
    ranked = sorted(screen.items(), key=lambda kv: -kv[1].mean_return)
    top = np.array([d for d, _ in ranked[:finalists]])
    final = play_constant(top, env_kwargs, seeds)
    drive, episodes = max(final.items(), key=lambda kv: kv[1].mean_return)
    summary = {
        "grid": list(shape),
        "drives_screened": int(len(drives)),
        "screen_episodes": min(screen_episodes, len(seeds)),
        "finalists": {f"{d[0]:.4g} Hz / {d[1]:.4g} V": e.mean_return for d, e in final.items()},
    }
    return drive, episodes, summary


@dataclass
class EntryResult:
    """One suite entry: per-policy episodes and the scores."""

    name: str
    env_kwargs: dict
    n: int
    returns: dict[str, list[float]]
    required_speed_mps: list[float]
    success: dict[str, float]
    energy_mj: dict[str, float]
    best_fixed_drive: tuple[float, float]
    scores: dict[str, dict] = field(default_factory=dict)
    headroom: dict = field(default_factory=dict)
    fixed_search: dict = field(default_factory=dict)

    def row(self) -> dict:
        out = {
            "entry": self.name,
            "n": self.n,
            "best_fixed": f"{self.best_fixed_drive[0]:.4g} Hz / {self.best_fixed_drive[1]:.4g} V",
        }
        for name, values in self.returns.items():
            out[f"R_{name}"] = float(np.mean(values))
        out["headroom"] = self.headroom.get("value")
        return out


def references(entry: SuiteEntry, fixed_kwargs: dict | None = None) -> tuple:
    """(oracle episodes, best fixed drive, its episodes, the search summary) of ``entry``
    - the same for every entry with its :attr:`~SuiteEntry.dynamics_key`."""
    seeds = list(entry.seeds)
    oracle_cfg = TaskConfig(**entry.oracle_kwargs).resolved()
    oracle = play(make_policy("oracle", oracle_cfg), entry.oracle_kwargs, seeds)
    drive, fixed, search = best_fixed_drive(
        {k: v for k, v in entry.env_kwargs.items() if k != "sensor_noise"},
        seeds,
        **(fixed_kwargs or {}),
    )
    return oracle, drive, fixed, search


def evaluate_entry(
    entry: SuiteEntry,
    policies: tuple[str, ...] = HAND_CODED,
    *,
    shared: ReferenceCache | None = None,
    fixed_kwargs: dict | None = None,
) -> EntryResult:
    """Every named policy, the best fixed drive and the oracle on one suite entry.

    ``shared`` keeps the oracle's and the fixed drive's episodes for entries with the
    same :attr:`SuiteEntry.dynamics_key` (they do not depend on the sensing): computed
    once per key, and written at once if the cache has a file.
    """
    shared = ReferenceCache(None) if shared is None else shared
    seeds = list(entry.seeds)
    oracle, drive, fixed, search = shared.get(
        entry.dynamics_key, lambda: references(entry, fixed_kwargs)
    )
    config = TaskConfig(**entry.env_kwargs).resolved()
    episodes: dict[str, Episodes] = {}
    for name in policies:
        episodes[name] = play(make_policy(name, config), entry.env_kwargs, seeds)
    episodes["best_fixed"] = fixed
    episodes["oracle"] = oracle
    result = EntryResult(
        name=entry.name,
        env_kwargs=dict(entry.env_kwargs),
        n=len(seeds),
        returns={k: e.returns.tolist() for k, e in episodes.items()},
        required_speed_mps=(oracle.mission_mm / oracle.budget_s * 1e-3).tolist(),
        success={k: float(e.success.mean()) for k, e in episodes.items()},
        energy_mj={k: float(e.energy_mj.mean()) for k, e in episodes.items()},
        best_fixed_drive=drive,
        fixed_search=search,
    )
    result.scores, result.headroom = score_policies(
        {k: episodes[k].returns for k in policies}, fixed.returns, oracle.returns
    )
    return result


def score_policies(returns: dict[str, Any], fixed_returns, oracle_returns) -> tuple[dict, dict]:
    """(normalised score with CI per policy of ``returns``, headroom with CI) on paired
    episodes. The headroom's best hand-coded policy is the best of the ``HAND_CODED``
    policies among ``returns`` and the best fixed drive: a constant drive is hand-coded
    too, so headroom never exceeds 1."""
    scores = {
        name: normalized_score_ci(values, fixed_returns, oracle_returns)
        for name, values in returns.items()
    }
    hands = {k: v for k, v in returns.items() if k in HAND_CODED}
    hands["best_fixed"] = fixed_returns
    return scores, headroom_ci(oracle_returns, hands, fixed_returns)


def run_suite(
    entries,
    policies=HAND_CODED,
    progress: bool = True,
    cache: Path | ReferenceCache | None = None,
    **kw,
) -> list[EntryResult]:
    """:func:`evaluate_entry` for every entry, sharing the references between entries
    with equal dynamics; ``cache`` keeps them in a file across runs (a
    :class:`~milligym.agents.reference_cache.ReferenceCache`: one made by other code or
    on another machine raises ``ValueError``)."""
    store = cache if isinstance(cache, ReferenceCache) else ReferenceCache(cache)
    results = []
    for entry in entries:
        started = time.perf_counter()
        res = evaluate_entry(entry, policies, shared=store, **kw)
        results.append(res)
        if progress:
            row = res.row()
            text = ", ".join(
                f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                for k, v in row.items()
                if k != "entry"
            )
            print(f"{entry.name}: {text} ({time.perf_counter() - started:.0f} s)", flush=True)
    return results


def _cell(result: EntryResult, name: str) -> str:
    return f"{np.mean(result.returns[name]):.1f} ({100 * result.success[name]:.0f} %)"


def suite_markdown(results: list[EntryResult]) -> str:
    """The suite table (Markdown): per entry, every policy's mean return with its success
    rate, the best fixed drive, the oracle, the headroom with its 95 % CI and each
    policy's normalised score."""
    if not results:
        raise ValueError("no suite results to tabulate")
    policies = [k for k in results[0].returns if k not in ("best_fixed", "oracle")]
    head = ["entry", *policies, "best fixed", "oracle", "best hand-coded", "headroom [95 % CI]"]
    head += [f"score {k}" for k in policies]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in results:
        h = r.headroom
        f_hz, v_v = r.best_fixed_drive
        drive = f"{_cell(r, 'best_fixed')} @ {f_hz:.4g} Hz/{v_v:.4g} V"
        row = [r.name, *(_cell(r, k) for k in policies), drive, _cell(r, "oracle")]
        row += [h["best_hand_coded"], f"{h['value']:.2f} [{h['ci_low']:.2f}, {h['ci_high']:.2f}]"]
        row += [f"{r.scores[k]['value']:.2f}" for k in policies]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m milligym.agents.scores",
        description="Measure a v1 suite: baselines, best fixed drive, oracle, scores.",
    )
    parser.add_argument("--suite", action="append", choices=tuple(SUITES), help="default: standard")
    parser.add_argument("--episodes", type=int, default=None, help="override episodes per entry")
    parser.add_argument("--robot", action="append", help="only these robots")
    parser.add_argument("--out", type=Path, default=None, help="write the results as JSON")
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="keep the oracle / best-fixed episodes in this file across runs",
    )
    parser.add_argument(
        "--references-only", action="store_true", help="measure only oracle and best fixed"
    )
    args = parser.parse_args(argv)
    entries = tuple(e for name in (args.suite or ["standard"]) for e in get_suite(name))
    if args.robot:
        entries = tuple(e for e in entries if e.env_kwargs["robot"] in args.robot)
    if args.episodes is not None:
        entries = tuple(
            SuiteEntry(e.name, e.env_kwargs, e.seed_base, args.episodes) for e in entries
        )
    try:
        cache = ReferenceCache(args.cache)
    except ValueError as error:
        parser.error(f"--cache {error}")
    results = run_suite(entries, () if args.references_only else HAND_CODED, cache=cache)
    if args.out is not None:
        atomic_write_json(args.out, [asdict(r) for r in results])
    if not args.references_only:
        print(suite_markdown(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
