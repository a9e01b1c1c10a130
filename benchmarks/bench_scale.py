"""Ray vs local on one machine: ``python benchmarks/bench_scale.py [--cells 10000]``.

A gait-map sweep of ``--cells`` (frequency, voltage) cells x ``--seeds`` realisations of the
``biped`` runs once on the local backend (numba's threads over all cores) and once on a local
Ray cluster with the same cores (one serial chunk per task), in one process and one run:

* throughput (lanes/s) of each and the Ray overhead, ``1 - ray / local`` (target < 20 %
  at >= 10,000 cells), with the cluster's start-up and worker warm-up timed apart;
* the identical-results check (every array of the two maps bit-equal);
* from the per-chunk compute times measured inside the Ray workers, the expected wall
  time of a 1,000,000-cell sweep on 100 cores (chunks / cores x mean chunk time, plus the
  measured per-chunk scheduling overhead).

Writes nothing; prints a table (and ``--json`` for the numbers).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time

import numpy as np

from milligym.analysis.gait_map import CELL_FIELDS as FIELDS
from milligym.analysis.gait_map import gait_map
from milligym.backends import LocalBackend, RayBackend
from milligym.physics.sweep import DEFAULT_CHUNK


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", type=int, default=10_000, help="frequency x voltage cells")
    parser.add_argument("--seeds", type=int, default=2, help="realisations per cell")
    parser.add_argument("--chunk", type=int, default=DEFAULT_CHUNK, help="lanes per chunk")
    parser.add_argument("--window-s", type=float, default=1.0)
    parser.add_argument("--cpus", type=int, default=os.cpu_count(), help="Ray cluster cores")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args(argv)
    side = int(round(math.sqrt(args.cells)))
    freqs, volts = np.geomspace(1.0, 400.0, side), np.linspace(10.0, 200.0, side)
    cells = side * side
    lanes = cells * args.seeds
    sweep = {"seeds": args.seeds, "window_s": args.window_s, "chunk": args.chunk, "progress": False}

    gait_map("biped", freqs[:3], volts[:2], seeds=1, progress=False)  # JIT cache load
    t0 = time.perf_counter()
    local = gait_map("biped", freqs, volts, backend=LocalBackend(), **sweep)
    local_s = time.perf_counter() - t0

    t0 = time.perf_counter()
    ray_backend = RayBackend(num_cpus=args.cpus)
    start_s = time.perf_counter() - t0
    with ray_backend:
        t0 = time.perf_counter()
        # one small chunk per worker: worker processes start and load the numba cache
        gait_map(
            "biped",
            freqs[:2],
            volts[: 2 * args.cpus],
            seeds=1,
            chunk=2,
            backend=ray_backend,
            progress=False,
        )
        warm_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        remote = gait_map("biped", freqs, volts, backend=ray_backend, **sweep)
        ray_s = time.perf_counter() - t0
    identical = all(
        np.array_equal(getattr(local, name), getattr(remote, name), equal_nan=True)
        for name in FIELDS
    )
    chunk_s = np.array(remote.chunk_seconds)
    n_chunks = chunk_s.size
    # scheduling overhead per chunk: wall x cores beyond the chunks' own compute
    overhead_per_chunk = max(0.0, (ray_s * args.cpus - chunk_s.sum()) / n_chunks)
    big_cells, big_cores = 1_000_000, 100
    big_chunks = math.ceil(big_cells * args.seeds / args.chunk)
    expected_s = math.ceil(big_chunks / big_cores) * (chunk_s.mean() + overhead_per_chunk)
    numbers = {
        "cells": cells,
        "seeds": args.seeds,
        "lanes": lanes,
        "chunk_lanes": args.chunk,
        "chunks": n_chunks,
        "cores": args.cpus,
        "local_s": round(local_s, 2),
        "local_lanes_per_s": round(lanes / local_s, 1),
        "ray_start_s": round(start_s, 2),
        "ray_warmup_s": round(warm_s, 2),
        "ray_s": round(ray_s, 2),
        "ray_lanes_per_s": round(lanes / ray_s, 1),
        "ray_overhead": round(1.0 - local_s / ray_s, 4),
        "ray_overhead_with_startup": round(1.0 - local_s / (ray_s + start_s + warm_s), 4),
        "identical": identical,
        "chunk_s_mean": round(float(chunk_s.mean()), 4),
        "chunk_s_p95": round(float(np.percentile(chunk_s, 95)), 4),
        "scheduling_s_per_chunk": round(overhead_per_chunk, 4),
        "expected_1M_cells_100_cores_s": round(expected_s, 1),
    }
    if args.json:
        print(json.dumps(numbers, indent=2))
        return 0 if identical else 1
    print(
        f"gait-map sweep: {cells} cells x {args.seeds} seeds = {lanes} lanes, "
        f"{n_chunks} chunks of {args.chunk}, {args.cpus} cores"
    )
    print(f"  local : {local_s:7.2f} s  {lanes / local_s:8.1f} lanes/s")
    print(
        f"  ray   : {ray_s:7.2f} s  {lanes / ray_s:8.1f} lanes/s  (cluster start "
        f"{start_s:.1f} s, worker warm-up {warm_s:.1f} s, not included)"
    )
    print(
        f"  ray overhead vs local: {100 * numbers['ray_overhead']:.1f} % (target < 20 %); "
        f"with start-up and warm-up: {100 * numbers['ray_overhead_with_startup']:.1f} %"
    )
    print(f"  identical results: {identical}")
    print(
        f"  per chunk: {chunk_s.mean():.3f} s compute (p95 {numbers['chunk_s_p95']:.3f} s), "
        f"{overhead_per_chunk * 1e3:.1f} ms scheduling"
    )
    print(
        f"  expected 1,000,000 cells x {args.seeds} seeds on {big_cores} cores: "
        f"{big_chunks} chunks -> {expected_s:.0f} s ({expected_s / 60:.1f} min)"
    )
    return 0 if identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
