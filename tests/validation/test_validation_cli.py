"""Smoke test of ``python -m milligym.validate --quick`` (the paper-vs-model report) and of
the command line (``milligym.validation.__main__``, its ``milligym.validate`` alias)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from milligym import validate
from milligym.physics import robot_names

ROOT = Path(__file__).resolve().parents[2]

EXPECTED_ROWS = (
    "Jump height (CoM peak-to-peak) at 2 Hz, 160 V [Fig. 9]",
    "Max jump height below 10 Hz at 160 V",
    "Mean speed at 5 Hz, 160 V vs paper sim [Fig. 10]",
    "Mean speed at 200 Hz, 100 V vs paper exp [Fig. 11]",
    "Hop->run transition at 160 V, nominal vs paper sim",
    "Hop->run transition at 160 V, 50 % point of 8 seeds vs paper exp",
    "Charging energy per switch, +/-20 V square wave [bipolar]",
    "Charging energy per switch, +/-20 V square wave [literal]",
    "Drive power at 200 Hz, 120 V [bipolar]",
    "Drive power at 200 Hz, 120 V [literal]",
    "Energy per jump (one forcing period) at 2 Hz, 160 V [literal]",
    "Cost of transport eta at 2 Hz, 160 V [bipolar]",
    "Cost of transport eta at 200 Hz, 120 V [literal]",
    "Psi_z,max decreases with mode angle [Fig. 6]",
)
EXPECTED_FIGURES = (
    "fig04_sweep_table2.png",
    "fig06_07_mode_angle_table2.png",
    "fig09_z_2Hz_160V_table2.png",
    "fig10_y_5Hz_160V_table2.png",
    "fig11_y_200Hz_100V_table2.png",
    "fig15_mems_20V.png",
)


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validation")
    assert validate.main(["--quick", "--out", str(out), "--no-progress"]) == 0
    return out


def test_quick_report_has_header_and_rows(quick_report):
    text = (quick_report / "validation.md").read_text(encoding="utf-8")
    assert "python -m milligym.validate --quick --out" in text
    assert "milligym version:" in text and "Wall time:" in text and "Date:" in text
    for row in EXPECTED_ROWS:
        assert f"| {row}" in text, row
    # every table row carries a verdict, and misses carry a reason
    assert text.count("**PASS**") + text.count("**FAIL**") > 20
    assert "## Reasons for the misses" in text


def test_quick_report_figures_exist(quick_report):
    for name in EXPECTED_FIGURES:
        path = quick_report / "figures" / name
        assert path.is_file() and path.stat().st_size > 10_000, name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"figures/{name}" in (quick_report / "validation.md").read_text(encoding="utf-8")


def test_quick_report_json_matches_markdown(quick_report):
    data = json.loads((quick_report / "validation.json").read_text(encoding="utf-8"))
    assert data["settings"]["quick"] is True
    verdicts = {c["verdict"] for c in data["checks"]}
    assert verdicts <= {"PASS", "FAIL", "info"}
    for check in data["checks"]:
        assert check["passed"] is not False or check["note"], check["name"]
        assert all(key in data["reasons"] for key in check["reasons"])
    # a few numbers that must hold by construction of the presets (no mechanics involved)
    by_name = {c["name"]: c for c in data["checks"]}
    assert by_name["Charging energy per switch, +/-20 V square wave [bipolar] [Sec. 6.1]"]["passed"]
    assert by_name["Drive power at 200 Hz, 120 V [bipolar] [Table 1 'run']"]["passed"]


def test_quick_report_kernel_health(quick_report):
    """Every lane ran and no impact gained kinetic energy.

    (``cone_fail`` is reported in validation.md, not asserted: rare no-slip impacts whose
    sticking impulse would pull do occur, see the report's kernel-health section.)
    """
    data = json.loads((quick_report / "validation.json").read_text(encoding="utf-8"))
    health = data["integrity"]
    assert health["lanes"] > 1000
    assert data["failed_lanes"] == 0, health["examples"]
    assert health["ke_gain"] == 0


def test_default_robots_are_present_presets():
    robots = validate.default_robots()
    assert robots and all(name in robot_names() for name in robots)
    assert "table2" in robots


def test_unknown_robot_is_refused(tmp_path, capsys):
    assert validate.main(["--quick", "--out", str(tmp_path), "--robots", "no-such-robot"]) == 2
    assert "no validation for no-such-robot" in capsys.readouterr().err


def test_future_preset_sections_run(tmp_path, monkeypatch):
    """A future multi-leg preset is validated once it exists (here: table2 standing in)."""
    from milligym.physics import presets

    monkeypatch.setitem(presets.PRESETS, "hexapod", presets.table2)
    assert "hexapod" in validate.default_robots()
    settings = validate.Settings.fast()
    sections, ctx = validate.run_validation(["hexapod"], tmp_path, settings, progress=False)
    names = [c.name for sec in sections for c in sec.checks]
    assert "Max jump height below 10 Hz [Sec. 6.2, Table 1]" in names
    assert "Top mean speed [Table 1, Sec. 7]" in names
    assert ctx.integrity.failed == 0


def test_both_module_names_run_the_same_command():
    # this checkout first, whatever an editable install points at
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    for module in ("milligym.validate", "milligym.validation"):
        out = subprocess.run(
            [sys.executable, "-m", module, "--help"],
            capture_output=True,
            text=True,
            check=True,
            env={**os.environ, "PYTHONPATH": path},
        ).stdout
        assert out.startswith("usage: python -m milligym.validate"), module
        for option in ("--out", "--quick", "--robots", "--no-progress", "--backend"):
            assert option in out, (module, option)


def test_alias_reexports_the_package():
    import milligym.validation as package
    from milligym.validation import __main__ as cli

    assert validate.main is cli.main and validate.build_parser is cli.build_parser
    for name in validate.__all__:
        if name not in ("main", "build_parser"):
            assert getattr(validate, name) is getattr(package, name), name
