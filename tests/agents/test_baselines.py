"""Baseline switching logic on scripted observations, and the gait-map maxima."""

import gymnasium as gym
import numpy as np
import pytest

import milligym  # noqa: F401
from milligym.agents import FixedGait, NaiveSwitcher, OracleSwitcher, RandomPolicy, make_policy
from milligym.analysis.gait_map import gait_map


@pytest.fixture(scope="module")
def env():
    return gym.make("MilliGait-v0")


def _obs(env, progress_mm):
    obs = np.zeros(env.observation_space.shape, np.float32)
    obs[0] = progress_mm
    return obs


def test_naive_switcher_hops_after_a_blocked_window(env):
    pol = NaiveSwitcher(env, window_s=1.0, hop_s=1.0, threshold=0.25)
    pol.reset(n_envs=1)
    run, hop = pol._run_action, pol._hop_action
    # first observation of an episode carries no progress: never counts
    np.testing.assert_array_equal(pol.act(_obs(env, 0.0)), run)
    # running well: stays running
    for _ in range(4):
        np.testing.assert_array_equal(pol.act(_obs(env, 15.0)), run)
    # blocked for one window (2 periods of 0.5 s): switches to hopping
    np.testing.assert_array_equal(pol.act(_obs(env, 0.1)), run)
    np.testing.assert_array_equal(pol.act(_obs(env, 0.1)), hop)
    # hops for H = 1 s (2 periods), then runs again with a fresh window
    np.testing.assert_array_equal(pol.act(_obs(env, 3.0)), hop)
    np.testing.assert_array_equal(pol.act(_obs(env, 3.0)), run)
    np.testing.assert_array_equal(pol.act(_obs(env, 0.0)), run)


def test_naive_switcher_is_batched_per_lane(env):
    pol = NaiveSwitcher(env, window_s=0.5, hop_s=0.5)
    pol.reset(n_envs=2)
    obs = np.stack([_obs(env, 0.0), _obs(env, 0.0)])
    pol.act(obs)
    actions = pol.act(np.stack([_obs(env, 15.0), _obs(env, 0.0)]))
    np.testing.assert_array_equal(actions[0], pol._run_action)
    np.testing.assert_array_equal(actions[1], pol._hop_action)


def test_oracle_hops_only_near_an_obstacle():
    env = gym.make("MilliGait-v0", obs_mode="privileged")
    pol = OracleSwitcher(env, trigger_mm=4.0)
    names = env.unwrapped.config.obs_names
    obs = np.zeros((3, len(names)), np.float32)
    obs[:, names.index("obstacle_distance_mm")] = [50.0, 2.0, 2.0]
    obs[:, names.index("obstacle_height_mm")] = [0.7, 0.7, 0.05]
    actions = pol.act(obs)
    np.testing.assert_array_equal(actions[0], pol._run_action)
    np.testing.assert_array_equal(actions[1], pol._hop_action)
    np.testing.assert_array_equal(actions[2], pol._run_action)


def test_oracle_needs_privileged_observation(env):
    with pytest.raises(ValueError, match="obs_mode='privileged'"):
        OracleSwitcher(env)


def test_fixed_gaits_use_the_gait_map_optima(env):
    run, hop = FixedGait(env, "run"), FixedGait(env, "hop")
    assert run.frequency_hz > 100 and hop.frequency_hz < 30
    assert hop.voltage_v > run.voltage_v
    with pytest.raises(ValueError, match="gait must be 'run' or 'hop'"):
        FixedGait(env, "walk")


def test_random_policy_is_seeded_and_in_space(env):
    a, b = RandomPolicy(env), RandomPolicy(env)
    a.reset(seed=1)
    b.reset(seed=1)
    obs = np.zeros((4, 12), np.float32)
    np.testing.assert_array_equal(a.act(obs), b.act(obs))
    assert np.all(np.abs(a.act(obs)) <= 1.0)


def test_make_policy_rejects_unknown_names(env):
    with pytest.raises(ValueError, match="unknown policy 'gallop'"):
        make_policy("gallop", env)
    with pytest.raises(ValueError, match="does not exist"):
        make_policy("missing/model.zip", env)


def test_gait_map_maxima_on_a_small_grid():
    result = gait_map(
        "biped", [2.0, 8.0, 200.0, 230.0], [60.0, 160.0], seeds=2, window_s=0.5, progress=False
    )
    hop, run = result.optimal_hopping, result.optimal_running
    assert hop is not None and run is not None
    assert hop.gait == "hop" and hop.frequency_hz <= 8.0 and hop.voltage_v == 160.0
    assert run.frequency_hz >= 200.0
    assert run.speed_mps > 2 * hop.speed_mps
    assert result.eta.shape == (2, 4)
    with pytest.raises(ValueError, match="voltages_v must be"):
        gait_map("biped", [2.0], [500.0], progress=False)


def test_corrupt_model_and_config_files(tmp_path, env):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip archive")
    with pytest.raises(ValueError, match="not a stable-baselines3 zip archive"):
        make_policy(str(bad), env)
    run = tmp_path / "run"
    run.mkdir()
    import zipfile

    with zipfile.ZipFile(run / "model.zip", "w") as archive:
        archive.writestr("data", "{}")
    (run / "config.json").write_text("{broken")
    with pytest.raises(ValueError, match="config.json is not valid JSON"):
        make_policy(str(run), env)
