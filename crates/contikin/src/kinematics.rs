//! Constant-curvature forward kinematics and analytic position Jacobians (paper eqs. 1–3, 9–10,
//! 13), exact and finite at the straight pose.
//!
//! Internally every segment is described by its torsion-free bending vector
//! u = θ·(cos φ, sin φ) (rad): its tip is `L·(a·u_x, a·u_y, b)` and its rotation is the
//! rotation by θ about (−sin φ, cos φ, 0), with the smooth `a`, `b` of [`crate::arc`]. The
//! paper's twisting chain differs only by a turn of the frames about their own axes
//! (docs/paper.md), applied where frames are returned.

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std
use nalgebra::{IsometryMatrix3, Matrix3, Matrix3x2, Rotation3, Translation3, Vector2, Vector3};

use crate::arc::{ArcCoefficients, ArcCoefficientsWithDerivatives};
use crate::{Config, Convention, Robot};

/// Torsion-free bending vectors u = θ·(cos φ, sin φ), one per segment, base first (rad).
pub type BendingVectors<const N: usize> = [Vector2<f64>; N];

/// A position Jacobian (mm per rad), 3 × 2N, stored as one 3 × 2 block per segment.
///
/// From [`Robot::jacobian`] the block columns are (∂p/∂φᵢ, ∂p/∂θᵢ) in the robot's convention
/// (paper eq. 13); from [`Robot::jacobian_u`] they are (∂p/∂u_x, ∂p/∂u_y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobian<const N: usize>(pub [Matrix3x2<f64>; N]);

impl<const N: usize> Jacobian<N> {
    /// Entry (row, column) of the full 3 × 2N matrix.
    pub fn get(&self, row: usize, column: usize) -> f64 {
        self.0[column / 2][(row, column % 2)]
    }

    /// J·Jᵀ (3 × 3, mm²).
    pub fn gram(&self) -> Matrix3<f64> {
        self.0
            .iter()
            .fold(Matrix3::zeros(), |acc, b| acc + b * b.transpose())
    }
}

/// Rotation of one torsion-free segment: by θ = ‖u‖ about (−u_y, u_x, 0)/θ (Rodrigues with the
/// smooth a = (1 − cos θ)/θ², b = sin θ/θ).
fn segment_rotation(u: &Vector2<f64>, a: f64, b: f64) -> Matrix3<f64> {
    let (x, y) = (u.x, u.y);
    let s = x * x + y * y;
    Matrix3::new(
        1.0 - a * x * x,
        -a * x * y,
        b * x,
        -a * x * y,
        1.0 - a * y * y,
        b * y,
        -b * x,
        -b * y,
        1.0 - a * s,
    )
}

/// Tip of one torsion-free segment in its base frame (mm): paper eq. (3) as `L·(a·u, b)`.
fn segment_tip(length_mm: f64, u: &Vector2<f64>, a: f64, b: f64) -> Vector3<f64> {
    Vector3::new(length_mm * a * u.x, length_mm * a * u.y, length_mm * b)
}

/// Rotation turning a frame by `angle` (rad) about its z axis.
fn rz(angle: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::z_axis(), angle)
}

impl<const N: usize> Robot<N> {
    /// Tip position (mm) of torsion-free bending vectors u (rad).
    pub fn tip_position_u(&self, u: &BendingVectors<N>) -> Vector3<f64> {
        let mut rotation = Matrix3::identity();
        let mut origin = Vector3::zeros();
        for (i, (segment, u)) in self.segments().iter().zip(u).enumerate() {
            let c = ArcCoefficients::new(u.norm_squared());
            let tip = segment_tip(segment.length_mm, u, c.a, c.b);
            // The base frame of segment 0 is the identity: skip its products.
            if i == 0 {
                origin = tip;
                rotation = segment_rotation(u, c.a, c.b);
            } else {
                origin += rotation * tip;
                if i + 1 < N {
                    rotation *= segment_rotation(u, c.a, c.b);
                }
            }
        }
        origin
    }

