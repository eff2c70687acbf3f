//! The Cosserat rod with tendons: the backbone state, its derivative along the arc length, and
//! the point loads where tendons end.
//!
//! The state at arc length s is the position p (mm), the rotation R (body → base), and the
//! strains v (extension and shear, 1 at rest along the body z axis) and u (bending and torsion,
//! rad/mm), all in the body frame. The internal force and moment (base frame) are
//! n = R·Kse·(v − e₃) and m = R·Kbt·u. Rucker & Webster's equilibrium with tendon i at body
//! offset rᵢ (straight routing), tension τᵢ and path tangent wᵢ = v + u × rᵢ gives, at every
//! s, the 6 × 6 linear system
//!
//! ```text
//! [Kse + A   G     ] [v′]   [d]      Aᵢ = (τᵢ/‖wᵢ‖)(I − tᵢtᵢᵀ), tᵢ = wᵢ/‖wᵢ‖
//! [B         Kbt + H] [u′] = [c]      G = −Σ Aᵢr̂ᵢ, B = Σ r̂ᵢAᵢ, H = −Σ r̂ᵢAᵢr̂ᵢ
//!                                     a = Σ Aᵢ(u × wᵢ), b = Σ rᵢ × Aᵢ(u × wᵢ)
//! d = −u × Kse(v − e₃) − Rᵀf − a,    c = −u × Kbt·u − v × Kse(v − e₃) − b
//! ```
//!
//! with f the distributed force (the weight, N/mm); p′ = R·v and R′ = R·û.

use nalgebra::{Matrix3, Matrix6, SVector, Vector3, Vector6};

use super::friction::{FrictionState, TensionProfile};
use super::newton;
use super::{Backbone, StaticsResult, Stiffness};
use crate::{Error, MAX_POINT_MASSES, MAX_TENDONS, Robot};

/// Size of the integrated state: p (3), R (9, by columns), v (3), u (3).
pub(crate) const STATE: usize = 18;

/// The integrated state, flat: p, R by columns, v, u.
pub(crate) type State = SVector<f64, STATE>;

/// The skew matrix x̂ with x̂·y = x × y.
pub(crate) fn hat(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// One segment of the rod.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct RodSegment {
    /// Arc length (mm).
    pub length_mm: f64,
    /// Kse = diag(GA, GA, EA) (N).
    pub kse: Vector3<f64>,
    /// Kbt = diag(EI, EI, GJ) (N·mm²).
    pub kbt: Vector3<f64>,
    /// Mass per length (g/mm).
    pub mass_per_mm: f64,
    /// The point mass at its end (g).
    pub end_mass_g: f64,
    /// Point masses along it: (arc length from its base in mm, mass in g), by arc length;
    /// the first `point_mass_count`.
    pub point_masses: [(f64, f64); MAX_POINT_MASSES],
    /// How many of `point_masses` there are.
    pub point_mass_count: usize,
}

impl RodSegment {
    /// The segment's whole mass (g): spread, at its end and at its points.
    pub fn mass_g(&self) -> f64 {
        let points: f64 = self.masses().iter().map(|m| m.1).sum();
        self.mass_per_mm * self.length_mm + self.end_mass_g + points
    }

    /// The point masses along the segment, by arc length.
    pub fn masses(&self) -> &[(f64, f64)] {
        &self.point_masses[..self.point_mass_count]
    }
}

/// A stretch of a segment up to its next point mass (or its end), integrated in equal steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Span {
    /// Integration steps over it.
    pub steps: usize,
    /// Their length (mm).
    pub step_mm: f64,
    /// The point mass (g) at its end, inside the segment; `None` for the last span.
    pub mass_at_end_g: Option<f64>,
}

impl RodSegment {
    /// The segment in spans between its point masses (one span without any), each with its
    /// share of `steps` (at least one when it has a length). A mass at the segment's very end
    /// sits on its end disk ([`mass_on_end_disk_g`](Self::mass_on_end_disk_g)), not here.
    pub fn spans(&self, steps: usize) -> heapless::Vec<Span, { MAX_POINT_MASSES + 1 }> {
        let all = self.masses();
        let inside = all.iter().take_while(|m| m.0 < self.length_mm).count();
        let masses = &all[..inside];
        let mut out = heapless::Vec::new();
        let mut from = 0.0;
        for span in 0..=masses.len() {
            let (to, mass_at_end_g) = masses
                .get(span)
                .map_or((self.length_mm, None), |m| (m.0, Some(m.1)));
            let length = to - from;
            let count = if masses.is_empty() {
                steps
            } else if length > 0.0 {
                (libm::round(length / self.length_mm * steps as f64) as usize).max(1)
            } else {
                0
            };
            let step_mm = if count > 0 {
                length / count as f64
            } else {
                0.0
            };
            // Capacity: at most MAX_POINT_MASSES masses, one span more.
            let _ = out.push(Span {
                steps: count,
                step_mm,
                mass_at_end_g,
            });
            from = to;
        }
        out
    }

    /// The mass on the segment's end disk (g): its end mass and any point mass at its very
    /// end.
    pub fn mass_on_end_disk_g(&self) -> f64 {
        let all = self.masses();
        let inside = all.iter().take_while(|m| m.0 < self.length_mm).count();
        self.end_mass_g + all[inside..].iter().map(|m| m.1).sum::<f64>()
    }
}

