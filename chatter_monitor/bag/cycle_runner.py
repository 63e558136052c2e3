"""The analysis cycles of a bag, a block at a time: the model on arrays, the node's state after.

:class:`BlockCycles` takes each cycle's :class:`CycleInput` from the pipeline and does the
rest of the node's cycle for a block of them (docs/offline_analysis.md): every analysable
point's modes on arrays, the critical speed by the full search on a sample of them and by a
secant from interpolated guesses between; a pass in cycle order for what
:class:`chatter_monitor.online.OnlineAnalyzer` carries from one cycle to the next (a cycle
the arrays cannot answer as the node would runs on the node's path); then the health
monitor, the rows, the level changes and the results bag (a :class:`CycleSink`).

The figures are the node's to rounding, but for the critical speed: the node stops its
search within a few 1e-9 m/s of the root (1e-6 m/s for a root its full search refines),
this one at the root.
"""

from __future__ import annotations

import contextlib
import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np

from chatter_monitor.bag.cycles import OBSERVED_FIELDS, OP_FIELDS, CycleRow, CycleTable
from chatter_monitor.health import HealthMonitor, Level
from chatter_monitor.model.analysis import analyse_points, driveline_real_parts
from chatter_monitor.model.critical_speed import (
    SECANT_STEP,
    WARM_BRACKET,
    Crossing,
    equilibria_critical_speeds,
    warm_critical_speed,
)
from chatter_monitor.model.operating_point import OperatingPoints
from chatter_monitor.model.point_analysis import PointModel
from chatter_monitor.model.risk import (
    probability_unstable,
    real_part_sd,
    real_part_sds,
    risk_basis,
    unavailable_basis,
)
from chatter_monitor.online import CycleResult, WarmStart, failure_status

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping
    from contextlib import AbstractContextManager

    from numpy.typing import NDArray

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.model import MotorcycleParameters, OperatingPoint
    from chatter_monitor.model.equilibrium import Equilibria
    from chatter_monitor.model.point_analysis import AnalysedPoint
    from chatter_monitor.node_config import NodeConfig
    from chatter_monitor.observed_mode import ObservedMode

__all__ = [
    "CHATTER_OBSERVED",
    "BlockCycles",
    "BlockResult",
    "CycleInput",
    "CycleOutcome",
    "CycleSink",
    "InputCounts",
    "LevelChange",
    "observed_values",
]

_BLOCK = 1024  # cycles evaluated together: ~20 s of bag time at 50 Hz
_SAMPLE = 32  # every so many analysable cycles of a block get the full search
_SECANT_ITERATIONS = 12
_ROOT_TOL = 1e-5  # m/s: the secant's last step
_NAN = math.nan
_MODE_NAN = (_NAN,) * 9
CHATTER_OBSERVED = "chatter observed"
"""how the verdict's message starts when the observed mode's growth holds the ERROR"""


class LevelChange(NamedTuple):
    """The health level changed at this cycle."""

    t_ns: int
    before: Level | None
    """None at the first cycle"""
    after: Level
    message: str


class InputCounts(NamedTuple):
    """The inputs' message counts at a cycle (what the diagnostics report of them)."""

    received: dict[str, int]
    unreadable: dict[str, int]
    rejected: dict[str, int]
    estimator_resets: int
    estimator_out_of_order: int


class CycleInput(NamedTuple):
    """What the reading side knows at a cycle instant."""

    t_ns: int
    estimate: Estimate
    ages: dict[str, float | None]
    """role -> s since its last sample (InputDispatcher.ages)"""
    counts: InputCounts
    faulty: dict[str, str] | None = None
    """role -> why it is faulty (InputDispatcher.faulty); None: none is"""
    observed: ObservedMode | None = None
    """the driveline mode as observed (the InputDispatcher's mode estimator at ``t_ns``)"""


class CycleSink(Protocol):
    """Something told about every cycle (the results-bag writer)."""

    counts: dict[str, int]
    """messages written per topic"""

    def cycle(self, inp: CycleInput, result: CycleResult, level: Level, message: str,
              changed: bool) -> None:
        """One cycle's inputs, result and level; ``changed``: the level just changed."""


class CycleOutcome(NamedTuple):
    """What the cycles of a bag produced."""

    rows: CycleTable
    level_changes: list[LevelChange]
    sink_counts: dict[str, int]
    """the sink's messages per topic ({} without a sink)"""


