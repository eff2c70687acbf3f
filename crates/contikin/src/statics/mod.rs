//! Load-aware statics: the Cosserat rod with tendons of Rucker & Webster (IEEE T-RO 2011).
//!
//! Where the constant-curvature model is geometry only, this one balances forces: each
//! segment's backbone is an elastic rod (bending, torsion, extension and shear, with the
//! [`Stiffness`] of its [`Backbone`]), loaded by its own weight, a tip force and moment, and
//! its tendons. A tendon of segment k runs through segments 0…k at its own hole radius and
//! angle (straight routing, parallel to the backbone), loads the rod along the way by the
//! distributed force and moment of its curved path, and pulls on segment k's end disk with its
//! tension.
//!
//! - [`rod`]: the equations, per point of the backbone (the state, its derivative, the
//!   tendon path lengths) and at the segment ends (the tendons that end there).
//! - [`shooting`]: the boundary-value problem: integrate from the base with a guessed base
//!   force and moment, and correct the guess until the tip is in equilibrium.
//! - [`displacement`]: displacement control, the tensions found with the shape (each tendon
//!   taut or slack).
//! - [`inverse`]: the tendon commands that put the loaded tip on a target.
//! - [`newton`]: the quasi-Newton solver and the load continuation both use.
//! - [`friction`]: Coulomb friction between the tendons and their guides, and the history
//!   (stick, slip, reversals) it gives the tensions along each tendon.
//! - [`limits`]: the tendons' rated loads checked on servo commands ([`TensionGuard`]).
//! - [`solver`]: forward and inverse statics as objects built once from their checked
//!   options ([`ForwardStatics`], [`InverseStatics`], behind [`WarmSolver`]): the way in.
//!
//! Units: mm, N, N·mm, N·mm² (bending), MPa (= N/mm²) for moduli; masses in g, gravity in
//! m/s² (1 g · 1 m/s² = 1e-3 N).
//!
//! One simplification, shared with the published reference implementation (tdcr-modeling's
//! `CosseratRodModel`, Rao et al. 2021): at a segment end, a tendon that runs on into the next
//! segment changes direction with the jump in the rod's strains but exerts no point force on
//! the disk for it; only the tendons that end there do.
//!
//! With friction (a tendon's `friction_coefficient` > 0) a tendon's tension varies along it:
//! `tensions_n` are then the servo ends' tensions, the rod's equations take each point's own
//! (from its wrap angle, integrated with the state), friction adds the tangential force
//! τ′·t to the backbone's load, and a compliant tendon stretches by its varying tension.

mod displacement;
mod friction;
pub(crate) mod integrator;
mod inverse;
mod limits;
mod linear;
pub(crate) mod newton;
pub(crate) mod rod;
mod sensitivity;
mod shooting;
mod solver;
mod stability;

pub use friction::{FrictionState, MAX_FRICTION_COEFFICIENT, MAX_REVERSALS, TensionProfile};
pub use inverse::{InverseStaticsOptions, InverseStaticsResult, MAX_PRETENSION_N};
pub use limits::TensionGuard;
pub use rod::Rod;
pub use sensitivity::Linearization;
pub(crate) use shooting::Differences;
pub use shooting::{
    MAX_STEPS_PER_SEGMENT, StaticsOptions, StaticsResult, StaticsStatus, WarmStart,
};
pub use solver::{ForwardStatics, InverseStatics, TendonCommand, WarmSolver};
pub use stability::Stability;

use core::f64::consts::PI;

use crate::Error;

/// The backbone's stiffness (per segment): bending EI and torsion GJ (N·mm²), extension EA
/// and shear GA (N). Straight and unstrained at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Stiffness {
    /// EI, about either bending axis (N·mm²).
    pub bending_nmm2: f64,
    /// GJ, about the backbone's axis (N·mm²).
    pub torsional_nmm2: f64,
    /// EA (N).
    pub axial_n: f64,
    /// GA, in either shear direction (N).
    pub shear_n: f64,
}

