//! The straight rod's linear response: how far each tendon is shortened by small tensions and
//! loads (Euler–Bernoulli bending plus axial compression, no shape change), and the linear
//! complementarity problem that displacement control poses on it: the cold start of
//! displacement control, which tendons are taut and at what tensions.

use nalgebra::{SMatrix, SVector, Vector3};

use super::Loads;
use super::newton::solve_leading;
use crate::{MAX_TENDONS, Rod};

/// Point forces standing in for each segment's distributed weight (at the midpoints of equal
/// parts): a start guess needs no more.
const WEIGHT_POINTS: usize = 8;

/// Principal pivots of the complementarity solve before it gives up (it ends in a handful on a
/// positive definite compliance).
const MAX_PIVOTS: usize = 64;

/// Tendon shortenings (mm) that are linear in the tensions: s = C·τ + s₀.
pub(super) struct StraightResponse {
    /// C (mm/N): the shortening of tendon j per newton of tendon i, robot order.
    pub compliance: SMatrix<f64, MAX_TENDONS, MAX_TENDONS>,
    /// s₀ (mm): the shortenings the tip load and the weight cause with no tension.
    pub offset: SVector<f64, MAX_TENDONS>,
}

impl<const N: usize> Rod<N> {
    /// The [`StraightResponse`] of the straight rod under `loads`. A tendon at offset rᵢ
    /// pulling with τᵢ bends every segment it runs through by the moment τᵢ·(ẑ × rᵢ) and
    /// compresses it by τᵢ; tendon j's path then shortens by
    /// Σₖ Lₖ·τᵢ·(rᵢ·rⱼ/EIₖ + 1/EAₖ) over the segments both run through (plus its own stretch
    /// τⱼ·ℓⱼ/EAⱼ, which its servo also takes up). A force F at height z bends the rod below it
    /// by (z − s)·(ẑ × F), shortening tendon j by ∫(z − s)(F·rⱼ)/EI ds, and stretches it by
    /// F_z/EA; a tip moment M by −(M × rⱼ)_z/EI per mm.
    pub(super) fn straight_response(&self, loads: &Loads) -> StraightResponse {
        let mut compliance = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::zeros();
        let mut offset = SVector::<f64, MAX_TENDONS>::zeros();
        // Segment k spans [starts[k], starts[k] + length).
        let mut starts = [0.0; N];
        let mut z = 0.0;
        for (start, s) in starts.iter_mut().zip(&self.segments) {
            *start = z;
            z += s.length_mm;
        }
        let total = z;
        for (i, ti) in self.tendons.iter().enumerate() {
            for (j, tj) in self.tendons.iter().enumerate() {
                let shared = ti.last_segment.min(tj.last_segment);
                compliance[(j, i)] = self.segments[..=shared]
                    .iter()
                    .map(|s| s.length_mm * (ti.offset.dot(&tj.offset) / s.kbt.x + 1.0 / s.kse.z))
                    .sum();
            }
            compliance[(i, i)] += ti.straight_mm * ti.compliance_per_n;
        }
        // Each point force of the loads (height in mm, force in N) on every tendon: the part
        // of each segment below both the force and the tendon's end bends by the lever and
        // stretches by the axial force.
        let mut add_force = |height: f64, force: Vector3<f64>| {
            for (j, t) in self.tendons.iter().enumerate() {
                for (start, s) in starts.iter().zip(&self.segments) {
                    let b = (start + s.length_mm).min(height).min(t.straight_mm);
                    if b <= *start {
                        continue;
                    }
                    let (above, beyond) = (height - start, height - b);
                    let levers = (above * above - beyond * beyond) / 2.0;
                    offset[j] += levers * (force.x * t.offset.x + force.y * t.offset.y) / s.kbt.x
                        - force.z * (b - start) / s.kse.z;
                }
            }
        };
        add_force(total, loads.tip_force_n);
        for (start, s) in starts.iter().zip(&self.segments) {
            let weight = |mass_g: f64| loads.weight_n(mass_g);
            // A mass at the very end weighs with the end disk.
            add_force(start + s.length_mm, weight(s.end_mass_g));
            for &(at, mass_g) in s.masses() {
                add_force(start + at.min(s.length_mm), weight(mass_g));
            }
            let part = s.length_mm / WEIGHT_POINTS as f64;
            for p in 0..WEIGHT_POINTS {
                add_force(
                    start + (p as f64 + 0.5) * part,
                    weight(s.mass_per_mm * part),
                );
            }
        }
        // A tip moment bends every segment by itself.
        let m = loads.tip_moment_nmm;
        for (j, t) in self.tendons.iter().enumerate() {
            for (start, s) in starts.iter().zip(&self.segments) {
                let length = (start + s.length_mm).min(t.straight_mm) - start;
                if length > 0.0 {
                    offset[j] -= (m.x * t.offset.y - m.y * t.offset.x) * length / s.kbt.x;
                }
            }
        }
        StraightResponse { compliance, offset }
    }
}

