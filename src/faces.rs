//! Planar convex faces of a triangle mesh (docs/method.md §3): edge-adjacent coplanar triangles are merged
//! into planar regions, and every non-convex region (holes included) is split into convex pieces
//! with Hertel–Mehlhorn over the region's own triangles. Each convex piece is one face.

use crate::core::tolerance::{FACE_ANGLE, FACE_DISTANCE, TURNING_ANGLE};

pub mod approximate;
pub use approximate::{approximate_faces, Approximation, ApproximationOptions};
use std::collections::{HashMap, HashSet};

use crate::geom::{angle_between, Vec3};
use crate::mesh::TriMesh;

/// A convex planar face of the object.
#[derive(Clone, Debug, PartialEq)]
pub struct Face {
    /// Index of the face in the object's face list.
    pub id: usize,
    /// Inward unit normal.
    pub normal: Vec3,
    /// `normal · x = offset` on the face plane.
    pub offset: f64,
    /// Convex polygon, counter-clockwise seen from outside, starting at its vertex of lowest index in
    /// the welded mesh (numbered by first use, so the order moves with the object), with no repeated or
    /// collinear vertices.
    pub vertices: Vec<Vec3>,
    /// Area centroid.
    pub centroid: Vec3,
    /// Polygon area (object units squared).
    pub area: f64,
    /// The planar region the face belongs to (a non-convex region gives several faces).
    pub region: usize,
}

/// Why a mesh could not be split into planar convex faces.
#[derive(Debug, thiserror::Error)]
pub enum FaceError {
    /// A tolerance of `FaceOptions` is out of range.
    #[error("invalid face options: {detail}")]
    InvalidOptions {
        /// Which option, and why.
        detail: String,
    },
    /// The mesh is not one the face extraction accepts.
    #[error("invalid mesh for face extraction: {detail}")]
    InvalidMesh {
        /// What is wrong with it.
        detail: String,
    },
    /// A planar region yields a face with no usable polygon.
    #[error("planar region {region} gives a degenerate face: {detail}")]
    DegenerateFace {
        /// Index of the planar region.
        region: usize,
        /// What is degenerate.
        detail: String,
    },
}

/// Tolerances of the merge of triangles into planar regions.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceOptions {
    /// Largest angle (radians) between a triangle's normal and its region's seed normal; also the
    /// sine threshold under which a polygon corner counts as straight.
    pub angle_tolerance: f64,
    /// Largest distance of a vertex from its region's seed plane, relative to the bbox diagonal.
    pub distance_tolerance: f64,
}

impl Default for FaceOptions {
    /// Loose enough for single-precision files (binary STL stores f32, about 6e-8 relative),
    /// tight enough to keep the 1280 faces of `icosphere_3` (dihedral angles about 0.05 rad) apart.
    fn default() -> Self {
        FaceOptions {
            angle_tolerance: FACE_ANGLE,
            distance_tolerance: FACE_DISTANCE,
        }
    }
}

impl Face {
    /// t₁ of the linearised cones of contacts on this face (docs/method.md §3): the direction of the
    /// polygon's first edge, so the pyramids turn with the object instead of staying in world axes.
    pub fn cone_tangent(&self) -> Vec3 {
        crate::geom::edge_tangent(&self.vertices[0], &self.vertices[1], &self.normal)
    }

    /// Whether `p` lies within `tol` (absolute length) of the face plane and inside the polygon
    /// or within `tol` of its boundary.
    pub fn contains(&self, p: &Vec3, tol: f64) -> bool {
        if (self.normal.dot(p) - self.offset).abs() > tol {
            return false;
        }
        let outward = -self.normal;
        let n = self.vertices.len();
        (0..n).all(|i| {
            let a = self.vertices[i];
            let edge = self.vertices[(i + 1) % n] - a;
            // Positive on the interior side for a CCW-from-outside polygon.
            edge.cross(&(p - a)).dot(&outward) >= -tol * edge.norm()
        })
    }
}