    /// Tip position (mm) and the Jacobian in bending vectors (mm/rad) at u, in one pass.
    ///
    /// Column k of segment i is `R·∂pᵢ/∂u_k + (R·ωₖ) × (tip − oᵢ)`: R the rotation of the
    /// segment's base frame, oᵢ the origin of its end frame, and ωₖ the angular velocity of its
    /// end frame per unit u_k in its base frame (the left Jacobian of the rotation vector
    /// (−u_y, u_x, 0), applied to ∂ω/∂u).
    pub fn tip_position_and_jacobian_u(
        &self,
        u: &BendingVectors<N>,
    ) -> (Vector3<f64>, Jacobian<N>) {
        let mut rotation = Matrix3::identity();
        let mut origin = Vector3::zeros();
        let mut blocks = [Matrix3x2::zeros(); N];
        let mut spins = [Matrix3x2::zeros(); N];
        let mut ends = [Vector3::zeros(); N];
        for (i, (segment, u)) in self.segments().iter().zip(u).enumerate() {
            let c = ArcCoefficientsWithDerivatives::new(u.norm_squared());
            let (x, y) = (u.x, u.y);
            let l = segment.length_mm;
            let lda = 2.0 * l * c.da;
            let ldb = 2.0 * l * c.db;
            let la = l * c.a;
            // ∂(local tip)/∂u: columns for u_x and u_y.
            let dp = Matrix3x2::new(
                la + lda * x * x,
                lda * x * y,
                lda * x * y,
                la + lda * y * y,
                ldb * x,
                ldb * y,
            );
            let cxy = c.c * x * y;
            let spin = Matrix3x2::new(
                -cxy,
                -1.0 + c.c * x * x,
                1.0 - c.c * y * y,
                cxy,
                -c.a * y,
                c.a * x,
            );
            let tip = segment_tip(l, u, c.a, c.b);
            if i == 0 {
                blocks[0] = dp;
                spins[0] = spin;
                origin = tip;
                rotation = segment_rotation(u, c.a, c.b);
            } else {
                blocks[i] = rotation * dp;
                spins[i] = rotation * spin;
                origin += rotation * tip;
                if i + 1 < N {
                    rotation *= segment_rotation(u, c.a, c.b);
                }
            }
            ends[i] = origin;
        }
        for ((block, spin), end) in blocks.iter_mut().zip(&spins).zip(&ends) {
            let lever = origin - end;
            let (s0, s1) = (spin.column(0), spin.column(1));
            let swing = Matrix3x2::from_columns(&[s0.cross(&lever), s1.cross(&lever)]);
            *block += swing;
        }
        (origin, Jacobian(blocks))
    }

    /// Position Jacobian (mm/rad) in torsion-free bending vectors, 3 × 2N as per-segment
    /// blocks with columns (∂p/∂u_x, ∂p/∂u_y). Smooth and exact at u = 0.
    pub fn jacobian_u(&self, u: &BendingVectors<N>) -> Jacobian<N> {
        self.tip_position_and_jacobian_u(u).1
    }

    /// Tip position (mm) of a configuration in the robot's convention: paper eq. (10) for two
    /// segments, the chain of eq. (2) transforms in general.
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let q = contikin::Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306])?;
    /// let p = robot.tip_position(&q);
    /// assert!((p - nalgebra::Vector3::new(100.0, -100.0, 230.0)).norm() < 0.03);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn tip_position(&self, q: &Config<N>) -> Vector3<f64> {
        self.tip_position_u(&q.to_bending_vectors(self.convention()))
    }

    /// The frame at the end of every segment (base first) in the robot's convention:
    /// translation in mm.
    pub fn segment_frames(&self, q: &Config<N>) -> [IsometryMatrix3<f64>; N] {
        let tf = q.to_torsion_free(self.convention());
        let mut rotation = Matrix3::identity();
        let mut origin = Vector3::zeros();
        core::array::from_fn(|i| {
            let u = tf.0[i].to_vector();
            let c = ArcCoefficients::new(u.norm_squared());
            origin += rotation * segment_tip(self.segments()[i].length_mm, &u, c.a, c.b);
            rotation *= segment_rotation(&u, c.a, c.b);
            let mut frame = Rotation3::from_matrix_unchecked(rotation);
            if self.convention() == Convention::Paper {
                // Paper chain = torsion-free chain · Rz(φ1 + … + φi) (docs/paper.md).
                frame *= rz(tf.0[i].phi);
            }
            IsometryMatrix3::from_parts(Translation3::from(origin), frame)
        })
    }

    /// The tip frame in the robot's convention (translation in mm); `.to_homogeneous()` gives
    /// the 4 × 4 matrix of paper eq. (2) chained.
    pub fn tip_pose(&self, q: &Config<N>) -> IsometryMatrix3<f64> {
        self.segment_frames(q)[N - 1]
    }

    /// Position Jacobian (mm/rad) in the robot's convention, paper eq. (13): per-segment blocks
    /// with columns (∂p/∂φᵢ, ∂p/∂θᵢ). The φ columns vanish where θᵢ = 0 (the paper's method
    /// loses rank there; the bending-vector Jacobian [`jacobian_u`](Self::jacobian_u) does not).
    pub fn jacobian(&self, q: &Config<N>) -> Jacobian<N> {
        let tf = q.to_torsion_free(self.convention());
        let u = tf.0.map(|b| b.to_vector());
        let ju = self.jacobian_u(&u);
        let mut blocks = [Matrix3x2::zeros(); N];
        for ((block, ju), bend) in blocks.iter_mut().zip(&ju.0).zip(&tf.0) {
            let (s, c) = bend.phi.sin_cos();
            let (jx, jy) = (ju.column(0), ju.column(1));
            block.set_column(0, &((jy * c - jx * s) * bend.theta));
            block.set_column(1, &(jx * c + jy * s));
        }
        if self.convention() == Convention::Paper {
            // φᵢ(paper) turns every torsion-free direction from segment i on.
            for i in (0..N.saturating_sub(1)).rev() {
                let next = blocks[i + 1].column(0).into_owned();
                let mut col = blocks[i].column_mut(0);
                col += next;
            }
        }
        Jacobian(blocks)
    }

    /// Points along the backbone (mm), base first: the base, then `points_per_segment` points
    /// spread evenly along each arc, ending at its tip (`N·points_per_segment + 1` points).
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let points: Vec<_> = robot.backbone(&contikin::Config::straight(), 10).collect();
    /// assert_eq!(points.len(), 21);
    /// assert!((points[20].z - 310.0).abs() < 1e-12);
    /// ```
    pub fn backbone(
        &self,
        q: &Config<N>,
        points_per_segment: usize,
    ) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.disk_frames(q, points_per_segment)
            .map(|frame| frame.translation.vector)
    }

    /// Frames of the disks along the backbone (translation in mm), base first: the base, then
    /// `disks_per_segment` disks spread evenly along each arc, ending at its tip. The frames
    /// are torsion-free (the disks do not twist about the backbone), whatever the robot's
    /// convention: a tendon hole at angle ψ and radius d sits at `frame · (d cos ψ, d sin ψ, 0)`.
    pub fn disk_frames(&self, q: &Config<N>, disks_per_segment: usize) -> DiskFrames<'_, N> {
        let tf = q.to_torsion_free(self.convention());
        DiskFrames {
            robot: self,
            u: tf.0.map(|b| b.to_vector()),
            per_segment: disks_per_segment.max(1),
            segment: 0,
            step: 0,
            rotation: Matrix3::identity(),
            origin: Vector3::zeros(),
            started: false,
        }
    }
}

