"""Cost of the sagittal (leg-module, pitch) kernel against today's symmetric biped.

CPU (thread time, best of ``--repeats``) per simulated second after a transient, serial,
exact integrator, at 2 / 20 / 200 Hz, printed as ratios measured in one run:

    python benchmarks/bench_sagittal.py [--repeats 5] [--duration 2] [--baseline DIR]

``--baseline DIR`` also times the symmetric ``biped`` with the package found in ``DIR``
(e.g. an exported copy of main) in a subprocess, to confirm that the symmetric kernel's
cost did not change. The lazily built configuration tables are built in the untimed
transient; their count and Python build time are reported separately.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import textwrap
import time

DRIVES = ((2.0, 160.0), (20.0, 160.0), (200.0, 100.0))

TIMER = textwrap.dedent("""
    import json, sys, time
    from milligym.physics import BatchSimulator, get_robot
    from milligym.physics.metrics import transient_s
    name, repeats, dur = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    drives = json.loads(sys.argv[4])
    out = {}
    robot = get_robot(name)
    for f, v in drives:
        sim = BatchSimulator([robot], parallel=False)
        best = float("inf")
        for _ in range(repeats):
            sim.reset()
            sim.advance(f, v, transient_s(f))
            t0 = time.thread_time()
            sim.advance(f, v, dur)
            best = min(best, time.thread_time() - t0)
        out[f"{f:g}"] = best / dur * 1e6
    print(json.dumps(out))
""")


def time_robot(name: str, repeats: int, dur: float, path: str | None = None) -> dict:
    """CPU microseconds per simulated second of preset ``name`` per drive (subprocess)."""
    env_path = [path] if path else []
    code = f"import sys; sys.path[:0] = {env_path!r}\n" + TIMER
    res = subprocess.run(
        [sys.executable, "-c", code, name, str(repeats), str(dur), json.dumps(DRIVES)],
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(res.stdout.strip().splitlines()[-1])


def table_cost() -> tuple[int, float]:
    """Configurations a 1 s hexapod_modules run visits (2/20/200 Hz) and their build time."""
    from milligym.physics import BatchSimulator, get_robot
    from milligym.physics.sagittal_tables import SagittalTables

    built = 0
    seconds = 0.0
    original = SagittalTables.ensure

    def timed(self, r, code):
        nonlocal built, seconds
        before = self.n_built
        t0 = time.perf_counter()
        original(self, r, code)
        seconds += time.perf_counter() - t0
        built += self.n_built - before

    SagittalTables.ensure = timed
    try:
        for f, v in DRIVES:
            sim = BatchSimulator([get_robot("hexapod_modules").with_spread(1)], parallel=False)
            sim.advance(f, v, 1.0)
    finally:
        SagittalTables.ensure = original
    return built, seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="timed simulated s")
    parser.add_argument("--baseline", default=None, help="directory holding another milligym")
    args = parser.parse_args()
    names = ("biped", "biped_modules", "hexapod_modules")
    cost = {name: time_robot(name, args.repeats, args.duration) for name in names}
    print("CPU per simulated second (us), exact integrator, serial, after the transient")
    print(f"{'drive':>14s} " + " ".join(f"{n:>16s}" for n in names) + "   hexapod/biped  bar")
    for f, v in DRIVES:
        key = f"{f:g}"
        row = " ".join(f"{cost[n][key]:16.0f}" for n in names)
        ratio = cost["hexapod_modules"][key] / cost["biped"][key]
        bar = "ok" if ratio <= 3.0 else "OVER 3x"
        print(f"{f:6g} Hz/{v:3g} V {row}   {ratio:12.2f}x  {bar}")
    if args.baseline:
        base = time_robot("biped", args.repeats, args.duration, args.baseline)
        print("symmetric biped: this tree vs baseline (ratio; bar 1.3x)")
        for f, v in DRIVES:
            key = f"{f:g}"
            print(
                f"{f:6g} Hz/{v:3g} V {cost['biped'][key]:10.0f} us vs {base[key]:10.0f} us"
                f"  {cost['biped'][key] / base[key]:.2f}x"
            )
    built, seconds = table_cost()
    print(
        f"configuration tables built in 3 x 1 s of a spread hexapod_modules: {built} "
        f"({seconds * 1e3:.0f} ms of Python, {seconds / max(built, 1) * 1e3:.2f} ms each)"
    )


if __name__ == "__main__":
    main()
