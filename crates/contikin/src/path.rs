//! Task-space paths: straight lines, circles and polylines of target points (mm).

use core::f64::consts::TAU;

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std
use nalgebra::Vector3;

use crate::Error;

/// The largest coordinate a path generator takes (mm, 1000 km): far beyond any robot, and
/// far below where squared distances overflow, so paths never collapse or turn NaN.
pub const MAX_COORDINATE_MM: f64 = 1e9;

fn check_point(p: &Vector3<f64>, what: &'static str) -> Result<(), Error> {
    if let Some(index) = p.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteInput { what, index });
    }
    match p.iter().find(|v| v.abs() > MAX_COORDINATE_MM) {
        Some(&value) => Err(Error::PathInput {
            what,
            reason: "coordinates must lie within +-1e9 mm",
            value,
        }),
        None => Ok(()),
    }
}

fn check_count(n: usize) -> Result<(), Error> {
    if n == 0 {
        return Err(Error::PathInput {
            what: "n",
            reason: "a path needs at least 1 point",
            value: 0.0,
        });
    }
    Ok(())
}

/// `n` points evenly spaced on the segment from `a` to `b` (mm), both ends included (`n = 1`
/// gives `a`).
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// // The paper's Fig. 8 line, at t = 0, 0.2, ..., 1 s.
/// let points: Vec<_> = contikin::line(Vector3::new(201.0, 139.0, 104.0), Vector3::new(228.0, -68.0, 104.0), 6)?.collect();
/// assert_eq!(points.len(), 6);
/// assert!((points[5] - Vector3::new(228.0, -68.0, 104.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn line(
    a: Vector3<f64>,
    b: Vector3<f64>,
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone, Error> {
    check_point(&a, "line start")?;
    check_point(&b, "line end")?;
    check_count(n)?;
    let denominator = (n.max(2) - 1) as f64;
    Ok((0..n).map(move |k| a.lerp(&b, k as f64 / denominator)))
}

/// `n` points evenly spaced around the circle of `radius` (mm) about `center` (mm) in the
/// plane normal to `normal`, counter-clockwise seen from the side `normal` points to, starting
/// on the in-plane axis nearest to +x (+y when `normal` is nearly x). The start is not repeated.
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// let c = Vector3::new(0.0, 0.0, 250.0);
/// let points: Vec<_> = contikin::circle(c, 140.0, Vector3::z(), 8)?.collect();
/// assert!(points.iter().all(|p| ((p - c).norm() - 140.0).abs() < 1e-12));
/// assert!((points[0] - Vector3::new(140.0, 0.0, 250.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn circle(
    center: Vector3<f64>,
    radius_mm: f64,
    normal: Vector3<f64>,
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone, Error> {
    check_point(&center, "circle centre")?;
    if let Some(index) = normal.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteInput {
            what: "circle normal",
            index,
        });
    }
    check_count(n)?;
    if !(radius_mm.is_finite() && radius_mm > 0.0 && radius_mm <= MAX_COORDINATE_MM) {
        return Err(Error::PathInput {
            what: "circle radius_mm",
            reason: "must be > 0 and at most 1e9 mm",
            value: radius_mm,
        });
    }
    // Scaled by its largest component first, so that no length of a finite normal overflows.
    let scale = normal.amax();
    let norm = if scale > 0.0 {
        (normal / scale).norm()
    } else {
        0.0
    };
    if norm.is_nan() || scale == 0.0 || scale * norm < 1e-12 {
        return Err(Error::PathInput {
            what: "circle normal",
            reason: "must have a length of at least 1e-12",
            value: scale * norm,
        });
    }
    let n_hat = normal / scale / norm;
    let seed = if n_hat.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = (seed - n_hat * seed.dot(&n_hat)).normalize();
    let e2 = n_hat.cross(&e1);
    Ok((0..n).map(move |k| {
        let (s, c) = (TAU * k as f64 / n as f64).sin_cos();
        center + (e1 * c + e2 * s) * radius_mm
    }))
}

/// `n` points evenly spaced by arc length along the polyline through `waypoints` (mm), both
/// ends included.
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// let w = [Vector3::zeros(), Vector3::new(10.0, 0.0, 0.0), Vector3::new(10.0, 10.0, 0.0)];
/// let points: Vec<_> = contikin::polyline(&w, 5)?.collect();
/// assert!((points[2] - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn polyline(
    waypoints: &[Vector3<f64>],
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone + '_, Error> {
    check_count(n)?;
    if waypoints.is_empty() {
        return Err(Error::WrongLength {
            what: "waypoints",
            expected: 1,
            found: 0,
        });
    }
    for p in waypoints {
        check_point(p, "waypoint")?;
    }
    let total: f64 = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let denominator = (n.max(2) - 1) as f64;
    Ok((0..n).map(move |k| {
        let mut wanted = total * k as f64 / denominator;
        for w in waypoints.windows(2) {
            let length = (w[1] - w[0]).norm();
            if wanted <= length && length > 0.0 {
                return w[0].lerp(&w[1], wanted / length);
            }
            wanted -= length;
        }
        waypoints[waypoints.len() - 1]
    }))
}
