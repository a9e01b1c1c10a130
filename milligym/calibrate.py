"""Fit a robot's free parameters to measured points: ``python -m milligym.calibrate``.

A lab describes its robot by a *family* (a function from named parameters to a
:class:`~milligym.physics.Robot`), the parameters' bounds, and a dataset of measured
points. Each point is a quantity at one constant excitation (frequency, voltage):

=================  =========================================================
quantity           meaning (ensemble mean over seeded 5 % realisations)
=================  =========================================================
``speed_mps``      mean forward CoM speed over the averaging window (m/s)
``jump_m``         CoM peak-to-peak height over the window (m)
``clearance_m``    per-cycle maximum foot height, averaged over cycles (m)
``hop_fraction``   fraction of realisations whose gait is ``hop``
``eta``            cost of transport, paper eq. 21 (dimensionless)
=================  =========================================================

``kind`` is ``"target"`` (relative error counts), ``"upper"`` or ``"lower"`` (a bound:
only a violation counts). Relations compare two points (``lhs / rhs >= min_ratio``),
e.g. "hopping is cheaper per metre than running". The objective is

    J = sum_k w_k ((pred_k - value_k) / scale_k)^2  (+ the same for violated bounds)

with ``scale_k = max(|value_k|, sd_k)``; relations add ``w (1 - ratio / min_ratio)^2``
when violated. Chaotic points are averaged over ``seeds`` realisations (common random
numbers: the same seeds for every candidate, so that comparisons are not dominated by
noise). The optimiser is a cross-entropy method in the unit cube of the (log-)scaled
parameters: each generation samples a population around the elite mean, evaluates all
candidates x points x seeds as one sweep of the kernel (chunks on ``--backend local`` or
``ray``, :mod:`milligym.backends`), and refits to the best quarter.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym import _checks as check
from milligym.backends import add_backend_arguments, backend_from_args
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.families import Parameter
from milligym.physics.metrics import window_metrics, window_schedule
from milligym.physics.robot import Robot
from milligym.physics.sweep import run_lanes

QUANTITIES = ("speed_mps", "jump_m", "clearance_m", "hop_fraction", "eta")
KINDS = ("target", "upper", "lower")
DATA_DIR = Path(__file__).with_name("data")


@dataclass(frozen=True)
class Measurement:
    """One measured (or required) quantity at a constant excitation."""

    quantity: str
    frequency_hz: float
    voltage_v: float
    value: float
    kind: str = "target"
    sd: float = 0.0
    weight: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        check.choice("quantity", self.quantity, QUANTITIES)
        check.choice("kind", self.kind, KINDS)
        check.positive("frequency_hz", self.frequency_hz, "Hz")
        check.non_negative("voltage_v", self.voltage_v, "V")
        check.real_number("value", self.value)
        check.non_negative("sd", self.sd)
        check.non_negative("weight", self.weight)

    @property
    def point(self) -> tuple[float, float]:
        return (float(self.frequency_hz), float(self.voltage_v))


@dataclass(frozen=True)
class Relation:
    """``lhs / rhs >= min_ratio`` between two (quantity, frequency, voltage) points."""

    name: str
    lhs: tuple[str, float, float]
    rhs: tuple[str, float, float]
    min_ratio: float
    weight: float = 1.0
    source: str = ""

    def __post_init__(self) -> None:
        for side in (self.lhs, self.rhs):
            check.choice("quantity", side[0], QUANTITIES)
        check.positive("min_ratio", self.min_ratio)


@dataclass
class Dataset:
    """Measurements and relations for one robot, with provenance."""

    name: str
    measurements: list[Measurement]
    relations: list[Relation] = field(default_factory=list)
    description: str = ""

    @property
    def points(self) -> list[tuple[float, float]]:
        pts: list[tuple[float, float]] = []
        for m in self.measurements:
            if m.point not in pts:
                pts.append(m.point)
        for rel in self.relations:
            for side in (rel.lhs, rel.rhs):
                pt = (float(side[1]), float(side[2]))
                if pt not in pts:
                    pts.append(pt)
        return pts

    @classmethod
    def load(cls, path: str | Path) -> Dataset:
        """Read a dataset from JSON (measurements + relations) or CSV (measurements)."""
        path = Path(path)
        if not path.is_file():
            raise ValueError(f"dataset file {str(path)!r} does not exist")
        try:
            if path.suffix == ".csv":
                with path.open(newline="") as handle:
                    rows = list(csv.DictReader(handle))
                meas = [_measurement_from_row(row) for row in rows]
                return cls(name=path.stem, measurements=meas)
            data = json.loads(path.read_text())
            meas = [_measurement_from_row(row) for row in data["measurements"]]
            rels = [
                Relation(
                    name=r["name"],
                    lhs=tuple(r["lhs"]),
                    rhs=tuple(r["rhs"]),
                    min_ratio=float(r["min_ratio"]),
                    weight=float(r.get("weight", 1.0)),
                    source=r.get("source", ""),
                )
                for r in data.get("relations", [])
            ]
            return cls(
                name=data.get("name", path.stem),
                measurements=meas,
                relations=rels,
                description=data.get("description", ""),
            )
        except (KeyError, TypeError, json.JSONDecodeError) as error:
            raise ValueError(f"dataset file {str(path)!r} is malformed: {error}") from error

    def save(self, path: str | Path) -> None:
        payload = {
            "name": self.name,
            "description": self.description,
            "measurements": [asdict(m) for m in self.measurements],
            "relations": [asdict(r) for r in self.relations],
        }
        Path(path).write_text(json.dumps(payload, indent=2))


def _measurement_from_row(row: dict) -> Measurement:
    def num(key: str, default: float | None = None) -> float:
        value = row.get(key, default)
        if value in (None, ""):
            if default is None:
                raise KeyError(key)
            return default
        return float(value)

    return Measurement(
        quantity=row["quantity"],
        frequency_hz=num("frequency_hz"),
        voltage_v=num("voltage_v"),
        value=num("value"),
        kind=row.get("kind") or "target",
        sd=num("sd", 0.0),
        weight=num("weight", 1.0),
        source=row.get("source", ""),
    )


def builtin_dataset(name: str) -> Dataset:
    """A dataset shipped with milligym (``paper_biped``, ``paper_hexapod``, ...)."""
    path = DATA_DIR / f"{name}.json"
    if not path.is_file():
        available = sorted(p.stem for p in DATA_DIR.glob("*.json"))
        raise ValueError(f"unknown dataset {name!r}; shipped datasets: {', '.join(available)}")
    return Dataset.load(path)


# --------------------------------------------------------------------------- evaluation
def evaluate_points(
    robots: Sequence[Robot],
    points: Sequence[tuple[float, float]],
    seeds: Sequence[int],
    window_s: float = 1.0,
    backend: Any = None,
) -> dict[str, np.ndarray]:
    """Ensemble quantities for every robot x point: arrays of shape (n_robots, n_points).

    Each lane is a seeded realisation; a transient of max(2 periods, 0.2 s) is
    discarded, then ``window_s`` (rounded to whole periods, at least one) is measured.
    A lane whose simulation fails counts as NaN (the candidate is then penalised).
    ``backend``: where the lanes run (:mod:`milligym.backends`; default local).
    """
    lanes: list[Robot] = []
    freq: list[float] = []
    volt: list[float] = []
    for robot in robots:
        realisations = [robot.with_spread(int(s)) for s in seeds]
        for f, v in points:
            for realisation in realisations:
                lanes.append(realisation)
                freq.append(f)
                volt.append(v)
    f_arr = np.array(freq)
    transient, window = window_schedule(f_arr, window_s)
    sweep = run_lanes(lanes, f_arr, np.array(volt), transient, window, backend=backend)
    stats, failed = sweep.stats, sweep.failed
    n_r, n_p, n_s = len(robots), len(points), len(seeds)
    measured = window_metrics(stats.reshape(n_r, n_p, n_s, K.NSTAT), robots)
    hop = (measured.gait == gaits.HOP).astype(float)
    bad = failed.reshape(n_r, n_p, n_s)
    out = {}
    for name, values in (
        ("speed_mps", measured.speed_mps),
        ("jump_m", measured.jump_m),
        ("clearance_m", measured.clearance_m),
        ("hop_fraction", hop),
        ("eta", measured.eta),
    ):
        values = np.where(bad, np.nan, values)
        out[name] = values.mean(axis=2)
        out[name + "_sd"] = values.std(axis=2)
    return out


def objective(dataset: Dataset, table: dict[str, np.ndarray]) -> tuple[np.ndarray, list[dict]]:
    """Objective per robot (row of ``table``) and a per-term breakdown of robot 0."""
    points = dataset.points
    index = {pt: k for k, pt in enumerate(points)}
    n_r = next(iter(table.values())).shape[0]
    total = np.zeros(n_r)
    breakdown: list[dict] = []
    for m in dataset.measurements:
        pred = table[m.quantity][:, index[m.point]]
        scale = max(abs(m.value), m.sd, 1e-12)
        if m.quantity == "hop_fraction":
            scale = 1.0
        err = (pred - m.value) / scale
        if m.kind == "upper":
            err = np.maximum(err, 0.0)
        elif m.kind == "lower":
            err = np.minimum(err, 0.0)
        term = m.weight * err**2
        total += np.where(np.isfinite(term), term, 1e3)
        breakdown.append(
            {
                "what": f"{m.quantity} @ {m.frequency_hz:g} Hz/{m.voltage_v:g} V",
                "kind": m.kind,
                "value": m.value,
                "pred": float(pred[0]),
                "pred_sd": float(table[m.quantity + "_sd"][0, index[m.point]]),
                "term": float(term[0]),
                "source": m.source,
            }
        )
    for rel in dataset.relations:
        lhs = table[rel.lhs[0]][:, index[(float(rel.lhs[1]), float(rel.lhs[2]))]]
        rhs = table[rel.rhs[0]][:, index[(float(rel.rhs[1]), float(rel.rhs[2]))]]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(rhs > 0, lhs / rhs, np.where(lhs > 0, np.inf, 0.0))
        viol = np.maximum(1.0 - ratio / rel.min_ratio, 0.0)
        term = rel.weight * viol**2
        total += np.where(np.isfinite(term), term, 1e3)
        breakdown.append(
            {
                "what": rel.name,
                "kind": f">= {rel.min_ratio:g}",
                "value": rel.min_ratio,
                "pred": float(ratio[0]),
                "pred_sd": 0.0,
                "term": float(term[0]),
                "source": rel.source,
            }
        )
    return total, breakdown


# --------------------------------------------------------------------------- optimiser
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
    bar = _progress(generations, progress, "calibrating")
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
        bar(g + 1, f"best J = {best_j:.4g}")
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


def _progress(total: int, enabled: bool, label: str) -> Callable[[int, str], None]:
    if not enabled:
        return lambda done, note="": None
    try:
        from tqdm import tqdm

        bar = tqdm(total=total, desc=label, unit="gen")

        def update(done: int, note: str = "") -> None:
            bar.n = done
            bar.set_postfix_str(note)
            bar.refresh()
            if done >= total:
                bar.close()

        return update
    except ImportError:

        def update_plain(done: int, note: str = "") -> None:
            print(f"{label}: {done}/{total} {note}", file=sys.stderr, flush=True)

        return update_plain


# --------------------------------------------------------------------------- report
def write_report(
    result: FitResult,
    family: Callable[..., Robot],
    dataset: Dataset,
    out_dir: Path,
    sweep_voltages: Sequence[float] = (160.0, 100.0),
) -> Path:
    """Markdown fit report with a frequency sweep plot against the data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    robot = family(**result.parameters)
    freqs = np.geomspace(1.0, 500.0, 28)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for volts in sweep_voltages:
        pts = [(float(f), float(volts)) for f in freqs]
        table = evaluate_points([robot], pts, result.seeds[:4], window_s=0.6)
        axes[0].errorbar(
            freqs,
            table["speed_mps"][0] * 1e3,
            yerr=table["speed_mps_sd"][0] * 1e3,
            label=f"model {volts:g} V",
            capsize=2,
            lw=1,
        )
        axes[1].plot(freqs, table["jump_m"][0] * 1e3, label=f"model {volts:g} V", lw=1)
    for m in dataset.measurements:
        ax = {"speed_mps": axes[0], "jump_m": axes[1]}.get(m.quantity)
        if ax is None:
            continue
        marker = {"target": "o", "upper": "v", "lower": "^"}[m.kind]
        ax.errorbar(
            [m.frequency_hz],
            [m.value * 1e3],
            yerr=[m.sd * 1e3] if m.sd else None,
            fmt=marker,
            color="k",
            ms=6,
            capsize=3,
        )
    axes[0].set_ylabel("mean speed (mm/s)")
    axes[1].set_ylabel("jump height (mm)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[1].set_xscale("log")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"{result.family} fitted to {result.dataset} (black: data / bounds)")
    fig.tight_layout()
    fig_path = out_dir / f"fit_{result.family}.png"
    fig.savefig(fig_path, dpi=110)
    plt.close(fig)
    lines = [
        f"# Fit report: {result.family} on {result.dataset}",
        "",
        f"Objective J = {result.objective:.4g} after {result.evaluations} candidate robots "
        f"({result.seconds:.0f} s); seeds {result.seeds}.",
        "",
        "| parameter | value |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.6g} |" for k, v in result.parameters.items()]
    lines += [
        "",
        "| quantity | kind | data | model (mean +/- sd) | term |",
        "|---|---|---|---|---|",
    ]
    for row in result.breakdown:
        lines.append(
            f"| {row['what']} | {row['kind']} | {row['value']:.4g} | {row['pred']:.4g} "
            f"+/- {row['pred_sd']:.2g} | {row['term']:.3g} |"
        )
    lines += ["", f"![sweep]({fig_path.name})", ""]
    path = out_dir / f"fit_{result.family}.md"
    path.write_text("\n".join(lines))
    return path


# --------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    from milligym.physics import families

    parser = argparse.ArgumentParser(
        prog="python -m milligym.calibrate", description="Fit a robot family to measured points."
    )
    parser.add_argument(
        "--family",
        default="biped",
        choices=sorted(families.FAMILIES),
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
    family_fn, params, default_data = families.FAMILIES[args.family]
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
