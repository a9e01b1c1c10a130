"""``python -m milligym``: simulate one robot at one excitation, print a summary, plot it."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from milligym._cli import check_output_file
from milligym.physics import robot_names, simulate


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m milligym",
        description="Simulate a milli-robot under a square-wave drive and plot its motion.",
    )
    parser.add_argument("--robot", default="table2", choices=robot_names(), help="robot preset")
    parser.add_argument("--frequency-hz", type=float, default=2.0, help="drive frequency (Hz)")
    parser.add_argument("--voltage-v", type=float, default=160.0, help="drive amplitude (V)")
    parser.add_argument("--duration-s", type=float, default=3.0, help="simulated time (s)")
    parser.add_argument(
        "--seed",
        type=int,
        default=None,
        help="draw a fabrication realisation (5 %% spread); default nominal",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("milligym_demo.png"),
        help="where to write the trajectory plot (PNG; '.png' is added to a name without one)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    try:
        out = check_output_file(args.out)
        result = simulate(
            args.robot,
            args.frequency_hz,
            args.voltage_v,
            args.duration_s,
            seed=args.seed,
            record=True,
        )
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    elapsed = time.perf_counter() - start
    print(result.robot.describe())
    print(
        f"drive: {result.frequency_hz:g} Hz, {result.voltage_v:g} V for {result.duration_s:g} s "
        f"(averaged over {result.window_s:g} s after a {result.transient_s:g} s transient)"
    )
    print(f"gait:              {result.gait}")
    print(f"jump height:       {result.jump_height_m * 1e3:.3f} mm (CoM peak-to-peak)")
    print(f"max foot height:   {result.max_foot_height_m * 1e3:.3f} mm")
    print(f"mean speed:        {result.mean_speed_mps * 1e3:.3f} mm/s")
    print(
        f"charging energy:   {result.energy_j * 1e6:.1f} uJ over the run "
        f"({result.power_w * 1e3:.3f} mW)"
    )
    print(
        f"cost of transport: {result.cost_of_transport:.4f} (eq. 21, "
        f"{result.robot.energy_convention} energy)"
    )
    print(f"computed in {elapsed:.2f} s (includes JIT compilation on a cold cache)")
    write_plot(result, out)
    print(f"plot written to {out}")
    return 0


def write_plot(result, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    traj = result.trajectory
    fig, (ax_z, ax_y) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    ax_z.plot(traj["t_s"], traj["z_m"] * 1e3, label="CoM height", lw=1.0)
    ax_z.plot(traj["t_s"], traj["foot_z_m"] * 1e3, label="foot height", lw=0.8, alpha=0.8)
    ax_z.set_ylabel("height (mm)")
    ax_z.legend(loc="upper right")
    ax_z.set_title(
        f"{result.robot.name}: {result.frequency_hz:g} Hz, {result.voltage_v:g} V ({result.gait})"
    )
    ax_y.plot(traj["t_s"], (traj["y_m"] - traj["y_m"][0]) * 1e3, lw=1.0)
    ax_y.set_ylabel("forward position (mm)")
    ax_y.set_xlabel("time (s)")
    for ax in (ax_z, ax_y):
        ax.axvspan(0, result.transient_s, color="0.9", zorder=0)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
