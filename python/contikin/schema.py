"""The robot description's schema, as the robot files (TOML/JSON) hold it, for type checkers.

``Robot.segments`` returns a list of :class:`Segment`; ``Robot(...)`` takes those or the
:class:`SegmentShorthand`. Lengths in mm, angles in rad, servo angles in deg.
"""

from __future__ import annotations

from typing import Literal, TypedDict

from numpy.typing import ArrayLike

__all__ = ["Actuator", "Tendon", "Segment", "SegmentShorthand"]


class _ActuatorRequired(TypedDict):
    pulley_radius_mm: float
    neutral_deg: float
    min_deg: float
    max_deg: float


class Actuator(_ActuatorRequired, total=False):
    """The servo and pulley of one tendon (paper eq. 8): pulley radius (mm), the servo angle
    at the straight robot (deg), its range (deg), which way it turns to shorten the tendon
    (``"normal"`` when left out) and its speed (deg/s, the MG996R's when left out)."""

    direction: Literal["normal", "reversed"]
    speed_deg_per_s: float


class Tendon(TypedDict):
    """One tendon: its hole's angle around the axis (rad) and its servo."""

    hole_angle_rad: float
    actuator: Actuator


class Segment(TypedDict):
    """One segment as the robot files hold it (what ``Robot.segments`` returns)."""

    length_mm: float
    tendon_radius_mm: float
    bend_limit_rad: float
    tendons: list[Tendon]


class SegmentShorthand(TypedDict):
    """A segment whose tendons all use the robot-wide actuator of ``Robot(...)``."""

    length_mm: float
    tendon_radius_mm: float
    bend_limit_rad: float
    hole_angles_rad: ArrayLike
