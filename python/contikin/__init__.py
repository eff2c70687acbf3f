"""contikin: kinematics for tendon-driven continuum robots.

Millimetres and radians everywhere; degrees only for servo angles. Arrays are float64 numpy.

>>> import contikin
>>> robot = contikin.Robot.paper()
>>> r = robot.ik([100.0, -100.0, 230.0])
>>> r.converged, bool(r.residual_mm < 1e-6)
(True, True)
>>> robot.servo_angles([5.8336, 0.3105, 5.7595, 1.4306]).round().tolist()
[83.0, 81.0, 105.0, 32.0, 85.0, 154.0]
"""

from contikin._contikin import (
    BatchResult,
    Board,
    CalibrationResult,
    ControlRun,
    ControlStep,
    DynamicsResult,
    FrictionHistory,
    IkResult,
    InverseStaticsResult,
    Robot,
    SimulatedRobot,
    StaticsResult,
    TipController,
    TrajectoryResult,
    __version__,
    assumed_paper_damping,
    assumed_paper_spring,
    calibrate,
    circle,
    line,
    polyline,
)
from contikin.design_sweep import pareto_front, sweep
from contikin.live_view import Viewer, view
from contikin.schema import Loads
from contikin.workspace_map import Workspace, workspace

__all__ = [
    "BatchResult",
    "Board",
    "CalibrationResult",
    "ControlRun",
    "ControlStep",
    "DynamicsResult",
    "FrictionHistory",
    "IkResult",
    "InverseStaticsResult",
    "Loads",
    "Robot",
    "SimulatedRobot",
    "StaticsResult",
    "TipController",
    "TrajectoryResult",
    "Viewer",
    "Workspace",
    "__version__",
    "assumed_paper_damping",
    "assumed_paper_spring",
    "calibrate",
    "circle",
    "line",
    "pareto_front",
    "polyline",
    "sweep",
    "view",
    "workspace",
]
