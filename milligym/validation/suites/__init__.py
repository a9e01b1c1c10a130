"""The check suites, registered by preset name, and the run of every registered suite.

A suite is a function ``(ctx, robot_name) -> Section``. :data:`VALIDATORS` lists the suites
of each preset; they run only for presets that exist (``name in robot_names()``), so rows
for future presets are added by registering suites for them.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

from milligym.backends import Backend, using_backend
from milligym.physics import SimulationError, robot_names
from milligym.validation.markdown import table_cell
from milligym.validation.report import Section, Settings
from milligym.validation.runner import Context
from milligym.validation.suites.energy import energy_checks
from milligym.validation.suites.mems import mems_checks
from milligym.validation.suites.mode_angle import parametric_study
from milligym.validation.suites.multi_leg import multi_leg_checks
from milligym.validation.suites.sensitivity import sensitivity_section
from milligym.validation.suites.two_leg import two_leg_checks

SectionFn = Callable[[Context, str], Section]

#: Sections run for each preset name, in order (only for presets that exist).
VALIDATORS: dict[str, tuple[SectionFn, ...]] = {
    "table2": (two_leg_checks, energy_checks, parametric_study, sensitivity_section),
    "biped": (two_leg_checks, energy_checks),
    "mems": (mems_checks,),
    "quadruped": (multi_leg_checks,),
    "hexapod": (multi_leg_checks,),
}


def default_robots() -> list[str]:
    """Presets that have validators and exist in this install."""
    return [name for name in VALIDATORS if name in robot_names()]


def run_validation(
    robots: Sequence[str],
    out_dir: Path,
    settings: Settings,
    progress: bool = True,
    backend: Backend | str | None = None,
) -> tuple[list[Section], Context]:
    """Run every registered section of every robot; returns the sections and the context.

    ``backend``: where the sweeps' lanes run (:mod:`milligym.backends`; default local; a
    name starts one backend for the whole run).
    """
    if backend is None:
        return _run_validation(robots, out_dir, settings, progress, None)
    with using_backend(backend) as runner:
        return _run_validation(robots, out_dir, settings, progress, runner)


def _run_validation(
    robots: Sequence[str],
    out_dir: Path,
    settings: Settings,
    progress: bool,
    backend: Backend | None,
) -> tuple[list[Section], Context]:
    ctx = Context(settings, out_dir, progress, backend)
    sections: list[Section] = []
    for name in robots:
        for fn in VALIDATORS.get(name, ()):
            start = time.perf_counter()
            print(f"[{name}] {fn.__name__} ...", flush=True)
            with warnings.catch_warnings():
                # failed lanes are NaN by design (counted in ctx.integrity); nan-reductions
                # over them may be empty
                warnings.filterwarnings("ignore", category=RuntimeWarning, module="numpy")
                warnings.filterwarnings("ignore", "Mean of empty slice", RuntimeWarning)
                warnings.filterwarnings("ignore", "Degrees of freedom", RuntimeWarning)
                try:
                    sections.append(fn(ctx, name))
                except SimulationError as error:
                    # a single simulate() call (a trajectory figure) failed: report, go on
                    ctx.integrity.fail(name, fn.__name__, error)
                    sections.append(
                        Section(
                            f"{name}: {fn.__name__} could not run",
                            name,
                            text=f"SimulationError: `{table_cell(str(error))[:600]}`",
                        )
                    )
            print(f"[{name}] {fn.__name__} done in {time.perf_counter() - start:.1f} s", flush=True)
    return sections, ctx
