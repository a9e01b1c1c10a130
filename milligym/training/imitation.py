"""Warm start by imitation: the policy starts as a copy of a tuned hand-coded switcher.

Why (``docs/training.md``, v1 attempts 1-3): on ``MilliGait-v1`` a failed mission refunds
its progress, so until a policy can arrive on the tight budgets every movement returns
``-w_E E < 0`` and standing still returns 0. PPO started from scratch finds that plateau
and stays on it. The tuned baselines arrive in 86-97 % of missions; started from a copy of
one, PPO begins where the hand-coded policy ends and can only be selected over it
(``best_model.zip`` is chosen on the periodic-evaluation seeds) if it improves on it.

Steps (:func:`warm_start`):

1. **Demonstrations.** The teacher (``reactive`` or ``planner``, with its shipped tuned
   parameters for the task, or the planning ``oracle``) plays ``episodes`` missions of the
   training distribution, on the run's own demonstration seeds
   (:func:`milligym.seeds.demonstration_seed`, inside the training block: never an
   evaluation seed). Each chosen drive is projected onto the action palette before it is
   played, so the demonstrations are exactly what the student can do. The ``oracle``
   plays with the privileged observation (it sees the course ahead and the realised
   robot); what is recorded is what the student will see: for a tracked student the
   tracked part of it (:func:`milligym.envs.sensing.tracked_part`), so it learns to act
   as the oracle did from its own features; a privileged student (the information
   ablation of ``docs/training.md``) records all of it. An onboard student cannot be
   taught so (its features are not a part of the privileged ones).
2. **Normalisation.** The VecNormalize statistics start from the demonstrations: the
   observation mean and variance, and the discounted-return variance VecNormalize itself
   would have accumulated over them.
3. **Cloning.** Cross-entropy of the teacher's palette index under the policy plus
   ``vf_coef`` x the squared error of the value head against the demonstrations'
   discounted normalised returns-to-go (an episode's end is terminal), Adam over
   ``epochs`` passes in minibatches, on a generator seeded from the run seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from milligym import seeds as seed_ranges
from milligym._progress import counter_bar
from milligym.agents.palette import GaitPalette
from milligym.agents.play import play
from milligym.agents.registry import make_policy
from milligym.envs.sensing import privileged_kwargs, tracked_part

#: teachers a run may start from
TEACHERS = ("reactive", "planner", "oracle")


def _whole(obs: np.ndarray) -> np.ndarray:
    return obs


#: what a student of the oracle records of the privileged observation, per its obs_mode
ORACLE_STUDENT_VIEW = {"tracked": tracked_part, "privileged": _whole}


@dataclass(frozen=True)
class Demonstrations:
    """Steps of the teacher's episodes in episode order (raw observations)."""

    obs: np.ndarray  # (N, obs_dim) float32
    actions: np.ndarray  # (N,) palette indices
    rewards: np.ndarray  # (N,)
    episode_end: np.ndarray  # (N,) True on an episode's last step
    episode_returns: np.ndarray  # (episodes,)
    success: np.ndarray  # (episodes,)


def check_teacher(teacher: str, obs_mode: str) -> None:
    """``ValueError`` unless ``teacher`` can teach a student observing ``obs_mode``."""
    if teacher not in TEACHERS:
        raise ValueError(
            f"warm-start teacher must be one of {', '.join(TEACHERS)}, got {teacher!r}"
        )
    if teacher == "oracle" and obs_mode not in ORACLE_STUDENT_VIEW:
        raise ValueError(
            "the oracle teacher sees the privileged observation, of which a student learns "
            "from the part it will see: it needs obs_mode='tracked' or 'privileged', got "
            f"{obs_mode!r} (use --warm-start planner or reactive)"
        )


def collect(
    teacher: str,
    task_config: Any,
    env_kwargs: dict,
    palette: GaitPalette,
    seeds,
    progress: bool = False,
) -> Demonstrations:
    """Play ``teacher`` on one episode per seed, its drives projected onto ``palette``
    (``progress``: a bar over the missions, advanced as each batch of them ends)."""
    check_teacher(teacher, task_config.obs_mode)
    seen = _whole  # a hand-coded teacher plays with the student's own observation
    if teacher == "oracle":
        seen = ORACLE_STUDENT_VIEW[task_config.obs_mode]
        policy, env_kwargs = _oracle(task_config), privileged_kwargs(env_kwargs)
    else:
        policy = make_policy(teacher, task_config)

    def choose(obs, info):
        chosen = palette.nearest(policy.act(obs, info))
        return palette.to_action(chosen), chosen

    title = f"{teacher} demonstrations"
    return _recorded(choose, policy.reset, env_kwargs, seeds, seen, title, progress)


