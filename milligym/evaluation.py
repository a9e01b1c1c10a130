"""Judge policies on the same held-out episodes: :func:`evaluate` (and ``evaluate.py``).

Every policy plays one episode per seed ``seed_base + k`` (k < episodes) on the native
vector env, so all policies face the same robots (fabrication realisations), courses and
noise. The default seed base (1,000,000) is disjoint from training's seeds by construction
(:mod:`milligym.seeds`: training lanes start at 2^40, periodic evaluation uses 900,000 +
k); a seed range reaching either is refused.
Metrics per episode: success (goal reached before the time limit), time to goal (s),
distance (mm), charging energy (mJ), energy per metre (J/m), cost of transport eta
(paper eq. 21 over the episode), return. Summaries give the mean with a 95 % confidence
interval (normal approximation; Wilson interval for the success rate).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym import seeds
from milligym._io import atomic_write_json, atomic_write_text
from milligym._progress import counter_bar
from milligym.physics.metrics import cost_of_transport

HELD_OUT_SEED_BASE = seeds.HELD_OUT_SEED_BASE
METRICS = (
    "success",
    "time_to_goal_s",
    "distance_mm",
    "energy_mj",
    "energy_per_m_j",
    "eta",
    "return",
)
METRIC_LABELS = {
    "success": "success rate",
    "time_to_goal_s": "time to goal (s)",
    "distance_mm": "distance (mm)",
    "energy_mj": "energy (mJ)",
    "energy_per_m_j": "energy per metre (J/m)",
    "eta": "eta (eq. 21)",
    "return": "episode return",
}


@dataclass
class PolicyResult:
    """Per-episode metrics of one policy and one trajectory for plots."""

    name: str
    episodes: dict[str, list[float]]
    trajectory: dict[str, list] = field(default_factory=dict)

    def summary(self) -> dict[str, dict[str, float]]:
        out = {}
        for metric in METRICS:
            values = np.asarray(self.episodes[metric], dtype=float)
            if metric == "success":
                out[metric] = _wilson(values)
                continue
            finite = values[np.isfinite(values)]
            n = finite.size
            mean = float(finite.mean()) if n else float("nan")
            half = float(1.96 * finite.std(ddof=1) / math.sqrt(n)) if n > 1 else float("nan")
            out[metric] = {"mean": mean, "ci_low": mean - half, "ci_high": mean + half, "n": n}
        return out


def _wilson(successes: np.ndarray) -> dict[str, float]:
    n = successes.size
    if n == 0:
        return {"mean": float("nan"), "ci_low": float("nan"), "ci_high": float("nan"), "n": 0}
    p = float(successes.mean())
    z = 1.96
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return {"mean": p, "ci_low": centre - half, "ci_high": centre + half, "n": n}


@dataclass(frozen=True)
class EpisodeChunk:
    """Episodes ``seed_base + start`` .. ``seed_base + start + n - 1`` of one policy.

    ``policy`` is a Policy object, or a name / model path that :func:`milligym.agents.make_policy`
    builds where the chunk runs (so a Ray worker loads a saved model itself instead of
    receiving a pickled network). ``trajectory_lane`` is the lane (0..n-1) whose
    trajectory is recorded, or -1.
    """

    policy: Any
    env_kwargs: dict
    seed_base: int
    start: int
    n: int
    max_episode_steps: int
    trajectory_lane: int = -1


def play_chunk(chunk: EpisodeChunk) -> tuple[dict[str, list], dict[str, list]]:
    """Play one chunk on a native vector env: (per-episode metrics, trajectory or {})."""
    from milligym.envs.vector import MilliGaitVectorEnv

    n = chunk.n
    venv = MilliGaitVectorEnv(
        num_envs=n,
        max_episode_steps=chunk.max_episode_steps,
        **{"on_simulation_error": "truncate", **chunk.env_kwargs},
    )
    policy = chunk.policy
    task = venv.task
    if isinstance(policy, str | Path):
        from milligym.agents.registry import make_policy

        policy = make_policy(str(policy), task.config)
    seeds = [chunk.seed_base + chunk.start + k for k in range(n)]
    obs, info = venv.reset(seed=seeds)
    policy.reset(seed=chunk.seed_base + chunk.start, n_envs=n)
    done = np.zeros(n, dtype=bool)
    ret = np.zeros(n)
    length = np.zeros(n, dtype=np.int64)
    result = {k: np.full(n, np.nan) for k in METRICS}
    failed = np.zeros(n, dtype=bool)
    lane_t = chunk.trajectory_lane
    record = 0 <= lane_t < n
    trajectory: dict[str, list] = {}
    if record:
        trajectory = {
            "t_s": [0.0],
            "distance_mm": [0.0],
            "gait": [],
            "frequency_hz": [],
            "voltage_v": [],
            "obstacles_mm": [
                [
                    o.position_m * 1e3,
                    o.height_m * 1e3,
                    None if o.width_m is None else o.width_m * 1e3,
                ]
                for o in task.courses[lane_t].obstacles
            ],
            "goal_mm": task.courses[lane_t].goal_m * 1e3,
        }
    period = task.config.control_period_s
    while not done.all():
        actions = policy.act(obs, info)
        obs, rewards, term, trunc, info = venv.step(actions)
        live = ~done
        ret[live] += rewards[live]
        length[live] += 1
        ended = live & (term | trunc)
        if record and live[lane_t]:
            trajectory["t_s"].append(float(length[lane_t] * period))
            trajectory["distance_mm"].append(float(info["distance_m"][lane_t] * 1e3))
            trajectory["gait"].append(str(info["gait"][lane_t]))
            trajectory["frequency_hz"].append(float(info["frequency_hz"][lane_t]))
            trajectory["voltage_v"].append(float(info["voltage_v"][lane_t]))
        for lane in np.flatnonzero(ended):
            dist = float(info["distance_m"][lane])
            energy = float(info["episode_energy_j"][lane])
            robot = task.lane_robots[lane]
            # arrival (v1: within the budget), not merely a terminated episode
            success = bool(info["is_success"][lane])
            result["success"][lane] = float(success)
            result["time_to_goal_s"][lane] = length[lane] * period if success else np.nan
            result["distance_mm"][lane] = dist * 1e3
            result["energy_mj"][lane] = energy * 1e3
            result["energy_per_m_j"][lane] = energy / dist if dist > 1e-4 else np.nan
            # eq. 21 over the episode: the episode's duration cancels between v and P
            result["eta"][lane] = (
                cost_of_transport(robot.mass_kg, robot.gravity_mps2, dist, energy)
                if energy > 0
                else np.nan
            )
            result["return"][lane] = ret[lane]
            failed[lane] = bool(info["simulation_failed"][lane])
        done |= ended
    venv.close()
    episodes = {metric: result[metric].tolist() for metric in METRICS}
    episodes["simulation_failed"] = failed.tolist()
    return episodes, trajectory


def run_policy(
    policy: Any,
    env_kwargs: dict,
    episodes: int,
    seed_base: int,
    max_episode_steps: int,
    chunk: int = 64,
    progress=None,
    trajectory_seed_index: int = 0,
    backend: Any = None,
    name: str | None = None,
) -> PolicyResult:
    """Play ``episodes`` episodes (seeds ``seed_base + k``) with ``policy``.

    Episodes run in chunks of ``chunk`` lanes of the native vector env on ``backend``
    (:mod:`milligym.backends`; default local); the result does not depend on the backend.
    """
    from milligym.backends import using_backend

    payloads = [
        EpisodeChunk(
            policy=policy,
            env_kwargs=env_kwargs,
            seed_base=seed_base,
            start=start,
            n=min(chunk, episodes - start),
            max_episode_steps=max_episode_steps,
            trajectory_lane=trajectory_seed_index - start,
        )
        for start in range(0, episodes, chunk)
    ]
    with using_backend(backend) as runner:
        parts = runner.map(play_chunk, payloads, [p.n for p in payloads], progress)
    out: dict[str, list] = {m: [] for m in (*METRICS, "simulation_failed")}
    trajectory: dict[str, list] = {}
    for part, part_trajectory in parts:
        for key, values in part.items():
            out[key].extend(values)
        trajectory = trajectory or part_trajectory
    if name is None:
        name = getattr(policy, "name", str(policy) if isinstance(policy, str) else "policy")
    return PolicyResult(name=name, episodes=out, trajectory=trajectory)


def evaluate(
    policies: list[Any],
    *,
    env_kwargs: dict | None = None,
    episodes: int = 100,
    seed_base: int = HELD_OUT_SEED_BASE,
    max_episode_steps: int | None = None,
    env_id: str = "MilliGait-v1",
    out_dir: str | Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
    backend: Any = None,
) -> dict[str, PolicyResult]:
    """Evaluate policies (names, model paths or Policy objects) on the same seeds.

    Names are resolved by :func:`milligym.agents.make_policy` (the oracle automatically gets the
    privileged observation). Returns the per-policy results; with ``out_dir`` also writes
    ``results.csv``, ``results.json`` and the figures (refusing to overwrite earlier
    results unless ``overwrite``). Bad names, unreadable models or invalid kwargs raise
    ``ValueError`` before any episode runs (as do a seed range that reaches training
    seeds and an output folder that cannot be written). ``max_episode_steps`` (or the same
    key in ``env_kwargs``) is the time limit in control periods; by default it is the
    registered duration of ``env_id`` at the configured control period (v0: 28 s, i.e.
    56 periods of 0.5 s, 112 of 0.25 s). ``backend``: where the chunks of episodes run
    (:mod:`milligym.backends`; default local; identical results on every backend).
    """
    from milligym._cli import check_output_folder
    from milligym.agents.registry import make_policy, needs_privileged
    from milligym.backends import using_backend
    from milligym.envs.options import episode_steps, split_env_kwargs
    from milligym.envs.task import TaskConfig
    from milligym.registration import registered_kwargs

    if not isinstance(episodes, int) or isinstance(episodes, bool) or episodes < 1:
        raise ValueError(f"episodes must be a positive integer, got {episodes!r}")
    seeds.check_evaluation_seeds(seed_base, episodes, "seed_base")
    env_kwargs, steps_in_kwargs = split_env_kwargs(env_id, dict(env_kwargs or {}))
    # the episodes run on vector envs built from these kwargs: the id's own (v1's
    # version tag) must be among them
    env_kwargs = {**registered_kwargs(env_id), **env_kwargs}
    if max_episode_steps is not None and steps_in_kwargs is not None:
        if max_episode_steps != steps_in_kwargs:
            raise ValueError(
                f"max_episode_steps given twice ({max_episode_steps} and "
                f"{steps_in_kwargs} in env_kwargs)"
            )
    explicit = max_episode_steps if max_episode_steps is not None else steps_in_kwargs
    if explicit is not None and (
        isinstance(explicit, bool) or not isinstance(explicit, int) or explicit < 1
    ):
        raise ValueError(f"max_episode_steps must be a positive integer, got {explicit!r}")
    max_episode_steps = episode_steps(env_id, env_kwargs, explicit)
    out_path = Path(out_dir) if out_dir is not None else None
    if out_path is not None:
        if (out_path / "results.json").exists() and not overwrite:
            raise ValueError(
                f"{out_path / 'results.json'} exists; choose another --out or pass "
                "--overwrite to replace it"
            )
        check_output_folder(out_path, "out_dir")
    # build everything first: errors before any episode runs
    prepared = []
    for item in policies:
        kwargs = dict(env_kwargs)
        if isinstance(item, Path):
            item = str(item)
        if isinstance(item, str) and needs_privileged(item):
            kwargs["obs_mode"] = "privileged"
        config = TaskConfig(**kwargs).resolved()
        policy = make_policy(item, config) if isinstance(item, str) else item
        prepared.append((item, policy, kwargs))
    with using_backend(backend) as runner:
        bar = counter_bar(len(prepared) * episodes, "episodes", "ep", progress)
        results: dict[str, PolicyResult] = {}
        t0 = time.perf_counter()
        for item, policy, kwargs in prepared:
            # a named or saved policy travels to a Ray worker as its name / path
            shipped = item if runner.name != "local" and isinstance(item, str) else policy
            res = run_policy(
                shipped,
                kwargs,
                episodes,
                seed_base,
                max_episode_steps,
                progress=bar,
                backend=runner,
                name=getattr(policy, "name", "policy"),
            )
            name = res.name
            while name in results:
                name += "'"
            res.name = name
            results[name] = res
    bar(0, close=True)
    seconds = time.perf_counter() - t0
    if out_path is not None:
        write_results(
            results,
            out_path,
            {
                "env_kwargs": {k: repr(v) for k, v in env_kwargs.items()},
                "episodes": episodes,
                "seed_base": seed_base,
                "seeds": f"{seed_base}..{seed_base + episodes - 1}",
                "max_episode_steps": max_episode_steps,
                "env_id": env_id,
                "seconds": seconds,
            },
        )
    return results


def summary_table(results: dict[str, PolicyResult]) -> list[dict[str, Any]]:
    rows = []
    for name, res in results.items():
        row: dict[str, Any] = {"policy": name}
        for metric, stats in res.summary().items():
            row[metric] = stats["mean"]
            row[metric + "_ci_low"] = stats["ci_low"]
            row[metric + "_ci_high"] = stats["ci_high"]
        rows.append(row)
    return rows


def write_results(results: dict[str, PolicyResult], out_dir: Path, meta: dict) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summary_table(results)
    header = list(rows[0].keys())
    lines = [",".join(header)]
    for row in rows:
        lines.append(",".join(_fmt(row[h]) for h in header))
    atomic_write_text(out_dir / "results.csv", "\n".join(lines) + "\n")
    payload = {
        "meta": meta,
        "summary": rows,
        "episodes": {n: asdict(r) for n, r in results.items()},
    }
    atomic_write_json(out_dir / "results.json", payload)
    plot_results(results, out_dir)


def _fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    text = str(value)
    return f'"{text}"' if "," in text else text


def plot_results(results: dict[str, PolicyResult], out_dir: Path) -> list[Path]:
    """Bar chart per metric with 95 % CIs, and one trajectory per policy (cf. Fig. 14)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(results)
    summaries = [results[n].summary() for n in names]
    fig, axes = plt.subplots(2, 4, figsize=(15, 6.5))
    for ax, metric in zip(axes.ravel(), METRICS):
        means = [s[metric]["mean"] for s in summaries]
        err = [
            [s[metric]["mean"] - s[metric]["ci_low"] for s in summaries],
            [s[metric]["ci_high"] - s[metric]["mean"] for s in summaries],
        ]
        ax.bar(
            range(len(names)),
            np.nan_to_num(means),
            yerr=np.nan_to_num(err),
            capsize=4,
            color="#4c78a8",
        )
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels([n[:14] for n in names], rotation=30, ha="right", fontsize=8)
        ax.set_title(METRIC_LABELS[metric], fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes.ravel()[-1].axis("off")
    fig.tight_layout()
    bars = out_dir / "metrics.png"
    fig.savefig(bars, dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(
        len(names), 1, figsize=(9, 1.9 * len(names) + 0.6), sharex=True, squeeze=False
    )
    colours = {"hop": "#4c9be8", "run": "#e8834c", "irregular": "#e8834c", "stand": "#cccccc"}
    for ax, name in zip(axes[:, 0], names):
        traj = results[name].trajectory
        if not traj:
            continue
        t = np.asarray(traj["t_s"])
        for k in range(len(traj["gait"])):
            hop_drive = traj["frequency_hz"][k] < 50.0
            ax.axvspan(
                t[k], t[k + 1], color=colours["hop" if hop_drive else "run"], alpha=0.25, lw=0
            )
        ax.plot(t, traj["distance_mm"], color="k", lw=1.4)
        for pos, height, _width in traj["obstacles_mm"]:
            ax.axhline(pos, color="#7a4f2a", ls="--", lw=1)
            ax.text(t[-1], pos, f" {height:.2f} mm", va="bottom", ha="right", fontsize=7)
        ax.axhline(traj["goal_mm"], color="#2ca02c", lw=1.2)
        ax.set_ylabel("mm")
        ax.set_title(
            f"{name}: position (shading: blue = hopping drive, orange = running)", fontsize=9
        )
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    traj_path = out_dir / "trajectories.png"
    fig.savefig(traj_path, dpi=110)
    plt.close(fig)
    return [bars, traj_path]


def print_table(results: dict[str, PolicyResult], title: str = "") -> None:
    """A terminal table (rich if installed)."""
    cols = ("success", "time_to_goal_s", "distance_mm", "energy_mj", "energy_per_m_j", "return")
    try:
        from rich.console import Console
        from rich.table import Table

        table = Table(title=title or None)
        table.add_column("policy")
        for c in cols:
            table.add_column(METRIC_LABELS[c], justify="right")
        for name, res in results.items():
            s = res.summary()
            table.add_row(name, *[_cell(s[c], c) for c in cols])
        Console().print(table)
    except ImportError:
        print(title)
        for name, res in results.items():
            s = res.summary()
            print(name, " | ".join(f"{c}: {_cell(s[c], c)}" for c in cols))


def _cell(stats: dict, metric: str) -> str:
    mean, lo, hi = stats["mean"], stats["ci_low"], stats["ci_high"]
    if not np.isfinite(mean):
        return "-"
    if metric == "success":
        return f"{mean:.2f} [{lo:.2f}, {hi:.2f}]"
    digits = 3 if abs(mean) < 10 else 1
    return f"{mean:.{digits}f} ± {(hi - lo) / 2:.{digits}f}"


def load_results(path: str | Path) -> dict:
    return json.loads(Path(path).read_text())
