"""Simulated sessions: a manoeuvre through the nonlinear model, recorded as a rosbag2 bag.

Bottom up: ``errors``, ``yaml_fields``; ``sensors`` and ``manoeuvre`` (the file and its
setup); ``path`` (the true operating point in time), ``tracking`` (the inputs that hold its
motion), ``drive`` (the nonlinear integration), ``prediction`` (the linear driveline along the
path); ``messages`` and ``bag_writer``; ``recording``; ``session`` (the one call that makes a
bag, run by ``chatter_simulate``). No ROS middleware: messages are written with rosbags.
"""

from chatter_monitor.sessions.errors import SessionError
from chatter_monitor.sessions.manoeuvre import load_manoeuvre
from chatter_monitor.sessions.session import SessionResult, make_session

__all__ = ["SessionError", "SessionResult", "load_manoeuvre", "make_session"]