/// Iterator over disk frames along the backbone, from [`Robot::disk_frames`].
#[derive(Clone, Debug)]
pub struct DiskFrames<'a, const N: usize> {
    robot: &'a Robot<N>,
    u: BendingVectors<N>,
    per_segment: usize,
    segment: usize,
    step: usize,
    rotation: Matrix3<f64>,
    origin: Vector3<f64>,
    started: bool,
}

impl<const N: usize> Iterator for DiskFrames<'_, N> {
    type Item = IsometryMatrix3<f64>;

    fn next(&mut self) -> Option<IsometryMatrix3<f64>> {
        if !self.started {
            self.started = true;
            return Some(IsometryMatrix3::identity());
        }
        if self.segment >= N {
            return None;
        }
        self.step += 1;
        let t = self.step as f64 / self.per_segment as f64;
        let length = self.robot.segments()[self.segment].length_mm;
        let part = self.u[self.segment] * t;
        let c = ArcCoefficients::new(part.norm_squared());
        let point = self.origin + self.rotation * segment_tip(length * t, &part, c.a, c.b);
        let rotation = self.rotation * segment_rotation(&part, c.a, c.b);
        if self.step == self.per_segment {
            self.origin = point;
            self.rotation = rotation;
            self.segment += 1;
            self.step = 0;
        }
        Some(IsometryMatrix3::from_parts(
            Translation3::from(point),
            Rotation3::from_matrix_unchecked(rotation),
        ))
    }
}

/// The robot at u: the tip (mm) there and, once needed, the bending-vector Jacobian (mm/rad).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Linearization<const N: usize> {
    pub(crate) u: BendingVectors<N>,
    pub(crate) tip: Vector3<f64>,
    pub(crate) jacobian: Option<Jacobian<N>>,
}

/// Model operations the solvers share: the bend-limit projection and linearization.
impl<const N: usize> Robot<N> {
    /// Projects each bending vector onto its segment's bend-limit disk ‖u‖ ≤ θmax (exact).
    pub(crate) fn project(&self, u: &mut BendingVectors<N>) {
        for (u, s) in u.iter_mut().zip(self.segments()) {
            let squared = u.norm_squared();
            if squared > s.bend_limit_rad * s.bend_limit_rad {
                *u *= s.bend_limit_rad / squared.sqrt();
                // Rounding may leave ‖u‖ an ulp above the limit: θ must not exceed it.
                while u.norm() > s.bend_limit_rad {
                    *u *= 1.0 - f64::EPSILON;
                }
            }
        }
    }

    /// The robot linearized at u (projected onto the bend limits first).
    pub(crate) fn linearize(&self, mut u: BendingVectors<N>) -> Linearization<N> {
        self.project(&mut u);
        let (tip, jacobian) = self.tip_position_and_jacobian_u(&u);
        Linearization {
            u,
            tip,
            jacobian: Some(jacobian),
        }
    }

    /// The robot at u (projected onto the bend limits first), Jacobian left for later.
    pub(crate) fn evaluate(&self, mut u: BendingVectors<N>) -> Linearization<N> {
        self.project(&mut u);
        Linearization {
            u,
            tip: self.tip_position_u(&u),
            jacobian: None,
        }
    }
}
