"""MilliGait-v0: Gymnasium conventions, determinism, vector equality, blocking, bad input."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import milligym  # noqa: F401  (registers MilliGait-v0)
from milligym.envs import Course, MilliGaitEnv, Obstacle
from milligym.envs.course import WOOD

RUN = (200.0, 100.0)
HOP = (14.0, 160.0)


def test_gymnasium_checker_passes_without_warnings():
    env = gym.make("MilliGait-v0")
    with warnings_as_errors():
        check_env(env.unwrapped, skip_render_check=True)


def test_sb3_checker_passes_without_warnings():
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings_as_errors():
        sb3_checker.check_env(MilliGaitEnv(), warn=True)


def test_make_without_import_string():
    env = gym.make("milligym:MilliGait-v0")
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    assert env.spec.max_episode_steps == 56


def _rollout(env, seed, n_steps=12, policy=None):
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    out = [obs]
    for _ in range(n_steps):
        action = policy(obs) if policy else rng.uniform(-1, 1, 2).astype(np.float32)
        obs, reward, term, trunc, info = env.step(action)
        out.append(np.concatenate([obs, [reward, term, trunc, info["energy_j"]]]))
        if term or trunc:
            obs, _ = env.reset()
    return np.concatenate(out)


def test_determinism_rollout_same_seed_equal_different_differ():
    a = _rollout(gym.make("MilliGait-v0", randomize=True), seed=0)
    b = _rollout(gym.make("MilliGait-v0", randomize=True), seed=0)
    c = _rollout(gym.make("MilliGait-v0", randomize=True), seed=1)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"course": "random", "randomize": True, "sensor_noise": 0.5, "obs_mode": "privileged"}],
)
def test_make_vs_make_vec_lane_equality_with_autoresets(kwargs):
    n = 3
    steps = 100
    kwargs = {**kwargs, "control_period_s": 0.25}
    venv = gym.make_vec("MilliGait-v0", num_envs=n, max_episode_steps=6, **kwargs)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    obs, _ = venv.reset(seed=10)
    v_obs = [obs]
    v_rew = []
    for t in range(steps):
        obs, rew, term, trunc, _ = venv.step(actions[t])
        v_obs.append(obs)
        v_rew.append(rew)
    v_obs = np.array(v_obs)
    v_rew = np.array(v_rew)
    for lane in range(n):
        env = gym.make("MilliGait-v0", max_episode_steps=6, **kwargs)
        obs, _ = env.reset(seed=10 + lane)
        np.testing.assert_array_equal(obs, v_obs[0, lane])
        done = False
        for t in range(steps):
            if done:  # NEXT_STEP autoreset: this step resets, the action is ignored
                obs, _ = env.reset()
                reward = 0.0
                done = False
            else:
                obs, reward, term, trunc, _ = env.step(actions[t, lane])
                done = term or trunc
            np.testing.assert_array_equal(obs, v_obs[t + 1, lane])
            assert reward == v_rew[t, lane]


def test_pickle_and_async_vector_env():
    env = gym.make("MilliGait-v0")
    env.reset(seed=3)
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(np.zeros(2, np.float32))[0]
    b = clone.step(np.zeros(2, np.float32))[0]
    np.testing.assert_array_equal(a, b)
    venv = gym.make_vec("MilliGait-v0", num_envs=2, vectorization_mode="async")
    obs, _ = venv.reset(seed=0)
    obs, *_ = venv.step(np.zeros((2, 2), np.float32))
    assert obs.shape == (2, 12)
    venv.close()


def test_observations_inside_space_and_reward_parts():
    env = gym.make("MilliGait-v0", course="mixed", obs_mode="privileged", sensor_noise=1.0)
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(24):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1.2, 1.2, 2).astype(np.float32))
        assert env.observation_space.contains(obs)
        assert isinstance(reward, float) and isinstance(term, bool)
        assert reward == pytest.approx(info["reward_progress"] + info["reward_energy"])
        assert info["reward_progress"] == pytest.approx(1e3 * info["progress_m"])
        assert info["reward_energy"] == pytest.approx(-0.5 * 1e3 * info["energy_j"])
        if term or trunc:
            break


def _distance_after(env, drive, steps):
    env.reset(seed=0)
    action = env.unwrapped.to_normalized(*drive)
    for _ in range(steps):
        _, _, term, _, info = env.step(action)
        if term:
            break
    return info["distance_m"], info


def test_running_is_blocked_and_hopping_clears():
    wall = Course(goal_m=0.05, obstacles=(Obstacle(0.01, 1.0e-3, 2e-3),), base_surface=WOOD)
    env = gym.make("MilliGait-v0", course=wall)
    dist, info = _distance_after(env, RUN, 12)
    assert dist < 0.0105  # stuck at the 10 mm face
    assert info["face_hits"] > 0
    low = Course(goal_m=0.05, obstacles=(Obstacle(0.01, 0.7e-3, 2e-3),), base_surface=WOOD)
    env = gym.make("MilliGait-v0", course=low)
    dist, _ = _distance_after(env, HOP, 12)
    assert dist > 0.013  # hopped over


def test_action_clipping_is_flagged_and_physical_mode():
    env = gym.make("MilliGait-v0")
    env.reset(seed=0)
    *_, info = env.step(np.array([2.0, 0.0], np.float32))
    assert info["action_clipped"] and info["frequency_hz"] == pytest.approx(400.0)
    env = gym.make("MilliGait-v0", action_mode="physical")
    env.reset(seed=0)
    assert env.action_space.low.tolist() == [1.0, 0.0]
    *_, info = env.step(np.array([200.0, 100.0], np.float32))
    assert info["frequency_hz"] == pytest.approx(200.0) and not info["action_clipped"]
    unwrapped = env.unwrapped
    assert unwrapped.to_physical(unwrapped.to_normalized(37.0, 55.0)) == pytest.approx((37.0, 55.0))


@pytest.mark.parametrize(
    ("action", "match"),
    [
        (np.array([np.nan, 0.0]), "action must be finite"),
        (np.array([np.inf, 0.0]), "action must be finite"),
        (np.zeros(3), r"action must have shape \(2,\)"),
        (np.zeros((2, 2)), r"action must have shape \(2,\)"),
    ],
)
def test_bad_actions(action, match):
    env = gym.make("MilliGait-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=match):
        env.step(action)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"robot": "nobot"}, "unknown robot 'nobot'"),
        ({"course": "moon"}, "unknown course 'moon'"),
        ({"control_period_s": 0.0}, r"control_period_s must be in \[0.001, 10\] s"),
        ({"control_period_s": float("nan")}, "control_period_s must be finite"),
        ({"energy_weight": -1.0}, "energy_weight must be >= 0"),
        ({"action_mode": "raw"}, "action_mode must be one of"),
        ({"obs_mode": "x-ray"}, "obs_mode must be one of"),
        ({"frequency_range_hz": (10.0, 5.0)}, "frequency_range_hz must satisfy"),
        ({"voltage_range_v": (0.0, 300.0)}, "exceeds robot 'biped'"),
        ({"history_length": -1}, r"history_length must be an integer in \[0, 64\]"),
        ({"sensor_noise": -0.1}, r"sensor_noise must be in \[0, 10\]"),
        ({"render_mode": "ascii"}, "render_mode must be one of"),
    ],
)
def test_bad_env_kwargs(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("MilliGait-v0", **kwargs)


def test_rendered_frame():
    env = gym.make("MilliGait-v0", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    frame = env.render()
    assert frame.shape == (240, 640, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # something was drawn


def test_record_video(tmp_path):
    pytest.importorskip("moviepy")
    env = gym.make("MilliGait-v0", render_mode="rgb_array")
    env = gym.wrappers.RecordVideo(
        env, str(tmp_path), episode_trigger=lambda k: True, disable_logger=True
    )
    env.reset(seed=0)
    for _ in range(6):
        env.step(np.zeros(2, np.float32))
    env.close()
    videos = list(tmp_path.glob("*.mp4"))
    assert videos and videos[0].stat().st_size > 1000


class warnings_as_errors:
    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("error")

    def __exit__(self, *exc):
        self._ctx.__exit__(*exc)
