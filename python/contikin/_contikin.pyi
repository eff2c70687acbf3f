"""Typed stubs of the native module (contikin._contikin). Units: mm, rad; servo angles deg."""

from collections.abc import Callable, Iterator, Mapping, Sequence
from os import PathLike
from typing import Literal, final, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from contikin.schema import BackboneDescription, Damping, Loads, Segment, SegmentShorthand

__version__: str
__all__ = ["Robot", "Board", "CalibrationResult", "calibrate", "SimulatedRobot", "TipController", "ControlRun", "ControlStep", "IkResult", "BatchResult", "TrajectoryResult", "StaticsResult", "FrictionHistory", "InverseStaticsResult", "DynamicsResult", "line", "circle", "polyline", "assumed_paper_spring", "assumed_paper_damping", "__version__"]

_Status = Literal["converged", "max-iterations", "unreachable", "non-finite-input", "diverged", "outside-limits"]

@final
class IkResult:
    """What one inverse-kinematics solve found."""

    @property
    def q(self) -> NDArray[np.float64]:
        """Configuration (dof,) (rad; phi in [0, 2 pi)): the best one when not converged."""
    @property
    def converged(self) -> bool:
        """True when the residual is below the tolerance inside the bend limits."""
    @property
    def iterations(self) -> int:
        """Iterations used, over every attempt."""
    @property
    def restarts(self) -> int:
        """Restarts from other starts (0 when the first attempt succeeded)."""
    @property
    def residual_mm(self) -> float:
        """Distance from the tip of q to the target (mm)."""
    @property
    def residual(self) -> float:
        """Deprecated name of residual_mm (warns)."""
    @property
    def status(self) -> _Status:
        """How the solve ended; only "converged" is a solution."""

class BatchResult:
    """Independently solved targets: one row per point."""

    @property
    def q(self) -> NDArray[np.float64]:
        """Configurations (N, dof) (rad)."""
    @property
    def converged(self) -> NDArray[np.bool_]:
        """Which points converged (N,)."""
    @property
    def iterations(self) -> NDArray[np.int64]:
        """Iterations per point (N,)."""
    @property
    def restarts(self) -> NDArray[np.int64]:
        """Restarts from other starts per point (N,)."""
    @property
    def residual_mm(self) -> NDArray[np.float64]:
        """Distance from each tip to its target (N,) (mm)."""
    @property
    def residual(self) -> NDArray[np.float64]:
        """Deprecated name of residual_mm (warns)."""
    @property
    def status(self) -> NDArray[np.str_]:
        """Status of each point (N,), an array of str as in IkResult.status (compare with
        == element by element)."""
    @property
    def servo_angles_deg(self) -> NDArray[np.float64]:
        """Servo angles (N, n_tendons) (deg), not range-checked."""
    @property
    def servo_angles_in_range(self) -> NDArray[np.bool_]:
        """Whether each point's servo angles are all inside their actuators' ranges (N,)."""
    @property
    def servo_angles(self) -> NDArray[np.float64]:
        """Deprecated name of servo_angles_deg (warns)."""
    @property
    def all_converged(self) -> bool:
        """True when every point converged."""
    def __len__(self) -> int:
        """Number of points."""

@final
class TrajectoryResult(BatchResult):
    """A solved path: the rows of a BatchResult and how far the solution moves between
    neighbouring points."""

    @property
    def max_joint_step_rad(self) -> float:
        """Largest change of one segment's bending vector between neighbours (rad)."""
    @property
    def max_servo_step_deg(self) -> float:
        """Largest change of one servo angle between neighbours (deg)."""
    @property
    def max_joint_step(self) -> float:
        """Deprecated name of max_joint_step_rad (warns)."""
    @property
    def max_servo_step(self) -> float:
        """Deprecated name of max_servo_step_deg (warns)."""

