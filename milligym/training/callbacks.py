"""The callbacks of a training run: periodic evaluation, checkpoints, logging, Ctrl-C.

Both schedules count environment steps (``model.num_timesteps``), not callback calls, so
a resumed run evaluates and checkpoints at exactly the steps the uninterrupted run would.
"""

from __future__ import annotations

import json
import random
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor, sync_envs_normalization

from milligym._io import atomic_write_json
from milligym.training.checkpoints import (
    EvaluationHistory,
    TrainingState,
    save_best,
    save_checkpoint,
)


def adapter_of(venv):
    """The innermost VecEnv (the MilliGait SB3 adapter) under any wrappers."""
    inner = venv
    while isinstance(inner, VecEnvWrapper):
        inner = inner.venv
    return inner


def monitor_of(venv) -> VecMonitor | None:
    inner = venv
    while isinstance(inner, VecEnvWrapper):
        if isinstance(inner, VecMonitor):
            return inner
        inner = inner.venv
    return None


def rng_state() -> dict[str, Any]:
    """The global generators an SB3 update draws from: torch (action sampling) and the
    legacy numpy one (RolloutBuffer minibatch permutations), plus Python's."""
    import torch

    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),  # noqa: NPY002  (SB3 draws from the legacy one)
        "python": random.getstate(),
    }


def set_rng_state(state: dict[str, Any]) -> None:
    import torch

    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])  # noqa: NPY002  (SB3 draws from the legacy one)
    random.setstate(state["python"])


