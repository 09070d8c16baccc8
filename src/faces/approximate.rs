//! Planar contact faces for a dense or curved surface (docs/method.md §3.1): a scan's 16 384
//! triangles, each its own plane, or a lemon's 300 facets are too many faces for the search, so
//! the surface is split into regions that each stay within a distance of one plane, and each region
//! becomes one convex face: the convex hull of its vertices projected on that plane.
//!
//! The regions grow greedily (a variational shape approximation with a single pass): seeds in
//! descending order of area, a neighbour across an edge joining while its normal is within the
//! angle tolerance of the region's mean normal and its corners within the distance of the region's
//! plane. Faces cover the surface loosely — a hull may bridge a concavity of its region, and regions
//! too small to be among the `max_faces` largest take no part — which is safe because a grasp planned
//! on them is certified again on the file's own triangles (`plan::certify`). The solid (volume,
//! centre of mass) stays the file's.

use super::{polygon_area_centroid, Face, FaceError};
use crate::core::tolerance::{APPROXIMATION_DISTANCE, FACE_ANGLE};
use crate::geom::{angle_between, Vec3};
use crate::mesh::SurfaceIndex;
use std::collections::HashMap;

/// How coarse an approximation may be.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ApproximationOptions {
    /// Largest distance of a region's triangles from its face plane, relative to the bbox diagonal;
    /// the approximation tries a quarter and a half of it first and keeps the finest that gives at
    /// most `max_faces` faces.
    pub distance: f64,
    /// Largest angle (radians) between a triangle's normal and its region's mean normal: keeps
    /// regions from turning round a sharp edge of small triangles.
    pub angle: f64,
    /// Most faces kept (the largest regions).
    pub max_faces: usize,
}

impl Default for ApproximationOptions {
    /// 0.5 % of the diagonal, 25°, 48 faces: a sphere then keeps caps of about 10° (the 48 largest
    /// of ~150), which the search ranks in well under a second.
    fn default() -> Self {
        ApproximationOptions {
            distance: APPROXIMATION_DISTANCE,
            angle: 25f64.to_radians(),
            max_faces: 48,
        }
    }
}

/// What an approximation did, for the report.
#[derive(Clone, Debug, PartialEq)]
pub struct Approximation {
    /// Planar regions found at the distance used (before the `max_faces` largest were kept).
    pub regions: usize,
    /// The distance tolerance used, relative to the bbox diagonal.
    pub distance_tolerance: f64,
    /// The angle tolerance used (radians).
    pub angle_tolerance: f64,
    /// Largest distance from a point of a kept face to the surface, measured at the face's corners,
    /// edge midpoints and a grid over its interior (object units); faces beyond twice the distance
    /// tolerance are dropped.
    pub max_distance: f64,
    /// Fraction of the surface area whose regions are kept as faces.
    pub area_covered: f64,
}

/// The approximate faces (ids from 0) of the outward-wound `triangles` over `vertices`, and what was
/// done; `diag` is the object's bbox diagonal and `index` the surface the distances are measured to.
pub fn approximate_faces(
    vertices: &[Vec3],
    triangles: &[[usize; 3]],
    diag: f64,
    index: &SurfaceIndex,
    options: &ApproximationOptions,
) -> Result<(Vec<Face>, Approximation), FaceError> {
    let ok = |x: f64| x.is_finite() && x > 0.0;
    if !ok(options.distance) || !ok(options.angle) || options.max_faces < 4 {
        return Err(FaceError::InvalidOptions {
            detail: format!("{options:?}: tolerances must be finite and > 0, max_faces at least 4"),
        });
    }
    let surface = Surface::new(vertices, triangles);
    let mut chosen = None;
    for fraction in [0.25, 0.5, 1.0] {
        let regions = surface.regions(fraction * options.distance * diag, options.angle);
        let fits = regions.len() <= options.max_faces;
        chosen = Some((fraction, regions));
        if fits {
            break;
        }
    }
    let (fraction, regions) = chosen.expect("three tries");
    let found = regions.len();
    let total_area: f64 = surface.area.iter().sum();
    let dist = fraction * options.distance * diag;
    let mut regions = surface.refine(regions, options.max_faces, dist, options.angle);
    // in order of their first triangle (the file's order, not the pose's)
    regions.sort_by_key(|r| r.members[0]);
    // a face whose hull bridges a concavity of its region (a stem's dimple, a gap in a scan) strays
    // further than its triangles do: beyond twice the tolerance it takes no part
    let limit = 2.0 * options.distance * diag;
    let mut faces = Vec::with_capacity(regions.len());
    let mut covered = 0.0;
    let mut max_distance: f64 = 0.0;
    for (r, region) in regions.iter().enumerate() {
        let Some(face) = surface.face_of(region, r) else {
            continue;
        };
        let strays = samples(&face)
            .iter()
            .map(|p| index.nearest(p).distance)
            .fold(0.0, f64::max);
        if strays > limit {
            continue;
        }
        max_distance = max_distance.max(strays);
        covered += region.area;
        faces.push(Face {
            id: faces.len(),
            ..face
        });
    }
    Ok((
        faces,
        Approximation {
            regions: found,
            distance_tolerance: fraction * options.distance,
            angle_tolerance: options.angle,
            max_distance,
            area_covered: if total_area > 0.0 { covered / total_area } else { 0.0 },
        },
    ))
}