/// One tendon of the rod.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct RodTendon {
    /// Offset from the backbone in the body frame (mm), constant (straight routing).
    pub offset: Vector3<f64>,
    /// The segment at whose end it is tied (it runs through every segment up to it).
    pub last_segment: usize,
    /// Its path length on the straight rod (mm): the lengths of the segments it runs through.
    pub straight_mm: f64,
    /// Its stretch per newton, 1/EA (1/N; 0 for an inextensible tendon).
    pub compliance_per_n: f64,
    /// Its rated load (N; infinite without one).
    pub max_tension_n: f64,
    /// Its friction coefficient μ with the guides (0: frictionless).
    pub friction_coefficient: f64,
    /// Its tension profile after the last solve ([`Rod::with_history`]), which friction
    /// makes the next one depend on; `None`: pulled from rest.
    pub history: Option<TensionProfile>,
}

/// A robot's backbone and tendons as a Cosserat rod: the robot's geometry (lengths, tendon
/// holes) with a [`Backbone`] per segment.
#[derive(Clone, Debug, PartialEq)]
pub struct Rod<const N: usize> {
    pub(crate) segments: [RodSegment; N],
    pub(crate) tendons: heapless::Vec<RodTendon, MAX_TENDONS>,
    /// Whether a tendon that runs on past a disk where the strains jump loads the disk
    /// where it turns ([`Rod::turn_loads`]); false only in [`Rod::as_published`].
    pub(crate) turn_loads: bool,
}

/// The derivative of the state and of every active tendon's path length at one point.
pub(crate) struct Derivative {
    pub state: State,
    /// d(path length)/ds of each tendon (1 at rest), robot order; 0 for tendons not in the
    /// segment.
    pub path_rates: [f64; MAX_TENDONS],
}

impl Rod<2> {
    /// The rod of [`Robot::tdcr_modeling`], the published reference's robot.
    pub fn tdcr_modeling() -> Self {
        Self::from_robot(&Robot::tdcr_modeling()).expect("the preset has a backbone")
    }
}

