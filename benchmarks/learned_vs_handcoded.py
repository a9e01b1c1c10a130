"""Trained policies against the tuned hand-coded switchers on many held-out v1 episodes.

``python benchmarks/learned_vs_handcoded.py --runs runs/a runs/b runs/c --episodes 500``

Every run folder (``train.py`` output) is played on the held-out seeds ``--seed-base`` ..
(default 1,000,000, the standard suite's) of each entry of its robot - tracked / onboard
sensing x randomisation off / on - beside the tuned ``reactive`` and ``planner``
switchers, all on the same episodes (common random numbers). Runs whose ``config.json``
agree in everything but the seed are training seeds of one configuration: the table
gives each run's mean return and, per configuration, their mean and spread (sd over
seeds); runs of different configurations are never pooled.

Per policy: mean return with its 95 % interval (1.96 sd / sqrt n), the success rate, the
energy per metre (all episodes' charging energy over all their distance, mJ/mm) and the
paired difference to ``reactive`` with its 95 % interval (the same episodes, so the
difference's interval is much narrower than the two returns' intervals); for a trained
policy also the paired difference to the strongest hand-coded policy of the entry (the
one with the highest mean return on these same episodes - picked on the evaluation
episodes, which favours the baseline).

``--best-fixed-seeds K`` (default 64) adds the strongest constant drive: searched over
the whole drive grid and the robot's gait-map drives (``agents.scores.best_fixed_drive``)
on K of the baselines' *tuning* seeds (2^39 ..., never an evaluation seed), then played on
the same held-out episodes as the others (``0`` leaves it out). It does not depend on the
sensing, so it is searched once per robot and randomisation.

``--oracle`` (the default; ``--no-oracle`` leaves it out) plays the planning oracle
(privileged observation: the course ahead and the realised robot) on the same episodes -
the upper bound - and gives each trained policy its normalised score
``(R - R_strongest) / (R_oracle - R_strongest)``, 0 at the strongest hand-coded policy and
1 at the oracle, with a paired bootstrap 95 % interval
(:func:`milligym.agents.scores.normalized_score_ci`). Like the constant drive it does not
depend on the sensing and is played once per robot and randomisation.

``--shifted`` draws the courses from :data:`SHIFTED_COURSES` instead of the robot's own
``RandomCourseSpec``: more, higher barriers, longer rough stretches and patches - courses
no policy was trained or tuned on. Writes ``--out`` (JSON) and prints a Markdown table.

``--cache FILE`` keeps the reference episodes (the hand-coded policies, the constant drive
and its search, the oracle) by task, seeds and policy, so a benchmark of new runs on the
same episodes plays only the runs (:mod:`milligym.agents.reference_cache`: a file made by
other milligym code or data, or on another CPU, is refused with a message).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np

from milligym._io import atomic_write_json
from milligym.agents import make_policy
from milligym.agents.play import play
from milligym.agents.reference_cache import ReferenceCache, options_key
from milligym.agents.scores import mean_ci, normalized_score_ci
from milligym.envs.robot_tasks import ROBOT_TASKS
from milligym.envs.sensing import privileged_kwargs
from milligym.envs.task import TaskConfig
from milligym.validation.checks import mean_sd

#: courses unlike the training distribution (per robot): 2-4 barriers at the upper half of
#: the robot's barrier heights, 1-2 rough stretches and patches of other lengths
SHIFTED_COURSES = {
    "biped": replace(
        ROBOT_TASKS["biped"].course,
        barriers=(2, 4),
        barrier_height_m=(0.6e-3, 1.3e-3),
        rough_stretches=(1, 2),
        rough_length_m=(0.015, 0.03),
        patches=(1, 1),
        patch_length_m=(0.01, 0.03),
    ),
    **{
        robot: replace(
            ROBOT_TASKS[robot].course,
            barriers=(2, 4),
            barrier_height_m=(0.5e-3, 0.9e-3),
            rough_stretches=(1, 2),
            rough_length_m=(0.03, 0.08),
            patches=(1, 2),
            patch_length_m=(0.02, 0.06),
        )
        for robot in ("quadruped", "hexapod")
    },
}
HAND_CODED = ("reactive", "planner")


def run_config(run: Path) -> dict:
    return json.loads((Path(run) / "config.json").read_text())


def run_robot(run: Path) -> str:
    return run_config(run).get("env_kwargs", {}).get("robot", "biped")


def run_sensing(run: Path) -> str:
    """The sensing mode a run was trained with (its observation differs per mode)."""
    return run_config(run).get("env_kwargs", {}).get("obs_mode", "tracked")


#: options of a run's task that change only what it observes, not the episodes (the same
#: seeds give the same robots, courses, noise and dynamics): a run plays with its own
OBSERVATION_OPTIONS = ("history_length",)


def run_observation(run: Path) -> dict:
    """The run's :data:`OBSERVATION_OPTIONS` (a model expects the observation it was
    trained on)."""
    env_kwargs = run_config(run).get("env_kwargs", {})
    return {k: env_kwargs[k] for k in OBSERVATION_OPTIONS if k in env_kwargs}


#: ``config.json`` fields that differ between training seeds of one configuration
SEED_FIELDS = ("seed", "train_seed", "versions")


def run_configuration(run: Path) -> str:
    """The run's training configuration: its ``config.json`` without :data:`SEED_FIELDS`
    (a stable text; runs with the same text are seeds of one configuration)."""
    config = {k: v for k, v in run_config(run).items() if k not in SEED_FIELDS}
    return json.dumps(config, sort_keys=True)


def seed_groups(runs: list[Path]) -> list[list[Path]]:
    """``runs`` split by :func:`run_configuration`, in the order of their first run."""
    groups: dict[str, list[Path]] = {}
    for run in runs:
        groups.setdefault(run_configuration(run), []).append(run)
    return list(groups.values())


def policy_row(episodes, reference) -> dict:
    row = {
        "return": mean_ci(episodes.returns),
        "success": float(episodes.success.mean()),
        "energy_per_mm_mj": float(episodes.energy_mj.sum() / max(episodes.distance_mm.sum(), 1e-9)),
    }
    if reference is not None:
        row["minus_reactive"] = mean_ci(episodes.returns - reference.returns)
    return row


def constant_drive_task(kwargs: dict) -> dict:
    """The options a constant drive's episodes depend on: a constant drive observes
    nothing, so not the sensing."""
    return {k: v for k, v in kwargs.items() if k not in ("obs_mode", "sensor_noise")}


def tuned_constant_drive(dynamics: dict, seeds, tuning_seeds: int) -> tuple[str, object] | None:
    """(label, episodes on ``seeds``) of the best constant drive of the task ``dynamics``
    (:func:`constant_drive_task`) found on ``tuning_seeds`` of the baselines' tuning seeds
    (``None`` for 0)."""
    if tuning_seeds <= 0:
        return None
    from milligym import seeds as seed_ranges
    from milligym.agents.play import play_constant
    from milligym.agents.scores import best_fixed_drive

    tuning = range(seed_ranges.TUNING_SEED_BASE, seed_ranges.TUNING_SEED_BASE + tuning_seeds)
    drive, _, _ = best_fixed_drive(dynamics, tuning)
    episodes = play_constant(np.asarray([drive]), dynamics, seeds)[tuple(map(float, drive))]
    return f"best fixed ({drive[0]:.1f} Hz / {drive[1]:.0f} V)", episodes


def evaluate(
    runs,
    episodes: int,
    seed_base: int,
    modes,
    shifted: bool,
    best_fixed_seeds: int = 0,
    progress=print,
    oracle: bool = False,
    cache: ReferenceCache | None = None,
) -> list:
    """One entry (dict) per robot of ``runs``, sensing of ``modes`` and randomisation.

    ``cache`` keeps the references (hand-coded policies, constant drive, oracle) by what
    determines them; without one they are kept for this call only (the constant drive
    and the oracle do not depend on the sensing, so each is played once per robot and
    randomisation)."""
    cache = ReferenceCache(None) if cache is None else cache
    by_robot: dict[str, list[Path]] = {}
    for run in runs:
        by_robot.setdefault(run_robot(run), []).append(Path(run))
    seeds = range(seed_base, seed_base + episodes)
    out = []
    span = (seeds.start, seeds.stop)
    for robot, robot_runs in by_robot.items():
        for mode in modes:
            for randomize in (False, True):
                kwargs = {"version": "v1", "robot": robot, "obs_mode": mode, "randomize": randomize}
                if shifted:
                    kwargs["random_course_spec"] = SHIFTED_COURSES[robot]
                config = TaskConfig(**kwargs).resolved()
                name = f"{robot}/{mode}/{'randomized' if randomize else 'nominal'}"
                started = time.perf_counter()
                played = {
                    p: cache.get(
                        ("hand-coded", p, options_key(kwargs), span),
                        partial(play, make_policy(p, config), kwargs, seeds),
                    )
                    for p in HAND_CODED
                }
                dynamics = constant_drive_task(kwargs)
                constant = cache.get(
                    ("best-fixed", options_key(dynamics), span, best_fixed_seeds),
                    partial(tuned_constant_drive, dynamics, seeds, best_fixed_seeds),
                )
                if constant is not None:
                    label, fixed_episodes = constant
                    played[label] = fixed_episodes
                if oracle:
                    privileged = privileged_kwargs(kwargs)
                    oracle_episodes = cache.get(
                        ("oracle", options_key(privileged), span),
                        partial(
                            play,
                            make_policy("oracle", TaskConfig(**privileged).resolved()),
                            privileged,
                            seeds,
                        ),
                    )
                # a run plays the sensing it was trained with (other modes observe other
                # quantities)
                mode_runs = [r for r in robot_runs if run_sensing(r) == mode]
                for run in mode_runs:
                    observed = {**kwargs, **run_observation(run)}
                    played[str(run)] = play(
                        make_policy(str(run), TaskConfig(**observed).resolved()), observed, seeds
                    )
                rows = {p: policy_row(e, played["reactive"]) for p, e in played.items()}
                hand_coded = [p for p in played if p not in {str(r) for r in mode_runs}]
                strongest = max(hand_coded, key=lambda p: rows[p]["return"]["mean"])
                for run in mode_runs:
                    rows[str(run)]["minus_strongest"] = mean_ci(
                        played[str(run)].returns - played[strongest].returns
                    )
                if oracle:
                    rows["oracle"] = policy_row(oracle_episodes, played["reactive"])
                    for run in mode_runs:
                        rows[str(run)]["normalized"] = normalized_score_ci(
                            played[str(run)].returns,
                            played[strongest].returns,
                            oracle_episodes.returns,
                        )
                groups = []
                for group in seed_groups(mode_runs):
                    mean, sd, _ = mean_sd([rows[str(r)]["return"]["mean"] for r in group])
                    groups.append(
                        {
                            "runs": [str(r) for r in group],
                            "mean": mean,
                            "sd": sd,
                            "normalized_mean": float(
                                np.mean([rows[str(r)]["normalized"]["value"] for r in group])
                            )
                            if oracle
                            else None,
                        }
                    )
                entry = {
                    "entry": name,
                    "episodes": episodes,
                    "shifted": shifted,
                    "policies": rows,
                    "strongest_hand_coded": strongest,
                    "seed_groups": groups,
                    "seconds": time.perf_counter() - started,
                }
                out.append(entry)
                progress(
                    f"{name}: reactive {rows['reactive']['return']['mean']:.1f}, planner "
                    f"{rows['planner']['return']['mean']:.1f}, learned "
                    + (
                        ", ".join(f"{rows[str(r)]['return']['mean']:.1f}" for r in mode_runs)
                        or "none trained for this sensing"
                    )
                    + f" ({entry['seconds']:.0f} s)"
                )
    return out


def ci_text(stat: dict) -> str:
    """``"+m [+low, +high]"`` of a :func:`mean_ci` result."""
    return f"{stat['mean']:+.1f} [{stat['ci_low']:+.1f}, {stat['ci_high']:+.1f}]"


def legacy_seed_groups(entry: dict) -> list[dict]:
    """The one pooled group of an entry written before ``seed_groups`` (JSON files of
    earlier benchmarks: every run of the entry's sensing as seeds of one configuration)."""
    if entry.get("learned_mean_over_seeds") is None:
        return []
    runs = [p for p, row in entry["policies"].items() if "minus_strongest" in row]
    return [
        {
            "runs": runs,
            "mean": entry["learned_mean_over_seeds"],
            "sd": entry["learned_sd_over_seeds"],
            "normalized_mean": entry.get("normalized_mean_over_seeds"),
        }
    ]


def markdown(entries: list) -> str:
    lines = [
        "| entry | policy | return [95 % CI] | success | mJ/mm | minus reactive [95 % CI] "
        "| minus strongest hand-coded [95 % CI] | normalised [95 % CI] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in entries:
        for name, row in e["policies"].items():
            r = row["return"]
            named = name in (*HAND_CODED, "oracle") or name.startswith("best fixed")
            label = name if named else Path(name).name
            diff = row.get("minus_reactive")
            diff_text = "-" if name == "reactive" else ci_text(diff)
            if "minus_strongest" in row:
                strongest = e["strongest_hand_coded"]
                strongest_text = f"{ci_text(row['minus_strongest'])} (vs {strongest})"
            else:
                strongest_text = "**strongest**" if name == e.get("strongest_hand_coded") else ""
            score = row.get("normalized")
            score_text = (
                f"{score['value']:.2f} [{score['ci_low']:.2f}, {score['ci_high']:.2f}]"
                if score is not None
                else ""
            )
            lines.append(
                f"| {e['entry']} | {label} | {r['mean']:.1f} "
                f"[{r['ci_low']:.1f}, {r['ci_high']:.1f}] | {100 * row['success']:.0f} % "
                f"| {row['energy_per_mm_mj']:.3f} | {diff_text} | {strongest_text} "
                f"| {score_text} |"
            )
        for group in e.get("seed_groups", legacy_seed_groups(e)):
            label = ", ".join(Path(r).name for r in group["runs"])
            normalized = group["normalized_mean"]
            lines.append(
                f"| {e['entry']} | **mean (sd) over seeds: {label}** | "
                f"**{group['mean']:.1f} ({group['sd']:.1f})** "
                "| | | | | " + (f"**{normalized:.2f}** (mean) |" if normalized is not None else "|")
            )
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs="+", required=True, help="train.py run folders")
    parser.add_argument("--episodes", type=int, default=500)
    parser.add_argument("--seed-base", type=int, default=1_000_000)
    parser.add_argument("--modes", nargs="+", default=["tracked", "onboard"])
    parser.add_argument("--shifted", action="store_true", help="courses of SHIFTED_COURSES")
    parser.add_argument(
        "--best-fixed-seeds",
        type=int,
        default=64,
        help="tuning seeds the best constant drive is searched on (0: leave it out)",
    )
    parser.add_argument(
        "--oracle",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="play the planning oracle too and give the normalised scores (default: on)",
    )
    parser.add_argument("--out", type=Path, default=None, help="JSON file to write")
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="keep the reference episodes (hand-coded, constant drive, oracle) in this file "
        "across runs; one made by other code or on another machine is refused",
    )
    args = parser.parse_args(argv)
    from milligym import seeds as seed_ranges

    try:
        seed_ranges.check_evaluation_seeds(args.seed_base, args.episodes)
        for run in args.runs:
            if not (Path(run) / "config.json").is_file():
                raise ValueError(f"--runs {run}: not a train.py run folder (no config.json)")
    except ValueError as error:
        parser.error(str(error))
    if args.best_fixed_seeds < 0:
        parser.error(f"--best-fixed-seeds must be 0 or positive, got {args.best_fixed_seeds}")
    try:
        cache = ReferenceCache(args.cache)
    except ValueError as error:
        parser.error(f"--cache {error}")
    entries = evaluate(
        args.runs,
        args.episodes,
        args.seed_base,
        args.modes,
        args.shifted,
        args.best_fixed_seeds,
        oracle=args.oracle,
        cache=cache,
    )
    text = markdown(entries)
    print(text)
    if args.out is not None:
        atomic_write_json(
            args.out, {"command": "python benchmarks/learned_vs_handcoded.py", "entries": entries}
        )
        args.out.with_suffix(".md").write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