/// The triangles with what the region growing needs.
struct Surface<'a> {
    vertices: &'a [Vec3],
    triangles: &'a [[usize; 3]],
    /// Outward unit normals (zero for a triangle without area).
    normal: Vec<Vec3>,
    area: Vec<f64>,
    /// Triangles across each edge of each triangle (any number: the file may be open or non-manifold).
    neighbours: Vec<Vec<usize>>,
}

/// One planar region.
struct Region {
    /// Its triangles, ascending.
    members: Vec<usize>,
    area: f64,
    /// Sum of the members' area vectors (outward).
    area_vector: Vec3,
}

impl<'a> Surface<'a> {
    fn new(vertices: &'a [Vec3], triangles: &'a [[usize; 3]]) -> Surface<'a> {
        let cross: Vec<Vec3> = triangles
            .iter()
            .map(|t| (vertices[t[1]] - vertices[t[0]]).cross(&(vertices[t[2]] - vertices[t[0]])))
            .collect();
        let area = cross.iter().map(|c| 0.5 * c.norm()).collect();
        let normal = cross
            .iter()
            .map(|c| c.try_normalize(0.0).unwrap_or_else(Vec3::zeros))
            .collect();
        let mut by_edge: HashMap<(usize, usize), Vec<usize>> = HashMap::with_capacity(triangles.len() * 3 / 2);
        for (i, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                by_edge.entry((a.min(b), a.max(b))).or_default().push(i);
            }
        }
        let neighbours = triangles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut n: Vec<usize> = (0..3)
                    .flat_map(|k| {
                        let (a, b) = (t[k], t[(k + 1) % 3]);
                        by_edge[&(a.min(b), a.max(b))].iter().copied()
                    })
                    .filter(|&j| j != i)
                    .collect();
                n.sort_unstable();
                n.dedup();
                n
            })
            .collect();
        Surface {
            vertices,
            triangles,
            normal,
            area,
            neighbours,
        }
    }

    /// Greedy regions at distance `dist` (object units) and angle `angle`.
    fn regions(&self, dist: f64, angle: f64) -> Vec<Region> {
        let n = self.triangles.len();
        // seeds by area on a relative grid, then index: equal facets of a symmetric object keep the
        // file's order in every pose
        let grid = self.area.iter().fold(0.0, |m: f64, &a| m.max(a)) * 1e-9;
        let key = |t: usize| {
            if grid > 0.0 {
                (self.area[t] / grid).round() as i64
            } else {
                0
            }
        };
        let mut seeds: Vec<usize> = (0..n).filter(|&t| self.area[t] > 0.0).collect();
        seeds.sort_by(|&a, &b| key(b).cmp(&key(a)).then(a.cmp(&b)));
        let mut region_of = vec![usize::MAX; n];
        let mut regions = Vec::new();
        for seed in seeds {
            if region_of[seed] != usize::MAX {
                continue;
            }
            let r = regions.len();
            region_of[seed] = r;
            let mut members = vec![seed];
            let mut area_vector = self.normal[seed] * (2.0 * self.area[seed]);
            let mut moment = self.centroid(seed) * self.area[seed];
            let mut area = self.area[seed];
            let mut next = 0;
            while next < members.len() {
                let t = members[next];
                next += 1;
                for &u in &self.neighbours[t] {
                    if region_of[u] != usize::MAX || self.area[u] <= 0.0 {
                        continue;
                    }
                    let normal = area_vector.normalize();
                    if angle_between(&self.normal[u], &normal) > angle {
                        continue;
                    }
                    let offset = normal.dot(&(moment / area));
                    if self.triangles[u]
                        .iter()
                        .any(|&i| (normal.dot(&self.vertices[i]) - offset).abs() > dist)
                    {
                        continue;
                    }
                    region_of[u] = r;
                    members.push(u);
                    area_vector += self.normal[u] * (2.0 * self.area[u]);
                    moment += self.centroid(u) * self.area[u];
                    area += self.area[u];
                }
            }
            members.sort_unstable();
            regions.push(Region {
                members,
                area,
                area_vector,
            });
        }
        regions
    }

    /// The `keep` largest of `regions`, each grown again from its plane over the whole surface (the
    /// slivers greedy growth leaves between regions go to whichever plane fits them best), twice, the
    /// planes refitted in between: Lloyd steps of a variational shape approximation, under the same
    /// distance and angle limits.
    fn refine(&self, mut regions: Vec<Region>, keep: usize, dist: f64, angle: f64) -> Vec<Region> {
        regions.sort_by(|a, b| b.area.total_cmp(&a.area).then(a.members[0].cmp(&b.members[0])));
        regions.truncate(keep);
        for _ in 0..2 {
            let planes: Vec<(Vec3, f64)> = regions
                .iter()
                .filter_map(|r| {
                    let n = r.area_vector.try_normalize(0.0)?;
                    let (lo, hi) = self.spread(&r.members, &n);
                    Some((n, 0.5 * (lo + hi)))
                })
                .collect();
            regions = self.flood(&planes, &regions, dist, angle);
        }
        regions
    }

    /// The least and largest height along `n` of the vertices of `members`.
    fn spread(&self, members: &[usize], n: &Vec3) -> (f64, f64) {
        members
            .iter()
            .flat_map(|&t| self.triangles[t])
            .map(|i| n.dot(&self.vertices[i]))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)))
    }

    /// How far triangle `t` is from the plane (n, offset) (as a fraction of `dist`, plus its normal's
    /// angle as a fraction of `angle`), or `None` beyond either limit.
    fn misfit(&self, t: usize, (n, offset): &(Vec3, f64), dist: f64, angle: f64) -> Option<f64> {
        let a = angle_between(&self.normal[t], n);
        let d = self.triangles[t]
            .iter()
            .map(|&i| (n.dot(&self.vertices[i]) - offset).abs())
            .fold(0.0, f64::max);
        (self.area[t] > 0.0 && a <= angle && d <= dist).then_some(d / dist + a / angle)
    }

    /// Regions grown from `planes` at once, best fit first: each starts at the triangle of its old
    /// region that fits its plane best, and takes neighbours within the limits.
    fn flood(&self, planes: &[(Vec3, f64)], old: &[Region], dist: f64, angle: f64) -> Vec<Region> {
        use std::cmp::Reverse;
        use std::collections::BinaryHeap;
        // (misfit as ordered bits, triangle, plane); misfits are >= 0, so their bits order as they do
        let mut heap = BinaryHeap::new();
        for (p, (plane, region)) in planes.iter().zip(old).enumerate() {
            let best = region
                .members
                .iter()
                .filter_map(|&t| self.misfit(t, plane, dist, angle).map(|m| (m, t)))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            if let Some((m, t)) = best {
                heap.push(Reverse((m.to_bits(), t, p)));
            }
        }
        let mut owner = vec![usize::MAX; self.triangles.len()];
        while let Some(Reverse((_, t, p))) = heap.pop() {
            if owner[t] != usize::MAX {
                continue;
            }
            owner[t] = p;
            for &u in &self.neighbours[t] {
                if owner[u] == usize::MAX {
                    if let Some(m) = self.misfit(u, &planes[p], dist, angle) {
                        heap.push(Reverse((m.to_bits(), u, p)));
                    }
                }
            }
        }
        let mut regions: Vec<Region> = (0..planes.len())
            .map(|_| Region {
                members: Vec::new(),
                area: 0.0,
                area_vector: Vec3::zeros(),
            })
            .collect();
        for (t, &p) in owner.iter().enumerate() {
            if p != usize::MAX {
                let r = &mut regions[p];
                r.members.push(t);
                r.area += self.area[t];
                r.area_vector += self.normal[t] * (2.0 * self.area[t]);
            }
        }
        regions.retain(|r| !r.members.is_empty());
        regions
    }

    fn centroid(&self, t: usize) -> Vec3 {
        self.triangles[t].iter().map(|&i| self.vertices[i]).sum::<Vec3>() / 3.0
    }

    /// The convex face of `region`: its plane through the middle of its vertices' spread along the mean
    /// normal, the hull of their projections, starting at the lowest-numbered vertex.
    fn face_of(&self, region: &Region, id: usize) -> Option<Face> {
        let outward = region.area_vector.try_normalize(0.0)?;
        let mut ids: Vec<usize> = region.members.iter().flat_map(|&t| self.triangles[t]).collect();
        ids.sort_unstable();
        ids.dedup();
        let heights: Vec<f64> = ids.iter().map(|&i| outward.dot(&self.vertices[i])).collect();
        let (lo, hi) = heights
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        let offset = 0.5 * (lo + hi);
        let e1 = any_perpendicular(&outward);
        let e2 = outward.cross(&e1);
        let flat: Vec<(f64, f64, usize)> = ids
            .iter()
            .map(|&i| (e1.dot(&self.vertices[i]), e2.dot(&self.vertices[i]), i))
            .collect();
        let hull = hull_2d(flat, FACE_ANGLE);
        if hull.len() < 3 {
            return None;
        }
        let start = (0..hull.len()).min_by_key(|&k| hull[k]).unwrap_or(0);
        let mut hull = hull;
        hull.rotate_left(start);
        let verts: Vec<Vec3> = hull
            .iter()
            .map(|&i| self.vertices[i] - outward * (outward.dot(&self.vertices[i]) - offset))
            .collect();
        let (area, centroid) = polygon_area_centroid(&verts, &outward);
        (area.is_finite() && area > 0.0).then(|| Face {
            id,
            normal: -outward,
            offset: -offset,
            vertices: verts,
            centroid,
            area,
            region: id,
        })
    }
}

