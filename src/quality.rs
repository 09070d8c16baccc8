//! Face-set quality Q = q1·q2·q3 (paper §5), exactly as defined there:
//! q1 = (d_cmax − d_c)/d_cmax with d_c the distance from the volume centroid of C_D = conv(A_1..A_4)
//! to c_m; q2 = V_c/V_cmax with V_c the volume of C_D; q3 = r_e/0.333 with r_e the radius of the
//! largest origin-centred sphere inside conv(n_f1..n_f4). The maxima run over all valid sets.
//!
//! As METHOD.md F4 notes, q1's normalisation is affine, so — unlike the paper's remark — the choice of
//! d_cmax can change the ranking; the paper's definition is kept.

use crate::geom::Vec3;
use parry3d_f64::math::Point;

/// r_e,max of the paper (four directions 109.47° apart give r_e = 1/3; the paper writes 0.333).
pub const R_E_MAX: f64 = 0.333;

/// The per-set ingredients of Q, computed once per valid set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetShape {
    pub hull_volume: f64,
    pub hull_centroid: Vec3,
    pub inradius: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quality {
    pub q: f64,
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
}

/// Volume and volume centroid of the convex hull of the four faces' vertices, and r_e of the forces.
pub fn set_shape(faces: [&[Vec3]; 4], forces: &[Vec3; 4]) -> SetShape {
    let pts: Vec<Point<f64>> = faces.iter().flat_map(|f| f.iter().map(|v| Point::new(v.x, v.y, v.z))).collect();
    let (hull_volume, hull_centroid) = match parry3d_f64::transformation::try_convex_hull(&pts) {
        Ok((verts, tris)) if !tris.is_empty() => volume_and_centroid(&verts, &tris),
        _ => (0.0, pts.iter().fold(Vec3::zeros(), |a, p| a + p.coords) / pts.len() as f64),
    };
    SetShape { hull_volume, hull_centroid, inradius: inradius(forces) }
}

/// Signed-tetrahedron decomposition about the vertex mean (a point inside a convex hull).
fn volume_and_centroid(verts: &[Point<f64>], tris: &[[u32; 3]]) -> (f64, Vec3) {
    let o = verts.iter().fold(Vec3::zeros(), |a, p| a + p.coords) / verts.len() as f64;
    let (mut vol, mut moment) = (0.0, Vec3::zeros());
    for t in tris {
        let [a, b, c] = t.map(|i| verts[i as usize].coords - o);
        let v = a.dot(&b.cross(&c)) / 6.0;
        vol += v;
        moment += (a + b + c) / 4.0 * v;
    }
    if vol.abs() < f64::MIN_POSITIVE {
        return (0.0, o);
    }
    (vol.abs(), o + moment / vol)
}

/// Radius of the largest origin-centred sphere inside the tetrahedron of the force directions' tips:
/// the smallest distance from the origin to its four facet planes (0 if the origin is not inside).
pub fn inradius(f: &[Vec3; 4]) -> f64 {
    const FACETS: [[usize; 4]; 4] = [[1, 2, 3, 0], [0, 2, 3, 1], [0, 1, 3, 2], [0, 1, 2, 3]];
    let mut r = f64::INFINITY;
    for [a, b, c, opposite] in FACETS {
        let n = (f[b] - f[a]).cross(&(f[c] - f[a]));
        let len = n.norm();
        if len < 1e-300 {
            return 0.0;
        }
        let n = n / len;
        let h0 = n.dot(&f[a]); // signed height of the facet plane over the origin
        let ho = n.dot(&f[opposite]);
        // the origin must be on the same side of the facet plane as the opposite vertex
        if -h0 * (ho - h0) <= 0.0 {
            return 0.0;
        }
        r = r.min(h0.abs());
    }
    r
}

/// Q for every valid set, normalised over all of them. `length_tol` (relative to the object's size)
/// absorbs rounding: distances d_c below it count as 0, and when every d_c lies within it of d_cmax
/// the formula would give q1 = 0 to all sets (Q = 0 everywhere, e.g. on the octahedron, where all valid
/// sets share one d_c) — then q1 = 1, since no set is farther from c_m than another.
pub fn qualities(shapes: &[SetShape], center_of_mass: &Vec3, length_tol: f64) -> Vec<Quality> {
    let dc: Vec<f64> = shapes
        .iter()
        .map(|s| (s.hull_centroid - center_of_mass).norm())
        .map(|d| if d < length_tol { 0.0 } else { d })
        .collect();
    let dc_max = dc.iter().cloned().fold(0.0, f64::max);
    let dc_min = dc.iter().cloned().fold(f64::INFINITY, f64::min);
    let v_max = shapes.iter().map(|s| s.hull_volume).fold(0.0, f64::max);
    shapes
        .iter()
        .zip(&dc)
        .map(|(s, &d)| {
            let q1 = if dc_max - dc_min <= length_tol { 1.0 } else { ((dc_max - d) / dc_max).max(0.0) };
            let q2 = if v_max > 0.0 { s.hull_volume / v_max } else { 0.0 };
            let q3 = s.inradius / R_E_MAX;
            Quality { q: q1 * q2 * q3, q1, q2, q3 }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_force_directions_reach_the_paper_maximum() {
        let f = [Vec3::new(1., 1., 1.), Vec3::new(1., -1., -1.), Vec3::new(-1., 1., -1.), Vec3::new(-1., -1., 1.)]
            .map(|v| v.normalize());
        assert!((inradius(&f) - 1.0 / 3.0).abs() < 1e-12);
        // a set whose directions do not surround the origin has r_e = 0
        let g = [Vec3::x(), Vec3::y(), Vec3::z(), Vec3::new(1., 1., 1.).normalize()];
        assert_eq!(inradius(&g), 0.0);
    }

    #[test]
    fn cube_hull_volume_and_centroid() {
        // two opposite faces of the cube [0,2]^3 span the whole cube
        let bottom = [Vec3::new(0., 0., 0.), Vec3::new(2., 0., 0.), Vec3::new(2., 2., 0.), Vec3::new(0., 2., 0.)];
        let top: Vec<Vec3> = bottom.iter().map(|v| v + Vec3::new(0., 0., 2.)).collect();
        let f = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        let s = set_shape([&bottom, &top, &bottom, &top], &f);
        assert!((s.hull_volume - 8.0).abs() < 1e-12);
        assert!((s.hull_centroid - Vec3::new(1., 1., 1.)).norm() < 1e-12);
    }

    #[test]
    fn qualities_are_normalised_by_the_best_set() {
        let mk = |v: f64, d: f64| SetShape { hull_volume: v, hull_centroid: Vec3::new(d, 0., 0.), inradius: 0.333 };
        let q = qualities(&[mk(2.0, 0.0), mk(1.0, 1.0), mk(0.5, 0.5)], &Vec3::zeros(), 1e-9);
        assert!(qualities(&[mk(2.0, 1.0), mk(1.0, 1.0)], &Vec3::zeros(), 1e-9).iter().all(|q| q.q1 == 1.0));
        assert_eq!(q[0].q, 1.0);
        assert_eq!(q[1].q1, 0.0);
        assert!((q[2].q - 0.5 * 0.25).abs() < 1e-15);
    }
}
