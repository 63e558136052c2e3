"""The report's figures, PNG, drawn with matplotlib's ``Figure`` (no pyplot, no display).

- ``modes.png``: the driveline and rear hop modes along the session (cf. the paper's Fig 5):
  frequencies, real parts and damping ratios, over the operating point, with the level
  shaded behind;
- ``critical_speed.png``: the critical speed against roll (cf. Fig 11), with the speed the
  bike rode at;
- ``observed_chatter.png``: the observed 17-22 Hz band power of each signal (dB re its quiet
  level) with the predicted unstable intervals shaded and the observed ones marked.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure  # no pyplot: no global state, no display needed

from chatter_monitor.bag.report import predicted_intervals
from chatter_monitor.health import Level

if TYPE_CHECKING:
    from pathlib import Path

    from matplotlib.axes import Axes

    from chatter_monitor.bag.chatter import ObservedChatter
    from chatter_monitor.bag.pipeline import SessionRun

__all__ = ["FIGURES", "draw_critical_speed", "draw_modes", "draw_observed", "write_figures"]

FIGURES = ("modes.png", "critical_speed.png", "observed_chatter.png")
_LEVEL_COLOURS = {Level.WARN: "gold", Level.ERROR: "tab:red", Level.STALE: "0.8"}
_DPI = 100


def _shade_levels(ax: Axes, run: SessionRun) -> None:
    t = run.times_s()
    levels = run.column("level")
    if t.size == 0:
        return
    edges = np.flatnonzero(np.diff(levels)) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [t.size]])
    half = 0.5 / run.rate_hz
    for s, e in zip(starts, ends, strict=True):
        colour = _LEVEL_COLOURS.get(Level(int(levels[s])))
        if colour is not None:
            ax.axvspan(t[s] - half, t[e - 1] + half, color=colour, alpha=0.15, lw=0)


def _title(run: SessionRun) -> str:
    return f"{run.info.name} ({run.info.duration_s:.1f} s)"


def draw_modes(run: SessionRun, path: Path) -> None:
    """modes.png."""
    t = run.times_s()
    fig = Figure(figsize=(11, 10))
    axes = fig.subplots(4, 1, sharex=True)
    colours = {"driveline": "tab:red", "rear_hop": "tab:blue"}
    for name, colour in colours.items():
        axes[0].plot(t, run.column(f"{name}_frequency_hz"), color=colour, label=name)
        axes[2].plot(t, run.column(f"{name}_damping_ratio"), color=colour, label=name)
    axes[0].set(ylabel="frequency (Hz)",
                title=f"{_title(run)}: driveline and rear hop modes (cf. the paper's Fig 5); "
                      "shading: WARN yellow, ERROR red, STALE grey")
    axes[0].legend(loc="upper right")
    ax_re = axes[1]
    ax_re.plot(t, run.column("driveline_real_part"), color=colours["driveline"],
               label="driveline")
    ax_re.axhline(0.0, color="k", lw=0.8)
    ax_re.set_ylabel("driveline real part (1/s)")
    ax_hop = ax_re.twinx()
    ax_hop.plot(t, run.column("rear_hop_real_part"), color=colours["rear_hop"], lw=0.8,
                label="rear hop (right axis)")
    ax_hop.set_ylabel("rear hop real part (1/s)", color=colours["rear_hop"])
    ax_re.legend(loc="upper left")
    ax_hop.legend(loc="lower right")
    axes[2].axhline(0.0, color="k", lw=0.8)
    axes[2].set_ylabel("damping ratio (symlog)")
    axes[2].set_yscale("symlog", linthresh=0.01)
    axes[2].legend(loc="upper right")
    ax_v = axes[3]
    ax_v.plot(t, 3.6 * run.column("speed"), "k", label="speed (km/h)")
    crit = 3.6 * run.column("critical_speed")
    ax_v.plot(t, crit, "k--", label="critical speed (km/h)")
    ax_v.set(ylabel="km/h", xlabel="time since the bag's start (s)")
    ax_roll = ax_v.twinx()
    ax_roll.plot(t, np.degrees(run.column("roll")), color="tab:green", label="roll (deg)")
    ax_roll.plot(t, -run.column("fz") / 10.0, color="tab:purple", lw=0.8,
                 label="rear load -Fz (daN)")
    ax_roll.set_ylabel("roll (deg), rear load (daN)")
    ax_v.legend(loc="upper left")
    ax_roll.legend(loc="upper right")
    for ax in axes:
        _shade_levels(ax, run)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)


def draw_critical_speed(run: SessionRun, path: Path) -> None:
    """critical_speed.png."""
    roll = np.degrees(run.column("roll"))
    crit = 3.6 * run.column("critical_speed")
    speed = 3.6 * run.column("speed")
    levels = run.column("level")
    fig = Figure(figsize=(8, 5.5))
    ax = fig.subplots()
    ok = np.isfinite(roll) & np.isfinite(crit)
    if np.any(ok):
        sc = ax.scatter(roll[ok], crit[ok], c=run.times_s()[ok], s=6, cmap="viridis",
                        label="critical speed V_k")
        fig.colorbar(sc, ax=ax, label="time (s)")
    have = np.isfinite(roll) & np.isfinite(speed)
    ax.plot(roll[have], speed[have], "k-", lw=1.0, label="the bike's speed")
    bad = have & (levels == int(Level.ERROR))
    if np.any(bad):
        ax.plot(roll[bad], speed[bad], "o", color="tab:red", ms=3,
                label="ridden where predicted unstable")
    ax.set(xlabel="roll angle (deg)", ylabel="speed (km/h)",
           title=f"{_title(run)}: critical speed against roll (cf. the paper's Fig 11);\n"
                 "the driveline is unstable above V_k")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)


def draw_observed(run: SessionRun, observed: ObservedChatter, path: Path) -> None:
    """observed_chatter.png."""
    names = list(observed.signals)
    fig = Figure(figsize=(11, 2.6 * max(1, len(names)) + 0.8))
    axes = np.atleast_1d(fig.subplots(max(1, len(names)), 1, sharex=True))
    unstable = predicted_intervals(run)
    lo, hi = observed.settings.band_hz
    for ax, name in zip(axes, names, strict=False):
        sc = observed.signals[name]
        for k, (a, b) in enumerate(unstable):
            ax.axvspan(a, b, color="tab:red", alpha=0.15, lw=0,
                       label="predicted unstable (ERROR)" if k == 0 else None)
        ax.plot(sc.t_s, sc.power_db(), color="k", lw=0.8, label=f"{name} band power")
        thr = 20.0 * math.log10(max(sc.threshold, 1e-300) / max(sc.quiet_level, 1e-300))
        ax.axhline(thr, color="tab:orange", ls="--", lw=1, label="onset threshold")
        for k, (a, b) in enumerate(sc.intervals):
            ax.axvspan(a, b, ymin=0.0, ymax=0.06, color="tab:blue",
                       label="observed chatter" if k == 0 else None)
        for k, (a, b) in enumerate(sc.transients):
            ax.axvspan(a, b, ymin=0.0, ymax=0.06, color="0.6",
                       label="transient (died out)" if k == 0 else None)
        ax.set_ylabel(f"{name}\ndB re quiet\n({sc.quiet_level:.3g} {sc.unit})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    onset = observed.onset_s
    head = (f"observed onset {onset:.2f} s" if onset is not None else "no chatter observed")
    pred = f"predicted onset {unstable[0][0]:.2f} s" if unstable else "no instability predicted"
    axes[0].set_title(f"{_title(run)}: observed {lo:g}-{hi:g} Hz band power; {pred}, {head}")
    axes[-1].set_xlabel("time since the bag's start (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)


def write_figures(run: SessionRun, observed: ObservedChatter, out_dir: Path) -> list[Path]:
    """Draw all three into ``out_dir``; returns their paths."""
    paths = [out_dir / name for name in FIGURES]
    draw_modes(run, paths[0])
    draw_critical_speed(run, paths[1])
    draw_observed(run, observed, paths[2])
    return paths