def relabel(
    model,
    norm,
    task_config: Any,
    env_kwargs: dict,
    palette: GaitPalette,
    seeds,
    progress: bool = False,
) -> Demonstrations:
    """One round of DAgger: the student (``model``, greedy, on its normalised view of the
    observation) plays one episode per seed while the oracle, shown the privileged
    observation of the same states, labels each with the palette drive it would play.
    The labels are the oracle's, the states and rewards the student's."""
    check_teacher("oracle", task_config.obs_mode)
    seen = ORACLE_STUDENT_VIEW[task_config.obs_mode]
    oracle = _oracle(task_config)

    def choose(obs, info):
        labels = palette.nearest(oracle.act(obs, info))
        view = seen(obs).astype(np.float32)
        played, _ = model.predict(
            view if norm is None else norm.normalize_obs(view), deterministic=True
        )
        return palette.to_action(played), labels

    kwargs = privileged_kwargs(env_kwargs)
    return _recorded(choose, oracle.reset, kwargs, seeds, seen, "oracle relabelling", progress)


def _oracle(task_config: Any):
    """The planning oracle on the student's task, with the privileged observation."""
    return make_policy("oracle", replace(task_config, obs_mode="privileged"))


def _recorded(choose, reset, env_kwargs: dict, seeds, seen, title: str, progress: bool):
    """Play one episode per seed, ``choose(obs, info) -> (env actions, palette labels)``
    each step (``reset(seed=, n_envs=)`` before each batch of lanes), and keep, per step,
    what the student sees of the observation (``seen``), the label and the reward."""
    seeds = list(seeds)
    advance = counter_bar(len(seeds), title, "mission", progress, 256)
    steps: dict[int, list[tuple[np.ndarray, int, float]]] = {}
    offset, labels = [0], [np.zeros(0, dtype=np.int64)]

    class _Recorder:
        def reset(self, seed=None, n_envs=1):
            if offset[0] != len(steps):  # the previous batch has ended
                advance(len(steps) - offset[0])
            offset[0] = len(steps)
            reset(seed=seed, n_envs=n_envs)

        def act(self, obs, info):
            actions, labels[0] = choose(obs, info)
            return actions

    def record(obs, actions, rewards, live):
        for lane in np.flatnonzero(live):
            steps.setdefault(offset[0] + lane, []).append(
                (seen(obs[lane]).astype(np.float32), int(labels[0][lane]), float(rewards[lane]))
            )

    episodes = play(_Recorder(), env_kwargs, seeds, record=record)
    advance(len(steps) - offset[0], close=True)
    return _demonstrations(steps, episodes)


def _demonstrations(steps: dict, episodes) -> Demonstrations:
    """Demonstrations from per-episode lists of (observation, palette index, reward)."""
    obs, actions, rewards, ends = [], [], [], []
    for lane in sorted(steps):
        lane_steps = steps[lane]
        obs += [s[0] for s in lane_steps]
        actions += [s[1] for s in lane_steps]
        rewards += [s[2] for s in lane_steps]
        ends += [False] * (len(lane_steps) - 1) + [True]
    return Demonstrations(
        np.asarray(obs, dtype=np.float32),
        np.asarray(actions, dtype=np.int64),
        np.asarray(rewards, dtype=float),
        np.asarray(ends, dtype=bool),
        episodes.returns,
        episodes.success,
    )


def merged(a: Demonstrations, b: Demonstrations) -> Demonstrations:
    """The steps and episodes of both (DAgger aggregates every round's)."""
    return Demonstrations(
        *(
            np.concatenate([getattr(a, k), getattr(b, k)])
            for k in Demonstrations.__dataclass_fields__
        )
    )


def discounted(rewards: np.ndarray, episode_end: np.ndarray, gamma: float) -> np.ndarray:
    """Discounted returns-to-go within each episode (an episode's end is terminal)."""
    out = np.zeros(len(rewards))
    running = 0.0
    for k in range(len(rewards) - 1, -1, -1):
        if episode_end[k]:
            running = 0.0
        running = rewards[k] + gamma * running
        out[k] = running
    return out


def prime_normalization(norm, demos: Demonstrations, gamma: float) -> None:
    """Start a VecNormalize's statistics from the demonstrations (see module docstring)."""
    norm.obs_rms.mean = demos.obs.astype(np.float64).mean(axis=0)
    norm.obs_rms.var = demos.obs.astype(np.float64).var(axis=0)
    norm.obs_rms.count = float(len(demos.obs))
    # the accumulator VecNormalize keeps: returns = returns * gamma + reward, reset at ends
    acc = np.zeros(len(demos.rewards))
    running = 0.0
    for k, r in enumerate(demos.rewards):
        running = running * gamma + r
        acc[k] = running
        if demos.episode_end[k]:
            running = 0.0
    norm.ret_rms.mean = np.float64(acc.mean())
    norm.ret_rms.var = np.float64(acc.var())
    norm.ret_rms.count = float(len(acc))


