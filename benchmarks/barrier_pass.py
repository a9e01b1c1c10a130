"""How each drive gets over a barrier: ``python benchmarks/barrier_pass.py``.

Without options: v0's table (docs/environment.md, v0 section: 32 biped realisations run
up to a 0.7 mm barrier on wood, then 10 s at each drive). With ``--v1``: the v1 tables
for any robot on its own ground - realisations run up to the barrier at a cheap run,
then up to ``--seconds`` at each drive of a voltage ladder at the robot's running and
hopping frequencies (gait-map optima); the share that passed (foot 0.5 mm past the
barrier), the median time and the median charging energy to pass, e.g.
``python benchmarks/barrier_pass.py --v1 --robot quadruped --heights 0.3,0.6,0.9
--seeds 12``.
"""

from __future__ import annotations

import argparse

import numpy as np

from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.course import WOOD, Course, Obstacle
from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K

V0_DRIVES = [  # (frequency Hz, voltage V, label)
    (216.0, 60.0, "optimal run"),
    (200.0, 100.0, "run at 100 V"),
    (216.0, 120.0, "run at 120 V"),
    (11.7, 170.0, "optimal hop"),
    (14.0, 190.0, "fast hop"),
]


def v1_drives(robot_name: str) -> list[tuple[float, float, str]]:
    best = optimal_excitations(robot_name)
    f_run, f_hop = best["running"][0], best["hopping"][0]
    runs = [(f_run, v, "run") for v in (60.0, 80.0, 100.0, 120.0, 150.0, 200.0)]
    hops = [(f_hop, v, "hop") for v in (100.0, 120.0, 140.0, 160.0, 180.0, 200.0)]
    return runs + hops


def measure(robot_name, height_mm, drives, seeds, seconds, approach):
    """Rows (label, f, V, at the wall, passed share, median time s, median energy mJ)."""
    robot = get_robot(robot_name)
    face, width = 0.012, 2e-3
    course = Course(goal_m=0.05, obstacles=(Obstacle(face, height_mm * 1e-3, width),))
    terrain = course.terrain(robot.surface)
    rows = []
    n_steps = int(round(seconds / 0.1))
    for f, v, label in drives:
        sim = BatchSimulator([robot.with_spread(s) for s in range(seeds)], terrain, max_segments=16)
        sim.advance(*approach, 1.0)
        at_wall = sim.com_position_m()[:, 0] < face + width
        t_pass = np.full(seeds, np.nan)
        e_pass = np.full(seeds, np.nan)
        energy = np.zeros(seeds)
        for k in range(n_steps):
            stats = sim.advance(f, v, 0.1)
            energy += stats[:, K.S_ENERGY]
            y = np.array([sim.foot_position_m(i)[0] for i in range(seeds)])
            newly = np.isnan(t_pass) & (y > face + width + 0.5e-3)
            t_pass[newly] = (k + 1) * 0.1
            e_pass[newly] = energy[newly]
        n = int(at_wall.sum())
        passed = np.isfinite(t_pass[at_wall])
        rows.append(
            (
                label,
                f,
                v,
                n,
                float(passed.mean()) if n else float("nan"),
                float(np.median(t_pass[at_wall][passed])) if passed.any() else None,
                float(np.median(e_pass[at_wall][passed]) * 1e3) if passed.any() else None,
            )
        )
    return rows


def v0_table(height_mm: float, seeds: int) -> None:
    """v0's table (docs/environment.md, v0 section): the CoM 1 mm past the barrier."""
    robot = get_robot("biped")
    face, width = 0.012, 2e-3
    course = Course(
        goal_m=0.05, obstacles=(Obstacle(face, height_mm * 1e-3, width),), base_surface=WOOD
    )
    terrain = course.terrain(robot.surface)
    print("| drive | excitation | at the barrier | passed within 1 s | within 10 s | median |")
    print("|---|---|---|---|---|---|")
    for f, v, label in V0_DRIVES:
        sim = BatchSimulator([robot.with_spread(s) for s in range(seeds)], terrain, max_segments=16)
        sim.advance(216.0, 60.0, 1.0)
        at_wall = sim.com_position_m()[:, 0] < face + width
        t_pass = np.full(seeds, np.nan)
        for k in range(20):
            sim.advance(f, v, 0.5)
            newly = np.isnan(t_pass) & (sim.com_position_m()[:, 0] > face + width + 1e-3)
            t_pass[newly] = (k + 1) * 0.5
        n = int(at_wall.sum())
        within1 = float(np.mean(t_pass[at_wall] <= 1.0)) if n else float("nan")
        within10 = float(np.mean(np.isfinite(t_pass[at_wall]))) if n else float("nan")
        median = np.nanmedian(t_pass[at_wall]) if np.isfinite(t_pass[at_wall]).any() else None
        print(
            f"| {label} | {f:g} Hz / {v:g} V | {n} | {100 * within1:.0f} % | "
            f"{100 * within10:.0f} % | {'-' if median is None else f'{median:.1f} s'} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="biped")
    parser.add_argument("--heights", default="0.7", help="comma-separated barrier heights (mm)")
    parser.add_argument("--seeds", type=int, default=32)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--v1", action="store_true", help="the v1 voltage ladders")
    args = parser.parse_args()
    heights = [float(h) for h in args.heights.split(",")]
    if not args.v1:
        for height in heights:
            v0_table(height, args.seeds)
        return
    best = optimal_excitations(args.robot)
    approach = (best["running"][0], 45.0 if args.robot == "biped" else 30.0)
    for height in heights:
        print(
            f"\n{args.robot}, barrier {height:g} mm, {args.seeds} realisations, {args.seconds:g} s"
        )
        print("| drive | excitation | at the barrier | passed | median time | median energy |")
        print("|---|---|---|---|---|---|")
        rows = measure(
            args.robot, height, v1_drives(args.robot), args.seeds, args.seconds, approach
        )
        for label, f, v, n, share, t, e in rows:
            print(
                f"| {label} | {f:.4g} Hz / {v:g} V | {n} | {100 * share:.0f} % | "
                f"{'-' if t is None else f'{t:.1f} s'} | {'-' if e is None else f'{e:.1f} mJ'} |"
            )


if __name__ == "__main__":
    main()
