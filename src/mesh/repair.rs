//! Zero-area triangles in an otherwise closed surface, as CAD and game exporters leave them.
//!
//! Such a triangle has no normal and carries no surface, so it can go, provided the surface stays
//! closed without it. Two kinds occur:
//! - a *collapsed* triangle (two corners welded into one vertex) is simply removed: its two remaining
//!   edges are the same edge run both ways, so its neighbours meet each other;
//! - a *needle* (three distinct, collinear corners) covers a T-junction: its middle corner lies on its
//!   long edge, so the triangle across that edge is split in two at the middle corner and the needle
//!   removed, which leaves every edge matched as before.
//!
//! A third defect goes with the first: a *fold*, two triangles on the same three corners wound against
//! each other (a sliver collapsed onto its neighbour, as in YCB's scans), encloses nothing and goes
//! too; of exact duplicates (same corners, same winding) one copy stays.
//!
//! The caller validates the result as any other mesh; when it fails, the degenerate triangle is what
//! gets reported, exactly as without the repair.

use crate::geom::Vec3;
use std::collections::{HashMap, VecDeque};

/// Why a triangle has no usable normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Degeneracy {
    /// Two corners are one vertex after welding.
    Collapsed,
    /// The area is at most the tolerance (the value is the area).
    Flat(f64),
}

/// The degeneracy of `tri`, if any; `area_tol` in squared length units.
pub(super) fn degeneracy(vertices: &[Vec3], tri: &[usize; 3], area_tol: f64) -> Option<Degeneracy> {
    if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
        return Some(Degeneracy::Collapsed);
    }
    let area = 0.5
        * (vertices[tri[1]] - vertices[tri[0]])
            .cross(&(vertices[tri[2]] - vertices[tri[0]]))
            .norm();
    (area.is_nan() || area <= area_tol).then_some(Degeneracy::Flat(area))
}

/// Removes every degenerate triangle of `tris`, splitting the neighbour across each needle's long edge,
/// and returns how many of the given triangles were removed; `None` when some needle finds no neighbour to
/// split or the repair does not settle (then the mesh is left to be refused). Other triangles keep their
/// order; split halves take their parent's place.
pub(super) fn remove_degenerate(vertices: &[Vec3], tris: &mut Vec<[usize; 3]>, area_tol: f64) -> Option<usize> {
    let mut slots: Vec<Option<[usize; 3]>> = tris.iter().copied().map(Some).collect();
    // Halves split off a slot's triangle, kept right after it.
    let mut extra: Vec<Vec<[usize; 3]>> = vec![Vec::new(); slots.len()];
    // Directed edge -> (slot, index in that slot's extra list or usize::MAX for the slot itself).
    let mut edge_of: HashMap<(usize, usize), (usize, usize)> = HashMap::with_capacity(tris.len() * 3);
    let mut pending = VecDeque::new();
    for (s, t) in tris.iter().enumerate() {
        match degeneracy(vertices, t, area_tol) {
            Some(_) => pending.push_back((s, usize::MAX)),
            None => {
                for k in 0..3 {
                    edge_of.insert((t[k], t[(k + 1) % 3]), (s, usize::MAX));
                }
            }
        }
    }
    if pending.is_empty() {
        return Some(0);
    }
    let get = |slots: &[Option<[usize; 3]>], extra: &[Vec<[usize; 3]>], (s, e): (usize, usize)| {
        if e == usize::MAX {
            slots[s]
        } else {
            Some(extra[s][e])
        }
    };
    let removed = pending.len();
    // A needle whose neighbour is itself still degenerate waits for it; the bound ends a wait that
    // cannot be served.
    let mut budget = 4 * removed + 16;
    while let Some(at) = pending.pop_front() {
        budget = budget.checked_sub(1)?;
        let tri = get(&slots, &extra, at)?;
        if let Some(Degeneracy::Flat(_)) = degeneracy(vertices, &tri, area_tol) {
            // The middle corner is the one opposite the longest edge.
            let len = |k: usize| (vertices[tri[(k + 1) % 3]] - vertices[tri[k]]).norm_squared();
            let k = (0..3).max_by(|&a, &b| len(a).total_cmp(&len(b)))?;
            let (u, v, m) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
            let Some(&across) = edge_of.get(&(v, u)) else {
                pending.push_back(at);
                continue;
            };
            let n = get(&slots, &extra, across)?;
            let r = (0..3).find(|&j| n[j] == v && n[(j + 1) % 3] == u)?;
            let x = n[(r + 2) % 3];
            let halves = [[v, m, x], [m, u, x]];
            for k in 0..3 {
                edge_of.remove(&(n[k], n[(k + 1) % 3]));
            }
            // The first half replaces the neighbour, the second goes after it.
            let owner = across.0;
            let first = if across.1 == usize::MAX {
                slots[owner] = Some(halves[0]);
                across
            } else {
                extra[owner][across.1] = halves[0];
                across
            };
            extra[owner].push(halves[1]);
            let second = (owner, extra[owner].len() - 1);
            for (at_half, h) in [(first, halves[0]), (second, halves[1])] {
                if degeneracy(vertices, &h, area_tol).is_some() {
                    pending.push_back(at_half);
                } else {
                    for k in 0..3 {
                        edge_of.insert((h[k], h[(k + 1) % 3]), at_half);
                    }
                }
            }
        }
        if at.1 == usize::MAX {
            slots[at.0] = None;
        } else {
            // A degenerate half: marked, dropped below (it owns no edges, so nothing refers to it).
            extra[at.0][at.1] = [usize::MAX; 3];
        }
    }
    let mut out = Vec::with_capacity(tris.len() + removed);
    for (slot, halves) in slots.into_iter().zip(extra) {
        out.extend(slot);
        out.extend(halves.into_iter().filter(|h| h[0] != usize::MAX));
    }
    *tris = out;
    Some(removed)
}