/// Solves the linear complementarity problem of displacement control on `response`: tensions
/// τ ≥ 0 with gaps g = C·τ + s₀ − d ≥ 0 (d the commanded shortenings, mm) and τᵢ·gᵢ = 0 for
/// the first `count` tendons, by Murty's least-index principal pivoting (finite on a positive
/// definite C). `None` if the pivots run out or a block is singular.
pub(super) fn complementary_tensions(
    response: &StraightResponse,
    commands_mm: &[f64],
    count: usize,
) -> Option<SVector<f64, MAX_TENDONS>> {
    let mut taut = [false; MAX_TENDONS];
    for _ in 0..MAX_PIVOTS {
        // Taut tendons meet their commands exactly; the others carry nothing. The taut block
        // is solved alone, its tendons gathered first.
        let set: heapless::Vec<usize, MAX_TENDONS> = (0..count).filter(|&i| taut[i]).collect();
        let mut system = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
        let mut rhs = SVector::<f64, MAX_TENDONS>::zeros();
        for (p, &i) in set.iter().enumerate() {
            rhs[p] = commands_mm[i] - response.offset[i];
            for (q, &j) in set.iter().enumerate() {
                system[(p, q)] = response.compliance[(i, j)];
            }
        }
        let gathered = solve_leading(&system, &rhs, set.len())?;
        let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
        for (p, &i) in set.iter().enumerate() {
            tensions[i] = gathered[p];
        }
        let gaps = response.compliance * tensions + response.offset;
        let wrong = (0..count).find(|&i| {
            if taut[i] {
                tensions[i] < 0.0
            } else {
                gaps[i] < commands_mm[i]
            }
        });
        match wrong {
            Some(i) => taut[i] = !taut[i],
            None => return Some(tensions),
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statics::StaticsOptions;
    use proptest::prelude::*;

    /// The load offsets of `rod` under `loads` against the tendon displacements of a converged
    /// Cosserat solve with no tension: within 1 % of the largest.
    fn assert_offsets_match(rod: &Rod<2>, loads: &Loads) {
        let response = rod.straight_response(loads);
        let r = rod
            .solve(&[0.0; 6], loads, None, &StaticsOptions::default())
            .unwrap();
        let largest = response.offset.amax();
        assert!(largest > 1e-3, "{largest}");
        for j in 0..6 {
            let error = (r.tendon_displacements_mm[j] - response.offset[j]).abs();
            assert!(
                error < 1e-2 * largest,
                "s0[{j}] {} vs {}",
                r.tendon_displacements_mm[j],
                response.offset[j]
            );
        }
    }

    /// The straight rod's compliance and load offsets against converged Cosserat solves at
    /// small tensions and loads: within 1 % of the largest entry, the rest being the geometric
    /// nonlinearity (an axial tip force acting on the bent rod's deflection, for one).
    #[test]
    fn the_straight_response_matches_small_cosserat_solves() {
        let rod = Rod::tdcr_modeling();
        let options = StaticsOptions::default();
        let unloaded = Loads::default();
        let response = rod.straight_response(&unloaded);
        let h = 1e-3;
        for i in 0..6 {
            let mut up = [0.0; 6];
            up[i] = h;
            let r = rod.solve(&up, &unloaded, None, &options).unwrap();
            let largest = response.compliance.column(i).amax();
            for j in 0..6 {
                let measured = r.tendon_displacements_mm[j] / h;
                let error = (measured - response.compliance[(j, i)]).abs();
                assert!(
                    error < 1e-2 * largest,
                    "C[{j},{i}] {measured} vs {}",
                    response.compliance[(j, i)]
                );
            }
        }
        let loads = Loads {
            tip_force_n: Vector3::new(2e-4, -1e-4, 1e-3),
            tip_moment_nmm: Vector3::new(0.01, 0.02, 0.0),
            gravity_mps2: Vector3::zeros(),
        };
        assert_offsets_match(&rod, &loads);
    }

    /// The weight's offsets (distributed mass, end disks, a point mass) against a Cosserat
    /// solve of the paper's robot on the assumed spring under a weak sideways gravity: within
    /// 1 % (the distributed weight stands in as 8 point forces a segment).
    #[test]
    fn the_weight_offsets_match_a_small_cosserat_solve() {
        let mut d = crate::RobotDescription::from(crate::Robot::<2>::paper());
        d.segments[0]
            .point_masses
            .push(crate::PointMass {
                at_mm: 60.0,
                mass_g: 10.0,
            })
            .unwrap();
        let robot = crate::Robot::<2>::try_from(d)
            .unwrap()
            .with_backbone(crate::BackboneDescription::ASSUMED_PAPER_SPRING)
            .unwrap();
        let loads = Loads {
            gravity_mps2: Vector3::new(0.02, -0.01, 0.0),
            ..Loads::default()
        };
        assert_offsets_match(&Rod::from_robot(&robot).unwrap(), &loads);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The complementarity solve gives what it promises on random commands (mm): tensions
        /// ≥ 0, gaps ≥ 0 and one of them zero for every tendon.
        #[test]
        fn complementary_tensions_are_complementary(
            commands in proptest::array::uniform6(-5.0..5.0f64),
        ) {
            let rod = Rod::tdcr_modeling();
            let response = rod.straight_response(&Loads::default());
            let tensions = complementary_tensions(&response, &commands, 6).expect("solved");
            let gaps = response.compliance * tensions + response.offset;
            for i in 0..6 {
                let gap = gaps[i] - commands[i];
                prop_assert!(tensions[i] >= -1e-9 && gap >= -1e-9, "{}: {} {}", i, tensions, gap);
                prop_assert!((tensions[i] * gap).abs() < 1e-9, "{}: {} * {}", i, tensions[i], gap);
            }
        }
    }
}