def clone(
    model,
    norm,
    demos: Demonstrations,
    *,
    epochs: int,
    seed: int,
    batch_size: int = 256,
    learning_rate: float = 1e-3,
) -> dict:
    """Fit the policy to the demonstrations (cross-entropy + value regression)."""
    import torch

    gamma = float(model.gamma)
    obs = demos.obs if norm is None else norm.normalize_obs(demos.obs)
    rewards = demos.rewards if norm is None else norm.normalize_reward(demos.rewards)
    targets = discounted(np.asarray(rewards, dtype=float), demos.episode_end, gamma)
    policy = model.policy
    device = policy.device
    obs_t = torch.as_tensor(np.asarray(obs, dtype=np.float32), device=device)
    act_t = torch.as_tensor(demos.actions, device=device)
    ret_t = torch.as_tensor(targets, dtype=torch.float32, device=device)
    optimiser = torch.optim.Adam(policy.parameters(), lr=learning_rate)
    generator = torch.Generator().manual_seed(int(seed))
    vf_coef = float(getattr(model, "vf_coef", 0.5))
    n = len(obs_t)
    policy.set_training_mode(True)
    for _ in range(int(epochs)):
        order = torch.randperm(n, generator=generator)
        for start in range(0, n, batch_size):
            idx = order[start : start + batch_size].to(device)
            values, log_prob, _ = policy.evaluate_actions(obs_t[idx], act_t[idx])
            loss = -log_prob.mean() + vf_coef * torch.mean((values.flatten() - ret_t[idx]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    policy.set_training_mode(False)
    with torch.no_grad():
        values, log_prob, entropy = policy.evaluate_actions(obs_t, act_t)
        greedy = policy.get_distribution(obs_t).distribution.probs.argmax(dim=1)
    return {
        "accuracy": float((greedy == act_t).float().mean()),
        "cross_entropy": float(-log_prob.mean()),
        "entropy": float(entropy.mean()),
        "value_rmse": float(torch.sqrt(torch.mean((values.flatten() - ret_t) ** 2))),
    }


def warm_start(
    model, norm, config: dict, task_config: Any, env_kwargs: dict, progress: bool = False
) -> dict:
    """Steps 1-3 of the module docstring for a new run; returns what it measured
    (``progress``: a bar over the demonstration missions)."""
    spec = config["warm_start"]
    palette = GaitPalette.of(task_config, config["action_palette"])
    started = time.perf_counter()
    episode_seeds = [
        seed_ranges.demonstration_seed(config["seed"], k) for k in range(int(spec["episodes"]))
    ]
    demos = collect(
        spec["teacher"], task_config, env_kwargs, palette, episode_seeds, progress=progress
    )
    collected = time.perf_counter()
    from milligym.training import torch_threads

    torch_threads.apply(config.get("torch_threads"))  # the teacher's kernel may reset them
    if norm is not None:
        prime_normalization(norm, demos, float(model.gamma))
    fit = clone(model, norm, demos, epochs=int(spec["epochs"]), seed=int(config["seed"]))
    report = {
        "teacher": spec["teacher"],
        "episodes": len(episode_seeds),
        "steps": len(demos.actions),
        "teacher_mean_return": float(np.mean(demos.episode_returns)),
        "teacher_success": float(np.mean(demos.success)),
        "collect_s": collected - started,
        "clone_s": time.perf_counter() - collected,
        **fit,
    }
    rounds = []
    for k in range(int(spec.get("dagger_rounds", 0))):
        began = time.perf_counter()
        first = len(episode_seeds) * (k + 1)
        round_seeds = [
            seed_ranges.demonstration_seed(config["seed"], first + j)
            for j in range(len(episode_seeds))
        ]
        student = relabel(model, norm, task_config, env_kwargs, palette, round_seeds, progress)
        torch_threads.apply(config.get("torch_threads"))
        demos = merged(demos, student)
        fit = clone(
            model, norm, demos, epochs=int(spec["epochs"]), seed=int(config["seed"]) + k + 1
        )
        rounds.append(
            {
                "student_mean_return": float(np.mean(student.episode_returns)),
                "student_success": float(np.mean(student.success)),
                "steps": len(demos.actions),
                "seconds": time.perf_counter() - began,
                **fit,
            }
        )
    if rounds:
        report["dagger"] = rounds
    return report
