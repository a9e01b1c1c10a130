"""Runs are never lost: exact resume after a kill anywhere, finished runs untouched,
changed options refused, evaluation history and best model rolled back and replayed."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parents[2]
RUN = [
    "--env-id",
    "MilliGait-v0",
    "--n-envs",
    "4",
    "--total-timesteps",
    "1024",
    "--eval-freq",
    "256",
    "--eval-episodes",
    "2",
    "--checkpoint-freq",
    "256",
    "--hp",
    "n_steps=32",
    "batch_size=64",
    "--progress",
    "false",
]


def _cmd(tmp_path, *extra):
    return [sys.executable, str(ROOT / "train.py"), "--output-dir", str(tmp_path), *extra]


def _train(tmp_path, *extra, timeout=600):
    return subprocess.run(
        _cmd(tmp_path, *extra), capture_output=True, text=True, timeout=timeout, cwd=tmp_path
    )


def _params(path):
    import torch
    from stable_baselines3 import PPO

    state = PPO.load(str(path)).policy.state_dict()
    return {k: v.clone() for k, v in state.items()}, torch


def _same_model(a, b):
    pa, torch = _params(a)
    pb, _ = _params(b)
    return pa.keys() == pb.keys() and all(torch.equal(pa[k], pb[k]) for k in pa)


def _history(run):
    data = np.load(run / "eval" / "evaluations.npz")
    return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted run, the yardstick for the resumed ones."""
    tmp = tmp_path_factory.mktemp("ref")
    proc = _train(tmp, "--run-name", "ref", *RUN)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return tmp / "ref"


def test_kill_anywhere_then_resume_equals_the_uninterrupted_run(tmp_path, reference):
    """SIGKILL at random instants (after the first checkpoint), resume each time: the final
    model, the best model and the evaluation history equal the uninterrupted run's."""
    rng = np.random.default_rng(20261216)
    run = tmp_path / "k"
    kills = 0
    proc = subprocess.Popen(
        _cmd(tmp_path, "--run-name", "k", *RUN),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
    )
    while kills < 3:
        # wait for a first checkpoint, then kill at a random instant a little later
        deadline = time.time() + 300
        while not list((run / "checkpoints").glob("ckpt_*.zip")) and time.time() < deadline:
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        if proc.poll() is not None:
            break
        time.sleep(float(rng.uniform(0.0, 1.5)))
        if proc.poll() is not None:
            break
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        kills += 1
        proc = subprocess.Popen(
            _cmd(tmp_path, "--resume", str(run), "--progress", "false"),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            cwd=tmp_path,
        )
    assert proc.wait(timeout=600) == 0, proc.stderr.read().decode()[-2000:]
    assert kills >= 1, "the run finished before it could be killed"
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["timesteps"] == 1024
    # every session that got as far as training is counted (one killed while starting up
    # may not be); the wall time sums them
    assert 2 <= summary["sessions"] <= kills + 1
    assert summary["wall_time_s"] > summary["this_session_s"]
    assert _same_model(run / "model.zip", reference / "model.zip")
    assert _same_model(run / "best_model.zip", reference / "best_model.zip")
    ours, theirs = _history(run), _history(reference)
    assert ours.keys() == theirs.keys()
    for key in ours:
        np.testing.assert_array_equal(ours[key], theirs[key])
    assert not list(run.rglob(".*.partial*")), "leftovers of interrupted writes"


def _main(capsys, *argv):
    """train.py's main in this process (for starts that must fail before any work)."""
    from milligym.training.run import main

    code = main(list(argv))
    return code, capsys.readouterr().err


def test_resuming_a_finished_run_changes_nothing(reference, capsys):
    before = {p: p.read_bytes() for p in reference.rglob("*") if p.is_file()}
    code, err = _main(capsys, "--resume", str(reference), "--progress", "false")
    assert code == 2
    assert "nothing to do" in err
    after = {p: p.read_bytes() for p in reference.rglob("*") if p.is_file()}
    assert after == before


def test_a_finished_run_continues_when_the_budget_grows(reference, tmp_path):
    import shutil

    run = tmp_path / "grow"
    shutil.copytree(reference, run)
    proc = _train(
        tmp_path, "--resume", str(run), "--total-timesteps", "1536", "--progress", "false"
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["timesteps"] == 1536 and summary["resumed_from"].endswith("ckpt_1024.zip")
    history = _history(run)
    # the evaluations of the first session are kept, the new ones appended
    assert history["timesteps"].tolist() == list(range(256, 1537, 256))
    assert (
        summary["best_eval_return"]
        >= json.loads((reference / "summary.json").read_text())["best_eval_return"]
    )


def test_resume_from_an_early_checkpoint_rolls_back_best_model_and_history(reference, tmp_path):
    """The issue's repro: resuming from an early checkpoint used to restart the best-model
    tracking at -inf and rewrite the history; now both are rolled back to the checkpoint
    and replayed, ending where the uninterrupted run ended."""
    import shutil

    run = tmp_path / "early"
    shutil.copytree(reference, run)
    ckpts = sorted(run.glob("checkpoints/ckpt_*.zip"), key=lambda p: int(p.stem.split("_")[1]))
    first = ckpts[0]  # the last three are kept: 512, 768, 1024
    proc = _train(tmp_path, "--resume", str(first), "--progress", "false")
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert _same_model(run / "best_model.zip", reference / "best_model.zip")
    np.testing.assert_array_equal(_history(run)["results"], _history(reference)["results"])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--algo", "a2c"], "--algo cannot change when resuming"),
        (["--n-envs", "8"], "--n-envs cannot change when resuming"),
        (["--hp", "n_steps=64"], "--hp cannot change when resuming"),
        (["--env-kwargs", "course='random'"], "--env-kwargs cannot change when resuming"),
        (["--eval-freq", "512"], "--eval-freq cannot change when resuming"),
        (["--checkpoint-freq", "512"], "--checkpoint-freq cannot change when resuming"),
        (["--device", "auto"], "--device cannot change when resuming"),
        (["--total-timesteps", "-5"], "--total-timesteps must be a positive integer"),
    ],
)
def test_resume_refuses_changed_options(reference, capsys, extra, message):
    before = {p: p.stat().st_mtime_ns for p in reference.rglob("*") if p.is_file()}
    code, err = _main(capsys, "--resume", str(reference), *extra)
    assert code == 2, err[-2000:]
    assert message in err
    assert {p: p.stat().st_mtime_ns for p in reference.rglob("*") if p.is_file()} == before


def test_ctrl_c_saves_a_checkpoint_and_resume_finishes(tmp_path):
    proc = subprocess.Popen(
        _cmd(tmp_path, "--run-name", "c", *RUN),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=tmp_path,
    )
    run = tmp_path / "c"
    deadline = time.time() + 300
    while not (run / "eval" / "evaluations.npz").is_file() and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGINT)
    assert proc.wait(timeout=300) == 0
    stderr = proc.stderr.read().decode()
    summary = json.loads((run / "summary.json").read_text())
    if summary["status"] == "interrupted":
        assert "interrupted: checkpoint saved" in stderr
        proc = _train(tmp_path, "--resume", str(run), "--progress", "false")
        assert proc.returncode == 0, proc.stderr[-2000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["timesteps"] >= 1024
