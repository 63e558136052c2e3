"""Driving the nonlinear simulator through a manoeuvre (bags/README.md: how a session is made)."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model import Equilibrium, ModelError, solve_equilibrium
from chatter_monitor.model.simulate import (
    PiecewiseLinear,
    SimulationInputs,
    SimulationResult,
    simulate,
)
from chatter_monitor.sessions.errors import ManoeuvreError, SimulationError
from chatter_monitor.sessions.road import road_inputs
from chatter_monitor.sessions.tracking import path_state, tracking_inputs

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from chatter_monitor.model import MotorcycleParameters
    from chatter_monitor.sessions.manoeuvre import Manoeuvre
    from chatter_monitor.sessions.path import ManoeuvrePath

__all__ = ["manoeuvre_inputs", "simulate_manoeuvre", "waypoint_equilibria", "wheel_angle"]

#: Seconds of simulated time per integration segment (one progress report each).
_SEGMENT_S = 0.5

_SAMPLED = ("t", "x", "fx", "fy", "fz", "sigma_x", "sigma_y", "z", "wheel_speed")
"""SimulationResult's arrays sampled at its times (along their last axis)"""


def waypoint_equilibria(manoeuvre: Manoeuvre, p: MotorcycleParameters) -> tuple[Equilibrium, ...]:
    """The quasistatic equilibrium of every waypoint; ManoeuvreError where one has none.

    Or where the chain's loaded branch changes (R_c Fx + M_brake changes sign: not modelled).
    """
    out: list[Equilibrium] = []
    for i, w in enumerate(manoeuvre.waypoints):
        try:
            out.append(solve_equilibrium(w.op, p))
        except ModelError as err:
            raise ManoeuvreError(f"{manoeuvre.source}: waypoints[{i}]: {err}") from err
    for i, eq in enumerate(out):
        if eq.inputs.delta != out[0].inputs.delta:
            raise ManoeuvreError(
                f"{manoeuvre.source}: waypoints[{i}]: the chain's loaded branch changes (delta "
                f"{out[0].inputs.delta:+g} at waypoints[0], {eq.inputs.delta:+g} here): keep "
                f"fx (and brake_moment) of one sign through the manoeuvre")
    return tuple(out)


def manoeuvre_inputs(
    manoeuvre: Manoeuvre, path: ManoeuvrePath, p: MotorcycleParameters
) -> SimulationInputs:
    """The tracking inputs over the session, with its road (ManoeuvreError names the file).

    The road is a function of the distance the frame's speed covers from t = 0; the tracking
    inputs do not see it (they hold the smooth path's equilibrium, the road disturbs it).
    """
    try:
        inputs = tracking_inputs(path, p, manoeuvre.duration)
    except ManoeuvreError as err:
        raise ManoeuvreError(f"{manoeuvre.source}: {err}") from err
    if manoeuvre.road is None:
        return inputs
    assert isinstance(inputs.V_fx, PiecewiseLinear)
    return dataclasses.replace(inputs, **road_inputs(manoeuvre.road, inputs.V_fx))


def wheel_angle(inputs: SimulationInputs, result: SimulationResult) -> NDArray:
    """The rear wheel's angle to the frame (rad): integral(omega_s dt) + theta - theta(0)."""
    omega_s = inputs.omega_s
    if not isinstance(omega_s, PiecewiseLinear):
        raise TypeError("wheel_angle: omega_s must be PiecewiseLinear (the tracking inputs)")
    t = result.t
    grid = np.union1d(t, [k for k in omega_s.times if t[0] < k < t[-1]])
    values = np.interp(grid, omega_s.times, omega_s.values)
    cumulative = np.concatenate([[0.0], np.cumsum(np.diff(grid) * 0.5
                                                  * (values[1:] + values[:-1]))])
    return cumulative[np.searchsorted(grid, t)] + result.theta - result.theta[0]


def _concatenate(parts: Sequence[SimulationResult], wall: float) -> SimulationResult:
    arrays = {n: np.concatenate([getattr(r, n) for r in parts], axis=-1) for n in _SAMPLED}
    return dataclasses.replace(parts[0], **arrays, nfev=sum(r.nfev for r in parts),
                               wall_time=wall)


def _trim(result: SimulationResult, keep: NDArray) -> SimulationResult:
    return dataclasses.replace(result, **{n: getattr(result, n)[..., keep] for n in _SAMPLED})


def simulate_manoeuvre(
    path: ManoeuvrePath,
    inputs: SimulationInputs,
    p: MotorcycleParameters,
    t_eval: ArrayLike,
    duration: float,
    progress: Callable[[float, float], None] | None = None,
) -> SimulationResult:
    """Integrate eqs (1)-(3) from the path's state at time 0, sampled at ``t_eval`` (s).

    In 0.5 s segments, ``progress`` told (seconds done, duration) after each.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    if t_eval.size == 0 or t_eval[0] < 0.0 or t_eval[-1] > duration:
        raise ValueError("simulate_manoeuvre: t_eval must be non-empty and within "
                         "[0, duration]")
    edges = np.append(np.arange(0.0, duration, _SEGMENT_S), duration)
    edges = edges[np.concatenate([[True], np.diff(edges) > 1e-9])]
    state = path_state(path, 0.0)
    parts: list[SimulationResult] = []
    wall = 0.0
    for a, b in itertools.pairwise(edges):
        last = b == edges[-1]
        inside = (t_eval >= a) & ((t_eval <= b) if last else (t_eval < b))
        times = np.union1d(t_eval[inside], [b])
        try:
            part = simulate(state, (float(a), float(b)), inputs, p, t_eval=times,
                            unilateral=True)
        except ModelError as err:
            raise SimulationError(f"simulating {a:.2f}-{b:.2f} s: {err}") from err
        wall += part.wall_time
        state = part.x[:, -1].copy()
        parts.append(_trim(part, np.isin(part.t, t_eval[inside])))
        if progress is not None:
            progress(float(b), float(duration))
    return _concatenate(parts, wall)
