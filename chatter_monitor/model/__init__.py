"""The physics core: the paper's 3-DOF rear-driveline model, pure numpy/scipy, no ROS.

Layers, bottom up: ``parameters`` and ``operating_point`` (inputs, one point or arrays),
``geometry`` (eqs (5)-(11), (14), (19), (20)), ``tyre`` (the Magic Formula, its gradients,
eq (18)) and ``tyre_inverse``, ``equations`` (the nonlinear eqs (1)-(14)), ``equilibrium``
(section 2.4), ``linearisation`` (eqs (1)-(14) linearised in closed form), ``modes`` and
``mode_shapes`` (labelled, tracked modes), ``point_analysis`` (one point a cycle),
``analysis`` (the path from operating points to a report), ``critical_speed``,
``sensitivity`` (eqs (25)-(26)), ``risk``, ``energy``, ``normalised`` (eqs (15)-(17)) and
``routh_hurwitz``, ``simulate``. Nothing here imports the rest of the package: callers pass
paths or loaded data.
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