/// Extracts the convex faces: regions in order of their smallest triangle index, the pieces of a
/// region likewise, ids consecutive from 0.
pub fn extract_faces(mesh: &TriMesh, options: &FaceOptions) -> Result<Vec<Face>, FaceError> {
    let valid = |x: f64| x.is_finite() && x >= 0.0;
    if !valid(options.angle_tolerance) || !valid(options.distance_tolerance) {
        return Err(FaceError::InvalidOptions {
            detail: format!("{options:?}: tolerances must be finite and >= 0"),
        });
    }
    let nv = mesh.vertices.len();
    if mesh.triangles.is_empty() {
        return Err(FaceError::InvalidMesh {
            detail: "no triangles".into(),
        });
    }
    if let Some((t, _)) = mesh
        .triangles
        .iter()
        .enumerate()
        .find(|(_, tri)| tri.iter().any(|&i| i >= nv))
    {
        return Err(FaceError::InvalidMesh {
            detail: format!("triangle {t} uses a vertex beyond the {nv} vertices"),
        });
    }
    let v = &mesh.vertices;
    let diag = mesh.bbox_diagonal();
    let dist_tol = options.distance_tolerance * diag;

    // Outward vector areas (twice the area, along the outward normal) and unit normals.
    let cross: Vec<Vec3> = mesh
        .triangles
        .iter()
        .map(|t| (v[t[1]] - v[t[0]]).cross(&(v[t[2]] - v[t[0]])))
        .collect();
    let normals: Vec<Vec3> = cross.iter().map(|c| c.normalize()).collect();
    if let Some(t) = normals.iter().position(|n| !n.iter().all(|c| c.is_finite())) {
        return Err(FaceError::InvalidMesh {
            detail: format!("triangle {t} has no normal (zero area)"),
        });
    }
    let directed: HashMap<(usize, usize), usize> = mesh
        .triangles
        .iter()
        .enumerate()
        .flat_map(|(t, tri)| (0..3).map(move |k| ((tri[k], tri[(k + 1) % 3]), t)))
        .collect();

    // Region growing from each unassigned triangle in index order, always against the seed's
    // plane so that a slowly curving surface cannot drift into one region.
    let mut region_of = vec![usize::MAX; mesh.triangles.len()];
    let mut regions: Vec<Vec<usize>> = Vec::new();
    for seed in 0..mesh.triangles.len() {
        if region_of[seed] != usize::MAX {
            continue;
        }
        let r = regions.len();
        let n_s = normals[seed];
        let d_s = n_s.dot(&v[mesh.triangles[seed][0]]);
        region_of[seed] = r;
        let mut members = vec![seed];
        let mut next = 0;
        while next < members.len() {
            let t = members[next];
            next += 1;
            let tri = mesh.triangles[t];
            for k in 0..3 {
                let Some(&u) = directed.get(&(tri[(k + 1) % 3], tri[k])) else {
                    continue;
                };
                if region_of[u] != usize::MAX || angle_between(&normals[u], &n_s) > options.angle_tolerance {
                    continue;
                }
                if mesh.triangles[u]
                    .iter()
                    .all(|&i| (n_s.dot(&v[i]) - d_s).abs() <= dist_tol)
                {
                    region_of[u] = r;
                    members.push(u);
                }
            }
        }
        members.sort_unstable();
        regions.push(members);
    }

    let mut faces = Vec::new();
    for (r, members) in regions.iter().enumerate() {
        let area_vector: Vec3 = members.iter().map(|&t| cross[t]).sum();
        let outward = area_vector.normalize();
        let mut plane_vertices: Vec<usize> = members.iter().flat_map(|&t| mesh.triangles[t]).collect();
        plane_vertices.sort_unstable();
        plane_vertices.dedup();
        let offset_out = plane_vertices.iter().map(|&i| outward.dot(&v[i])).sum::<f64>() / plane_vertices.len() as f64;
        let tris: Vec<[usize; 3]> = members.iter().map(|&t| mesh.triangles[t]).collect();
        let points = |ids: &[usize]| ids.iter().map(|&i| v[i]).collect::<Vec<_>>();
        for polygon in convex_pieces(&tris, v, &outward, options.angle_tolerance) {
            // start at the file's lowest-numbered vertex: a start chosen by coordinates would move
            // with the pose, and the first edge orients the face's linearised cones (`cone_tangent`)
            let start = (0..polygon.len()).min_by_key(|&k| polygon[k]).unwrap_or(0);
            let mut polygon = polygon;
            polygon.rotate_left(start);
            let verts = points(&polygon);
            if verts.len() < 3 {
                return Err(FaceError::DegenerateFace {
                    region: r,
                    detail: format!("a piece has {} vertices after removing straight corners", verts.len()),
                });
            }
            let (area, centroid) = polygon_area_centroid(&verts, &outward);
            if area.is_nan() || area <= 0.0 {
                return Err(FaceError::DegenerateFace {
                    region: r,
                    detail: format!("a piece has area {area:e}"),
                });
            }
            faces.push(Face {
                id: faces.len(),
                normal: -outward,
                offset: -offset_out,
                vertices: verts,
                centroid,
                area,
                region: r,
            });
        }
    }
    Ok(faces)
}