@final
class StaticsResult:
    """What Robot.statics found: one solve, or a batch with a leading row axis N."""

    @property
    def tip_mm(self) -> NDArray[np.float64]:
        """Tip position (mm, base frame): (3,) or (N, 3)."""
    @property
    def tip_rotation(self) -> NDArray[np.float64]:
        """Tip rotation, body to base: (3, 3) or (N, 3, 3)."""
    @property
    def backbone_mm(self) -> NDArray[np.float64]:
        """Backbone points (mm, base frame), base first: (M, 3) or (N, M, 3)."""
    @property
    def tensions_n(self) -> NDArray[np.float64]:
        """Tendon tensions (N): the input, or the answer under displacement control."""
    @property
    def tendon_displacements_mm(self) -> NDArray[np.float64]:
        """Tendon shortenings (mm, positive = pulled in)."""
    @property
    def over_limit(self) -> NDArray[np.bool_]:
        """Which tendons carry more than their max_tension_n (shaped like tensions_n): such
        a command is refused by Board.play, contikin send and the controller."""
    @property
    def converged(self) -> bool | NDArray[np.bool_]:
        """Whether each solve converged."""
    @property
    def status(self) -> str | NDArray[np.str_]:
        """"converged", "max-iterations", "stalled", "non-finite" or "unstable" (an
        equilibrium the rod would leave if nudged: no answer) (an array of str for a batch)."""
    @property
    def stability(self) -> str | NDArray[np.str_]:
        """"stable", "unstable" or "not-checked": each equilibrium's elastic stability (Till &
        Rucker 2017), under fixed tensions for tensions_n, with the taut tendons' lengths held
        for displacements and servo angles."""
    @property
    def conjugate_at_mm(self) -> float | NDArray[np.float64]:
        """Arc length (mm) of the first point conjugate to the base of an unstable
        equilibrium; NaN otherwise."""
    @property
    def residual_n(self) -> float | NDArray[np.float64]:
        """Largest equilibrium error (N; moments per total length)."""
    @property
    def iterations(self) -> int | NDArray[np.int64]:
        """Quasi-Newton iterations."""
    @property
    def tip_compliance_mm_per_n(self) -> NDArray[np.float64] | None:
        """With tip_compliance=True: the tip's movement per newton of extra tip force (mm/N,
        base frame; column k for a force along axis k), the tendons holding their lengths:
        (3, 3) or (N, 3, 3), NaN where a solve did not converge. None otherwise."""
    @property
    def distal_tensions_n(self) -> NDArray[np.float64]:
        """Each tendon's tension where it is tied, at its segment's end disk (N, like
        tensions_n): with friction the servo's tension less what the guides took on the way
        in (more, on the way out); tensions_n without."""
    @property
    def wrap_angles_rad(self) -> NDArray[np.float64] | None:
        """Each tendon's wrap angle (rad, like tensions_n), its turning from the servo to where
        it is tied; None for a robot without friction."""
    @property
    def friction_history(self) -> FrictionHistory:
        """The tendons' friction history of each solve, for statics(..., previous=result)."""
    @property
    def all_converged(self) -> bool:
        """True when every solve converged."""

@final
class FrictionHistory:
    """Each solve's tendon tension profiles (StaticsResult.friction_history): what friction
    makes the next solve depend on."""

@final
class InverseStaticsResult:
    """What Robot.inverse_statics (or solve_trajectory(model="statics")) found: the tendon
    commands for targets under load, one or a batch with a leading row axis N."""

    @property
    def servo_angles_deg(self) -> NDArray[np.float64]:
        """Servo angles (deg) that hold the commands (eq. 8): (n_tendons,) or (N, n_tendons);
        see servo_angles_in_range."""
    @property
    def servo_angles_in_range(self) -> bool | NDArray[np.bool_]:
        """Whether every servo angle is inside its actuator's range."""
    @property
    def tendon_displacements_mm(self) -> NDArray[np.float64]:
        """Commanded tendon shortenings (mm, positive = pulled in)."""
    @property
    def tensions_n(self) -> NDArray[np.float64]:
        """Tendon tensions at those commands (N), each at least min_tension_n."""
    @property
    def over_limit(self) -> NDArray[np.bool_]:
        """Which tendons carry more than their max_tension_n (shaped like tensions_n):
        Board.play refuses such a result."""
    @property
    def tip_mm(self) -> NDArray[np.float64]:
        """The loaded tip (mm): (3,) or (N, 3)."""
    @property
    def cc_q(self) -> NDArray[np.float64]:
        """The constant-curvature answer for the target (rad, the robot's convention): (dof,)
        or (N, dof); the start of the solve."""
    @property
    def residual_mm(self) -> float | NDArray[np.float64]:
        """Distance from the loaded tip to the target (mm)."""
    @property
    def cc_miss_mm(self) -> float | NDArray[np.float64] | None:
        """How far the constant-curvature answer's commands put the loaded tip from the
        target (mm); None along a path (solve_trajectory), where it is not solved."""
    @property
    def converged(self) -> bool | NDArray[np.bool_]:
        """True when the residual is within the tolerance and the statics converged."""
    @property
    def status(self) -> str | NDArray[np.str_]:
        """"converged", "max-iterations", "stalled" (no change of the commands brought the tip
        closer) or the forward statics' failure, "unstable" among them (an array of str for a
        batch)."""
    @property
    def stability(self) -> str | NDArray[np.str_]:
        """"stable", "unstable" or "not-checked": the held answer's elastic stability."""
    @property
    def iterations(self) -> int | NDArray[np.int64]:
        """Newton iterations."""
    @property
    def all_converged(self) -> bool:
        """True when every solve converged."""
    @property
    def max_servo_step_deg(self) -> float | None:
        """Along a path (solve_trajectory): the largest change of one servo angle between
        neighbouring points (deg); None for independent targets."""
    @property
    def friction_history(self) -> FrictionHistory:
        """The tendons' friction history of each answer, for previous= of the next move."""

