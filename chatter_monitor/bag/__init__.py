"""Session bags: read them, analyse them offline as the node would, and report.

Only ``live`` imports rclpy, and only when called. Importing the package imports none of its
modules: a public name is imported from its module on first use, so that a command loads what
it runs and no more.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {
    "chatter": ("DetectorSettings", "ObservedChatter", "observe_chatter"),
    "end_to_end": ("BagOutcome", "analyse_bag", "observe_run"),
    "errors": ("EXIT_BAD_INPUT", "EXIT_INCOMPLETE", "EXIT_INTERRUPTED", "EXIT_OK", "BagError",
               "BagInputError", "IncompleteBagError"),
    "parallel": ("analyse_bags", "combined_table"),
    "pipeline": ("AnalysisSettings", "SessionRun", "run_session"),
    "reader": ("BagInfo", "BagMessage", "BagReader", "find_bags"),
}
_MODULE_OF = {name: module for module, names in _HOMES.items() for name in names}

__all__ = sorted(_MODULE_OF)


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
