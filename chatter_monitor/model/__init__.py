"""The physics core: the paper's 3-DOF rear-driveline model, pure numpy/scipy, no ROS.

Layers, bottom up: ``parameters`` and ``operating_point`` (inputs), ``tyre`` and
``geometry`` (eqs (5)-(11), (18)), ``equations`` (the nonlinear eqs (1)-(4)),
``equilibrium`` (section 2.4, eqs (19)-(20)), ``linear`` (the exact linearisation),
``normalised`` (eqs (15)-(17) and the appendix), ``modes`` (labelled, tracked modes) and
``analysis`` (the one path from an operating point to a report).
"""

from chatter_monitor.model.analysis import PointReport, analyse, analyse_sequence
from chatter_monitor.model.equilibrium import Equilibrium, solve_equilibrium
from chatter_monitor.model.errors import (
    EquilibriumError,
    ModelError,
    OperatingPointError,
    ParameterError,
    TyreInverseError,
)
from chatter_monitor.model.linear import LinearModel, linearise
from chatter_monitor.model.modes import MODE_NAMES, Mode, ModeSet, modal_analysis
from chatter_monitor.model.operating_point import (
    OperatingPoint,
    load_operating_point,
    operating_point_from_mapping,
)
from chatter_monitor.model.parameters import (
    MotorcycleParameters,
    load_parameters,
    reference_parameters_path,
)
from chatter_monitor.model.region import load_region, reference_region_path

__all__ = [
    "MODE_NAMES",
    "Equilibrium",
    "EquilibriumError",
    "LinearModel",
    "Mode",
    "ModeSet",
    "ModelError",
    "MotorcycleParameters",
    "OperatingPoint",
    "OperatingPointError",
    "ParameterError",
    "PointReport",
    "TyreInverseError",
    "analyse",
    "analyse_sequence",
    "linearise",
    "load_operating_point",
    "load_parameters",
    "load_region",
    "modal_analysis",
    "operating_point_from_mapping",
    "reference_parameters_path",
    "reference_region_path",
    "solve_equilibrium",
]
