//! The auxiliary directions *n_i of the F2 rule (docs/method.md F2): strictly inside C_i and
//! positively spanning R³, so that every T_i ∩ C_i is non-empty.

use super::hull::{hull_distance, HullDistance};
use crate::core::Friction;
use crate::geom::Vec3;
use nalgebra::{Matrix3, Matrix4x3, Vector4};

/// Chooses *n_i strictly inside C_i that positively span R³ (docs/method.md F2). Returns `None` when the
/// set fails the exact orientation test.
///
/// Rule: let c be the point of conv(n_i) nearest to the origin (|c| = δ < sin α). Move it towards the
/// centroid of the tips until every convex weight is ≥ 1/16 (giving c'), staying within half of the
/// remaining margin sin α − δ. The vectors n_i − c' then satisfy Σ w'_i (n_i − c') = 0 with all
/// w'_i > 0; if they also span R³ with singular values ≥ κ they are used as they are (c' = 0 and
/// *n_i = n_i when the origin is already well inside, as in the paper). Otherwise (coplanar or
/// nearly coplanar tips, the paper's Fig. 9b) their small singular values are raised to κ inside the
/// subspace orthogonal to w', which keeps the positive dependency and adds the missing direction.
/// Each *n_i moves from n_i by at most |c'| + κ < sin α, so its tilt is below α.
pub fn star_normals(n: &[Vec3; 4], fr: &Friction) -> Option<[Vec3; 4]> {
    let hd = hull_distance(n);
    let s = fr.sin_alpha;
    if !(hd.distance < s) {
        return None;
    }
    let (c, w) = base_point(n, &hd, s)?;
    let kappa = (s - c.norm()) / 2.0;
    // U: rows n_i - c'. Its columns are orthogonal to w'.
    let u = Matrix4x3::from_fn(|i, j| n[i][j] - c[j]);
    // The usual case needs no SVD: B below has BᵀB = UᵀU (U ⊥ w'), and every singular value exceeds
    // κ iff UᵀU − κ²I is positive definite (Sylvester's leading minors).
    let m = u.transpose() * u - Matrix3::identity() * (kappa * kappa);
    let minor2 = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if m[(0, 0)] > 0.0 && minor2 > 0.0 && m.determinant() > 0.0 {
        return Some(std::array::from_fn(|i| n[i] - c).map(|v: Vec3| v.normalize()));
    }
    raise_singular_values(&u, &w, kappa)
}

/// *n_i from U (rows n_i − c', columns ⊥ w'): singular values below κ raised to κ inside the
/// complement of w', which keeps the positive dependency Σ w'_i *n_i = 0 and adds missing directions.
pub(super) fn raise_singular_values(u: &Matrix4x3<f64>, w: &[f64; 4], kappa: f64) -> Option<[Vec3; 4]> {
    let wv = Vector4::from_column_slice(w).normalize();
    let q = orthonormal_complement(&wv);
    let b = q.transpose() * u; // 3×3
    let svd = b.svd(true, true);
    let (us, vt) = (svd.u?, svd.v_t?);
    let mut sig = svd.singular_values;
    let mut changed = false;
    for k in 0..3 {
        if sig[k] < kappa {
            sig[k] = kappa;
            changed = true;
        }
    }
    let rows = if changed {
        q * us * Matrix3::from_diagonal(&sig) * vt
    } else {
        *u
    };
    Some(std::array::from_fn(|i| {
        Vec3::new(rows[(i, 0)], rows[(i, 1)], rows[(i, 2)]).normalize()
    }))
}

/// The point c' of the F2 rule and its convex weights w' (all ≥ 1/16 unless the margin runs out first).
pub(super) fn base_point(n: &[Vec3; 4], hd: &HullDistance, s: f64) -> Option<(Vec3, [f64; 4])> {
    let g = (n[0] + n[1] + n[2] + n[3]) / 4.0;
    let min_w = hd.weights.iter().cloned().fold(f64::INFINITY, f64::min);
    const W_FLOOR: f64 = 1.0 / 16.0;
    let tau = if min_w >= W_FLOOR {
        0.0
    } else {
        // weights of c' are (1-τ) w_i + τ/4; the smallest reaches the floor at τ_needed
        let needed = (W_FLOOR - min_w) / (0.25 - min_w);
        let room = (s - hd.distance) / 2.0;
        let span = (g - hd.point).norm();
        if span > 0.0 {
            needed.min(room / span)
        } else {
            needed
        }
    };
    let c = hd.point * (1.0 - tau) + g * tau;
    let w: [f64; 4] = std::array::from_fn(|i| hd.weights[i] * (1.0 - tau) + tau / 4.0);
    if w.iter().any(|&x| x <= 0.0) {
        return None;
    }
    Some((c, w))
}

/// Three orthonormal columns spanning the complement of the unit 4-vector `w`.
fn orthonormal_complement(w: &Vector4<f64>) -> Matrix4x3<f64> {
    let mut basis: Vec<Vector4<f64>> = Vec::with_capacity(3);
    for e in 0..4 {
        let mut v = Vector4::zeros();
        v[e] = 1.0;
        v -= w * w.dot(&v);
        for b in &basis {
            v -= b * b.dot(&v);
        }
        if v.norm() > 0.3 && basis.len() < 3 {
            basis.push(v.normalize());
        }
    }
    debug_assert_eq!(basis.len(), 3);
    Matrix4x3::from_columns(&[basis[0], basis[1], basis[2]])
}