/// A unit vector perpendicular to the unit `n`.
fn any_perpendicular(n: &Vec3) -> Vec3 {
    let axis = if n.x.abs() < 0.6 { Vec3::x() } else { Vec3::y() };
    n.cross(&axis).normalize()
}

/// The convex hull of 2-D points (x, y, id), counter-clockwise, without corners that turn by less than
/// the sine `eps` (Andrew's monotone chain); the ids of its corners.
fn hull_2d(mut pts: Vec<(f64, f64, usize)>, eps: f64) -> Vec<usize> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
    pts.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    if pts.len() < 3 {
        return pts.iter().map(|p| p.2).collect();
    }
    // strictly left of the chain's last edge by more than the sine tolerance
    let left = |o: &(f64, f64, usize), a: &(f64, f64, usize), b: &(f64, f64, usize)| {
        let (ux, uy, vx, vy) = (a.0 - o.0, a.1 - o.1, b.0 - a.0, b.1 - a.1);
        let cross = ux * vy - uy * vx;
        cross > eps * (ux.hypot(uy) * vx.hypot(vy))
    };
    let mut hull: Vec<(f64, f64, usize)> = Vec::with_capacity(2 * pts.len());
    for pass in 0..2 {
        let base = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64, usize)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for p in iter {
            while hull.len() >= base + 2 && !left(&hull[hull.len() - 2], &hull[hull.len() - 1], p) {
                hull.pop();
            }
            hull.push(*p);
        }
        hull.pop();
    }
    hull.into_iter().map(|p| p.2).collect()
}

