"""The report's figures, PNG, drawn with matplotlib's ``Figure`` (no pyplot, no display).

``modes.png``, ``critical_speed.png``, ``observed_chatter.png`` and ``observed_mode.png``, as
docs/offline_analysis.md
lists them. A long session has more points than the figures have pixels: a line against time
is drawn from each pixel column's first, lowest, highest and last point (:func:`_line`), a
scatter from the points that show (:func:`_scatter`), so that what a figure holds while it is
drawn does not grow with the session, and it looks the same (no peak lost).
"""

from __future__ import annotations

import gc
import math
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure  # no pyplot: no global state, no display needed

from chatter_monitor.bag.heap import return_freed_memory
from chatter_monitor.bag.report import observed_windows, predicted_intervals
from chatter_monitor.health import Level

if TYPE_CHECKING:
    from collections.abc import Sequence
    from pathlib import Path

    from matplotlib.axes import Axes
    from numpy.typing import NDArray

    from chatter_monitor.bag.chatter import ObservedChatter
    from chatter_monitor.bag.pipeline import SessionRun

__all__ = ["FIGURES", "draw_critical_speed", "draw_modes", "draw_observed",
           "draw_observed_mode", "write_figures"]

FIGURES = ("modes.png", "critical_speed.png", "observed_chatter.png", "observed_mode.png")
_Z90 = 1.6449  # the two-sided 90 % interval of a normal estimate: +- this many se
_LEVEL_COLOURS = {Level.WARN: "gold", Level.ERROR: "tab:red", Level.STALE: "0.8"}
_DPI = 100
_COLUMNS = 2000
"""time bins across a figure's width: at least two a pixel (the figures are at most 1100
pixels wide)"""
_CELLS = 1000
"""cells across a scatter's x and y ranges: about a pixel each, or smaller"""
_PIECE = 1 << 14
"""points of a line reduced at once"""


