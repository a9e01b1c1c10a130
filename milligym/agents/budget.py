"""The budget-aware rule-based planner for ``MilliGait-v1``.

Every period it estimates where it is, works out the mean speed the rest of the mission
needs, and takes the cheapest drive of its flat-ground menu (the nominal robot's, see
:func:`~milligym.agents.signals.flat_menu`) fast enough for it:

* position: the camera reading plus the expected progress of the last period (the camera
  is one period late); onboard, dead reckoning from the menu speeds (no position sensed);
* required speed: remaining distance / (remaining time - reserve), with the reserve
  ``margin_s + margin_fraction x remaining time + margin_s_per_m x remaining distance``
  kept for what it cannot see coming (barriers and rough ground it will meet on the
  way: the longer the way, the more of them);
* ground: the ratio of measured to expected running speed (an exponential average with
  weight ``adapt``) scales the running drives' speed (and their energy per metre by its
  inverse) - on rough ground running slows, hopping does not, so a slow ratio makes the
  hop the cheaper choice; while not running the ratio relaxes back towards 1 by
  ``relax`` per period;
* floor: running drives below ``min_run_voltage_v`` are never chosen (the cheap runs
  stall at barriers; the floor trades their savings against those stalls);
* barriers: a reading below ``threshold`` x expected progress means blocked: hop at
  ``hop_voltage_v`` for ``hop_steps`` periods; blocked again right after (the barrier
  is higher than that hop clears), run at ``bounce_voltage_v`` for ``hop_steps``
  periods to bounce over it, and keep alternating until a reading shows progress.

With today's presets the cheapest gait on smooth ground is a low-voltage run, so the rule
hops only at barriers and on ground that slows running; with hopping cheaper per metre
(the recalibrated biped) the same rule hops whenever the budget allows.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from milligym.agents.base import Policy
from milligym.agents.reactive import _episode_starts
from milligym.agents.signals import Reader, flat_menu
from milligym.analysis.gait_map import optimal_excitations

PLANNER_SPACE = {
    "margin_s": (0.0, 3.0),
    "margin_fraction": (0.0, 0.3),
    "margin_s_per_m": (0.0, 20.0),
    "threshold": (0.05, 0.9),
    "hop_steps": (1, 3),
    "hop_voltage_v": (100.0, 200.0),
    "bounce_voltage_v": (80.0, 200.0),
    "adapt": (0.05, 0.9),
    "relax": (0.0, 0.5),
    "min_run_voltage_v": (20.0, 200.0),
}
#: starting candidates of the tuner: no reserve, running never below a fast voltage
PLANNER_WARM_STARTS = tuple(
    {
        "margin_s": 0.0,
        "margin_fraction": 0.0,
        "margin_s_per_m": 0.0,
        "threshold": 0.3,
        "hop_steps": 1,
        "hop_voltage_v": 200.0,
        "bounce_voltage_v": 150.0,
        "adapt": 0.3,
        "relax": 0.2,
        "min_run_voltage_v": v,
    }
    for v in (60.0, 100.0, 120.0, 150.0)
)
RUN_VOLTAGES = tuple(range(20, 201, 10))
HOP_VOLTAGES = (120.0, 160.0, 200.0)


class BudgetPlanner(Policy):
    """Cheapest drive fast enough for the mission (see module docstring)."""

    name = "planner"

    def __init__(self, env: Any, backward_reference: float = 0.3, **overrides: float) -> None:
        super().__init__(env)
        from milligym.agents.tuned import tuned_parameters

        cfg = self.config
        unknown = set(overrides) - set(PLANNER_SPACE)
        if unknown:
            raise ValueError(
                f"unknown planner parameter(s) {sorted(unknown)}; allowed: "
                f"{', '.join(PLANNER_SPACE)}"
            )
        params = {
            "margin_s": 1.0,
            "margin_fraction": 0.05,
            "margin_s_per_m": 0.0,
            "threshold": 0.3,
            "hop_steps": 1,
            "hop_voltage_v": 200.0,
            "bounce_voltage_v": 150.0,
            "adapt": 0.3,
            "relax": 0.2,
            "min_run_voltage_v": 20.0,
            **tuned_parameters("planner", cfg),
            **{k: v for k, v in overrides.items() if v is not None},
        }
        self.params = params
        best = optimal_excitations(cfg.robot.name, cfg.robot)
        f_run, f_hop = best["running"][0], best["hopping"][0]
        v_max = cfg.voltage_range_v[1]
        drives = [(f_run, v) for v in RUN_VOLTAGES if v <= v_max]
        self.n_run = len(drives)
        drives += [(f_hop, v) for v in HOP_VOLTAGES if v <= v_max]
        drives.append((f_run, min(float(params["bounce_voltage_v"]), v_max)))
        drives.append((f_hop, min(float(params["hop_voltage_v"]), v_max)))
        self.menu = flat_menu(cfg.robot.name, drives)
        self.barrier_index = len(drives) - 1  # the barrier hop
        self.bounce_index = len(drives) - 2  # the bouncing run
        self._actions = self.actions.encode(self.menu.frequency_hz, self.menu.voltage_v)
        self.reader = Reader(cfg, backward_reference)
        self.period = cfg.control_period_s
        self.expected_mm = self.menu.speed_mps * self.period * 1e3
        self.is_run = np.arange(len(drives)) < self.n_run
        self.safe = ~self.menu.tumbled  # drives that tumbled no menu realisation
        # travel runs below the floor voltage are never chosen (they stall at barriers)
        self.travel = ~self.is_run | (self.menu.voltage_v >= float(params["min_run_voltage_v"]))
        self.lag = 2 if self.reader.has_camera else 1  # calls from a choice to its reading
        self.reset()

    def reset(self, seed: int | None = None, n_envs: int = 1) -> None:
        super().reset(seed, n_envs)
        self._calls = np.zeros(n_envs, dtype=np.int64)
        self._pos = np.zeros(n_envs)
        self._ratio = np.ones(n_envs)
        self._timer = np.zeros(n_envs, dtype=np.int64)
        self._attempt = np.zeros(n_envs, dtype=np.int64)
        self._since = np.full(n_envs, 99, dtype=np.int64)  # periods since a barrier action
        self._chosen = np.full((n_envs, 2), self.barrier_index, dtype=np.int64)

    def _act(self, obs, info):
        n = obs.shape[0]
        if self._calls.shape[0] != n:
            self.reset(n_envs=n)
        p = self.params
        starts = _episode_starts(self.reader, obs)
        self._calls[starts] = 0
        self._pos[starts] = 0.0
        self._ratio[starts] = 1.0
        self._timer[starts] = 0
        self._attempt[starts] = 0
        self._since[starts] = 99
        last = self._chosen[:, 1]  # drive of the period just simulated
        before = self._chosen[:, 0]  # drive of the period before
        scale = np.where(self.is_run[last], self._ratio, 1.0)
        action = np.array([self.barrier_index, self.bounce_index])
        if self.reader.has_camera:
            # the camera reading is of the period before the last one
            ref = before
            measured = self._calls >= 2
            # a travel reading taken just before a barrier action began is already handled
            stale = np.isin(last, action)
        else:
            ref = last
            measured = self._calls >= 1
            stale = np.zeros(n, dtype=bool)
        fraction = self.reader.progress_fraction(obs, self.expected_mm[ref])
        travel = measured & ~np.isin(ref, action) & ~stale
        blocked = travel & (fraction < p["threshold"]) & (self._timer == 0)
        if self.reader.has_camera:
            learn = travel & ~blocked & self.is_run[ref]
            obs_ratio = np.clip(fraction, 0.0, 2.0)
            self._ratio = np.where(
                learn, (1 - p["adapt"]) * self._ratio + p["adapt"] * obs_ratio, self._ratio
            )
            camera = self.reader(obs, "camera_position_mm")
            ahead = np.where(self._calls >= 1, self.expected_mm[last] * scale, 0.0)
            self._pos = camera + ahead
        else:
            moved = np.where(measured & ~blocked, self.expected_mm[last] * scale, 0.0)
            self._pos = self._pos + moved
        not_running = ~self.is_run[last] & (self._calls >= 1)
        self._ratio = np.where(
            not_running, self._ratio + p["relax"] * (1.0 - self._ratio), self._ratio
        )
        choice = self._budget_choice(obs)
        # blocked again on the first travel readings after a barrier action: the next
        # attempt (hop, bouncing run, hop, ...); after a clear stretch: a hop first
        again = blocked & (self._since <= self.lag + 1)
        self._attempt = np.where(blocked, np.where(again, self._attempt + 1, 0), self._attempt)
        self._timer[blocked] = int(round(p["hop_steps"]))
        acting = self._timer > 0
        self._timer[acting] -= 1
        barrier_drive = np.where(self._attempt % 2 == 0, self.barrier_index, self.bounce_index)
        choice = np.where(acting, barrier_drive, choice)
        self._since = np.where(acting, 0, self._since + 1)
        self._chosen[:, 0] = self._chosen[:, 1]
        self._chosen[:, 1] = choice
        self._calls += 1
        return self._actions[choice]

    def _budget_choice(self, obs: np.ndarray) -> np.ndarray:
        p = self.params
        remaining_s = self.reader(obs, "remaining_s")
        # an estimate past the goal (the goal line not yet crossed): keep going cheaply
        distance = np.maximum(self.reader(obs, "goal_distance_mm") - self._pos, 1.0)
        reserve = (
            p["margin_s"]
            + p["margin_fraction"] * remaining_s
            + p["margin_s_per_m"] * distance * 1e-3
        )
        needed = distance / np.maximum(remaining_s - reserve, self.period)  # mm/s
        ratio = np.where(self.is_run[None, :], self._ratio[:, None], 1.0)
        speed = self.menu.speed_mps[None, :] * 1e3 * ratio  # (n, drives) mm/s
        cost = self.menu.energy_per_m_j[None, :] / np.maximum(ratio, 1e-3)
        cost[:, self.barrier_index] = np.inf  # the barrier drives are no travel gaits
        cost[:, self.bounce_index] = np.inf
        cost[:, ~self.travel] = np.inf
        # a drive that tumbled a menu realisation is never chosen, even when late
        fast_enough = (speed >= needed[:, None]) & self.safe[None, :]
        cheapest = np.argmin(np.where(fast_enough, cost, np.inf), axis=1)
        speed_ok = speed.copy()
        speed_ok[:, self.barrier_index] = -np.inf
        speed_ok[:, self.bounce_index] = -np.inf
        speed_ok[:, self.menu.tumbled] = -np.inf
        fastest = np.argmax(speed_ok, axis=1)
        return np.where(fast_enough.any(axis=1), cheapest, fastest)
