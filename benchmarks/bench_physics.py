"""Physics benchmark of milligym: exact vs RK4 vs solve_ivp, API overhead, batching, JIT.

Usage::

    python benchmarks/bench_physics.py [--quick] [--json PATH] [--no-cold] [--sections 1,4]

Everything is measured in one run and compared within that run (timings on a shared
machine drift by ~1.7x between runs): every timing is the best of several repeats of an
*identical* piece of work (the state is reset and the same warm-up replayed before each
repeat). Serial timings are CPU time of the calling thread (``time.thread_time``; the
serial kernel runs on that thread); parallel throughput is wall-clock time, with the
CPU/wall ratio and a plain-numba calibration loop reported to show how many cores the run
actually got. Each section also reports how much CPU other processes used meanwhile
(from /proc/stat): figures taken while that is large are not representative.

Sections (see the printed table):

1. CPU per simulated second, exact and RK4 (default step T_n/200), 2/20/200 Hz.
2. RK4 step for 1 % accuracy on jump height and mean speed (2 and 20 Hz, 160 V), and the
   exact integrator's speed ratio against RK4 at that step.
3. One 0.5 s control period through ``Simulator.advance`` (Python overhead included) and
   through the kernel alone.
4. Batched throughput (lane-periods per second) for N = 1, 64, 1024 lanes, serial and
   parallel, lanes with fabrication spread.
5. A solve_ivp implementation of the same model (``solve_ivp_model.py``): tolerance for
   1 % agreement with milligym at 2 Hz/160 V, agreement, and milligym's speedup.
6. JIT cost in a fresh process, cold numba cache and warm.
7. Cost of each model extension: CPU per simulated second (and per piece) of ``table2``
   with Coulomb slip, with actuator lag, and of the two-mode ``biped`` with and without
   lag, against single-mode ``table2`` at 2/20/200 Hz (target: two modes and slip
   <= 2x the single-mode kernel per simulated second).
8. With ``--baseline PATH`` (a checkout of an earlier milligym, e.g. ``git worktree add
   /tmp/base <commit>``): CPU per simulated second of ``table2`` and ``biped`` at
   2/20/200 Hz through ``milligym.simulate`` and through the kernel alone, this tree and
   the baseline measured in alternating fresh subprocesses (best of all rounds), their
   ratio, and whether the statistics agree bit for bit (docs/performance.md).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numba
import numpy as np
import scipy

sys.path.insert(0, str(Path(__file__).resolve().parent))
import solve_ivp_model  # noqa: E402

import milligym  # noqa: E402
from milligym._provenance import source_fingerprint  # noqa: E402
from milligym.physics import (  # noqa: E402
    BatchSimulator,
    Robot,
    SimulationError,
    Simulator,
    gait,
    get_robot,
)
from milligym.physics import kernels as K  # noqa: E402
from milligym.physics.simulator import averaging_window, period_stats  # noqa: E402

T_N = 1.0 / 923.0  # free-leg period of table2 (s)
ROBOT = "table2"
ACCURACY = 0.01  # 1 %
RK4_K_LIST = (256, 128, 96, 64, 48, 32, 24, 16, 12, 8, 6, 4, 3, 2)


# ----------------------------------------------------------------------------- report
class Report:
    """Rows of (section, label, value text, target text, status) plus JSON figures."""

    def __init__(self) -> None:
        self.rows: list[tuple[str, str, str, str, str]] = []
        self.figures: dict[str, dict] = {}
        self.notes: list[str] = []

    def add(self, section, key, label, value, unit="", fmt="{:.3g}", target=None, ok=None):
        """Add one figure; ``target`` is a text like '<= 50 us', ``ok`` its verdict."""
        if isinstance(value, str):
            text = value
        elif value is None or (isinstance(value, float) and not math.isfinite(value)):
            text = "n/a"
        else:
            text = fmt.format(value) + (f" {unit}" if unit else "")
        status = "-" if ok is None else ("PASS" if ok else "MISS")
        self.rows.append((section, label, text, target or "(info)", status))
        self.figures.setdefault(section, {})[key] = {
            "label": label,
            "value": value if not isinstance(value, np.generic) else value.item(),
            "unit": unit,
            "target": target,
            "status": status,
        }

    def note(self, text: str) -> None:
        self.notes.append(text)

    def print(self) -> None:
        wl = max(len(r[1]) for r in self.rows)
        wv = max(len(r[2]) for r in self.rows)
        wt = max(len(r[3]) for r in self.rows)
        section = None
        line = "-" * (wl + wv + wt + 14)
        print(line)
        print(f"{'figure':<{wl}}  {'value':>{wv}}  {'target':<{wt}}  status")
        for sec, label, value, target, status in self.rows:
            if sec != section:
                print(line)
                print(sec)
                section = sec
            print(f"{label:<{wl}}  {value:>{wv}}  {target:<{wt}}  {status}")
        print(line)
        for text in self.notes:
            print(textwrap.fill(text, width=100, initial_indent="* ", subsequent_indent="  "))


# ----------------------------------------------------------------------------- helpers
class LoadMeter:
    """CPU used by other processes (in cores) while a section runs (Linux /proc/stat)."""

    @staticmethod
    def _sample():
        try:
            with open("/proc/stat") as fh:
                vals = [int(x) for x in fh.readline().split()[1:9]]
        except (OSError, ValueError):
            return None
        t = os.times()
        own = t.user + t.system + t.children_user + t.children_system
        return sum(vals), vals[3] + vals[4], own, time.perf_counter()

    def __enter__(self):
        self.start = self._sample()
        self.others = math.nan
        return self

    def __exit__(self, *exc):
        end = self._sample()
        if self.start is None or end is None:
            return False
        d_total, d_idle = end[0] - self.start[0], end[1] - self.start[1]
        d_own, d_wall = end[2] - self.start[2], end[3] - self.start[3]
        if d_total <= 0 or d_wall <= 0:
            return False
        busy_cores = (d_total - d_idle) / d_total * (os.cpu_count() or 1)
        self.others = max(busy_cores - d_own / d_wall, 0.0)
        return False


def best_cpu(fn, repeats: int) -> float:
    """Best thread CPU time (s) of ``fn()``; ``fn`` may return its own time (s)."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.thread_time()
        own = fn()
        dt = own if own is not None else time.thread_time() - t0
        best = min(best, dt)
    return best


