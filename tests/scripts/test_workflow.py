"""Training and evaluation runs are never silently wrong (issue "never silently wrong,
never lost"): one test per item a new user hit."""

import json
import math
import os
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from milligym import seeds  # noqa: E402
from milligym.evaluation import evaluate  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TINY = [
    "--env-id",
    "MilliGait-v0",
    "--n-envs",
    "4",
    "--total-timesteps",
    "256",
    "--eval-freq",
    "128",
    "--eval-episodes",
    "2",
    "--checkpoint-freq",
    "128",
    "--hp",
    "n_steps=32",
    "batch_size=64",
    "--progress",
    "false",
]


def _strict_json(text):
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant}")

    return json.loads(text, parse_constant=refuse)


def _script(name, *argv, cwd, timeout=600):
    return subprocess.run(
        [sys.executable, str(ROOT / name), *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny")
    proc = _script("train.py", "--output-dir", str(tmp), "--run-name", "t", *TINY, cwd=tmp)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return tmp / "t"


def test_1_a_checkpoint_evaluates_like_its_run_folder(tiny_run):
    """A checkpoint is evaluated on the action grid its model acts on (the loader reads the
    grid from the model's own action space and the run's config above checkpoints/)."""
    from milligym.agents import make_policy
    from milligym.envs import TaskConfig

    final = tiny_run / "checkpoints" / "ckpt_256.zip"
    policy = make_policy(str(final), TaskConfig())
    assert policy.action_set == (32, 11) and policy._norm is not None
    a = evaluate([str(final)], episodes=2, progress=False, env_id="MilliGait-v0")
    b = evaluate([str(tiny_run / "model.zip")], episodes=2, progress=False, env_id="MilliGait-v0")
    assert list(a.values())[0].episodes["return"] == list(b.values())[0].episodes["return"]


def test_2_rl_zoo3_models_get_their_statistics_and_grid(tmp_path):
    pytest.importorskip("rl_zoo3")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "rl_zoo3.train",
            "--algo",
            "ppo",
            "--env",
            "MilliGait-v0",
            "--gym-packages",
            "milligym",
            "--conf-file",
            "milligym.training.zoo.ppo",
            "--n-timesteps",
            "128",
            "--log-folder",
            str(tmp_path / "zoo"),
            "--eval-freq",
            "-1",
            "--hyperparams",
            "n_envs:2",
            "n_steps:32",
            "batch_size:64",
            "--seed",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    from milligym.agents import make_policy
    from milligym.agents.sb3_policy import locate_model
    from milligym.envs import TaskConfig

    model = next((tmp_path / "zoo").rglob("MilliGait-v0.zip"))
    saved = locate_model(model)
    assert saved.layout == "rl-zoo3" and saved.stats is not None
    policy = make_policy(str(model), TaskConfig())
    assert policy.action_set == (32, 11) and policy._norm is not None


def test_3_training_and_held_out_seeds_are_disjoint_by_construction():
    lanes = [
        seeds.training_seed(s, lane) for s in (0, 9, 10, seeds.MAX_TRAIN_SEED) for lane in (0, 15)
    ]
    assert min(lanes) >= seeds.TRAIN_SEED_BASE
    seeds.check_evaluation_seeds(seeds.HELD_OUT_SEED_BASE, 500)
    with pytest.raises(ValueError, match="below 549,755,813,888"):
        seeds.check_evaluation_seeds(seeds.TUNING_SEED_BASE - 10, 100)
    with pytest.raises(ValueError, match="periodic-evaluation"):
        seeds.check_evaluation_seeds(900_000, 16)
    with pytest.raises(ValueError, match="must be >= 0"):
        seeds.check_evaluation_seeds(-1, 4)
    with pytest.raises(ValueError, match="seed must be in"):
        seeds.training_seed(seeds.MAX_TRAIN_SEED + 1)


def test_3_a_run_records_training_seeds_above_every_evaluation_seed(tiny_run):
    config = json.loads((tiny_run / "config.json").read_text())
    assert config["train_seed"] == seeds.training_seed(0)
    assert config["train_seed"] > config["held_out_seed_base"] + 10**9


def test_4_a_shorter_control_period_keeps_the_episode_duration():
    v0 = {"env_id": "MilliGait-v0", "episodes": 1, "progress": False}
    results = evaluate(["hop"], env_kwargs={"control_period_s": 0.25}, **v0)
    # the optimal hop does not reach the goal: the episode lasts the whole 28 s
    distance = results["hop"].episodes["distance_mm"][0]
    short = evaluate(["hop"], **v0)["hop"].episodes["distance_mm"][0]
    assert distance == pytest.approx(short, rel=0.25)
    explicit = evaluate(
        ["hop"], env_kwargs={"control_period_s": 0.25, "max_episode_steps": 56}, **v0
    )
    assert explicit["hop"].episodes["distance_mm"][0] < 0.7 * distance


def test_4_the_suite_refuses_course_and_randomize(tmp_path):
    proc = _script(
        "evaluate.py",
        "--suite",
        "standard",
        "--course",
        "mixed",
        "--out",
        str(tmp_path / "o"),
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and "--course cannot be combined" in proc.stderr


def test_5_sb3_adapter_attributes_are_batch_wide():
    from milligym.envs.sb3 import MilliGaitSB3VecEnv

    env = MilliGaitSB3VecEnv(num_envs=2, seed=3)
    env.reset()
    action = np.tile(env.task.actions.encode(216.0, 60.0), (2, 1))
    _, r1, _, i1 = env.step(action)
    env.set_attr("energy_weight", 0.0)
    assert env.get_attr("energy_weight") == [0.0, 0.0]
    _, r2, _, i2 = env.step(action)
    assert np.all(r2 == pytest.approx([i["reward_progress"] for i in i2]))
    assert all(i["reward_energy"] == 0.0 for i in i2)
    with pytest.raises(ValueError, match="cannot change after construction"):
        env.set_attr("robot", "hexapod")
    with pytest.raises(ValueError, match="select some lanes only"):
        env.set_attr("energy_weight", 0.1, indices=[0])
    calls = []
    env.count = lambda: calls.append(1) or len(calls)
    assert env.env_method("count") == [1, 1] and calls == [1]


def test_9_unwritable_out_is_refused_before_any_episode(tmp_path):
    (tmp_path / "a_file").write_text("x")
    for out in ("/proc/evx", str(tmp_path / "a_file")):
        proc = _script(
            "evaluate.py",
            "--policies",
            "hop",
            "--episodes",
            "2",
            "--out",
            out,
            cwd=tmp_path,
            timeout=120,
        )
        assert proc.returncode == 2, proc.stderr[-1000:]
        assert "--out" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--env-kwargs", "x=1"], "unknown env argument(s) x"),
        (["--seed-base", "-1"], "must be >= 0"),
        (["--seed-base", "900000"], "periodic-evaluation"),
        (["--max-episode-steps", "0"], "must be a positive integer"),
    ],
)
def test_10_evaluate_errors_are_clear(tmp_path, argv, message):
    proc = _script(
        "evaluate.py",
        "--policies",
        "hop",
        "--episodes",
        "1",
        "--out",
        str(tmp_path / "o"),
        *argv,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2, proc.stderr[-1000:]
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()


def test_10_max_episode_steps_in_env_kwargs_is_the_time_limit(tmp_path):
    results = evaluate(["hop"], env_kwargs={"max_episode_steps": 4}, episodes=1, progress=False)
    assert results["hop"].episodes["distance_mm"][0] < 40.0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--seed", "-1"], "--seed must be in"),
        (["--env-kwargs", "x=1"], "unknown env argument(s) x"),
        (["--hp", "nosuch=1"], "nosuch is not a hyperparameter of PPO"),
        (["--hp", "n_steps=0"], "cannot build the ppo model with --hp n_steps=0"),
        (["--resume", "nowhere/bad.zip"], "no such run folder or checkpoint"),
    ],
)
def test_10_failed_starts_are_clear_and_leave_no_folder(tmp_path, capsys, argv, message):
    from milligym.training.run import main

    code = main(
        [
            "--env-id",
            "MilliGait-v0",
            "--output-dir",
            str(tmp_path),
            "--run-name",
            "r",
            "--progress",
            "false",
            *argv,
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and message in err
    assert not (tmp_path / "r").exists()


def test_10_a_bad_checkpoint_file_is_refused(tmp_path, capsys):
    from milligym.training.run import main

    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    assert main(["--resume", str(bad)]) == 2
    assert "not a checkpoint" in capsys.readouterr().err


def test_11_outputs_are_standard_json_with_the_usual_permissions(tiny_run, tmp_path):
    summary = _strict_json((tiny_run / "summary.json").read_text())
    assert summary["status"] == "finished"
    evaluate(["hop"], episodes=2, out_dir=tmp_path / "e", progress=False)
    data = _strict_json((tmp_path / "e" / "results.json").read_text())
    times = data["episodes"]["hop"]["episodes"]["time_to_goal_s"]
    assert times == [None, None]  # the hop never arrives: null, not NaN
    mask = os.umask(0)
    os.umask(mask)
    for path in (
        tmp_path / "e" / "results.json",
        tiny_run / "summary.json",
        tiny_run / "model.zip",
    ):
        assert stat.S_IMODE(path.stat().st_mode) == 0o666 & ~mask, path


def test_12_readme_batch_snippet_and_labelled_metrics():
    import milligym

    batch = milligym.BatchSimulator(["biped"] * 4)
    m = milligym.window_metrics(batch.advance(200.0, 100.0, 0.5), batch.robots)
    assert m.speed_mps.shape == (4,) and np.all(np.isfinite(m.speed_mps))
    assert set(m.gait.tolist()) <= set(range(len(milligym.GAITS)))


def test_12_demo_plot_path_is_the_one_written_and_checked_first(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "milligym", "--duration-s", "1.5", "--out", str(tmp_path / "demo")],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-1000:]
    assert (tmp_path / "demo.png").is_file()
    assert f"plot written to {tmp_path / 'demo.png'}" in proc.stdout
    proc = subprocess.run(
        [sys.executable, "-m", "milligym", "--out", "/proc/nowhere/demo.png"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert proc.returncode == 2 and "not writable" in proc.stderr
    assert "gait:" not in proc.stdout  # refused before simulating


def test_12_first_kernel_call_says_it_is_compiling(capsys):
    import time

    from milligym.physics.jit import first_call_notice

    with first_call_notice("fake_kernel_for_test", delay_s=0.05, every_s=0.05):
        time.sleep(0.3)
    err = capsys.readouterr().err
    assert "compiling the simulator kernel fake_kernel_for_test" in err
    assert "still compiling" in err and "ready after" in err
    with first_call_notice("fake_kernel_for_test", delay_s=0.0):
        time.sleep(0.05)
    assert capsys.readouterr().err == ""  # later calls are silent


def test_12_gait_map_module_runs_without_a_runpy_warning(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-W",
            "error::RuntimeWarning",
            "-m",
            "milligym.analysis.gait_map",
            "--help",
        ],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert proc.returncode == 0 and "RuntimeWarning" not in proc.stderr


def test_12_train_overwrite_is_a_plain_flag_and_keeps_the_old_run(tmp_path, tiny_run):
    import shutil

    run = tmp_path / "t"
    shutil.copytree(tiny_run, run)
    proc = _script(
        "train.py",
        "--output-dir",
        str(tmp_path),
        "--run-name",
        "t",
        "--overwrite",
        *TINY,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    moved = list(tmp_path.glob("t.replaced-*"))
    assert len(moved) == 1 and (moved[0] / "model.zip").is_file()


@pytest.mark.parametrize("command", ["milligym-train", "milligym-evaluate"])
def test_13_console_scripts_are_installed(command):
    import shutil

    exe = shutil.which(command) or str(Path(sys.executable).with_name(command))
    if not Path(exe).exists():
        pytest.skip(f"{command} is not installed (pip install -e .)")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "usage" in proc.stdout


def test_13_python_m_training_run_is_not_silent():
    proc = subprocess.run(
        [sys.executable, "-m", "milligym.training.run", "--help"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0 and "--total-timesteps" in proc.stdout


def test_finite_numbers_in_the_summary():
    from milligym._io import json_safe

    assert json_safe({"a": [math.nan, 1.0, -math.inf]}) == {"a": [None, 1.0, None]}


def test_human_rendering_without_a_display_is_a_clear_error(monkeypatch):
    """render_mode='human' on a headless machine: an error saying why and what to use,
    not frames drawn into a non-interactive backend and thrown away."""
    import gymnasium as gym

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(RuntimeError, match="rgb_array"):
        gym.make("MilliGait-v0", render_mode="human")
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setenv("MPLBACKEND", "agg")
    import matplotlib

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "agg")
    with pytest.raises(RuntimeError, match="'agg' cannot open a window"):
        gym.make("MilliGait-v0", render_mode="human")
