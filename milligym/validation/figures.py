"""The report's PNG figures, drawn in the manner of the paper's Figs. 4, 6-7, 9-11 and 15.

Each ``plot_*`` function writes one file under ``<out>/figures/`` and returns its
:class:`~milligym.validation.report.Figure` (file name and caption). Matplotlib is
imported on first use, with the non-interactive Agg backend.
"""

from __future__ import annotations

import math

import numpy as np

from milligym.physics import GAITS, NondimGroups, Robot, simulate
from milligym.physics.gait import HOP, IRREGULAR, RUN, STAND, TUMBLE, WALK
from milligym.validation.report import MM, Figure
from milligym.validation.runner import Context, Ensemble

GAIT_COLOURS = {
    STAND: "0.75",
    HOP: "tab:green",
    RUN: "tab:blue",
    IRREGULAR: "tab:orange",
    WALK: "tab:olive",
    TUMBLE: "0.2",
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _gait_spans(ax, freqs: np.ndarray, codes: np.ndarray) -> None:
    """Shade each frequency cell by the majority gait over realisations."""
    edges = np.sqrt(freqs[1:] * freqs[:-1])
    lo = np.concatenate([[freqs[0] ** 2 / edges[0]], edges]) if freqs.size > 1 else freqs * 0.9
    hi = np.concatenate([edges, [freqs[-1] ** 2 / edges[-1]]]) if freqs.size > 1 else freqs * 1.1
    for k in range(freqs.size):
        valid = codes[k][codes[k] >= 0]
        if valid.size == 0:
            continue
        major = int(np.bincount(valid, minlength=len(GAITS)).argmax())
        ax.axvspan(lo[k], hi[k], color=GAIT_COLOURS[major], alpha=0.18, lw=0, zorder=0)


def _gait_legend_handles():
    from matplotlib.patches import Patch

    return [Patch(color=GAIT_COLOURS[c], alpha=0.35, label=GAITS[c]) for c in range(len(GAITS))]


def plot_fig4(ctx: Context, name: str, robot: Robot, sweeps: dict[float, Ensemble]) -> Figure:
    """Fig. 4: window max CoM height and mean speed vs frequency, one column per voltage."""
    plt = _pyplot()
    f_n = robot.modes[0].natural_frequency_hz
    volts = list(sweeps)
    fig, axes = plt.subplots(2, len(volts), figsize=(6.0 * len(volts), 7.2), sharex=True)
    axes = np.atleast_2d(axes).reshape(2, len(volts))
    # the paper's numbers: (frequency, value, error, kind); one annotation per panel
    paper_points = {
        (160.0, "height"): ([(2.0, 1.3, 0.0, "sim")], "Fig. 9 (2 Hz): 1.3 mm", (6, 14)),
        (160.0, "speed"): (
            [(5.0, 3.9, 0.0, "sim"), (5.0, 4.2, 0.0, "exp")],
            "Fig. 10 (5 Hz): sim 3.9, exp 4.2 mm/s",
            (6, -22),
        ),
        (100.0, "speed"): (
            [(200.0, 30.5, 0.0, "sim"), (200.0, 33.4, 4.5, "exp")],
            "Fig. 11 (200 Hz): sim 30.5,\nexp 33.4 ± 4.5 mm/s",
            (-10, 4),
        ),
    }
    for col, v in enumerate(volts):
        ens = sweeps[v]
        f = ens.frequency_hz
        grp = robot.groups(v)
        omega_scale = grp.z_eq_m * 2.0 * math.pi * f_n
        for row, (values, scale, unit, label) in enumerate(
            (
                (ens.com_max_m, MM, "mm", "max CoM height"),
                (ens.speed_mps, MM, "mm/s", "mean speed"),
            )
        ):
            ax = axes[row, col]
            _gait_spans(ax, f, ens.seeds(ens.gait))
            seeds = ens.seeds(values) * scale
            mean = np.nanmean(seeds, axis=1)
            sd = np.nanstd(seeds, axis=1, ddof=1)
            ax.plot(
                np.repeat(f, seeds.shape[1]),
                seeds.ravel(),
                ".",
                ms=1.8,
                color="0.55",
                alpha=0.5,
                label="realisations",
            )
            ax.fill_between(f, mean - sd, mean + sd, color="k", alpha=0.12, lw=0)
            ax.plot(f, mean, "k-", lw=1.2, label=f"mean ± sd ({seeds.shape[1]} seeds)")
            ax.plot(f, values[:, 0] * scale, "--", color="tab:purple", lw=0.8, label="nominal")
            points, text, offset = paper_points.get(
                (v, "height" if row == 0 else "speed"), ([], "", (0, 0))
            )
            for fx, yx, err, kind in points:
                ax.errorbar(
                    fx,
                    yx,
                    yerr=err or None,
                    fmt="s" if kind == "sim" else "D",
                    color="tab:red",
                    ms=5,
                    mfc="tab:red" if kind == "sim" else "none",
                    capsize=3,
                    label=f"paper {kind}",
                    zorder=5,
                )
            if points:
                ax.annotate(
                    text,
                    (points[-1][0], points[-1][1]),
                    xytext=offset,
                    textcoords="offset points",
                    fontsize=7,
                    color="tab:red",
                    ha="left" if offset[0] > 0 else "right",
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1.0},
                )
            ax.set_xscale("log")
            ax.set_xlim(1.0, 1000.0)
            ax.grid(alpha=0.3, which="both", lw=0.4)
            ax.set_ylabel(f"{label} ({unit})")
            if row == 0:
                ax.set_ylim(bottom=0.0)
                ax.set_title(f"{name}, {v:g} V  (z_eq = {grp.z_eq_m * 1e6:.1f} µm)")
                ax.secondary_yaxis(
                    "right",
                    functions=(
                        lambda y, z=grp.z_eq_m: y / (z * MM),
                        lambda p, z=grp.z_eq_m: p * z * MM,
                    ),
                ).set_ylabel("Ψ_z = z / z_eq")
                top = ax.secondary_xaxis("top", functions=(lambda x: x / f_n, lambda o: o * f_n))
                top.set_xlabel("Ω = f / f_n")
            else:
                ax.axhline(0.0, color="k", lw=0.5)
                ax.set_xlabel("drive frequency (Hz)")
                ax.secondary_yaxis(
                    "right",
                    functions=(
                        lambda y, s=omega_scale: y / (s * MM),
                        lambda p, s=omega_scale: p * s * MM,
                    ),
                ).set_ylabel("Ψ_y = v / (z_eq ω_n)")
            if row == 1 and col == 0:
                handles, labels = ax.get_legend_handles_labels()
                ax.legend(
                    handles + _gait_legend_handles(),
                    labels + list(GAITS),
                    fontsize=7,
                    loc="lower left",
                    ncol=2,
                )
    fig.suptitle(
        "Fig. 4 analogue: window max height and mean speed vs frequency "
        "(shading: majority gait of the realisations)",
        fontsize=10,
    )
    fig.tight_layout()
    filename = f"fig04_sweep_{name}.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        f"Fig. 4 analogue for {name}: maximum CoM height in the averaging window (top) and "
        "mean speed (bottom) vs drive frequency at "
        + " and ".join(f"{v:g} V" for v in volts)
        + f"; grey dots are the {ctx.settings.n_seeds} fabrication realisations, the black "
        "line their mean ± sd, the dashed line the nominal robot; background colour is "
        "the majority gait (docs/model.md Sec. 10); red markers are the paper's numbers.",
    )


