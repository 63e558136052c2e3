"""Errors raised by the physics core: ``ModelError`` and what it can be."""

from __future__ import annotations

from pathlib import Path

import yaml

__all__ = [
    "EquilibriumError",
    "ModelError",
    "OperatingPointError",
    "ParameterError",
    "TyreInverseError",
    "read_yaml",
]


class ModelError(Exception):
    """Base class of every error the physics core raises on purpose."""


class ParameterError(ModelError):
    """A parameter file or value is missing, malformed or non-physical (the message says which)."""


class OperatingPointError(ModelError):
    """An operating point is malformed or outside what the model can describe."""


class TyreInverseError(ModelError):
    """No slip pair on the tyre's rising branch gives the requested forces."""


class EquilibriumError(ModelError):
    """The quasistatic equilibrium cannot be completed from the operating point."""


def read_yaml(path: Path, what: str, error: type[ModelError]) -> object:
    """The parsed YAML file ``path`` (a ``what`` file); ``error`` says why it cannot be read."""
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise error(f"{path}: cannot read {what} file: {err.strerror}") from err
    except yaml.YAMLError as err:
        raise error(f"{path}: not valid YAML: {err}") from err
