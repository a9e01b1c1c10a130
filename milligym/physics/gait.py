"""Gait labels from per-period statistics (docs/model.md Sec. 10).

* ``stand``: never airborne.
* ``hop`` (the paper's region 1): at every square-wave up-switch the robot is in stance
  with the leg at rest (deviation energy from the stance equilibrium below 0.05^2 of
  ``1/2 sum (2 kappa_i V)^2 / k_i``, the single-mode criterion
  ``sqrt((q - q_eq)^2 + (q'/w_s)^2) < 0.05 * 2 u0 / k``). In a window holding no
  up-switch (a control period shorter than a forcing period) down-switches are used.
* ``run`` (the region-3 analogue, "uniform"): not at rest, an impact in every closed
  cycle and per-cycle apex heights with coefficient of variation below 0.25.
* ``irregular`` (region 2): anything else.
* ``walk`` (leg-module robots, paper Sec. 6.2: "1-2 legs on ground at all times"): feet
  leave the ground, but at every instant some foot is on it and the robot is never
  airborne (``S_FOOTUP_T > 0``, ``S_NOFOOT_T == 0``, ``S_AIRBORNE == 0``).
* ``tumble``: the robot tumbled during (or before) the window (``S_TUMBLED``).

Codes 0-3 keep their meaning from the symmetric model; ``walk`` and ``tumble`` are
appended (the symmetric kernel never produces them: its sagittal columns stay 0).
Precedence: tumble, then stand, hop, walk, run, irregular.
"""

from __future__ import annotations

import numpy as np

from milligym.physics import kernels as K

GAITS = ("stand", "hop", "run", "irregular", "walk", "tumble")
STAND, HOP, RUN, IRREGULAR, WALK, TUMBLE = range(6)
APEX_CV_MAX = 0.25


def classify(stats: np.ndarray) -> np.ndarray:
    """Gait code per row of a ``(N, NSTAT)`` statistics array (codes index ``GAITS``)."""
    s = np.atleast_2d(stats)
    airborne = s[:, K.S_AIRBORNE] > 0.0
    n_up = s[:, K.S_UP]
    n_down = s[:, K.S_DOWN]
    up_rest = (n_up > 0) & (s[:, K.S_UP_REST] == n_up)
    down_rest = (n_up == 0) & (n_down > 0) & (s[:, K.S_DOWN_REST] == n_down)
    hop = airborne & (up_rest | down_rest)
    cycles = s[:, K.S_CYCLES]
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_apex = s[:, K.S_APEX_SUM] / cycles
        var_apex = np.maximum(s[:, K.S_APEX_SQ] / cycles - mean_apex**2, 0.0)
        cv = np.sqrt(var_apex) / np.abs(mean_apex)
    uniform = (cycles > 0) & (s[:, K.S_CYC_IMPACT] == cycles) & (cv < APEX_CV_MAX)
    walk = ~airborne & (s[:, K.S_FOOTUP_T] > 0.0) & (s[:, K.S_NOFOOT_T] == 0.0)
    code = np.full(s.shape[0], IRREGULAR, dtype=np.int64)
    code[uniform] = RUN
    code[walk] = WALK
    code[hop] = HOP
    code[~airborne & ~walk] = STAND
    code[s[:, K.S_TUMBLED] > 0.0] = TUMBLE
    return code


def gait_name(code: int) -> str:
    return GAITS[int(code)]
