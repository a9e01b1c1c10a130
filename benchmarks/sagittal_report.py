"""Measurements of the provisional sagittal presets (docs/model_sagittal.md Sec. 9).

    python benchmarks/sagittal_report.py [--seeds 4] [--window 0.5]

1. Linearisation bound: drop tests with an initial pitch, linearised kinematics (RK4)
   against the exact rotation R(theta) (RK4): errors of the first touchdown time, the
   rebound apex and the pitch after 20 ms, per initial pitch.
2. Module asynchrony: low-frequency hop height of each provisional multi-leg preset with
   identical modules against fabrication realisations (5 % per module).
3. Gait maps (frequency x voltage, majority over realisations) of the provisional presets,
   with the window speed and the tumble boundary.
All lengths mm, speeds mm/s, angles deg.
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import numpy as np

from milligym.physics import BatchSimulator, get_robot
from milligym.physics import gait as gaits
from milligym.physics import kernels as K
from milligym.physics.metrics import window_schedule

FREQS = (2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 300.0, 400.0)
VOLTS = (40.0, 80.0, 120.0, 160.0, 200.0)
SHORT = {"stand": "S", "hop": "H", "run": "R", "irregular": "i", "walk": "W", "tumble": "T"}


def linearisation_table() -> None:
    print("1. Linearised vs exact R(theta) kinematics (RK4 both, 2 us steps), drop tests:")
    print("   hexapod_modules, lowest point 0.3 mm above the ground, pitched theta0, legs at")
    print("   rest, no drive; trajectory errors over 20 ms (3-5 impacts), relative to the")
    print("   exact run's pitch excursion and drop height")
    print(
        f"   {'theta0':>7s} {'1st touchdown dt':>17s} {'pitch traj err':>15s} "
        f"{'CoM z traj err':>15s} {'same events':>12s}"
    )
    robot = get_robot("hexapod_modules").replace(tumble_angle_deg=60.0)
    for deg in (0.5, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0, 12.0):
        out = {}
        for integ in ("rk4", "rk4_exact"):
            sim = BatchSimulator([robot], parallel=False, integrator=integ, rk4_step_s=2e-6)
            th = math.radians(deg)
            z = robot.standing_height_m + 0.3e-3 + 0.5 * robot.body_length_m * math.sin(th)
            sim.set_flight_state(0, z_m=z, pitch_rad=th)
            log = np.zeros((4000, K.NLOG))
            rec = np.zeros((1100, K.SG_NREC))
            s = sim.advance(1.0, 0.0, 0.02, events=log, record=rec, record_dt_s=2e-5)[0]
            n = int(s[K.S_EVLOG])
            out[integ] = (log[:n].copy(), rec[: int(s[K.S_REC])].copy(), z)
        (log_l, rec_l, z0), (log_x, rec_x, _) = out["rk4"], out["rk4_exact"]
        m = min(len(rec_l), len(rec_x))
        th_err = np.max(np.abs(rec_l[:m, K.SR_TH] - rec_x[:m, K.SR_TH]))
        th_err /= max(np.max(np.abs(rec_x[:m, K.SR_TH])), 1e-12)
        drop = z0 - np.min(rec_x[:m, K.SR_Z])
        z_err = np.max(np.abs(rec_l[:m, K.SR_Z] - rec_x[:m, K.SR_Z])) / drop
        k = min(len(log_l), len(log_x))
        same = len(log_l) == len(log_x) and np.array_equal(
            log_l[:k, [K.L_KIND, K.L_FOOT_Y]], log_x[:k, [K.L_KIND, K.L_FOOT_Y]]
        )
        dt = abs(log_l[0, K.L_T] - log_x[0, K.L_T]) * 1e6
        print(f"   {deg:6.1f}  {dt:14.2f} us {th_err:15.2e} {z_err:15.2e} {str(same):>12s}")


def run_cells(robots, freqs, volts, window_s):
    """Window statistics of every (robot, f, V) lane from rest (transient discarded)."""
    lanes = [(r, f, v) for r in robots for f in freqs for v in volts]
    sim = BatchSimulator([r for r, _, _ in lanes], parallel=True)
    f = np.array([f for _, f, _ in lanes])
    v = np.array([v for _, _, v in lanes])
    transient, window = window_schedule(f, window_s)
    sim.advance(f, v, transient)
    stats = sim.advance(f, v, window).copy()
    return lanes, stats, window


def asynchrony_table(seeds: int, window_s: float) -> None:
    print("\n2. Module asynchrony: 2 Hz / 160 V hop (CoM peak-to-peak, mm; gait)")
    for name in ("quadruped_modules", "hexapod_modules"):
        nominal = get_robot(name)
        robots = [nominal] + [nominal.with_spread(s) for s in range(seeds)]
        lanes, stats, _ = run_cells(robots, (2.0,), (160.0,), window_s)
        jumps = (stats[:, K.S_COM_MAX] - stats[:, K.S_COM_MIN]) * 1e3
        names = [gaits.gait_name(c) for c in gaits.classify(stats)]
        spread = jumps[1:]
        print(
            f"   {name:18s} identical {jumps[0]:.3f} ({names[0]});  5 % spread: mean "
            f"{spread.mean():.3f}, min {spread.min():.3f}, max {spread.max():.3f} "
            f"({Counter(names[1:]).most_common(1)[0][0]})"
        )


def gait_maps(seeds: int, window_s: float) -> None:
    print(
        "\n3. Gait maps (majority of realisations; S stand, H hop, W walk, R run, "
        "i irregular, T tumble) and mean speed (mm/s)"
    )
    for name in ("biped_modules", "quadruped_modules", "hexapod_modules"):
        nominal = get_robot(name)
        robots = [nominal.with_spread(s) for s in range(seeds)]
        lanes, stats, window = run_cells(robots, FREQS, VOLTS, window_s)
        codes = gaits.classify(stats)
        speed = stats[:, K.S_PROGRESS] / window * 1e3
        n_cell = len(FREQS) * len(VOLTS)
        print(f"   {name}: rows V, columns Hz " + " ".join(f"{f:>5g}" for f in FREQS))
        for iv, v in enumerate(VOLTS):
            cells = []
            for jf, _ in enumerate(FREQS):
                idx = [s * n_cell + jf * len(VOLTS) + iv for s in range(seeds)]
                names = [gaits.gait_name(codes[k]) for k in idx]
                label = Counter(names).most_common(1)[0][0]
                sp = float(np.mean([speed[k] for k in idx]))
                cells.append(f"{SHORT[label]}{sp:4.0f}")
            print(f"   {v:5.0f} V  " + " ".join(f"{c:>5s}" for c in cells))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--window", type=float, default=0.5, help="window length (s)")
    parser.add_argument("--skip-linearisation", action="store_true")
    args = parser.parse_args()
    if not args.skip_linearisation:
        linearisation_table()
    asynchrony_table(args.seeds, args.window)
    gait_maps(args.seeds, args.window)


if __name__ == "__main__":
    main()