/// Area and area centroid of a planar polygon, by a fan from its first vertex.
fn polygon_area_centroid(verts: &[Vec3], outward: &Vec3) -> (f64, Vec3) {
    let mut area = 0.0;
    let mut moment = Vec3::zeros();
    for i in 1..verts.len() - 1 {
        let a = 0.5 * (verts[i] - verts[0]).cross(&(verts[i + 1] - verts[0])).dot(outward);
        area += a;
        moment += (verts[0] + verts[i] + verts[i + 1]) * (a / 3.0);
    }
    (area, moment / area)
}

/// Turn at corner `b` of the path a → b → c, seen from outside: `Left` is convex for a
/// counter-clockwise polygon; `Straight` within the sine tolerance `eps`.
#[derive(PartialEq)]
enum Turn {
    Left,
    Straight,
    Right,
    Back,
}

fn turn(a: &Vec3, b: &Vec3, c: &Vec3, outward: &Vec3, eps: f64) -> Turn {
    let (e1, e2) = (b - a, c - b);
    let s = e1.cross(&e2).dot(outward);
    let scale = e1.norm() * e2.norm();
    if s.abs() <= eps * scale {
        if e1.dot(&e2) > 0.0 {
            Turn::Straight
        } else {
            Turn::Back
        }
    } else if s > 0.0 {
        Turn::Left
    } else {
        Turn::Right
    }
}

/// Convex (straight corners allowed), simple, counter-clockwise seen from outside.
fn is_convex(poly: &[usize], v: &[Vec3], outward: &Vec3, eps: f64) -> bool {
    let n = poly.len();
    if n < 3 || poly.iter().collect::<HashSet<_>>().len() != n {
        return false;
    }
    let mut turning = 0.0;
    for i in 0..n {
        let (a, b, c) = (&v[poly[(i + n - 1) % n]], &v[poly[i]], &v[poly[(i + 1) % n]]);
        match turn(a, b, c, outward, eps) {
            Turn::Right | Turn::Back => return false,
            _ => {}
        }
        let (e1, e2) = (b - a, c - b);
        turning += e1.cross(&e2).dot(outward).atan2(e1.dot(&e2));
    }
    // All left turns but winding twice would be a self-overlapping polygon.
    (turning - std::f64::consts::TAU).abs() < TURNING_ANGLE
}

/// Removes corners where the boundary goes straight on (split by a triangulation vertex).
fn remove_straight(poly: &mut Vec<usize>, v: &[Vec3], outward: &Vec3, eps: f64) {
    let mut i = 0;
    let mut since_removal = 0;
    while poly.len() >= 3 && since_removal < poly.len() {
        let n = poly.len();
        let idx = i % n;
        let (a, b, c) = (&v[poly[(idx + n - 1) % n]], &v[poly[idx]], &v[poly[(idx + 1) % n]]);
        if turn(a, b, c, outward, eps) == Turn::Straight {
            poly.remove(idx);
            since_removal = 0;
            i = idx;
        } else {
            since_removal += 1;
            i = idx + 1;
        }
    }
}