def _line(t: NDArray, y: NDArray, columns: int = _COLUMNS) -> tuple[NDArray, NDArray]:
    """(t, y) to plot for a line y(t): as it would look plotted whole, from fewer points.

    In each of ``columns`` bins of t's range, and each stretch between NaNs (where the
    line breaks), the first, lowest, highest and last point, in order, with a NaN between
    stretches: what a pixel column of the line shows, and the same data limits. Done a
    piece of the line at a time (a bin cut by a piece's end keeps up to twice the points:
    more than it needs, the same look). A line of no more than four points a bin is
    returned as it is.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if y.size <= 4 * columns or not t[-1] > t[0]:
        return t, y
    scale = columns / (t[-1] - t[0])
    parts: list[tuple[NDArray, NDArray]] = []
    for i in range(0, y.size, _PIECE):
        tt, yy = _line_piece(t[i:i + _PIECE], y[i:i + _PIECE], float(t[0]), scale, columns)
        if parts and tt.size and not (np.isfinite(y[i - 1]) and np.isfinite(y[i])):
            parts.append((np.array([np.nan]), np.array([np.nan])))  # the line breaks here
        parts.append((tt, yy))
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _line_piece(t: NDArray, y: NDArray, t0: float, scale: float, columns: int
                ) -> tuple[NDArray, NDArray]:
    """:func:`_line` of a piece: bins ``(t - t0) * scale`` (of the whole line's range)."""
    finite = np.isfinite(y) & np.isfinite(t)
    idx = np.flatnonzero(finite)
    if idx.size == 0:
        return t[:0], y[:0]
    col = np.clip(((t[idx] - t0) * scale).astype(np.int64), 0, columns - 1)
    stretch = np.cumsum(~finite)[idx]  # the same between two NaNs
    new = np.flatnonzero((np.diff(col) != 0) | (np.diff(stretch) != 0)) + 1
    starts = np.concatenate([[0], new])
    ends = np.concatenate([new, [idx.size]]) - 1
    v = y[idx]
    group = np.repeat(np.arange(starts.size), ends - starts + 1)

    def first(hit: NDArray) -> NDArray:  # the first hit of each group (each has one)
        k = np.flatnonzero(hit)
        return k[np.unique(group[k], return_index=True)[1]]

    keep = np.unique(np.concatenate([
        starts, ends, first(v == np.minimum.reduceat(v, starts)[group]),
        first(v == np.maximum.reduceat(v, starts)[group])]))
    pick = idx[keep]
    breaks = np.flatnonzero(np.diff(stretch[keep]) != 0) + 1
    return np.insert(t[pick], breaks, np.nan), np.insert(y[pick], breaks, np.nan)


def _cells(x: NDArray, y: NDArray) -> NDArray:
    """Each point's cell (about a pixel) of the points' x and y ranges."""
    def index(v: NDArray) -> NDArray:
        span = float(v.max() - v.min())
        scale = _CELLS / span if span > 0.0 else 0.0
        return np.clip(((v - v.min()) * scale).astype(np.int64), 0, _CELLS - 1)

    return index(x) * _CELLS + index(y)


def _scatter(x: NDArray, y: NDArray, limit: int = 4 * _COLUMNS) -> NDArray:
    """Indices, in order, of the points of a scatter (finite ones) that show.

    The last drawn in each cell (it covers those under it), and the extreme ones (they set
    the axes' limits); all of them when there are no more than ``limit``.
    """
    if x.size <= limit:
        return np.arange(x.size)
    last = x.size - 1 - np.unique(_cells(x, y)[::-1], return_index=True)[1]
    ends = [np.argmin(x), np.argmax(x), np.argmin(y), np.argmax(y)]
    return np.unique(np.concatenate([last, ends]))


def _path(x: NDArray, y: NDArray, limit: int = 4 * _COLUMNS) -> NDArray:
    """Indices, in order, of the points of a line through (x, y) (finite ones) that show.

    Where consecutive points stay in one cell, the first and the last; and the extreme
    points (the axes' limits); all of them when there are no more than ``limit``.
    """
    if x.size <= limit:
        return np.arange(x.size)
    cell = _cells(x, y)
    moved = np.flatnonzero(np.diff(cell) != 0)
    ends = [0, x.size - 1, np.argmin(x), np.argmax(x), np.argmin(y), np.argmax(y)]
    return np.unique(np.concatenate([moved, moved + 1, ends]))


def _shade_levels(ax: Axes, run: SessionRun) -> None:
    t = run.times_s()
    levels = run.column("level")
    if t.size == 0:
        return
    edges = np.flatnonzero(np.diff(levels)) + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [t.size]])
    half = 0.5 / run.rate_hz
    spans: dict[str, list[tuple[float, float]]] = {}
    for s, e in zip(starts, ends, strict=True):
        colour = _LEVEL_COLOURS.get(Level(int(levels[s])))
        if colour is not None:
            spans.setdefault(colour, []).append((t[s] - half, t[e - 1] + half))
    for colour, of_colour in spans.items():
        _spans(ax, of_colour, colour, alpha=0.15)


def _spans(ax: Axes, spans: Sequence[tuple[float, float]], colour: str, *,
           label: str | None = None, alpha: float | None = None, edge: bool = False,
           ymin: float = 0.0, ymax: float = 1.0) -> None:
    """Bands from x = a to b, ``ymin`` to ``ymax`` of the height, as ``ax.axvspan`` draws.

    One artist for all of them (a long session changes level thousands of times).
    ``edge``: outlined in the colour, as an axvspan given only a colour is.
    """
    if not spans:
        return
    ax.add_collection(PolyCollection(
        [((a, ymin), (a, ymax), (b, ymax), (b, ymin)) for a, b in spans],
        facecolors=colour, edgecolors=colour if edge else "none",
        linewidths=1.0 if edge else 0.0, alpha=alpha, label=label,
        transform=ax.get_xaxis_transform()), autolim=False)
    # the x data limits, as axvspan's patches set them (the y ones are the axes')
    ax.update_datalim([(min(a for a, _ in spans), 0.0), (max(b for _, b in spans), 0.0)],
                      updatey=False)
    ax.autoscale_view(scaley=False)


def _save(fig: Figure, path: Path) -> None:
    """Write the figure, then let go of what it draws now (not at the next collection)."""
    fig.savefig(path, dpi=_DPI)
    fig.clear()


def _title(run: SessionRun) -> str:
    return f"{run.info.name} ({run.info.duration_s:.1f} s)"


