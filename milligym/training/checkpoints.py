"""Checkpoints that resume a run exactly, and the files of a run folder.

A checkpoint ``checkpoints/ckpt_<steps>`` is three files, written in this order, each
atomically (write, then rename): ``.state.pkl`` (everything else that determines the next
steps, :class:`TrainingState`), ``.vecnormalize.pkl`` (normalisation statistics, if used)
and ``.zip`` (the stable-baselines3 model; before it, an off-policy algorithm's replay buffer
``.replay.pkl``). The ``.zip`` is written last, so a checkpoint
whose ``.zip`` exists is complete; a kill at any instant leaves the previous checkpoints
intact. Checkpoints are taken at rollout boundaries (after a policy update, before the next
rollout), where the algorithm holds no half-collected data: resuming from one replays the
uninterrupted run step for step (same environment states, generators and torch/numpy
random states). A checkpoint written after Ctrl-C is taken mid-rollout and is marked
``exact=False``: it resumes, but the partial rollout is collected again.

Best models: every new best periodic evaluation is saved as ``best/best_<steps>.zip`` and
copied to ``best_model.zip``; on resume the best model and the evaluation history are
rolled back to what they were at the checkpoint, so a kill never leaves a best model the
resumed run did not produce.
"""

from __future__ import annotations

import os
import pickle
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from milligym._io import atomic_write_bytes, save_model_atomic, stats_path

CHECKPOINT_DIR = "checkpoints"
BEST_DIR = "best"


def state_path(model_path: str | Path) -> Path:
    """``ckpt_N.zip`` -> ``ckpt_N.state.pkl``."""
    p = Path(model_path)
    return p.parent / (p.name.removesuffix(".zip") + ".state.pkl")


def replay_path(model_path: str | Path) -> Path:
    """``ckpt_N.zip`` -> ``ckpt_N.replay.pkl`` (off-policy algorithms' replay buffer)."""
    p = Path(model_path)
    return p.parent / (p.name.removesuffix(".zip") + ".replay.pkl")