@final
class CalibrationResult:
    """What contikin.calibrate found."""

    @property
    def robot(self) -> Robot:
        """The calibrated robot (servo offsets as shifted neutral angles)."""
    @property
    def base_pose(self) -> NDArray[np.float64]:
        """Base frame to measurement frame (4 x 4, mm); identity unless "base_pose" was fitted."""
    @property
    def values(self) -> dict[str, float | NDArray[np.float64]]:
        """Fitted values by group name: a float, or an array per segment or tendon ("base_pose": its
        rotation vector in rad, then translation in mm; the transform is base_pose)."""
    @property
    def std(self) -> dict[str, float | NDArray[np.float64]]:
        """Standard deviations by group name, the shapes of values; inf where the data cannot see a
        parameter."""
    @property
    def nominal(self) -> dict[str, float | NDArray[np.float64]]:
        """The values the fit started from."""
    @property
    def rms_mm_before(self) -> float:
        """RMS tip error of the fitted samples with the nominal parameters (mm)."""
    @property
    def rms_mm(self) -> float:
        """RMS tip error of the fitted samples with the fitted parameters (mm), outliers left out."""
    @property
    def holdout_rms_mm(self) -> float | None:
        """RMS tip error of the held-out samples (mm, outliers left out); None without holdout."""
    @property
    def residuals_mm(self) -> NDArray[np.float64]:
        """Each sample's tip error, model minus measured (M, 3) (mm); NaN rows were skipped."""
    @property
    def residuals_mm_before(self) -> NDArray[np.float64]:
        """The same with the nominal parameters (M, 3) (mm)."""
    @property
    def outliers(self) -> NDArray[np.int64]:
        """Rows whose error is beyond 4 robust standard deviations."""
    @property
    def held_out(self) -> NDArray[np.int64]:
        """Rows held out of the fit."""
    @property
    def status(self) -> Literal["converged", "max-iterations", "interrupted", "poor-fit"]:
        """How the fit ended."""
    @property
    def converged(self) -> bool:
        """True when the fit converged within max_rms_mm: the only calibration to write into a robot file."""
    @property
    def warnings(self) -> list[str]:
        """What the data could not determine, by parameter name."""
    @property
    def skipped(self) -> int:
        """Rows skipped for values that are not finite."""
    @property
    def iterations(self) -> int:
        """Levenberg-Marquardt iterations."""

def calibrate(
    robot: Robot,
    servo_angles_deg: ArrayLike,
    tips_mm: ArrayLike,
    fit: str | Sequence[str] | None = None,
    model: Literal["cc", "statics"] = "cc",
    loads: Loads | None = None,
    holdout: float = 0.0,
    loss: Literal["linear", "huber", "soft_l1"] = "soft_l1",
    loss_scale_mm: float = 1.0,
    max_iterations: int = 100,
    progress: Callable[[int, float], object] | None = None,
    max_rms_mm: float = 5.0,
) -> CalibrationResult:
    """Fits the robot's parameter groups (length_mm, tendon_radius_mm, hole_angle_offset_rad,
    pulley_radius_mm or pulley_radius_mm/tendon, servo_offset_deg, base_pose) to commanded servo
    angles (M, n_tendons) (deg) and measured tips (M, 3) (mm; NaN rows skipped); fit defaults to
    ("servo_offset_deg", "pulley_radius_mm"). By
    Levenberg-Marquardt with a robust loss, on the constant-curvature model or (model="statics")
    the load-aware rod under loads (a dict of tip_force_n, tip_moment_nmm, gravity_mps2), which
    also fits "bending_stiffness" (per segment, N mm^2) and "friction_coefficient" (one mu for
    every tendon; the rows are then taken as commanded in their order, each from the state the
    one before left, and a warning says when no servo reverses). progress(iteration, rms_mm) is called
    before each iteration (when given), and Ctrl-C checked. What the data cannot determine stays
    nominal with std inf, named in warnings; a settled fit above max_rms_mm (mm) is "poor-fit",
    not converged."""

@final
class DynamicsResult:
    """What Robot.simulate found: the rod at every sample time t = i dt_s (T samples; the
    first the static equilibrium of the first commands)."""

    @property
    def time_s(self) -> NDArray[np.float64]:
        """Sample times (s): (T,)."""
    @property
    def tip_mm(self) -> NDArray[np.float64]:
        """Tip position (mm, base frame): (T, 3)."""
    @property
    def tip_velocity_mm_per_s(self) -> NDArray[np.float64]:
        """Tip velocity (mm/s, base frame): (T, 3)."""
    @property
    def backbone_mm(self) -> NDArray[np.float64]:
        """Backbone points (mm, base frame), base to tip: (T, M, 3)."""
    @property
    def tensions_n(self) -> NDArray[np.float64]:
        """Tendon tensions (N): the command, or found under displacement control."""
    @property
    def tendon_displacements_mm(self) -> NDArray[np.float64]:
        """Each tendon's length change as the shape gives it (mm, positive = shortened)."""
    @property
    def converged(self) -> NDArray[np.bool_]:
        """Whether each step's solve converged: (T,)."""
    @property
    def status(self) -> NDArray[np.str_]:
        """"converged", "max-iterations", "stalled" or "non-finite" per sample."""
    @property
    def iterations(self) -> NDArray[np.int64]:
        """Newton iterations per step: (T,)."""
    @property
    def residual_n(self) -> NDArray[np.float64]:
        """Largest equilibrium error per step (N): (T,)."""
    @property
    def all_converged(self) -> bool:
        """True when every step converged."""
    @property
    def shooting_exponent(self) -> float:
        """The steps' single-shooting exponent k L: past about 13 steps may fail (a longer
        dt_s lowers it)."""
    def __len__(self) -> int: ...

