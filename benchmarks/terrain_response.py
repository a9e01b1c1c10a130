"""Speed and energy per metre of each drive on each v1 ground: ``python
benchmarks/terrain_response.py --robot biped``.

Fabrication realisations of a robot, at a voltage ladder of its running frequency and of
its hopping frequency (gait-map optima), on its own flat ground, on rough ground of
several roughness levels (height steps every 0.8 mm) and on the patch materials of
``milligym.envs.course.SURFACES``: a 0.5 s warm-up from rest, then a measured window.
Prints Markdown tables of mean speed (mm/s) and charging energy per metre (mJ/mm, which
is J/m) - the measurements behind the v1 course specs (docs/environment.md).
"""

from __future__ import annotations

import argparse

import numpy as np

from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.course import SURFACES, Course, RoughStretch
from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K


def grounds(robot, sds_um):
    out = {"own flat": Course(goal_m=3.0)}
    for sd in sds_um:
        out[f"rough {sd:g} um"] = Course(goal_m=3.0, rough=(RoughStretch(0.0, 3.0, sd * 1e-6),))
    for name, surface in SURFACES.items():
        if name != "wood":
            out[name] = Course(goal_m=3.0, base_surface=surface)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--robot", default="biped")
    parser.add_argument("--seeds", type=int, default=8)
    parser.add_argument("--window-s", type=float, default=4.0)
    parser.add_argument("--rough-um", default="30,60,100")
    args = parser.parse_args()
    robot = get_robot(args.robot)
    best = optimal_excitations(args.robot)
    f_run, f_hop = best["running"][0], best["hopping"][0]
    drives = [(f_run, v) for v in (40.0, 60.0, 80.0, 100.0, 120.0, 150.0, 200.0)]
    drives += [(f_hop, v) for v in (140.0, 170.0, 200.0)]
    sds = [float(s) for s in args.rough_um.split(",")]
    header = "| ground | " + " | ".join(f"{f:.4g} Hz / {v:g} V" for f, v in drives) + " |"
    rule = "|---" * (len(drives) + 1) + "|"
    print(
        f"{args.robot}: speed mm/s and energy mJ/mm, {args.seeds} realisations, "
        f"{args.window_s:g} s windows"
    )
    print(header)
    print(rule)
    for label, course in grounds(robot, sds).items():
        robots, terrains, f, v = [], [], [], []
        for fd, vd in drives:
            for s in range(args.seeds):
                rng = np.random.default_rng(s)
                robots.append(robot.with_spread(rng))
                terrains.append(course.terrain(robot.surface, rng))
                f.append(fd)
                v.append(vd)
        sim = BatchSimulator(robots, terrains, max_segments=max(t.n_segments for t in terrains))
        f, v = np.array(f), np.array(v)
        sim.advance(f, v, 0.5)
        stats = sim.advance(f, v, args.window_s).copy()
        cells = []
        for k in range(len(drives)):
            sl = slice(k * args.seeds, (k + 1) * args.seeds)
            dist = stats[sl, K.S_PROGRESS].sum()
            speed = dist / (args.seeds * args.window_s) * 1e3
            per_mm = stats[sl, K.S_ENERGY].sum() / dist if dist > 0 else float("inf")
            cells.append(f"{speed:.0f} / {per_mm:.2f}")
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