@dataclass(frozen=True)
class BlockResult(CycleResult):
    """A cycle's result from the block path: the node's figures, without its report."""

    solved: bool = False
    """the model was solved this cycle (the node's ``report is not None``)"""
    modes: tuple[float, ...] = _MODE_NAN
    """frequency (Hz), damping ratio and real part (1/s) of bounce, rear hop, driveline"""

    @property
    def analysed(self) -> bool:
        """The model was solved this cycle (figures are numbers)."""
        return self.solved


class _Crossings(NamedTuple):
    """The critical speeds of a block's analysable cycles, as far as the arrays tell."""

    kind: list[Crossing | None]
    """per analysable cycle; None: not searched"""
    speed: NDArray
    """m/s, refined to rounding; NaN without a root"""
    full: NDArray
    """bool: the answer is the full search's (else the secant's from interpolated guesses)"""


def _mode_figures(eigenvalues: NDArray) -> tuple[float, ...]:
    """(frequency, damping ratio, real part) of each mode, as modes.Mode reports them."""
    out: list[float] = []
    for lam in eigenvalues.tolist():
        magnitude = abs(lam)
        out += [abs(lam.imag) / (2.0 * math.pi),
                -lam.real / magnitude if magnitude > 0.0 else 1.0, lam.real]
    return tuple(out)


def _point_figures(point: AnalysedPoint) -> tuple[float, ...]:
    """:func:`_mode_figures` of a point on the node's path: its report's modes' own."""
    return tuple(figure for mode in point.report.modes
                 for figure in (mode.frequency_hz, mode.damping_ratio, mode.real_part))


