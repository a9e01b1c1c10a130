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


def test_v1_is_the_default_and_scores_against_oracle_and_best_fixed(tmp_path):
    """evaluate.py on v1 (the default id): the v1 baselines, mission success (arrival
    within the budget), and normalised scores / headroom against the best fixed drive
    searched on the same episodes."""
    out = tmp_path / "v1"
    proc = subprocess.run(
        [
            sys.executable,
            "evaluate.py",
            "--episodes",
            "2",
            "--policies",
            "reactive",
            "oracle",
            "--out",
            str(out),
            "--no-progress",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    meta = json.loads((out / "results.json").read_text())["meta"]
    assert meta["env_id"] == "MilliGait-v1"
    scores = json.loads((out / "scores.json").read_text())
    assert set(scores["normalized_score"]) == {"reactive"}
    assert scores["headroom"]["best_hand_coded"] in ("reactive", "best_fixed")
    assert 0.0 <= scores["headroom"]["value"] <= 1.0
    assert scores["oracle_return"] >= scores["best_fixed_return"]


def test_v1_success_is_arrival_within_the_budget():
    results = evaluate(["constant:1:1"], episodes=2, progress=False)
    assert results["constant:1:1"].episodes["success"] == [0.0, 0.0]


@pytest.mark.parametrize(
    "extra", [["--robot", "biped"], ["--seed-base", "2000000"], ["--randomize"]]
)
def test_v1_suite_refuses_options_it_sets_itself(tmp_path, extra):
    proc = subprocess.run(
        [sys.executable, "evaluate.py", "--suite", "standard", "--out", str(tmp_path), *extra],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 2 and "cannot be combined" in proc.stderr