/// Points of a face where its distance to the surface is measured: corners, edge midpoints, and a
/// grid of points between the centroid and the boundary.
fn samples(face: &Face) -> Vec<Vec3> {
    let n = face.vertices.len();
    let mut out = Vec::with_capacity(6 * n + 1);
    out.push(face.centroid);
    for i in 0..n {
        let (a, b) = (face.vertices[i], face.vertices[(i + 1) % n]);
        for s in [0.0, 0.5] {
            let edge = a + (b - a) * s;
            for t in [1.0, 0.75, 0.5, 0.25] {
                out.push(face.centroid + (edge - face.centroid) * t);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::load_mesh;
    use std::path::Path;

    fn approximate(name: &str, options: &ApproximationOptions) -> (crate::mesh::TriMesh, Vec<Face>, Approximation) {
        let mesh = load_mesh(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes").join(name)).expect("mesh");
        let index = SurfaceIndex::new(&mesh.vertices, &mesh.triangles).expect("triangles");
        let diag = mesh.mass_properties().bbox_diagonal;
        let (faces, a) = approximate_faces(&mesh.vertices, &mesh.triangles, diag, &index, options).expect("faces");
        (mesh, faces, a)
    }

    #[test]
    fn a_sphere_becomes_few_convex_faces_near_it() {
        let options = ApproximationOptions::default();
        let (mesh, faces, a) = approximate("icosphere_3.obj", &options);
        let diag = mesh.mass_properties().bbox_diagonal;
        assert!(
            faces.len() <= options.max_faces && faces.len() >= 20,
            "{} faces",
            faces.len()
        );
        assert!(a.regions < 1280, "{} regions", a.regions);
        assert!(a.max_distance <= 0.01 * diag, "{} of {diag}", a.max_distance);
        // its triangles are coarse for 0.5 %: regions of about six, the 48 largest a quarter of it
        assert!(
            a.area_covered > 0.2 && a.area_covered <= 1.0 + 1e-12,
            "{}",
            a.area_covered
        );
        for (i, f) in faces.iter().enumerate() {
            assert_eq!(f.id, i);
            assert!((f.normal.norm() - 1.0).abs() < 1e-12);
            // planar, convex, counter-clockwise seen from outside
            let k = f.vertices.len();
            for j in 0..k {
                let (p, q, r) = (f.vertices[j], f.vertices[(j + 1) % k], f.vertices[(j + 2) % k]);
                assert!((f.normal.dot(&p) - f.offset).abs() < 1e-12 * diag);
                assert!(
                    (q - p).cross(&(r - q)).dot(&-f.normal) > 0.0,
                    "face {i} turns right at {j}"
                );
            }
            // the inward normal points into the sphere (centred at the origin)
            assert!(f.normal.dot(&f.centroid) < 0.0);
        }
    }

    #[test]
    fn a_polyhedron_with_few_faces_keeps_its_faces() {
        // the cube's 12 triangles merge into its 6 squares, exactly
        let (_, faces, a) = approximate("cube.obj", &ApproximationOptions::default());
        assert_eq!(faces.len(), 6);
        assert!(a.max_distance < 1e-12, "{}", a.max_distance);
        assert!((a.area_covered - 1.0).abs() < 1e-12);
        assert_eq!(a.distance_tolerance, 0.25 * ApproximationOptions::default().distance);
    }

    #[test]
    fn bad_options_are_an_error() {
        let mesh = load_mesh(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/cube.obj")).expect("mesh");
        let index = SurfaceIndex::new(&mesh.vertices, &mesh.triangles).expect("triangles");
        for options in [
            ApproximationOptions {
                distance: 0.0,
                ..Default::default()
            },
            ApproximationOptions {
                angle: f64::NAN,
                ..Default::default()
            },
            ApproximationOptions {
                max_faces: 3,
                ..Default::default()
            },
        ] {
            assert!(approximate_faces(&mesh.vertices, &mesh.triangles, 1.0, &index, &options).is_err());
        }
    }
}