impl<const N: usize> Rod<N> {
    /// The rod of `robot` with `backbones[i]` for segment i. A segment's tendons are at its
    /// `tendon_radius_mm` and hole angles, in the frame where the constant-curvature model
    /// measures them (x towards ψ = 0, z along the backbone).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Backbone, Robot, Rod, Stiffness};
    /// let backbone = Backbone { stiffness: Stiffness::round_rod(60e3, 0.3, 0.5)?, mass_g: 0.0 };
    /// let rod = Rod::new(&Robot::paper(), [backbone; 2])?;
    /// assert_eq!(rod.n_tendons(), 6);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn new(robot: &Robot<N>, backbones: [Backbone; N]) -> Result<Self, Error> {
        let mut segments = [RodSegment {
            length_mm: 0.0,
            kse: Vector3::zeros(),
            kbt: Vector3::zeros(),
            mass_per_mm: 0.0,
            end_mass_g: 0.0,
            point_masses: [(0.0, 0.0); MAX_POINT_MASSES],
            point_mass_count: 0,
        }; N];
        for (i, ((out, s), b)) in segments
            .iter_mut()
            .zip(robot.segments())
            .zip(&backbones)
            .enumerate()
        {
            b.stiffness.validate(i)?;
            if !(b.mass_g >= 0.0 && b.mass_g <= crate::MAX_COORDINATE_MM) {
                return Err(Error::OutOfRange {
                    segment: i,
                    field: "mass_g",
                    value: b.mass_g,
                    min: 0.0,
                    max: crate::MAX_COORDINATE_MM,
                });
            }
            let Stiffness {
                bending_nmm2,
                torsional_nmm2,
                axial_n,
                shear_n,
            } = b.stiffness;
            *out = RodSegment {
                length_mm: s.length_mm,
                kse: Vector3::new(shear_n, shear_n, axial_n),
                kbt: Vector3::new(bending_nmm2, bending_nmm2, torsional_nmm2),
                mass_per_mm: b.mass_g / s.length_mm,
                end_mass_g: s.end_mass_g,
                point_masses: {
                    let mut p = [(0.0, 0.0); MAX_POINT_MASSES];
                    for (slot, m) in p.iter_mut().zip(&s.point_masses) {
                        *slot = (m.at_mm, m.mass_g);
                    }
                    p[..s.point_masses.len()].sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
                    p
                },
                point_mass_count: s.point_masses.len(),
            };
        }
        let mut tendons = heapless::Vec::new();
        for (k, s) in robot.segments().iter().enumerate() {
            for t in &s.tendons {
                let (sin, cos) = libm::sincos(t.hole_angle_rad);
                let offset = Vector3::new(cos, sin, 0.0) * s.tendon_radius_mm;
                // Capacity: the robot has at most MAX_TENDONS tendons.
                let straight_mm = robot.segments()[..=k].iter().map(|s| s.length_mm).sum();
                let _ = tendons.push(RodTendon {
                    offset,
                    last_segment: k,
                    straight_mm,
                    compliance_per_n: t.stiffness_n.map_or(0.0, |ea| 1.0 / ea),
                    max_tension_n: t.max_tension_n.unwrap_or(f64::INFINITY),
                    friction_coefficient: t.friction_coefficient,
                    history: None,
                });
            }
        }
        Ok(Self {
            segments,
            tendons,
            turn_loads: true,
        })
    }

    /// The rod a robot's description gives: each segment's own backbone or the robot's, and
    /// each segment's `mass_g`. A segment with neither backbone is an error saying which
    /// parameters to give.
    pub fn from_robot(robot: &Robot<N>) -> Result<Self, Error> {
        let mut backbones = [Backbone {
            stiffness: Stiffness {
                bending_nmm2: 0.0,
                torsional_nmm2: 0.0,
                axial_n: 0.0,
                shear_n: 0.0,
            },
            mass_g: 0.0,
        }; N];
        for (i, (b, s)) in backbones.iter_mut().zip(robot.segments()).enumerate() {
            let description =
                s.backbone
                    .as_ref()
                    .or(robot.backbone_description())
                    .ok_or(Error::Backbone {
                        segment: i,
                        reason: super::NO_BACKBONE,
                    })?;
            *b = Backbone {
                stiffness: description.stiffness(i)?,
                mass_g: s.mass_g,
            };
        }
        Self::new(robot, backbones)
    }

    /// This rod as Rucker & Webster's model was published (IEEE T-RO 27(6), 2011) and as
    /// tdcr-modeling implements it: a tendon that runs on past a disk where the rod's strains
    /// jump (a segment's end, where other tendons are tied; a point mass) turns there without
    /// loading it. That leaves the tendon out of balance by τ·(t⁺ − t⁻) and the model not
    /// conservative: on two NiTi segments bent and twisted by their tendons under a 0.07 N
    /// tip force, the tendons' compliance is asymmetric by 3.5e-4 of its size, and
    /// Maxwell–Betti's reciprocity between tip force and tension fails by as much (with the
    /// turns' loads: 8e-7, test `tip_and_tendons_are_reciprocal`); the stability verdict's
    /// theory assumes a symmetric one. For comparisons with those references; the default rod
    /// ([`turn_loads`](Self::turn_loads)) has the turns' loads.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Rod, StaticsOptions};
    /// let (rod, o) = (Rod::tdcr_modeling(), StaticsOptions::default());
    /// let tensions = [3.67, 0.0, 0.0, 0.0, 0.0, 4.66];
    /// let loads = Loads { tip_force_n: [0.096, 0.098, -0.1].into(), ..Loads::default() };
    /// let balanced = rod.solve(&tensions, &loads, None, &o)?;
    /// let published = rod.as_published().solve(&tensions, &loads, None, &o)?;
    /// // A twisted, curled robot: its tendons turn at the middle disk by 2e-3 rad.
    /// assert!((balanced.tip_mm - published.tip_mm).norm() > 1.0);
    /// assert!(!rod.as_published().turn_loads() && rod.turn_loads());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn as_published(&self) -> Self {
        Self {
            turn_loads: false,
            ..self.clone()
        }
    }

    /// Whether a tendon loads the disks where it turns (true but for
    /// [`as_published`](Self::as_published)): where the rod's strains jump, at a segment's
    /// end or a point mass, the path of every tendon running on turns from t⁻ to t⁺ (its
    /// hole's tangent just before and just past the disk), and the disk carries τ·(t⁺ − t⁻)
    /// at the hole, as a string turning over a guide loads it. The strains past the disk
    /// depend on that load: the two are solved together.
    pub fn turn_loads(&self) -> bool {
        self.turn_loads
    }

    /// Number of tendons, robot order.
    pub fn n_tendons(&self) -> usize {
        self.tendons.len()
    }

    /// Whether some tendon has friction with its guides: then each tendon's tension varies
    /// along it, and a solve depends on the one before ([`with_history`](Self::with_history)).
    pub fn has_friction(&self) -> bool {
        self.tendons.iter().any(|t| t.friction_coefficient > 0.0)
    }

    /// This rod with the tendons' tension profiles `previous` left (its
    /// [`friction`](StaticsResult::friction)): the next solve's tendons stick where their
    /// servo ends did not move and slide from there where they did, so that a sequence of
    /// commands, each solved with the history of the last, traces friction's hysteresis.
    /// Without friction, or a `previous` from a rod without it, the rod is returned as it is
    /// (tendons pulled from rest).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Robot, RobotDescription, Rod, StaticsOptions};
    /// let mut d = RobotDescription::from(Robot::tdcr_modeling());
    /// for t in &mut d.segments[0].tendons {
    ///     t.friction_coefficient = 0.2;
    /// }
    /// let rod = Rod::from_robot(&Robot::<2>::try_from(d)?)?;
    /// let (options, loads) = (StaticsOptions::default(), Loads::default());
    /// let pull = |t: f64| [t, 0.0, 0.0, 0.0, 0.0, 0.0];
    /// let up = rod.solve(&pull(3.0), &loads, None, &options)?;
    /// // Pulled to 3 N, then let out to 2 N: the release stops part of the way in, and
    /// // the tendon's far end keeps more than a pull to 2 N from rest would leave there.
    /// let down = rod.with_history(&up).solve(&pull(2.0), &loads, Some(&up), &options)?;
    /// let fresh = rod.solve(&pull(2.0), &loads, None, &options)?;
    /// let far = |r: &contikin::StaticsResult| r.friction.as_ref().unwrap().distal_tensions_n[0];
    /// assert!(far(&down) > far(&fresh));
    /// assert!(down.tip_mm.x.abs() > fresh.tip_mm.x.abs());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn with_history(&self, previous: &StaticsResult) -> Self {
        match &previous.friction {
            Some(state) => self.with_friction_state(state),
            None => self.clone(),
        }
    }

    /// [`with_history`](Self::with_history) from the friction part of a result alone (a
    /// `state` of another tendon count is ignored).
    pub fn with_friction_state(&self, state: &FrictionState) -> Self {
        let mut out = self.clone();
        if state.profiles.len() == out.tendons.len() {
            for (t, p) in out.tendons.iter_mut().zip(&state.profiles) {
                t.history = Some(p.clone());
            }
        }
        out
    }

    /// Each tendon's tension profile for servo-end tensions `tensions_n` (N) after its
    /// history ([`TensionProfile::next`]), robot order.
    pub(crate) fn profiles(
        &self,
        tensions_n: &[f64],
    ) -> heapless::Vec<TensionProfile, MAX_TENDONS> {
        self.tendons
            .iter()
            .zip(tensions_n)
            .map(|(t, &tau)| TensionProfile::next(t.history.as_ref(), tau, t.friction_coefficient))
            .collect()
    }

    /// Total arc length (mm).
    pub fn length_mm(&self) -> f64 {
        self.segments.iter().map(|s| s.length_mm).sum()
    }

    /// The tendons acting along segment `segment`, with their tensions (N), robot order.
    pub(crate) fn active<'t>(
        &'t self,
        segment: usize,
        tensions_n: &'t [f64],
    ) -> impl Iterator<Item = (usize, &'t RodTendon, f64)> + 't {
        self.tendons
            .iter()
            .zip(tensions_n)
            .enumerate()
            .filter(move |(_, (t, _))| t.last_segment >= segment)
            .map(|(i, (t, &tau))| (i, t, tau))
    }

    /// The state's derivative along segment `segment` (distributed force `weight_n_per_mm`,
    /// base frame), and every active tendon's path-length rate ‖wᵢ‖.
    pub(crate) fn derivative(
        &self,
        segment: usize,
        y: &State,
        tensions_n: &[f64],
        weight_n_per_mm: &Vector3<f64>,
    ) -> Derivative {
        let s = &self.segments[segment];
        let r = rotation(y);
        let v = Vector3::new(y[12], y[13], y[14]);
        let u = Vector3::new(y[15], y[16], y[17]);
        let t = self.tendon_coupling(segment, &v, &u, tensions_n);
        let strain = v - Vector3::z();
        let kse_strain = s.kse.component_mul(&strain);
        let kbt_u = s.kbt.component_mul(&u);
        let d = -u.cross(&kse_strain) - r.transpose() * weight_n_per_mm - t.a_vec;
        let c = -u.cross(&kbt_u) - v.cross(&kse_strain) - t.b_vec;
        let p = Matrix3::from_diagonal(&s.kse) + t.a_sum;
        let q = Matrix3::from_diagonal(&s.kbt) + t.h_sum;
        let dvu = solve_strain_rates(&p, &t.g_sum, &q, &d, &c);
        let mut out: State = frame_rates(&r, &v, &u);
        out.fixed_rows_mut::<6>(12).copy_from(&dvu);
        Derivative {
            state: out,
            path_rates: t.path_rates,
        }
    }

    /// The state's derivative along segment `segment` with friction: each active tendon's
    /// tension from stretch `pieces[i]` of its `profiles[i]` at its wrap angle `psi_rad[i]`,
    /// the friction force τ′·t it
    /// rubs on the guides with (τ′ = dτ/dψ · ψ′, ψ′ the turning rate of its path), and the
    /// rates of its wrap angle (ψ′, rad/mm) and of its unstretched length (mm/mm).
    ///
    /// The friction force depends on the strain rates through the path's turning: found by
    /// [`FRICTION_PASSES`] fixed-point passes, each solving the strain-rate system again with
    /// the last pass's friction (a fixed count keeps the shot a smooth function of the
    /// unknowns, for the Newton steps).
    pub(crate) fn derivative_with_friction(
        &self,
        segment: usize,
        y: &State,
        psi_rad: &[f64; MAX_TENDONS],
        (profiles, pieces): (&[TensionProfile], &[usize; MAX_TENDONS]),
        weight_n_per_mm: &Vector3<f64>,
    ) -> FrictionDerivative {
        let s = &self.segments[segment];
        let r = rotation(y);
        let v = Vector3::new(y[12], y[13], y[14]);
        let u = Vector3::new(y[15], y[16], y[17]);
        let mut local = [0.0; MAX_TENDONS];
        let mut per_rad = [0.0; MAX_TENDONS];
        for (i, (t, profile)) in self.tendons.iter().zip(profiles).enumerate() {
            if t.last_segment >= segment {
                (local[i], per_rad[i]) = profile.on_piece(pieces[i], psi_rad[i]);
            }
        }
        let n = self.n_tendons();
        let t = self.tendon_coupling(segment, &v, &u, &local[..n]);
        let kse_strain = s.kse.component_mul(&(v - Vector3::z()));
        let kbt_u = s.kbt.component_mul(&u);
        let d = -u.cross(&kse_strain) - r.transpose() * weight_n_per_mm - t.a_vec;
        let c = -u.cross(&kbt_u) - v.cross(&kse_strain) - t.b_vec;
        let p = Matrix3::from_diagonal(&s.kse) + t.a_sum;
        let q = Matrix3::from_diagonal(&s.kbt) + t.h_sum;
        // One factorisation for every pass (only the right-hand side changes).
        let blocks = StrainRateBlocks::new(&p, &t.g_sum, &q);
        let solve = |d: &Vector3<f64>, c: &Vector3<f64>| match &blocks {
            Some(b) => b.solve(d, c),
            None => solve_strain_rates(&p, &t.g_sum, &q, d, c),
        };
        let mut dvu = solve(&d, &c);
        // Per active tendon, what the passes share: its tangent t, 1/‖w‖ and u × w.
        let mut paths = [(Vector3::zeros(), 0.0, Vector3::zeros()); MAX_TENDONS];
        for (i, tendon) in self.tendons.iter().enumerate() {
            if tendon.last_segment >= segment {
                let w = v + u.cross(&tendon.offset);
                let inv = 1.0 / t.path_rates[i];
                paths[i] = (w * inv, inv, u.cross(&w));
            }
        }
        // The path's turning rate: the normal part of d(w/‖w‖)/ds in the rotating frame.
        let turning_of = |i: usize, dv: &Vector3<f64>, du: &Vector3<f64>| {
            let (tangent, inv, uw) = &paths[i];
            let bend = uw + dv + du.cross(&self.tendons[i].offset);
            (bend - tangent * tangent.dot(&bend)).norm() * inv
        };
        let rubbing = |i: usize| self.tendons[i].last_segment >= segment && per_rad[i] != 0.0;
        for _ in 0..FRICTION_PASSES {
            let dv = Vector3::new(dvu[0], dvu[1], dvu[2]);
            let du = Vector3::new(dvu[3], dvu[4], dvu[5]);
            let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
            for i in (0..self.n_tendons()).filter(|&i| rubbing(i)) {
                let rub = paths[i].0 * (per_rad[i] * turning_of(i, &dv, &du));
                force += rub;
                moment += self.tendons[i].offset.cross(&rub);
            }
            if force == Vector3::zeros() {
                break;
            }
            dvu = solve(&(d - force), &(c - moment));
        }
        let dv = Vector3::new(dvu[0], dvu[1], dvu[2]);
        let du = Vector3::new(dvu[3], dvu[4], dvu[5]);
        let mut turning = [0.0; MAX_TENDONS];
        for (i, tendon) in self.tendons.iter().enumerate() {
            if tendon.last_segment >= segment {
                turning[i] = turning_of(i, &dv, &du);
            }
        }
        let mut state: State = frame_rates(&r, &v, &u);
        state.fixed_rows_mut::<6>(12).copy_from(&dvu);
        let mut unstretched_rates = [0.0; MAX_TENDONS];
        for (i, tendon) in self.tendons.iter().enumerate() {
            unstretched_rates[i] = t.path_rates[i] / (1.0 + local[i] * tendon.compliance_per_n);
        }
        FrictionDerivative {
            state,
            turning_rates: turning,
            unstretched_rates,
        }
    }

    /// The tendons' share of the strain-rate system at a point of `segment` with strains
    /// `v`, `u` (body frame) and `tensions_n`: the blocks A, G, H and vectors a, b of the
    /// module's equations, summed over the tendons active there, with each one's path-length
    /// rate ‖wᵢ‖.
    pub(crate) fn tendon_coupling(
        &self,
        segment: usize,
        v: &Vector3<f64>,
        u: &Vector3<f64>,
        tensions_n: &[f64],
    ) -> TendonCoupling {
        let mut out = TendonCoupling {
            a_sum: Matrix3::zeros(),
            g_sum: Matrix3::zeros(),
            h_sum: Matrix3::zeros(),
            a_vec: Vector3::zeros(),
            b_vec: Vector3::zeros(),
            path_rates: [0.0; MAX_TENDONS],
        };
        for (i, tendon, tau) in self.active(segment, tensions_n) {
            let ri = &tendon.offset;
            let w = v + u.cross(ri);
            let norm = w.norm();
            out.path_rates[i] = norm;
            if tau == 0.0 {
                continue;
            }
            // With α = τ/‖w‖ and c = r × t, in outer products instead of 3 × 3 products:
            // Aᵢ = α(I − ttᵀ), Aᵢr̂ = α(r̂ + t·cᵀ), r̂Aᵢr̂ = α(r̂² + c·cᵀ), r̂² = rrᵀ − ‖r‖²I.
            let t = w / norm;
            let alpha = tau / norm;
            let c = ri.cross(&t);
            let rh = hat(ri);
            let t_ct = t * c.transpose();
            out.a_sum += (Matrix3::identity() - t * t.transpose()) * alpha;
            out.g_sum -= (rh + t_ct) * alpha;
            let rr = ri * ri.transpose() - Matrix3::identity() * ri.norm_squared();
            out.h_sum -= (rr + c * c.transpose()) * alpha;
            // Aᵢ(u × w) = α((u × w) − t·(t·(u × w)))
            let uw = u.cross(&w);
            let ai_uw = (uw - t * t.dot(&uw)) * alpha;
            out.a_vec += ai_uw;
            out.b_vec += ri.cross(&ai_uw);
        }
        out
    }

    /// The force (N) and moment about the backbone point (N·mm), base frame, with which the
    /// tendons tied at the end of `segment` pull on its end disk: −τᵢ along each one's tangent.
    pub(crate) fn end_loads(
        &self,
        segment: usize,
        y: &State,
        tensions_n: &[f64],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (force, moment) = self.tendon_pull(y, tensions_n, |last| last == segment);
        (-force, -moment)
    }

    /// The wrench the rod and its tendons carry together across a cut at `y` in `segment`
    /// (N, N·mm, base frame): the rod's internal wrench plus the pull of every tendon that runs
    /// through the cut, τᵢ along its tangent. It is what a tip there would have to be held
    /// with were the tendons tied at the cut: the stability check's wrench.
    pub(crate) fn carried_wrench(
        &self,
        segment: usize,
        y: &State,
        tensions_n: &[f64],
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (n, m) = self.wrench(segment, y);
        let (pull, moment) = self.tendon_pull(y, tensions_n, |last| last >= segment);
        (n + pull, m + moment)
    }

    /// The pull τᵢ along its tangent at `y` (N) of each tendon whose last segment passes
    /// `ends`, summed, and its moment about the backbone point (N·mm), base frame.
    fn tendon_pull(
        &self,
        y: &State,
        tensions_n: &[f64],
        ends: impl Fn(usize) -> bool,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let r = rotation(y);
        let v = Vector3::new(y[12], y[13], y[14]);
        let u = Vector3::new(y[15], y[16], y[17]);
        let mut force = Vector3::zeros();
        let mut moment = Vector3::zeros();
        for (t, &tau) in self.tendons.iter().zip(tensions_n) {
            if !ends(t.last_segment) || tau == 0.0 {
                continue;
            }
            let w = r * (v + u.cross(&t.offset));
            let pull = w * (tau / w.norm());
            force += pull;
            moment += (r * t.offset).cross(&pull);
        }
        (force, moment)
    }

    /// The loads (force in N, moment about the backbone point in N·mm, base frame) on a disk
    /// where the strains jump from `before` to `after` ([`turn_loads`](Self::turn_loads)):
    /// τᵢ·(tᵢ⁺ − tᵢ⁻) at the hole of every tendon `i` with `runs_on(i)`; zero without turn
    /// loads.
    pub(crate) fn turn_load(
        &self,
        (before, after): (&State, &State),
        tensions_n: &[f64],
        runs_on: impl Fn(usize) -> bool,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (mut force, mut moment) = (Vector3::zeros(), Vector3::zeros());
        if !self.turn_loads {
            return (force, moment);
        }
        let tangent = |y: &State, offset: &Vector3<f64>| {
            let v = Vector3::new(y[12], y[13], y[14]);
            let u = Vector3::new(y[15], y[16], y[17]);
            let w = rotation(y) * (v + u.cross(offset));
            w / w.norm()
        };
        let r = rotation(after);
        for (i, (t, &tau)) in self.tendons.iter().zip(tensions_n).enumerate() {
            if tau == 0.0 || !runs_on(i) {
                continue;
            }
            let turn = (tangent(after, &t.offset) - tangent(before, &t.offset)) * tau;
            force += turn;
            moment += (r * t.offset).cross(&turn);
        }
        (force, moment)
    }

    /// Carries the state `y` (just before a disk) past it: its internal wrench becomes
    /// (`n`, `m`) less the disk's [`turn_load`](Self::turn_load), the strains set from it by
    /// `set` (the statics' [`set_wrench`](Self::set_wrench) or the dynamics' own). The turn
    /// depends on the strains past the disk, which depend on its load: the load L solves
    /// L = turn(L) by Newton's method (its Jacobian by forward differences, at most
    /// [`TURN_ITERATIONS`] steps), not by passes of the map, which diverge where τ·r²
    /// outgrows the torsional stiffness (three 140 N tendons at 22 mm on the assumed paper
    /// spring: a pass multiplies the error by about 5).
    pub(crate) fn across_disk<Y: Copy>(
        &self,
        y: &mut Y,
        static_part: impl Fn(&Y) -> State,
        (n, m): (Vector3<f64>, Vector3<f64>),
        (tensions_n, runs_on): (&[f64], impl Fn(usize) -> bool),
        set: impl Fn(&mut Y, &Vector3<f64>, &Vector3<f64>),
    ) {
        let before = static_part(y);
        let start = *y;
        let past = |load: &Vector6<f64>| {
            let mut z = start;
            set(
                &mut z,
                &(n - load.fixed_rows::<3>(0)),
                &(m - load.fixed_rows::<3>(3)),
            );
            let (force, moment) = self.turn_load((&before, &static_part(&z)), tensions_n, &runs_on);
            (
                z,
                Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z),
            )
        };
        let mut load = Vector6::zeros();
        let (mut z, mut turn) = past(&load);
        // Without turn loads (or tensions to turn) the load is zero: nothing to solve.
        if turn != Vector6::zeros() {
            // Steps scaled by the wrench: N for the force, N·mm for the moment.
            let scale = [1.0 + n.norm(), 1.0 + m.norm()];
            for _ in 0..TURN_ITERATIONS {
                let gap = load - turn;
                if newton::largest(&gap) <= TURN_TOLERANCE * (scale[0] + scale[1]) {
                    break;
                }
                let mut jacobian = Matrix6::identity();
                for c in 0..6 {
                    let h = newton::FD_STEP * (scale[c / 3] + load[c].abs());
                    let mut moved = load;
                    moved[c] += h;
                    let (_, t) = past(&moved);
                    jacobian.set_column(c, &(Vector6::ith(c, 1.0) - (t - turn) / h));
                }
                let Some(step) = jacobian.lu().solve(&-gap) else {
                    break;
                };
                load += step;
                (z, turn) = past(&load);
            }
        }
        *y = z;
    }

    /// The internal force n = R·Kse·(v − e₃) (N) and moment m = R·Kbt·u (N·mm) in the base
    /// frame, in segment `segment`.
    pub(crate) fn wrench(&self, segment: usize, y: &State) -> (Vector3<f64>, Vector3<f64>) {
        let s = &self.segments[segment];
        let r = rotation(y);
        let v = Vector3::new(y[12], y[13], y[14]);
        let u = Vector3::new(y[15], y[16], y[17]);
        (
            r * s.kse.component_mul(&(v - Vector3::z())),
            r * s.kbt.component_mul(&u),
        )
    }

    /// Sets the strains of `y` in segment `segment` from a base-frame force n (N) and moment
    /// m (N·mm): v = e₃ + Kse⁻¹Rᵀn, u = Kbt⁻¹Rᵀm.
    pub(crate) fn set_wrench(
        &self,
        segment: usize,
        y: &mut State,
        n: &Vector3<f64>,
        m: &Vector3<f64>,
    ) {
        let s = &self.segments[segment];
        let rt = rotation(y).transpose();
        let v = Vector3::z() + (rt * n).component_div(&s.kse);
        let u = (rt * m).component_div(&s.kbt);
        y.fixed_rows_mut::<3>(12).copy_from(&v);
        y.fixed_rows_mut::<3>(15).copy_from(&u);
    }
}

