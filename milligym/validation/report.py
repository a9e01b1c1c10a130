"""The report's data model: check rows, sections, figures, sweep settings, the a-priori
tolerances and the reasons cited for a miss (docs/validation.md, validation.json)."""

from __future__ import annotations

from dataclasses import dataclass, field

#: unit scales of the report's numbers
MM = 1e3  # m -> mm
UJ = 1e6  # J -> uJ
MW = 1e3  # W -> mW

# Tolerances, chosen a priori from the kind of number, never from the model's output:
TOL_SIM_REGULAR = 0.15  # a paper *simulation* value in a regular (hop) regime
TOL_SIM_CHAOTIC = 0.25  # a paper simulation value in a chaotic regime (one paper run)
TOL_EXP = 0.25  # a paper *experimental* value quoted without uncertainty
TOL_ENERGY = 0.02  # an energy/power number: arithmetic from C and V, no mechanics
TOL_ETA = 0.30  # cost of transport: inherits the speed error and the energy reading
TOL_RATIO = 0.25  # a trend ratio read from a paper figure

#: Why the model misses a paper number (docs/model.md Secs. 10-11). Checks cite them by key;
#: the report lists each cited reason once, numbered in order of first citation.
REASONS: dict[str, str] = {
    "jump-voltage": (
        "The experiment's voltage is not stated (Sec. 5.1: the amplifier reaches 160 V, "
        "tests ran up to 200 V). At 160 V the model reproduces the paper's own 1.3 mm "
        "simulation (Fig. 9); the model's hop height grows with voltage (~2.1 mm at 200 V). "
        "Rocking and the wire tethers are not modelled."
    ),
    "hop-progress": (
        "In the model the forward progress per hop is set by the lift-off direction of the "
        "paper's mode vector e = (sin phi, 1 - sin phi) (e_y/e_z = 0.21 at 10 deg) plus the "
        "stance leg bending; it barely changes with the impact law, the CoR or the "
        "mode-vector normalisation (sensitivity table). The paper's own eta = 0.027 at "
        "2 Hz/160 V under the literal energy reading implies 2.3 mm/s = 1.15 mm per hop, "
        "against 0.78 mm per hop in its 3.9 mm/s at 5 Hz, so the paper's low-frequency "
        "numbers disagree among themselves by ~30 %. The cause of the remaining gap is not "
        "identified; nothing was tuned to close it."
    ),
    "high-frequency": (
        "At 200 Hz the single-mode table2 model is far below its stance resonance "
        "(f_s = 502 Hz, Omega = 0.22), while the paper calls ~200 Hz 'resonant running' "
        "(docs/model.md Sec. 11.1: f_n = 923 Hz is kept, the paper's Omega values carry a 2 pi "
        "slip). "
        "Higher leg modes are absent (assumption A2). The unstated tangential impact law "
        "matters most: with the paper-consistent no-slip impacts (mu_imp = inf, docs/model.md "
        "Sec. 11.7) a landing stops the foot unless stopping it would pull (Sec. 7.3.1); "
        "frictionless impacts give ~2.5x the speed "
        "(sensitivity table)."
    ),
    "two-pi": (
        "docs/model.md Sec. 11.1: with f_n = 923 Hz the paper's Omega values (hop below Omega ~ "
        "0.1 at "
        "~10-15 Hz) only fit if Omega was computed as 2 pi f / f_n[Hz] (a 2 pi slip: "
        "2 pi x 15 Hz / 923 = 0.10). The true Omega = f / f_n of the model's hop limit is "
        "~0.02. The paper also does not state the voltage of its transition; the model's "
        "hop limit falls with voltage (100/160/200 V values in the notes)."
    ),
    "region3": (
        "docs/model.md Sec. 11.1: in this single-mode reading no uniform-bouncing region appears "
        "near "
        "resonance; with f_n = 923 Hz the paper's Omega > 0.5 means f > 462 Hz, where the "
        "no-slip model bounces irregularly."
    ),
    "high-jumps": (
        "Above a few hundred Hz the no-slip single-mode model bounces irregularly and "
        "sometimes very high (the paper's region 2 'can give rise to very large jumps'); "
        "the real robot has higher modes, rocking, tethers and rough ground that break up "
        "such resonant bouncing."
    ),
    "energy": (
        "docs/model.md Sec. 11.3: eq. 20 says E1 = 1/2 C V^2 per switch ('literal'), but the "
        "quoted "
        "3.2 uJ at 20 V and 46 mW at 200 Hz/120 V are 1/2 C (2V)^2 per switch of the +/-V "
        "square wave ('bipolar'); 819 uJ per jump equals 4 bipolar switch energies (a "
        "period has 2), or the bipolar power 2 f 1/2 C (2V)^2 = 819 uW read 'per second'; "
        "the eta values fit the literal reading. No single reading reproduces all of them."
    ),
    "eta": (
        "eta = M g v / (2 n_PZT P) (eq. 21). The bipolar power is 4x the literal one, so "
        "under the bipolar reading eta is 4x smaller at the same speed; the literal reading "
        "fits eta at 2 Hz, while at 200 Hz eta inherits the model's speed deficit (see the "
        "200 Hz speed rows)."
    ),
    "proportional": (
        "The jump grows faster than proportionally with Phi_u/Phi_g: it is driven by the "
        "excess of the actuator force over the weight (Phi_u - 1 relative to Phi_g), not "
        "by the ratio alone."
    ),
    "mems": (
        "Psi_z,max depends only on the non-dimensional groups (Phi_u = 1.1, Phi_g = 0.018, "
        "zeta, alpha, phi, mu): the collective reading (docs/model.md Sec. 11.6) gives a smaller "
        "jump "
        "than the paper's 28 (the per-leg reading gives ~24). The preset's f_n = 440 Hz was "
        "inferred assuming Psi = 28 <-> 2 mm (z_eq = 71 um), so the jump in mm inherits the "
        "Psi deficit."
    ),
}