def rel(a: float, b: float) -> float:
    """Relative difference of a against reference b."""
    return (a - b) / abs(b)


def timed_run(batch: BatchSimulator, f: float, v: float, pre_s: float, dur_s: float):
    """Reset, advance ``pre_s`` untimed, then time ``dur_s``; returns (cpu s, stats row)."""
    batch.reset()
    if pre_s > 0:
        batch.advance(f, v, pre_s, check_inputs=False)
    t0 = time.thread_time()
    stats = batch.advance(f, v, dur_s, check_inputs=False)
    dt = time.thread_time() - t0
    return dt, stats[0].copy()


def window_metrics(batch: BatchSimulator, f: float, v: float, dur_s: float):
    """milligym's averaging-window metrics from rest: (jump m, speed m/s, cpu s, window row)."""
    transient, win = averaging_window(f, dur_s)
    batch.reset()
    t0 = time.thread_time()
    batch.advance(f, v, transient, check_inputs=False)
    row = batch.advance(f, v, win, check_inputs=False)[0].copy()
    rest = dur_s - transient - win
    if rest > 1e-12:
        batch.advance(f, v, rest, check_inputs=False)
    dt = time.thread_time() - t0
    jump = row[K.S_COM_MAX] - row[K.S_COM_MIN]
    speed = row[K.S_PROGRESS] / win
    return jump, speed, dt, row


# ----------------------------------------------------------------------------- sections
def bench_cost_per_second(rep: Report, cfg: dict, results: dict) -> None:
    sec = "1. CPU per simulated second (table2, kernel only, serial, RK4 step T_n/200)"
    robot = get_robot(ROBOT)
    dur = cfg["dur_1"]
    out = {}
    for f, v in ((2.0, 160.0), (20.0, 160.0), (200.0, 100.0)):
        transient, _ = averaging_window(f, 10.0)
        row_by = {}
        cost = {}
        for integ in ("exact", "rk4"):
            b = BatchSimulator([robot], integrator=integ, parallel=False)
            cost[integ] = best_cpu(
                lambda b=b, f=f, v=v, tr=transient: timed_run(b, f, v, tr, dur)[0], cfg["repeats"]
            )
            row_by[integ] = timed_run(b, f, v, transient, dur)[1]
        ex, rk = row_by["exact"], row_by["rk4"]
        tag = f"{f:g} Hz/{v:g} V"
        us_ex = cost["exact"] / dur * 1e6
        us_rk = cost["rk4"] / dur * 1e6
        ev_ex = ex[K.S_EVENTS] / dur
        pieces = (ex[K.S_EVENTS] + ex[K.S_SWITCHES]) / dur
        rep.add(sec, f"exact_us_{f:g}", f"exact  {tag}: CPU per simulated s", us_ex, "us", "{:.0f}")
        rep.add(sec, f"rk4_us_{f:g}", f"RK4    {tag}: CPU per simulated s", us_rk, "us", "{:.0f}")
        rep.add(sec, f"ratio_{f:g}", f"RK4/exact {tag}", us_rk / us_ex, "x", "{:.1f}")
        rep.add(
            sec, f"events_exact_{f:g}", f"events per simulated s {tag} (exact)", ev_ex, "", "{:.1f}"
        )
        rep.add(
            sec,
            f"events_rk4_{f:g}",
            f"events per simulated s {tag} (RK4)",
            rk[K.S_EVENTS] / dur,
            "",
            "{:.1f}",
        )
        rep.add(
            sec,
            f"us_per_piece_{f:g}",
            f"exact {tag}: CPU per piece (event or switch)",
            us_ex / pieces,
            "us",
            "{:.2f}",
        )
        rep.add(
            sec,
            f"pieces_{f:g}",
            f"exact {tag}: pieces (events + switches) per simulated s",
            pieces,
            "",
            "{:.0f}",
        )
        rep.add(
            sec,
            f"root_evals_{f:g}",
            f"exact {tag}: root-search evaluations per piece",
            ex[K.S_ROOT_ITERATIONS] / max(ex[K.S_EVENTS] + ex[K.S_SWITCHES], 1),
            "",
            "{:.1f}",
        )
        out[f] = {"exact_us_per_s": us_ex, "rk4_us_per_s": us_rk}
    results["cost"] = out


