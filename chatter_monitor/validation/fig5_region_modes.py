"""Fig 5 remade: eigenvalues, frequencies and eigenvectors along the reference region."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # no pyplot: no global state, no display needed

from chatter_monitor.config_paths import reference_parameters_path, reference_region_path
from chatter_monitor.model import (
    MODE_NAMES,
    analyse_sequence,
    load_parameters,
    load_region,
)

COLOURS = {"bounce": "tab:green", "rear_hop": "tab:blue", "driveline": "tab:red"}


def make(out_dir: Path) -> Path:
    """Draw the figure into ``out_dir/fig5_region_modes.png``."""
    p = load_parameters(reference_parameters_path())
    region = load_region(reference_region_path())
    reports = analyse_sequence(region.points, p)
    progress = np.linspace(0.0, 100.0, len(reports))
    fig = Figure(figsize=(13, 7.5))
    axes = fig.subplots(2, 3)
    ax_root, ax_freq, ax_real = axes[0]
    for name in MODE_NAMES:
        lam = np.array([r.modes.by_name(name).eigenvalue for r in reports])
        ax_root.plot(lam.real, lam.imag / (2 * math.pi), "o-", ms=3, color=COLOURS[name],
                     label=name)
        ax_freq.plot(progress, lam.imag / (2 * math.pi), "o-", ms=3, color=COLOURS[name])
        if name == "driveline":  # the others sit far left (-5 and -50 1/s)
            ax_real.plot(progress, lam.real, "o-", ms=3, color=COLOURS[name], label=name)
    ax_root.axvline(0.0, color="k", lw=0.8)
    ax_root.set(xlabel="real part (1/s)", ylabel="frequency (Hz)", title="(a) eigenvalues",
                xlim=(-60, 5))
    ax_root.legend(loc="center left")
    ax_freq.set(xlabel="region progress (%)", ylabel="frequency (Hz)",
                title="frequencies along the region")
    ax_real.axhline(0.0, color="k", lw=0.8)
    ax_real.set(xlabel="region progress (%)", ylabel="real part (1/s)",
                title="driveline real part: crosses zero inside the region", ylim=(-1.5, 1.5))
    ax_real.legend()
    for ax, name, label in zip(axes[1], MODE_NAMES, "bcd", strict=True):
        shares = np.array([[r.modes.by_name(name).magnitudes[d]
                            for d in ("alpha", "theta", "phi")] for r in reports])
        for j, (dof, colour) in enumerate(zip(("alpha", "theta", "phi"),
                                              ("tab:blue", "tab:red", "tab:green"), strict=True)):
            ax.plot(progress, shares[:, j], "o-", ms=3, color=colour,
                    label=f"|{dof}| (mean {shares[:, j].mean():.2f})")
        ax.set(xlabel="region progress (%)", ylabel="eigenvector magnitude (eq (15) units)",
               title=f"({label}) {name} eigenvector", ylim=(-0.05, 1.1))
        ax.legend(fontsize=8)
    start, end = region.points[0], region.points[-1]
    fig.suptitle(
        f"Reference braking region: {start.speed * 3.6:.0f} -> {end.speed * 3.6:.0f} km/h, "
        f"roll {math.degrees(start.roll):.0f} -> {math.degrees(end.roll):.0f} deg "
        "(cf. the paper's Fig 5)")
    fig.tight_layout()
    path = out_dir / "fig5_region_modes.png"
    fig.savefig(path, dpi=110)
    return path