def plot_trajectories(ctx: Context, name: str, robot: Robot) -> list[Figure]:
    """Figs. 9-11: z(t) at 2 Hz/160 V, y(t) at 5 Hz/160 V, y(t) at 200 Hz/100 V."""
    plt = _pyplot()
    figures = []
    # Fig. 9
    res = simulate(robot, 2.0, 160.0, 3.0, record=True)
    t = res.trajectory
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(t["t_s"], t["z_m"] * MM, lw=1.0, label="CoM height z")
    ax.plot(t["t_s"], t["foot_z_m"] * MM, lw=0.8, alpha=0.8, label="foot height")
    ax.axhline(1.3, color="tab:red", ls="--", lw=0.8, label="paper: 1.3 mm jumps")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("height (mm)")
    ax.set_title(f"Fig. 9 analogue: {name}, 2 Hz, 160 V (jump {res.jump_height_m * MM:.2f} mm)")
    ax.set_ylim(top=1.3 * max(1.3, float(np.max(t["z_m"])) * MM))
    ax.legend(fontsize=8, loc="upper center", ncol=3, framealpha=0.95)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig09_z_2Hz_160V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig09_z_2Hz_160V_{name}.png",
            f"Fig. 9 analogue: {name} CoM and foot height at 2 Hz, 160 V (nominal robot).",
        )
    )
    # Fig. 10
    res = simulate(robot, 5.0, 160.0, 2.0, record=True)
    t = res.trajectory
    y0 = t["y_m"][0]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    ax.plot(
        t["t_s"],
        (t["y_m"] - y0) * MM,
        lw=1.0,
        label=f"model ({res.mean_speed_mps * MM:.2f} mm/s in the window)",
    )
    for speed, style, text in ((3.9, "--", "paper sim 3.9 mm/s"), (4.2, ":", "paper exp 4.2 mm/s")):
        ax.plot(t["t_s"], speed * t["t_s"], style, color="tab:red", lw=0.9, label=text)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("forward position (mm)")
    ax.set_title(f"Fig. 10 analogue: {name}, 5 Hz, 160 V")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig10_y_5Hz_160V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig10_y_5Hz_160V_{name}.png",
            f"Fig. 10 analogue: {name} forward position at 5 Hz, 160 V (nominal "
            "robot) with the paper's speeds as slopes.",
        )
    )
    # Fig. 11
    n = ctx.settings.trajectory_seeds
    fig, ax = plt.subplots(figsize=(8, 4.0))
    speeds = []
    cmap = plt.get_cmap("viridis")
    for k in range(n):
        res = simulate(robot, 200.0, 100.0, 2.0, seed=k, record=True, record_dt_s=1e-3)
        t = res.trajectory
        speeds.append(res.mean_speed_mps * MM)
        ax.plot(
            t["t_s"],
            (t["y_m"] - t["y_m"][0]) * MM,
            lw=0.9,
            color=cmap(k / max(1, n - 1)),
            label=f"seed {k}: {speeds[-1]:.1f} mm/s",
        )
    tt = np.array([0.0, 2.0])
    ax.plot(tt, 30.5 * tt, "--", color="tab:red", lw=1.0, label="paper sim 30.5 mm/s")
    ax.fill_between(
        tt, 28.9 * tt, 37.9 * tt, color="tab:red", alpha=0.10, label="paper exp 33.4 ± 4.5 mm/s"
    )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("forward position (mm)")
    ax.set_title(
        f"Fig. 11 analogue: {name}, 200 Hz, 100 V, {n} fabrication realisations "
        f"(mean {np.mean(speeds):.1f} ± {np.std(speeds, ddof=1):.1f} mm/s)"
    )
    ax.legend(fontsize=7, loc="upper left", ncol=2)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(ctx.figure_path(f"fig11_y_200Hz_100V_{name}.png"), dpi=130)
    plt.close(fig)
    figures.append(
        Figure(
            f"fig11_y_200Hz_100V_{name}.png",
            f"Fig. 11 analogue: {name} forward position at 200 Hz, 100 V for {n} "
            "seeded realisations (window mean speeds in the legend); red: the "
            "paper's simulated slope and the experimental band.",
        )
    )
    return figures