@final
class Robot:
    """A tendon-driven continuum robot of 1 to 4 constant-curvature segments (mm, rad)."""

    def __new__(
        cls,
        segments: Sequence[Segment | SegmentShorthand],
        convention: Literal["paper", "torsion-free"] = "paper",
        coupling: Literal["uncoupled", "pass-through"] = "uncoupled",
        pulley_radius_mm: float = 25.5,
        servo_neutral_deg: float = 90.0,
        servo_range_deg: tuple[float, float] = ...,  # (0.0, 180.0)
        servo_speed_deg_per_s: float = ...,  # the MG996R's, 60 deg in 0.17 s
        backbone: BackboneDescription | None = None,
        max_tension_n: float | None = None,
        damping: Damping | None = None,
    ) -> Robot:
        """A robot from segment dicts (see contikin.schema): the files' schema, or the
        shorthand ``hole_angles_rad`` with every tendon on the actuator the other arguments
        describe (pulley radius in mm, servo neutral, range in deg, speed in deg/s) and rated
        for max_tension_n (N; needs a backbone); damping of its motion for simulate."""
    def with_actuator_errors(self, pulley_factor: float, servo_offsets_deg: Sequence[float]) -> Robot:
        """This robot as built with actuator errors: every pulley pulley_factor times its radius,
        servo i (tendon order) turned servo_offsets_deg[i] (deg) more than commanded (servos
        past the list left alone). For simulated robots and calibration tests."""
    def with_friction(self, friction_coefficient: float | Sequence[float]) -> Robot:
        """This robot with friction coefficient friction_coefficient (0 to 2) between every
        tendon and its guides: one number for all, or one per tendon (robot order)."""
    @staticmethod
    def paper() -> Robot:
        """The paper's two-segment, six-tendon robot."""
    @staticmethod
    def till_tendon_robot() -> Robot:
        """Till, Aloi & Rucker's dynamics example: one 714.4 mm steel rod, one working tendon
        at hole angle 0 (two more holes to let out), his damping."""
    @staticmethod
    def tdcr_modeling() -> Robot:
        """The robot of tdcr-modeling (the statics' published reference), NiTi backbone."""
    @staticmethod
    def from_toml(text: str) -> Robot:
        """A robot from a TOML description (as to_toml writes); unknown keys are errors."""
    @staticmethod
    def from_json(text: str) -> Robot:
        """A robot from a JSON description (as to_json writes); unknown keys are errors."""
    def to_toml(self) -> str:
        """The description as TOML (the format --robot reads)."""
    def to_json(self) -> str:
        """The description as JSON."""
    def __reduce__(self) -> tuple[Callable[[str], Robot], tuple[str]]:
        """Pickles as its TOML (every number round-trips exactly)."""
    @property
    def n_segments(self) -> int:
        """Number of segments (1 to 4)."""
    @property
    def dof(self) -> int:
        """Configuration variables: (phi, theta) per segment."""
    @property
    def n_tendons(self) -> int:
        """Tendons (and servos) in all."""
    @property
    def convention(self) -> Literal["paper", "torsion-free"]:
        """How phi is measured: the paper's twisting chain or the torsion-free one."""
    @property
    def coupling(self) -> Literal["uncoupled", "pass-through"]:
        """Whether a tendon also changes length with the segments it passes through."""
    @property
    def reach_mm(self) -> float:
        """Segment lengths added up (mm): nothing farther from the base is reachable."""
    @property
    def segments(self) -> list[Segment]:
        """The segments, base first, in the robot files' schema: ``Robot(robot.segments,
        robot.convention, robot.coupling)`` rebuilds the robot."""
    @property
    def backbone_description(self) -> BackboneDescription | None:
        """The robot-wide backbone (for the statics), as backbone= took it."""
    @property
    def damping(self) -> Damping | None:
        """The damping of its motion (for simulate), as damping= took it."""
    def simulate(
        self,
        duration_s: float,
        dt_s: float,
        tensions_n: ArrayLike | Callable[[float], ArrayLike] | None = None,
        tendon_displacements_mm: ArrayLike | Callable[[float], ArrayLike] | None = None,
        servo_angles_deg: ArrayLike | Callable[[float], ArrayLike] | None = None,
        loads: Loads | Mapping[str, ArrayLike | Callable[[float], ArrayLike]] | None = None,
        alpha: float = 0.0,
        steps_per_segment: int = 12,
        progress: Callable[[int, int], object] | None = None,
    ) -> DynamicsResult:
        """The dynamics (Cosserat rod with tendons in time) for duration_s in steps of dt_s
        (s), from the static equilibrium of the first commands: one of tensions_n (N),
        tendon_displacements_mm (mm) or servo_angles_deg (deg), each (n_tendons,),
        (T, n_tendons) with T = duration_s / dt_s + 1, or a callable of t (s); loads each
        (3,), (T, 3) or a callable. alpha in [-0.3, 0]. At most 10 million backbone points per
        call."""
    def statics(
        self,
        tensions_n: ArrayLike | None = None,
        tendon_displacements_mm: ArrayLike | None = None,
        servo_angles_deg: ArrayLike | None = None,
        loads: Loads | None = None,
        *,
        tip_compliance: bool = False,
        previous: StaticsResult | InverseStaticsResult | None = None,
        turn_loads: bool = True,
        tip_force_n: ArrayLike | None = None,
        tip_moment_nmm: ArrayLike | None = None,
        gravity_mps2: ArrayLike | None = None,
    ) -> StaticsResult:
        """Load-aware statics (Cosserat rod with tendons): exactly one of tensions_n (N),
        tendon_displacements_mm (mm; tensions found, each tendon taut or slack) or
        servo_angles_deg, of shape (n_tendons,) or (N, n_tendons); loads each (3,) or (N, 3)
        in the base frame. Needs a backbone stiffness. Rows run in parallel, GIL released.
        tip_compliance=True also returns tip_compliance_mm_per_n (displacements or servo
        angles only). With tendon friction, previous= (an earlier result: one solve for every
        row, or one per row) is where the tendons come from: they stick where their servos did
        not move and slide where they did; without it each is pulled from rest.
        turn_loads=False: Rucker & Webster's model as published (tdcr-modeling's), whose tendons
        turn at the disks where the strains jump without loading them; for comparisons with
        those references only. (The keywords tip_force_n=, tip_moment_nmm=, gravity_mps2= are
        deprecated: loads.)"""
    def hysteresis(
        self,
        tensions_n: ArrayLike | None = None,
        tendon_displacements_mm: ArrayLike | None = None,
        servo_angles_deg: ArrayLike | None = None,
        loads: Loads | None = None,
        *,
        previous: StaticsResult | InverseStaticsResult | None = None,
    ) -> StaticsResult:
        """The statics along a path of commands (T, n_tendons), in order, each row from the
        one before: with tendon friction, the hysteresis loop a back-and-forth path traces.
        previous: a one-solve result the path starts from (default: pulled from rest)."""
    def inverse_statics(
        self,
        target_mm: ArrayLike,
        loads: Loads | None = None,
        tolerance_mm: float = 1e-3,
        min_tension_n: float = 0.1,
        *,
        previous: StaticsResult | InverseStaticsResult | None = None,
        tip_force_n: ArrayLike | None = None,
        tip_moment_nmm: ArrayLike | None = None,
        gravity_mps2: ArrayLike | None = None,
    ) -> InverseStaticsResult:
        """The tendon commands and servo angles that put the tip on target_mm (mm, (3,) or
        (N, 3) in parallel) under the loads (each (3,) or (N, 3)), every tendon at
        min_tension_n (N) or more (the least total tension per segment), from the
        constant-curvature answer (cc_miss_mm: how far that alone misses). With tendon
        friction, previous= (an earlier result, one for all targets or one per target) is where
        the move starts: each tendon then sticks or slides the way the move takes it. (The load
        keywords are deprecated: loads.)"""
    @property
    def bend_limits_rad(self) -> list[float]:
        """Each segment's largest bend angle theta_max (rad)."""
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
    def config_from_tendons(
        self, displacements_mm: ArrayLike | None = None, *, displacements: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The configuration whose tendon length changes displacements_mm (mm, required) fit
        best: (n_tendons,) gives (dof,), (N, n_tendons) gives (N, dof). (displacements:
        deprecated name.)"""
    def config_from_servo_angles(
        self, angles_deg: ArrayLike | None = None, *, angles: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The configuration servo angles angles_deg (deg, required) produce; angles outside a
        servo's range raise ValueError. Shapes as config_from_tendons. (angles: deprecated
        name.)"""
    def ik(
        self,
        target_mm: ArrayLike | None = None,
        q0: ArrayLike | None = None,
        solver: Literal["robust", "paper"] = "robust",
        tolerance_mm: float = 1e-6,
        max_iterations: int = 100,
        max_restarts: int = 12,
        *,
        target: ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int | None = None,
    ) -> IkResult:
        """Inverse kinematics of one target target_mm (mm, required): "robust" (damped least
        squares with restarts, inside the bend limits) or "paper" (eq. 12 as published, from
        q0). (target, tol, max_iter: deprecated names of target_mm, tolerance_mm,
        max_iterations.)"""
    @overload
    def solve_trajectory(
        self,
        points_mm: ArrayLike | None = None,
        q0: ArrayLike | None = None,
        solver: Literal["robust", "paper"] = "robust",
        tolerance_mm: float | None = None,
        max_iterations: int = 100,
        max_restarts: int = 12,
        *,
        points: ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int | None = None,
        progress: Callable[[int, int], object] | None = None,
        model: Literal["cc"] = "cc",
    ) -> TrajectoryResult:
        """Solves points_mm (N, 3) (mm, required; points: deprecated name) in order, each warm-started from the previous answer:
        constant-curvature inverse kinematics (tolerance_mm default 1e-6). Every 1024 points
        `progress(done, total)` is called (when given) and Ctrl-C checked."""
    @overload
    def solve_trajectory(
        self,
        points_mm: ArrayLike | None = None,
        q0: None = None,
        solver: Literal["robust", "paper"] = "robust",
        tolerance_mm: float | None = None,
        max_iterations: int = 100,
        max_restarts: int = 12,
        *,
        points: ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int | None = None,
        progress: Callable[[int, int], object] | None = None,
        model: Literal["statics"],
        loads: Loads | None = None,
        min_tension_n: float = 0.1,
        tip_force_n: ArrayLike | None = None,
        tip_moment_nmm: ArrayLike | None = None,
        gravity_mps2: ArrayLike | None = None,
    ) -> InverseStaticsResult:
        """model="statics": the inverse statics of inverse_statics at every point under the
        loads ((3,) or (N, 3)), each from the point before (tolerance_mm default 1e-3;
        q0, solver, max_iterations and max_restarts do not apply; cc_miss_mm is None). The fields
        both models answer have the same names: converged, status, iterations, residual_mm,
        servo_angles_deg, servo_angles_in_range, max_servo_step_deg, all_converged."""
    def solve_batch(
        self,
        targets_mm: ArrayLike | None = None,
        q0: ArrayLike | None = None,
        threads: int | None = None,
        tolerance_mm: float = 1e-6,
        max_iterations: int = 100,
        max_restarts: int = 12,
        *,
        points: ArrayLike | None = None,
        tol: float | None = None,
        max_iter: int | None = None,
    ) -> BatchResult:
        """Solves every target of targets_mm (N, 3) (mm, required; points, tol, max_iter:
        deprecated names) independently on `threads` threads (all cores when
        None); the answers do not depend on the thread count."""

def assumed_paper_spring() -> BackboneDescription:
    """The spring backbone assumed for the paper's robot, whose stiffness the paper does not
    give (EI = 5e4 N mm^2, GJ = 4e4 N mm^2, EA = 2e4 N, GA = 1e4 N): an assumption, not a
    measurement. A new dict on each call."""
def assumed_paper_damping() -> Damping:
    """The damping assumed for the paper's robot on its assumed spring (bending_torsion_nmm2s
    740, drag_kg_per_m2 1e-4; the paper gives none): an assumption, for simulate."""

def line(
    start_mm: ArrayLike | None = None,
    end_mm: ArrayLike | None = None,
    n: int | None = None,
    *,
    a: ArrayLike | None = None,
    b: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """n points from start_mm to end_mm (mm), both ends included: (n, 3). All three are
    required (a and b are their deprecated names)."""

def circle(
    center_mm: ArrayLike | None = None,
    radius_mm: float | None = None,
    n: int | None = None,
    normal: ArrayLike | None = None,
    *,
    center: ArrayLike | None = None,
    radius: float | None = None,
) -> NDArray[np.float64]:
    """n points around the circle of radius_mm about center_mm (mm) in the plane normal to
    `normal` (default z): (n, 3). center_mm, radius_mm and n are required (center and radius
    are their deprecated names)."""

def polyline(
    points_mm: ArrayLike | None = None, n: int | None = None, *, points: ArrayLike | None = None
) -> NDArray[np.float64]:
    """n points evenly by arc length along a polyline points_mm (M, 3) (mm): (n, 3). Both are
    required (points is the deprecated name of points_mm)."""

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
    ) -> Board:
        """Opens a board on a serial port; `calibration` is a TOML file of [[channels]], else
        tendon i on channel i with the MG996R's nominal 1000-2000 us over 0-180 deg. Every
        command is confirmed by the board."""
    @staticmethod
    def simulated(protocol: Literal["maestro", "ssc32"] = "maestro", channels: int = 6, calibration: str | None = None) -> Board:
        """A board simulated in memory, speaking the same bytes as the real one."""
    def set_angles(self, angles: ArrayLike, *, robot: Robot | None = None, loads: Loads | None = None) -> None:
        """Moves every servo (deg, tendon order); nothing is sent unless every angle is inside
        its channel's calibrated range. With `robot`: check_robot, and when its tendons have a
        max_tension_n, the tensions its statics give under `loads` must be within them
        (ValueError, nothing sent)."""
    def positions(self) -> NDArray[np.float64]:
        """Reported pulse widths (us)."""
    def angles(self) -> NDArray[np.float64]:
        """Reported angles (deg)."""
    def moving(self) -> bool:
        """True while a servo is still moving to its target."""
    def errors(self) -> list[str]:
        """The board's error flags by name (reading clears them; the SSC-32 reports none)."""
    def go_home(self) -> None:
        """Every servo to its home position."""
    def check_robot(self, robot: Robot) -> None:
        """Raises ValueError unless the board maps one channel per tendon of `robot` and every
        actuator's range (the robot file's, what the kinematics may ask for) lies inside its
        channel's calibrated range (what the board sends)."""
    def play(
        self,
        trajectory: BatchResult | InverseStaticsResult | ArrayLike,
        dt_s: float | None = None,
        wait: bool = False,
        allow_unconverged: bool = False,
        *,
        robot: Robot | None = None,
        loads: Loads | None = None,
        dt: float | None = None,
    ) -> int:
        """Sends each row of servo angles (deg) every `dt_s` seconds (required; `dt` is its
        deprecated name). Every row is checked before the first is sent: a result with
        unconverged points is refused (ValueError) unless `allow_unconverged`; one with a
        tendon over its max_tension_n (over_limit) is refused. With `robot`: check_robot, and
        every row's tensions by its statics under `loads` within the tendons' max_tension_n.
        The GIL is released; Ctrl-C stops the stream. Returns the rows sent."""
        ...

_Fault = Literal["silence", "half-reply", "drop-last-byte", "garbage", "closed"]
_Stop = Literal[
    "reached", "cycles-used-up", "tracked", "sensor-dropout", "sensor-timeout", "error-growing",
    "at-servo-limit", "sensor-from-future", "over-tension", "off-path", "outside-workspace", "failed",
    "interrupted",
]
_Sensor = Callable[[], tuple[float, ArrayLike] | ArrayLike | None]

@final
class SimulatedRobot:
    """A robot for closed-loop control without hardware: servo angles through the real board
    protocol's bytes to a simulated Maestro (speed limits from each actuator's
    speed_deg_per_s) or SSC-32, servos with deadband and backlash (deg), the load-aware statics
    of `true_robot` (it needs a backbone) under `loads` (none by default: give gravity to make
    it sag; the keywords gravity_mps2=, tip_force_n=, tip_moment_nmm= are deprecated), and a sensor with noise (sigma per coordinate, mm), latency (control periods),
    dropouts and an offset (mm); a reading arrives latency_cycles periods and latency_s seconds
    after the tip was there. Its clock advances only by `wait`. With dynamics=True the true
    robot moves (Robot.simulate's rod, its damping= ; steps of dt_s, a whole number of ms):
    it lags, overshoots and rings after each command. With friction (the default) the true
    robot's tendons rub on their guides with its own friction coefficients, their history kept
    from one period to the next; friction=False lets them slide freely."""

    def __new__(
        cls,
        true_robot: Robot,
        loads: Loads | None = None,
        sensor_noise_mm: float = 0.1,
        latency_cycles: int = 0,
        latency_s: float = 0.0,
        dropout_probability: float = 0.0,
        sensor_offset_mm: ArrayLike | None = None,
        deadband_deg: float = 0.0,
        backlash_deg: float = 0.0,
        acceleration_deg_per_s2: float | None = None,
        protocol: Literal["maestro", "ssc32"] = "maestro",
        seed: int = 0,
        dynamics: bool = False,
        dt_s: float = 0.001,
        steps_per_segment: int = 6,
        *,
        friction: bool = True,
        gravity_mps2: ArrayLike | None = None,
        tip_force_n: ArrayLike | None = None,
        tip_moment_nmm: ArrayLike | None = None,
    ) -> SimulatedRobot: ...
    def command(self, servo_angles_deg: ArrayLike) -> None:
        """Sends servo angles (deg, tendon order) through the board's bytes; ValueError and
        nothing sent when one is outside its channel's calibrated range."""
    def wait(self, period_s: float) -> None:
        """Lets period_s pass: servos ramp, the statics moves the tip, the sensor reads it."""
    def measure(self) -> tuple[float, NDArray[np.float64]] | None:
        """The newest reading (time_s, tip_mm), or None."""
    @property
    def true_tip_mm(self) -> NDArray[np.float64]:
        """The true tip now (mm)."""
    @property
    def horn_angles_deg(self) -> NDArray[np.float64]:
        """Where the servo horns are now (deg)."""
    @property
    def time_s(self) -> float:
        """The simulation's clock (s)."""
    def target_pulses_us(self) -> NDArray[np.float64]:
        """The pulses (us) the board was last told to put out."""
    def set_sensor_answering(self, answering: bool) -> None:
        """Stops (False) or resumes (True) the sensor."""
    def inject_fault(self, fault: _Fault) -> None:
        """Spoils the board's next reply."""

@final
class ControlRun:
    """What a reach or track run did, cycle by cycle (N cycles). Cycles without a reading have
    NaN in measured_mm and tip_errors_mm and False in has_reading."""

    @property
    def time_s(self) -> NDArray[np.float64]:
        """The robot's clock at each reading (s), (N,)."""
    @property
    def points(self) -> NDArray[np.int64]:
        """Track: each cycle's path point, -1 while approaching the first (reach: all -1)."""
    @property
    def targets_mm(self) -> NDArray[np.float64]:
        """Each cycle's target (mm), (N, 3)."""
    @property
    def measured_mm(self) -> NDArray[np.float64]:
        """Each cycle's reading (mm), (N, 3)."""
    @property
    def has_reading(self) -> NDArray[np.bool_]:
        """Whether each cycle had a reading, (N,)."""
    @property
    def tip_errors_mm(self) -> NDArray[np.float64]:
        """Measured error of each cycle (mm), (N,)."""
    @property
    def true_errors_mm(self) -> NDArray[np.float64] | None:
        """A SimulatedRobot's true error at each reading (mm), (N,); None on a board."""
    @property
    def servo_angles_deg(self) -> NDArray[np.float64]:
        """The command in force before each reading (deg), (N, n_tendons)."""
    @property
    def states(self) -> list[str]:
        """What each cycle did: "moved", "reached", "done" or a hold's reason."""
    @property
    def status(self) -> _Stop:
        """How the run ended."""
    @property
    def message(self) -> str | None:
        """What failed, for "failed" and "outside-workspace"."""
    @property
    def converged(self) -> bool:
        """True when the target was reached or the whole path tracked."""
    @property
    def start_deg(self) -> NDArray[np.float64]:
        """The first command sent (deg)."""
    @property
    def cycles(self) -> int:
        """Number of cycles logged."""
    @property
    def open_loop_error_mm(self) -> float | None:
        """The first cycle's measured error (mm): for reach, the open-loop miss."""
    @property
    def final_error_mm(self) -> float | None:
        """The last measured error (mm)."""
    @property
    def rms_error_mm(self) -> float | None:
        """RMS of the measured errors (mm): over the path's points for track."""
    def write_csv(self, path: str | PathLike[str]) -> None:
        """Writes the log as CSV, one row per cycle."""
    def __len__(self) -> int: ...

@final
class TipController:
    """Resolved-rate damped least squares on the measured tip error, in servo angles, with the
    model's Jacobian (model "cc", or "statics" under `loads`: a dict of tip_force_n,
    tip_moment_nmm, gravity_mps2) or one estimated online (jacobian "broyden"). Steps are
    limited by each servo's speed over period_s and kept inside the servo ranges."""

    def __new__(
        cls,
        model_robot: Robot,
        model: Literal["cc", "statics"] = "cc",
        jacobian: Literal["model", "broyden"] = "model",
        gain: float = 0.5,
        damping_mm: float = 0.1,
        period_s: float = 0.02,
        latency_cycles: int = 0,
        loads: Loads | None = None,
        integral_gain: float = 0.0,
        growth_cycles: int = 5,
        growth_mm: float = 1.0,
        broyden_min_step_deg: float = 1.0,
        relinearize_deg: float = 0.25,
    ) -> TipController: ...
    def reach(
        self,
        robot: SimulatedRobot | Board,
        target_mm: ArrayLike,
        cycles: int = 30,
        tolerance_mm: float = 0.5,
        start_deg: ArrayLike | None = None,
        sensor: _Sensor | None = None,
        feedback: bool = True,
        sensor_timeout_s: float | None = None,
        settle_timeout_s: float = 2.0,
        progress: Callable[[int, float | None, str], object] | None = None,
        confirm_readings: int = 3,
        sensor_noise_mm: float = 0.0,
        rest_mm: float | None = None,
    ) -> ControlRun:
        """Open-loop start, then one correction per period until the tip is confirmed within
        tolerance_mm: "reached" needs confirm_readings readings of the tip after the servos
        arrived at the command, whose mean is within tolerance_mm less 2.8 sensor_noise_mm /
        sqrt(confirm_readings) (mm; with the sensor's noise given, about 95 % confidence). On a
        Board, `sensor` returns None, (time.monotonic() when the tip was there, [x, y, z]) or
        [x, y, z] (mm, taken as now); a reading older than sensor_timeout_s (default: the
        latency plus 1.5 periods), or stamped in the future, stops the robot. On a robot that
        rings after its servos stop, rest_mm (mm) makes each correction wait until
        confirm_readings successive readings agree within it (up to settle_timeout_s)."""
    def track(
        self,
        robot: SimulatedRobot | Board,
        points_mm: ArrayLike,
        planned_deg: ArrayLike | None = None,
        cycles: int = 30,
        tolerance_mm: float = 0.5,
        sensor: _Sensor | None = None,
        feedback: bool = True,
        sensor_timeout_s: float | None = None,
        settle_timeout_s: float = 2.0,
        progress: Callable[[int, float | None, str], object] | None = None,
        track_tolerance_mm: float = 5.0,
        confirm_readings: int = 3,
        sensor_noise_mm: float = 0.0,
    ) -> ControlRun:
        """Approach the first point, then one point per period: the plan plus feedback.
        "tracked" when every point's reading is within track_tolerance_mm (mm), else
        "off-path" (not converged)."""
    def step(
        self, target_mm: ArrayLike, measured_mm: ArrayLike | None, servo_angles_deg: ArrayLike
    ) -> ControlStep:
        """One cycle by hand: the next command (moved) or the reason the controller holds."""

@final
class ControlStep:
    """What one TipController.step decided. Unpacking it as (angles, state), what step
    returned before, still works with a DeprecationWarning."""

    @property
    def servo_angles_deg(self) -> NDArray[np.float64] | None:
        """The next command (deg), (n_tendons,); None when the controller holds."""
    @property
    def moved(self) -> bool:
        """True when the controller moved (a command to send)."""
    @property
    def state(
        self,
    ) -> Literal["moved", "sensor-dropout", "error-growing", "at-servo-limit", "sensor-timeout", "sensor-from-future", "over-tension"]:
        """"moved", or why the controller holds."""
    def __iter__(self) -> Iterator[NDArray[np.float64] | None | str]:
        """Deprecated: unpacks into (servo_angles_deg, state)."""
