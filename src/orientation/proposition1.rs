//! The paper's orientation test, Proposition 1 (with the nearest face taken by Euclidean distance to
//! the triangle, docs/method.md F1); the screens use [`super::passes_delta`], which a property test
//! keeps equal to it.

use super::hull::{hull_distance, HullDistance};
use crate::core::tolerance::REL_ZERO;
use crate::core::Friction;
use crate::geom::Vec3;

/// The paper's orientation test: 0 ∈ conv(n_i), else Proposition 1 on the hull face nearest to the
/// origin by Euclidean distance to the triangle (F1).
pub fn passes_proposition1(n: &[Vec3; 4], fr: &Friction) -> bool {
    let hd = hull_distance(n);
    if hd.distance <= REL_ZERO {
        return true;
    }
    let m = nearest_face_normal(n, &hd);
    // φ is the same for the three normals spanning that face: sin φ = their height over Π_l.
    let sin_phi = n.iter().map(|v| v.dot(&m)).fold(f64::INFINITY, f64::min).max(0.0);
    if !(sin_phi < fr.sin_alpha) {
        return false;
    }
    origin_in_extreme_directions_hull(n, &m, fr)
}

/// Unit normal m of Π_l, oriented towards the normals (m·n_i ≥ 0 on the nearest face).
fn nearest_face_normal(n: &[Vec3; 4], hd: &HullDistance) -> Vec3 {
    const TRIANGLES: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    // (Euclidean distance to the triangle, height of its plane, oriented plane normal)
    let mut faces: Vec<(f64, f64, Vec3)> = Vec::with_capacity(4);
    for t in TRIANGLES {
        let normal = (n[t[1]] - n[t[0]]).cross(&(n[t[2]] - n[t[0]]));
        if normal.norm() < REL_ZERO {
            continue;
        }
        let mut m = normal.normalize();
        if m.dot(&n[t[0]]) < 0.0 {
            m = -m;
        }
        let d = hull_distance(&[n[t[0]], n[t[1]], n[t[2]], n[t[2]]]).distance;
        faces.push((d, m.dot(&n[t[0]]), m));
    }
    let Some(dmin) = faces.iter().map(|f| f.0).min_by(|a, b| a.total_cmp(b)) else {
        // All tips collinear (at most two distinct normals): the plane orthogonal to the nearest point.
        return hd.point / hd.distance;
    };
    // Faces tied at the minimum distance share the nearest point (an edge or vertex of the hull);
    // the one whose plane is farthest from the origin is the one that supports the hull there.
    faces
        .iter()
        .filter(|f| f.0 <= dmin + REL_ZERO)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|f| f.2)
        .expect("non-empty")
}

/// Condition 2 of Proposition 1: 0 in the convex hull of the extreme directions v_il, v_ir of Π_l ∩ C_i.
/// They lie in the plane Π_l, so this is "no half-plane holds them all": every angular gap < π.
fn origin_in_extreme_directions_hull(n: &[Vec3; 4], m: &Vec3, fr: &Friction) -> bool {
    let e1 = {
        let a = if m.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        m.cross(&a).normalize()
    };
    let e2 = m.cross(&e1);
    let mut angles = [0.0f64; 8];
    let mut k = 0;
    for ni in n {
        let a = ni.dot(m);
        if a.abs() > fr.sin_alpha {
            continue;
        }
        let b = (1.0 - a * a).sqrt();
        let w = (ni - m * a) / b;
        let along = fr.cos_alpha / b;
        let across = (1.0 - along * along).max(0.0).sqrt();
        let mw = m.cross(&w);
        for s in [-1.0, 1.0] {
            let v = w * along + mw * (s * across);
            angles[k] = v.dot(&e2).atan2(v.dot(&e1));
            k += 1;
        }
    }
    if k < 2 {
        return false;
    }
    let a = &mut angles[..k];
    a.sort_by(|x, y| x.total_cmp(y));
    let mut max_gap = a[0] + std::f64::consts::TAU - a[k - 1];
    for i in 1..k {
        max_gap = max_gap.max(a[i] - a[i - 1]);
    }
    max_gap < std::f64::consts::PI - REL_ZERO
}