/// Removes both triangles of every fold (same corners, opposite winding) and the extra copies of
/// duplicated triangles; returns how many were removed. The others keep their order.
pub(super) fn remove_folds(tris: &mut Vec<[usize; 3]>) -> usize {
    // sorted corners -> (count wound one way, count wound the other way), one way being the sorted
    // corners' cyclic order
    let key = |t: &[usize; 3]| {
        let mut s = *t;
        s.sort_unstable();
        let even = (0..3).any(|k| [t[k], t[(k + 1) % 3], t[(k + 2) % 3]] == s);
        (s, even)
    };
    let mut count: HashMap<[usize; 3], (usize, usize)> = HashMap::with_capacity(tris.len());
    for t in tris.iter() {
        let (s, even) = key(t);
        let c = count.entry(s).or_default();
        if even {
            c.0 += 1;
        } else {
            c.1 += 1;
        }
    }
    if count.len() == tris.len() {
        return 0;
    }
    let before = tris.len();
    // a fold cancels one of each winding; the surplus of one winding keeps a single copy
    let mut seen: HashMap<[usize; 3], bool> = HashMap::new();
    tris.retain(|t| {
        let (s, even) = key(t);
        let (a, b) = count[&s];
        if a == b || (even != (a > b)) {
            return false;
        }
        !std::mem::replace(seen.entry(s).or_default(), true)
    });
    before - tris.len()
}

#[cfg(test)]
mod tests {
    use super::remove_folds;

    #[test]
    fn folds_go_and_duplicates_keep_one_copy() {
        let tet = vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]];
        let mut t = tet.clone();
        assert_eq!(remove_folds(&mut t), 0);
        assert_eq!(t, tet);
        // a fold on new corners, inserted between the faces: both go, the rest keeps its order
        let mut t = vec![tet[0], [4, 5, 6], tet[1], tet[2], [5, 4, 6], tet[3]];
        assert_eq!(remove_folds(&mut t), 2);
        assert_eq!(t, tet);
        // a duplicate (rotated, same winding) of a face: one copy stays, at the first place
        let mut t = vec![tet[0], tet[1], [3, 0, 1], tet[2], tet[3]];
        assert_eq!(remove_folds(&mut t), 1);
        assert_eq!(t, tet);
        // a face, its fold partner and its duplicate: one pair cancels, the face stays once
        let mut t = vec![tet[0], [0, 1, 2], tet[1], tet[0], tet[2], tet[3]];
        assert_eq!(remove_folds(&mut t), 2);
        assert_eq!(t, tet);
    }
}
