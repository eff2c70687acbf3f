//! The Cosserat rod with tendons in time, semi-discretised by BDF-α: at one time step, an
//! ODE in arc length per point whose time derivatives are c0·z + z_h (z_h the point's
//! history).
//!
//! The state adds to the statics' (p, R, v, u) the body-frame linear velocity q (mm/s) and
//! angular velocity ω (rad/s). With the Kelvin–Voigt constitutive law
//! n_b = Kse(v − e₃) + Bse·v_t, m_b = Kbt·u + Bbt·u_t, the balance of momentum in the body
//! frame (Till, Aloi & Rucker 2019, eqs. 10–13, with Rucker & Webster's tendon terms) is the
//! statics' 6 × 6 system with
//!
//! ```text
//! Kse → Kse + c0·Bse,  Kbt → Kbt + c0·Bbt,
//! d += ρA(ω × q + q_t) + C·q∘|q| − Bse·v_sh,   c += ρJ·ω_t + ω × ρJ·ω − Bbt·u_sh
//! ```
//!
//! and the compatibility of the velocities, q′ = v_t − u × q + ω × v, ω′ = u_t − u × ω.
//!
//! Units: mass per length ρA in g/mm (= kg/m), so that ρA·(mm/s²) is 1e-6 N/mm; ρJ in g·mm,
//! ρJ·(rad/s²) is 1e-6 N; the drag C in kg/m² (SI), C·(mm/s)² is 1e-9 N/mm.

use nalgebra::{Matrix3, SVector, Vector3};

use crate::Rod;
use crate::statics::rod::{RodSegment, frame_rates, solve_strain_rates};
use crate::{Damping, MAX_TENDONS};

/// Size of the dynamic state: p (3), R (9, by columns), v (3), u (3), q (3), ω (3). Its
/// first 18 entries are laid out as the statics' state.
pub(crate) const STATE: usize = 24;

/// The dynamic state, flat.
pub(crate) type State = SVector<f64, STATE>;

/// Size of the time-differentiated variables z = (v, u, q, ω, v′, u′).
pub(crate) const TIMED: usize = 18;

/// The time-differentiated variables at one point.
pub(crate) type Timed = SVector<f64, TIMED>;

/// g/mm · mm/s² (and g·mm · rad/s²) to N/mm (and N).
pub(crate) const INERTIA_TO_N: f64 = 1e-6;

/// kg/m² · (mm/s)² to N/mm.
const DRAG_TO_N_PER_MM: f64 = 1e-9;

/// The part of the statics' state (p, R, v, u) of a dynamic one.
pub(crate) fn static_part(y: &State) -> crate::statics::rod::State {
    y.fixed_rows::<18>(0).into_owned()
}

/// Writes the statics' part back into a dynamic state (after reorthonormalisation or a
/// strain change).
pub(crate) fn set_static_part(y: &mut State, part: &crate::statics::rod::State) {
    y.fixed_rows_mut::<18>(0).copy_from(part);
}

fn triple<const M: usize>(x: &SVector<f64, M>, at: usize) -> Vector3<f64> {
    Vector3::new(x[at], x[at + 1], x[at + 2])
}

/// The constants of one segment in time: its mass and rotational inertia per length and the
/// damping, with c0 folded in.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SegmentInertia {
    /// ρA (g/mm).
    pub mass_per_mm: f64,
    /// ρJ (g·mm): ρA·(I, I, 2I)/A with I/A = EI/EA, exact for a solid round rod.
    pub rotational: Vector3<f64>,
    /// Bse (N·s), the same in every direction.
    pub bse: f64,
    /// Bbt (N·mm²·s), the same about every axis.
    pub bbt: f64,
    /// C (kg/m²).
    pub drag: f64,
}

impl SegmentInertia {
    pub fn new(segment: &RodSegment, damping: &Damping) -> Self {
        let gyration_mm2 = segment.kbt.x / segment.kse.z;
        Self {
            mass_per_mm: segment.mass_per_mm,
            rotational: Vector3::new(gyration_mm2, gyration_mm2, 2.0 * gyration_mm2)
                * segment.mass_per_mm,
            bse: damping.shear_extension_ns,
            bbt: damping.bending_torsion_nmm2s,
            drag: damping.drag_kg_per_m2,
        }
    }
}

/// The derivative of one point of the rod at one time step: the state's rate along the arc,
/// the time-differentiated variables there (to be kept as the point's history), and the
/// tendons' path-length rates.
pub(crate) struct PointRates {
    pub state: State,
    pub timed: Timed,
    pub path_rates: [f64; MAX_TENDONS],
}

