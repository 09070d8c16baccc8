//! Checks that a closed, edge-manifold, consistently wound surface bounds one solid: every vertex is a
//! single fan (two solids touching at a point are refused) and no two non-adjacent triangles of one
//! shell cross. Several shells are the business of `compound` (convex pieces of one union, or refused).

use super::{arr, MeshError};
use crate::core::tolerance::REL_ZERO;
use crate::geom::Vec3;
use std::collections::HashMap;

/// Above this many candidate pairs (triangle bounding boxes that overlap) the self-intersection test is
/// skipped, so that loading stays fast; the closed-manifold checks still run.
pub const SELF_INTERSECTION_PAIR_LIMIT: usize = 2_000_000;

/// Each vertex's triangles must form one fan around it: two cycles mean the surface pinches there.
pub(super) fn check_vertex_fans(vertices: &[Vec3], tris: &[[usize; 3]]) -> Result<(), MeshError> {
    // For vertex v with outward triangle (v, b, c): next[(v, b)] = c. Edge-manifold and consistently
    // oriented (checked before) means each (v, b) occurs once.
    let mut next: HashMap<(usize, usize), usize> = HashMap::with_capacity(tris.len() * 3);
    let mut star = vec![0u32; vertices.len()];
    for t in tris {
        for k in 0..3 {
            next.insert((t[k], t[(k + 1) % 3]), t[(k + 2) % 3]);
            star[t[k]] += 1;
        }
    }
    let mut seen = vec![false; vertices.len()];
    for t in tris {
        for k in 0..3 {
            let v = t[k];
            if seen[v] {
                continue;
            }
            seen[v] = true;
            let start = t[(k + 1) % 3];
            let (mut b, mut len) = (start, 0u32);
            while let Some(&c) = next.get(&(v, b)) {
                b = c;
                len += 1;
                if b == start || len > star[v] {
                    break;
                }
            }
            if len != star[v] {
                return Err(MeshError::PinchedVertex {
                    vertex: v,
                    p: arr(&vertices[v]),
                });
            }
        }
    }
    Ok(())
}

/// The first pair (lowest indices) of triangles of one shell (`shells`: each triangle's) sharing at most
/// one vertex that properly cross, or `None`; the pieces of a compound cross each other by design.
/// Touching (within a relative 1e-12 of the orientation scale) is not crossing, and coplanar overlap is not
/// detected; `None` too when the broad phase exceeds [`SELF_INTERSECTION_PAIR_LIMIT`].
pub(super) fn self_intersection(
    vertices: &[Vec3],
    tris: &[[usize; 3]],
    shells: &[u32],
    diag: f64,
) -> Option<(usize, usize)> {
    let boxes: Vec<(Vec3, Vec3)> = tris
        .iter()
        .map(|t| {
            let (a, b, c) = (vertices[t[0]], vertices[t[1]], vertices[t[2]]);
            (a.inf(&b).inf(&c), a.sup(&b).sup(&c))
        })
        .collect();
    // sweep along x
    let mut order: Vec<usize> = (0..tris.len()).collect();
    order.sort_by(|&i, &j| boxes[i].0.x.total_cmp(&boxes[j].0.x));
    let mut pairs = Vec::new();
    for (n, &i) in order.iter().enumerate() {
        for &j in &order[n + 1..] {
            if boxes[j].0.x > boxes[i].1.x {
                break;
            }
            let overlap = (1..3).all(|k| boxes[j].0[k] <= boxes[i].1[k] && boxes[i].0[k] <= boxes[j].1[k]);
            if overlap && shells[i] == shells[j] && tris[i].iter().filter(|v| tris[j].contains(v)).count() < 2 {
                pairs.push((i.min(j), i.max(j)));
                if pairs.len() > SELF_INTERSECTION_PAIR_LIMIT {
                    return None;
                }
            }
        }
    }
    pairs.sort_unstable();
    let eps = REL_ZERO * diag.powi(3);
    let corners = |t: usize| tris[t].map(|i| vertices[i]);
    pairs
        .into_iter()
        .find(|&(i, j)| triangles_cross(&corners(i), &corners(j), eps))
}

/// Six times the signed volume of (a, b, c, d).
fn orient(a: &Vec3, b: &Vec3, c: &Vec3, d: &Vec3) -> f64 {
    (b - a).cross(&(c - a)).dot(&(d - a))
}

/// Whether an edge of either triangle passes strictly through the interior of the other. Edges ending
/// at a shared vertex cannot (they touch the other triangle at its corner), so only the others count:
/// two triangles sharing a corner cross iff an opposite edge pierces the other triangle (generic case).
fn triangles_cross(s: &[Vec3; 3], t: &[Vec3; 3], eps: f64) -> bool {
    let pierces = |a: &[Vec3; 3], b: &[Vec3; 3]| {
        (0..3).any(|k| {
            let (p, q) = (&a[k], &a[(k + 1) % 3]);
            !b.contains(p) && !b.contains(q) && segment_crosses(p, q, b, eps)
        })
    };
    pierces(s, t) || pierces(t, s)
}

/// Segment pq meets triangle abc at a point strictly inside both (orientation signs beyond `eps`).
fn segment_crosses(p: &Vec3, q: &Vec3, t: &[Vec3; 3], eps: f64) -> bool {
    let (a, b, c) = (&t[0], &t[1], &t[2]);
    let (op, oq) = (orient(a, b, c, p), orient(a, b, c, q));
    if !((op > eps && oq < -eps) || (op < -eps && oq > eps)) {
        return false;
    }
    let s = [orient(p, q, a, b), orient(p, q, b, c), orient(p, q, c, a)];
    s.iter().all(|&x| x > eps) || s.iter().all(|&x| x < -eps)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_and_touching_triangles() {
        let t = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        let through = [
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::new(3.0, 3.0, 1.0),
        ];
        assert!(triangles_cross(&t, &through, 1e-12));
        // resting on the plane, not through it
        let touching = [
            Vec3::new(0.5, 0.5, 0.0),
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::new(3.0, 3.0, 1.0),
        ];
        assert!(!triangles_cross(&t, &touching, 1e-12));
        // above the plane
        let apart = through.map(|p| p + Vec3::new(0.0, 0.0, 1.5));
        assert!(!triangles_cross(&t, &apart, 1e-12));
        // through the plane but outside the triangle
        let beside = through.map(|p| p + Vec3::new(5.0, 0.0, 0.0));
        assert!(!triangles_cross(&t, &beside, 1e-12));
    }
}
