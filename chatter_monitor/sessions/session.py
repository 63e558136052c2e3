"""Making a session: manoeuvre and setup in, a rosbag2 MCAP bag out.

parameters with the setup's changes -> waypoint equilibria -> path -> tracking inputs ->
prediction -> nonlinear simulation -> sensor readings -> the bag, the setup recorded on
``/session/setup`` and in metadata.yaml's ``custom_data``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from chatter_monitor.sessions.bag_writer import BagSummary, prepare_output, write_bag
from chatter_monitor.sessions.drive import manoeuvre_inputs, simulate_manoeuvre, waypoint_equilibria
from chatter_monitor.sessions.manoeuvre import Setup, load_setup_parameters
from chatter_monitor.sessions.messages import (
    GROUND_TRUTH_OPERATING_POINT,
    GROUND_TRUTH_STATE,
    IMU,
    OPERATING_POINT_LABEL,
    SESSION_SETUP,
    SPEED,
    SUSPENSION,
    TOPICS,
    WRENCH,
    MessageFactory,
)
from chatter_monitor.sessions.path import ManoeuvrePath
from chatter_monitor.sessions.prediction import Prediction, predict
from chatter_monitor.sessions.recording import record_session, sample_grid

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping

    from chatter_monitor.sessions.manoeuvre import Manoeuvre
    from chatter_monitor.sessions.messages import Topic
    from chatter_monitor.sessions.road import RoadSpec
    from chatter_monitor.sessions.sensors import SensorSuite

__all__ = ["SETUP_CUSTOM_DATA_KEY", "SessionResult", "make_session"]

#: The metadata.yaml ``custom_data`` key holding the setup (the same YAML as /session/setup).
SETUP_CUSTOM_DATA_KEY = "chatter_monitor.setup"


@dataclass(frozen=True)
class SessionResult:
    """A session that was made."""

    bag: BagSummary
    setup: Setup
    seed: int
    prediction: Prediction
    simulation_wall_s: float
    """seconds the integration took"""
    road: RoadSpec | None = None
    """the road the session was ridden on (None: smooth)"""


def _package_version(name: str) -> str:
    try:
        return version(name)
    except PackageNotFoundError:
        return "unknown"


def _topics_record(sensors: SensorSuite) -> dict[str, Any]:
    def sensor(topic: Topic, rate: float, latency: float) -> dict[str, Any]:
        return {"topic": topic.name, "type": topic.msgtype, "rate_hz": rate,
                "latency_s": latency}

    out = {
        name: {**sensor(t, s.rate_hz, s.latency_s),
               "noise": {q: {"noise_sd": v.noise_sd, "resolution": v.resolution}
                         for q, v in s.quantities.items()}}
        for name, t, s in (("speed", SPEED, sensors.speed), ("imu", IMU, sensors.imu),
                           ("suspension", SUSPENSION, sensors.suspension),
                           ("wrench", WRENCH, sensors.wrench))
    }
    gt = sensors.ground_truth
    out["ground_truth_state"] = sensor(GROUND_TRUTH_STATE, gt.state_rate_hz, 0.0)
    out["ground_truth_operating_point"] = {
        **sensor(GROUND_TRUTH_OPERATING_POINT, gt.operating_point_rate_hz, 0.0),
        "fields": OPERATING_POINT_LABEL, "convention": "SAE (x forward, y right, z down), SI"}
    out["setup"] = {"topic": SESSION_SETUP.name, "type": SESSION_SETUP.msgtype, "messages": 1}
    return out


def _session_setup(
    name: str, manoeuvre: Manoeuvre, setup: Setup, seed: int, prediction: Prediction
) -> dict[str, Any]:
    """The setup record of a session (what /session/setup and custom_data carry).

    Paths are as written, never made absolute: the bag does not depend on where the tree is.
    """
    return {
        "session": name,
        "manoeuvre": {"name": manoeuvre.name, "file": manoeuvre.source,
                      "sha256": manoeuvre.sha256, "description": manoeuvre.description},
        "parameters": {"file": setup.params,
                       "sha256": hashlib.sha256(setup.params_path.read_bytes()).hexdigest(),
                       "changes": dict(setup.changes)},
        "seed": seed,
        "start_time_ns": manoeuvre.start_time_ns,
        "duration_s": manoeuvre.duration,
        "waypoint_times_s": list(manoeuvre.times),
        **({} if manoeuvre.road is None else {"road": manoeuvre.road.to_dict()}),
        "prediction": prediction.to_dict(),
        "simulation": {
            "model": "nonlinear eqs (1)-(3), unilateral tyre contact; inputs: the moving "
                     "equilibrium of the path (waypoints linear in time, corners rounded over "
                     "0.2 s) on a 10 ms grid"
                     + ("" if manoeuvre.road is None else
                        "; the road's elevation under the contact point in eq (6), a function "
                        "of the distance the frame's speed covers"),
            "integrator": "scipy solve_ivp RK45, rtol 1e-8, atol 1e-10, max_step 1 ms, "
                          "0.5 s segments",
        },
        "topics": _topics_record(manoeuvre.sensors),
        "frames": "REP-103 (x forward, y left, z up) on the sensor topics; SAE on "
                  "/ground_truth/operating_point; the paper's alpha, theta, phi on "
                  "/ground_truth/joint_states",
        "software": {"chatter_monitor": _package_version("chatter_monitor"),
                     "rosbags": _package_version("rosbags")},
    }


def make_session(
    manoeuvre: Manoeuvre,
    out: Path,
    *,
    seed: int | None = None,
    params: str | None = None,
    changes: Mapping[str, float] | None = None,
    force: bool = False,
    progress: Callable[[str, float, float], None] | None = None,
) -> SessionResult:
    """Simulate a manoeuvre and write it as a rosbag2 MCAP bag at ``out``.

    ``seed``, ``params`` and ``changes`` as ``chatter_simulate``'s options; ``progress`` is
    called with (stage, done, total): ``simulate`` in simulated seconds, then ``write``.
    """
    out = Path(out)
    setup = manoeuvre.setup
    if params is not None:
        setup = Setup(params, Path(params), setup.changes)
    if changes:
        setup = setup.with_changes(changes)
    seed = manoeuvre.seed if seed is None else seed
    p = load_setup_parameters(setup, manoeuvre.source)
    prepare_output(out, force=force)  # refuse before the long part

    path = ManoeuvrePath(manoeuvre.times, waypoint_equilibria(manoeuvre, p))
    inputs = manoeuvre_inputs(manoeuvre, path, p)
    prediction = predict(path, p, manoeuvre.duration)
    grid = sample_grid(manoeuvre.sensors, manoeuvre.duration)
    report = progress or (lambda stage, done, total: None)
    result = simulate_manoeuvre(path, inputs, p, grid.times, manoeuvre.duration,
                                lambda done, total: report("simulate", done, total))
    report("write", 0.0, 1.0)
    setup_text = yaml.safe_dump(_session_setup(out.name, manoeuvre, setup, seed, prediction),
                                sort_keys=False, default_flow_style=None, width=100)
    factory = MessageFactory()
    records = record_session(grid=grid, result=result, inputs=inputs, path=path, p=p,
                             sensors=manoeuvre.sensors, seed=seed,
                             start_ns=manoeuvre.start_time_ns, setup_text=setup_text,
                             factory=factory)
    bag = write_bag(out, TOPICS, records, factory.typestore,
                    custom_data={SETUP_CUSTOM_DATA_KEY: setup_text}, force=force)
    report("write", 1.0, 1.0)
    return SessionResult(bag=bag, setup=setup, seed=seed, prediction=prediction,
                         simulation_wall_s=result.wall_time, road=manoeuvre.road)
