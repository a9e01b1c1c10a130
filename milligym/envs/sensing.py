"""What a ``MilliGait-v1`` robot senses in each observation mode (``obs_mode``).

Each feature is a row of a table (name, meaning, unit, bounds, noise sd at
``sensor_noise=1``); the observation is the table's rows in order, clipped to the bounds,
float32. ``sensor_noise`` scales every noise sd (0 turns all noise off).

* ``tracked`` (the default; what the paper's experiments had): the CoM position from an
  external camera, **one control period old** (the frame is processed while the next
  period runs) and with Gaussian noise of sd 0.3 mm (about one pixel of a 1920-pixel
  frame over a 0.6 m field of view, for a centroid tracker); displacements between
  camera readings; the mission (goal distance, budget, clock); the robot's own charge
  use and its previous drive.
* ``onboard`` (the paper's future-work setting): no position at all. PZT self-sensing of
  the leg signal in the last period, with noise, and the same mission, charge and drive
  features. The self-sensing features are what a detection circuit on the leg signal
  reads from the simulated leg dynamics: the rate of impact transients, the fraction of
  the period the leg is unloaded (airborne), whether the leg is at rest at the
  square-wave switches (the hop signature), how regular the impacts are per forcing
  cycle, and the share of impacts whose impulse points backwards (a foot striking a
  face rather than the ground: the impulse direction is the sign of the horizontal
  modal response). The sagittal multi-module kernel will add per-module lock-in
  amplitude and phase; they will be appended here.
* ``privileged`` (for oracles and analysis): the tracked features plus the true position,
  the course ahead and the realised robot's parameters.

Charge use is read without noise: a coulomb counter on the drive electronics is far more
precise than any motion sensor here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from milligym.physics import kernels as K

V1_OBS_MODES = ("tracked", "onboard", "privileged")
#: camera noise sd (mm) at sensor_noise=1
CAMERA_SD_MM = 0.3
#: look-ahead cap of the privileged course features (mm)
AHEAD_CAP_MM = 1000.0


@dataclass(frozen=True)
class Feature:
    """One observation entry: ``name``, meaning, unit, bounds, noise sd at noise 1."""

    name: str
    description: str
    unit: str
    low: float
    high: float
    noise_sd: float = 0.0


def mission_features(max_distance_mm: float, max_budget_s: float, e_max_mj: float):
    return (
        Feature(
            "goal_distance_mm", "mission distance D: start to goal line", "mm", 0.0, max_distance_mm
        ),
        Feature("budget_s", "mission time budget T", "s", 0.0, max_budget_s),
        Feature("elapsed_s", "time since the start (the robot's clock)", "s", 0.0, max_budget_s),
        Feature("remaining_s", "budget left, T - elapsed", "s", -max_budget_s, max_budget_s),
        Feature("energy_mj", "PZT charging energy used in the last period", "mJ", 0.0, e_max_mj),
        Feature("episode_energy_mj", "charging energy used since the start", "mJ", 0.0, 1e6),
        Feature("prev_frequency", "previous frequency action (normalised)", "-", -1.0, 1.0),
        Feature("prev_voltage", "previous voltage action (normalised)", "-", -1.0, 1.0),
    )


def camera_features(history: int, max_distance_mm: float, step_mm: float):
    rows = [
        Feature(
            "camera_position_mm",
            "camera CoM position from the start, one period old",
            "mm",
            -max_distance_mm,
            2.0 * max_distance_mm,
            CAMERA_SD_MM,
        ),
        Feature(
            "camera_to_goal_mm",
            "D minus camera_position_mm",
            "mm",
            -max_distance_mm,
            2.0 * max_distance_mm,
        ),
        Feature(
            "camera_progress_mm",
            "camera displacement between the last two readings",
            "mm",
            -step_mm,
            step_mm,
        ),
    ]
    rows += [
        Feature(
            f"camera_progress_lag{k}_mm",
            f"camera displacement {k} readings earlier",
            "mm",
            -step_mm,
            step_mm,
        )
        for k in range(1, history + 1)
    ]
    return tuple(rows)


SELF_SENSING = (
    Feature(
        "impact_rate_hz",
        "foot impact transients per second in the last period",
        "1/s",
        0.0,
        5000.0,
        5.0,
    ),
    Feature(
        "airborne_fraction",
        "fraction of the last period with the leg unloaded",
        "-",
        0.0,
        1.0,
        0.03,
    ),
    Feature(
        "rest_fraction", "share of square-wave switches with the leg at rest", "-", 0.0, 1.0, 0.05
    ),
    Feature("impact_regularity", "share of forcing cycles with an impact", "-", 0.0, 1.0, 0.05),
    Feature(
        "backward_impact_fraction",
        "share of impacts with a backward impulse (a face)",
        "-",
        0.0,
        1.0,
        0.05,
    ),
)


def privileged_features(max_distance_mm: float, step_mm: float):
    cap = AHEAD_CAP_MM
    return (
        Feature(
            "true_position_mm",
            "CoM position from the start, exact and current",
            "mm",
            -max_distance_mm,
            2.0 * max_distance_mm,
        ),
        Feature(
            "true_progress_mm", "exact CoM progress in the last period", "mm", -step_mm, step_mm
        ),
        Feature(
            "barrier_distance_mm",
            f"foot to the next barrier face ({cap:g} if none)",
            "mm",
            0.0,
            cap,
        ),
        Feature("barrier_height_mm", "height of the next barrier (0 if none)", "mm", 0.0, 50.0),
        Feature("rough_here_sd_um", "roughness sd under the foot (0 if smooth)", "um", 0.0, 1000.0),
        Feature(
            "rough_left_mm", "rest of the rough stretch under the foot (0 if none)", "mm", 0.0, cap
        ),
        Feature(
            "rough_distance_mm", f"foot to the next rough stretch ({cap:g} if none)", "mm", 0.0, cap
        ),
        Feature("rough_next_sd_um", "roughness sd of the next rough stretch", "um", 0.0, 1000.0),
        Feature("rough_next_length_mm", "length of the next rough stretch", "mm", 0.0, cap),
        Feature("surface_cor", "coefficient of restitution under the foot", "-", 0.0, 1.0),
        Feature(
            "surface_friction", "friction coefficient under the foot (capped at 5)", "-", 0.0, 5.0
        ),
        Feature("robot_mass_ratio", "realised mass / nominal", "-", 0.0, 5.0),
        Feature("robot_gain_ratio", "realised mode-1 actuator gain / nominal", "-", 0.0, 5.0),
        Feature("robot_stiffness_ratio", "realised mode-1 stiffness / nominal", "-", 0.0, 5.0),
        Feature("robot_damping_ratio", "realised mode-1 damping / nominal", "-", 0.0, 5.0),
    )


#: how many features the privileged observation appends to the tracked one
N_PRIVILEGED_FEATURES = len(privileged_features(1.0, 1.0))

#: the privileged features by what they tell (every one in exactly one group): the
#: ``hide_privileged`` option of a v1 task zeroes whole groups, for ablations of what a
#: privileged policy needs to know (a zero feature carries no information)
PRIVILEGED_GROUPS = {
    "position": ("true_position_mm", "true_progress_mm"),
    "course": (
        "barrier_distance_mm",
        "barrier_height_mm",
        "rough_here_sd_um",
        "rough_left_mm",
        "rough_distance_mm",
        "rough_next_sd_um",
        "rough_next_length_mm",
        "surface_cor",
        "surface_friction",
    ),
    "robot": (
        "robot_mass_ratio",
        "robot_gain_ratio",
        "robot_stiffness_ratio",
        "robot_damping_ratio",
    ),
}


def hidden_features(groups) -> tuple[str, ...]:
    """The names of the privileged features that hiding ``groups`` zeroes."""
    return tuple(name for group in groups for name in PRIVILEGED_GROUPS[group])


def privileged_kwargs(env_kwargs: dict) -> dict:
    """The same task with the privileged observation: what the planning oracle plays on
    (the same episodes - robots, courses, missions, noise - for the same seeds)."""
    return {**env_kwargs, "obs_mode": "privileged"}


def tracked_part(privileged_obs: np.ndarray) -> np.ndarray:
    """The tracked observation inside privileged ones ``(..., dim)``: its leading features.

    The privileged table is the tracked table with :func:`privileged_features` appended
    (:func:`feature_table`), so a policy that sees only tracked features can be taught from
    what a privileged one saw (the warm start's ``oracle`` teacher)."""
    return privileged_obs[..., : privileged_obs.shape[-1] - N_PRIVILEGED_FEATURES]


def feature_table(
    obs_mode: str,
    history: int,
    max_distance_mm: float,
    max_budget_s: float,
    e_max_mj: float,
    step_mm: float,
) -> tuple[Feature, ...]:
    """The ordered features of ``obs_mode`` (see the module docstring)."""
    mission = mission_features(max_distance_mm, max_budget_s, e_max_mj)
    if obs_mode == "onboard":
        return mission + SELF_SENSING
    camera = camera_features(history, max_distance_mm, step_mm)
    if obs_mode == "tracked":
        return mission + camera
    return mission + camera + privileged_features(max_distance_mm, step_mm)


def self_sensing(stats: np.ndarray) -> np.ndarray:
    """Noise-free self-sensing features ``(n, 5)`` from kernel statistics ``(n, NSTAT)``."""
    dur = np.where(stats[:, K.S_DURATION] > 0, stats[:, K.S_DURATION], 1.0)
    impacts = stats[:, K.S_IMPACTS] + stats[:, K.S_FACE_HITS]
    with np.errstate(invalid="ignore", divide="ignore"):
        switches = stats[:, K.S_UP] + stats[:, K.S_DOWN]
        rest = np.where(
            switches > 0, (stats[:, K.S_UP_REST] + stats[:, K.S_DOWN_REST]) / switches, 0.0
        )
        regular = np.where(
            stats[:, K.S_CYCLES] > 0, stats[:, K.S_CYC_IMPACT] / stats[:, K.S_CYCLES], 0.0
        )
        backward = np.where(impacts > 0, stats[:, K.S_FACE_HITS] / impacts, 0.0)
    return np.stack([impacts / dur, stats[:, K.S_AIRBORNE] / dur, rest, regular, backward], axis=1)
