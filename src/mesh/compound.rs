//! Objects made of several overlapping convex pieces: the convex decompositions that simulators ship as
//! one collision file (pybullet's `random_urdfs`, V-HACD output). The solid is the union of the pieces.
//!
//! A piece's face that lies in a supporting plane of the whole object is part of the union's boundary,
//! with the piece's normal, so contacts there are contacts on the object (docs/method.md §3, "Convex
//! pieces"); faces inside other pieces or in a concavity of the union are not offered. The centre of mass
//! is the union's, by inclusion–exclusion over the pieces' intersections (each one convex).

use super::MeshError;
use crate::core::tolerance::{CONVEX_PIECE_TOLERANCE, PIECE_GAP_TOLERANCE, REL_ZERO, ROUNDOFF};
use crate::geom::Vec3;

/// Shell (edge-connected surface) of every triangle, numbered in order of first appearance, and the
/// number of shells.
pub(super) fn shell_labels(vertex_count: usize, tris: &[[usize; 3]]) -> (Vec<u32>, usize) {
    let mut parent: Vec<usize> = (0..vertex_count).collect();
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
    let mut label_of_root = vec![u32::MAX; vertex_count];
    let mut count = 0;
    let labels = tris
        .iter()
        .map(|t| {
            let root = find(&mut parent, t[0]);
            if label_of_root[root] == u32::MAX {
                label_of_root[root] = count as u32;
                count += 1;
            }
            label_of_root[root]
        })
        .collect();
    (labels, count)
}

/// Six times the signed volume of every shell, apexed at `origin`.
pub(super) fn shell_volumes6(
    vertices: &[Vec3],
    tris: &[[usize; 3]],
    labels: &[u32],
    count: usize,
    origin: &Vec3,
) -> Vec<f64> {
    let mut v6 = vec![0.0; count];
    for (t, &l) in tris.iter().zip(labels) {
        v6[l as usize] += super::tet6(vertices, t, origin);
    }
    v6
}

/// Accepts several shells as one solid when they are the convex pieces of one connected union: every
/// shell wound the same way and none inside another (else a cavity or a nested solid), every shell
/// convex, and the pieces overlapping or touching (up to [`PIECE_GAP_TOLERANCE`]) into one connected
/// whole.
pub(super) fn check_pieces(
    vertices: &[Vec3],
    tris: &[[usize; 3]],
    labels: &[u32],
    count: usize,
    volumes6: &[f64],
    diag: f64,
) -> Result<(), MeshError> {
    let sign = volumes6.iter().sum::<f64>().signum();
    if volumes6.iter().any(|v| v.signum() != sign) {
        return Err(MeshError::NestedShells { count });
    }
    let pieces = pieces_of(vertices, tris, labels, count, sign);
    let tol = CONVEX_PIECE_TOLERANCE * diag;
    if let Some(k) = pieces.iter().position(|p| !p.is_convex(tol)) {
        return Err(MeshError::SeparateSolids {
            count,
            detail: format!("shell {k} is not convex, so their union is not computed"),
        });
    }
    // A piece wholly inside another is a nested solid or a mis-wound cavity, not a decomposition.
    let within = |inner: &Polytope, outer: &Polytope| {
        outer
            .faces
            .iter()
            .filter_map(|f| plane_of(f))
            .all(|(n, d)| inner.vertices().all(|v| n.dot(v) <= d + tol))
    };
    if (0..count).any(|i| (0..count).any(|j| i != j && within(&pieces[j], &pieces[i]))) {
        return Err(MeshError::NestedShells { count });
    }
    if union_volume_centroid(vertices, tris, labels, count, diag, MAX_PIECE_INTERSECTIONS).is_none() {
        return Err(MeshError::SeparateSolids {
            count,
            detail: format!("they overlap in more than {MAX_PIECE_INTERSECTIONS} ways"),
        });
    }
    // Connected: grow from piece 0 through pieces that meet (their intersection, with the planes moved
    // out by the gap tolerance, keeps a point).
    let gap = PIECE_GAP_TOLERANCE * diag;
    let mut reached = vec![false; count];
    reached[0] = true;
    let mut stack = vec![0];
    while let Some(i) = stack.pop() {
        for j in 0..count {
            if !reached[j] && pieces[i].clip_by(&pieces[j], gap, tol).is_some() {
                reached[j] = true;
                stack.push(j);
            }
        }
    }
    if reached.iter().all(|&r| r) {
        Ok(())
    } else {
        Err(MeshError::SeparateSolids {
            count,
            detail: format!("some are more than {PIECE_GAP_TOLERANCE} of the object's size apart from the others"),
        })
    }
}

