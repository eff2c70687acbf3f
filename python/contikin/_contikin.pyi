"""Typed stubs of the native module (contikin._contikin). Units: mm, rad; servo angles deg."""

from typing import Literal, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contikin.schema import Segment, SegmentShorthand

__version__: str
__all__ = ["Robot", "Board", "IkResult", "BatchResult", "TrajectoryResult", "line", "circle", "polyline", "__version__"]

_Status = Literal["converged", "max-iterations", "unreachable", "non-finite-input", "diverged", "outside-limits"]

@final
class IkResult:
    """What one inverse-kinematics solve found."""

    @property
    def q(self) -> NDArray[np.float64]:
        """Configuration (dof,) (rad; phi in [0, 2 pi)): the best one when not converged."""
    @property
    def converged(self) -> bool: ...
    @property
    def iterations(self) -> int: ...
    @property
    def restarts(self) -> int: ...
    @property
    def residual(self) -> float:
        """Distance from the tip of q to the target (mm)."""
    @property
    def status(self) -> _Status: ...

class BatchResult:
    """Independently solved targets: one row per point."""

    @property
    def q(self) -> NDArray[np.float64]:
        """Configurations (N, dof) (rad)."""
    @property
    def converged(self) -> NDArray[np.bool_]:
        """Which points converged (N,)."""
    @property
    def iterations(self) -> NDArray[np.uint32]:
        """Iterations per point (N,)."""
    @property
    def restarts(self) -> NDArray[np.uint32]:
        """Restarts from other starts per point (N,)."""
    @property
    def residual(self) -> NDArray[np.float64]:
        """Distance from each tip to its target (N,) (mm)."""
    @property
    def status(self) -> list[_Status]:
        """Status of each point, as in IkResult.status."""
    @property
    def servo_angles(self) -> NDArray[np.float64]:
        """Servo angles (N, n_tendons) (deg), not range-checked."""
    @property
    def all_converged(self) -> bool:
        """True when every point converged."""
    def __len__(self) -> int: ...

@final
class TrajectoryResult(BatchResult):
    """A solved path: the rows of a BatchResult and how far the solution moves between
    neighbouring points."""

    @property
    def max_joint_step(self) -> float:
        """Largest change of one segment's bending vector between neighbours (rad)."""
    @property
    def max_servo_step(self) -> float:
        """Largest change of one servo angle between neighbours (deg)."""

