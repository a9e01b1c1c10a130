"""Does module asymmetry give the leg-module robots a walking gait? Gait counts per spread.

The calibrated multi-module preset with its ``module_asymmetry_sd`` replaced by each value
of ``--asymmetry`` (the other fitted parameters kept), two fabrication draws per drive, at
16 frequencies (10-400 Hz, geometric) x 5 low voltages (5-60 V), 0.5 s transient and a
1 s window; prints the gait labels' counts, the walking lanes and the nearest misses (feet
up for more than 30 % of the window while airborne for less than 10 %), e.g.::

    python benchmarks/walk_search.py --robot hexapod_modules --asymmetry 0.023 0.1 0.2

The paper's 6-leg robot walks (1-2 legs on the ground at all times, Fig. 13a) between
its hopping and running regions; the calibrated presets have no walking cell.
"""

from __future__ import annotations

import argparse
import collections
import sys

import numpy as np

from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K
from milligym.physics.gait import GAITS, WALK, classify

MULTI_MODULE_PRESETS = ("hexapod_modules", "quadruped_modules")
FREQUENCIES_HZ = tuple(np.geomspace(10.0, 400.0, 16))
VOLTAGES_V = (5.0, 10.0, 20.0, 40.0, 60.0)


def search(robot: str, asymmetry: float) -> dict:
    # the calibrated preset with only its module asymmetry replaced (the field the
    # family's factory sets last; realisations draw the asymmetry from it)
    base = get_robot(robot).replace(module_asymmetry_sd=asymmetry)
    robots, drives = [], []
    for f in FREQUENCIES_HZ:
        for v in VOLTAGES_V:
            for k in (1, 2):
                robots.append(base.with_spread(k))
                drives.append((f, v))
    sim = BatchSimulator(robots, parallel=True)
    freq = np.array([d[0] for d in drives])
    volt = np.array([d[1] for d in drives])
    sim.advance(freq, volt, 0.5, check=False)
    stats = sim.advance(freq, volt, 1.0, check=False)
    ok = sim.status == K.OK
    codes = classify(stats)
    near = [
        (f, v, air, up)
        for (f, v), air, up, good in zip(
            drives, stats[:, K.S_AIRBORNE], stats[:, K.S_FOOTUP_T], ok, strict=True
        )
        if good and up > 0.3 and air < 0.1
    ]
    return {
        "counts": collections.Counter(GAITS[c] for c, good in zip(codes, ok) if good),
        "failed": int(np.sum(~ok)),
        "walk": [
            (f, v, up)
            for (f, v), c, up, good in zip(drives, codes, stats[:, K.S_FOOTUP_T], ok, strict=True)
            if good and c == WALK
        ],
        "near": near,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", choices=MULTI_MODULE_PRESETS, default="hexapod_modules")
    parser.add_argument("--asymmetry", type=float, nargs="+", default=[0.023, 0.1, 0.2])
    args = parser.parse_args(argv)
    bad = [a for a in args.asymmetry if not 0.0 <= a <= 0.3]
    if bad:
        parser.error(f"--asymmetry {bad}: allowed: values in [0, 0.3] (module_asymmetry_sd)")
    for asym in args.asymmetry:
        res = search(args.robot, asym)
        print(
            f"module_asymmetry_sd {asym:g}: {dict(res['counts'])}, {res['failed']} failed; "
            f"{len(res['walk'])} walking"
        )
        for f, v, up in res["walk"]:
            print(f"   walk: {f:.1f} Hz / {v:g} V: a foot up {up:.3f} s of 1 s")
        for f, v, air, up in res["near"]:
            print(
                f"   near: {f:.1f} Hz / {v:g} V: airborne {air:.3f} s, a foot up {up:.3f} s of 1 s"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
