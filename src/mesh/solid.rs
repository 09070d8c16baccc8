//! Checks that a closed, edge-manifold, consistently wound surface bounds exactly one solid: every vertex
//! is a single fan (two solids touching at a point are refused), the surface is one connected shell (two
//! bodies, a cavity or a nested solid are refused), and no two non-adjacent triangles cross.

use super::{arr, MeshError};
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

/// The surface must be one connected shell. Several shells are reported as a cavity / nested solid when
/// one lies inside another's bounding box, as separate solids otherwise.
pub(super) fn check_one_shell(vertices: &[Vec3], tris: &[[usize; 3]]) -> Result<(), MeshError> {
    let mut parent: Vec<usize> = (0..vertices.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for t in tris {
        let r0 = find(&mut parent, t[0]);
        for &i in &t[1..] {
            let r = find(&mut parent, i);
            parent[r] = r0;
        }
    }
    let mut boxes: HashMap<usize, (Vec3, Vec3)> = HashMap::new();
    for t in tris {
        let root = find(&mut parent, t[0]);
        let b = boxes.entry(root).or_insert((vertices[t[0]], vertices[t[0]]));
        for &i in t {
            b.0 = b.0.inf(&vertices[i]);
            b.1 = b.1.sup(&vertices[i]);
        }
    }
    if boxes.len() == 1 {
        return Ok(());
    }
    let list: Vec<(Vec3, Vec3)> = boxes.into_values().collect();
    let inside = |a: &(Vec3, Vec3), b: &(Vec3, Vec3)| (0..3).all(|k| a.0[k] >= b.0[k] && a.1[k] <= b.1[k]);
    let nested = (0..list.len()).any(|i| (0..list.len()).any(|j| i != j && inside(&list[i], &list[j])));
    Err(if nested {
        MeshError::NestedShells { count: list.len() }
    } else {
        MeshError::SeparateSolids { count: list.len() }
    })
}

/// The first pair (lowest indices) of triangles sharing at most one vertex that properly cross, or `None`.
/// Touching (within a relative 1e-12 of the orientation scale) is not crossing, and coplanar overlap is not
/// detected; `None` too when the broad phase exceeds [`SELF_INTERSECTION_PAIR_LIMIT`].
pub(super) fn self_intersection(vertices: &[Vec3], tris: &[[usize; 3]], diag: f64) -> Option<(usize, usize)> {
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
            if overlap && tris[i].iter().filter(|v| tris[j].contains(v)).count() < 2 {
                pairs.push((i.min(j), i.max(j)));
                if pairs.len() > SELF_INTERSECTION_PAIR_LIMIT {
                    return None;
                }
            }
        }
    }
    pairs.sort_unstable();
    let eps = 1e-12 * diag.powi(3);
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
