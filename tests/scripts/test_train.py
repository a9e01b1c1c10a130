"""train.py smoke runs (a few hundred steps per algorithm), resume, and evaluate on it."""

import json
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]


def _train(tmp_path, *extra, name="run"):
    cmd = [
        sys.executable,
        str(ROOT / "train.py"),
        # the fast v0 task unless a test names its env (or resumes a run, which keeps its own)
        *([] if {"--env-id", "--resume"} & set(extra) else ["--env-id", "MilliGait-v0"]),
        "--output-dir",
        str(tmp_path),
        "--run-name",
        name,
        "--n-envs",
        "4",
        "--eval-freq",
        "128",
        "--eval-episodes",
        "2",
        "--checkpoint-freq",
        "128",
        "--progress",
        "false",
        *extra,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=tmp_path)


@pytest.mark.parametrize(
    ("algo", "extra"),
    [
        ("ppo", ["--hp", "n_steps=32", "batch_size=64"]),
        ("a2c", []),
        ("sac", ["--hp", "learning_starts=64"]),
        ("td3", ["--hp", "learning_starts=64"]),
        ("recurrentppo", ["--hp", "n_steps=32", "batch_size=64"]),
    ],
)
def test_train_each_algorithm_writes_a_run_folder(tmp_path, algo, extra):
    proc = _train(tmp_path, "--algo", algo, "--total-timesteps", "256", *extra, name=algo)
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / algo
    for name in (
        "model.zip",
        "model.vecnormalize.pkl",
        "best_model.zip",
        "config.json",
        "summary.json",
    ):
        assert (run / name).is_file(), name
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["timesteps"] >= 256
    config = json.loads((run / "config.json").read_text())
    assert config["algo"] == algo and config["eval_seed_base"] == 900_000


def test_resume_continues_the_timestep_count(tmp_path):
    proc = _train(tmp_path, "--total-timesteps", "256", "--hp", "n_steps=32", "batch_size=64")
    assert proc.returncode == 0, proc.stderr[-2000:]
    proc = _train(tmp_path, "--resume", str(tmp_path / "run"), "--total-timesteps", "512")
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["timesteps"] >= 512 and summary["resumed_from"]


def test_existing_run_folder_is_not_overwritten(tmp_path):
    assert (
        _train(
            tmp_path, "--total-timesteps", "128", "--hp", "n_steps=32", "batch_size=64"
        ).returncode
        == 0
    )
    proc = _train(tmp_path, "--total-timesteps", "128")
    assert proc.returncode == 2 and "exists" in proc.stderr


def test_evaluate_loads_what_train_saved(tmp_path):
    assert (
        _train(
            tmp_path, "--total-timesteps", "256", "--hp", "n_steps=32", "batch_size=64"
        ).returncode
        == 0
    )
    proc = subprocess.run(
        [
            sys.executable,
            str(ROOT / "evaluate.py"),
            "--env",
            "MilliGait-v0",
            "--policies",
            "naive",
            str(tmp_path / "run"),
            "--episodes",
            "2",
            "--out",
            str(tmp_path / "eval"),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = json.loads((tmp_path / "eval" / "results.json").read_text())
    assert any(name.startswith("sb3:ppo") for name in data["episodes"])
    # the v0 model on v1 (evaluate.py's default id): refused, naming the id to use
    wrong = subprocess.run(
        [
            sys.executable,
            str(ROOT / "evaluate.py"),
            "--policies",
            str(tmp_path / "run"),
            "--episodes",
            "1",
            "--out",
            str(tmp_path / "eval1"),
            "--no-progress",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert wrong.returncode == 2 and "--env MilliGait-v0" in wrong.stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "dqn"], "invalid choice"),
        (["--env-kwargs", "course"], "key=value"),
        (["--env-id", "NoSuchEnv-v9"], "not registered"),
        (["--total-timesteps", "-5"], "must be a positive integer"),
        (["--device", "tpu"], "--device must be"),
    ],
)
def test_train_bad_options(tmp_path, argv, message):
    proc = _train(tmp_path, *argv)
    assert proc.returncode == 2
    assert message in proc.stderr


