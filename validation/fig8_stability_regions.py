"""Fig 8 remade: Routh-Hurwitz stability regions in the tyre-gradient plane (lambda_x1, gamma_xx).

At the reference region's critical point (where the driveline is neutrally stable) the exact
normalised model of eq (16) is judged by the Routh array over a grid of lambda_x1 (A4) and
gamma_xx (A9), one nondimensional parameter varied by +-10 % per panel
(``routh_hurwitz.vary``); the dot is the linearisation point, the dashed line the
manoeuvre's path, the dotted box its range (docs/validation.md).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure  # no pyplot: no global state, no display needed
from matplotlib.patches import Rectangle
from scipy.optimize import brentq

from chatter_monitor.config_paths import reference_parameters_path, reference_region_path
from chatter_monitor.model import analyse, load_parameters, load_region
from chatter_monitor.model.normalised import NormalisedModel, normalise
from chatter_monitor.model.routh_hurwitz import (
    VARIABLE_PARAMETERS,
    critical_lambda_x1,
    stability_map,
    vary,
)

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.region import Region

FILE_NAME = "fig8_stability_regions.png"
GRID = 300
LAMBDA_X1_RANGE = (0.0, 0.6)
GAMMA_XX_RANGE = (-0.05, 0.005)
VARIATION = 0.10
STABLE_FILL = "#dcefdc"

LABELS = {
    "I_theta": r"$J_\theta = I_\theta$ (wheel spin inertia)",
    "Phi_c": r"$\Phi_c$ (chain stiffness)",
    "nu_x": r"$\nu_x$ (forward speed / rolling speed)",
    "xi_R": r"$\xi_R$ (loaded / rolling radius)",
    "sigma": r"$\sigma$ (chain geometry)",
    "zeta": r"$\zeta$ (damping ratio)",
}


def _interpolate(a: OperatingPoint, b: OperatingPoint, u: float) -> OperatingPoint:
    """The operating point a fraction ``u`` of the way from ``a`` to ``b`` (field by field)."""
    changes: dict[str, float | None] = {}
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        changes[f.name] = None if va is None or vb is None else (1.0 - u) * va + u * vb
    return a.replace(**changes)


def _max_real_part(op: OperatingPoint, p: MotorcycleParameters) -> float:
    """Largest real part of the linear model's eigenvalues (1/s)."""
    return float(np.max(np.linalg.eigvals(analyse(op, p).linear.A).real))


def critical_point(region: Region, p: MotorcycleParameters) -> tuple[OperatingPoint, float]:
    """Where the region first turns unstable, and how far through it that is (0..1).

    Brent between the last stable and the first unstable region point, on the straight line
    between them; without a crossing, the point closest to neutral.
    """
    points = region.points
    growth = [_max_real_part(op, p) for op in points]
    n = len(points) - 1
    for i in range(n):
        if growth[i] < 0.0 <= growth[i + 1]:
            a, b = points[i], points[i + 1]
            u = brentq(lambda v, a=a, b=b: _max_real_part(_interpolate(a, b, v), p), 0.0, 1.0,
                       xtol=1e-10)
            return _interpolate(a, b, u), (i + u) / max(n, 1)
    i = int(np.argmin(np.abs(growth)))
    return points[i], i / max(n, 1)


def _normalised(op: OperatingPoint, p: MotorcycleParameters) -> NormalisedModel:
    report = analyse(op, p)
    return normalise(report.linear, report.equilibrium, p)


def _boundary(ax: Axes, nm: NormalisedModel, lx: np.ndarray, gx: np.ndarray, colour: str,
              style: str, label: str, fill: bool = False) -> None:
    """Draw the Routh-Hurwitz stability boundary of ``nm`` (and shade its stable side)."""
    stable = stability_map(nm, lx, gx).T.astype(float)  # rows: gamma_xx (y), cols: lambda_x1
    if fill:
        ax.contourf(lx, gx, stable, levels=[0.5, 1.5], colors=[STABLE_FILL])
        ax.add_patch(Rectangle((0.0, 0.0), 0.0, 0.0, fc=STABLE_FILL, label="stable (nominal)"))
    ax.contour(lx, gx, stable, levels=[0.5], colors=[colour], linestyles=[style],
               linewidths=1.6)
    ax.plot([], [], color=colour, ls=style, lw=1.6, label=label)  # legend proxy


