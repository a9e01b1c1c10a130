"""evaluate.py: two policies x two episodes, outputs, and errors before any episode."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from milligym.evaluation import evaluate

ROOT = Path(__file__).resolve().parents[2]


def test_evaluate_two_policies_two_episodes(tmp_path):
    results = evaluate(["naive", "hop"], episodes=2, out_dir=tmp_path, progress=False)
    assert set(results) == {"naive", "hop"}
    for res in results.values():
        assert len(res.episodes["return"]) == 2
    data = json.loads((tmp_path / "results.json").read_text())
    assert data["meta"]["seeds"] == "1000000..1000001"
    assert (tmp_path / "results.csv").read_text().startswith("policy,")
    assert (tmp_path / "metrics.png").stat().st_size > 0
    assert (tmp_path / "trajectories.png").stat().st_size > 0
    # the same seeds give the same episodes
    again = evaluate(["hop"], episodes=2, progress=False)
    assert again["hop"].episodes["return"] == results["hop"].episodes["return"]


def test_evaluate_refuses_to_overwrite(tmp_path):
    evaluate(["hop"], episodes=1, out_dir=tmp_path, progress=False)
    with pytest.raises(ValueError, match="results.json exists"):
        evaluate(["hop"], episodes=1, out_dir=tmp_path, progress=False)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--policies", "gallop"], "unknown policy 'gallop'"),
        (["--policies", "nowhere/model.zip"], "does not exist"),
        (["--policies", "naive", "--course", "moon"], "unknown course 'moon'"),
        (["--policies", "naive", "--env-kwargs", "energy_weight=-1"], "energy_weight must be"),
        (["--policies", "naive", "--episodes", "0"], "episodes must be a positive integer"),
    ],
)
def test_evaluate_cli_errors_before_running(tmp_path, argv, message):
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "evaluate.py"),
            *argv,
            "--out",
            str(tmp_path / "out"),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert proc.returncode == 2
    assert message in proc.stderr
    assert not (tmp_path / "out" / "results.json").exists()
