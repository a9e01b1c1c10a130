"""``milligym-evaluate`` / ``python evaluate.py``: benchmark policies on held-out seeds.

Policies: ``naive`` (the paper's switcher), ``run``, ``hop`` (fixed optimal gaits),
``random``, ``oracle`` (sees obstacles), or the path of a model, checkpoint or run folder
saved by train.py (or rl-zoo3). Writes ``results.csv``, ``results.json``, ``metrics.png``
and ``trajectories.png`` into ``--out`` and prints a table. Every option is checked before
the first episode runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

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
        default=["naive", "run", "hop", "random", "oracle"],
        help="policy names or saved model paths",
    )
    parser.add_argument("--episodes", type=int, default=100, help="episodes per policy")
    parser.add_argument("--env", default="MilliGait-v0", help="registered MilliGait env id")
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
    from milligym.envs.options import split_env_kwargs

    env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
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
    seeds.check_evaluation_seeds(seed_base, max(args.episodes, 1))
    if (args.out / "results.json").exists() and not args.overwrite:
        raise ValueError(
            f"{args.out / 'results.json'} exists; choose another --out or pass --overwrite"
        )
    check_output_folder(args.out)
    return {"env_kwargs": env_kwargs, "max_episode_steps": steps, "seed_base": seed_base}


def _run(args, plan: dict, backend) -> int:
    from milligym import seeds
    from milligym.envs.options import episode_steps
    from milligym.envs.task import TaskConfig
    from milligym.evaluation import evaluate, print_table

    env_kwargs, seed_base = plan["env_kwargs"], plan["seed_base"]
    if args.suite == "standard":
        return run_suite(args, plan, backend)
    limit = episode_steps(args.env, TaskConfig(**env_kwargs), plan["max_episode_steps"])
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
