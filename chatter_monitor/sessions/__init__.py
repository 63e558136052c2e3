"""Simulated sessions: a manoeuvre through the nonlinear model, recorded as a rosbag2 bag.

Layers, bottom up: ``errors``; ``sensors`` (rates, noise, quantisation, latency) and
``manoeuvre`` (the manoeuvre file and its setup); ``path`` (the operating point in time,
the ground truth), ``tracking`` (the inputs that hold the path's motion), ``drive`` (the
waypoints' equilibria and the nonlinear integration) and ``prediction`` (the linear
driveline along the path); ``messages`` (topics, REP-103 conversion, CDR with rosbags' ROS 2
Jazzy type store) and ``bag_writer`` (the rosbag2 MCAP writer); ``recording`` (what the
sensors record); ``session`` (the one call that makes a bag, which
:mod:`chatter_monitor.cli.simulate`, ``chatter_simulate``, runs).

No ROS middleware is involved: messages are serialised and written with rosbags.
"""

from chatter_monitor.sessions.bag_writer import BagSummary, Record, write_bag
from chatter_monitor.sessions.drive import (
    manoeuvre_inputs,
    manoeuvre_path,
    simulate_manoeuvre,
    waypoint_equilibria,
)
from chatter_monitor.sessions.errors import (
    BagWriteError,
    ManoeuvreError,
    OutputExistsError,
    SessionError,
    SimulationError,
)
from chatter_monitor.sessions.manoeuvre import (
    Manoeuvre,
    Setup,
    Waypoint,
    load_manoeuvre,
    load_setup_parameters,
    manoeuvre_from_mapping,
)
from chatter_monitor.sessions.messages import OPERATING_POINT_LABEL, TOPICS, Topic
from chatter_monitor.sessions.path import OPERATING_POINT_FIELDS, ManoeuvrePath
from chatter_monitor.sessions.prediction import Onset, Prediction, predict
from chatter_monitor.sessions.sensors import (
    DEFAULT_SENSORS,
    QuantitySpec,
    SensorSpec,
    SensorSuite,
)
from chatter_monitor.sessions.session import (
    SETUP_CUSTOM_DATA_KEY,
    SessionResult,
    make_session,
)

__all__ = [
    "DEFAULT_SENSORS",
    "OPERATING_POINT_FIELDS",
    "OPERATING_POINT_LABEL",
    "SETUP_CUSTOM_DATA_KEY",
    "TOPICS",
    "BagSummary",
    "BagWriteError",
    "Manoeuvre",
    "ManoeuvreError",
    "ManoeuvrePath",
    "Onset",
    "OutputExistsError",
    "Prediction",
    "QuantitySpec",
    "Record",
    "SensorSpec",
    "SensorSuite",
    "SessionError",
    "SessionResult",
    "Setup",
    "SimulationError",
    "Topic",
    "Waypoint",
    "load_manoeuvre",
    "load_setup_parameters",
    "make_session",
    "manoeuvre_from_mapping",
    "manoeuvre_inputs",
    "manoeuvre_path",
    "predict",
    "simulate_manoeuvre",
    "waypoint_equilibria",
    "write_bag",
]