class _Evaluator:
    """The model side of a block of cycles (step 1 and 2 of the module docstring)."""

    def __init__(self, params: MotorcycleParameters, speed_range: tuple[float, float],
                 risk_every: int, input_sd: Mapping[str, float]) -> None:
        self.params = params
        self.input_sd = dict(input_sd)
        self.risk_basis = self.sd_basis = risk_basis(params, self.input_sd)
        self.speed_range = speed_range
        self._point_model = PointModel(params)
        self._c = self._point_model.c
        self.risk_every = max(1, risk_every)
        # what OnlineAnalyzer carries from cycle to cycle
        self.cycles = 0
        self.warm = WarmStart()
        self.risk_sd: float | None = None
        self.refresh_from: OperatingPoint | None = None
        self._known_sd: dict[int, float] = {}  # id(op) -> the risk's sd there, from arrays

    # -- the arrays ------------------------------------------------------------------------

    def _real_parts(self, points: Equilibria, speed: NDArray) -> NDArray:
        """Driveline real parts of ``points`` at ``speed``; NaN where not solved there."""
        with np.errstate(all="ignore"):
            return driveline_real_parts(self._c, points, np.asarray(speed, dtype=float))

    def _refine(self, points: Any, x0: NDArray,
                step: float = SECANT_STEP) -> tuple[NDArray, NDArray, NDArray]:
        """Roots of the driveline real part near ``x0`` by the secant.

        Returns (roots, converged, rising): the secant's next point once its step is below
        ``_ROOT_TOL`` (superlinear: the root is orders of magnitude closer), and whether the
        real part rises through it (the last secant slope is positive).
        """
        n = x0.size
        roots = np.full(n, _NAN)
        done = np.zeros(n, dtype=bool)
        rising = np.zeros(n, dtype=bool)
        if not n:
            return roots, done, rising
        xa, xb = x0.copy(), x0 + step
        fa, fb = self._real_parts(points, xa), self._real_parts(points, xb)
        rows = np.arange(n)
        for _ in range(_SECANT_ITERATIONS):
            with np.errstate(all="ignore"):
                slope = (fb - fa) / (xb - xa)
                xn = xb - fb / slope
            ok = np.isfinite(xn)
            settled = ok & ((np.abs(xn - xb) <= _ROOT_TOL) | (fb == 0.0))
            at = rows[settled]
            roots[at] = np.where(fb[settled] == 0.0, xb[settled], xn[settled])
            done[at] = True
            rising[at] = slope[settled] > 0.0
            keep = ok & ~settled
            if not keep.any():
                break
            rows, xa, fa, xb = rows[keep], xb[keep], fb[keep], xn[keep]
            fb = self._real_parts(points.take(rows), xb)
        return roots, done, rising

    def crossings(self, points: Any) -> _Crossings:
        """The critical speed of every point of the block, as far as the arrays tell."""
        m = len(points.rows)
        kind: list[Crossing | None] = [None] * m
        speed = np.full(m, _NAN)
        full = np.zeros(m, dtype=bool)
        if not m:
            return _Crossings(kind, speed, full)
        anchors = np.unique(np.r_[np.arange(0, m, _SAMPLE), m - 1])
        # the node's full search (speeds to 1e-6 m/s, NaN without a root)
        searched = equilibria_critical_speeds(points.take(anchors), self.params, self.speed_range)
        for k, a in enumerate(anchors.tolist()):
            kind[a], speed[a], full[a] = searched.crossing[k], searched.speed[k], True
        # next to a sample that found a crossing: a secant from the speed interpolated
        # between the two samples' roots (from the one root beside a sample without one)
        between = []
        guess = []
        for a, b in zip(anchors[:-1].tolist(), anchors[1:].tolist(), strict=True):
            fa, fb = kind[a] is Crossing.FOUND, kind[b] is Crossing.FOUND
            for i in range(a + 1, b):
                if fa and fb:
                    guess.append(speed[a] + (speed[b] - speed[a]) * (i - a) / (b - a))
                elif fa or fb:
                    guess.append(speed[a] if fa else speed[b])
                else:
                    continue
                between.append(i)
        rest = set(range(m)) - set(anchors.tolist())
        if between:
            idx = np.array(between)
            g = np.array(guess)
            roots, ok, rising = self._refine(points.take(idx), g)
            found = ok & rising & (np.abs(roots - g) < WARM_BRACKET)
            for i, r, good in zip(idx.tolist(), roots.tolist(), found.tolist(), strict=True):
                if good:
                    kind[i], speed[i] = Crossing.FOUND, r
                    rest.discard(i)
        if rest:
            idx = np.array(sorted(rest))
            searched = equilibria_critical_speeds(points.take(idx), self.params, self.speed_range)
            for k, i in enumerate(idx.tolist()):
                kind[i], speed[i], full[i] = searched.crossing[k], searched.speed[k], True
        # the full search's roots (refined to 1e-6 m/s) to rounding
        coarse = np.flatnonzero(full & ~np.isnan(speed))
        if coarse.size:
            roots, ok, _ = self._refine(points.take(coarse), speed[coarse], 1e-6)
            ok &= np.abs(roots - speed[coarse]) < 1e-5
            speed[coarse[ok]] = roots[ok]
        return _Crossings(kind, speed, full)

    # -- the pass in cycle order -------------------------------------------------------------

    def _sd(self, op: OperatingPoint) -> float:
        """OnlineAnalyzer._real_part_sd at ``op``'s point on the node's path."""
        self.sd_basis = self.risk_basis
        known = self._known_sd.get(id(op))
        if known is not None:
            return known
        try:
            return real_part_sd(self._point_model, self._point_model.analyse(op),
                                input_sd=self.input_sd)
        except Exception as err:  # the model's own errors: the verdict stands without a band
            if failure_status(err) is None:
                raise
            self.sd_basis = unavailable_basis(err)
            return 0.0

    def _risk(self, op: OperatingPoint, real_part: float) -> float:
        """OnlineAnalyzer._risk."""
        if self.risk_sd is None:
            self.risk_sd = self._sd(op)
        elif self.cycles % self.risk_every == 0:
            self.refresh_from = op
        return probability_unstable(real_part, self.risk_sd)

    def _finish(self) -> None:
        """OnlineAnalyzer.finish: the deferred refresh of the risk's band."""
        op, self.refresh_from = self.refresh_from, None
        if op is not None:
            self.risk_sd = self._sd(op)

    def block(self, estimates: list[Estimate]) -> list[BlockResult]:
        """The node's result of each cycle of a block, in order."""
        rows = [i for i, e in enumerate(estimates) if e.op is not None and not e.settling
                and not (math.isfinite(e.op.fz) and e.op.fz >= 0.0)]
        ok, eigenvalues, states = np.zeros(0, bool), None, None
        if rows:  # every analysable point at its own speed
            batch = analyse_points(OperatingPoints.from_points([estimates[i].op for i in rows]),
                                   self.params)
            ok, eigenvalues, states = batch.ok, batch.mode_eigenvalues, batch.equilibria
        solved = np.flatnonzero(ok)
        crossings = self.crossings(states) if solved.size else None
        at = {r: k for k, r in enumerate(rows)}
        solved_at = {int(k): j for j, k in enumerate(solved.tolist())}
        self._refresh_sds(estimates, at, solved_at, states, eigenvalues)
        out = []
        for i, e in enumerate(estimates):
            self._finish()
            self.cycles += 1
            k = at.get(i)
            if e.op is None:
                out.append(BlockResult("invalid_input",
                                       "no data yet on " + ", ".join(e.missing)))
            elif e.settling:
                out.append(BlockResult("settling", e.settling))
            elif k is None:
                out.append(BlockResult(
                    "no_contact", f"rear wheel unloaded (Fz = {e.op.fz:+.1f} N): no "
                                  "contact, no driveline mode to judge"))
            elif k not in solved_at:
                out.append(self._on_node_path(e))
            else:
                out.append(self._from_arrays(e, eigenvalues[k], crossings, solved_at[k]))
        return out

    def _refresh_sds(self, estimates: list[Estimate], at: dict[int, int],
                     solved_at: dict[int, int], states: Any, eigenvalues: Any) -> None:
        """The risk's sd at the block's refresh points (:meth:`_risk`), on arrays."""
        pending = self.refresh_from
        kept = {} if pending is None or id(pending) not in self._known_sd else {
            id(pending): self._known_sd[id(pending)]}
        cycles = [i for i in range(len(estimates))
                  if (self.cycles + i + 1) % self.risk_every == 0 and at.get(i) in solved_at]
        if cycles:
            js = np.array([solved_at[at[i]] for i in cycles])
            ks = np.array([at[i] for i in cycles])
            sds = real_part_sds(self._point_model, states.take(js), eigenvalues[ks, 2],
                                input_sd=self.input_sd)
            for i, sd in zip(cycles, sds.tolist(), strict=True):
                if not math.isnan(sd):
                    kept[id(estimates[i].op)] = sd
        self._known_sd = kept

    def _status(self, e: Estimate) -> tuple[str, str]:
        if e.quasistatic:
            return "ok", ""
        return "not_quasistatic", (
            f"{e.fastest} changes by {100 * e.relative_change:.0f} % over the quasistatic "
            "horizon: the frozen-time verdict may not hold")

    def _result(self, e: Estimate, modes: tuple[float, ...], crossing: Crossing,
                speed: float | None) -> BlockResult:
        """The node's result of an analysed cycle, its crossing known."""
        assert e.op is not None
        self.warm.remember(self.cycles, crossing, speed)
        real = modes[8]
        risk = self._risk(e.op, real)
        status, reason = self._status(e)
        return BlockResult(
            status=status, reason=reason, frequency_hz=modes[6], damping_ratio=modes[7],
            real_part=real, critical_speed=_NAN if speed is None else speed,
            speed_margin=_NAN if speed is None else speed - e.op.speed, chatter_risk=risk,
            risk_basis=self.sd_basis, crossing=crossing.value, solved=True, modes=modes)

    def _on_node_path(self, e: Estimate) -> BlockResult:
        """The cycle as the node runs it.

        For a point the arrays did not solve, and a crossing the node's search finds
        elsewhere than the arrays do.
        """
        assert e.op is not None
        try:
            point = self._point_model.analyse(e.op)
        except Exception as err:  # OnlineAnalyzer.cycle's handling of the model's errors
            got = failure_status(err)
            if got is None:
                raise
            return BlockResult(*got)
        try:
            crit = warm_critical_speed(self._point_model, point, self.speed_range,
                                       guess=self.warm.guess(self.cycles),
                                       stable_before=self.warm.stable_before)[0]
        except Exception as err:
            if failure_status(err) is None:
                raise
            self.warm.forget()
            return BlockResult("solver_failed", f"critical speed search: {err}")
        return self._result(e, _point_figures(point), crit.crossing, crit.speed)

    def _from_arrays(self, e: Estimate, eigenvalues: NDArray, crossings: _Crossings | None,
                     j: int) -> BlockResult:
        """The cycle from the block's arrays (its modes, its crossing), if the node's."""
        assert crossings is not None
        lo, hi = self.speed_range
        guess = self.warm.guess(self.cycles)
        kind, speed = crossings.kind[j], float(crossings.speed[j])
        if guess is not None and lo < guess < hi:
            # the node's search starts from last cycle's root: the crossing within its
            # bracket, found from anywhere, is the one it finds; else the node's search
            if not (kind is Crossing.FOUND and abs(speed - guess) < WARM_BRACKET):
                return self._on_node_path(e)
        elif kind is not Crossing.STABLE_THROUGHOUT or not crossings.full[j]:
            # the node searches in full: where that finds a root, its refinement stops
            # within 1e-6 m/s of it, and the next cycles start from there; so the node's
            # search (an uncommon cycle: the first with a root after cycles without one)
            return self._on_node_path(e)
        assert kind is not None
        return self._result(e, _mode_figures(eigenvalues), kind,
                            None if math.isnan(speed) else speed)


