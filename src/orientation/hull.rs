//! δ = dist(0, conv(n_1..n_4)), the exact orientation criterion (docs/method.md F1), in f64: the
//! reference of the f32 twins `screen::cpu::hull` and `screen/shader/hull.wgsl`, which decide only what
//! they can certify and leave the rest to this one.

use crate::core::tolerance::{REL_ZERO, SEGMENT_GRAM_ZERO};
use crate::core::Friction;
use crate::geom::Vec3;
use nalgebra::Matrix3;

/// The point of conv(p_1..p_4) nearest to the origin, with its convex weights.
#[derive(Clone, Copy, Debug)]
pub struct HullDistance {
    /// Distance from the origin to `point`.
    pub distance: f64,
    /// The nearest point of the hull.
    pub point: Vec3,
    /// Convex weights of p_1..p_4 giving `point`.
    pub weights: [f64; 4],
}

/// Distance from the origin to the convex hull of four points, by enumerating the 15 sub-simplices
/// (vertices, edges, triangles, the tetrahedron): the minimum over those whose affine minimiser has
/// non-negative weights. Degenerate sub-simplices are skipped; their lower faces cover them.
///
/// Fewer are tried where that cannot change the answer: when the origin is inside the tetrahedron it is
/// its own nearest point, and otherwise the nearest point lies on a facet the origin sees (one whose
/// opposite vertex has a negative barycentric weight), so only those facets' sub-simplices are tried.
pub fn hull_distance(p: &[Vec3; 4]) -> HullDistance {
    if let Some((w, q)) = affine_minimiser(p, 15) {
        return HullDistance {
            distance: q.norm(),
            point: q,
            weights: w,
        };
    }
    // masks allowed: sub-simplices of the visible facets (facet i omits point i); all when degenerate
    let d = [p[1] - p[0], p[2] - p[0], p[3] - p[0]];
    let vol = d[0].dot(&d[1].cross(&d[2]));
    let scale: f64 = d.iter().map(|v| v.norm_squared()).fold(0.0, f64::max);
    let mut allowed = 0xFFFFu32;
    if vol * vol > REL_ZERO * scale * scale * scale {
        // barycentric weights of the origin, up to the common factor 1/vol
        let w123 = [
            p[1].dot(&p[2].cross(&p[3])),
            -p[0].dot(&p[2].cross(&p[3])),
            p[0].dot(&p[1].cross(&p[3])),
            -p[0].dot(&p[1].cross(&p[2])),
        ];
        allowed = 0;
        for (i, wi) in w123.iter().enumerate() {
            if wi * vol.signum() <= REL_ZERO * vol.abs() {
                let facet = 15 & !(1u32 << i);
                // every non-empty sub-mask of the facet
                let mut m = facet;
                while m != 0 {
                    allowed |= 1 << m;
                    m = (m - 1) & facet;
                }
            }
        }
    }
    let mut best = HullDistance {
        distance: f64::INFINITY,
        point: Vec3::zeros(),
        weights: [0.0; 4],
    };
    for mask in 1u32..15 {
        if allowed & (1 << mask) == 0 {
            continue;
        }
        if let Some((w, q)) = affine_minimiser(p, mask) {
            let d = q.norm();
            if d < best.distance {
                best = HullDistance {
                    distance: d,
                    point: q,
                    weights: w,
                };
            }
        }
    }
    best
}

