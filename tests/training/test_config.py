"""Which hyperparameter file and per-robot defaults a run resolves to."""

import pytest

pytest.importorskip("stable_baselines3")

from milligym.training.args import parse_args  # noqa: E402
from milligym.training.config import check_resume_options, load_hyperparams, resolve  # noqa: E402


def test_v1_runs_take_the_v1_file_and_their_robots_defaults():
    biped = load_hyperparams("ppo", "MilliGait-v1", "biped")
    quad = load_hyperparams("ppo", "MilliGait-v1", "quadruped")
    assert biped["file"] == quad["file"] == "ppo_v1.json"
    assert biped["warm_start"] == {"teacher": "oracle", "episodes": 1024, "epochs": 50}
    assert biped["kwargs"]["ent_coef"] == 0.0
    assert quad["kwargs"]["ent_coef"] == 0.01 and quad["kwargs"]["n_steps"] == 128
    assert "robots" not in quad and "sensing" not in quad
    # the oracle teaches tracked students only: onboard runs default to the planner
    onboard = load_hyperparams("ppo", "MilliGait-v1", "quadruped", "onboard")
    assert onboard["warm_start"] == {"teacher": "planner", "episodes": 4096, "epochs": 50}
    assert onboard["kwargs"]["ent_coef"] == 0.01
    hexapod = load_hyperparams("ppo", "MilliGait-v1", "hexapod", "tracked")
    assert hexapod["warm_start"]["teacher"] == "planner"
    v0 = load_hyperparams("ppo", "MilliGait-v0", "quadruped")
    assert v0["file"] == "ppo.json" and v0.get("warm_start") is None


def test_resolved_v1_run_records_palette_randomisation_robot_and_warm_start():
    config = resolve(parse_args(["--robot", "hexapod", "--warm-start-episodes", "8"]))
    assert config["env_id"] == "MilliGait-v1" and config["action_palette"] == "gaits"
    assert config["env_kwargs"] == {"randomize": True, "robot": "hexapod"}
    assert config["warm_start"] == {"teacher": "planner", "episodes": 8, "epochs": 50}
    assert config["hyperparams"]["ent_coef"] == 0.01
    assert resolve(parse_args(["--warm-start", "none"]))["warm_start"] is None
    onboard = resolve(parse_args(["--env-kwargs", "obs_mode='onboard'"]))
    assert onboard["warm_start"]["teacher"] == "planner"
    assert resolve(parse_args([]))["warm_start"]["teacher"] == "oracle"


def test_a_run_saved_before_an_option_existed_resumes_with_that_options_old_value():
    saved = resolve(parse_args(["--env-id", "MilliGait-v0"]))
    del saved["critic"]  # configurations written before --critic existed
    check_resume_options(parse_args(["--resume", "old", "--critic", "own"]), saved)
    with pytest.raises(ValueError, match="--critic cannot change .*started with 'own'"):
        check_resume_options(parse_args(["--resume", "old", "--critic", "privileged"]), saved)
    # a warm start saved before --dagger-rounds existed had none
    saved = resolve(parse_args(["--robot", "quadruped"]))
    assert "dagger_rounds" not in saved["warm_start"]
    check_resume_options(parse_args(["--resume", "old", "--dagger-rounds", "0"]), saved)
    with pytest.raises(ValueError, match="--dagger-rounds cannot change"):
        check_resume_options(parse_args(["--resume", "old", "--dagger-rounds", "1"]), saved)
