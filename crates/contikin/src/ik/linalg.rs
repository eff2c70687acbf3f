//! The 3 × 3 linear algebra of the solvers: damped least-squares steps through the Gram
//! matrix J·Jᵀ, and the Moore–Penrose pseudoinverse of eq. (12).

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

use crate::{BendingVectors, Jacobian};

/// Relative floor added to the damping, as a share of trace(J·Jᵀ): keeps a rank-deficient J
/// solvable without changing a well-conditioned step beyond rounding.
const DAMPING_FLOOR_PER_TRACE: f64 = 1e-12;

/// Eigenvalues of J·Jᵀ below this share of the largest count as zero in the pseudoinverse
/// (rounding level of a 3 × 3 eigendecomposition).
const PSEUDOINVERSE_CUTOFF: f64 = 1e-12;

/// The damped-least-squares step `Jᵀ·(J·Jᵀ + (λ + floor)·I)⁻¹·e` in bending vectors (rad) for
/// the task-space error `e` (mm); the floor is [`DAMPING_FLOOR_PER_TRACE`]·trace(J·Jᵀ). None
/// when the system is singular to working precision.
pub(super) fn damped_step<const N: usize>(
    j: &Jacobian<N>,
    e: &Vector3<f64>,
    damping: f64,
) -> Option<BendingVectors<N>> {
    let gram = j.gram();
    let a = gram + Matrix3::identity() * (damping + DAMPING_FLOOR_PER_TRACE * gram.trace());
    let y = solve_symmetric3(&a, e)?;
    Some(j.0.map(|b| b.transpose() * y))
}

/// Solves the symmetric positive definite 3 × 3 system `a·y = e` by the adjugate (one
/// division); None when `a` is not positive definite to working precision.
fn solve_symmetric3(a: &Matrix3<f64>, e: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (a00, a01, a02, a11, a12, a22) = (
        a[(0, 0)],
        a[(0, 1)],
        a[(0, 2)],
        a[(1, 1)],
        a[(1, 2)],
        a[(2, 2)],
    );
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a02 * a12 - a01 * a22;
    let c02 = a01 * a12 - a02 * a11;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let c22 = a00 * a11 - a01 * a01;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let inv = 1.0 / det;
    Some(Vector3::new(
        (c00 * e.x + c01 * e.y + c02 * e.z) * inv,
        (c01 * e.x + c11 * e.y + c12 * e.z) * inv,
        (c02 * e.x + c12 * e.y + c22 * e.z) * inv,
    ))
}

/// True when every component is finite.
pub(super) fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Moore–Penrose pseudoinverse applied to e: `J⁺·e = Jᵀ·(J·Jᵀ)⁺·e`, with (J·Jᵀ)⁺ from its
/// symmetric eigendecomposition, eigenvalues below [`PSEUDOINVERSE_CUTOFF`] of the largest
/// treated as zero.
pub(super) fn gram_pseudo_solve(gram: Matrix3<f64>, e: &Vector3<f64>) -> Vector3<f64> {
    let eig = SymmetricEigen::new(gram);
    let largest = eig.eigenvalues.iter().fold(0.0_f64, |m, &v| m.max(v.abs()));
    let cutoff = largest * PSEUDOINVERSE_CUTOFF;
    let mut y = Vector3::zeros();
    for k in 0..3 {
        let lambda = eig.eigenvalues[k];
        if lambda > cutoff {
            let v = eig.eigenvectors.column(k);
            y += v * (v.dot(e) / lambda);
        }
    }
    y
}