/// Removes back-and-forth spikes x, y, x that appear when two pieces sharing a chain of edges merge.
fn remove_spikes(poly: &mut Vec<usize>) {
    let mut changed = true;
    while changed && poly.len() >= 3 {
        changed = false;
        let n = poly.len();
        for i in 0..n {
            if poly[(i + n - 1) % n] == poly[(i + 1) % n] {
                // Drop poly[i] and the repeated neighbour after it.
                let j = (i + 1) % n;
                let (first, second) = if i > j { (i, j) } else { (j, i) };
                poly.remove(first);
                poly.remove(second);
                changed = true;
                break;
            }
        }
    }
}

/// The boundary of a planar region as one closed vertex loop, if it is a single loop.
fn single_boundary_loop(tris: &[[usize; 3]]) -> Option<Vec<usize>> {
    let edges: HashSet<(usize, usize)> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
        .collect();
    let mut next: HashMap<usize, usize> = HashMap::new();
    for &(a, b) in &edges {
        if !edges.contains(&(b, a)) && next.insert(a, b).is_some() {
            return None; // the region touches itself at vertex a
        }
    }
    let start = *next.keys().min()?;
    let mut lp = vec![start];
    let mut cur = next[&start];
    while cur != start {
        if lp.len() > next.len() {
            return None;
        }
        lp.push(cur);
        cur = *next.get(&cur)?;
    }
    (lp.len() == next.len()).then_some(lp)
}

/// Merges polygon `q` into `p` across the edge a → b of `p` (b → a in `q`).
fn merge_across(p: &[usize], q: &[usize], a: usize, b: usize) -> Option<Vec<usize>> {
    let ib = p.iter().position(|&x| x == b)?;
    let ja = q.iter().position(|&x| x == a)?;
    let mut merged: Vec<usize> = p[ib..].iter().chain(&p[..ib]).copied().collect();
    let m = q.len();
    merged.extend((1..m - 1).map(|k| q[(ja + k) % m]));
    remove_spikes(&mut merged);
    Some(merged)
}

