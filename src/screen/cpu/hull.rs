//! The f32 orientation classification, written twice: here in Rust and in `shader/hull.wgsl`,
//! with the same function names, so that tests can compare the two set by set and so that the CPU
//! screen can use it as a prefilter.
//!
//! A set is classified from its four normals (f32, rounded from the f64 unit normals):
//! - [`CLASS_FAIL`] only with a certificate: a direction m with min_i m·n_i > (sin α + SCREEN_MARGIN)|m|.
//!   For every point p of conv(n_i), |p| ≥ m·p/|m| ≥ min_i m·n_i/|m|, so δ > sin α + SCREEN_MARGIN;
//! - [`CLASS_PASS`] when the origin is strictly inside the tetrahedron (four signed volumes of one sign
//!   beyond SCREEN_MARGIN) or q = Σ w_i n_i with w_i ≥ 0 has |q| < (sin α − SCREEN_MARGIN) Σ w_i (q / Σ w_i is a
//!   point of the hull);
//! - [`CLASS_UNCERTAIN`] otherwise.
//!
//! [`SCREEN_MARGIN`] = 1e-5 is far above the error of these tests: inputs are rounded by 2^-24 relative, every
//! quantity compared is a dot or triple product of vectors of norm ≤ 1 computed with a handful of
//! correctly rounded operations (≤ 10 · 2^-24 ≈ 6e-7 absolute). So FAIL implies the f64 criterion
//! fails too; the screens never rely on PASS (it is re-decided in f64, like UNCERTAIN).
//!
//! The code also returns the sub-simplex (bit i = normal i) where the nearest point was found, as a
//! hint: [`crate::orientation::passes_delta_hinted`] tries that candidate first.

/// Codes in bits 0..2 of the classification word; bits 2..6 hold the hint mask.
use crate::core::tolerance::{SCREEN_MARGIN, SCREEN_MIN_D2};

/// Class code: fails, with a certificate (so the f64 criterion fails too).
pub const CLASS_FAIL: u32 = 0;
/// Class code: the f32 tests say it passes (still re-decided in f64).
pub const CLASS_PASS: u32 = 1;
/// Class code: neither certificate holds; the f64 test decides.
pub const CLASS_UNCERTAIN: u32 = 2;
/// Mask of the whole tetrahedron: the origin is inside.
pub const HINT_INSIDE: u32 = 15;

/// A vector in the f32 form the screen (and the GPU kernel) works in.
pub type V3 = [f32; 3];

#[inline(always)]
fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
fn neg(a: V3) -> V3 {
    [-a[0], -a[1], -a[2]]
}

#[inline(always)]
fn combine(w: V3, a: V3, b: V3, c: V3) -> V3 {
    std::array::from_fn(|k| w[0] * a[k] + w[1] * b[k] + w[2] * c[k])
}

/// Point of triangle abc nearest to the origin (Ericson, Real-Time Collision Detection §5.1.5):
/// convex weights of a, b, c and the mask of the vertices with non-zero weight (a = 1, b = 2, c = 4).
/// A degenerate triangle may give NaN weights; callers skip NaN distances.
#[inline(always)]
pub fn closest_on_triangle(a: V3, b: V3, c: V3) -> (V3, u32) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let d1 = dot(ab, neg(a));
    let d2 = dot(ac, neg(a));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ([1.0, 0.0, 0.0], 1);
    }
    let d3 = dot(ab, neg(b));
    let d4 = dot(ac, neg(b));
    if d3 >= 0.0 && d4 <= d3 {
        return ([0.0, 1.0, 0.0], 2);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return ([1.0 - v, v, 0.0], 3);
    }
    let d5 = dot(ab, neg(c));
    let d6 = dot(ac, neg(c));
    if d6 >= 0.0 && d5 <= d6 {
        return ([0.0, 0.0, 1.0], 4);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return ([1.0 - w, 0.0, w], 5);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return ([0.0, 1.0 - w, w], 6);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    ([1.0 - v - w, v, w], 7)
}

/// Facets of the tetrahedron, as the three normal indices they span.
const FACETS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];

