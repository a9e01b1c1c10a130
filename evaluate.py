#!/usr/bin/env python
"""Benchmark policies on held-out seeds: ``python evaluate.py --policies naive run hop ...``.

Policies: ``naive`` (the paper's switcher), ``run``, ``hop`` (fixed optimal gaits),
``random``, ``oracle`` (sees obstacles), or the path of a model / run folder saved by
train.py. Writes ``results.csv``, ``results.json``, ``metrics.png`` and
``trajectories.png`` into ``--out`` and prints a table.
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
    parser.add_argument("--course", default=None, help="course name (default: the env's)")
    parser.add_argument("--robot", default=None, help="robot preset (default: the env's)")
    parser.add_argument("--randomize", action="store_true", help="domain randomisation on")
    parser.add_argument(
        "--env-kwargs", nargs="*", default=[], help="more env keyword arguments as key=value"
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
        help="run the fixed matrix of courses x randomisation instead",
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
    with backend_from_args(args, parser) as backend:
        return _run(args, backend)


def _run(args, backend) -> int:
    from milligym._cli import parse_key_values
    from milligym.evaluation import HELD_OUT_SEED_BASE, evaluate, print_table

    try:
        env_kwargs = parse_key_values(args.env_kwargs, "--env-kwargs")
        if args.course:
            env_kwargs["course"] = args.course
        if args.robot:
            env_kwargs["robot"] = args.robot
        if args.randomize:
            env_kwargs["randomize"] = True
        seed_base = HELD_OUT_SEED_BASE if args.seed_base is None else args.seed_base
        if args.suite == "standard":
            return run_suite(args, env_kwargs, seed_base, backend)
        print(
            f"held-out seeds {seed_base}..{seed_base + args.episodes - 1} (training uses "
            f"seeds < 900,000); env kwargs {env_kwargs or '(defaults)'}"
        )
        results = evaluate(
            args.policies,
            env_kwargs=env_kwargs,
            episodes=args.episodes,
            seed_base=seed_base,
            out_dir=args.out,
            overwrite=args.overwrite,
            progress=not args.no_progress,
            backend=backend,
        )
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print_table(results, title=f"{args.episodes} held-out episodes per policy")
    print(f"results written to {args.out}/results.csv, results.json, metrics.png, trajectories.png")
    return 0


def run_suite(args, env_kwargs: dict, seed_base: int, backend=None) -> int:
    from milligym._io import atomic_write_text
    from milligym.evaluation import evaluate, print_table, summary_table

    rows = []
    for course in SUITE_COURSES:
        for randomize in (False, True):
            kwargs = {**env_kwargs, "course": course, "randomize": randomize}
            label = f"{course}{' +randomize' if randomize else ''}"
            out = args.out / label.replace(" +", "_")
            results = evaluate(
                args.policies,
                env_kwargs=kwargs,
                episodes=args.episodes,
                seed_base=seed_base,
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
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "suite_summary.csv", "\n".join(lines) + "\n")
    print(f"suite summary: {args.out / 'suite_summary.csv'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
