"""The leg-module robustness benchmark runs and reports per preset."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "sagittal_robustness.py"


def test_robustness_benchmark_reports_failed_lanes_per_preset():
    out = subprocess.run(
        [
            sys.executable,
            str(SCRIPT),
            "--robots",
            "biped_modules",
            "--duration",
            "1",
            "--realisations",
            "1",
            "--chunk-s",
            "0.5",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert "biped_modules: 0 of 40 lanes failed within 1 s" in out.stdout


def test_robustness_benchmark_names_a_bad_robot():
    out = subprocess.run(
        [sys.executable, str(SCRIPT), "--robots", "table2"], capture_output=True, text=True
    )
    assert out.returncode == 2
    assert (
        "--robots ['table2']: allowed: biped_modules, hexapod_modules, quadruped_modules"
        in out.stderr
    )
