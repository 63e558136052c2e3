"""The online path: one operating point, and the node's whole cycle (docs/performance.md).

Floor: one ``numpy.linalg.eigvals`` of a 6x6 state matrix, timed *steady* (tight loops in
alternating rounds) and *interleaved* (one eigvals call, then one step of the path); each
headline ratio is the stricter of the two. The point is :meth:`PointModel.analyse` warm from
the previous cycle; the cycle is :meth:`OnlineAnalyzer.cycle`, amortised over blocks of
``risk_every`` cycles, through the reference region at 100 Hz and on the straight before it
(stable at every speed: every cycle searches the whole speed range).
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from bench.common import (
    Row,
    Settings,
    interleaved,
    median,
    on_the_straight,
    percentile,
    reference_inputs,
    trajectory,
)

if TYPE_CHECKING:
    from collections.abc import Callable

__all__ = ["KEYS", "ROWS", "TITLE", "run"]

TITLE = "online path: one operating point, and the node's cycle"
KEYS = ("online_ratio", "online_full_ratio")
ROWS = (
    Row("floor_eigvals_6x6_us", "floor: bare eigvals of one 6x6 (steady)", "us"),
    Row("floor_eigvals_6x6_interleaved_us", "floor: bare eigvals of one 6x6 (interleaved)",
        "us"),
    Row("online_point_us", "one operating point (steady)", "us"),
    Row("online_point_interleaved_us", "one operating point (interleaved)", "us"),
    Row("online_ratio", "one point / eigvals floor (stricter of the two)", "x", "<= 5"),
    Row("online_ratio_steady", "  steady", "x"),
    Row("online_ratio_interleaved", "  interleaved", "x"),
    Row("online_cycle_median_us", "node cycle (point + critical speed + risk), median", "us"),
    Row("online_cycle_amortised_us", "node cycle, amortised with the risk refresh", "us"),
    Row("online_cycle_p99_us", "node cycle, p99 (risk refresh or full search)", "us"),
    Row("online_full_ratio", "node cycle amortised / eigvals floor (stricter)", "x", "<= 25"),
    Row("online_share_at_100hz_percent", "share of the 10 ms period at rate_hz 100 (worse)",
        "%", "< 5"),
    Row("online_share_region_percent", "  braking region", "%"),
    Row("online_share_straight_percent", "  straight (stable throughout: full search)", "%"),
    Row("online_cycle_straight_amortised_us", "node cycle on the straight, amortised", "us"),
    Row("online_full_ratio_straight", "  / eigvals floor (stricter)", "x"),
    Row("online_critical_evaluations", "real-part evaluations per warm critical speed", ""),
)


def run(settings: Settings | None = None) -> dict[str, Any]:
    """Measure the online figures (see the module docstring)."""
    from chatter_monitor.estimator import Estimate
    from chatter_monitor.model.point_analysis import PointModel
    from chatter_monitor.node_config import config_from_values
    from chatter_monitor.online import OnlineAnalyzer

    settings = settings or Settings()
    input_sd = config_from_values({}).input_sd  # the node's defaults
    p, region = reference_inputs()
    traj = trajectory(region, settings.rate_hz)
    estimates = [Estimate(op=op, ages={}, quasistatic=True, fastest="roll",
                          relative_change=0.0) for op in traj]
    model = PointModel(p)
    a = np.ascontiguousarray(model.analyse(traj[len(traj) // 2]).state_matrix())
    eigvals = np.linalg.eigvals
    out: dict[str, Any] = {}

    # one point, steady: tight loops of the floor and of the path, alternating by rounds
    state: dict[str, Any] = {"prev": model.analyse(traj[-1])}

    def path_pass() -> None:
        prev = state["prev"]
        for op in traj:
            prev = model.analyse(op, prev)
        state["prev"] = prev

    def floor_pass() -> None:
        for _ in traj:
            eigvals(a)

    path_pass()
    rounds = settings.scale(25, 2)
    tight = interleaved({"floor": floor_pass, "path": path_pass}, rounds)
    floor = median(tight["floor"]) / len(traj)
    point = median(tight["path"]) / len(traj)

    # one point, interleaved call by call
    def step(op: Any) -> None:
        state["prev"] = model.analyse(op, state["prev"])

    per_point, _, per_floor = _time_cycles(step, traj, 1, settings.scale(10, 1), a)
    floor_i, point_i = median(per_floor), median(per_point)
    out.update(
        floor_eigvals_6x6_us=floor * 1e6, floor_eigvals_6x6_interleaved_us=floor_i * 1e6,
        online_point_us=point * 1e6, online_point_interleaved_us=point_i * 1e6,
        online_ratio_steady=point / floor, online_ratio_interleaved=point_i / floor_i,
    )
    out["online_ratio"] = max(out["online_ratio_steady"], out["online_ratio_interleaved"])

    # the node's cycle, interleaved with the floor, in blocks of risk_every cycles
    analyzer = OnlineAnalyzer(p, input_sd=input_sd)
    cycles, blocks, floors = _time_cycles(analyzer.cycle, estimates, analyzer.risk_every,
                                          settings.scale(8, 1), a)
    amortised = median(blocks)
    # and on the straight before the braking (upright, the rear loaded: the bundled
    # sessions' first 2 s): stable at every speed, no root to warm-start from, so every
    # cycle searches the whole speed range
    straight = [dataclasses.replace(e, op=on_the_straight(e.op)) for e in estimates]
    analyzer = OnlineAnalyzer(p, input_sd=input_sd)
    _, blocks_s, floors_s = _time_cycles(analyzer.cycle, straight, analyzer.risk_every,
                                         settings.scale(8, 1), a)
    amortised_s = median(blocks_s)
    out.update(
        online_cycle_median_us=median(cycles) * 1e6, online_cycle_amortised_us=amortised * 1e6,
        online_cycle_p99_us=percentile(cycles, 99) * 1e6,
        online_full_ratio_steady=amortised / floor,
        online_full_ratio_interleaved=amortised / median(floors),
        online_share_region_percent=100.0 * amortised * settings.rate_hz,
        online_cycle_straight_amortised_us=amortised_s * 1e6,
        online_full_ratio_straight=max(amortised_s / floor, amortised_s / median(floors_s)),
        online_share_straight_percent=100.0 * amortised_s * settings.rate_hz,
        online_critical_evaluations=_critical_evaluations(p, estimates),
    )
    out["online_full_ratio"] = max(out["online_full_ratio_steady"],
                                   out["online_full_ratio_interleaved"])
    out["online_share_at_100hz_percent"] = max(out["online_share_region_percent"],
                                               out["online_share_straight_percent"])
    return out


def _time_cycles(cycle: Callable[[Any], object], estimates: list[Any], block: int,
                 passes: int, a: np.ndarray) -> tuple[list[float], list[float], list[float]]:
    """Per-cycle times, per-block mean cycle times, and the floor timed between cycles."""
    clock = time.perf_counter
    eigvals = np.linalg.eigvals
    for e in estimates[:block]:  # warm starts in place, as a running node has them
        cycle(e)
    cycles: list[float] = []
    blocks: list[float] = []
    floors: list[float] = []
    for _ in range(passes):
        for i in range(0, len(estimates) - block + 1, block):
            total = 0.0
            for e in estimates[i:i + block]:
                t0 = clock()
                eigvals(a)
                t1 = clock()
                cycle(e)
                t2 = clock()
                floors.append(t1 - t0)
                cycles.append(t2 - t1)
                total += t2 - t1
            blocks.append(total / block)
    return cycles, blocks, floors


def _critical_evaluations(p: Any, estimates: list[Any]) -> float:
    """Mean real-part evaluations of the node's warm critical speed along the trajectory."""
    from chatter_monitor.model.point_analysis import AnalysedPoint
    from chatter_monitor.online import OnlineAnalyzer

    count = [0]
    original = AnalysedPoint.real_part_at
    original_grid = AnalysedPoint._real_parts

    def counting(self: AnalysedPoint, speed: float) -> float:
        count[0] += 1
        return original(self, speed)

    def counting_grid(self: AnalysedPoint, speeds: Any, *args: Any) -> Any:
        count[0] += int(np.size(speeds))  # the full search's grid: one per speed
        return original_grid(self, speeds, *args)

    analyzer = OnlineAnalyzer(p)
    counts = []
    AnalysedPoint.real_part_at = counting  # type: ignore[method-assign]
    AnalysedPoint._real_parts = counting_grid  # type: ignore[method-assign]
    try:
        for k, e in enumerate(estimates):
            count[0] = 0
            analyzer.cycle(e)
            if k:  # the first cycle has nothing to warm-start from
                counts.append(count[0])
    finally:
        AnalysedPoint.real_part_at = original  # type: ignore[method-assign]
        AnalysedPoint._real_parts = original_grid  # type: ignore[method-assign]
    return float(np.mean(counts)) if counts else math.nan
