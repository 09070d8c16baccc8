//! The contact polygons: a face shrunk by the finger's radius, and its centroid.

use crate::core::tolerance::{POLYGON_AREA_ZERO, REL_ZERO, UNDERFLOW};
use crate::geom::Vec3;

/// A convex polygon (counter-clockwise seen from outside, `normal` pointing inwards) shrunk inwards by
/// `r`: the intersection of its edges' half-planes moved in by `r` (empty when it vanishes). The
/// result keeps the orientation; near-duplicate vertices are merged.
pub fn shrink_polygon(polygon: &[Vec3], normal: &Vec3, r: f64) -> Vec<Vec3> {
    let n = polygon.len();
    let centre = polygon.iter().sum::<Vec3>() / n as f64;
    let scale = polygon.iter().map(|v| (v - centre).norm()).fold(0.0, f64::max);
    let mut out: Vec<Vec3> = polygon.to_vec();
    for e in 0..n {
        let (a, b) = (polygon[e], polygon[(e + 1) % n]);
        let Some(mut m) = normal.cross(&(b - a)).try_normalize(UNDERFLOW) else {
            continue;
        };
        if m.dot(&(centre - a)) < 0.0 {
            m = -m;
        }
        // keep m·(x − a) ≥ r (Sutherland–Hodgman against one line)
        let side = |x: &Vec3| m.dot(&(x - a)) - r;
        let mut next = Vec::with_capacity(out.len() + 1);
        for k in 0..out.len() {
            let (p, q) = (out[k], out[(k + 1) % out.len()]);
            let (sp, sq) = (side(&p), side(&q));
            if sp >= 0.0 {
                next.push(p);
            }
            if (sp >= 0.0) != (sq >= 0.0) {
                next.push(p + (q - p) * (sp / (sp - sq)));
            }
        }
        next.dedup_by(|x, y| (*x - *y).norm() <= REL_ZERO * scale);
        if next.len() > 1 && (next[0] - next[next.len() - 1]).norm() <= REL_ZERO * scale {
            next.pop();
        }
        out = next;
        if out.len() < 3 {
            return Vec::new();
        }
    }
    if polygon_area(&out, normal) <= POLYGON_AREA_ZERO * scale * scale {
        return Vec::new();
    }
    out
}

/// Area of a planar polygon with normal `normal`.
fn polygon_area(p: &[Vec3], normal: &Vec3) -> f64 {
    let mut twice = Vec3::zeros();
    for k in 0..p.len() {
        twice += p[k].cross(&p[(k + 1) % p.len()]);
    }
    (twice.dot(normal) / 2.0).abs()
}

/// Area centroid of a convex planar polygon (the vertex mean if it has no area).
pub(super) fn polygon_centroid(p: &[Vec3]) -> Vec3 {
    if p.is_empty() {
        return Vec3::zeros();
    }
    let (mut area, mut moment) = (0.0, Vec3::zeros());
    for k in 1..p.len().saturating_sub(1) {
        let a = (p[k] - p[0]).cross(&(p[k + 1] - p[0])).norm() / 2.0;
        area += a;
        moment += (p[0] + p[k] + p[k + 1]) / 3.0 * a;
    }
    if area > 0.0 {
        moment / area
    } else {
        p.iter().sum::<Vec3>() / p.len() as f64
    }
}