_NO_OBSERVATION = (*(_NAN,) * len(OBSERVED_FIELDS), "no observed mode", -1)


def observed_values(observed: ObservedMode | None) -> tuple[Any, ...]:
    """A row's ``observed_*`` figures, status text and window end.

    The figures as the node publishes them; the text ``ok`` when usable (the ``observed
    mode`` key-value).
    """
    if observed is None:
        return _NO_OBSERVATION
    end = -1 if observed.window_end_ns is None else int(observed.window_end_ns)
    return (*(float(getattr(observed, f)) for f in OBSERVED_FIELDS),
            "ok" if observed.usable else observed.status, end)


def _row(inp: CycleInput, result: BlockResult, level: Level, chatter: bool) -> CycleRow:
    op = inp.estimate.op
    op_values = [_NAN] * len(OP_FIELDS)
    if op is not None:
        op_values = [_NAN if getattr(op, f) is None else float(getattr(op, f))
                     for f in OP_FIELDS]
    return CycleRow(inp.t_ns, int(level), result.status, bool(inp.estimate.quasistatic),
                    *op_values, *result.modes, result.critical_speed, result.speed_margin,
                    result.chatter_risk, result.crossing, *observed_values(inp.observed),
                    chatter)


class BlockCycles:
    """Runs the cycles of a bag a block at a time; use as a context manager.

    :meth:`cycle` queues a cycle; every ``_BLOCK`` of them (and at :meth:`finish`) the block
    is evaluated and its rows, level changes and sink messages produced, in cycle order.
    """

    def __init__(self, params: MotorcycleParameters, config: NodeConfig,
                 timeouts: dict[str, float],
                 sink: Callable[[], AbstractContextManager[CycleSink]] | None = None) -> None:
        self._stack = contextlib.ExitStack()
        self._evaluator = _Evaluator(params, config.speed_range,
                                     int(config["analysis.risk_every"]), config.input_sd)
        self._health = HealthMonitor(config.thresholds)
        self._timeouts = timeouts
        self._sink_factory = sink
        self._sink: CycleSink | None = None
        self._pending: list[CycleInput] = []
        self._previous: Level | None = None
        self.rows = CycleTable()
        self.level_changes: list[LevelChange] = []

    def __enter__(self) -> BlockCycles:
        if self._sink_factory is not None:
            self._sink = self._stack.enter_context(self._sink_factory())
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    def cycle(self, inp: CycleInput) -> None:
        """Queue one cycle (run with its block)."""
        self._pending.append(inp)
        if len(self._pending) >= _BLOCK:
            self._run()

    def _run(self) -> None:
        block, self._pending = self._pending, []
        results = self._evaluator.block([inp.estimate for inp in block])
        health, timeouts, sink = self._health, self._timeouts, self._sink
        for inp, result in zip(block, results, strict=True):
            if inp.observed is not None:  # the node's result carries it to the verdict
                result = replace(result, observed=inp.observed)
            level, message = health.update(result, inp.ages, timeouts, faulty=inp.faulty,
                                           t_ns=inp.t_ns)
            changed = level != self._previous
            if changed:
                self.level_changes.append(LevelChange(inp.t_ns, self._previous, level,
                                                      message))
                self._previous = level
            chatter = level is Level.ERROR and message.startswith(CHATTER_OBSERVED)
            self.rows.append(_row(inp, result, level, chatter))
            if sink is not None:
                sink.cycle(inp, result, level, message, changed)

    def finish(self) -> CycleOutcome:
        """Run the cycles still queued; every cycle's outcome (the sink closes on exit)."""
        if self._pending:
            self._run()
        return CycleOutcome(self.rows, self.level_changes,
                            dict(self._sink.counts) if self._sink is not None else {})