def bench_rk4_step(rep: Report, cfg: dict, results: dict) -> None:
    sec = "2. RK4 step for 1 % accuracy (jump height and mean speed vs exact)"
    robot = get_robot(ROBOT)
    results["rk4_step"] = {}
    for f, v, dur in ((2.0, 160.0, cfg["dur_2hz"]), (20.0, 160.0, cfg["dur_20hz"])):
        tag = f"{f:g} Hz/{v:g} V"
        b_ex = BatchSimulator([robot], parallel=False)
        jump_ex, speed_ex, _, _ = window_metrics(b_ex, f, v, dur)
        t_ex = best_cpu(
            lambda b=b_ex, f=f, v=v, d=dur: window_metrics(b, f, v, d)[2], cfg["repeats"]
        )
        scan = []
        chosen = None
        first_fail = None
        for k in cfg["rk4_k"]:
            b = BatchSimulator([robot], integrator="rk4", rk4_step_s=T_N / k, parallel=False)
            try:
                jump, speed, _, _ = window_metrics(b, f, v, dur)
                ej, es = rel(jump, jump_ex), rel(speed, speed_ex)
                ok = abs(ej) <= ACCURACY and abs(es) <= ACCURACY
                err = None
            except SimulationError as exc:
                ej = es = math.nan
                ok = False
                err = str(exc).split(";")[0]
            scan.append({"k": k, "jump_err": ej, "speed_err": es, "ok": ok, "error": err})
            if ok and first_fail is None:
                chosen = scan[-1]
            elif not ok and first_fail is None:
                first_fail = scan[-1]
        results["rk4_step"][f] = {
            "scan": scan,
            "exact_jump_m": jump_ex,
            "exact_speed_mps": speed_ex,
        }
        rep.add(
            sec,
            f"exact_{f:g}",
            f"{tag}: exact jump / mean speed",
            f"{jump_ex * 1e3:.4f} mm / {speed_ex * 1e3:.4f} mm/s",
        )
        if chosen is None:
            rep.add(
                sec,
                f"k_{f:g}",
                f"{tag}: coarsest step T_n/k within 1 %",
                "none",
                target=">= 3x faster",
                ok=False,
            )
            continue
        k = chosen["k"]
        b = BatchSimulator([robot], integrator="rk4", rk4_step_s=T_N / k, parallel=False)
        t_rk = best_cpu(lambda b=b, f=f, v=v, d=dur: window_metrics(b, f, v, d)[2], cfg["repeats"])
        rep.add(
            sec,
            f"k_{f:g}",
            f"{tag}: coarsest step h = T_n/k within 1 % (k)",
            f"T_n/{k} = {T_N / k * 1e6:.1f} us",
        )
        rep.add(
            sec,
            f"err_{f:g}",
            f"{tag}: RK4 error at that step (jump, speed)",
            f"{chosen['jump_err']:+.2e}, {chosen['speed_err']:+.2e}",
        )
        if first_fail is not None:
            fail_text = (
                f"k={first_fail['k']}: {first_fail['error']}"
                if first_fail["error"]
                else f"k={first_fail['k']}: {first_fail['jump_err']:+.2e}, "
                f"{first_fail['speed_err']:+.2e}"
            )
            rep.add(sec, f"fail_{f:g}", f"{tag}: next coarser step (first > 1 %)", fail_text)
        late = [s["k"] for s in scan if s["ok"] and s["k"] < k]
        if late:
            rep.add(
                sec,
                f"late_{f:g}",
                f"{tag}: coarser steps within 1 % again (non-monotone)",
                ", ".join(f"T_n/{x}" for x in late),
            )
        ratio = t_rk / t_ex
        rep.add(
            sec,
            f"speedup_{f:g}",
            f"{tag}: exact speed ratio vs RK4 at T_n/{k}",
            ratio,
            "x",
            "{:.1f}",
            ">= 3x",
            ratio >= 3.0,
        )
        results["rk4_step"][f].update(
            {"k": k, "rk4_cpu_s": t_rk, "exact_cpu_s": t_ex, "duration_s": dur}
        )


def bench_api(rep: Report, cfg: dict, results: dict) -> None:
    sec = "3. One 0.5 s control period, single robot (serial, CPU per call)"
    robot = get_robot(ROBOT)
    calls = cfg["api_calls"]
    results["api"] = {}
    for f, v, target in ((2.0, 160.0, 50.0), (200.0, 100.0, 100.0)):
        tag = f"{f:g} Hz/{v:g} V"
        sim = Simulator(robot)
        b = BatchSimulator([robot], parallel=False)

        def api(sim=sim, f=f, v=v):
            sim.reset()
            sim.advance(f, v, 1.0)
            t0 = time.thread_time()
            for _ in range(calls):
                sim.advance(f, v, 0.5)
            return (time.thread_time() - t0) / calls

        def kernel(b=b, f=f, v=v):
            b.reset()
            b.advance(f, v, 1.0, check_inputs=False)
            t0 = time.thread_time()
            for _ in range(calls):
                b.advance(f, v, 0.5, check_inputs=False)
            return (time.thread_time() - t0) / calls

        def fixed(sim=sim, f=f, v=v):
            t0 = time.thread_time()
            for _ in range(50):
                sim.advance(f, v, 1e-7)
            return (time.thread_time() - t0) / 50

        def direct(b=b, f=f, v=v):
            # the numba dispatch alone, bypassing BatchSimulator.advance's Python code
            # (private attributes: a benchmark-only shortcut)
            b.reset()
            b.advance(f, v, 1.0, check_inputs=False)
            args = (
                b._tables,
                b._ground,
                b.x,
                b.ix,
                np.full(1, f),
                np.full(1, v),
                np.full(1, 0.5),
                b.stats,
                b.status,
                b._no_rec,
                b._no_cyc,
                b._no_log,
                b._opts,
                *b._work,
            )
            t0 = time.thread_time()
            for _ in range(calls):
                K.advance_serial(*args)
            return (time.thread_time() - t0) / calls

        t_api = best_cpu(api, cfg["repeats"]) * 1e6
        t_ker = best_cpu(kernel, cfg["repeats"]) * 1e6
        t_fix = best_cpu(fixed, cfg["repeats"]) * 1e6
        try:
            t_dir = best_cpu(direct, cfg["repeats"]) * 1e6
        except AttributeError:  # BatchSimulator internals changed
            t_dir = math.nan
        rep.add(
            sec,
            f"api_{f:g}",
            f"{tag}: Simulator.advance(f, V, 0.5), Python included",
            t_api,
            "us",
            "{:.1f}",
            f"<= {target:g} us",
            t_api <= target,
        )
        rep.add(
            sec,
            f"kernel_{f:g}",
            f"{tag}: kernel only (BatchSimulator, check_inputs=False)",
            t_ker,
            "us",
            "{:.1f}",
            f"<= {target:g} us",
            t_ker <= target,
        )
        rep.add(
            sec,
            f"overhead_{f:g}",
            f"{tag}: Python overhead (API - kernel)",
            t_api - t_ker,
            "us",
            "{:.1f}",
        )
        rep.add(
            sec,
            f"direct_{f:g}",
            f"{tag}: kernels.advance_serial called directly",
            t_dir,
            "us",
            "{:.1f}",
        )
        rep.add(
            sec,
            f"fixed_{f:g}",
            f"{tag}: Simulator.advance of a 0.1 us period (fixed cost)",
            t_fix,
            "us",
            "{:.1f}",
        )
        results["api"][f] = {
            "api_us": t_api,
            "kernel_us": t_ker,
            "direct_us": t_dir,
            "fixed_us": t_fix,
        }
    # where the fixed cost goes
    sim = Simulator(robot)
    row = sim.advance(2.0, 160.0, 0.5).raw
    b = BatchSimulator([robot], parallel=False)
    n = 2000

    def per_call(fn):
        def timed():
            t0 = time.thread_time()
            for _ in range(n):
                fn()
            return (time.thread_time() - t0) / n

        return best_cpu(timed, cfg["repeats"]) * 1e6

    t_stats = per_call(lambda: period_stats(row))
    t_gait = per_call(lambda: gait.classify(row))
    t_batch = per_call(lambda: b.advance(2.0, 160.0, 1e-7, check_inputs=False))
    rep.add(
        sec,
        "fixed_period_stats",
        "  fixed cost: PeriodStats construction (period_stats)",
        t_stats,
        "us",
        "{:.1f}",
    )
    rep.add(sec, "fixed_gait", "    of which gait.classify of one row", t_gait, "us", "{:.1f}")
    rep.add(
        sec,
        "fixed_batch",
        "  fixed cost: BatchSimulator.advance of a 0.1 us period",
        t_batch,
        "us",
        "{:.1f}",
    )
    results["api"]["fixed_breakdown_us"] = {
        "period_stats": t_stats,
        "gait_classify": t_gait,
        "batch_advance": t_batch,
    }


