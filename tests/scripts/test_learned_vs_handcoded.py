"""benchmarks/learned_vs_handcoded.py: the parts that need no trained run (a run is
benchmarked end to end in test_train.py)."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

from milligym.envs.task import TaskConfig

ROOT = Path(__file__).resolve().parents[2]


def _benchmark():
    spec = importlib.util.spec_from_file_location(
        "learned_vs_handcoded", ROOT / "benchmarks" / "learned_vs_handcoded.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_run_plays_with_the_observation_options_it_was_trained_with(tmp_path):
    bench = _benchmark()
    run = tmp_path / "run"
    run.mkdir()
    env_kwargs = {"robot": "biped", "history_length": 8, "randomize": True}
    (run / "config.json").write_text(json.dumps({"env_kwargs": env_kwargs}))
    assert bench.run_observation(run) == {"history_length": 8}
    (run / "config.json").write_text(json.dumps({"env_kwargs": {"robot": "biped"}}))
    assert bench.run_observation(run) == {}
    # every such option is a real task option
    options = {f.name for f in dataclasses.fields(TaskConfig)}
    assert set(bench.OBSERVATION_OPTIONS) <= options


def _run(folder: Path, **config) -> Path:
    folder.mkdir()
    (folder / "config.json").write_text(json.dumps(config))
    return folder


def test_only_runs_that_differ_in_their_seed_are_pooled_as_seeds(tmp_path):
    bench = _benchmark()
    base = {"algo": "ppo", "env_kwargs": {"obs_mode": "privileged"}, "versions": {"x": "1"}}
    a = _run(tmp_path / "a", **base, seed=0, train_seed=10)
    b = _run(tmp_path / "b", **{**base, "versions": {"x": "2"}}, seed=1, train_seed=11)
    hidden = {"obs_mode": "privileged", "hide_privileged": ["robot"]}
    c = _run(tmp_path / "c", **{**base, "env_kwargs": hidden}, seed=0, train_seed=10)
    assert bench.seed_groups([a, c, b]) == [[a, b], [c]]


def test_the_table_has_one_mean_over_seeds_per_configuration():
    bench = _benchmark()
    stat = {"mean": 1.0, "ci_low": 0.0, "ci_high": 2.0}
    row = {"return": stat, "success": 1.0, "energy_per_mm_mj": 1.0, "minus_reactive": stat}
    groups = [
        {"runs": ["r/a", "r/b"], "mean": 10.0, "sd": 1.0, "normalized_mean": 0.2},
        {"runs": ["r/c"], "mean": 20.0, "sd": 0.0, "normalized_mean": None},
    ]
    entry = {
        "entry": "biped/tracked/nominal",
        "policies": {"reactive": row},
        "strongest_hand_coded": "reactive",
        "seed_groups": groups,
    }
    text = bench.markdown([entry])
    assert "mean (sd) over seeds: a, b** | **10.0 (1.0)**" in text
    assert "mean (sd) over seeds: c** | **20.0 (0.0)**" in text
    # a table written before the groups existed keeps its one pooled row
    legacy = {k: v for k, v in entry.items() if k != "seed_groups"}
    legacy.update(learned_mean_over_seeds=12.0, learned_sd_over_seeds=2.0)
    assert "**12.0 (2.0)**" in bench.markdown([legacy])