/// Hertel–Mehlhorn: starting from the region's triangles (outward winding), remove each interior
/// diagonal, in triangle order, whenever the merged piece stays convex. A region whose boundary is
/// one convex loop is returned whole, since interior triangulation vertices could otherwise block
/// merges. Pieces come in order of their smallest triangle, with straight corners removed.
fn convex_pieces(tris: &[[usize; 3]], v: &[Vec3], outward: &Vec3, eps: f64) -> Vec<Vec<usize>> {
    if let Some(mut lp) = single_boundary_loop(tris) {
        remove_straight(&mut lp, v, outward, eps);
        if is_convex(&lp, v, outward, eps) {
            return vec![lp];
        }
    }
    let owner_of_edge: HashMap<(usize, usize), usize> = tris
        .iter()
        .enumerate()
        .flat_map(|(t, tri)| (0..3).map(move |k| ((tri[k], tri[(k + 1) % 3]), t)))
        .collect();
    // piece[t] = index of the polygon that triangle t currently belongs to (union-find).
    let mut parent: Vec<usize> = (0..tris.len()).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut polys: Vec<Vec<usize>> = tris.iter().map(|t| t.to_vec()).collect();
    for (t, tri) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let Some(&u) = owner_of_edge.get(&(b, a)) else { continue };
            if u < t {
                continue; // each diagonal once, from its lower triangle
            }
            let (p, q) = (find(&mut parent, t), find(&mut parent, u));
            if p == q {
                continue;
            }
            if let Some(merged) = merge_across(&polys[p], &polys[q], a, b) {
                if is_convex(&merged, v, outward, eps) {
                    // Keep the smaller root so that pieces stay keyed by their smallest triangle.
                    let (keep, gone) = (p.min(q), p.max(q));
                    polys[keep] = merged;
                    polys[gone].clear();
                    parent[gone] = keep;
                }
            }
        }
    }
    (0..tris.len())
        .filter(|&t| find(&mut parent, t) == t)
        .map(|t| {
            let mut poly = std::mem::take(&mut polys[t]);
            remove_straight(&mut poly, v, outward, eps);
            poly
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn planar(points: &[(f64, f64)]) -> Vec<Vec3> {
        points.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect()
    }

    fn check_convex_cover(pieces: &[Vec<usize>], v: &[Vec3], tris: &[[usize; 3]]) {
        let up = Vec3::z();
        for p in pieces {
            assert!(is_convex(p, v, &up, 1e-9), "piece {p:?} is not convex");
        }
        let area: f64 = pieces
            .iter()
            .map(|p| polygon_area_centroid(&p.iter().map(|&i| v[i]).collect::<Vec<_>>(), &up).0)
            .sum();
        let tri_area: f64 = tris
            .iter()
            .map(|t| 0.5 * (v[t[1]] - v[t[0]]).cross(&(v[t[2]] - v[t[0]])).z)
            .sum();
        assert!(
            (area - tri_area).abs() < 1e-12,
            "pieces cover {area}, triangles {tri_area}"
        );
    }

    #[test]
    fn l_shape_splits_into_two_convex_pieces() {
        // 0(0,0) 1(2,0) 2(2,1) 3(1,1) 4(1,2) 5(0,2), counter-clockwise seen from +z.
        let v = planar(&[(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]);
        let tris = vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]];
        let pieces = convex_pieces(&tris, &v, &Vec3::z(), 1e-9);
        assert_eq!(pieces.len(), 2, "{pieces:?}");
        check_convex_cover(&pieces, &v, &tris);
    }

    #[test]
    fn square_with_square_hole_needs_four_pieces() {
        // Outer 0..3 = (0,0),(3,0),(3,3),(0,3); inner 4..7 = (1,1),(2,1),(2,2),(1,2).
        let v = planar(&[
            (0.0, 0.0),
            (3.0, 0.0),
            (3.0, 3.0),
            (0.0, 3.0),
            (1.0, 1.0),
            (2.0, 1.0),
            (2.0, 2.0),
            (1.0, 2.0),
        ]);
        let mut tris = Vec::new();
        for k in 0..4 {
            let (o0, o1, i0, i1) = (k, (k + 1) % 4, 4 + k, 4 + (k + 1) % 4);
            tris.push([o0, o1, i1]);
            tris.push([o0, i1, i0]);
        }
        assert!(single_boundary_loop(&tris).is_none());
        let pieces = convex_pieces(&tris, &v, &Vec3::z(), 1e-9);
        assert!(pieces.len() >= 4, "{pieces:?}");
        check_convex_cover(&pieces, &v, &tris);
    }

    #[test]
    fn convex_region_with_a_centre_vertex_is_one_piece() {
        // A square fanned around its centre: the boundary loop is convex once straight corners go.
        let v = planar(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.5, 0.5), (0.5, 0.0)]);
        let tris = vec![[0, 5, 4], [5, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]];
        let pieces = convex_pieces(&tris, &v, &Vec3::z(), 1e-9);
        assert_eq!(pieces, vec![vec![0, 1, 2, 3]]);
    }

    #[test]
    fn straight_corners_are_removed_and_spikes_cut() {
        let v = planar(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (2.0, 1.0)]);
        let mut poly = vec![0, 1, 2, 3];
        remove_straight(&mut poly, &v, &Vec3::z(), 1e-9);
        assert_eq!(poly, vec![0, 2, 3]);
        let mut spiky = vec![0, 1, 2, 1, 3];
        remove_spikes(&mut spiky);
        assert_eq!(spiky, vec![0, 1, 3]);
    }
}