def bench_batch(rep: Report, cfg: dict, results: dict) -> None:
    sec = "4. Batched throughput, 0.5 s periods at 200 Hz/100 V (serial: CPU, parallel: wall)"
    f, v, pre, period = 200.0, 100.0, 0.2, 0.5
    base = get_robot(ROBOT)
    lanes = [n for n in cfg["lanes"] if n > 1]
    n_single = cfg["single_lanes"]
    robots = [base.with_spread(seed) for seed in range(max(lanes + [n_single]))]
    n_cores = os.cpu_count() or 1
    rep.add(
        sec,
        "cores",
        "cores / numba threads / threading layer",
        f"{n_cores} / {numba.get_num_threads()} / {numba.threading_layer()}",
    )

    def run(batch: BatchSimulator) -> tuple[float, float, float]:
        """Identical work every call: reset, untimed warm-up, one timed period.

        Returns the time that counts (serial: CPU time of this thread, which a busy machine
        cannot inflate by preemption; parallel: wall time), the wall time and the process
        CPU time (all threads).
        """
        batch.reset()
        batch.advance(f, v, pre, check_inputs=False)
        t0, c0, th0 = time.perf_counter(), time.process_time(), time.thread_time()
        batch.advance(f, v, period, check_inputs=False)
        wall = time.perf_counter() - t0
        used = wall if (batch.parallel and batch.n_lanes > 1) else time.thread_time() - th0
        return used, wall, time.process_time() - c0

    # every configuration is run once per round, rounds repeated: all configurations see
    # the same (shared, drifting) machine; the best round of each is kept
    singles = [BatchSimulator([robots[seed]], parallel=False) for seed in range(n_single)]
    singles_par = [BatchSimulator([robots[seed]], parallel=True) for seed in range(n_single)]
    best_single_par = [math.inf] * n_single
    sims = {(n, par): BatchSimulator(robots[:n], parallel=par) for n in lanes for par in (0, 1)}
    best_single = [math.inf] * n_single
    best = {key: (math.inf, math.inf, 0.0) for key in sims}
    capacity = 0.0
    for _ in range(cfg["repeats_batch"]):
        for j, b in enumerate(singles):
            best_single[j] = min(best_single[j], run(b)[0])
        for j, b in enumerate(singles_par):
            best_single_par[j] = min(best_single_par[j], run(b)[0])
        for key, b in sims.items():
            timing = run(b)
            if timing[0] < best[key][0]:
                best[key] = timing
        capacity = max(capacity, parallel_capacity())
    rep.add(
        sec,
        "capacity",
        "calibration: best parallel speedup of a plain numba prange loop",
        capacity,
        "x",
        "{:.2f}",
    )
    # one lane, serial: mean lane-period cost over several fabrication realisations
    rate_1 = n_single / sum(best_single)
    rep.add(
        sec,
        "rate_1",
        f"N=1 serial (mean over {n_single} realisations)",
        rate_1,
        "lane-periods/s",
        "{:.0f}",
    )
    rate_1_par = n_single / sum(best_single_par)
    rep.add(
        sec,
        "rate_1_par",
        "N=1 parallel=True (one lane always runs the serial kernel)",
        rate_1_par,
        "lane-periods/s",
        "{:.0f}",
    )
    results["batch"] = {"rate_1": rate_1, "rate_1_parallel_flag": rate_1_par, "capacity": capacity}
    for n in lanes:
        rates = {}
        for par in (0, 1):
            used, wall, cpu = best[(n, par)]
            rates[par] = n / used
            ratio = rates[par] / rate_1
            if not par:
                rep.add(
                    sec, f"rate_{n}_ser", f"N={n} serial", rates[par], "lane-periods/s", "{:.0f}"
                )
                rep.add(
                    sec, f"ratio_{n}_ser", f"N={n} serial vs one lane serial", ratio, "x", "{:.2f}"
                )
                continue
            rep.add(sec, f"rate_{n}_par", f"N={n} parallel", rates[par], "lane-periods/s", "{:.0f}")
            rep.add(
                sec,
                f"cpu_wall_{n}",
                f"N={n} parallel: CPU/wall of the best round (cores used)",
                cpu / wall,
                "",
                "{:.2f}",
            )
            rep.add(
                sec,
                f"ratio_{n}_par",
                f"N={n} parallel vs one lane serial (total)",
                ratio,
                "x",
                "{:.2f}",
                f">= 1.7x on {n_cores} cores",
                ratio >= 1.7,
            )
            rep.add(
                sec,
                f"per_core_{n}",
                f"N={n} parallel vs one lane serial, per core",
                ratio / n_cores,
                "x",
                "{:.2f}",
            )
            rep.add(
                sec,
                f"par_vs_ser_{n}",
                f"N={n} parallel vs serial, same lanes",
                rates[1] / rates[0],
                "x",
                "{:.2f}",
            )
        a, b = sims[(n, 0)], sims[(n, 1)]
        same = np.array_equal(a.x, b.x) and np.array_equal(a.stats, b.stats)
        rep.add(
            sec,
            f"identical_{n}",
            f"N={n} parallel == serial bit for bit",
            "yes" if same else "NO",
            ok=same,
            target="identical",
        )
        results["batch"][n] = {
            "serial": rates[0],
            "parallel": rates[1],
            "serial_wall_rate": n / best[(n, 0)][1],
        }
        if rates[1] / rate_1 > 1.05 * n_cores:
            rep.note(
                f"Section 4, N={n}: parallel rate {rates[1] / rate_1:.2f}x the single-lane rate "
                f"exceeds {n_cores} cores: the single-lane baseline was slowed by other "
                "processes; the ratio is not meaningful in this run."
            )
    if capacity < 1.7:
        rep.note(
            f"Section 4: the machine could not give this process {n_cores} cores (a plain "
            f"numba prange loop reached at best {capacity:.2f}x over serial; other processes "
            "were running). The parallel figures are bounded by that, not by milligym."
        )


