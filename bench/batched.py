"""The array path: many operating points at once, against one batched ``eigvals``.

The figure is throughput relative to eigvals on the same points' ``(n, 6, 6)`` stack; the
batched critical-speed search against eigvals on as many matrices as it analysed. The
points are the reference region's, spread by up to +-30 % in speed, roll and forces.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from bench.common import Row, Settings, interleaved, median, reference_inputs

if TYPE_CHECKING:
    from chatter_monitor.model.operating_point import OperatingPoints

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "offline path: many operating points at once"
KEYS = ("batched_ratio_to_eigvals",)
ROWS = (
    Row("batched_points", "operating points per batch", ""),
    Row("floor_eigvals_batched_per_s", "floor: batched eigvals, 6x6 matrices per second",
        "1/s"),
    Row("batched_points_per_s", "offline analysis, operating points per second", "1/s"),
    Row("batched_ratio_to_eigvals", "offline throughput / batched eigvals throughput", "",
        ">= 0.7"),
    Row("batched_critical_points_per_s", "batched critical speed, points per second", "1/s"),
    Row("batched_critical_matrices_per_point", "  state matrices per point", ""),
    Row("batched_critical_ratio_to_eigvals", "  throughput / eigvals on as many matrices", ""),
    Row("batched_max_rel_diff_online", "max relative difference to the online path", "",
        "<= 1e-9"),
    Row("batched_speedup_vs_online_loop", "speed-up over the online path point by point", "x"),
)


def sample(n: int, seed: int = 1) -> OperatingPoints:
    """``n`` operating points around the reference region (+-30 % speed, roll, forces)."""
    from chatter_monitor.model.operating_point import OperatingPoints

    _, region = reference_inputs()
    ops = OperatingPoints.from_points(region)
    rng = np.random.default_rng(seed)
    base = rng.integers(len(region), size=n)

    def spread(a: np.ndarray, lo: float = 0.7, hi: float = 1.3) -> np.ndarray:
        return a[base] * rng.uniform(lo, hi, size=n)

    return OperatingPoints.from_arrays(
        speed=spread(ops.speed), roll=spread(ops.roll), fx=spread(ops.fx),
        fy=spread(ops.fy), fz=spread(ops.fz, 0.9, 1.3),
        swingarm_angle=ops.swingarm_angle[base], brake_moment=0.0)


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Measure the offline figures (see the module docstring)."""
    from chatter_monitor.model.analysis import analyse_points, kinematic_at
    from chatter_monitor.model.critical_speed import critical_speeds
    from chatter_monitor.model.equilibrium import solve_equilibria
    from chatter_monitor.model.linearisation import constants, state_matrices
    from chatter_monitor.model.point_analysis import PointModel

    settings = settings or Settings()
    p, _ = reference_inputs()
    n = settings.scale(20000, 400)
    ops = sample(n)
    c = constants(p)
    # the floor's input: the same points' state matrices (the batch's own internals build
    # them), as one C-contiguous stack
    eqs, _, _ = solve_equilibria(ops, p, c)
    kin = kinematic_at(c, eqs, eqs.ops.speed)
    stack = np.ascontiguousarray(state_matrices(c, eqs.s, kin, (len(eqs.rows),))[0])
    result = analyse_points(ops, p)
    if not result.ok.all():
        raise RuntimeError(f"the bench's operating points do not all solve: {result.reasons}")
    rounds = settings.scale(9, 1)
    t = interleaved({"floor": lambda: np.linalg.eigvals(stack),
                     "batch": lambda: analyse_points(ops, p)}, rounds)
    floor, batch = median(t["floor"]), median(t["batch"])
    out: dict[str, Any] = {
        "batched_points": n,
        "floor_eigvals_batched_per_s": n / floor,
        "batched_points_per_s": n / batch,
        "batched_ratio_to_eigvals": floor / batch,
    }

    # the batched critical-speed search
    m = settings.scale(1000, 40)
    few = ops.take(np.arange(m))
    crit = critical_speeds(few, p)
    many = np.ascontiguousarray(np.resize(stack, (crit.matrices, 6, 6)))
    tc = interleaved({"floor": lambda: np.linalg.eigvals(many),
                      "search": lambda: critical_speeds(few, p)},
                     settings.scale(5, 1))
    out.update(
        batched_critical_points_per_s=m / median(tc["search"]),
        batched_critical_matrices_per_point=crit.matrices / m,
        batched_critical_ratio_to_eigvals=median(tc["floor"]) / median(tc["search"]),
    )

    # the same numbers as the online path, and what the batch saves over it
    model = PointModel(p)
    k = settings.scale(200, 20)
    worst = 0.0
    t0 = time.perf_counter()
    for i in range(k):
        point = model.analyse(ops.point(i))
        for j in range(3):
            lam = point.modes[j][0]
            worst = max(worst, abs(result.mode_eigenvalues[i, j] - lam) / abs(lam),
                        abs(result.mode_eigenvalues[i, j].real - lam.real) / abs(lam.real))
    loop = (time.perf_counter() - t0) / k
    out["batched_max_rel_diff_online"] = worst
    out["batched_speedup_vs_online_loop"] = loop / (batch / n)
    return out