def test_v1_warm_started_run_clones_acts_on_the_palette_and_resumes(tmp_path):
    from milligym.agents.sb3_policy import SB3Policy
    from milligym.envs.task import TaskConfig

    small = [
        "--env-id",
        "MilliGait-v1",
        "--warm-start",
        "reactive",
        "--warm-start-episodes",
        "16",
        "--warm-start-epochs",
        "2",
        "--hp",
        "n_steps=32",
        "batch_size=64",
    ]
    proc = _train(tmp_path, *small, "--total-timesteps", "256", name="ws")
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "ws"
    config = json.loads((run / "config.json").read_text())
    assert config["hyperparameter_file"] == "ppo_v1.json"
    assert config["action_palette"] == "gaits" and config["env_kwargs"]["randomize"] is True
    report = json.loads((run / "warm_start.json").read_text())
    assert report["teacher"] == "reactive" and report["episodes"] == 16
    assert 0.0 <= report["accuracy"] <= 1.0 and report["steps"] >= 16
    policy = SB3Policy(TaskConfig(version="v1", robot="biped"), run)
    assert policy.action_set == "gaits"
    import numpy as np

    steps = np.load(run / "eval" / "evaluations.npz")["timesteps"]
    assert steps[0] == 0 and list(steps[1:]) == [128, 256]  # the clone itself is evaluated
    # the learned-vs-hand-coded benchmark plays it beside the tuned switchers
    out, cache = tmp_path / "bench.json", tmp_path / "refs.pkl"

    def benchmark(out):
        return subprocess.run(
            [
                sys.executable,
                str(ROOT / "benchmarks" / "learned_vs_handcoded.py"),
                "--runs",
                str(run),
                "--episodes",
                "3",
                "--modes",
                "tracked",
                "--shifted",
                "--best-fixed-seeds",
                "1",
                "--out",
                str(out),
                "--cache",
                str(cache),
            ],
            capture_output=True,
            text=True,
            timeout=600,
            cwd=tmp_path,
        )

    bench = benchmark(out)
    assert bench.returncode == 0, bench.stderr[-2000:]
    entries = json.loads(out.read_text())["entries"]
    # its references are kept: a second benchmark of the run on the same episodes plays
    # them from the cache (nothing new written) and reports the same figures
    kept = cache.read_bytes()
    kinds = sorted(key[0] for key in pickle.loads(kept)["entries"])
    assert kinds == ["best-fixed"] * 2 + ["hand-coded"] * 4 + ["oracle"] * 2
    bench = benchmark(tmp_path / "again.json")
    assert bench.returncode == 0, bench.stderr[-2000:]
    assert cache.read_bytes() == kept
    again = json.loads((tmp_path / "again.json").read_text())["entries"]

    def references(entries):
        return [{k: v for k, v in e["policies"].items() if k != str(run)} for e in entries]

    assert references(again) == references(entries)
    assert [e["entry"] for e in entries] == ["biped/tracked/nominal", "biped/tracked/randomized"]
    names = set(entries[0]["policies"])
    fixed = [n for n in names if n.startswith("best fixed (")]
    assert len(fixed) == 1 and names == {"reactive", "planner", "oracle", str(run), *fixed}
    assert entries[0]["policies"][str(run)]["return"]["n"] == 3
    assert entries[0]["policies"][fixed[0]]["return"]["n"] == 3  # played on the same episodes
    # the paired difference to the entry's strongest hand-coded policy (best mean return)
    policies = entries[0]["policies"]
    strongest = entries[0]["strongest_hand_coded"]
    assert strongest in {"reactive", "planner", *fixed}
    assert all(
        policies[strongest]["return"]["mean"] >= policies[n]["return"]["mean"]
        for n in {"reactive", "planner", *fixed}
    )
    assert policies[str(run)]["minus_strongest"]["n"] == 3
    # the normalised score: 0 at the strongest hand-coded policy, 1 at the oracle
    from milligym.agents.scores import normalized_score

    assert policies["oracle"]["return"]["n"] == 3
    assert policies[str(run)]["normalized"]["value"] == pytest.approx(
        normalized_score(
            policies[str(run)]["return"]["mean"],
            policies[strongest]["return"]["mean"],
            policies["oracle"]["return"]["mean"],
        )
    )
    # a resume continues without a second warm start, and may not change it
    proc = _train(tmp_path, "--resume", str(run), "--total-timesteps", "512")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "warm start:" not in proc.stdout
    proc = _train(
        tmp_path, "--resume", str(run), "--total-timesteps", "768", "--warm-start", "planner"
    )
    assert proc.returncode == 2 and "--warm-start cannot change" in proc.stderr


def test_a_privileged_critic_run_trains_on_privileged_lanes_and_acts_on_tracked_ones(tmp_path):
    import numpy as np

    from milligym.agents.sb3_policy import SB3Policy
    from milligym.envs.sensing import N_PRIVILEGED_FEATURES
    from milligym.envs.task import TaskConfig

    argv = ["--env-id", "MilliGait-v1", "--critic", "privileged", "--warm-start", "reactive"]
    argv += ["--warm-start-episodes", "8", "--warm-start-epochs", "2"]
    proc = _train(tmp_path, *argv, "--total-timesteps", "128", "--hp", "n_steps=32", name="pc")
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "pc"
    assert json.loads((run / "config.json").read_text())["critic"] == "privileged"
    tracked = TaskConfig(version="v1", robot="biped").resolved()
    policy = SB3Policy(tracked, run)
    width = len(tracked.obs_names)
    assert policy.model.observation_space.shape == (width + N_PRIVILEGED_FEATURES,)
    obs = np.random.default_rng(0).normal(size=(6, width)).astype(np.float32)
    policy.reset(n_envs=6)
    actions = policy.act(obs)
    assert actions.shape == (6, 2) and np.isfinite(actions).all()
    # on privileged lanes (its periodic evaluation) it takes the whole observation
    privileged = TaskConfig(version="v1", robot="biped", obs_mode="privileged").resolved()
    assert SB3Policy(privileged, run)._unread == 0
    # a resume may not change what the critic sees
    proc = _train(tmp_path, "--resume", str(run), "--total-timesteps", "256", "--critic", "own")
    assert proc.returncode == 2 and "--critic cannot change" in proc.stderr


