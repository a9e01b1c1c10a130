"""``milligym-evaluate`` / ``python evaluate.py``: benchmark policies on held-out seeds.

``--env MilliGait-v1`` (the default): policies ``naive`` (the paper's switcher),
``reactive`` (tuned reactive switcher), ``planner`` (budget rule), ``oracle`` (the
planning oracle, privileged), ``constant:F:V``, ``random`` or the path of a model,
checkpoint or run folder saved by train.py (or rl-zoo3); with the oracle among them the
best fixed drive is searched on the same episodes and every policy gets its normalised
score and the headroom (``scores.json``; ``--no-scores`` skips the search).
``--suite standard``: the v1 standard suite (every robot x tracked / onboard x
randomisation off / on). ``--env MilliGait-v0``: ``naive``, ``run``, ``hop``, ``random``,
``oracle`` (sees obstacles) and its three-course suite.

Writes ``results.csv``, ``results.json``, ``metrics.png`` and ``trajectories.png`` into
``--out`` and prints a table. Every option is checked before the first episode runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

SUITE_COURSES = ("obstacles", "random", "mixed")


def build_parser() -> argparse.ArgumentParser:
    from milligym.backends import add_backend_arguments

    parser = argparse.ArgumentParser(
        prog="python evaluate.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "--policies",
        nargs="+",
        default=None,
        help="policy names or saved model paths (default: v1 naive reactive planner oracle; "
        "v0 naive run hop random oracle)",
    )
    parser.add_argument(
        "--episodes",
        type=int,
        default=None,
        help="episodes per policy (default 100; per suite entry: the suite's)",
    )
    parser.add_argument(
        "--env",
        default="MilliGait-v1",
        choices=["MilliGait-v0", "MilliGait-v1"],
        help="registered MilliGait env id",
    )
    parser.add_argument(
        "--no-scores",
        action="store_true",
        help="v1: skip the best-fixed-drive search (no normalised scores or headroom)",
    )
    parser.add_argument("--course", default=None, help="course name (default: the env's)")
    parser.add_argument("--robot", default=None, help="robot preset (default: the env's)")
    parser.add_argument("--randomize", action="store_true", help="domain randomisation on")
    parser.add_argument(
        "--env-kwargs", nargs="*", default=[], help="more env keyword arguments as key=value"
    )
    parser.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help="time limit in control periods (default: the env's duration in seconds at "
        "the configured control period, e.g. 28 s = 56 x 0.5 s)",
    )
    parser.add_argument(
        "--seed-base",
        type=int,
        default=None,
        help="first held-out seed (default 1,000,000; disjoint from training)",
    )
    parser.add_argument(
        "--suite",
        choices=["standard"],
        default=None,
        help="run the fixed matrix of courses x randomisation instead (then --course and "
        "--randomize are refused)",
    )
    parser.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    parser.add_argument("--overwrite", action="store_true", help="replace results already in --out")
    parser.add_argument("--no-progress", action="store_true")
    add_backend_arguments(parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    from milligym.backends import backend_from_args

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        plan = _plan(args)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    with backend_from_args(args, parser) as backend:
        try:
            return _run(args, plan, backend)
        except ValueError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2


def _plan(args) -> dict:
    """Every option checked before any episode runs (the policies are checked by
    :func:`~milligym.evaluation.evaluate` before its first episode)."""
    from milligym import seeds
    from milligym._cli import check_output_folder, parse_key_values
    from milligym.agents.registry import POLICY_NAMES, V1_POLICY_NAMES
    from milligym.envs.options import split_env_kwargs

    v1 = args.env == "MilliGait-v1"
    if args.policies is None:
        args.policies = list(V1_POLICY_NAMES if v1 else POLICY_NAMES)
    if args.episodes is not None and args.episodes < 1:
        raise ValueError(f"--episodes must be a positive integer, got {args.episodes}")
    if args.no_scores and not v1:
        raise ValueError("--no-scores is a MilliGait-v1 option (v0 has no normalised score)")
    env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
    if args.suite == "standard" and v1:
        pairs = (("--course", args.course), ("--randomize", args.randomize))
        pairs += (("--robot", args.robot), ("--env-kwargs", bool(env_kwargs)))
        pairs += (("--max-episode-steps", args.max_episode_steps is not None),)
        pairs += (("--seed-base", args.seed_base is not None),)
        given = [name for name, on in pairs if on]
        if given:
            raise ValueError(
                f"--suite standard (v1) runs its own robots, courses, randomisation and "
                f"held-out seeds; {', '.join(given)} cannot be combined with it"
            )
    if args.suite == "standard":
        pairs = (("--course", args.course), ("--randomize", args.randomize))
        given = [name for name, on in pairs if on]
        if given:
            raise ValueError(
                f"--suite standard runs its own courses and randomisation; {', '.join(given)} "
                "cannot be combined with it (drop them, or drop --suite)"
            )
    if args.course:
        env_kwargs["course"] = args.course
    if args.robot:
        env_kwargs["robot"] = args.robot
    if args.randomize:
        env_kwargs["randomize"] = True
    env_kwargs, steps = split_env_kwargs(args.env, env_kwargs)
    if args.max_episode_steps is not None:
        if args.max_episode_steps < 1:
            raise ValueError(
                f"--max-episode-steps must be a positive integer, got {args.max_episode_steps}"
            )
        if steps is not None and steps != args.max_episode_steps:
            raise ValueError(
                f"the time limit is given twice (--max-episode-steps {args.max_episode_steps} "
                f"and max_episode_steps={steps} in --env-kwargs)"
            )
        steps = args.max_episode_steps
    seed_base = seeds.HELD_OUT_SEED_BASE if args.seed_base is None else args.seed_base
    if args.episodes is None and not (v1 and args.suite == "standard"):
        args.episodes = 100
    seeds.check_evaluation_seeds(seed_base, max(args.episodes or 1, 1))
    first = "suite.json" if v1 and args.suite == "standard" else "results.json"
    if (args.out / first).exists() and not args.overwrite:
        raise ValueError(f"{args.out / first} exists; choose another --out or pass --overwrite")
    check_output_folder(args.out)
    return {"env_kwargs": env_kwargs, "max_episode_steps": steps, "seed_base": seed_base}


def _run(args, plan: dict, backend) -> int:
    from milligym import seeds
    from milligym.envs.options import episode_steps
    from milligym.evaluation import evaluate, print_table

    env_kwargs, seed_base = plan["env_kwargs"], plan["seed_base"]
    if args.suite == "standard" and args.env == "MilliGait-v1":
        return run_v1_suite(args)
    if args.suite == "standard":
        return run_suite(args, plan, backend)
    limit = episode_steps(args.env, env_kwargs, plan["max_episode_steps"])
    print(
        f"held-out seeds {seed_base:,}..{seed_base + args.episodes - 1:,} ({seeds.describe()}); "
        f"{args.env}, time limit {limit} control periods; env kwargs "
        f"{env_kwargs or '(defaults)'}"
    )
    results = evaluate(
        args.policies,
        env_kwargs=env_kwargs,
        episodes=args.episodes,
        seed_base=seed_base,
        max_episode_steps=plan["max_episode_steps"],
        env_id=args.env,
        out_dir=args.out,
        overwrite=args.overwrite,
        progress=not args.no_progress,
        backend=backend,
    )
    print_table(results, title=f"{args.episodes} held-out episodes per policy")
    print(f"results written to {args.out}/results.csv, results.json, metrics.png, trajectories.png")
    if args.env == "MilliGait-v1" and not args.no_scores:
        write_v1_scores(args, env_kwargs, seed_base, results)
    return 0


def write_v1_scores(args, env_kwargs: dict, seed_base: int, results: dict) -> None:
    """Normalised scores and headroom of a v1 evaluation (needs the oracle's episodes):
    the best fixed drive is searched on the same seeds (``scores.json``)."""
    from milligym._io import atomic_write_json
    from milligym.agents import scores

    if "oracle" not in results:
        print("no normalised scores: they need the oracle among --policies (or --no-scores)")
        return
    seeds = range(seed_base, seed_base + args.episodes)
    print(f"searching the best fixed drive on the same {args.episodes} episodes ...")
    drive, fixed, search = scores.best_fixed_drive(env_kwargs, seeds)
    oracle = np.asarray(results["oracle"].episodes["return"])
    others = {k: r.episodes["return"] for k, r in results.items() if k != "oracle"}
    rows, headroom = scores.score_policies(others, fixed.returns, oracle)
    payload = {
        "best_fixed_drive": {"frequency_hz": drive[0], "voltage_v": drive[1]},
        "best_fixed_return": fixed.mean_return,
        "oracle_return": float(oracle.mean()),
        "normalized_score": rows,
        "headroom": headroom,
        "fixed_search": search,
    }
    atomic_write_json(args.out / "scores.json", payload)
    print(
        f"best fixed drive {drive[0]:.4g} Hz / {drive[1]:.4g} V: return {fixed.mean_return:.1f}"
        f" (chosen on these episodes); oracle {oracle.mean():.1f}"
    )
    for name, sc in rows.items():
        ci = f"[{sc['ci_low']:.2f}, {sc['ci_high']:.2f}]"
        print(f"  normalised score {name:>12s}: {sc['value']:6.2f} {ci}")
    print(
        f"  headroom (best hand-coded: {headroom['best_hand_coded']}): {headroom['value']:.2f} "
        f"[{headroom['ci_low']:.2f}, {headroom['ci_high']:.2f}]; written to {args.out}/scores.json"
    )


def run_v1_suite(args) -> int:
    """The MilliGait-v1 standard suite with ``--policies`` (``suite.json``, ``suite.md``)."""
    from dataclasses import asdict

    from milligym._io import atomic_write_json, atomic_write_text
    from milligym.agents import scores
    from milligym.envs.suites import SuiteEntry, get_suite

    entries = get_suite("standard")
    if args.episodes is not None:
        entries = tuple(
            SuiteEntry(e.name, e.env_kwargs, e.seed_base, args.episodes) for e in entries
        )
    policies = tuple(p for p in args.policies if p != "oracle")
    args.out.mkdir(parents=True, exist_ok=True)
    results = scores.run_suite(
        entries, policies, progress=not args.no_progress, cache=args.out / "references.pkl"
    )
    atomic_write_json(args.out / "suite.json", [asdict(r) for r in results])
    table = scores.suite_markdown(results)
    atomic_write_text(args.out / "suite.md", table)
    print(table)
    print(f"suite written to {args.out}/suite.json and suite.md")
    return 0


def run_suite(args, plan: dict, backend=None) -> int:
    from milligym._io import atomic_write_text
    from milligym.evaluation import evaluate, print_table, summary_table

    rows = []
    for course in SUITE_COURSES:
        for randomize in (False, True):
            kwargs = {**plan["env_kwargs"], "course": course, "randomize": randomize}
            label = f"{course}{' +randomize' if randomize else ''}"
            out = args.out / label.replace(" +", "_")
            results = evaluate(
                args.policies,
                env_kwargs=kwargs,
                episodes=args.episodes,
                seed_base=plan["seed_base"],
                max_episode_steps=plan["max_episode_steps"],
                env_id=args.env,
                out_dir=out,
                overwrite=args.overwrite,
                progress=not args.no_progress,
                backend=backend,
            )
            print_table(results, title=label)
            for row in summary_table(results):
                rows.append({"config": label, **row})
    header = list(rows[0].keys())
    lines = [",".join(header)] + [
        ",".join(f"{r[h]:.6g}" if isinstance(r[h], float) else str(r[h]) for h in header)
        for r in rows
    ]
    atomic_write_text(args.out / "suite_summary.csv", "\n".join(lines) + "\n")
    print(f"suite summary: {args.out / 'suite_summary.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