/// Minimiser of |Σ w_i p_i| over the affine hull of the points in `mask` (bit i = point i), if its
/// weights are all ≥ 0. Fixed-size arrays: this runs once per candidate in the screens' inner loops.
#[inline]
pub(super) fn affine_minimiser(p: &[Vec3; 4], mask: u32) -> Option<([f64; 4], Vec3)> {
    let mut idx = [0usize; 4];
    let mut len = 0;
    for i in 0..4 {
        if mask & (1 << i) != 0 {
            idx[len] = i;
            len += 1;
        }
    }
    let idx = &idx[..len];
    let p0 = p[idx[0]];
    let k = idx.len() - 1;
    let mut w = [0.0; 4];
    if k == 0 {
        w[idx[0]] = 1.0;
        return Some((w, p0));
    }
    // Gram system: minimise |p0 + D y|², D = [p_i - p0]: (DᵀD) y = -Dᵀ p0.
    let mut d = [Vec3::zeros(); 3];
    for a in 0..k {
        d[a] = p[idx[a + 1]] - p0;
    }
    let d = &d[..k];
    let scale: f64 = d.iter().map(|v| v.norm_squared()).fold(0.0, f64::max);
    if scale == 0.0 {
        return None;
    }
    let mut g = Matrix3::<f64>::identity();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for a in 0..k {
        for b in 0..k {
            g[(a, b)] = d[a].dot(&d[b]);
        }
        rhs[a] = -d[a].dot(&p0);
    }
    let g = g.fixed_view::<3, 3>(0, 0).clone_owned();
    let sub = match k {
        1 => g[(0, 0)].abs() > SEGMENT_GRAM_ZERO * scale,
        2 => (g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)]).abs() > REL_ZERO * scale * scale,
        _ => g.determinant().abs() > REL_ZERO * scale * scale * scale,
    };
    if !sub {
        return None;
    }
    let y = match k {
        1 => nalgebra::Vector3::new(rhs[0] / g[(0, 0)], 0.0, 0.0),
        2 => {
            let det = g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)];
            nalgebra::Vector3::new(
                (rhs[0] * g[(1, 1)] - g[(0, 1)] * rhs[1]) / det,
                (g[(0, 0)] * rhs[1] - g[(1, 0)] * rhs[0]) / det,
                0.0,
            )
        }
        _ => g.lu().solve(&rhs)?,
    };
    let mut w0 = 1.0;
    let mut q = p0;
    for a in 0..k {
        w[idx[a + 1]] = y[a];
        w0 -= y[a];
        q += d[a] * y[a];
    }
    w[idx[0]] = w0;
    if idx.iter().any(|&i| w[i] < -REL_ZERO) {
        return None;
    }
    Some((w, q))
}

/// The exact orientation criterion (docs/method.md F1): δ < sin α.
///
/// Same answer as `hull_distance(n).distance < sin α` (a property test checks it): that minimum is
/// below sin α iff some candidate is, so the candidates are tried in the order most likely to pass
/// first (tetrahedron, triangles, edges, vertices) and the first one below sin α decides.
pub fn passes_delta(n: &[Vec3; 4], fr: &Friction) -> bool {
    passes_delta_hinted(n, fr, 15)
}

/// Candidate order of [`passes_delta`]: the tetrahedron, the triangles, the edges, the vertices.
const CANDIDATES: [u32; 15] = [15, 14, 13, 11, 7, 3, 5, 9, 6, 10, 12, 1, 2, 4, 8];

/// Sub-simplices of the first three normals, the triangle first.
const TRIPLE_CANDIDATES: [u32; 7] = [7, 3, 5, 6, 1, 2, 4];

/// Whether a candidate of [`passes_delta`] that involves only `n[0]`, `n[1]`, `n[2]` is below sin α.
/// Those candidates do not read `n[3]`, so when this holds `passes_delta` holds for every fourth normal:
/// the screens decide whole runs of sets that share their first three faces at once.
#[inline]
pub fn triple_passes(n: &[Vec3; 4], fr: &Friction) -> bool {
    TRIPLE_CANDIDATES
        .iter()
        .any(|&m| affine_minimiser(n, m).is_some_and(|(_, q)| q.norm() < fr.sin_alpha))
}

/// [`passes_delta`] trying the sub-simplex `hint` (bit i = normal i; 1..=15) first: the f32 kernels
/// report where they found the nearest point, which makes the f64 decision of a passing set one
/// candidate. The answer does not depend on the hint.
#[inline]
pub fn passes_delta_hinted(n: &[Vec3; 4], fr: &Friction, hint: u32) -> bool {
    let below = |mask: u32| affine_minimiser(n, mask).is_some_and(|(_, q)| q.norm() < fr.sin_alpha);
    if (1..16).contains(&hint) && below(hint) {
        return true;
    }
    CANDIDATES.iter().any(|&m| m != hint && below(m))
}