def draw_modes(run: SessionRun, path: Path) -> None:
    """modes.png."""
    t = run.times_s()
    fig = Figure(figsize=(11, 10))
    axes = fig.subplots(4, 1, sharex=True)
    colours = {"driveline": "tab:red", "rear_hop": "tab:blue"}
    for name, colour in colours.items():
        axes[0].plot(*_line(t, run.column(f"{name}_frequency_hz")), color=colour, label=name)
        axes[2].plot(*_line(t, run.column(f"{name}_damping_ratio")), color=colour, label=name)
    axes[0].set(ylabel="frequency (Hz)",
                title=f"{_title(run)}: driveline and rear hop modes (cf. the paper's Fig 5); "
                      "shading: WARN yellow, ERROR red, STALE grey")
    axes[0].legend(loc="upper right")
    ax_re = axes[1]
    ax_re.plot(*_line(t, run.column("driveline_real_part")), color=colours["driveline"],
               label="driveline")
    ax_re.axhline(0.0, color="k", lw=0.8)
    ax_re.set_ylabel("driveline real part (1/s)")
    ax_hop = ax_re.twinx()
    ax_hop.plot(*_line(t, run.column("rear_hop_real_part")), color=colours["rear_hop"],
                lw=0.8, label="rear hop (right axis)")
    ax_hop.set_ylabel("rear hop real part (1/s)", color=colours["rear_hop"])
    ax_re.legend(loc="upper left")
    ax_hop.legend(loc="lower right")
    axes[2].axhline(0.0, color="k", lw=0.8)
    axes[2].set_ylabel("damping ratio (symlog)")
    axes[2].set_yscale("symlog", linthresh=0.01)
    axes[2].legend(loc="upper right")
    ax_v = axes[3]
    ax_v.plot(*_line(t, 3.6 * run.column("speed")), "k", label="speed (km/h)")
    ax_v.plot(*_line(t, 3.6 * run.column("critical_speed")), "k--",
              label="critical speed (km/h)")
    ax_v.set(ylabel="km/h", xlabel="time since the bag's start (s)")
    ax_roll = ax_v.twinx()
    ax_roll.plot(*_line(t, np.degrees(run.column("roll"))), color="tab:green",
                 label="roll (deg)")
    ax_roll.plot(*_line(t, -run.column("fz") / 10.0), color="tab:purple", lw=0.8,
                 label="rear load -Fz (daN)")
    ax_roll.set_ylabel("roll (deg), rear load (daN)")
    ax_v.legend(loc="upper left")
    ax_roll.legend(loc="upper right")
    for ax in axes:
        _shade_levels(ax, run)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)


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
        x, y, when = roll[ok], crit[ok], run.times_s()[ok]
        show = _scatter(x, y)
        sc = ax.scatter(x[show], y[show], c=when[show], s=6, cmap="viridis",
                        vmin=float(when.min()), vmax=float(when.max()),  # all the times
                        label="critical speed V_k")
        fig.colorbar(sc, ax=ax, label="time (s)")
    have = np.isfinite(roll) & np.isfinite(speed)
    x, y = roll[have], speed[have]
    show = _path(x, y)
    ax.plot(x[show], y[show], "k-", lw=1.0, label="the bike's speed")
    bad = have & (levels == int(Level.ERROR))
    if np.any(bad):
        x, y = roll[bad], speed[bad]
        show = _scatter(x, y)
        ax.plot(x[show], y[show], "o", color="tab:red", ms=3,
                label="ridden where predicted unstable")
    ax.set(xlabel="roll angle (deg)", ylabel="speed (km/h)",
           title=f"{_title(run)}: critical speed against roll (cf. the paper's Fig 11);\n"
                 "the driveline is unstable above V_k")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    _save(fig, path)


