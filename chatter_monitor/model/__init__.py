"""The physics core: the paper's 3-DOF rear-driveline model, pure numpy/scipy, no ROS.

One module per concept, bottom up from ``parameters``, ``operating_point``, ``geometry``,
``tyre`` and ``tyre_inverse`` to ``equations``, ``equilibrium``, ``linearisation``, ``modes``,
the analyses and ``simulate`` (docs/model.md has the map and each equation's place). Nothing
here imports the rest of the package: callers pass paths or loaded data.
"""

from chatter_monitor.model.analysis import (
    PointsAnalysis,
    analyse,
    analyse_points,
    analyse_sequence,
)
from chatter_monitor.model.critical_speed import (
    CriticalSpeed,
    CriticalSpeeds,
    Crossing,
    critical_speed,
    critical_speeds,
)
from chatter_monitor.model.equilibrium import Equilibrium, solve_equilibrium
from chatter_monitor.model.errors import (
    EquilibriumError,
    ModelError,
    OperatingPointError,
    ParameterError,
    TyreInverseError,
)
from chatter_monitor.model.linearisation import LinearModel
from chatter_monitor.model.modes import MODE_NAMES, Mode, ModeSet, modal_analysis
from chatter_monitor.model.operating_point import (
    OperatingPoint,
    OperatingPoints,
    load_operating_point,
    operating_point_from_mapping,
)
from chatter_monitor.model.parameters import (
    MotorcycleParameters,
    load_parameters,
)
from chatter_monitor.model.point_analysis import AnalysedPoint, PointModel, PointReport
from chatter_monitor.model.region import load_region

__all__ = [
    "MODE_NAMES",
    "AnalysedPoint",
    "CriticalSpeed",
    "CriticalSpeeds",
    "Crossing",
    "Equilibrium",
    "EquilibriumError",
    "LinearModel",
    "Mode",
    "ModeSet",
    "ModelError",
    "MotorcycleParameters",
    "OperatingPoint",
    "OperatingPointError",
    "OperatingPoints",
    "ParameterError",
    "PointModel",
    "PointReport",
    "PointsAnalysis",
    "TyreInverseError",
    "analyse",
    "analyse_points",
    "analyse_sequence",
    "critical_speed",
    "critical_speeds",
    "load_operating_point",
    "load_parameters",
    "load_region",
    "modal_analysis",
    "operating_point_from_mapping",
    "solve_equilibrium",
]