def plot_fig6_7(
    ctx: Context,
    name: str,
    angles: np.ndarray,
    ratios: list[float],
    psi_z: np.ndarray,
    psi_y: np.ndarray,
    psi_y_max: np.ndarray,
    g: NondimGroups,
) -> Figure:
    """Figs. 6-7: Psi_z,max, Psi_y and eq. 18's Psi_y,max vs mode angle (deg), one line per
    ratio; the arrays are ``(len(ratios), len(angles))``, ``g`` the preset's groups."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    cmap = plt.get_cmap("plasma")
    table_ratio = round(g.phi_u / g.phi_g, 2)
    for i, ratio in enumerate(ratios):
        colour = cmap(0.1 + 0.75 * i / max(1, len(ratios) - 1))
        style = "--" if ratio == table_ratio else "-"
        label = f"Φu/Φg = {ratio:g}" + (" (table2)" if ratio == table_ratio else "")
        for ax, data in zip(axes, (psi_z, psi_y, psi_y_max)):
            ax.plot(angles, data[i], style, marker="o", ms=3, color=colour, label=label)
    titles = (
        "Fig. 6 analogue: jump height Ψ_z,max (2 Hz)",
        "Fig. 7 analogue: mean running speed Ψ_y",
        "eq. 18: max running speed Ψ_y,max",
    )
    ylabels = (
        "Ψ_z,max = max z / z_eq",
        "max over 100-1000 Hz of mean v / (z_eq ω_n)",
        "max instantaneous v / (z_eq ω_n)",
    )
    for ax, title, ylabel in zip(axes, titles, ylabels):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("mode angle φ (deg)")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.axvline(g.mode_angle_deg, color="0.6", lw=0.7, ls=":")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    filename = f"fig06_07_mode_angle_{name}.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        "Figs. 6-7 analogue: non-dimensional jump height (left), band-maximum mean running "
        "speed (middle) and eq. 18's maximum instantaneous speed (right) vs mode angle for "
        f"several Φu/Φg at {name}'s other values (μ held at {g.mass_ratio:.2f}; dotted line: "
        f"{name}'s angle).",
    )


def plot_fig15(ctx: Context, name: str, robot: Robot, volts: float) -> Figure:
    """Fig. 15: CoM height and forward position at 2 Hz, ``volts`` (V), nominal + seeds."""
    plt = _pyplot()
    fig, (ax_z, ax_y) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    n = min(4, ctx.settings.trajectory_seeds)
    for k, seed in enumerate([None, *range(n - 1)]):
        res = simulate(robot, 2.0, volts, 3.0, seed=seed, record=True)
        t = res.trajectory
        label = "nominal" if seed is None else f"seed {seed}"
        lw, alpha = (1.1, 1.0) if seed is None else (0.7, 0.6)
        ax_z.plot(t["t_s"], t["z_m"] * MM, lw=lw, alpha=alpha, label=label)
        ax_y.plot(t["t_s"], (t["y_m"] - t["y_m"][0]) * MM, lw=lw, alpha=alpha, label=label)
        if k == 0:
            psi = res.psi_z_max
            jump = res.jump_height_m
    ax_z.axhline(2.0, color="tab:red", ls="--", lw=0.8, label="paper: ~2 mm (Ψ_z,max = 28)")
    ax_z.set_ylim(top=2.6)
    ax_z.set_ylabel("CoM height (mm)")
    ax_z.set_title(
        f"Fig. 15 analogue: {name}, 2 Hz, {volts:g} V "
        f"(jump {jump * MM:.2f} mm, Ψ_z,max = {psi:.1f})"
    )
    ax_z.legend(fontsize=7, loc="upper center", ncol=5, framealpha=0.95)
    ax_y.set_ylabel("forward position (mm)")
    ax_y.set_xlabel("time (s)")
    for ax in (ax_z, ax_y):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    filename = f"fig15_{name}_{volts:g}V.png"
    fig.savefig(ctx.figure_path(filename), dpi=130)
    plt.close(fig)
    return Figure(
        filename,
        f"Fig. 15 analogue: {name} height and forward motion at 2 Hz, "
        f"{volts:g} V (nominal and {n - 1} seeded realisations).",
    )
