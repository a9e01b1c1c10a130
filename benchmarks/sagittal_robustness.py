"""Do the leg-module robots run through long constant drives? Failed lanes per preset.

Every sagittal preset (or ``--robots``) at 10 frequencies x 4 voltages, the nominal robot
and ``--realisations - 1`` fabrication draws, for ``--duration`` simulated seconds in
calls of ``--chunk-s``; prints the lanes that failed (event cap, consistency) with their
drive, realisation and time, e.g.::

    python benchmarks/sagittal_robustness.py --duration 30 --realisations 8

The gait maps and the calibration use 1-2 s windows; a contact chatter that needs
seconds to appear shows here.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from milligym._progress import counter_bar
from milligym.physics import BatchSimulator, get_robot
from milligym.physics import kernels as K
from milligym.physics.presets import sagittal_robot_names

FREQUENCIES_HZ = (2.0, 5.0, 11.7, 20.0, 35.0, 60.0, 120.0, 216.0, 300.0, 400.0)
VOLTAGES_V = (40.0, 100.0, 160.0, 200.0)


def run_robot(name: str, duration_s: float, realisations: int, chunk_s: float, bar) -> dict:
    """Failed lanes of preset ``name``: a list of (f, V, realisation, t_s, message)."""
    base = get_robot(name)
    robots, drives = [], []
    for f in FREQUENCIES_HZ:
        for v in VOLTAGES_V:
            for k in range(realisations):
                robots.append(base if k == 0 else base.with_spread(k))
                drives.append((f, v, k))
    sim = BatchSimulator(robots, parallel=True)
    freq = np.array([d[0] for d in drives])
    volt = np.array([d[1] for d in drives])
    failed: dict[int, tuple] = {}
    t0 = time.perf_counter()
    done = 0.0
    while done < duration_s - 1e-12:
        step = min(chunk_s, duration_s - done)
        # a failed lane goes on from where it stopped; only its first failure is listed
        sim.advance(freq, volt, step, check=False)
        for lane in np.flatnonzero(sim.status != K.OK):
            if lane not in failed:
                f, v, k = drives[lane]
                failed[int(lane)] = (f, v, k, float(sim.x[lane, K.XS_T]), sim.error_message(lane))
        sim.status[:] = K.OK
        done += step
        bar(1)
    return {
        "lanes": len(robots),
        "failed": list(failed.values()),
        "wall_s": time.perf_counter() - t0,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=list(sagittal_robot_names()))
    parser.add_argument("--duration", type=float, default=30.0, help="simulated s per lane")
    parser.add_argument("--realisations", type=int, default=8, help="per drive (1 = nominal)")
    parser.add_argument("--chunk-s", type=float, default=5.0, help="simulated s per call")
    args = parser.parse_args(argv)
    for name, value, low in (("--duration", args.duration, 0.0), ("--chunk-s", args.chunk_s, 0.0)):
        if not value > low:
            parser.error(f"{name}={value!r}: allowed: a number of seconds > 0")
    if args.realisations < 1:
        parser.error(f"--realisations={args.realisations}: allowed: an integer >= 1")
    unknown = [r for r in args.robots if r not in sagittal_robot_names()]
    if unknown:
        parser.error(f"--robots {unknown}: allowed: {', '.join(sagittal_robot_names())}")
    chunks = int(np.ceil(args.duration / args.chunk_s - 1e-9))
    bar = counter_bar(chunks * len(args.robots), "robustness", "chunk", plain_every=1)
    results = {
        name: run_robot(name, args.duration, args.realisations, args.chunk_s, bar)
        for name in args.robots
    }
    bar(0, close=True)
    total_failed = 0
    for name, res in results.items():
        n_failed = len(res["failed"])
        total_failed += n_failed
        print(
            f"{name}: {n_failed} of {res['lanes']} lanes failed within {args.duration:g} s "
            f"({len(FREQUENCIES_HZ)} x {len(VOLTAGES_V)} drives x {args.realisations} "
            f"realisations, {res['wall_s']:.0f} s wall)"
        )
        for f, v, k, t, message in res["failed"]:
            print(f"   {f:g} Hz / {v:g} V, realisation {k}, t = {t:.3f} s: {message}")
    return 1 if total_failed else 0


if __name__ == "__main__":
    sys.exit(main())