@final
class Robot:
    """A tendon-driven continuum robot of 1 to 4 constant-curvature segments (mm, rad)."""

    def __new__(
        cls,
        segments: list[Segment | SegmentShorthand],
        convention: Literal["paper", "torsion-free"] = "paper",
        coupling: Literal["uncoupled", "pass-through"] = "uncoupled",
        pulley_radius_mm: float = 25.5,
        servo_neutral_deg: float = 90.0,
        servo_range_deg: tuple[float, float] = ...,  # (0.0, 180.0)
        servo_speed_deg_per_s: float = ...,  # the MG996R's, 60 deg in 0.17 s
    ) -> Robot:
        """A robot from segment dicts (see contikin.schema): the files' schema, or the
        shorthand ``hole_angles_rad`` with every tendon on the actuator the other arguments
        describe (pulley radius in mm, servo neutral, range in deg, speed in deg/s)."""
    @staticmethod
    def paper() -> Robot:
        """The paper's two-segment, six-tendon robot."""
    @staticmethod
    def from_toml(text: str) -> Robot: ...
    @staticmethod
    def from_json(text: str) -> Robot: ...
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    @property
    def n_segments(self) -> int: ...
    @property
    def dof(self) -> int: ...
    @property
    def n_tendons(self) -> int: ...
    @property
    def convention(self) -> Literal["paper", "torsion-free"]: ...
    @property
    def coupling(self) -> Literal["uncoupled", "pass-through"]: ...
    @property
    def reach_mm(self) -> float: ...
    @property
    def segments(self) -> list[Segment]:
        """The segments, base first, in the robot files' schema: ``Robot(robot.segments,
        robot.convention, robot.coupling)`` rebuilds the robot."""
    @property
    def bend_limits_rad(self) -> list[float]: ...
    def position(self, q: ArrayLike) -> NDArray[np.float64]:
        """Tip position (mm): (3,) for q (dof,), (N, 3) for (N, dof)."""
    def pose(self, q: ArrayLike) -> NDArray[np.float64]:
        """Tip frame, 4 x 4 (mm): (4, 4) or (N, 4, 4)."""
    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """d(tip)/dq (mm/rad): (3, dof) or (N, 3, dof)."""
    def tendon_displacements(self, q: ArrayLike) -> NDArray[np.float64]:
        """l - l_i (mm, positive = shortened): (n_tendons,) or (N, n_tendons)."""
    def servo_angles(self, q: ArrayLike, check: bool = True) -> NDArray[np.float64]:
        """Servo angles (deg): (n_tendons,) or (N, n_tendons)."""
    def backbone(self, q: ArrayLike, points_per_segment: int = 20) -> NDArray[np.float64]:
        """Backbone points (M, 3) (mm), base first."""
    def disk_frames(self, q: ArrayLike, disks_per_segment: int = 5) -> NDArray[np.float64]:
        """Torsion-free disk frames (M, 4, 4) (mm), base first."""
    def config_from_tendons(self, displacements: ArrayLike) -> NDArray[np.float64]: ...
    def config_from_servo_angles(self, angles: ArrayLike) -> NDArray[np.float64]: ...
    def ik(
        self,
        target: ArrayLike,
        q0: ArrayLike | None = None,
        solver: Literal["robust", "paper"] = "robust",
        tol: float = 1e-6,
        max_iter: int = 100,
        max_restarts: int = 12,
    ) -> IkResult: ...
    def solve_trajectory(
        self,
        points: ArrayLike,
        q0: ArrayLike | None = None,
        solver: Literal["robust", "paper"] = "robust",
        tol: float = 1e-6,
        max_iter: int = 100,
        max_restarts: int = 12,
    ) -> TrajectoryResult: ...
    def solve_batch(
        self,
        points: ArrayLike,
        q0: ArrayLike | None = None,
        threads: int | None = None,
        tol: float = 1e-6,
        max_iter: int = 100,
        max_restarts: int = 12,
    ) -> BatchResult: ...

def line(a: ArrayLike, b: ArrayLike, n: int) -> NDArray[np.float64]:
    """n points from a to b (mm), both ends included: (n, 3)."""

def circle(center: ArrayLike, radius: float, n: int, normal: ArrayLike | None = None) -> NDArray[np.float64]:
    """n points around a circle (mm) in the plane normal to `normal` (default z): (n, 3)."""

def polyline(points: ArrayLike, n: int) -> NDArray[np.float64]:
    """n points evenly by arc length along a polyline (M, 3) (mm): (n, 3)."""

@final
class Board:
    """A servo board (Pololu Maestro or Lynxmotion SSC-32), serial or simulated in memory.
    Angles are servo degrees in the robot's tendon order."""

    @staticmethod
    def open(
        port: str,
        protocol: Literal["maestro", "ssc32"] = "maestro",
        baud: int = 115200,
        calibration: str | None = None,
        channels: int = 6,
        crc: bool = False,
        device: int | None = None,
        model: Literal["micro6", "mini12", "mini18", "mini24"] = "mini12",
        timeout_ms: int = 200,
    ) -> Board: ...
    @staticmethod
    def simulated(protocol: Literal["maestro", "ssc32"] = "maestro", channels: int = 6, calibration: str | None = None) -> Board: ...
    def set_angles(self, angles: ArrayLike) -> None: ...
    def positions(self) -> NDArray[np.float64]:
        """Reported pulse widths (us)."""
    def angles(self) -> NDArray[np.float64]:
        """Reported angles (deg)."""
    def moving(self) -> bool: ...
    def errors(self) -> list[str]: ...
    def go_home(self) -> None: ...
    def play(
        self, trajectory: TrajectoryResult | ArrayLike, dt: float, wait: bool = False, allow_unconverged: bool = False
    ) -> int:
        """Sends each row of servo angles (deg) every `dt` seconds. Every row is checked before the
        first is sent; a TrajectoryResult with unconverged points is refused (ValueError) unless
        `allow_unconverged`. The GIL is released; Ctrl-C stops the stream. Returns the rows sent."""
        ...