/// Newton steps at most of a disk's [`Rod::turn_load`] ([`Rod::across_disk`]): it is
/// nearly linear in itself, and one or two steps reached [`TURN_TOLERANCE`] on every disk of
/// the paper robot's solves under its weight and of the twisted tdcr-modeling cases (195
/// disk crossings with a turn, 2026-12-18).
pub(crate) const TURN_ITERATIONS: usize = 4;

/// A disk's turn load is solved to this share of the wrench across it.
pub(crate) const TURN_TOLERANCE: f64 = 1e-14;

/// Fixed-point passes of the friction force in [`Rod::derivative_with_friction`] after the
/// first solve. The force is tangential, and moves the turning it depends on only to second
/// order: on the tdcr-modeling robot at μ = 0.5 (3 N and 1.5 N, 48 steps a segment) one
/// pass and eight put the tip within 1e-12 mm of each other, none 4.3 mm off (2026-12-18).
pub(crate) const FRICTION_PASSES: usize = 1;

/// The derivative of the state with friction, and of each tendon's wrap angle and unstretched
/// length ([`Rod::derivative_with_friction`]).
pub(crate) struct FrictionDerivative {
    pub state: State,
    /// dψ/ds of each tendon (rad/mm), robot order; 0 for tendons not in the segment.
    pub turning_rates: [f64; MAX_TENDONS],
    /// d(unstretched length)/ds of each tendon, ‖w‖/(1 + τ/EA); 0 where inactive.
    pub unstretched_rates: [f64; MAX_TENDONS],
}

