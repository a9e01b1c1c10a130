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
