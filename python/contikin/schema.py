"""The robot description's schema, as the robot files (TOML/JSON) hold it, for type checkers.

``Robot.segments`` returns a list of :class:`Segment`; ``Robot(...)`` takes those or the
:class:`SegmentShorthand`. Lengths in mm, angles in rad, servo angles in deg.
"""

from __future__ import annotations

from typing import Literal, TypedDict

from numpy.typing import ArrayLike

__all__ = ["Actuator", "Tendon", "BackboneDescription", "Damping", "Segment", "SegmentShorthand", "Loads"]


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


class _TendonRequired(TypedDict):
    hole_angle_rad: float
    actuator: Actuator


class Tendon(_TendonRequired, total=False):
    """One tendon: its hole's angle around the axis (rad), its servo, for the statics its
    axial stiffness EA (N; inextensible when left out), and its rated load max_tension_n (N;
    none when left out; needs a backbone): results flag tensions above it, and Board.play,
    contikin send and the controller refuse commands that would exceed it."""

    stiffness_n: float
    max_tension_n: float


class BackboneDescription(TypedDict, total=False):
    """A backbone's stiffness for the statics: a round rod's material (all of
    youngs_modulus_mpa in MPa, poisson_ratio, radius_mm) or the four stiffnesses measured
    (bending and torsional in N mm^2, axial and shear in N)."""

    youngs_modulus_mpa: float
    poisson_ratio: float
    radius_mm: float
    bending_stiffness_nmm2: float
    torsional_stiffness_nmm2: float
    axial_stiffness_n: float
    shear_stiffness_n: float


class Damping(TypedDict, total=False):
    """The damping of the robot's motion, for the dynamics (a robot file's ``[damping]``;
    each 0 when left out): Kelvin-Voigt strain-rate damping of bending and torsion
    (N mm^2 s, Till's B_bt), of shear and extension (N s, B_se), and square-law air drag
    (kg/m^2, SI: N/m of rod per (m/s)^2)."""

    bending_torsion_nmm2s: float
    shear_extension_ns: float
    drag_kg_per_m2: float


class PointMass(TypedDict):
    """A point mass along a segment: a disk or an instrument at ``at_mm`` from the segment's
    base (mm), of ``mass_g`` (g)."""

    at_mm: float
    mass_g: float


class _SegmentRequired(TypedDict):
    length_mm: float
    tendon_radius_mm: float
    bend_limit_rad: float


class Segment(_SegmentRequired, total=False):
    """One segment as the robot files hold it (what ``Robot.segments`` returns): its tendons,
    its mass (g, 0 when left out), the point mass at its end (g: its end disk, on the last
    segment the tip tool), point masses along it (up to 8) and its own backbone when it
    differs from the robot's."""

    tendons: list[Tendon]
    mass_g: float
    end_mass_g: float
    point_masses: list[PointMass]
    backbone: BackboneDescription


class SegmentShorthand(_SegmentRequired, total=False):
    """A segment whose tendons all use the robot-wide actuator of ``Robot(...)`` (in a robot
    file: the segment's ``actuator`` or the file's ``[actuator]``)."""

    hole_angles_rad: ArrayLike
    mass_g: float
    end_mass_g: float
    point_masses: list[PointMass]
    backbone: BackboneDescription


class Loads(TypedDict, total=False):
    """The loads of the load-aware model (``loads=`` of every function that takes them), base
    frame; each (3,), or (N, 3) where a function solves N rows. A missing one is zero (gravity
    too)."""

    tip_force_n: ArrayLike
    """Force on the tip (N)."""
    tip_moment_nmm: ArrayLike
    """Moment on the tip (N mm)."""
    gravity_mps2: ArrayLike
    """Gravity (m/s^2) on each segment's mass_g; (0, 0, -9.81) for a robot pointing up."""
