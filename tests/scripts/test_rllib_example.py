"""examples/rllib_ppo.py: RLlib PPO on MilliGait-v0, two short iterations on a local Ray cluster."""

import importlib.util
import math
from pathlib import Path

import pytest

pytest.importorskip(
    "ray.rllib", reason="RLlib is not installed (pip install 'ray[default,rllib]' torch)"
)
pytest.importorskip("torch", reason="RLlib's PPO here uses torch, which is not installed")

import gymnasium as gym  # noqa: E402
import ray  # noqa: E402
import torch  # noqa: E402

import milligym  # noqa: E402,F401

ROOT = Path(__file__).resolve().parents[2]


def _load_example():
    path = ROOT / "examples" / "rllib_ppo.py"
    spec = importlib.util.spec_from_file_location("rllib_ppo_example", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


example = _load_example()


@pytest.fixture(scope="module")
def local_ray():
    """A fresh 2-CPU local Ray instance ("local": never joins a cluster left running)."""
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_env_kwargs_reach_env_config_on_top_of_the_defaults():
    """--env-kwargs is a JSON object merged over on_simulation_error='truncate'."""
    args = example.parse_args(["--env-kwargs", '{"course": "flat", "energy_weight": 0.1}'])
    config = example.build_config(args)
    assert config.env == "milligym:MilliGait-v0"
    assert config.env_config == {
        "on_simulation_error": "truncate",
        "course": "flat",
        "energy_weight": 0.1,
    }
    for bad in ("[1, 2]", "{course: flat}"):
        with pytest.raises(SystemExit):
            example.parse_args(["--env-kwargs", bad])


def test_ppo_trains_two_iterations_and_writes_a_checkpoint(local_ray, tmp_path):
    """Two iterations with one env runner: steps grow, losses are finite, checkpoint loads."""
    checkpoint = tmp_path / "ppo"
    summary = example.main(
        [
            "--iterations",
            "2",
            "--env-runners",
            "1",
            "--envs-per-runner",
            "1",
            "--train-batch-size",
            "256",
            "--minibatch-size",
            "64",
            "--num-epochs",
            "2",
            "--seed",
            "3",
            "--checkpoint",
            str(checkpoint),
        ]
    )
    history = summary["history"]
    assert [row["training_iteration"] for row in history] == [1, 2]
    steps = [row["num_env_steps_sampled_lifetime"] for row in history]
    assert 0 < steps[0] < steps[1], steps
    assert summary["num_env_steps_sampled_lifetime"] == steps[-1]
    for row in history:
        assert set(row["learner"]) == set(example.LEARNER_KEYS), row["learner"]
        assert all(math.isfinite(v) for v in row["learner"].values()), row["learner"]
    # 256 steps per iteration > the 56-step time limit: episodes have finished
    assert summary["episode_return_mean"] is not None
    assert math.isfinite(summary["episode_return_mean"])
    assert summary["num_episodes_lifetime"] >= 4

    assert summary["checkpoint"] == str(checkpoint.resolve())
    assert (checkpoint / "rllib_checkpoint.json").is_file()
    assert (checkpoint / "algorithm_state.pkl").is_file()
    module_dir = checkpoint / "learner_group" / "learner" / "rl_module" / "default_policy"
    assert (module_dir / "module_state.pkl").is_file()

    # the saved policy loads on its own and maps an env observation to an action distribution
    from ray.rllib.core.rl_module.rl_module import RLModule

    module = RLModule.from_checkpoint(module_dir)
    obs, _ = gym.make("MilliGait-v0").reset(seed=0)
    with torch.no_grad():
        out = module.forward_inference({"obs": torch.from_numpy(obs[None])})
    dist_inputs = out["action_dist_inputs"]
    assert dist_inputs.shape == (1, 4)  # mean and log-std of the 2-D Box action
    assert torch.isfinite(dist_inputs).all()