def test_a_run_that_hid_privileged_groups_plays_without_them(tmp_path):
    import numpy as np

    from milligym.agents.sb3_policy import SB3Policy
    from milligym.envs.sensing import hidden_features
    from milligym.envs.task import TaskConfig

    argv = ["--env-id", "MilliGait-v1", "--warm-start", "none", "--env-kwargs"]
    argv += ["obs_mode='privileged'", "hide_privileged=('robot',)"]
    proc = _train(tmp_path, *argv, "--total-timesteps", "128", "--hp", "n_steps=32", name="hid")
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "hid"
    # on the whole privileged observation it zeroes what it was trained without
    whole = TaskConfig(version="v1", robot="biped", obs_mode="privileged").resolved()
    policy = SB3Policy(whole, run)
    hidden = np.isin(whole.obs_names, hidden_features(("robot",)))
    assert sorted(policy._hidden) == list(np.flatnonzero(hidden))
    obs = np.random.default_rng(0).normal(size=(5, len(whole.obs_names))).astype(np.float32)
    policy.reset(n_envs=5)
    blanked = obs.copy()
    blanked[:, hidden] = 0.0
    np.testing.assert_array_equal(policy.act(obs), policy.act(blanked))
    assert not np.array_equal(obs, blanked)  # the caller's array is not written
    # an env that hides what the run saw is refused
    more = TaskConfig(
        version="v1", robot="biped", obs_mode="privileged", hide_privileged=("course",)
    ).resolved()
    with pytest.raises(ValueError, match=r"trained seeing the privileged groups \['course'\]"):
        SB3Policy(more, run)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env-id", "MilliGait-v0", "--warm-start", "planner"], "no warm_start section"),
        (["--env-id", "MilliGait-v1", "--warm-start", "expert"], "--warm-start must be one of"),
        (
            [
                "--env-id",
                "MilliGait-v1",
                "--warm-start",
                "oracle",
                "--env-kwargs",
                "obs_mode='onboard'",
            ],
            "needs obs_mode='tracked' or 'privileged', got 'onboard'",
        ),
        (["--critic", "oracle"], "--critic must be one of own, privileged, got 'oracle'"),
        (["--env-id", "MilliGait-v1", "--dagger-rounds", "-1"], "non-negative integer, got -1"),
        (
            ["--env-id", "MilliGait-v1", "--warm-start", "planner", "--dagger-rounds", "1"],
            "DAgger's labels come from the oracle, the warm start is from 'planner'",
        ),
        (
            ["--env-id", "MilliGait-v1", "--warm-start", "none", "--dagger-rounds", "1"],
            "--dagger-rounds need a warm start",
        ),
        (
            [
                "--env-id",
                "MilliGait-v1",
                "--critic",
                "privileged",
                "--env-kwargs",
                "obs_mode='onboard'",
            ],
            "observes obs_mode='tracked' (the privileged observation begins with the tracked "
            "one), got 'onboard'",
        ),
        (
            ["--critic", "privileged", "--env-id", "MilliGait-v0", "--warm-start", "none"],
            "--critic privileged needs a MilliGait-v1 env",
        ),
        (
            [
                "--env-id",
                "MilliGait-v1",
                "--critic",
                "privileged",
                "--algo",
                "recurrentppo",
                "--warm-start",
                "none",
            ],
            "ppo or a2c with MlpPolicy), not recurrentppo",
        ),
        (
            ["--env-id", "MilliGait-v1", "--robot", "quadruped", "--env-kwargs", "robot='hexapod'"],
            "disagree",
        ),
        (["--env-id", "MilliGait-v1", "--warm-start-episodes", "0"], "positive integer, got 0"),
        (
            ["--env-id", "MilliGait-v1", "--algo", "recurrentppo", "--warm-start", "planner"],
            "no warm_start section",
        ),
    ],
)
def test_train_bad_warm_start_options(tmp_path, argv, message):
    proc = _train(tmp_path, *argv)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert message in proc.stderr
    assert not (tmp_path / "run").exists()