impl<const N: usize> Rod<N> {
    /// The rate along the arc of `y` in `segment` at one time step: `c0` (1/s) and the
    /// point's `history` z_h (c0 = 0 with a zero history: the statics, the rod at rest),
    /// the distributed weight `weight_n_per_mm` (base frame).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn point_rates(
        &self,
        segment: usize,
        inertia: &SegmentInertia,
        y: &State,
        tensions_n: &[f64],
        weight_n_per_mm: &Vector3<f64>,
        c0: f64,
        history: &Timed,
    ) -> PointRates {
        let s = &self.segments[segment];
        let r = Matrix3::from_column_slice(&y.as_slice()[3..12]);
        let v = triple(y, 12);
        let u = triple(y, 15);
        let q = triple(y, 18);
        let w = triple(y, 21);
        let v_t = v * c0 + triple(history, 0);
        let u_t = u * c0 + triple(history, 3);
        let q_t = q * c0 + triple(history, 6);
        let w_t = w * c0 + triple(history, 9);
        let nb = s.kse.component_mul(&(v - Vector3::z())) + v_t * inertia.bse;
        let mb = s.kbt.component_mul(&u) + u_t * inertia.bbt;
        let t = self.tendon_coupling(segment, &v, &u, tensions_n);
        let drag = q.component_mul(&q.abs()) * (inertia.drag * DRAG_TO_N_PER_MM);
        let linear = (w.cross(&q) + q_t) * (inertia.mass_per_mm * INERTIA_TO_N) + drag;
        let jw = inertia.rotational.component_mul(&w);
        let angular = (w.cross(&jw) + inertia.rotational.component_mul(&w_t)) * INERTIA_TO_N;
        let d = -t.a_vec + linear
            - r.transpose() * weight_n_per_mm
            - u.cross(&nb)
            - triple(history, 12) * inertia.bse;
        let c =
            -t.b_vec + angular - v.cross(&nb) - u.cross(&mb) - triple(history, 15) * inertia.bbt;
        let p = Matrix3::from_diagonal(&s.kse.add_scalar(c0 * inertia.bse)) + t.a_sum;
        let qm = Matrix3::from_diagonal(&s.kbt.add_scalar(c0 * inertia.bbt)) + t.h_sum;
        let dvu = solve_strain_rates(&p, &t.g_sum, &qm, &d, &c);
        let v_s = triple(&dvu, 0);
        let u_s = triple(&dvu, 3);
        let q_s = v_t - u.cross(&q) + w.cross(&v);
        let w_s = u_t - u.cross(&w);
        let mut state: State = frame_rates(&r, &v, &u);
        state.fixed_rows_mut::<3>(12).copy_from(&v_s);
        state.fixed_rows_mut::<3>(15).copy_from(&u_s);
        state.fixed_rows_mut::<3>(18).copy_from(&q_s);
        state.fixed_rows_mut::<3>(21).copy_from(&w_s);
        PointRates {
            state,
            timed: timed_of(y, &v_s, &u_s),
            path_rates: t.path_rates,
        }
    }

    /// The internal force (N) and moment (N·mm), base frame, at `y` in `segment` with the
    /// damping's share: n = R(Kse(v − e₃) + Bse·v_t), m = R(Kbt·u + Bbt·u_t).
    pub(crate) fn dynamic_wrench(
        &self,
        segment: usize,
        inertia: &SegmentInertia,
        y: &State,
        c0: f64,
        history: &Timed,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let s = &self.segments[segment];
        let r = Matrix3::from_column_slice(&y.as_slice()[3..12]);
        let v = triple(y, 12);
        let u = triple(y, 15);
        let nb =
            s.kse.component_mul(&(v - Vector3::z())) + (v * c0 + triple(history, 0)) * inertia.bse;
        let mb = s.kbt.component_mul(&u) + (u * c0 + triple(history, 3)) * inertia.bbt;
        (r * nb, r * mb)
    }

    /// Sets the strains of `y` in `segment` from a base-frame force `n` (N) and moment `m`
    /// (N·mm), the inverse of [`dynamic_wrench`](Self::dynamic_wrench):
    /// v = (Kse + c0·Bse)⁻¹(Rᵀn + Kse·e₃ − Bse·v_h), u = (Kbt + c0·Bbt)⁻¹(Rᵀm − Bbt·u_h).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn set_dynamic_wrench(
        &self,
        segment: usize,
        inertia: &SegmentInertia,
        y: &mut State,
        n: &Vector3<f64>,
        m: &Vector3<f64>,
        c0: f64,
        history: &Timed,
    ) {
        let s = &self.segments[segment];
        let rt = Matrix3::from_column_slice(&y.as_slice()[3..12]).transpose();
        let v = (rt * n + s.kse.component_mul(&Vector3::z()) - triple(history, 0) * inertia.bse)
            .component_div(&s.kse.add_scalar(c0 * inertia.bse));
        let u = (rt * m - triple(history, 3) * inertia.bbt)
            .component_div(&s.kbt.add_scalar(c0 * inertia.bbt));
        y.fixed_rows_mut::<3>(12).copy_from(&v);
        y.fixed_rows_mut::<3>(15).copy_from(&u);
    }
}

/// The time-differentiated variables of `y` with the strain rates `v_s`, `u_s`.
pub(crate) fn timed_of(y: &State, v_s: &Vector3<f64>, u_s: &Vector3<f64>) -> Timed {
    let mut z = Timed::zeros();
    z.fixed_rows_mut::<12>(0).copy_from(&y.fixed_rows::<12>(12));
    z.fixed_rows_mut::<3>(12).copy_from(v_s);
    z.fixed_rows_mut::<3>(15).copy_from(u_s);
    z
}

/// The acceleration (mm/s², base frame) of the point at `y` whose history is `history`:
/// R(q_t + ω × q).
pub(crate) fn acceleration(y: &State, c0: f64, history: &Timed) -> Vector3<f64> {
    let r = Matrix3::from_column_slice(&y.as_slice()[3..12]);
    let q = triple(y, 18);
    let w = triple(y, 21);
    r * (q * c0 + triple(history, 6) + w.cross(&q))
}

/// The velocity (mm/s, base frame) of the point at `y`: R·q.
pub(crate) fn velocity(y: &State) -> Vector3<f64> {
    Matrix3::from_column_slice(&y.as_slice()[3..12]) * triple(y, 18)
}
