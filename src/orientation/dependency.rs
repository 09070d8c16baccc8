//! Positive dependency: the magnitudes that balance four directions.

use crate::geom::Vec3;
use nalgebra::Matrix3;

/// λ with Σ λ_i v_i = 0, λ_4 = 1 before scaling to Σ λ = 4; `None` unless all λ_i > 0 (the v_i then
/// positively span R³).
pub fn positive_dependency(v: &[Vec3; 4]) -> Option<[f64; 4]> {
    let m = Matrix3::from_columns(&[v[0], v[1], v[2]]);
    let x = m.lu().solve(&(-v[3]))?;
    let lam = [x[0], x[1], x[2], 1.0];
    if lam.iter().any(|&l| !(l > 0.0) || !l.is_finite()) {
        return None;
    }
    let sum: f64 = lam.iter().sum();
    Some(lam.map(|l| 4.0 * l / sum))
}
