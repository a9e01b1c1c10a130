"""How often each drive gets over a 0.7 mm barrier: ``python benchmarks/barrier_pass.py``.

32 fabrication realisations of the biped run up to a barrier (1 s at the optimal running
excitation), then are driven for 10 s at each excitation; prints a Markdown table
(docs/environment.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from milligym.envs.course import WOOD, Course, Obstacle
from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K

DRIVES = [
    (216.0, 60.0, "optimal run"),
    (200.0, 100.0, "run at 100 V"),
    (216.0, 120.0, "run at 120 V"),
    (11.7, 170.0, "optimal hop"),
    (14.0, 190.0, "fast hop"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--height-mm", type=float, default=0.7)
    parser.add_argument("--seeds", type=int, default=32)
    args = parser.parse_args()
    robot = get_robot("biped")
    face, width = 0.012, 2e-3
    course = Course(
        goal_m=0.05, obstacles=(Obstacle(face, args.height_mm * 1e-3, width),), base_surface=WOOD
    )
    terrain = course.terrain(robot.surface)
    print("| drive | excitation | at the barrier | passed within 1 s | within 10 s | median |")
    print("|---|---|---|---|---|---|")
    for f, v, label in DRIVES:
        sim = BatchSimulator(
            [robot.with_spread(s) for s in range(args.seeds)], terrain, max_segments=16
        )
        sim.advance(216.0, 60.0, 1.0)
        at_wall = sim.x[:, K.X_Y] < face + width
        t_pass = np.full(args.seeds, np.nan)
        for k in range(20):
            sim.advance(f, v, 0.5)
            newly = np.isnan(t_pass) & (sim.x[:, K.X_Y] > face + width + 1e-3)
            t_pass[newly] = (k + 1) * 0.5
        n = int(at_wall.sum())
        within1 = float(np.mean(t_pass[at_wall] <= 1.0)) if n else float("nan")
        within10 = float(np.mean(np.isfinite(t_pass[at_wall]))) if n else float("nan")
        median = np.nanmedian(t_pass[at_wall]) if np.isfinite(t_pass[at_wall]).any() else None
        print(
            f"| {label} | {f:g} Hz / {v:g} V | {n} | {100 * within1:.0f} % | "
            f"{100 * within10:.0f} % | {'-' if median is None else f'{median:.1f} s'} |"
        )


if __name__ == "__main__":
    main()
