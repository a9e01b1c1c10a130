"""The package's architecture as checked contracts (pyproject.toml [tool.importlinter])."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_layers_and_no_import_cycles():
    """physics <- envs / analysis <- agents <- evaluation / training <- entry points, and
    no cycle between sibling modules (lint-imports, as CI runs it)."""
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[dev]')")
    run = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    assert "BROKEN" not in run.stdout