class RunClock:
    """Wall time of a run summed over its sessions (s).

    Each session (a start or a resume) records its length in ``sessions.json`` of the run
    folder at every evaluation and checkpoint, so the time a killed session spent counts
    up to its last record even though its work after the last checkpoint is redone.
    """

    def __init__(self, run_dir: Path, started: float | None = None) -> None:
        """``started``: the session's start (``time.perf_counter()``) when it began before
        the run folder existed (building the model and the warm start count too)."""
        self.path = run_dir / "sessions.json"
        self.started = time.perf_counter() if started is None else float(started)
        self.sessions = self._read()
        self.sessions.append(
            {"started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "seconds": 0.0}
        )

    def _read(self) -> list[dict]:
        if not self.path.is_file():
            return []
        try:
            data = json.loads(self.path.read_text())
        except (OSError, json.JSONDecodeError):
            return []
        return data if isinstance(data, list) else []

    @property
    def session_s(self) -> float:
        return time.perf_counter() - self.started

    @property
    def total_s(self) -> float:
        return sum(s["seconds"] for s in self.sessions[:-1]) + self.session_s

    def record(self) -> None:
        self.sessions[-1]["seconds"] = self.session_s
        atomic_write_json(self.path, self.sessions)


class Training(BaseCallback):
    """Evaluation every ``eval_freq`` steps, exact checkpoints every ``checkpoint_freq``
    steps (at the next rollout boundary), TensorBoard metrics, a clean stop on Ctrl-C.

    ``evaluations``, ``next_eval`` and ``next_checkpoint`` start from a resumed
    checkpoint's values (or empty / the first multiples for a new run).
    ``evaluate_at_start`` adds an evaluation at step 0 of a new run (a warm-started
    policy: the clone itself competes for ``best_model.zip``).
    """

    def __init__(
        self,
        run_dir: Path,
        eval_env,
        *,
        eval_freq: int,
        eval_episodes: int,
        checkpoint_freq: int,
        norm,
        evaluations: EvaluationHistory,
        next_eval: int,
        next_checkpoint: int,
        clock: RunClock,
        keep_checkpoints: int = 3,
        evaluate_at_start: bool = False,
    ) -> None:
        super().__init__()
        self.run_dir = run_dir
        self.eval_env = eval_env
        self.eval_freq = int(eval_freq)
        self.eval_episodes = int(eval_episodes)
        self.checkpoint_freq = int(checkpoint_freq)
        self.norm = norm
        self.evaluations = evaluations
        self.next_eval = int(next_eval)
        self.next_checkpoint = int(next_checkpoint)
        self.clock = clock
        self.keep = int(keep_checkpoints)
        self.evaluate_at_start = bool(evaluate_at_start)
        self.interrupted = False
        self.last_checkpoint_step: int | None = None
        self._previous_handler = None
        self._t0 = 0.0
        self._steps0 = 0

    # ---------------------------------------------------------------- Ctrl-C
    def _on_training_start(self) -> None:
        self._t0 = time.perf_counter()
        self._steps0 = self.num_timesteps
        self._previous_handler = signal.signal(signal.SIGINT, self._on_sigint)
        if self.evaluate_at_start and self.num_timesteps == 0 and not self.evaluations.timesteps:
            self.evaluate()

    def _on_training_end(self) -> None:
        if self._previous_handler is not None:
            signal.signal(signal.SIGINT, self._previous_handler)
            self._previous_handler = None

    def _on_sigint(self, signum, frame) -> None:
        # the first Ctrl-C stops at the end of the current step; a second one aborts
        self.interrupted = True
        signal.signal(signal.SIGINT, signal.default_int_handler)

    # --------------------------------------------------------------- schedule
    def _on_rollout_start(self) -> None:
        # a rollout boundary: the model was just updated and holds no partial rollout
        if self.num_timesteps >= self.next_checkpoint and self.num_timesteps > 0:
            while self.next_checkpoint <= self.num_timesteps:
                self.next_checkpoint += self.checkpoint_freq
            self.checkpoint(exact=True)

    def _on_step(self) -> bool:
        self._log_episodes()
        if self.num_timesteps >= self.next_eval:
            while self.next_eval <= self.num_timesteps:
                self.next_eval += self.eval_freq
            self.evaluate()
        return not self.interrupted

    # ---------------------------------------------------------------- actions
    def evaluate(self) -> None:
        if self.norm is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        successes: list[float] = []

        def record_success(local: dict, _globals: dict) -> None:
            # called for every lane step of a counted episode; an episode's success is
            # the env's is_success at its last step
            if local["done"]:
                successes.append(float(bool(local["info"].get("is_success", False))))

        returns, lengths = evaluate_policy(
            self.model,
            self.eval_env,
            n_eval_episodes=self.eval_episodes,
            deterministic=True,
            return_episode_rewards=True,
            warn=False,
            callback=record_success,
        )
        new_best = self.evaluations.add(self.num_timesteps, returns, lengths, successes)
        self.evaluations.save(self.run_dir / "eval" / "evaluations.npz")
        mean = float(np.mean(returns))
        self.logger.record("eval/mean_reward", mean)
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
        if new_best:
            save_best(self.model, self.norm, self.run_dir, self.num_timesteps)
        self.clock.record()

    def checkpoint(self, exact: bool) -> Path:
        """Write a checkpoint of the current state (see :mod:`.checkpoints`)."""
        model = self.model
        adapter = adapter_of(model.get_env())
        monitor = monitor_of(model.get_env())
        state = TrainingState(
            steps=int(self.num_timesteps),
            exact=exact,
            env_state=adapter.get_state(),
            monitor={}
            if monitor is None
            else {
                "episode_returns": monitor.episode_returns.copy(),
                "episode_lengths": monitor.episode_lengths.copy(),
                "episode_count": monitor.episode_count,
            },
            norm_returns=None if self.norm is None else self.norm.returns.copy(),
            last_obs=_copy(getattr(model, "_last_obs", None)),
            last_episode_starts=_copy(getattr(model, "_last_episode_starts", None)),
            last_original_obs=_copy(getattr(model, "_last_original_obs", None)),
            lstm_states=getattr(model, "_last_lstm_states", None),
            rng=rng_state(),
            evaluations=self.evaluations,
            next_eval=self.next_eval,
            next_checkpoint=self.next_checkpoint,
            wall_time_s=self.clock.total_s,
        )
        path = save_checkpoint(model, self.norm, self.run_dir, state, keep=self.keep)
        self.last_checkpoint_step = state.steps
        self.clock.record()
        return path

    def _log_episodes(self) -> None:
        for info, done in zip(self.locals.get("infos", []), self.locals.get("dones", [])):
            if done:
                energy = info.get("episode_energy_j", np.nan)
                dist = info.get("distance_m", np.nan)
                self.logger.record_mean("milligym/episode_energy_mj", energy * 1e3)
                self.logger.record_mean("milligym/episode_distance_mm", dist * 1e3)
                if dist and dist > 0:
                    self.logger.record_mean("milligym/energy_per_mm_mj", energy / dist)
                self.logger.record_mean("milligym/success", float(info.get("is_success", 0)))
        elapsed = time.perf_counter() - self._t0
        if elapsed > 0:
            self.logger.record(
                "milligym/steps_per_second", (self.num_timesteps - self._steps0) / elapsed
            )


def restore_model_state(model, state: TrainingState) -> None:
    """Put a freshly loaded model back where the checkpoint left it (observations, episode
    starts, recurrent states, random generators), so that ``learn`` continues the same
    rollout stream instead of resetting the envs."""
    model._last_obs = _copy(state.last_obs)
    model._last_episode_starts = _copy(state.last_episode_starts)
    if state.last_original_obs is not None:
        model._last_original_obs = _copy(state.last_original_obs)
    if state.lstm_states is not None:
        model._last_lstm_states = state.lstm_states
    monitor = monitor_of(model.get_env())
    if monitor is not None and state.monitor:
        monitor.episode_returns = state.monitor["episode_returns"].copy()
        monitor.episode_lengths = state.monitor["episode_lengths"].copy()
        monitor.episode_count = state.monitor["episode_count"]
    set_rng_state(state.rng)


def _copy(value):
    return value.copy() if isinstance(value, np.ndarray) else value
