"""The v1 planning oracle: model-predictive control on exact look-aheads.

It knows what no robot can: the course ahead and the realised robot (``obs_mode=
"privileged"``, whose ``info["privileged_state"]`` carries each lane's simulator state,
robot and terrain). Every control period, for every lane:

1. clone the lane's simulator state into a batch of look-ahead lanes (same robot, same
   terrain: the look-ahead *is* the future, not a model of it);
2. try every drive of a palette for the first period, each continued for ``horizon - 1``
   more periods either by itself or by the base plan (below);
3. score each with the env's own reward over the look-ahead plus a terminal estimate of
   the rest of the mission;
4. apply the best first drive.

The terminal estimate and the base plan come from the budget problem on the rest of the
course (:mod:`milligym.agents.planning`): at the start of an episode the oracle measures
its realised robot's speed and energy per metre for every palette drive on every terrain
class of the course; the least-energy plan that covers what is left within the time left
gives one drive per class (the base plan; at a barrier face, the highest hop) and an
energy. The estimate values the mission as the env does (D on arrival, nothing
otherwise, minus energy), with the probability of arriving a logistic function of the
time the fastest plan would leave over.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.agents.base import Policy
from milligym.agents.planning import CourseModel, measure_menus, plan_energy
from milligym.analysis.gait_map import optimal_excitations
from milligym.envs.task import LaneSnapshot, task_course, terrain_capacity
from milligym.physics import kernels as K
from milligym.physics.batch import BatchSimulator
from milligym.physics.tables import internal_dim

RUN_VOLTAGES = (40, 60, 80, 100, 120, 150, 200)
HOP_VOLTAGES = (100, 140, 170, 200)


class PlanningOracle(Policy):
    """Model-predictive planning oracle for ``MilliGait-v1`` (see module docstring).

    Args:
        env: a v1 TaskConfig or env with ``obs_mode="privileged"``.
        horizon: look-ahead length in control periods.
        endgame_steps: when at most this many periods are left, the look-ahead runs to
            the end of the budget (the rollout is then exact, no terminal estimate).
        exact_endgame_lanes: when every sequence of palette drives over the periods left
            fits in this many lanes (``n_drives ** periods_left``), the oracle searches
            them all exactly (:func:`exhaustive_search`) and plays the best: from there
            on it is the optimum over the palette, not an estimate. 0 turns it off.
        success_margin_s, success_scale_s: the terminal estimate's probability of
            arriving is ``1 / (1 + exp(-(slack - margin) / scale))``, with ``slack`` the
            time (s) the fastest plan would leave over.
        run_voltages, hop_voltages: the palette's voltages at the robot's optimal running
            and hopping frequencies (its gait map), plus 0 V (stand still).
    """

    name = "oracle"

    def __init__(
        self,
        env: Any,
        horizon: int = 2,
        endgame_steps: int = 0,
        exact_endgame_lanes: int = 512,
        success_margin_s: float = 0.1,
        success_scale_s: float = 0.1,
        run_voltages: tuple[float, ...] = RUN_VOLTAGES,
        hop_voltages: tuple[float, ...] = HOP_VOLTAGES,
    ) -> None:
        super().__init__(env)
        cfg = self.config
        if cfg.version != "v1" or cfg.obs_mode != "privileged":
            raise ValueError(
                "the planning oracle needs MilliGait-v1 with obs_mode='privileged' (it "
                f"reads info['privileged_state']); got version={cfg.version!r}, "
                f"obs_mode={cfg.obs_mode!r}"
            )
        self.horizon = int(horizon)
        self.endgame_steps = int(endgame_steps)
        if int(exact_endgame_lanes) < 0:
            raise ValueError(f"exact_endgame_lanes must be >= 0, got {exact_endgame_lanes}")
        self.exact_endgame_lanes = int(exact_endgame_lanes)
        self.margin_s, self.scale_s = float(success_margin_s), float(success_scale_s)
        robot = cfg.robot
        best = optimal_excitations(robot.name, robot)
        f_run, f_hop = best["running"][0], best["hopping"][0]
        v_max = cfg.voltage_range_v[1]
        drives = [(f_run, 0.0)]
        drives += [(f_run, float(v)) for v in run_voltages if v <= v_max]
        drives += [(f_hop, float(v)) for v in hop_voltages if v <= v_max]
        # the look-ahead must drive exactly what the env will: the float32 action of
        # each palette drive, decoded as the env decodes it (chaotic running amplifies
        # a 1e-7 difference in frequency into millimetres within a period)
        self._encoded = self.actions.encode(
            np.array([d[0] for d in drives]), np.array([d[1] for d in drives])
        )
        self.freqs, self.volts = self.actions.decode(self._encoded.astype(float))
        self.hop_index = len(drives) - 1  # the highest hop: the base plan's barrier drive
        self.n_drives = len(drives)
        self.n_cand = 2 * self.n_drives  # held, or followed by the base plan
        _, _, self._max_segments, self._max_surfaces = terrain_capacity(cfg, task_course(cfg))
        self._sim: BatchSimulator | None = None
        self.reset()

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        super().reset(seed, n_envs)
        self._models: list[CourseModel | None] = [None] * n_envs
        self._menus: list[tuple[np.ndarray, np.ndarray] | None] = [None] * n_envs

    # ------------------------------------------------------------------ setup
    def _ensure_sim(self, snaps: list[LaneSnapshot]) -> None:
        lanes = len(snaps) * self.n_cand
        if self._sim is not None and self._sim.n_lanes == lanes:
            return
        robot = self.config.robot
        self._sim = BatchSimulator(
            [robot] * lanes,
            None,
            max_surfaces=self._max_surfaces,
            max_segments=self._max_segments,
            max_dim=internal_dim(robot),
        )
        self._models = [None] * len(snaps)
        self._menus = [None] * len(snaps)

    def _start_episode(self, lane: int, snap: LaneSnapshot) -> None:
        first = lane * self.n_cand
        self._sim.set_lane(first, robot=snap.robot, terrain=snap.terrain)
        self._sim.copy_lane(first, np.arange(first + 1, first + self.n_cand))
        model = CourseModel.of(snap.course, snap.robot.surface)
        self._models[lane] = model
        self._menus[lane] = measure_menus(snap.robot, model, self.freqs, self.volts, length_m=0.5)

    # ------------------------------------------------------------------ acting
    def _act(self, obs: np.ndarray, info: dict) -> np.ndarray:
        snaps = _snapshots(info, obs.shape[0])
        self._ensure_sim(snaps)
        for lane, snap in enumerate(snaps):
            if snap.steps == 0 or self._models[lane] is None:
                self._start_episode(lane, snap)
        best = self.plan(snaps)
        drives = np.c_[self.freqs, self.volts]
        for lane, snap in enumerate(snaps):
            left = snap.budget_steps - snap.steps
            if 0 < left and self.n_drives**left <= self.exact_endgame_lanes:
                best[lane] = exhaustive_search(self.config, snap, drives)[1][0]
        return self._encoded[best]

    def plan(self, snaps: list[LaneSnapshot]) -> np.ndarray:
        """Index of the best first drive (into the palette) for each lane."""
        cfg = self.config
        n, g, nd = len(snaps), self.n_cand, self.n_drives
        sim = self._sim
        period = cfg.control_period_s
        w, pw = cfg.energy_weight, cfg.progress_weight
        for lane, snap in enumerate(snaps):
            sim.restore(np.arange(lane * g, (lane + 1) * g), snap.state)
        start = np.repeat([s.start_y_m for s in snaps], g)
        goal = np.repeat([s.goal_y_m for s in snaps], g)
        left = np.repeat([s.budget_steps - s.steps for s in snaps], g)
        env_lane = np.repeat(np.arange(n), g)
        first = np.tile(np.arange(g) % nd, n)
        held = np.tile(np.arange(g) < nd, n)
        base_pick = self._base_plans(snaps)  # (n, C) drive per class, decision-time plan
        y_prev = sim.com_position_m()[:, 0]
        value = np.zeros(n * g)
        done = np.zeros(n * g, dtype=bool)
        drive = first.copy()
        most_left = max(s.budget_steps - s.steps for s in snaps)
        horizon = self.horizon
        if min(s.budget_steps - s.steps for s in snaps) <= self.endgame_steps:
            horizon = max(horizon, min(most_left, self.endgame_steps))
        for h in range(horizon):
            if h == 0:
                # the first period is the same for a drive held and a drive followed by
                # the base plan: simulate it once, then copy the state
                dur = np.where(held & (left > 0), period, 0.0)
            else:
                base = self._base_drives(env_lane, y_prev - start, base_pick)
                drive = np.where(held, drive, base)
                dur = np.where(done | (left <= h), 0.0, period)
            stats = sim.advance(
                self.freqs[drive], self.volts[drive], dur, check_inputs=False, check=False
            )
            status = sim.status.copy()
            if h == 0:
                src = np.flatnonzero(held)
                sim.copy_state(src, src + nd)
                stats[src + nd] = stats[src]
                status[src + nd] = status[src]
            bad = status != K.OK
            y = np.where(bad, y_prev, sim.com_position_m()[:, 0])
            live = ~done & (left > h)
            capped_prev, capped = np.minimum(y_prev, goal), np.minimum(y, goal)
            gain = pw * (capped - capped_prev) * 1e3 - w * stats[:, K.S_ENERGY] * 1e3
            value += np.where(live & ~bad, gain, 0.0)
            value[bad & live] = -np.inf
            arrived = live & (y >= goal)
            late = live & ~arrived & (left == h + 1)
            value -= np.where(late, pw * (capped - start) * 1e3, 0.0)
            done |= arrived | late | bad
            y_prev = y
        terminal = self._terminal(snaps, env_lane, y_prev, left - horizon, start, goal)
        value += np.where(done, 0.0, terminal)
        scores = value.reshape(n, g)
        best = np.argmax(scores, axis=1)
        return best % nd

    def _base_plans(self, snaps: list[LaneSnapshot]) -> list[np.ndarray]:
        plans = []
        for lane, snap in enumerate(snaps):
            model = self._models[lane]
            speeds, energies = self._menus[lane]
            y = snap.com_y_m - snap.start_y_m
            d = snap.goal_y_m - snap.start_y_m
            lengths = model.lengths(y, d)[None, :]
            n_bar = model.barriers_ahead(y, d)
            t_left = (snap.budget_steps - snap.steps - n_bar) * snap.control_period_s
            _, _, pick = plan_energy(lengths, np.array([t_left]), speeds[None], energies[None])
            plans.append(pick[0])
        return plans

    def _base_drives(self, env_lane, y_rel, base_pick) -> np.ndarray:
        out = np.empty(len(env_lane), dtype=np.int64)
        period = self.config.control_period_s
        for k, (lane, rel) in enumerate(zip(env_lane, y_rel)):
            model = self._models[lane]
            speeds, _ = self._menus[lane]
            cls = model.class_at(rel)
            pick = int(base_pick[lane][cls])
            barrier = model.course.next_obstacle(rel - 2e-3)
            reach = speeds[cls, pick] * period + 3e-3
            if barrier is not None and barrier.position_m - rel < reach:
                pick = self.hop_index
            out[k] = pick
        return out

    def _terminal(self, snaps, env_lane, y_abs, left, start, goal) -> np.ndarray:
        cfg = self.config
        w, pw = cfg.energy_weight, cfg.progress_weight
        period = cfg.control_period_s
        m = len(env_lane)
        n_cls = max(self._models[k].n_classes for k in range(len(snaps)))
        lengths = np.zeros((m, n_cls))
        speeds = np.full((m, n_cls, self.n_drives), 1.0)
        energies = np.zeros((m, n_cls, self.n_drives))
        n_bar = np.zeros(m)
        for k in range(m):
            lane = env_lane[k]
            model = self._models[lane]
            sp, en = self._menus[lane]
            rel = y_abs[k] - start[k]
            c = model.n_classes
            lengths[k, :c] = model.lengths(rel, goal[k] - start[k])
            speeds[k, :c], energies[k, :c] = sp, en
            n_bar[k] = model.barriers_ahead(rel, goal[k] - start[k])
        t_left = (left - n_bar) * period
        energy_j, slack, _ = plan_energy(lengths, t_left, speeds, energies)
        hop_j = (
            np.array(
                [
                    self._menus[lane][1][0, self.hop_index]
                    * self._menus[lane][0][0, self.hop_index]
                    for lane in env_lane
                ]
            )
            * period
        )
        energy_j = energy_j + n_bar * hop_j
        p = 1.0 / (1.0 + np.exp(-(slack - self.margin_s) / self.scale_s))
        capped = (np.minimum(y_abs, goal) - start) * 1e3
        distance = (goal - start) * 1e3
        return p * pw * (distance - capped) - (1.0 - p) * pw * capped - w * energy_j * 1e3


def _snapshots(info: dict, n: int) -> list[LaneSnapshot]:
    if "privileged_state" not in info:
        raise ValueError(
            "the planning oracle needs info['privileged_state'] (MilliGait-v1 with "
            "obs_mode='privileged' provides it after reset and every step)"
        )
    states = info["privileged_state"]
    if isinstance(states, LaneSnapshot):
        states = [states]
    states = list(states)
    if len(states) != n:
        raise ValueError(f"info['privileged_state'] holds {len(states)} lanes, obs has {n}")
    return states


def exhaustive_search(
    config: Any, snap: LaneSnapshot, drives: np.ndarray
) -> tuple[float, tuple[int, ...], np.ndarray]:
    """Every sequence of ``drives`` (``(k, 2)`` Hz and V) over the rest of the budget from
    ``snap`` (the whole episode when ``snap.steps == 0``), simulated exactly on cloned
    states.

    Returns (best return, its drive indices, every sequence's return); the returns are
    the env's from ``snap`` on (progress to the goal line, energy, the failed mission's
    refund). Costs ``k ** periods_left`` lanes: for short checks of the oracle and its
    exact endgame.
    """
    import itertools

    from milligym.agents.base import task_config
    from milligym.envs.actions import ActionMap

    cfg = task_config(config)
    actions = ActionMap.of(cfg)
    enc = actions.encode(np.asarray(drives)[:, 0], np.asarray(drives)[:, 1])
    freqs, volts = actions.decode(enc.astype(float))
    steps = snap.budget_steps - snap.steps
    seqs = np.array(list(itertools.product(range(len(drives)), repeat=steps)), dtype=np.int64)
    m = len(seqs)
    _, _, max_seg, max_surf = terrain_capacity(cfg, task_course(cfg))
    sim = BatchSimulator([snap.robot], [snap.terrain], max_segments=max_seg, max_surfaces=max_surf)
    big = BatchSimulator([snap.robot] * m, None, max_segments=max_seg, max_surfaces=max_surf)
    big.set_lane(0, robot=snap.robot, terrain=snap.terrain)
    big.copy_lane(0, np.arange(1, m))
    big.restore(np.arange(m), snap.state)
    del sim
    w, pw, period = cfg.energy_weight, cfg.progress_weight, cfg.control_period_s
    start, goal = snap.start_y_m, snap.goal_y_m
    value = np.zeros(m)
    done = np.zeros(m, dtype=bool)
    y_prev = big.com_position_m()[:, 0]
    for h in range(steps):
        d = seqs[:, h]
        stats = big.advance(
            freqs[d], volts[d], np.where(done, 0.0, period), check_inputs=False, check=False
        )
        y = big.com_position_m()[:, 0]
        live = ~done
        gain = pw * (np.minimum(y, goal) - np.minimum(y_prev, goal)) * 1e3
        value += np.where(live, gain - w * stats[:, K.S_ENERGY] * 1e3, 0.0)
        arrived = live & (y >= goal)
        late = live & ~arrived & (h == steps - 1)
        value -= np.where(late, pw * (np.minimum(y, goal) - start) * 1e3, 0.0)
        done |= arrived
        y_prev = y
    best = int(np.argmax(value))
    return float(value[best]), tuple(int(k) for k in seqs[best]), value