@dataclass
class EvaluationHistory:
    """Periodic evaluations so far: steps, per-episode returns and lengths, the best."""

    timesteps: list[int] = field(default_factory=list)
    results: list[list[float]] = field(default_factory=list)
    ep_lengths: list[list[int]] = field(default_factory=list)
    successes: list[list[float]] = field(default_factory=list)
    best_mean: float | None = None
    best_step: int | None = None

    def add(self, step: int, returns, lengths, successes) -> bool:
        """Record one evaluation; True if its mean return is a new best."""
        self.timesteps.append(int(step))
        self.results.append([float(r) for r in returns])
        self.ep_lengths.append([int(n) for n in lengths])
        self.successes.append([float(s) for s in successes])
        mean = float(np.mean(returns))
        if self.best_mean is None or mean > self.best_mean:
            self.best_mean, self.best_step = mean, int(step)
            return True
        return False

    def save(self, path: Path) -> None:
        """``evaluations.npz`` in SB3's EvalCallback layout (plus ``successes``)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.parent / f".{path.name}.partial.npz"
        np.savez(
            tmp,
            timesteps=np.array(self.timesteps, dtype=np.int64),
            results=np.array(self.results, dtype=float).reshape(len(self.timesteps), -1),
            ep_lengths=np.array(self.ep_lengths, dtype=np.int64).reshape(len(self.timesteps), -1),
            successes=np.array(self.successes, dtype=float).reshape(len(self.timesteps), -1),
        )
        os.replace(tmp, path)


@dataclass
class TrainingState:
    """What a checkpoint holds besides the model and the normalisation statistics."""

    steps: int
    exact: bool
    env_state: dict[str, Any]
    monitor: dict[str, Any]
    norm_returns: Any  # VecNormalize's running discounted returns (not in its pickle)
    last_obs: Any
    last_episode_starts: Any
    last_original_obs: Any
    lstm_states: Any
    rng: dict[str, Any]
    evaluations: EvaluationHistory
    next_eval: int
    next_checkpoint: int
    wall_time_s: float


def checkpoint_paths(run_dir: Path) -> list[tuple[int, Path]]:
    """Complete checkpoints (their ``.zip`` and ``.state.pkl`` exist), oldest first."""
    found = []
    for zip_path in (run_dir / CHECKPOINT_DIR).glob("ckpt_*.zip"):
        step_text = zip_path.stem.split("_", 1)[1]
        if step_text.isdigit() and state_path(zip_path).is_file():
            found.append((int(step_text), zip_path))
    return sorted(found)


def save_checkpoint(model, norm, run_dir: Path, state: TrainingState, keep: int = 3) -> Path:
    """Write a checkpoint (state, statistics, model: the model last) and keep the newest
    ``keep``; returns the ``.zip`` path."""
    path = run_dir / CHECKPOINT_DIR / f"ckpt_{int(state.steps)}.zip"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(state_path(path), pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL))
    if getattr(model, "replay_buffer", None) is not None:
        tmp = replay_path(path).with_name(f".{replay_path(path).name}.partial")
        model.save_replay_buffer(str(tmp))
        written = tmp if tmp.is_file() else tmp.with_name(tmp.name + ".pkl")
        os.replace(written, replay_path(path))
    save_model_atomic(model, path, norm)
    for _, old in checkpoint_paths(run_dir)[:-keep]:
        for p in (old, stats_path(old), state_path(old), replay_path(old)):
            p.unlink(missing_ok=True)
    prune_best(run_dir)
    return path


def load_state(model_path: Path) -> TrainingState:
    try:
        with state_path(model_path).open("rb") as handle:
            state = pickle.load(handle)
    except (OSError, pickle.UnpicklingError, EOFError, AttributeError) as error:
        raise ValueError(
            f"{state_path(model_path)} is not a readable checkpoint state: {error}"
        ) from error
    if not isinstance(state, TrainingState):
        raise ValueError(f"{state_path(model_path)} does not hold a TrainingState")
    return state


def save_best(model, norm, run_dir: Path, steps: int) -> None:
    """Keep the new best model as ``best/best_<steps>.zip`` and as ``best_model.zip``."""
    kept = save_model_atomic(model, run_dir / BEST_DIR / f"best_{int(steps)}.zip", norm)
    _copy_model(kept, run_dir / "best_model.zip")


def restore_best(run_dir: Path, history: EvaluationHistory, upto_step: int) -> None:
    """Roll ``best_model.zip`` back to the best of ``history`` (all at or before
    ``upto_step``) and drop later best models (a killed run's tail)."""
    for step, path in _best_paths(run_dir):
        if step > upto_step:
            for p in (path, stats_path(path)):
                p.unlink(missing_ok=True)
    if history.best_step is None:
        for p in (run_dir / "best_model.zip", stats_path(run_dir / "best_model.zip")):
            p.unlink(missing_ok=True)
        return
    source = run_dir / BEST_DIR / f"best_{history.best_step}.zip"
    if not source.is_file():
        raise ValueError(
            f"the best model of step {history.best_step} ({source}) is missing; the run "
            "folder was changed by hand"
        )
    _copy_model(source, run_dir / "best_model.zip")


def prune_best(run_dir: Path) -> None:
    """Drop best models that no kept checkpoint (nor the current best) refers to."""
    referenced = set()
    for _, path in checkpoint_paths(run_dir):
        try:
            step = load_state(path).evaluations.best_step
        except ValueError:
            continue
        if step is not None:
            referenced.add(step)
    best_paths = _best_paths(run_dir)
    if best_paths:
        referenced.add(best_paths[-1][0])
    for step, path in best_paths:
        if step not in referenced:
            for p in (path, stats_path(path)):
                p.unlink(missing_ok=True)


def _best_paths(run_dir: Path) -> list[tuple[int, Path]]:
    out = []
    for path in (run_dir / BEST_DIR).glob("best_*.zip"):
        text = path.stem.split("_", 1)[1]
        if text.isdigit():
            out.append((int(text), path))
    return sorted(out)


def _copy_model(source: Path, target: Path) -> None:
    for src, dst in ((stats_path(source), stats_path(target)), (source, target)):
        if src.is_file():
            tmp = dst.parent / f".{dst.name}.partial"
            shutil.copyfile(src, tmp)
            os.replace(tmp, dst)
        elif src is not source:
            dst.unlink(missing_ok=True)


def remove_partial_files(run_dir: Path) -> int:
    """Delete the ``.partial`` leftovers of writes a kill interrupted; returns how many."""
    removed = 0
    for path in run_dir.rglob(".*.partial*"):
        path.unlink(missing_ok=True)
        removed += 1
    return removed