/// The tendons' terms of the strain-rate system at one point ([`Rod::tendon_coupling`]).
pub(crate) struct TendonCoupling {
    /// Σ Aᵢ.
    pub a_sum: Matrix3<f64>,
    /// G = −Σ Aᵢr̂ᵢ.
    pub g_sum: Matrix3<f64>,
    /// H = −Σ r̂ᵢAᵢr̂ᵢ.
    pub h_sum: Matrix3<f64>,
    /// a = Σ Aᵢ(u × wᵢ).
    pub a_vec: Vector3<f64>,
    /// b = Σ rᵢ × Aᵢ(u × wᵢ).
    pub b_vec: Vector3<f64>,
    /// Each tendon's path-length rate ‖wᵢ‖ (1 at rest), robot order; 0 where inactive.
    pub path_rates: [f64; MAX_TENDONS],
}

/// The strain rates (v′, u′) from the symmetric system [p g; gᵀ q]·[v′; u′] = [d; c].
/// It is positive definite for tensions ≥ 0 (Kse, Kbt and Σ Wᵢ Aᵢ Wᵢᵀ ⪰ 0): block
/// elimination through its two 3 × 3 blocks. With a negative tension, which only the
/// active-set rounds of displacement control try, it can lose definiteness: LU on the whole
/// system then, and NaN (reported as not converged) only if that fails too.
pub(crate) fn solve_strain_rates(
    p: &Matrix3<f64>,
    g: &Matrix3<f64>,
    q: &Matrix3<f64>,
    d: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Vector6<f64> {
    match solve_blocks(p, g, q, d, c) {
        Some(x) => x,
        None => {
            let mut m = Matrix6::zeros();
            m.fixed_view_mut::<3, 3>(0, 0).copy_from(p);
            m.fixed_view_mut::<3, 3>(0, 3).copy_from(g);
            m.fixed_view_mut::<3, 3>(3, 0).copy_from(&g.transpose());
            m.fixed_view_mut::<3, 3>(3, 3).copy_from(q);
            let rhs = Vector6::new(d.x, d.y, d.z, c.x, c.y, c.z);
            m.lu()
                .solve(&rhs)
                .unwrap_or_else(|| Vector6::repeat(f64::NAN))
        }
    }
}

/// Solves the symmetric system [p g; gᵀ q]·[x; y] = [d; c] (3 × 3 blocks) by block
/// elimination: y from the Schur complement q − gᵀp⁻¹g, then x = p⁻¹(d − g·y), with both
/// inverses in closed form. Written out because nalgebra's generic 6 × 6 Cholesky was 60 % of
/// a shot's time (perf, 2026-12-13); this takes two divisions and no square root. `None` when
/// either block is not safely positive definite (then the caller pivots).
fn solve_blocks(
    p: &Matrix3<f64>,
    g: &Matrix3<f64>,
    q: &Matrix3<f64>,
    d: &Vector3<f64>,
    c: &Vector3<f64>,
) -> Option<Vector6<f64>> {
    Some(StrainRateBlocks::new(p, g, q)?.solve(d, c))
}

/// The block elimination of [`solve_blocks`] factored once, for several right-hand sides.
struct StrainRateBlocks {
    p_inv: Matrix3<f64>,
    pg: Matrix3<f64>,
    gt: Matrix3<f64>,
    schur_inv: Matrix3<f64>,
}

impl StrainRateBlocks {
    /// `None` when either block is not safely positive definite.
    fn new(p: &Matrix3<f64>, g: &Matrix3<f64>, q: &Matrix3<f64>) -> Option<Self> {
        let p_inv = spd_inverse(p)?;
        let pg = p_inv * g;
        let gt = g.transpose();
        let schur_inv = spd_inverse(&(q - gt * pg))?;
        Some(Self {
            p_inv,
            pg,
            gt,
            schur_inv,
        })
    }

    fn solve(&self, d: &Vector3<f64>, c: &Vector3<f64>) -> Vector6<f64> {
        let pd = self.p_inv * d;
        let y = self.schur_inv * (c - self.gt * pd);
        let x = pd - self.pg * y;
        Vector6::new(x.x, x.y, x.z, y.x, y.y, y.z)
    }
}

/// Determinant of a positive definite matrix below this share of its diagonal's product
/// (Hadamard's bound: it is at most that product) counts as too near singular for a closed-form
/// inverse.
const MIN_DETERMINANT_SHARE: f64 = 1e-9;

/// The inverse of a symmetric 3 × 3 matrix by cofactors, or `None` unless its diagonal is
/// positive and its determinant is a safe share of the diagonal's product (every positive
/// definite matrix that is not nearly singular passes).
fn spd_inverse(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let (a, b, c) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
    let (e, f, i) = (m[(1, 1)], m[(2, 1)], m[(2, 2)]);
    let c00 = e * i - f * f;
    let c01 = c * f - b * i;
    let c02 = b * f - c * e;
    let det = a * c00 + b * c01 + c * c02;
    let diagonal = a * e * i;
    if !(a > 0.0 && e > 0.0 && i > 0.0 && det > MIN_DETERMINANT_SHARE * diagonal) {
        return None;
    }
    let c11 = a * i - c * c;
    let c12 = b * c - a * f;
    let c22 = a * e - b * b;
    let inv = 1.0 / det;
    Some(Matrix3::new(c00, c01, c02, c01, c11, c12, c02, c12, c22) * inv)
}

/// A state's derivative with only its frame's rates filled in: p′ = R·v and R′ = R·û (the
/// strain rates, rows 12 on, are the caller's).
pub(crate) fn frame_rates<const M: usize>(
    r: &Matrix3<f64>,
    v: &Vector3<f64>,
    u: &Vector3<f64>,
) -> SVector<f64, M> {
    let mut out = SVector::<f64, M>::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&(r * v));
    let dr = r * hat(u);
    for col in 0..3 {
        out.fixed_rows_mut::<3>(3 + 3 * col)
            .copy_from(&dr.column(col));
    }
    out
}