@numba.njit(parallel=True)
def _spin_parallel(n_chunks: int, iters: int) -> float:
    total = 0.0
    for c in numba.prange(n_chunks):
        acc = 0.0
        for j in range(iters):
            acc += math.sin(j * 1e-3 + c)
        total += acc
    return total


@numba.njit
def _spin_serial(n_chunks: int, iters: int) -> float:
    total = 0.0
    for c in range(n_chunks):
        acc = 0.0
        for j in range(iters):
            acc += math.sin(j * 1e-3 + c)
        total += acc
    return total


def parallel_capacity(iters: int = 2_000_000) -> float:
    """Wall-clock speedup of a trivially parallel numba loop over a serial one (best of 3)."""
    n = numba.get_num_threads()
    _spin_parallel(n, 10)
    _spin_serial(n, 10)
    best_s = best_p = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        _spin_serial(n, iters)
        best_s = min(best_s, time.perf_counter() - t0)
        t0 = time.perf_counter()
        _spin_parallel(n, iters)
        best_p = min(best_p, time.perf_counter() - t0)
    return best_s / best_p


def bench_solve_ivp(rep: Report, cfg: dict, results: dict) -> None:
    sec = "5. solve_ivp reference (2 Hz/160 V, RK45, max_step unlimited)"
    f, v, dur = 2.0, 160.0, cfg["dur_2hz"]
    robot = get_robot(ROBOT)
    b = BatchSimulator([robot], parallel=False)
    jump_mg, speed_mg, _, row_mg = window_metrics(b, f, v, dur)
    t_mg = best_cpu(lambda: window_metrics(b, f, v, dur)[2], cfg["repeats"])
    params = solve_ivp_model.Params.from_robot(robot)
    scan = []
    for rtol in cfg["rtols"]:
        model = solve_ivp_model.SolveIvpModel(params, rtol=rtol, max_step=math.inf)
        t0 = time.thread_time()
        try:
            res = model.run(f, v, dur)
            cpu = time.thread_time() - t0
            ej = rel(res["jump_height_m"], jump_mg)
            ejp = rel(res["jump_height_points_m"], jump_mg)
            es = rel(res["mean_speed_mps"], speed_mg)
            ok = abs(ej) <= ACCURACY and abs(es) <= ACCURACY
            scan.append(
                {
                    "rtol": rtol,
                    "jump_err": ej,
                    "jump_points_err": ejp,
                    "speed_err": es,
                    "ok": ok,
                    "cpu_s": cpu,
                    "impacts_window": res["n_impacts_window"],
                    "pieces": res["n_pieces"],
                    "nfev": res["nfev"],
                    "error": None,
                }
            )
        except RuntimeError as exc:
            scan.append({"rtol": rtol, "ok": False, "error": str(exc), "cpu_s": math.nan})
    # loosest tolerance such that it and every tighter one agree within 1 %
    chosen = None
    for entry in reversed(scan):  # tight -> loose
        if not entry["ok"]:
            break
        chosen = entry
    results["solve_ivp"] = {
        "scan": scan,
        "milligym_jump_m": jump_mg,
        "milligym_speed_mps": speed_mg,
        "duration_s": dur,
    }
    rep.add(
        sec,
        "mg",
        "milligym exact: jump / mean speed / impacts in window",
        f"{jump_mg * 1e3:.5f} mm / {speed_mg * 1e3:.5f} mm/s / {int(row_mg[K.S_IMPACTS])} imp",
    )
    for entry in scan:
        if entry["error"]:
            text = "failed: " + entry["error"][:40]
        else:
            text = (
                f"{entry['jump_err']:+.1e} / {entry['speed_err']:+.1e} / "
                f"{entry['impacts_window']} imp"
            )
        rep.add(
            sec,
            f"scan_{entry['rtol']:g}",
            f"rtol {entry['rtol']:.0e}: jump err / speed err / impacts",
            text,
        )
    if chosen is None:
        rep.add(sec, "rtol", "loosest rtol within 1 %", "none", target="1 %", ok=False)
        return
    rtol = chosen["rtol"]
    u0 = params.kappa * v
    scale_len = u0 / params.k
    rep.add(
        sec,
        "rtol",
        "loosest rtol (this and all tighter within 1 %)",
        f"rtol {rtol:.0e}, atol {rtol * scale_len:.1e} m, "
        f"{rtol * scale_len * params.omega_n:.1e} m/s",
    )
    agree = max(abs(chosen["jump_err"]), abs(chosen["speed_err"]))
    rep.add(
        sec,
        "agreement",
        f"agreement at rtol {rtol:.0e} (max of jump, speed)",
        agree * 100,
        "%",
        "{:.3f}",
        "<= 1 %",
        agree <= ACCURACY,
    )
    tight = scan[-1]
    if not tight["error"]:
        rep.add(
            sec,
            "tight",
            f"agreement at rtol {tight['rtol']:.0e}: jump / speed",
            f"{tight['jump_err']:+.2e} / {tight['speed_err']:+.2e}",
        )
        rep.add(
            sec,
            "tight_points",
            "  jump with CoM min at piece ends only (milligym's)",
            f"{tight['jump_points_err']:+.2e}",
        )
    model = solve_ivp_model.SolveIvpModel(params, rtol=rtol, max_step=math.inf)
    extra = best_cpu(lambda: model.run(f, v, dur) and None, cfg["repeats_ivp"] - 1)
    t_ivp = min(chosen["cpu_s"], extra)
    us_ivp = t_ivp / dur * 1e6
    us_mg = t_mg / dur * 1e6
    rep.add(
        sec,
        "ivp_cost",
        f"solve_ivp at rtol {rtol:.0e}: CPU per simulated s",
        us_ivp / 1e3,
        "ms",
        "{:.0f}",
    )
    rep.add(sec, "mg_cost", "milligym exact, same run: CPU per simulated s", us_mg, "us", "{:.0f}")
    rep.add(
        sec,
        "speedup",
        "milligym exact speedup over solve_ivp",
        us_ivp / us_mg,
        "x",
        "{:.0f}",
        ">= 300x",
        us_ivp / us_mg >= 300,
    )
    results["solve_ivp"].update({"rtol": rtol, "ivp_us_per_s": us_ivp, "mg_us_per_s": us_mg})