def make(out_dir: Path) -> Path:
    """Draw the figure into ``out_dir/fig8_stability_regions.png``."""
    p = load_parameters(reference_parameters_path())
    region = load_region(reference_region_path())
    op, progress = critical_point(region, p)
    nm = _normalised(op, p)
    path_terms = [_normalised(point, p).terms for point in region.points]
    path_l = np.array([t.lambda_x1 for t in path_terms])
    path_g = np.array([t.gamma_xx for t in path_terms])

    lx = np.linspace(*LAMBDA_X1_RANGE, GRID)
    gx = np.linspace(*GAMMA_XX_RANGE, GRID)
    fig = Figure(figsize=(14, 8.6))
    FigureCanvasAgg(fig)
    axes = fig.subplots(2, 3, sharex=True, sharey=True)
    g0 = nm.terms.gamma_xx
    l_nominal = critical_lambda_x1(nm, g0)
    for ax, name, letter in zip(axes.flat, VARIABLE_PARAMETERS, "abcdef", strict=True):
        up, down = vary(nm, name, 1.0 + VARIATION), vary(nm, name, 1.0 - VARIATION)
        ax.axhline(0.0, color="0.5", lw=0.8)
        _boundary(ax, nm, lx, gx, "k", "-", "nominal boundary", fill=True)
        _boundary(ax, up, lx, gx, "tab:blue", "--", f"+{VARIATION:.0%}")
        _boundary(ax, down, lx, gx, "tab:red", ":", f"-{VARIATION:.0%}")
        shift_up = critical_lambda_x1(up, g0) - l_nominal
        shift_down = critical_lambda_x1(down, g0) - l_nominal
        ax.text(0.97, 0.97,
                f"boundary shift at the dot's $\\gamma_{{xx}}$:\n"
                f"+{VARIATION:.0%}: $\\Delta\\lambda_{{x1}}$ = {shift_up:+.4f}\n"
                f"-{VARIATION:.0%}: $\\Delta\\lambda_{{x1}}$ = {shift_down:+.4f}",
                transform=ax.transAxes, ha="right", va="top", fontsize=8.5,
                bbox={"facecolor": "white", "edgecolor": "0.7", "alpha": 0.9})
        ax.plot(path_l, path_g, "--", color="0.35", lw=1.2, marker=".", ms=5,
                label="manoeuvre (11 region points)")
        ax.annotate("start", (path_l[0], path_g[0]), textcoords="offset points",
                    xytext=(4, -12), fontsize=8, color="0.3")
        ax.annotate("end", (path_l[-1], path_g[-1]), textcoords="offset points",
                    xytext=(5, 4), fontsize=8, color="0.3")
        ax.add_patch(_box(path_l, path_g))
        ax.plot(nm.terms.lambda_x1, nm.terms.gamma_xx, "o", color="k", ms=6,
                label="linearisation point")
        ax.text(0.97, 0.42, "unstable", transform=ax.transAxes, ha="right", fontsize=10,
                color="0.3")
        ax.text(0.03, 0.05, "stable", transform=ax.transAxes, ha="left", fontsize=10,
                color="darkgreen")
        ax.set_title(f"({letter}) {LABELS[name]} $\\pm${VARIATION:.0%}", fontsize=11)
        ax.set_xlim(*LAMBDA_X1_RANGE)
        ax.set_ylim(*GAMMA_XX_RANGE)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel(r"$\lambda_{x1}$ (A4): load sensitivity of $F_x$")
    for ax in axes[:, 0]:
        ax.set_ylabel(r"$\gamma_{xx}$ (A9): slip gradient of $F_x$")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=9,
               frameon=False)
    fig.suptitle(
        f"Routh-Hurwitz stability regions of eq (16) at the region's critical point "
        f"({progress:.0%} through: {op.speed * 3.6:.0f} km/h, roll "
        f"{math.degrees(op.roll):.1f} deg, Fz {op.fz:.0f} N) - cf. the paper's Fig 8",
        fontsize=12)
    fig.tight_layout(rect=(0.0, 0.06, 1.0, 1.0))
    out = Path(out_dir) / FILE_NAME
    fig.savefig(out, dpi=110)
    return out


def _box(x: np.ndarray, y: np.ndarray) -> Rectangle:
    """Dotted rectangle around the manoeuvre's range of (lambda_x1, gamma_xx)."""
    return Rectangle((x.min(), y.min()), x.max() - x.min(), y.max() - y.min(), fill=False,
                     ls=":", lw=1.0, ec="0.2", label="range over the region")
