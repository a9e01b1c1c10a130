"""Cost of the sagittal (leg-module, pitch) kernel against today's symmetric biped.

CPU (thread time, best of ``--repeats``) per simulated second after a transient, serial,
exact integrator, at 2 / 20 / 200 Hz, printed as ratios measured in one run:

    python benchmarks/bench_sagittal.py [--repeats 5] [--duration 2] [--baseline DIR [--rounds 2]]

``--baseline DIR`` also times every robot with the package found in ``DIR`` (e.g. a
``git worktree`` of an earlier commit), alternating with this tree for ``--rounds``
rounds and keeping the lowest of each, and prints the speed-ups. The lazily built
configuration tables are built in the untimed transient; their count and Python build
time are reported separately.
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


def lowest(rows: list[dict]) -> dict:
    """Per drive, the lowest of several timing rounds."""
    return {key: min(row[key] for row in rows) for key in rows[0]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=2.0, help="timed simulated s")
    parser.add_argument("--baseline", default=None, help="directory holding another milligym")
    parser.add_argument(
        "--rounds", type=int, default=2, help="with --baseline: alternating rounds (lowest kept)"
    )
    args = parser.parse_args()
    names = ("biped", "biped_modules", "quadruped_modules", "hexapod_modules")
    rounds = max(args.rounds, 1) if args.baseline else 1
    runs: dict[str, list[dict]] = {name: [] for name in names}
    base_runs: dict[str, list[dict]] = {name: [] for name in names}
    for _ in range(rounds):
        for name in names:
            if args.baseline:
                base_runs[name].append(time_robot(name, args.repeats, args.duration, args.baseline))
            runs[name].append(time_robot(name, args.repeats, args.duration))
    cost = {name: lowest(runs[name]) for name in names}
    print("CPU per simulated second (us), exact integrator, serial, after the transient")
    print(f"{'drive':>14s} " + " ".join(f"{n:>17s}" for n in names) + "   hexapod/biped  bar")
    for f, v in DRIVES:
        key = f"{f:g}"
        row = " ".join(f"{cost[n][key]:17.0f}" for n in names)
        ratio = cost["hexapod_modules"][key] / cost["biped"][key]
        bar = "ok" if ratio <= 3.0 else "OVER 3x"
        print(f"{f:6g} Hz/{v:3g} V {row}   {ratio:12.2f}x  {bar}")
    if args.baseline:
        print(f"this tree vs baseline {args.baseline} ({rounds} alternating rounds, lowest kept):")
        for name in names:
            base = lowest(base_runs[name])
            cells = [
                f"{f:g} Hz {base[f'{f:g}']:7.0f} -> {cost[name][f'{f:g}']:7.0f} us "
                f"({base[f'{f:g}'] / cost[name][f'{f:g}']:.2f}x)"
                for f, _ in DRIVES
            ]
            print(f"  {name:17s} " + "   ".join(cells))
    built, seconds = table_cost()
    print(
        f"configuration tables built in 3 x 1 s of a spread hexapod_modules: {built} "
        f"({seconds * 1e3:.0f} ms of Python, {seconds / max(built, 1) * 1e3:.2f} ms each)"
    )


if __name__ == "__main__":
    main()