impl Stiffness {
    /// A solid round rod of `radius_mm` of an isotropic material: EI = E·πr⁴/4, GJ = 2·G·I,
    /// EA = E·πr², GA = G·πr², with G = E/(2(1 + ν)).
    ///
    /// # Examples
    /// ```
    /// // The tdcr-modeling robot's NiTi backbone: E = 60 GPa, ν = 0.3, r = 0.5 mm.
    /// let k = contikin::Stiffness::round_rod(60e3, 0.3, 0.5)?;
    /// assert!((k.bending_nmm2 - 60e3 * core::f64::consts::PI * 0.5f64.powi(4) / 4.0).abs() < 1e-9);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn round_rod(
        youngs_modulus_mpa: f64,
        poisson_ratio: f64,
        radius_mm: f64,
    ) -> Result<Self, Error> {
        let bad = |name, value, min, max| Error::BadOption {
            name,
            value,
            min,
            max,
        };
        if !(youngs_modulus_mpa.is_finite() && youngs_modulus_mpa > 0.0) {
            return Err(bad(
                "youngs_modulus_mpa",
                youngs_modulus_mpa,
                0.0,
                f64::INFINITY,
            ));
        }
        if !(poisson_ratio > -1.0 && poisson_ratio < 0.5) {
            return Err(bad("poisson_ratio", poisson_ratio, -1.0, 0.5));
        }
        if !(radius_mm.is_finite() && radius_mm > 0.0) {
            return Err(bad("radius_mm", radius_mm, 0.0, f64::INFINITY));
        }
        let shear_modulus = youngs_modulus_mpa / (2.0 * (1.0 + poisson_ratio));
        let area = PI * radius_mm * radius_mm;
        let inertia = area * radius_mm * radius_mm / 4.0;
        Ok(Self {
            bending_nmm2: youngs_modulus_mpa * inertia,
            torsional_nmm2: 2.0 * shear_modulus * inertia,
            axial_n: youngs_modulus_mpa * area,
            shear_n: shear_modulus * area,
        })
    }

    /// Checks that every value is finite and > 0; `segment` names the segment in the error
    /// ([`ROBOT_WIDE`](crate::ROBOT_WIDE): the robot-wide backbone).
    pub fn validate(&self, segment: usize) -> Result<(), Error> {
        for (field, value) in [
            ("bending_stiffness_nmm2", self.bending_nmm2),
            ("torsional_stiffness_nmm2", self.torsional_nmm2),
            ("axial_stiffness_n", self.axial_n),
            ("shear_stiffness_n", self.shear_n),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::OutOfRange {
                    segment,
                    field,
                    value,
                    min: f64::MIN_POSITIVE,
                    max: f64::INFINITY,
                });
            }
        }
        Ok(())
    }
}

/// A backbone's stiffness as a robot file gives it (`[backbone]` for the whole robot, or a
/// segment's own `backbone`): a solid round rod of one material (`youngs_modulus_mpa`,
/// `poisson_ratio`, `radius_mm`), or the four stiffnesses measured (`bending_stiffness_nmm2`,
/// `torsional_stiffness_nmm2`, `axial_stiffness_n`, `shear_stiffness_n`) — for a spring
/// backbone like the paper's, whose effective stiffness is not the wire's.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct BackboneDescription {
    /// Young's modulus E (MPa = N/mm²) of a round rod.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub youngs_modulus_mpa: Option<f64>,
    /// Poisson's ratio ν of a round rod.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub poisson_ratio: Option<f64>,
    /// Radius of a round rod (mm).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub radius_mm: Option<f64>,
    /// EI (N·mm²), given directly.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub bending_stiffness_nmm2: Option<f64>,
    /// GJ (N·mm²), given directly.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub torsional_stiffness_nmm2: Option<f64>,
    /// EA (N), given directly.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub axial_stiffness_n: Option<f64>,
    /// GA (N), given directly.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub shear_stiffness_n: Option<f64>,
}

impl BackboneDescription {
    /// A spring backbone assumed for the paper's robot, whose stiffness the paper does not
    /// give: EI = 5e4 N·mm², GJ = 4e4 N·mm², EA = 2e4 N, GA = 1e4 N. What `contikin demo`,
    /// the benchmarks and the closed-loop tests put the paper's robot on; an assumption, not
    /// a measurement (calibrate `bending_stiffness` for one).
    pub const ASSUMED_PAPER_SPRING: Self = Self {
        youngs_modulus_mpa: None,
        poisson_ratio: None,
        radius_mm: None,
        bending_stiffness_nmm2: Some(5e4),
        torsional_stiffness_nmm2: Some(4e4),
        axial_stiffness_n: Some(2e4),
        shear_stiffness_n: Some(1e4),
    };

