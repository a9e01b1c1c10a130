"""The fit report: a Markdown table of every term and a frequency sweep against the data."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from milligym.calibration.dataset import Dataset
from milligym.calibration.fit import FitResult
from milligym.calibration.objective import evaluate_points
from milligym.physics.robot import Robot


def write_report(
    result: FitResult,
    family: Callable[..., Robot],
    dataset: Dataset,
    out_dir: Path,
    sweep_voltages: Sequence[float] = (160.0, 100.0),
) -> Path:
    """Markdown fit report with a frequency sweep plot against the data."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir.mkdir(parents=True, exist_ok=True)
    robot = family(**result.parameters)
    freqs = np.geomspace(1.0, 500.0, 28)
    fig, axes = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True)
    for volts in sweep_voltages:
        pts = [(float(f), float(volts)) for f in freqs]
        table = evaluate_points([robot], pts, result.seeds[:4], window_s=0.6)
        axes[0].errorbar(
            freqs,
            table["speed_mps"][0] * 1e3,
            yerr=table["speed_mps_sd"][0] * 1e3,
            label=f"model {volts:g} V",
            capsize=2,
            lw=1,
        )
        axes[1].plot(freqs, table["jump_m"][0] * 1e3, label=f"model {volts:g} V", lw=1)
    for m in dataset.measurements:
        ax = {"speed_mps": axes[0], "jump_m": axes[1]}.get(m.quantity)
        if ax is None:
            continue
        marker = {"target": "o", "upper": "v", "lower": "^"}[m.kind]
        ax.errorbar(
            [m.frequency_hz],
            [m.value * 1e3],
            yerr=[m.sd * 1e3] if m.sd else None,
            fmt=marker,
            color="k",
            ms=6,
            capsize=3,
        )
    axes[0].set_ylabel("mean speed (mm/s)")
    axes[1].set_ylabel("jump height (mm)")
    axes[1].set_xlabel("frequency (Hz)")
    axes[1].set_xscale("log")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_title(f"{result.family} fitted to {result.dataset} (black: data / bounds)")
    fig.tight_layout()
    fig_path = out_dir / f"fit_{result.family}.png"
    fig.savefig(fig_path, dpi=110)
    plt.close(fig)
    lines = [
        f"# Fit report: {result.family} on {result.dataset}",
        "",
        f"Objective J = {result.objective:.4g} after {result.evaluations} candidate robots "
        f"({result.seconds:.0f} s); seeds {result.seeds}.",
        "",
        "| parameter | value |",
        "|---|---|",
    ]
    lines += [f"| {k} | {v:.6g} |" for k, v in result.parameters.items()]
    lines += [
        "",
        "| quantity | kind | data | model (mean +/- sd) | term |",
        "|---|---|---|---|---|",
    ]
    for row in result.breakdown:
        lines.append(
            f"| {row['what']} | {row['kind']} | {row['value']:.4g} | {row['pred']:.4g} "
            f"+/- {row['pred_sd']:.2g} | {row['term']:.3g} |"
        )
    lines += ["", f"![sweep]({fig_path.name})", ""]
    path = out_dir / f"fit_{result.family}.md"
    path.write_text("\n".join(lines))
    return path