JIT_SNIPPET = """
import json, time
t0 = time.perf_counter()
import milligym
from milligym.physics import Simulator
t1 = time.perf_counter()
sim = Simulator("table2")
sim.advance(2.0, 160.0, 0.5)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_period_s": t2 - t1, "total_s": t2 - t0}))
"""


def _jit_subprocess(cache_dir: str | None) -> dict:
    """Time the snippet in a fresh interpreter; ``None`` = numba's default cache."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, "-c", JIT_SNIPPET],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_jit(rep: Report, cfg: dict, results: dict) -> None:
    sec = "6. JIT cost in a fresh process (import milligym -> first 0.5 s period)"
    # an edit of milligym between the runs makes the "warm" run recompile: retry once
    for attempt in range(2):
        before = source_fingerprint()
        if cfg["cold"]:
            with tempfile.TemporaryDirectory(prefix="milligym-numba-") as cache:
                cold = _jit_subprocess(cache)  # populates the fresh cache
                warm = [_jit_subprocess(cache) for _ in range(cfg["warm_runs"])]
        else:  # numba's default cache, already filled by this process's warm-up
            cold = None
            warm = [_jit_subprocess(None) for _ in range(cfg["warm_runs"])]
        if source_fingerprint() == before:
            break
        rep.note(
            f"Section 6 attempt {attempt + 1}: milligym's sources changed during the JIT "
            "measurement (the package was being edited), so the warm run recompiled"
            + ("; measured again." if attempt == 0 else "; the figures are not valid.")
        )
    results["jit"] = {"cold": cold, "warm": warm, "milligym_source_sha256_12": before}
    if cfg["cold"]:
        rep.add(
            sec, "cold", "cold numba cache (fresh NUMBA_CACHE_DIR)", cold["total_s"], "s", "{:.2f}"
        )
    else:
        rep.add(sec, "cold", "cold numba cache", "skipped (--no-cold; warm = default cache)")
    second = warm[0]
    best = min(w["total_s"] for w in warm)
    rep.add(
        sec,
        "warm_second",
        "warm cache, second run (total)",
        second["total_s"],
        "s",
        "{:.2f}",
        "<= 1.5 s",
        second["total_s"] <= 1.5,
    )
    rep.add(
        sec,
        "warm_best",
        f"warm cache, best of {len(warm)} runs (total)",
        best,
        "s",
        "{:.2f}",
        "<= 1.5 s",
        best <= 1.5,
    )
    rep.add(
        sec,
        "warm_split",
        "  of which import milligym / first period",
        f"{second['import_s']:.2f} s / {second['first_period_s']:.2f} s",
    )


# ----------------------------------------------------------------------------- section 7
def extension_variants() -> dict[str, Robot]:
    """table2 and each extension switched on (the calibrated biped has 2 modes + slip)."""
    table2 = get_robot("table2")
    biped = get_robot("biped")
    return {
        "table2 (1 mode, no slip)": table2,
        "+ Coulomb slip (mu 0.5)": table2.replace(
            surface=dataclasses.replace(table2.surface, friction=0.5)
        ),
        "+ actuator lag (tau 50 us)": table2.replace(actuator_tau_s=50e-6),
        "biped (2 modes + slip)": biped,
        "biped + actuator lag (tau 50 us)": biped.replace(actuator_tau_s=50e-6),
    }


def bench_extensions(rep: Report, cfg: dict, results: dict) -> None:
    sec = "7. Cost of each extension (kernel only, serial, CPU per simulated second)"
    dur = cfg["dur_1"]
    out: dict[str, dict] = {}
    base_cost: dict[float, float] = {}
    for label, robot in extension_variants().items():
        out[label] = {}
        for f, v in ((2.0, 160.0), (20.0, 160.0), (200.0, 100.0)):
            transient, _ = averaging_window(f, 10.0)
            b = BatchSimulator([robot], parallel=False)
            cost = best_cpu(
                lambda b=b, f=f, v=v, tr=transient: timed_run(b, f, v, tr, dur)[0],
                cfg["repeats"],
            )
            row = timed_run(b, f, v, transient, dur)[1]
            us = cost / dur * 1e6
            pieces = (row[K.S_EVENTS] + row[K.S_SWITCHES]) / dur
            tag = f"{f:g} Hz/{v:g} V"
            base_cost.setdefault(f, us)
            ratio = us / base_cost[f]
            is_target = label.startswith("biped (2 modes")
            rep.add(
                sec,
                f"ext_{label}_{f:g}",
                f"{label} {tag}: CPU per sim s (x table2; per piece)",
                f"{us:.0f} us ({ratio:.2f}x; {us / max(pieces, 1):.2f} us/piece)",
                target="<= 2x table2" if is_target else None,
                ok=(ratio <= 2.0) if is_target else None,
            )
            out[label][f] = {"us_per_s": us, "ratio": ratio, "pieces_per_s": pieces}
    results["extensions"] = out


# ----------------------------------------------------------------------------- section 8
SPEED_CASES = (
    ("table2", 2.0, 160.0),
    ("table2", 20.0, 160.0),
    ("table2", 200.0, 100.0),
    ("biped", 2.0, 160.0),
    ("biped", 20.0, 160.0),
    ("biped", 200.0, 100.0),
)
SPEED_BARS_US = {("table2", 2.0): 80.0, ("table2", 20.0): 300.0, ("table2", 200.0): 300.0}
SPEED_BIPED_RATIO = 1.8
SPEED_SNIPPET = r"""
import json, sys, time
tree, reps, cases = sys.argv[1], int(sys.argv[2]), json.loads(sys.argv[5])
dur, sim_dur = float(sys.argv[3]), float(sys.argv[4])
sys.path.insert(0, tree)
import milligym
from milligym.physics import BatchSimulator, get_robot
assert milligym.__file__.startswith(tree), milligym.__file__
out = {}
for name, f, v in cases:
    key = f"{name}@{f:g}"
    b = BatchSimulator([get_robot(name)], parallel=False)
    best = float("inf")
    for _ in range(reps):
        b.reset()
        b.advance(f, v, 1.0, check_inputs=False)
        t0 = time.thread_time()
        row = b.advance(f, v, dur, check_inputs=False)[0]
        best = min(best, time.thread_time() - t0)
    milligym.simulate(name, f, v, sim_dur)
    best_sim = float("inf")
    for _ in range(max(reps // 2, 1)):
        t0 = time.thread_time()
        milligym.simulate(name, f, v, sim_dur)
        best_sim = min(best_sim, time.thread_time() - t0)
    out[key] = {"kernel_us": best / dur * 1e6, "simulate_us": best_sim / sim_dur * 1e6,
                "stats": [float(x) for x in row]}
print(json.dumps(out))
"""


def _speed_subprocess(tree: Path, cfg: dict) -> dict:
    """The SPEED_SNIPPET figures of the milligym in ``tree`` (a fresh interpreter)."""
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            SPEED_SNIPPET,
            str(tree),
            str(cfg["speed_reps"]),
            str(cfg["speed_kernel_s"]),
            str(cfg["speed_simulate_s"]),
            json.dumps(SPEED_CASES),
        ],
        capture_output=True,
        text=True,
        check=True,
        cwd=tempfile.gettempdir(),
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def bench_baseline(rep: Report, cfg: dict, results: dict) -> None:
    sec = "8. This tree vs --baseline (serial CPU per simulated second, subprocesses)"
    if cfg["baseline"] is None:
        rep.add(sec, "skipped", "comparison with an earlier tree", "skipped (no --baseline)")
        return
    trees = {"base": Path(cfg["baseline"]).resolve(), "this": Path(milligym.__file__).parents[1]}
    runs: dict[str, list[dict]] = {"base": [], "this": []}
    for _ in range(cfg["speed_rounds"]):  # alternate, so that both see the same machine load
        for tag, tree in trees.items():
            runs[tag].append(_speed_subprocess(tree, cfg))
    out = {}
    for name, f, v in SPEED_CASES:
        key = f"{name}@{f:g}"
        fig = {
            tag: {m: min(r[key][m] for r in runs[tag]) for m in ("kernel_us", "simulate_us")}
            for tag in runs
        }
        same = all(r[key]["stats"] == runs["base"][0][key]["stats"] for t in runs for r in runs[t])
        tag = f"{name} {f:g} Hz/{v:g} V"
        for m, what in (("simulate_us", "milligym.simulate"), ("kernel_us", "kernel")):
            ratio = fig["base"][m] / fig["this"][m]
            bar = SPEED_BARS_US.get((name, f)) if m == "simulate_us" else None
            if name == "biped" and m == "simulate_us":
                target, ok = f">= {SPEED_BIPED_RATIO:g}x", ratio >= SPEED_BIPED_RATIO
            elif bar is not None:
                target, ok = f"<= {bar:g} us", fig["this"][m] <= bar
            else:
                target, ok = None, None
            rep.add(
                sec,
                f"{m}_{key}",
                f"{tag}: {what} (baseline -> this; speed-up)",
                f"{fig['base'][m]:.0f} -> {fig['this'][m]:.0f} us ({ratio:.2f}x)",
                target=target,
                ok=ok,
            )
        rep.add(sec, f"same_{key}", f"{tag}: kernel statistics bit-identical", str(same))
        out[key] = {**fig, "identical_stats": same}
    rep.note(
        f"Section 8: simulate() over {cfg['speed_simulate_s']:g} s from rest (its fixed cost "
        f"included), kernel over {cfg['speed_kernel_s']:g} s after 1 s; best of "
        f"{cfg['speed_rounds']} alternating subprocess rounds of {cfg['speed_reps']} repeats; "
        f"baseline {trees['base']}."
    )
    results["baseline"] = out


# ----------------------------------------------------------------------------- main
def config(quick: bool, cold: bool) -> dict:
    if quick:
        return {
            "repeats": 3,
            "repeats_batch": 3,
            "repeats_ivp": 1,
            "dur_1": 1.0,
            "dur_2hz": 2.0,
            "dur_20hz": 0.6,
            "rk4_k": (128, 64, 32, 16, 8, 6, 4, 3),
            "api_calls": 10,
            "lanes": (1, 64, 1024),
            "single_lanes": 8,
            "rtols": (1e-3, 1e-4, 1e-5, 1e-6),
            "warm_runs": 1,
            "cold": cold,
            "speed_rounds": 2,
            "speed_reps": 6,
            "speed_kernel_s": 1.0,
            "speed_simulate_s": 10.0,
        }
    return {
        "repeats": 7,
        "repeats_batch": 5,
        "repeats_ivp": 2,
        "dur_1": 2.0,
        "dur_2hz": 3.0,
        "dur_20hz": 1.2,
        "rk4_k": RK4_K_LIST,
        "api_calls": 20,
        "lanes": (1, 64, 1024),
        "single_lanes": 32,
        "rtols": (1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-10),
        "warm_runs": 3,
        "cold": cold,
        "speed_rounds": 3,
        "speed_reps": 10,
        "speed_kernel_s": 1.0,
        "speed_simulate_s": 20.0,
    }


def warm_up() -> float:
    """Compile or load every kernel used below (numba cache of this process)."""
    t0 = time.perf_counter()
    robot = get_robot(ROBOT)
    for integ in ("exact", "rk4"):
        BatchSimulator([robot], integrator=integ, parallel=False).advance(2.0, 160.0, 0.01)
    BatchSimulator([robot, robot], parallel=True).advance(2.0, 160.0, 0.01)
    Simulator(robot).advance(2.0, 160.0, 0.01)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs (< ~90 s)")
    parser.add_argument("--json", metavar="PATH", help="also write the figures as JSON")
    parser.add_argument(
        "--no-cold",
        action="store_true",
        help="skip the cold-cache JIT measurement (~30 s); warm runs use numba's default cache",
    )
    parser.add_argument(
        "--baseline",
        metavar="PATH",
        help="section 8: a checkout of an earlier milligym to compare this tree against",
    )
    parser.add_argument(
        "--sections",
        default="1,2,3,4,5,6,7,8",
        help="comma-separated section numbers to run (default: all)",
    )
    args = parser.parse_args(argv)
    cfg = config(args.quick, not args.no_cold)
    cfg["baseline"] = args.baseline
    t_start = time.perf_counter()
    rep = Report()
    results: dict = {}
    fingerprint = source_fingerprint()
    jit_in_process = warm_up()
    print(
        f"milligym {milligym.__version__}, numba {numba.__version__}, numpy {np.__version__}, "
        f"scipy {scipy.__version__}, python {platform.python_version()}, "
        f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}, "
        f"{'quick' if args.quick else 'default'} mode; milligym sources {fingerprint}; "
        f"kernels ready in {jit_in_process:.1f} s",
        flush=True,
    )
    steps = (
        ("cost per simulated second", bench_cost_per_second),
        ("RK4 step search", bench_rk4_step),
        ("single-robot API", bench_api),
        ("batched throughput", bench_batch),
        ("solve_ivp reference", bench_solve_ivp),
        ("JIT in a fresh process", bench_jit),
        ("cost of each extension", bench_extensions),
        ("comparison with --baseline", bench_baseline),
    )
    wanted = {int(x) for x in args.sections.split(",") if x.strip()}
    others = {}
    for number, (name, fn) in enumerate(steps, 1):
        if number not in wanted:
            continue
        t0 = time.perf_counter()
        n_rows = len(rep.rows)
        with LoadMeter() as meter:
            fn(rep, cfg, results)
        section = rep.rows[n_rows][0]
        others[section] = meter.others
        rep.add(
            section,
            "other_load",
            "CPU used by other processes during this section",
            meter.others,
            "cores",
            "{:.2f}",
        )
        print(
            f"  [{name}: {time.perf_counter() - t0:.1f} s, other processes used "
            f"{meter.others:.2f} cores]",
            file=sys.stderr,
            flush=True,
        )
    rep.note(
        "Serial figures are CPU time of the calling thread, best of "
        f"{cfg['repeats']} identical repeats (section 4: best of {cfg['repeats_batch']} rounds; "
        "parallel runs are wall time). Ratios are taken within this run."
    )
    rep.note(
        "'jump' = max - min CoM height over the averaging window (whole periods after "
        "max(2 periods, 0.2 s)); 'mean speed' = CoM progress / window."
    )
    total = time.perf_counter() - t_start
    now = source_fingerprint()
    if now != fingerprint:
        rep.note(
            "milligym's sources changed while this benchmark ran (the package was being "
            f"edited): in-process sections ran the code imported at the start ({fingerprint}); "
            f"the subprocesses of section 6 ran later sources (now {now})."
        )
    rep.note(f"load average at the end {os.getloadavg()[0]:.2f}; benchmark took {total:.0f} s.")
    rep.print()
    n_miss = sum(1 for r in rep.rows if r[4] == "MISS")
    n_pass = sum(1 for r in rep.rows if r[4] == "PASS")
    print(f"{n_pass} PASS, {n_miss} MISS")
    if args.json:
        payload = {
            "meta": {
                "milligym": milligym.__version__,
                "numba": numba.__version__,
                "numpy": np.__version__,
                "scipy": scipy.__version__,
                "python": platform.python_version(),
                "cores": os.cpu_count(),
                "numba_threads": numba.get_num_threads(),
                "quick": args.quick,
                "elapsed_s": total,
                "milligym_source_sha256_12": fingerprint,
                "git_head": _git_head(),
                "other_processes_cores": others,
                "in_process_warm_up_s": jit_in_process,
                "config": {k: list(v) if isinstance(v, tuple) else v for k, v in cfg.items()},
            },
            "figures": rep.figures,
            "details": results,
            "notes": rep.notes,
        }
        Path(args.json).write_text(
            json.dumps(_finite(payload), indent=2, default=_json_default, allow_nan=False)
        )
        print(f"wrote {args.json}")
    return 0


def _git_head() -> str | None:
    """The checked-out commit (read-only ``git rev-parse``), if any."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(milligym.__file__).parent,
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _finite(obj):
    """NaN/inf -> None so that the JSON is standard."""
    if isinstance(obj, dict):
        return {str(k): _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, (float, np.floating)) and not math.isfinite(obj):
        return None
    return obj


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(type(obj).__name__)


if __name__ == "__main__":
    raise SystemExit(main())