/// At most this many non-empty intersections are summed for the union's volume: pieces that all overlap
/// each other would need 2^pieces of them.
pub const MAX_PIECE_INTERSECTIONS: usize = 1 << 16;

/// Volume and centroid of the union of the (outward-wound, convex) shells: Σ over non-empty
/// intersections I_S of (−1)^(|S|+1) · vol(I_S), and the same for the first moments; `None` past
/// `budget` intersections.
pub(super) fn union_volume_centroid(
    vertices: &[Vec3],
    tris: &[[usize; 3]],
    labels: &[u32],
    count: usize,
    diag: f64,
    budget: usize,
) -> Option<(f64, Vec3)> {
    let pieces = pieces_of(vertices, tris, labels, count, 1.0);
    let eps = REL_ZERO * diag;
    // An intersection with less volume than this is empty (touching pieces): its supersets are too.
    let negligible = ROUNDOFF * diag.powi(3);
    let mut volume = 0.0;
    let mut moment = Vec3::zeros();
    // depth-first over index-increasing subsets, carrying each subset's intersection
    let mut stack: Vec<(Polytope, usize, f64)> = Vec::new();
    for (i, p) in pieces.iter().enumerate() {
        stack.push((p.clone(), i, 1.0));
    }
    let mut summed = 0;
    while let Some((poly, last, sign)) = stack.pop() {
        let (v, c) = poly.volume_centroid();
        if v <= negligible {
            continue;
        }
        summed += 1;
        if summed > budget {
            return None;
        }
        volume += sign * v;
        moment += c * (sign * v);
        for (j, p) in pieces.iter().enumerate().skip(last + 1) {
            if let Some(next) = poly.clip_by(p, 0.0, eps) {
                stack.push((next, j, -sign));
            }
        }
    }
    Some((volume, moment / volume))
}

/// Whether every vertex lies on the inner side of the plane `normal · x = offset` (inward `normal`) or
/// within `tol` of it: the plane supports the object, so a face in it is on the boundary of the union.
pub(super) fn supports(vertices: &[Vec3], normal: &Vec3, offset: f64, tol: f64) -> bool {
    vertices.iter().all(|v| normal.dot(v) >= offset - tol)
}

fn pieces_of(vertices: &[Vec3], tris: &[[usize; 3]], labels: &[u32], count: usize, sign: f64) -> Vec<Polytope> {
    let mut pieces = vec![Polytope { faces: Vec::new() }; count];
    for (t, &l) in tris.iter().zip(labels) {
        let mut f = t.map(|i| vertices[i]).to_vec();
        if sign < 0.0 {
            f.reverse();
        }
        pieces[l as usize].faces.push(f);
    }
    pieces
}

/// A convex polytope as its faces: convex polygons wound counter-clockwise seen from outside.
#[derive(Clone, Debug)]
struct Polytope {
    faces: Vec<Vec<Vec3>>,
}

/// Outward unit normal and offset (`n · x = d`) of a face polygon, `None` when it has no area.
fn plane_of(face: &[Vec3]) -> Option<(Vec3, f64)> {
    let mut n = Vec3::zeros();
    for i in 1..face.len().saturating_sub(1) {
        n += (face[i] - face[0]).cross(&(face[i + 1] - face[0]));
    }
    let len = n.norm();
    (len > 0.0).then(|| {
        let n = n / len;
        (n, n.dot(&face[0]))
    })
}

