"""The online path: one operating point, and the node's whole cycle (docs/performance.md).

Floor: one ``numpy.linalg.eigvals`` of a 6x6 state matrix, timed *steady* (tight loops in
alternating rounds) and *interleaved* (one eigvals call, then one step of the path); each
headline ratio is the stricter of the two. The point is :meth:`PointModel.analyse` warm from
the previous cycle; the cycle is :meth:`OnlineAnalyzer.cycle`, amortised over blocks of
``risk_every`` cycles, through the reference region at 100 Hz and on the straight before it
(stable at every speed: every cycle searches the whole speed range). The observed mode's
estimator (:class:`~chatter_monitor.observed_mode.DrivelineModeEstimator`) is timed on its
own, on a driveline ringing in sensor noise at the bundled sessions' rates: one refit of a
full window, and its share of a cycle (feeding a message at a time, as the node does, and a
refit every ``update_hz``); the node cycle's share of the period counts both.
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
    Row("online_mode_fit_us", "mode estimator: one refit of a full window, median", "us"),
    Row("online_mode_fit_p99_us", "mode estimator: one refit, p99", "us"),
    Row("online_mode_cycle_us", "mode estimator per node cycle (feeding + refits), amortised",
        "us"),
    Row("online_mode_cycle_ratio", "  / eigvals floor (steady)", "x"),
    Row("online_share_at_100hz_percent",
        "share of the 10 ms period at rate_hz 100, with the mode estimator (worse)", "%", "< 5"),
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
    out.update(_mode_estimator(settings))
    out["online_mode_cycle_ratio"] = out["online_mode_cycle_us"] * 1e-6 / floor
    mode_share = 100.0 * out["online_mode_cycle_us"] * 1e-6 * settings.rate_hz
    out["online_share_at_100hz_percent"] = mode_share + max(
        out["online_share_region_percent"], out["online_share_straight_percent"])
    return out


_MODE_RATE_HZ = 500.0
"""the bundled sessions' suspension and tyre-force rate: a sample per channel per message"""


def _ringing(n: int, rate_hz: float, seed: int = 7) -> np.ndarray:
    """(n, 3) samples of wheel speed, swingarm angle and Fz: a ringing driveline plus noise.

    An 18.7 Hz mode with 1 % damping driven by white noise, and each sensor's noise
    (bags/README.md).
    """
    rng = np.random.default_rng(seed)
    dt = 1.0 / rate_hz
    w = 2.0 * math.pi * 18.7
    r = math.exp(-0.01 * w * dt)
    a1, a2 = 2.0 * r * math.cos(w * dt * math.sqrt(1.0 - 1e-4)), -r * r
    drive = rng.standard_normal(n)
    x = np.zeros(n)
    for k in range(2, n):
        x[k] = a1 * x[k - 1] + a2 * x[k - 2] + drive[k]
    x *= 0.1 / x.std()  # ~0.1 rad/s of wheel-speed ringing
    gains, offsets, noise = (1.0, 2e-3, 150.0), (150.0, 0.05, -1500.0), (0.02, 2e-5, 2.0)
    return np.column_stack([off + g * x + sd * rng.standard_normal(n)
                            for g, off, sd in zip(gains, offsets, noise, strict=True)])


def _mode_estimator(settings: Settings) -> dict[str, float]:
    """The mode estimator's refit and per-cycle cost (node defaults, see the module doc)."""
    from chatter_monitor.node_config import config_from_values
    from chatter_monitor.observed_mode import DrivelineModeEstimator

    mode_settings = config_from_values({}).observed_mode
    channels = mode_settings.channels
    per_cycle = round(_MODE_RATE_HZ / settings.rate_hz)  # messages of each input per cycle
    seconds = mode_settings.window_s + settings.scale(20, 4)
    n = round(seconds * _MODE_RATE_HZ)
    data = _ringing(n, _MODE_RATE_HZ)
    stamps = np.arange(n, dtype=np.int64) * round(1e9 / _MODE_RATE_HZ) + 1_700_000_000 * 10**9
    clock = time.perf_counter
    fits: list[float] = []
    cycles: list[float] = []
    est = DrivelineModeEstimator(mode_settings)
    period_ns = round(1e9 / settings.rate_hz)
    one = np.empty(1, dtype=np.int64), np.empty(1)
    fill = round(mode_settings.window_s * _MODE_RATE_HZ)
    for j, c in enumerate(channels):  # a full window first, as a block
        est.add_run(c, stamps[:fill], data[:fill, j])
    last = None
    for k in range(fill, n - per_cycle + 1, per_cycle):
        t0 = clock()
        for i in range(k, k + per_cycle):  # a message at a time, as the node takes them
            for j, c in enumerate(channels):
                one[0][0], one[1][0] = stamps[i], data[i, j]
                est.add_run(c, one[0], one[1])
        t1 = clock()
        mode = est.estimate(int(stamps[k + per_cycle - 1]) + period_ns // 2)
        t2 = clock()
        cycles.append(t2 - t0)
        if mode.window_end_ns != last:  # a refit
            fits.append(t2 - t1)
            last = mode.window_end_ns
    return {"online_mode_fit_us": median(fits) * 1e6,
            "online_mode_fit_p99_us": percentile(fits, 99) * 1e6,
            "online_mode_cycle_us": float(np.mean(cycles)) * 1e6}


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
