"""``python -m milligym.calibrate`` (or ``python -m milligym.calibration``): fit a robot
family to a dataset and write the fit report."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from milligym.backends import add_backend_arguments, backend_from_args
from milligym.calibration.dataset import Dataset, builtin_dataset, calibration_families
from milligym.calibration.fit import fit
from milligym.calibration.report import write_report


def main(argv: list[str] | None = None) -> int:
    all_families = calibration_families()

    parser = argparse.ArgumentParser(
        prog="python -m milligym.calibrate", description="Fit a robot family to measured points."
    )
    parser.add_argument(
        "--family",
        default="biped",
        choices=sorted(all_families),
        help="parameterised robot family to fit",
    )
    parser.add_argument(
        "--data",
        default=None,
        help="dataset: a shipped name (e.g. paper_biped) or a .json/.csv path "
        "(default: the family's paper dataset)",
    )
    parser.add_argument("--generations", type=int, default=12)
    parser.add_argument("--population", type=int, default=24)
    parser.add_argument("--seeds", type=int, default=6, help="realisations per point")
    parser.add_argument("--window-s", type=float, default=1.0)
    parser.add_argument("--rng", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("calibration"))
    parser.add_argument(
        "--start",
        type=Path,
        default=None,
        help="a previous fit_*.json whose parameters seed the search",
    )
    parser.add_argument(
        "--initial-spread",
        type=float,
        default=0.25,
        help="initial sampling sd in the unit cube of the parameters",
    )
    add_backend_arguments(parser)
    args = parser.parse_args(argv)
    family_fn, params, default_data = all_families[args.family]
    data_name = args.data or default_data
    dataset = (
        Dataset.load(data_name)
        if data_name.endswith((".json", ".csv"))
        else builtin_dataset(data_name)
    )
    start = None
    if args.start is not None:
        try:
            start = json.loads(args.start.read_text())["parameters"]
        except (OSError, KeyError, json.JSONDecodeError) as error:
            parser.error(f"--start {args.start}: not a readable fit file ({error})")
    with backend_from_args(args, parser) as backend:
        result = fit(
            family_fn,
            params,
            dataset,
            generations=args.generations,
            population=args.population,
            seeds=range(args.seeds),
            window_s=args.window_s,
            rng=args.rng,
            family_name=args.family,
            start=start,
            initial_spread=args.initial_spread,
            backend=backend,
        )
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"fit_{args.family}.json").write_text(result.to_json())
    report = write_report(result, family_fn, dataset, args.out)
    print(f"J = {result.objective:.4g}; parameters:")
    for k, v in result.parameters.items():
        print(f"  {k} = {v:.6g}")
    print(f"report: {report}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