impl Polytope {
    fn vertices(&self) -> impl Iterator<Item = &Vec3> {
        self.faces.iter().flatten()
    }

    fn is_convex(&self, tol: f64) -> bool {
        self.faces
            .iter()
            .filter_map(|f| plane_of(f))
            .all(|(n, d)| self.vertices().all(|v| n.dot(v) <= d + tol))
    }

    /// `self ∩ other`, with `other`'s planes moved outwards by `grow`; `None` when empty.
    fn clip_by(&self, other: &Polytope, grow: f64, eps: f64) -> Option<Polytope> {
        let mut out = self.clone();
        for (n, d) in other.faces.iter().filter_map(|f| plane_of(f)) {
            out = out.clip(&n, d + grow, eps)?;
        }
        Some(out)
    }

    /// The part with `n · x ≤ d`; `None` when no vertex is strictly inside. Unchanged when no vertex is
    /// strictly outside, so clipping by a plane the polytope already lies in adds no face twice.
    fn clip(&self, n: &Vec3, d: f64, eps: f64) -> Option<Polytope> {
        let dist = |v: &Vec3| n.dot(v) - d;
        if self.vertices().all(|v| dist(v) <= eps) {
            return Some(self.clone());
        }
        if self.vertices().all(|v| dist(v) >= -eps) {
            return None;
        }
        let mut faces = Vec::with_capacity(self.faces.len() + 1);
        let mut cap: Vec<Vec3> = Vec::new();
        for f in &self.faces {
            let mut kept = Vec::with_capacity(f.len() + 1);
            for i in 0..f.len() {
                let (a, b) = (f[i], f[(i + 1) % f.len()]);
                let (da, db) = (dist(&a), dist(&b));
                if da <= eps {
                    kept.push(a);
                    if da >= -eps {
                        cap.push(a);
                    }
                }
                if (da < -eps && db > eps) || (da > eps && db < -eps) {
                    let x = a + (b - a) * (da / (da - db));
                    kept.push(x);
                    cap.push(x);
                }
            }
            if kept.len() >= 3 {
                faces.push(kept);
            }
        }
        // the cap: the section's points in counter-clockwise order about n
        let mut unique: Vec<Vec3> = Vec::with_capacity(cap.len());
        for p in cap {
            if unique.iter().all(|q| (p - q).norm() > 4.0 * eps) {
                unique.push(p);
            }
        }
        if unique.len() >= 3 {
            let mid = unique.iter().fold(Vec3::zeros(), |s, p| s + p) / unique.len() as f64;
            let u = (unique[0] - mid).normalize();
            let w = n.cross(&u);
            unique.sort_by(|p, q| {
                let angle = |x: &Vec3| (x - mid).dot(&w).atan2((x - mid).dot(&u));
                angle(p).total_cmp(&angle(q))
            });
            faces.push(unique);
        }
        Some(Polytope { faces })
    }

    /// Volume and centroid (fan tetrahedra from the vertex mean).
    fn volume_centroid(&self) -> (f64, Vec3) {
        let count = self.vertices().count().max(1) as f64;
        let r = self.vertices().fold(Vec3::zeros(), |s, p| s + p) / count;
        let mut volume = 0.0;
        let mut moment = Vec3::zeros();
        for f in &self.faces {
            for i in 1..f.len().saturating_sub(1) {
                let (a, b, c) = (f[0] - r, f[i] - r, f[i + 1] - r);
                let v = a.dot(&b.cross(&c)) / 6.0;
                volume += v;
                moment += (a + b + c) * (v / 4.0);
            }
        }
        if volume > 0.0 {
            (volume, r + moment / volume)
        } else {
            (0.0, r)
        }
    }
}
