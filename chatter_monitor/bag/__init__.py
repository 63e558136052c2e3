"""Session bags: read them, analyse them offline as the node would, and report.

Layers, bottom up: ``errors``; ``reader`` (metadata, raw messages in log-time order,
decoding, and what a damaged bag lost: MCAP through ``mcap_storage`` with the mcap
library, chunk by chunk; sqlite3 through rosbags); ``pipeline`` (the node's dispatcher,
estimator, cycle and health at the node's rate in bag time); ``chatter`` (the observed
17-22 Hz band power and onset detector); ``report``, ``figures`` and ``results``
(summary.json, timeline.csv, PNGs, the results bag); ``outputs`` (every file under a
temporary name until whole; no output over an input bag); ``interrupt`` (SIGINT/SIGTERM:
a partial report); ``end_to_end`` (one bag end to end) and ``parallel`` (several in
parallel); ``playback`` (what a replay publishes when: the ROS-free half of
``chatter_replay``). Nothing here imports rclpy but ``live`` (a bag through the running
node, for ``demo`` and the tests), and that only when called; ``results`` writes the node's
key-values (:mod:`chatter_monitor.driveline_status`).

Importing the package imports none of its modules: each public name below is looked up in
its module when first used (:func:`__getattr__`), so that a command loads what it runs and
no more (the observed-chatter detector's scipy.signal and the figures' matplotlib, the
largest of its imports, only when a report gets to them).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from chatter_monitor.bag.chatter import DetectorSettings, ObservedChatter, observe_chatter
    from chatter_monitor.bag.end_to_end import (
        EXIT_BAD_INPUT,
        EXIT_INCOMPLETE,
        EXIT_INTERRUPTED,
        EXIT_OK,
        BagOutcome,
        analyse_bag,
        observe_run,
    )
    from chatter_monitor.bag.errors import BagError, BagInputError, IncompleteBagError
    from chatter_monitor.bag.parallel import analyse_bags, combined_table
    from chatter_monitor.bag.pipeline import AnalysisSettings, SessionRun, run_session
    from chatter_monitor.bag.reader import BagInfo, BagMessage, BagReader, find_bags

_HOMES = {
    "chatter": ("DetectorSettings", "ObservedChatter", "observe_chatter"),
    "end_to_end": ("EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "EXIT_OK",
                   "BagOutcome", "analyse_bag", "observe_run"),
    "errors": ("BagError", "BagInputError", "IncompleteBagError"),
    "parallel": ("analyse_bags", "combined_table"),
    "pipeline": ("AnalysisSettings", "SessionRun", "run_session"),
    "reader": ("BagInfo", "BagMessage", "BagReader", "find_bags"),
}
_MODULE_OF = {name: module for module, names in _HOMES.items() for name in names}

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_INCOMPLETE",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "AnalysisSettings",
    "BagError",
    "BagInfo",
    "BagInputError",
    "BagMessage",
    "BagOutcome",
    "BagReader",
    "DetectorSettings",
    "IncompleteBagError",
    "ObservedChatter",
    "SessionRun",
    "analyse_bag",
    "analyse_bags",
    "combined_table",
    "find_bags",
    "observe_chatter",
    "observe_run",
    "run_session",
]


def __getattr__(name: str) -> Any:
    """A public name, from its module (imported on first use); AttributeError otherwise."""
    module = _MODULE_OF.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