/// The rotation R of a state (its columns are stored in order).
pub(crate) fn rotation(y: &State) -> Matrix3<f64> {
    Matrix3::from_column_slice(&y.as_slice()[3..12])
}

/// Moves a state's R back onto the rotations: two Newton steps of the polar decomposition,
/// R ← R·(3I − RᵀR)/2, each of which squares the distance from orthogonality (a segment's
/// integration leaves R within about 1e-12 of it, a strongly twisted one within 1e-4).
pub(crate) fn reorthonormalize(y: &mut State) {
    let mut r = rotation(y);
    for _ in 0..2 {
        r = r * (Matrix3::identity() * 3.0 - r.transpose() * r) * 0.5;
    }
    y.as_mut_slice()[3..12].copy_from_slice(r.as_slice());
}

/// The position p (mm) of a state.
pub(crate) fn position(y: &State) -> Vector3<f64> {
    Vector3::new(y[0], y[1], y[2])
}

/// The state at the base: at the origin, R = I, the rest zero (the wrench is set after).
pub(crate) fn base_state() -> State {
    let mut y = State::zeros();
    y.as_mut_slice()[3..12].copy_from_slice(Matrix3::<f64>::identity().as_slice());
    y
}

/// The curvature u (rad/mm, body frame) of a state.
pub(crate) fn curvature(y: &State) -> Vector3<f64> {
    Vector3::new(y[15], y[16], y[17])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The block elimination agrees with a pivoted LU of the whole system on symmetric
    /// positive definite systems of the rod's scales (stiff extension blocks, softer bending
    /// blocks, tendon coupling), and declines an indefinite one.
    #[test]
    fn block_elimination_matches_lu_and_declines_indefinite_systems() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..200 {
            let f = Matrix6::from_fn(|_, _| next());
            let scales = Vector6::new(2e4, 2e4, 5e4, 3e3, 3e3, 2e3);
            // Σ = D + F·Fᵀ·c: positive definite, with off-diagonal blocks of tendon size.
            let m = Matrix6::from_diagonal(&scales) + f * f.transpose() * 400.0;
            let rhs = Vector6::from_fn(|_, _| next() * 10.0);
            let p = m.fixed_view::<3, 3>(0, 0).into_owned();
            let g = m.fixed_view::<3, 3>(0, 3).into_owned();
            let q = m.fixed_view::<3, 3>(3, 3).into_owned();
            let d = rhs.fixed_rows::<3>(0).into_owned();
            let c = rhs.fixed_rows::<3>(3).into_owned();
            let blocks = solve_blocks(&p, &g, &q, &d, &c).expect("positive definite");
            let lu = m.lu().solve(&rhs).expect("invertible");
            assert!(
                (blocks - lu).norm() <= 1e-12 * lu.norm(),
                "{blocks} vs {lu}"
            );
        }
        let indefinite = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0));
        let zero = Matrix3::zeros();
        let v = Vector3::new(1.0, 2.0, 3.0);
        assert!(solve_blocks(&indefinite, &zero, &Matrix3::identity(), &v, &v).is_none());
        assert!(solve_blocks(&Matrix3::identity(), &zero, &indefinite, &v, &v).is_none());
    }
}