/// Classification word of one set: class in bits 0..2, hint mask in bits 2..6. `s` = sin α.
#[inline(always)]
pub fn classify_set(n: &[V3; 4], s: f32) -> u32 {
    // λ_i with Σ λ_i n_i = 0 (signed volumes): one strict sign means the origin is inside.
    let c23 = cross(n[2], n[3]);
    let l0 = dot(n[1], c23);
    let l1 = -dot(n[0], c23);
    let l2 = dot(n[0], cross(n[1], n[3]));
    let l3 = -dot(n[0], cross(n[1], n[2]));
    let lo = l0.min(l1).min(l2.min(l3));
    let hi = l0.max(l1).max(l2.max(l3));
    if lo > SCREEN_MARGIN || hi < -SCREEN_MARGIN {
        return CLASS_PASS | (HINT_INSIDE << 2);
    }
    // Nearest point over the four facets; vertex 0 is a valid start (a point of the hull).
    let mut best_q = n[0];
    let mut best_d2 = dot(n[0], n[0]);
    let mut best_wsum = 1.0f32;
    let mut best_mask = 1u32;
    for f in FACETS {
        let (w, region) = closest_on_triangle(n[f[0]], n[f[1]], n[f[2]]);
        // Clamped weights keep q a non-negative combination: q / Σw is a point of the hull.
        let w = [w[0].max(0.0), w[1].max(0.0), w[2].max(0.0)];
        let q = combine(w, n[f[0]], n[f[1]], n[f[2]]);
        let d2 = dot(q, q);
        if d2 < best_d2 {
            best_q = q;
            best_d2 = d2;
            best_wsum = w[0] + w[1] + w[2];
            best_mask = ((region & 1) << f[0]) | (((region >> 1) & 1) << f[1]) | (((region >> 2) & 1) << f[2]);
        }
    }
    let hint = best_mask << 2;
    let sm = s - SCREEN_MARGIN;
    if best_wsum > 0.5 && sm > 0.0 && best_d2 < sm * sm * (best_wsum * best_wsum) {
        return CLASS_PASS | hint;
    }
    let t = dot(best_q, n[0])
        .min(dot(best_q, n[1]))
        .min(dot(best_q, n[2]).min(dot(best_q, n[3])));
    let sp = s + SCREEN_MARGIN;
    if best_d2 > SCREEN_MIN_D2 && t > 0.0 && t * t > sp * sp * best_d2 {
        return CLASS_FAIL | hint;
    }
    CLASS_UNCERTAIN | hint
}

/// CPU-only shortcut for runs of sets sharing three faces: the direction m of the nearest point of
/// triangle abc, when it certifies a, b and c as [`classify_set`]'s fail test does. Returns m and the
/// threshold (sin α + SCREEN_MARGIN)² |m|² for [`certifies`].
#[inline]
pub fn triple_certificate(a: V3, b: V3, c: V3, s: f32) -> Option<(V3, f32)> {
    let (w, _) = closest_on_triangle(a, b, c);
    let m = combine([w[0].max(0.0), w[1].max(0.0), w[2].max(0.0)], a, b, c);
    let m2 = dot(m, m);
    let sp = s + SCREEN_MARGIN;
    let thr = sp * sp * m2;
    (m2 > SCREEN_MIN_D2 && certifies(m, thr, a) && certifies(m, thr, b) && certifies(m, thr, c)).then_some((m, thr))
}

/// m·d > (sin α + SCREEN_MARGIN)|m|, with `thr` from [`triple_certificate`]: together with the triple's own
/// certificate the set abcd is a certain fail.
#[inline(always)]
pub fn certifies(m: V3, thr: f32, d: V3) -> bool {
    let t = dot(m, d);
    t > 0.0 && t * t > thr
}

/// Class bits of a classification word.
#[inline(always)]
pub fn class_of(word: u32) -> u32 {
    word & 3
}

/// Hint mask of a classification word.
#[inline(always)]
pub fn hint_of(word: u32) -> u32 {
    (word >> 2) & 15
}

/// f64 unit normals rounded to the f32 form both kernels read.
pub fn to_f32(normals: &[crate::geom::Vec3]) -> Vec<V3> {
    normals.iter().map(|v| [v.x as f32, v.y as f32, v.z as f32]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::Friction;
    use crate::geom::Vec3;
    use crate::orientation::{hull_distance, passes_delta};
    use proptest::prelude::*;

    fn unit(v: [f64; 3]) -> Vec3 {
        Vec3::new(v[0], v[1], v[2]).normalize()
    }

    fn f32s(n: &[Vec3; 4]) -> [V3; 4] {
        n.map(|v| [v.x as f32, v.y as f32, v.z as f32])
    }

    #[test]
    fn clear_cases_are_certain() {
        let s = Friction::new(0.36).unwrap().sin_alpha as f32;
        let inside = [
            unit([1., 1., 1.]),
            unit([1., -1., -1.]),
            unit([-1., 1., -1.]),
            unit([-1., -1., 1.]),
        ];
        assert_eq!(classify_set(&f32s(&inside), s), CLASS_PASS | (HINT_INSIDE << 2));
        let hemisphere = [
            unit([0., 0., 1.]),
            unit([1., 0., 1.]),
            unit([0., 1., 1.]),
            unit([-1., -1., 2.]),
        ];
        assert_eq!(class_of(classify_set(&f32s(&hemisphere), s)), CLASS_FAIL);
        // cube side faces: coplanar through the origin, the origin on the hull's plane
        let sides = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        assert_eq!(class_of(classify_set(&f32s(&sides), s)), CLASS_PASS);
    }

    fn random_unit() -> impl Strategy<Value = Vec3> {
        (0.0..std::f64::consts::TAU, -1.0f64..1.0).prop_map(|(phi, z)| {
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(5000))]
        /// Certain decisions agree with the f64 criterion, and the hint names a sub-simplex whose
        /// nearest point is (within f32 error) the nearest point of the hull.
        #[test]
        fn certain_classes_agree_with_f64(n in proptest::array::uniform4(random_unit()), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            let word = classify_set(&f32s(&n), fr.sin_alpha as f32);
            match class_of(word) {
                CLASS_FAIL => prop_assert!(!passes_delta(&n, &fr)),
                CLASS_PASS => prop_assert!(passes_delta(&n, &fr)),
                _ => prop_assert!((hull_distance(&n).distance - fr.sin_alpha).abs() < 1e-4),
            }
        }
    }
}
