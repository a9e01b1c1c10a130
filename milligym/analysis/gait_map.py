"""Gait maps (the paper's Fig. 13): ``python -m milligym.analysis.gait_map``.

A grid of constant excitations (frequency x voltage) on flat ground, each cell averaged
over seeded fabrication realisations (the 5 % spread): mean +/- sd speed, jump height,
per-cycle foot clearance (mean and 95th percentile), charging power, cost of transport
eta (paper eq. 21) and the dominant gait label. Within each regime the local maxima of
eta are found (Fig. 13b):

* hopping regime: cells where at least 3 in 4 realisations hop (regular hopping, the
  calibration's threshold) and whose jump is at least half the largest hop in the map
  (so that micro-hops at a few volts, cheap but useless for clearing anything, do not
  count) and whose speed is at least half the fastest such hop's (so that a crawl at a
  hertz or two, as cheap per metre as any quasi-static hop, does not count either);
* running regime: other cells moving forward at least twice as fast as the fastest hop
  (the fast resonant gait; at 200 Hz it is chaotic and classed ``irregular``).

The regime's global eta maximum is its "optimal" excitation, which the paper's naive
switcher and the fixed-gait baselines use.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym._progress import counter_bar
from milligym.backends import add_backend_arguments, backend_from_args
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.metrics import cost_of_transport, window_metrics, window_schedule
from milligym.physics.presets import get_robot, robot_names, sagittal_robot_names
from milligym.physics.robot import Robot
from milligym.physics.sweep import DEFAULT_CHUNK, run_lanes

DATA_DIR = Path(__file__).resolve().parents[1] / "data"
#: the per-cell arrays of a GaitMap (its CSV columns after frequency and voltage)
CELL_FIELDS = (
    "speed_mps",
    "speed_sd_mps",
    "jump_m",
    "clearance_m",
    "clearance_p95_m",
    "power_w",
    "eta",
    "gait",
    "hop_fraction",
)
#: share of realisations that must hop for a cell to count as regular hopping
REGULAR_HOP_FRACTION = 0.75


@dataclass(frozen=True)
class Excitation:
    """A constant drive and what it achieves (SI units)."""

    frequency_hz: float
    voltage_v: float
    eta: float
    speed_mps: float
    jump_m: float
    clearance_m: float
    clearance_p95_m: float
    power_w: float
    gait: str


@dataclass
class GaitMap:
    """Per-cell results; arrays are (n_voltages, n_frequencies)."""

    robot: str
    frequencies_hz: np.ndarray
    voltages_v: np.ndarray
    seeds: list[int]
    speed_mps: np.ndarray
    speed_sd_mps: np.ndarray
    jump_m: np.ndarray
    clearance_m: np.ndarray
    clearance_p95_m: np.ndarray
    power_w: np.ndarray
    eta: np.ndarray
    gait: np.ndarray  # dominant gait code (index into GAITS)
    hop_fraction: np.ndarray
    seconds: float = 0.0
    failed_lanes: int = 0
    #: failed realisations per cell, (n_voltages, n_frequencies); None: none failed
    failed_seeds: np.ndarray | None = None
    #: realisations per cell that tumbled (sagittal robots), same shape; None: none did
    tumbled_seeds: np.ndarray | None = None
    #: every failed lane: its drive, realisation and the simulator's error message
    failures: list[dict[str, Any]] = field(default_factory=list)
    #: compute time of each chunk of lanes where it ran (s; the backend's per-chunk cost)
    chunk_seconds: list[float] = field(default_factory=list)
    local_maxima: dict[str, list[Excitation]] = field(default_factory=dict)

    def cell(self, iv: int, jf: int) -> Excitation:
        return Excitation(
            frequency_hz=float(self.frequencies_hz[jf]),
            voltage_v=float(self.voltages_v[iv]),
            eta=float(self.eta[iv, jf]),
            speed_mps=float(self.speed_mps[iv, jf]),
            jump_m=float(self.jump_m[iv, jf]),
            clearance_m=float(self.clearance_m[iv, jf]),
            clearance_p95_m=float(self.clearance_p95_m[iv, jf]),
            power_w=float(self.power_w[iv, jf]),
            gait=gaits.GAITS[int(self.gait[iv, jf])],
        )

    def regime_masks(self) -> dict[str, np.ndarray]:
        # regular hopping: at least REGULAR_HOP_FRACTION of the realisations hop (a cell
        # where the seeds split evenly between hop and irregular is not a regular hop)
        # a cell with a failed or tumbled realisation is no candidate for either optimum
        usable = np.isfinite(self.speed_mps) & np.isfinite(self.jump_m)
        for lost in (self.failed_seeds, self.tumbled_seeds):
            if lost is not None:
                usable &= lost == 0
        hop = usable & (np.nan_to_num(self.hop_fraction) >= REGULAR_HOP_FRACTION)
        if np.any(hop):
            # a hop worth the name: at least half the map's largest hop (the paper's
            # hopping "to traverse rougher terrain"); excludes micro-hops at a few volts
            hop &= self.jump_m >= 0.5 * float(np.max(np.where(hop, self.jump_m, 0.0)))
        fastest_hop = float(np.max(np.where(hop, self.speed_mps, 0.0), initial=0.0))
        speed = np.where(usable, self.speed_mps, 0.0)
        run = usable & (~hop) & (speed >= 2.0 * fastest_hop) & (speed > 0.0)
        # and a hop that goes somewhere: at least half as fast as the fastest hop. Below
        # the hop resonance every cycle is the same quasi-static hop, so eta is nearly
        # flat in frequency and its maximum would otherwise fall on a crawl (the leg-module
        # biped: 1.2 Hz, 2 mm/s, against 13.5 mm/s at 11.7 Hz); no running cell changes
        hop &= speed >= 0.5 * fastest_hop
        return {"hopping": hop, "running": run}

    def find_local_maxima(self) -> None:
        self.local_maxima = {}
        for name, mask in self.regime_masks().items():
            eta = np.where(mask, self.eta, -np.inf)
            found: list[Excitation] = []
            n_v, n_f = eta.shape
            for iv in range(n_v):
                for jf in range(n_f):
                    if not mask[iv, jf] or not np.isfinite(eta[iv, jf]) or eta[iv, jf] <= 0:
                        continue
                    nb = eta[max(iv - 1, 0) : iv + 2, max(jf - 1, 0) : jf + 2]
                    if eta[iv, jf] >= nb.max():
                        found.append(self.cell(iv, jf))
            self.local_maxima[name] = sorted(found, key=lambda e: -e.eta)

    @property
    def optimal_running(self) -> Excitation | None:
        return (self.local_maxima.get("running") or [None])[0]

    @property
    def optimal_hopping(self) -> Excitation | None:
        return (self.local_maxima.get("hopping") or [None])[0]

    def to_csv(self, path: str | Path) -> None:
        with Path(path).open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["frequency_hz", "voltage_v", *CELL_FIELDS])
            for iv, v in enumerate(self.voltages_v):
                for jf, f in enumerate(self.frequencies_hz):
                    writer.writerow(
                        [f"{f:.6g}", f"{v:.6g}"]
                        + [self._cell_text(name, iv, jf) for name in CELL_FIELDS]
                    )

    def _cell_text(self, name: str, iv: int, jf: int) -> str:
        value = getattr(self, name)[iv, jf]
        if name == "gait":
            return gaits.GAITS[int(value)]
        return f"{value:.3g}" if name == "hop_fraction" else f"{value:.6g}"

    def summary(self) -> dict:
        return {
            "robot": self.robot,
            "grid": {
                "frequencies_hz": self.frequencies_hz.tolist(),
                "voltages_v": self.voltages_v.tolist(),
                "seeds": self.seeds,
            },
            "seconds": self.seconds,
            "failed_lanes": self.failed_lanes,
            "failures": self.failures,
            "optimal_running": asdict(self.optimal_running) if self.optimal_running else None,
            "optimal_hopping": asdict(self.optimal_hopping) if self.optimal_hopping else None,
            "local_maxima": {k: [asdict(e) for e in v] for k, v in self.local_maxima.items()},
        }


def gait_map(
    robot: str | Robot = "biped",
    frequencies_hz=None,
    voltages_v=None,
    *,
    seeds: int = 4,
    window_s: float = 1.0,
    progress: bool = True,
    chunk: int = DEFAULT_CHUNK,
    backend: Any = None,
) -> GaitMap:
    """Sweep constant excitations and classify them (see module docstring).

    ``backend``: where the chunks of lanes run (:mod:`milligym.backends`; default local).
    Lanes whose simulation fails (:class:`SimulationError`) are NaN; their count is
    :attr:`GaitMap.failed_lanes`.
    """
    base = get_robot(robot)
    freqs = np.asarray(
        frequencies_hz if frequencies_hz is not None else np.geomspace(1.0, 400.0, 40), dtype=float
    )
    volts = np.asarray(
        voltages_v if voltages_v is not None else np.linspace(10.0, base.max_voltage_v, 20),
        dtype=float,
    )
    if freqs.ndim != 1 or freqs.size == 0 or np.any(~np.isfinite(freqs)) or np.any(freqs <= 0):
        raise ValueError(
            f"frequencies_hz must be a non-empty 1-D array of positive values, got {freqs!r}"
        )
    if (
        volts.ndim != 1
        or volts.size == 0
        or np.any(~np.isfinite(volts))
        or np.any(volts < 0)
        or np.any(volts > base.max_voltage_v)
    ):
        raise ValueError(
            f"voltages_v must be a non-empty 1-D array in [0, "
            f"{base.max_voltage_v:g}] V, got {volts!r}"
        )
    start = time.perf_counter()
    realisations = [base.with_spread(s) for s in range(seeds)]
    cells = [
        (iv, jf, s) for iv in range(volts.size) for jf in range(freqs.size) for s in range(seeds)
    ]
    f = np.array([freqs[jf] for _, jf, _ in cells])
    v = np.array([volts[iv] for iv, _, _ in cells])
    transient, window = window_schedule(f, window_s)
    bar = counter_bar(len(cells), "gait map", "cell-seed", progress, plain_every=2048)
    sweep = run_lanes(
        [realisations[s] for _, _, s in cells],
        f,
        v,
        transient,
        window,
        backend=backend,
        chunk=chunk,
        progress=bar,
    )
    bar(0, close=True)
    stats = sweep.stats
    n_v, n_f = volts.size, freqs.size
    s = stats.reshape(n_v, n_f, seeds, K.NSTAT)
    measured = window_metrics(s)
    speed, power = measured.speed_mps, measured.power_w
    jump, clearance = measured.jump_m, measured.clearance_m
    failed = sweep.failed.reshape(n_v, n_f, seeds)
    # failed lanes (NaN) count in no mean, share or gait vote (gait code -1); their cells
    # stay out of both regimes (see GaitMap.regime_masks)
    codes = np.where(failed, -1, measured.gait)
    dominant = np.zeros((n_v, n_f), dtype=np.int64)
    for code in range(len(gaits.GAITS)):
        count = np.sum(codes == code, axis=2)
        better = count > np.sum(codes == dominant[..., None], axis=2)
        dominant = np.where(better, code, dominant)
    survivors = np.sum(~failed, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN cells stay NaN
        mean_speed = np.nanmean(speed, axis=2)
        mean_power = np.nanmean(power, axis=2)
        speed_sd = np.nanstd(speed, axis=2)
        mean_jump = np.nanmean(jump, axis=2)
        mean_clearance = np.nanmean(clearance, axis=2)
        clearance_p95 = np.nanpercentile(s[..., K.S_FOOT_MAX], 95, axis=2)
        hop_fraction = np.sum(codes == gaits.HOP, axis=2) / survivors
    result = GaitMap(
        robot=base.name,
        frequencies_hz=freqs,
        voltages_v=volts,
        seeds=list(range(seeds)),
        speed_mps=mean_speed,
        speed_sd_mps=speed_sd,
        jump_m=mean_jump,
        clearance_m=mean_clearance,
        clearance_p95_m=clearance_p95,
        power_w=mean_power,
        eta=cost_of_transport(base.mass_kg, base.gravity_mps2, mean_speed, mean_power),
        gait=dominant,
        hop_fraction=hop_fraction,
        seconds=time.perf_counter() - start,
        failed_lanes=len(sweep.errors),
        failed_seeds=np.sum(failed, axis=2),
        tumbled_seeds=np.sum(codes == gaits.TUMBLE, axis=2),
        failures=[
            {
                "frequency_hz": float(f[lane]),
                "voltage_v": float(v[lane]),
                "seed": cells[lane][2],
                "error": message,
            }
            for lane, message in sorted(sweep.errors.items())
        ],
        chunk_seconds=sweep.chunk_seconds,
    )
    result.find_local_maxima()
    return result


def plot(result: GaitMap, out_dir: Path) -> tuple[Path, Path]:
    """Fig. 13a (gait regions) and Fig. 13b (eta contours with the maxima)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap

    out_dir.mkdir(parents=True, exist_ok=True)
    f, v = result.frequencies_hz, result.voltages_v
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    # stand, hop, run, irregular, walk, tumble (gaits.GAITS order)
    palette = ["#dddddd", "#4c9be8", "#e8834c", "#9b59b6", "#5cb85c", "#333333"]
    n_gaits = len(gaits.GAITS)
    colours = ListedColormap(palette[:n_gaits])
    mesh = ax.pcolormesh(
        f, v, result.gait, cmap=colours, vmin=-0.5, vmax=n_gaits - 0.5, shading="nearest"
    )
    cbar = fig.colorbar(mesh, ticks=range(n_gaits))
    cbar.ax.set_yticklabels(list(gaits.GAITS))
    run_mask = result.regime_masks()["running"]
    ax.contour(f, v, run_mask.astype(float), levels=[0.5], colors="k", linewidths=1.0)
    ax.set_xscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("voltage (V)")
    ax.set_title(f"{result.robot}: gait regions (black line: fast running regime)")
    path_a = out_dir / f"gait_map_{result.robot}_regions.png"
    fig.tight_layout()
    fig.savefig(path_a, dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    eta = np.where(result.eta > 0, result.eta, np.nan)
    cs = ax.contourf(f, v, eta, levels=14, cmap="viridis")
    convention = (
        get_robot(result.robot).energy_convention if result.robot in robot_names() else "robot's"
    )
    fig.colorbar(cs, label=f"eta (eq. 21, {convention} energy)")
    for name, marker in (("hopping", "o"), ("running", "s")):
        for k, e in enumerate(result.local_maxima.get(name, [])):
            ax.plot(
                e.frequency_hz,
                e.voltage_v,
                marker,
                mfc="white" if k else "red",
                mec="k",
                ms=9 if k == 0 else 5,
                label=f"optimal {name}" if k == 0 else None,
            )
    ax.set_xscale("log")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("voltage (V)")
    ax.set_title(f"{result.robot}: cost of transport eta with local maxima")
    ax.legend(loc="upper left", fontsize=8)
    path_b = out_dir / f"gait_map_{result.robot}_eta.png"
    fig.tight_layout()
    fig.savefig(path_b, dpi=120)
    plt.close(fig)
    return path_a, path_b


def load_optimal(robot_name: str) -> dict | None:
    """The shipped gait-map summary of a preset (``data/gaitmap_<robot>.json``), or None."""
    path = DATA_DIR / f"gaitmap_{robot_name}.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())


def optimal_excitations(robot_name: str, robot=None) -> dict[str, tuple[float, float]]:
    """Optimal running and hopping (frequency Hz, voltage V) from the robot's gait map.

    Shipped presets read ``milligym/data/gaitmap_<robot>.json`` (written by
    ``python -m milligym.analysis.gait_map --package-data``); other robots get a coarse
    map computed on the spot (24 x 10 cells x 4 seeds, a few seconds).
    """
    summary = load_optimal(robot_name)
    if summary is None:
        result = gait_map(
            robot or robot_name,
            np.geomspace(1.0, 400.0, 24),
            None if robot is None else np.linspace(10.0, robot.max_voltage_v, 10),
            seeds=4,
            progress=False,
        )
        summary = result.summary()
    out = {}
    for key in ("running", "hopping"):
        best = summary.get(f"optimal_{key}")
        if best is not None:
            out[key] = (float(best["frequency_hz"]), float(best["voltage_v"]))
    if "hopping" not in out:
        raise ValueError(f"robot {robot_name!r} has no hopping regime in its gait map")
    if "running" not in out:
        # no fast resonant gait (e.g. table2): 'running' is the fastest non-hop cell
        out["running"] = (200.0, 100.0)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m milligym.analysis.gait_map",
        description="Sweep a robot's gait map (Fig. 13).",
    )
    parser.add_argument("--robot", default="biped", choices=robot_names() + sagittal_robot_names())
    parser.add_argument("--out", type=Path, default=Path("gait_map"))
    parser.add_argument("--frequencies", type=int, default=40, help="log-spaced 1-400 Hz")
    parser.add_argument("--voltages", type=int, default=20, help="linear 10 V - V_max")
    parser.add_argument("--f-min", type=float, default=1.0)
    parser.add_argument("--f-max", type=float, default=400.0)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--window-s", type=float, default=1.0)
    parser.add_argument(
        "--package-data",
        action="store_true",
        help="also write the summary into milligym/data (for the baselines)",
    )
    add_backend_arguments(parser)
    args = parser.parse_args(argv)
    robot = get_robot(args.robot)
    with backend_from_args(args, parser) as backend:
        result = gait_map(
            robot,
            np.geomspace(args.f_min, args.f_max, args.frequencies),
            np.linspace(10.0, robot.max_voltage_v, args.voltages),
            seeds=args.seeds,
            window_s=args.window_s,
            backend=backend,
        )
    args.out.mkdir(parents=True, exist_ok=True)
    result.to_csv(args.out / f"gait_map_{robot.name}.csv")
    summary = result.summary()
    (args.out / f"gait_map_{robot.name}.json").write_text(json.dumps(summary, indent=2))
    if args.package_data:
        (DATA_DIR / f"gaitmap_{robot.name}.json").write_text(json.dumps(summary, indent=2))
    fig_a, fig_b = plot(result, args.out)
    print(
        f"{robot.name}: {args.voltages} x {args.frequencies} grid x {args.seeds} seeds in "
        f"{result.seconds:.1f} s on the {backend.name} backend"
        + (f"; {result.failed_lanes} lanes failed (NaN)" if result.failed_lanes else "")
    )
    for name in ("running", "hopping"):
        best = result.local_maxima.get(name)
        if best:
            e = best[0]
            print(
                f"optimal {name}: {e.frequency_hz:.3g} Hz, {e.voltage_v:.3g} V: eta {e.eta:.4g}, "
                f"{e.speed_mps * 1e3:.2f} mm/s, jump {e.jump_m * 1e3:.2f} mm, clearance "
                f"{e.clearance_m * 1e3:.2f} mm (p95 {e.clearance_p95_m * 1e3:.2f}), {e.gait}"
            )
    print(f"figures: {fig_a}, {fig_b}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