def draw_observed(run: SessionRun, observed: ObservedChatter, path: Path) -> None:
    """observed_chatter.png."""
    names = list(observed.signals)
    fig = Figure(figsize=(11, 2.6 * max(1, len(names)) + 0.8))
    axes = np.atleast_1d(fig.subplots(max(1, len(names)), 1, sharex=True))
    unstable = predicted_intervals(run)
    lo, hi = observed.settings.band_hz
    for ax, name in zip(axes, names, strict=False):
        sc = observed.signals[name]
        _spans(ax, unstable, "tab:red", alpha=0.15, label="predicted unstable (ERROR)")
        _spans(ax, observed.verdict_intervals, "tab:purple", alpha=0.12,
               label="chatter observed (the observed mode's growth)")
        amplitude = np.where(sc.amplitude > 0.0, sc.amplitude, np.nan)  # a log axis
        ax.plot(*_line(sc.t_s, amplitude), color="k", lw=0.8, label=f"{name} band amplitude")
        if math.isfinite(sc.threshold):
            ax.axhline(sc.threshold, color="tab:orange", ls="--", lw=1,
                       label=f"threshold {sc.threshold:g} {sc.unit}")
        ax.axhline(sc.quiet_level, color="0.5", ls=":", lw=1,
                   label="the session's quietest 2 s (median)")
        _spans(ax, sc.intervals, "tab:blue", edge=True, ymax=0.06,
               label="above the threshold, growing")
        _spans(ax, sc.transients, "0.6", edge=True, ymax=0.06,
               label="above it, rang down or not growing")
        ax.set_yscale("log")
        ax.set_ylabel(f"{name}\namplitude ({sc.unit})")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    onset = observed.onset_s
    head = (f"observed onset {onset:.2f} s" if onset is not None else "no chatter observed")
    pred = f"predicted onset {unstable[0][0]:.2f} s" if unstable else "no instability predicted"
    axes[0].set_title(f"{_title(run)}: observed {lo:g}-{hi:g} Hz band amplitude; {pred}, "
                      f"{head}")
    axes[-1].set_xlabel("time since the bag's start (s)")
    fig.tight_layout()
    _save(fig, path)


def draw_observed_mode(run: SessionRun, path: Path) -> None:
    """observed_mode.png: the driveline mode as observed against the model's prediction.

    Each usable window's figure at the window's centre (a window of T s stands for the
    mode T/2 before its end) with its 90 % interval; the model's at every cycle.
    """
    t = run.times_s()
    w = observed_windows(run)
    k = w.cycle[w.usable]
    centre = w.end_s[w.usable] - 0.5 * run.settings.config.observed_mode.window_s
    fig = Figure(figsize=(11, 8.5))
    axes = fig.subplots(3, 1, sharex=True)
    rows = (("frequency_hz", "frequency (Hz)"), ("damping_ratio", "damping ratio"),
            ("real_part", "real part (1/s)"))
    for ax, (name, label) in zip(axes, rows, strict=True):
        _shade_levels(ax, run)
        ax.plot(*_line(t, run.column(f"driveline_{name}")), color="tab:red", lw=1.2,
                label="model (predicted)")
        obs = run.column(f"observed_{name}")[k]
        se = run.column(f"observed_{name}_se")[k]
        ok = np.isfinite(obs) & np.isfinite(se)
        if np.any(ok):
            ax.fill_between(centre[ok], obs[ok] - _Z90 * se[ok], obs[ok] + _Z90 * se[ok],
                            color="tab:blue", alpha=0.25, lw=0, label="observed, 90 % interval")
            ax.plot(centre[ok], obs[ok], color="tab:blue", lw=1.0, label="observed")
        if name != "frequency_hz":
            ax.axhline(0.0, color="k", lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    usable = int(k.size)
    axes[0].set_title(f"{_title(run)}: driveline mode observed ({usable} of {w.cycle.size} "
                      "windows usable) and predicted; shading: the level")
    axes[-1].set_xlabel("time since the bag's start (s); an observed window at its centre")
    fig.tight_layout()
    _save(fig, path)


def write_figures(run: SessionRun, observed: ObservedChatter, out_dir: Path) -> list[Path]:
    """Draw all four into ``out_dir``; returns their paths."""
    paths = [out_dir / name for name in FIGURES]
    for draw in (lambda: draw_modes(run, paths[0]), lambda: draw_critical_speed(run, paths[1]),
                 lambda: draw_observed(run, observed, paths[2]),
                 lambda: draw_observed_mode(run, paths[3])):
        draw()
        # a figure and its canvas (the pixels, the renderer) refer to each other: only the
        # collector frees them, and the heap keeps their pages until it is trimmed
        gc.collect()
        return_freed_memory()
    return paths