@dataclass(frozen=True)
class Measures:
    """What a row measures, so that a calibration that fitted it can be found.

    Attributes:
        quantities: dataset quantities (``milligym.calibration.dataset.QUANTITIES``) the
            row's number is one reading of (one paper statement may be fitted as a jump
            and checked as a CoM height).
        frequencies_hz: the drive frequencies it covers, ``(low, high)`` in Hz.
        voltages_v: the drive voltages (V); ``None``: any.
    """

    quantities: tuple[str, ...]
    frequencies_hz: tuple[float, float]
    voltages_v: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Check:
    """One row of the validation table.

    Attributes:
        name: what is compared (with the paper's figure/section).
        paper_value: the paper's number, with units and its source (sim/exp).
        model_value: the model's number, with units (mean +/- sd over realisations where
            the motion is chaotic).
        tolerance: the acceptance band, in words.
        passed: ``True``/``False``; ``None`` for an informational (qualitative) row.
        note: how the number was computed; for a miss, by how much and why.
        robot: the preset the row belongs to.
        reasons: keys of :data:`REASONS` that explain a miss.
        measures: what the row measures (``None``: nothing a calibration dataset holds,
            e.g. an energy from C and V); decides whether the row is in-sample.
    """

    name: str
    paper_value: str
    model_value: str
    tolerance: str
    passed: bool | None
    note: str = ""
    robot: str = ""
    reasons: tuple[str, ...] = ()
    measures: Measures | None = None

    @property
    def verdict(self) -> str:
        """``"PASS"``, ``"FAIL"`` or ``"info"``."""
        return "info" if self.passed is None else ("PASS" if self.passed else "FAIL")


@dataclass(frozen=True)
class Figure:
    """A figure written under ``figures/`` with its caption."""

    filename: str
    caption: str


@dataclass
class Section:
    """Output of one section function: a titled group of checks and figures."""

    title: str
    robot: str
    checks: list[Check] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    text: str = ""


@dataclass(frozen=True)
class Settings:
    """Resolution of the sweeps.

    Attributes:
        quick: coarse grids and fewer seeds (a smoke run, < ~60 s).
        n_seeds: fabrication realisations for chaotic numbers (>= 8).
        transition_seeds: realisations for the hop->run 50 % point (docs/model.md Sec. 10: 8).
        duration_s: minimum simulated time of every point (s); the window spans at least
            ``min_window_periods`` forcing periods after the transient.
        min_window_periods: whole periods in the averaging window at least.
        sweep_points_per_decade: log-frequency resolution of the Fig. 4 sweeps.
        transition_step_hz: grid step of the hop->run transition search (Hz).
        transition_max_hz: upper end of that grid (Hz), from 1 Hz.
        angle_step_deg: mode-angle step of Figs. 6-7 (deg, 0-40).
        ratios: Phi_u/Phi_g values of Figs. 6-7.
        band_points: frequencies of the running band (100-1000 Hz) in Fig. 7.
        band_seeds: realisations per point in Fig. 7.
        trajectory_seeds: realisations drawn in Fig. 11.
        parallel: run sweeps on numba's threads. Quick mode runs them serially so that a
            cold numba cache compiles one kernel (the one ``simulate`` needs anyway)
            instead of two (~40 s each).
    """

    quick: bool
    n_seeds: int
    transition_seeds: int
    duration_s: float
    min_window_periods: int
    sweep_points_per_decade: int
    transition_step_hz: float
    transition_max_hz: float
    angle_step_deg: float
    ratios: tuple[float, ...]
    band_points: int
    band_seeds: int
    trajectory_seeds: int
    parallel: bool = True

    @classmethod
    def full(cls) -> Settings:
        """The reference resolution of docs/validation.md."""
        return cls(
            quick=False,
            n_seeds=16,
            transition_seeds=8,
            duration_s=3.0,
            min_window_periods=4,
            sweep_points_per_decade=40,
            transition_step_hz=0.25,
            transition_max_hz=40.0,
            angle_step_deg=2.0,
            ratios=(60.0, 80.0, 100.0, 120.0),
            band_points=12,
            band_seeds=8,
            trajectory_seeds=8,
        )

    @classmethod
    def fast(cls) -> Settings:
        """The ``--quick`` smoke-run resolution."""
        return cls(
            quick=True,
            n_seeds=8,
            transition_seeds=8,
            duration_s=3.0,
            min_window_periods=4,
            sweep_points_per_decade=8,
            transition_step_hz=0.5,
            transition_max_hz=30.0,
            angle_step_deg=10.0,
            ratios=(60.0, 120.0),
            band_points=4,
            band_seeds=4,
            trajectory_seeds=4,
            parallel=False,
        )
