"""Command line: ``python -m milligym.validation`` (or ``python -m milligym.validate``).

Writes ``<out>/validation.md``, ``<out>/validation.json`` and ``<out>/figures/*.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import sys
import time
from pathlib import Path

from milligym._version import __version__
from milligym.backends import add_backend_arguments, backend_from_args
from milligym.validation.checks import fit_label
from milligym.validation.markdown import render_markdown
from milligym.validation.report import REASONS, Section, Settings
from milligym.validation.runner import Integrity
from milligym.validation.suites import default_robots, run_validation

#: the command shown in --help and recorded in the report
PROG = "python -m milligym.validate"


def build_parser() -> argparse.ArgumentParser:
    """The command-line options (``--out``, ``--quick``, ``--robots``, backends)."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Compare the paper's numbers with the model's; write validation.md, "
        "validation.json and figures/*.png.",
    )
    parser.add_argument(
        "--out", type=Path, default=Path("docs"), help="output directory (default: docs)"
    )
    parser.add_argument(
        "--quick", action="store_true", help="coarse grids and fewer seeds (smoke test, < ~60 s)"
    )
    parser.add_argument(
        "--robots",
        nargs="+",
        default=None,
        metavar="NAME",
        help="presets to validate (default: every preset with validators: "
        f"{', '.join(default_robots())})",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress output")
    add_backend_arguments(parser)
    return parser


def json_report(
    sections: list[Section],
    command: str,
    settings: Settings,
    wall_s: float,
    integrity: Integrity,
    started: dt.datetime,
) -> dict:
    """The content of ``validation.json``: the run, its settings, kernel health, reasons
    and every check with its verdict (``wall_s``: run time in s)."""
    return {
        "command": command,
        "date": started.isoformat(timespec="seconds"),
        "version": __version__,
        "wall_time_s": round(wall_s, 2),
        "settings": dataclasses.asdict(settings),
        "failed_lanes": integrity.failed,
        "integrity": dataclasses.asdict(integrity),
        "reasons": REASONS,
        "checks": [
            dataclasses.asdict(c) | {"verdict": c.verdict, "fit": fit_label(c)}
            for sec in sections
            for c in sec.checks
        ],
    }


def main(argv: list[str] | None = None) -> int:
    """Run the validation and write the report; returns the exit code (2: unknown robot)."""
    args_list = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(args_list)
    available = default_robots()
    robots = args.robots or available
    unknown = [r for r in robots if r not in available]
    if unknown:
        print(
            f"error: no validation for {', '.join(unknown)}; available: {', '.join(available)}",
            file=sys.stderr,
        )
        return 2
    settings = Settings.fast() if args.quick else Settings.full()
    started = dt.datetime.now(dt.UTC)
    t0 = time.perf_counter()
    out_dir: Path = args.out
    out_dir.mkdir(parents=True, exist_ok=True)
    with backend_from_args(args, parser) as backend:
        sections, ctx = run_validation(
            robots, out_dir, settings, progress=not args.no_progress, backend=backend
        )
    wall = time.perf_counter() - t0
    command = " ".join([PROG, *args_list])
    text = render_markdown(sections, command, settings, wall, ctx.integrity, started)
    (out_dir / "validation.md").write_text(text, encoding="utf-8")
    payload = json_report(sections, command, settings, wall, ctx.integrity, started)
    (out_dir / "validation.json").write_text(json.dumps(payload, indent=2), encoding="utf-8")
    checks = payload["checks"]
    n_pass = sum(c["verdict"] == "PASS" for c in checks)
    n_fail = sum(c["verdict"] == "FAIL" for c in checks)
    print(f"{n_pass} PASS, {n_fail} FAIL; wrote {out_dir / 'validation.md'} in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