    /// A round rod of one material (E in MPa, ν, radius in mm).
    pub const fn round_rod(youngs_modulus_mpa: f64, poisson_ratio: f64, radius_mm: f64) -> Self {
        Self {
            youngs_modulus_mpa: Some(youngs_modulus_mpa),
            poisson_ratio: Some(poisson_ratio),
            radius_mm: Some(radius_mm),
            bending_stiffness_nmm2: None,
            torsional_stiffness_nmm2: None,
            axial_stiffness_n: None,
            shear_stiffness_n: None,
        }
    }

    /// The stiffness this describes; `segment` names the segment in the error. Either all
    /// three material fields or all four stiffnesses, not a mix.
    pub fn stiffness(&self, segment: usize) -> Result<Stiffness, Error> {
        let bad = |reason| Error::Backbone { segment, reason };
        let material = [self.youngs_modulus_mpa, self.poisson_ratio, self.radius_mm];
        let direct = [
            self.bending_stiffness_nmm2,
            self.torsional_stiffness_nmm2,
            self.axial_stiffness_n,
            self.shear_stiffness_n,
        ];
        let given = |v: &[Option<f64>]| v.iter().filter(|x| x.is_some()).count();
        match (given(&material), given(&direct)) {
            (3, 0) => {
                let [e, nu, r] = material.map(|v| v.unwrap_or_default());
                Stiffness::round_rod(e, nu, r).map_err(|_| {
                    bad("youngs_modulus_mpa and radius_mm must be finite and > 0, poisson_ratio in (-1, 0.5)")
                })
            }
            (0, 4) => {
                let [bending_nmm2, torsional_nmm2, axial_n, shear_n] =
                    direct.map(|v| v.unwrap_or_default());
                let k = Stiffness {
                    bending_nmm2,
                    torsional_nmm2,
                    axial_n,
                    shear_n,
                };
                k.validate(segment)?;
                Ok(k)
            }
            (0, 0) => Err(bad(NO_BACKBONE)),
            (m, 0) if m > 0 => Err(bad(
                "a round rod needs all of youngs_modulus_mpa, poisson_ratio and radius_mm",
            )),
            (0, _) => Err(bad(
                "given directly, the stiffness needs all of bending_stiffness_nmm2, torsional_stiffness_nmm2, axial_stiffness_n and shear_stiffness_n",
            )),
            _ => Err(bad(
                "give a round rod's material (youngs_modulus_mpa, poisson_ratio, radius_mm) or the four stiffnesses, not both",
            )),
        }
    }
}

/// What a robot without a backbone stiffness is told: which parameters to give.
pub(crate) const NO_BACKBONE: &str = "no backbone stiffness: the statics need youngs_modulus_mpa, poisson_ratio and radius_mm (a round rod), or bending_stiffness_nmm2, torsional_stiffness_nmm2, axial_stiffness_n and shear_stiffness_n (measured), in the robot's [backbone] or the segment's own";

/// One segment's backbone for the statics: its stiffness and its mass, spread evenly along it
/// (disks included).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Backbone {
    /// The rod's stiffness.
    pub stiffness: Stiffness,
    /// The segment's mass (g); 0 for a weightless rod.
    pub mass_g: f64,
}

/// What loads the robot besides its tendons: a tip force and moment (base frame) and gravity.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Loads {
    /// Force on the tip (N, base frame).
    pub tip_force_n: nalgebra::Vector3<f64>,
    /// Moment on the tip (N·mm, base frame).
    pub tip_moment_nmm: nalgebra::Vector3<f64>,
    /// Gravity (m/s², base frame), e.g. (0, 0, −9.81) for a robot pointing up.
    pub gravity_mps2: nalgebra::Vector3<f64>,
}

/// Newtons per gram under 1 m/s² (1 g · 1 m/s² = 1e-3 N).
const GRAM_MPS2_TO_N: f64 = 1e-3;

impl Loads {
    /// The weight (N, base frame) of `mass_g` (g) under this gravity.
    pub(crate) fn weight_n(&self, mass_g: f64) -> nalgebra::Vector3<f64> {
        self.gravity_mps2 * (mass_g * GRAM_MPS2_TO_N)
    }

    /// Every load times `share`.
    pub(crate) fn scaled(&self, share: f64) -> Self {
        Self {
            tip_force_n: self.tip_force_n * share,
            tip_moment_nmm: self.tip_moment_nmm * share,
            gravity_mps2: self.gravity_mps2 * share,
        }
    }
}
