//! Loading, welding, validating and orienting closed triangle meshes (OBJ, STL, OFF, PLY).
//!
//! Everything downstream (faces, cones, wrenches) assumes a closed, 2-manifold, consistently and
//! outward-wound surface, so every violation is rejected here with its own error rather than
//! being repaired silently. The repairs that change nothing of the solid are made and counted: welding,
//! outward winding, zero-area triangles the surface is closed without (`repair`). Tolerances are
//! relative to the bounding-box diagonal (docs/method.md §3).

use crate::core::tolerance::{DEGENERATE_AREA_TOLERANCE, SNAP_ANGLE, WELD_TOLERANCE, ZERO_VOLUME_TOLERANCE};
use std::collections::HashMap;

use crate::geom::Vec3;

mod closest;
mod compound;
mod ply;
mod read;
mod repair;
mod solid;
mod soup;

use repair::Degeneracy;

pub use closest::{Nearest, SurfaceIndex};
pub use compound::MAX_PIECE_INTERSECTIONS;
pub use read::{load_mesh, load_repairing, one_line, parse_mesh, Loaded};
pub use soup::{Repaired, RepairedSolid};

/// A closed, manifold, outward-wound triangle mesh with welded vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, in the file's units.
    pub vertices: Vec<Vec3>,
    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub triangles: Vec<[usize; 3]>,
    /// Zero-area triangles of the file that were removed (see `repair`): they carry no surface.
    pub removed_triangles: usize,
}

/// Uniform-density mass properties of the enclosed solid.
#[derive(Clone, Debug, PartialEq)]
pub struct MassProperties {
    /// Enclosed volume (object units cubed).
    pub volume: f64,
    /// Volume centroid.
    pub center_of_mass: Vec3,
    /// Largest distance from the centre of mass to a vertex: the torque scale of docs/method.md §3.
    pub r_max: f64,
    /// Lower corner of the axis-aligned bounding box.
    pub bbox_min: Vec3,
    /// Upper corner of the axis-aligned bounding box.
    pub bbox_max: Vec3,
    /// Length of the bounding box's diagonal: the object's size, that relative tolerances scale by.
    pub bbox_diagonal: f64,
}

/// Why a mesh file was rejected: it cannot be read, or it is not one closed, manifold, outward-wound
/// solid of a supported size (docs/method.md §2).
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {source}")]
    Unreadable {
        /// The path as given.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Neither the content nor the extension names OBJ, STL, OFF or PLY.
    #[error("{file}: unknown mesh format (expected OBJ, STL, OFF or PLY by content or extension)")]
    UnknownFormat {
        /// The file name.
        file: String,
    },
    /// The file ends before its content is complete.
    #[error("{file}: truncated {format} file: {detail}")]
    Truncated {
        /// The file name.
        file: String,
        /// The format it was read as.
        format: &'static str,
        /// What was missing.
        detail: String,
    },
    /// The file's content does not follow its format.
    #[error("{file}: cannot parse {format}: {detail}")]
    Parse {
        /// The file name.
        file: String,
        /// The format it was read as.
        format: &'static str,
        /// What could not be parsed.
        detail: String,
    },
    /// The file holds no triangles.
    #[error("empty mesh: no triangles")]
    Empty,
    /// A vertex has a NaN or infinite coordinate.
    #[error("vertex {vertex} has a non-finite coordinate ({x}, {y}, {z})")]
    NonFinite {
        /// Index of the vertex in the file.
        vertex: usize,
        /// Its x coordinate.
        x: f64,
        /// Its y coordinate.
        y: f64,
        /// Its z coordinate.
        z: f64,
    },
    /// A face refers to a vertex the file does not have.
    #[error("vertex index out of range: {detail}")]
    IndexOutOfRange {
        /// Which index, and where.
        detail: String,
    },
    /// A triangle whose corners weld together or whose area is below the tolerance, which the rest of
    /// the surface is not closed without (else it is removed, see `repair`).
    #[error("degenerate triangle {triangle} {vertices:?}: {reason}")]
    DegenerateTriangle {
        /// Index of the triangle.
        triangle: usize,
        /// Its vertex indices.
        vertices: [usize; 3],
        /// What makes it degenerate.
        reason: String,
    },
    /// Fewer than the 4 triangles of the smallest closed polyhedron.
    #[error("a closed polyhedron needs at least 4 triangles, found {count}")]
    TooFewTriangles {
        /// Triangles found.
        count: usize,
    },
    /// An edge with one triangle: the surface has a hole.
    #[error("open mesh: edge {a}-{b} ({pa:?} to {pb:?}) belongs to one triangle only")]
    OpenMesh {
        /// Index of the edge's first vertex.
        a: usize,
        /// Index of the edge's second vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
    },
    /// An edge shared by more than two triangles.
    #[error("non-manifold mesh: edge {a}-{b} ({pa:?} to {pb:?}) is shared by {count} triangles")]
    NonManifold {
        /// Index of the edge's first vertex.
        a: usize,
        /// Index of the edge's second vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
        /// Triangles sharing the edge.
        count: usize,
    },
    /// Two neighbouring triangles wound in opposite senses.
    #[error("inconsistent orientation: directed edge {a}->{b} ({pa:?} to {pb:?}) is used by two triangles")]
    InconsistentOrientation {
        /// Index of the directed edge's start vertex.
        a: usize,
        /// Index of the directed edge's end vertex.
        b: usize,
        /// Position of vertex `a`.
        pa: [f64; 3],
        /// Position of vertex `b`.
        pb: [f64; 3],
    },
    /// The enclosed volume is NaN or within the tolerance of zero.
    #[error("the mesh encloses (almost) no volume: |{volume:e}| <= {tolerance:e}")]
    ZeroVolume {
        /// The signed enclosed volume (object units cubed).
        volume: f64,
        /// `ZERO_VOLUME_TOLERANCE` times the bounding-box diagonal cubed.
        tolerance: f64,
    },
    /// The bounding-box diagonal is outside `MIN_DIAGONAL` to `MAX_DIAGONAL`.
    #[error(
        "the object's size (bounding-box diagonal {diagonal:e}) is outside the supported range \
         {MIN_DIAGONAL:e} to {MAX_DIAGONAL:e}: rescale it (change its units)"
    )]
    SizeOutOfRange {
        /// The bounding-box diagonal (object units).
        diagonal: f64,
    },
    /// The bounding-box centre is more than `MAX_OFFSET_RATIO` diagonals from the origin.
    #[error(
        "the object lies {ratio:.1e} of its own size from the origin (limit {MAX_OFFSET_RATIO:e}): coordinates \
         this far out keep too few digits of its shape to place contacts on it; move it near the origin"
    )]
    FarFromOrigin {
        /// Largest coordinate of the bounding-box centre, in bounding-box diagonals.
        ratio: f64,
    },
    /// Two solids touch at a single vertex.
    #[error("the surface pinches at vertex {vertex} ({p:?}): solids touching at a point are not one solid")]
    PinchedVertex {
        /// Index of the vertex.
        vertex: usize,
        /// Its position.
        p: [f64; 3],
    },
    /// The mesh holds several solids that are not accepted as one union of convex pieces that meet.
    #[error(
        "the mesh holds {count} separate solids ({detail}): quadgrasp grasps one solid, or the union of \
         convex pieces that meet; split the file"
    )]
    SeparateSolids {
        /// Number of solids.
        count: usize,
        /// Why they are not accepted as one solid.
        detail: String,
    },
    /// A closed surface lies inside another (a cavity or a nested solid).
    #[error(
        "the mesh has {count} closed surfaces, one inside another (a cavity or a nested solid): only the \
         outer surface can be touched; remove the inner one (a cavity also moves the centre of mass: give --com)"
    )]
    NestedShells {
        /// Number of closed surfaces.
        count: usize,
    },
    /// Two triangles of the surface cross each other.
    #[error("self-intersecting surface: triangles {a} and {b} cross each other")]
    SelfIntersection {
        /// Index of one triangle.
        a: usize,
        /// Index of the other.
        b: usize,
    },
}

/// Smallest and largest bounding-box diagonal accepted: volumes (diagonal³) and wrench products stay
/// far from underflow and overflow, and any physical unit fits.
pub const MIN_DIAGONAL: f64 = 1e-30;
/// Largest bounding-box diagonal accepted (see `MIN_DIAGONAL`).
pub const MAX_DIAGONAL: f64 = 1e30;
/// Largest distance of the bounding-box centre from the origin, in diagonals: a world coordinate then
/// carries the object's shape to 1e6 × 2.2e-16 ≈ 2e-10 of its size, well inside the 1e-7 the
/// verification allows (at 1e12 diagonals contacts would be 3.5e-5 off the surface).
pub const MAX_OFFSET_RATIO: f64 = 1e6;

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn bbox(points: impl Iterator<Item = Vec3>) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    (lo, hi)
}

/// Six times the signed volume, with the tetrahedra apexed at `origin` to limit cancellation.
fn signed_volume6(vertices: &[Vec3], triangles: &[[usize; 3]], origin: &Vec3) -> f64 {
    triangles.iter().map(|t| tet6(vertices, t, origin)).sum()
}

/// Six times the signed volume of the tetrahedron (origin, triangle).
fn tet6(vertices: &[Vec3], t: &[usize; 3], origin: &Vec3) -> f64 {
    let (a, b, c) = (
        vertices[t[0]] - origin,
        vertices[t[1]] - origin,
        vertices[t[2]] - origin,
    );
    a.dot(&b.cross(&c))
}

/// Merges vertices within `tol` of an earlier one of the same group, hashing on a grid of cell `tol` and
/// checking the 27 neighbouring cells. Returns the welded vertex list and the old-to-new index map.
fn weld(vertices: &[Vec3], groups: &[u32], tol: f64) -> (Vec<Vec3>, Vec<usize>) {
    let mut grid: HashMap<(u32, [i64; 3]), Vec<usize>> = HashMap::new();
    let mut welded: Vec<Vec3> = Vec::new();
    let mut map = Vec::with_capacity(vertices.len());
    let cell = |p: &Vec3| {
        [
            (p.x / tol).floor() as i64,
            (p.y / tol).floor() as i64,
            (p.z / tol).floor() as i64,
        ]
    };
    for (p, &group) in vertices.iter().zip(groups) {
        let c = cell(p);
        let mut found: Option<usize> = None;
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = grid.get(&(group, [c[0] + dx, c[1] + dy, c[2] + dz])) {
                        for &w in list {
                            if (welded[w] - p).norm() <= tol && found.is_none_or(|f| w < f) {
                                found = Some(w);
                            }
                        }
                    }
                }
            }
        }
        let id = found.unwrap_or_else(|| {
            welded.push(*p);
            grid.entry((group, c)).or_default().push(welded.len() - 1);
            welded.len() - 1
        });
        map.push(id);
    }
    (welded, map)
}

impl TriMesh {
    /// Welds, validates and orients outward a raw triangle soup. Vertices are renumbered in order
    /// of first use; vertices no triangle uses are dropped (they are not part of the surface and
    /// must not enlarge the bbox or r_max). Triangles keep their order.
    pub fn from_raw(vertices: Vec<Vec3>, file_triangles: Vec<[usize; 3]>) -> Result<TriMesh, MeshError> {
        let triangles = &file_triangles;
        if triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        if let Some((i, v)) = vertices
            .iter()
            .enumerate()
            .find(|(_, v)| !v.iter().all(|c| c.is_finite()))
        {
            return Err(MeshError::NonFinite {
                vertex: i,
                x: v.x,
                y: v.y,
                z: v.z,
            });
        }
        for (t, tri) in triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i >= vertices.len()) {
                let shown = if i == usize::MAX {
                    "a negative index".to_string()
                } else {
                    format!("vertex {i}")
                };
                return Err(MeshError::IndexOutOfRange {
                    detail: format!("triangle {t} uses {shown} but there are {} vertices", vertices.len()),
                });
            }
        }
        if triangles.len() < 4 {
            return Err(MeshError::TooFewTriangles { count: triangles.len() });
        }

        // Keep only used vertices, in first-use order, so the result depends neither on unused data nor
        // on how a reader numbered the vertices (a face's polygon starts at its lowest-numbered one).
        let mut remap = vec![usize::MAX; vertices.len()];
        let mut used = Vec::new();
        for tri in triangles {
            for &i in tri {
                if remap[i] == usize::MAX {
                    remap[i] = used.len();
                    used.push(vertices[i]);
                }
            }
        }
        let (lo, hi) = bbox(used.iter().copied());
        // the diagonal from scaled extents, so that a huge object reports its size instead of inf
        let extent = hi - lo;
        let big = extent.amax();
        let diag = if big > 0.0 { big * (extent / big).norm() } else { 0.0 };
        if !(MIN_DIAGONAL..=MAX_DIAGONAL).contains(&diag) {
            return Err(MeshError::SizeOutOfRange { diagonal: diag });
        }
        let ratio = ((hi + lo) * 0.5).amax() / diag;
        if ratio > MAX_OFFSET_RATIO {
            return Err(MeshError::FarFromOrigin { ratio });
        }
        let triangles: Vec<[usize; 3]> = triangles.iter().map(|t| t.map(|i| remap[i])).collect();
        let result = TriMesh::welded_solid(&used, &triangles, &vec![0; used.len()], &file_triangles, lo, hi, diag);
        match result {
            // Convex pieces that touch at a vertex or along an edge (decompositions do) weld into one
            // pinched or non-manifold shell; welded each on its own, they may be the pieces of one union.
            Err(MeshError::NonManifold { .. } | MeshError::PinchedVertex { .. }) => {
                let (labels, count) = compound::shell_labels(used.len(), &triangles);
                let mut groups = vec![0; used.len()];
                for (t, &label) in triangles.iter().zip(&labels) {
                    t.iter().for_each(|&v| groups[v] = label);
                }
                match count {
                    1 => result,
                    _ => TriMesh::welded_solid(&used, &triangles, &groups, &file_triangles, lo, hi, diag).or(result),
                }
            }
            other => other,
        }
    }

    /// Welds `vertices` within each of their `groups`, then removes or refuses degenerate triangles and
    /// validates the surface; `file_triangles` name a degenerate triangle as the file has it.
    fn welded_solid(
        used: &[Vec3],
        triangles: &[[usize; 3]],
        groups: &[u32],
        file_triangles: &[[usize; 3]],
        lo: Vec3,
        hi: Vec3,
        diag: f64,
    ) -> Result<TriMesh, MeshError> {
        let (welded, weld_map) = weld(used, groups, WELD_TOLERANCE * diag);
        let tris: Vec<[usize; 3]> = triangles.iter().map(|t| t.map(|i| weld_map[i])).collect();

        let area_tol = DEGENERATE_AREA_TOLERANCE * diag * diag;
        let first_degenerate = tris
            .iter()
            .enumerate()
            .find_map(|(t, tri)| repair::degeneracy(&welded, tri, area_tol).map(|d| (t, d)));
        let mut repaired = tris.clone();
        let removed = match first_degenerate {
            None => 0,
            Some(_) => match repair::remove_degenerate(&welded, &mut repaired, area_tol) {
                Some(n) => n,
                None => usize::MAX,
            },
        };
        // a collapsed sliver often leaves a fold behind: two triangles on the same corners, wound
        // against each other, which enclose nothing
        let folded = if removed == usize::MAX {
            0
        } else {
            repair::remove_folds(&mut repaired)
        };
        let Some((t, kind)) = first_degenerate else {
            if folded == 0 {
                return TriMesh::validated(welded, tris, lo, hi, diag);
            }
            // without its folds the surface must be closed, else it is refused as it stands
            return match TriMesh::validated_compact(&welded, repaired, lo, hi, diag) {
                Ok(mut mesh) => {
                    mesh.removed_triangles = folded;
                    Ok(mesh)
                }
                Err(_) => TriMesh::validated(welded, tris, lo, hi, diag),
            };
        };
        let error = MeshError::DegenerateTriangle {
            triangle: t,
            vertices: file_triangles[t],
            reason: match kind {
                Degeneracy::Collapsed => "two corners are the same vertex after welding".to_string(),
                Degeneracy::Flat(area) => format!("area {area:e} is below the tolerance {area_tol:e}"),
            },
        };
        if removed == usize::MAX {
            return Err(error);
        }
        // Removed only if the rest is closed (else refused as before); what is wrong with that closed
        // rest is reported as such.
        let mut mesh = TriMesh::validated_compact(&welded, repaired, lo, hi, diag).map_err(|e| match e {
            // an open or non-manifold rest: the degenerate triangle was needed, so it is the error
            MeshError::OpenMesh { .. } | MeshError::NonManifold { .. } | MeshError::InconsistentOrientation { .. } => {
                error
            }
            other => other,
        })?;
        mesh.removed_triangles = removed + folded;
        Ok(mesh)
    }

    /// [`Self::validated`] after dropping the vertices no triangle uses any more (the others keep
    /// their order).
    fn validated_compact(
        welded: &[Vec3],
        tris: Vec<[usize; 3]>,
        lo: Vec3,
        hi: Vec3,
        diag: f64,
    ) -> Result<TriMesh, MeshError> {
        let kept = compacted(welded, tris);
        TriMesh::validated(kept.vertices, kept.triangles, lo, hi, diag)
    }

    /// The checks on a welded surface without degenerate triangles: closed, manifold, one solid, volume,
    /// no self-intersection; then wound outward.
    fn validated(
        welded: Vec<Vec3>,
        mut tris: Vec<[usize; 3]>,
        lo: Vec3,
        hi: Vec3,
        diag: f64,
    ) -> Result<TriMesh, MeshError> {
        check_topology(&welded, &tris)?;
        solid::check_vertex_fans(&welded, &tris)?;
        let (shells, count) = compound::shell_labels(welded.len(), &tris);
        let shell_volumes6 = compound::shell_volumes6(&welded, &tris, &shells, count, &((lo + hi) * 0.5));
        if count > 1 {
            compound::check_pieces(&welded, &tris, &shells, count, &shell_volumes6, diag)?;
        }

        let volume6: f64 = shell_volumes6.iter().sum();
        let tolerance = ZERO_VOLUME_TOLERANCE * diag.powi(3);
        let volume = volume6 / 6.0;
        if volume.is_nan() || volume.abs() <= tolerance {
            return Err(MeshError::ZeroVolume { volume, tolerance });
        }
        if let Some((a, b)) = solid::self_intersection(&welded, &tris, &shells, diag) {
            return Err(MeshError::SelfIntersection { a, b });
        }
        if volume6 < 0.0 {
            for t in &mut tris {
                t.swap(1, 2);
            }
        }
        Ok(TriMesh {
            vertices: welded,
            triangles: tris,
            removed_triangles: 0,
        })
    }

    /// Volume, centroid, r_max and bounding box of the enclosed solid (uniform density); for convex
    /// pieces, of their union.
    pub fn mass_properties(&self) -> MassProperties {
        let (bbox_min, bbox_max) = bbox(self.vertices.iter().copied());
        let origin = (bbox_min + bbox_max) * 0.5;
        let diag = (bbox_max - bbox_min).norm();
        let (shells, count) = compound::shell_labels(self.vertices.len(), &self.triangles);
        // Loading checked the pieces within the budget; a rigid motion or scaling keeps their overlaps.
        let union = (count > 1)
            .then(|| {
                let budget = 2 * compound::MAX_PIECE_INTERSECTIONS;
                compound::union_volume_centroid(&self.vertices, &self.triangles, &shells, count, diag, budget)
            })
            .flatten();
        let (volume, center_of_mass) = union.unwrap_or_else(|| {
            let mut volume6 = 0.0;
            let mut moment = Vec3::zeros();
            for t in &self.triangles {
                let v6 = tet6(&self.vertices, t, &origin);
                volume6 += v6;
                // Centroid of the tetrahedron (origin, a, b, c) is (a + b + c) / 4.
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                moment += (a + b + c - origin * 3.0) * (v6 / 4.0);
            }
            (volume6 / 6.0, origin + moment / volume6)
        });
        let r_max = self
            .vertices
            .iter()
            .map(|v| (v - center_of_mass).norm())
            .fold(0.0, f64::max);
        MassProperties {
            volume,
            center_of_mass,
            r_max,
            bbox_min,
            bbox_max,
            bbox_diagonal: (bbox_max - bbox_min).norm(),
        }
    }

    /// Length of the bounding box's diagonal, the scale every relative tolerance multiplies.
    pub fn bbox_diagonal(&self) -> f64 {
        let (lo, hi) = bbox(self.vertices.iter().copied());
        (hi - lo).norm()
    }

    /// Number of shells: 1 for an ordinary solid, more for the union of convex pieces (`compound`).
    pub fn pieces(&self) -> usize {
        compound::shell_labels(self.vertices.len(), &self.triangles).1
    }

    /// The triangles of each shell (vertex-connected surface), shells in order of their first triangle.
    pub fn shells(&self) -> Vec<Vec<usize>> {
        let (labels, count) = compound::shell_labels(self.vertices.len(), &self.triangles);
        let mut out = vec![Vec::new(); count];
        for (t, &l) in labels.iter().enumerate() {
            out[l as usize].push(t);
        }
        out
    }

    /// Whether the plane `normal · x = offset` (inward `normal`) has the whole object on its inner side,
    /// up to `tol`: a face in it lies on the boundary of the solid even when the solid is a union.
    pub fn supported_by(&self, normal: &Vec3, offset: f64, tol: f64) -> bool {
        compound::supports(&self.vertices, normal, offset, tol)
    }

    /// Applies `f` to every vertex; if `f` mirrors space the winding is flipped to stay outward.
    /// Topology is kept as is, so `f` should be injective (a rigid motion, scaling or reflection).
    pub fn transformed(&self, f: impl Fn(&Vec3) -> Vec3) -> TriMesh {
        let vertices: Vec<Vec3> = self.vertices.iter().map(f).collect();
        let mut triangles = self.triangles.clone();
        let (lo, hi) = bbox(vertices.iter().copied());
        if signed_volume6(&vertices, &triangles, &((lo + hi) * 0.5)) < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        TriMesh {
            vertices,
            triangles,
            removed_triangles: self.removed_triangles,
        }
    }

    /// Inward unit normal of every triangle, in triangle order: the face normals of a mesh with no
    /// coplanar neighbours (the icospheres) without running [`crate::faces::extract_faces`].
    pub fn triangle_normals(&self) -> Vec<Vec3> {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                -(b - a).cross(&(c - a)).normalize()
            })
            .collect()
    }

    /// `p` put back on the real triangles of its face (those whose inward normal is within
    /// [`SNAP_ANGLE`] of `inward`) when it is farther than `keep_within` from them; `p` itself
    /// otherwise, or when there are none. A planar face merges triangles that are only coplanar within
    /// the face tolerances (METHOD.md §3), so a point placed on the merged polygon can be off the real
    /// surface by up to that tolerance; points already close (exactly planar faces, float32 rounding)
    /// stay as constructed. The point moves along `along` (the contact's force direction) onto the
    /// nearest triangle it meets that way, which leaves the force's line, and so the grasp's
    /// equilibrium, unchanged; only where no triangle is met does it go to the nearest point.
    pub fn snap_to_surface(&self, p: &Vec3, inward: &Vec3, along: &Vec3, keep_within: f64) -> Vec3 {
        let cos = SNAP_ANGLE.cos();
        let face: Vec<[Vec3; 3]> = self
            .triangles
            .iter()
            .map(|t| [self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]])
            .filter(|[a, b, c]| {
                let n = (c - a).cross(&(b - a)); // inward for an outward-wound triangle
                n.dot(inward) >= cos * n.norm() * inward.norm()
            })
            .collect();
        let nearest = face
            .iter()
            .map(|[a, b, c]| closest_on_triangle(p, a, b, c))
            .min_by(|x, y| (x - p).norm_squared().total_cmp(&(y - p).norm_squared()))
            .unwrap_or(*p);
        if (nearest - p).norm() <= keep_within {
            return *p;
        }
        // p + t·along on a triangle's plane, kept where it lies in that triangle (within rounding)
        let on_line = face
            .iter()
            .filter_map(|[a, b, c]| {
                let n = (c - a).cross(&(b - a));
                let facing = n.dot(along);
                if !(facing.abs() > 0.1 * n.norm() * along.norm()) {
                    return None;
                }
                let t = n.dot(&(a - p)) / facing;
                let q = p + along * t;
                ((closest_on_triangle(&q, a, b, c) - q).norm() <= 1e-3 * keep_within).then_some((t.abs(), q))
            })
            .min_by(|x, y| x.0.total_cmp(&y.0));
        // a force inside its friction cone meets the plane after about distance / cos(angle to normal)
        match on_line {
            Some((t, q)) if t <= 4.0 * (nearest - p).norm() => q,
            _ => nearest,
        }
    }

    /// Total surface area.
    pub fn surface_area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let (a, b, c) = (self.vertices[t[0]], self.vertices[t[1]], self.vertices[t[2]]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum()
    }
}

/// The point of triangle abc nearest to p (Ericson, Real-Time Collision Detection, 5.1.5).
fn closest_on_triangle(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return *a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return *b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return *c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// `tris` over the vertices of `welded` they use, which keep their order (not validated).
fn compacted(welded: &[Vec3], mut tris: Vec<[usize; 3]>) -> TriMesh {
    let mut used = vec![false; welded.len()];
    tris.iter().flatten().for_each(|&v| used[v] = true);
    let mut remap = vec![usize::MAX; welded.len()];
    let mut vertices = Vec::with_capacity(welded.len());
    for (i, _) in used.iter().enumerate().filter(|(_, &u)| u) {
        remap[i] = vertices.len();
        vertices.push(welded[i]);
    }
    tris.iter_mut().flatten().for_each(|v| *v = remap[*v]);
    TriMesh {
        vertices,
        triangles: tris,
        removed_triangles: 0,
    }
}

/// Every undirected edge must have exactly two triangles that traverse it in opposite directions.
/// Problems are reported non-manifold first, then open, then orientation, each at its smallest edge,
/// so the message does not depend on hash order.
fn check_topology(vertices: &[Vec3], tris: &[[usize; 3]]) -> Result<(), MeshError> {
    // Undirected edge -> (uses a->b with a<b, uses b->a).
    let mut edges: HashMap<(usize, usize), (u32, u32)> = HashMap::with_capacity(tris.len() * 3 / 2);
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            if a < b {
                e.0 += 1;
            } else {
                e.1 += 1;
            }
        }
    }
    let mut sorted: Vec<_> = edges.into_iter().collect();
    sorted.sort_unstable_by_key(|(k, _)| *k);
    let pts = |a: usize, b: usize| (arr(&vertices[a]), arr(&vertices[b]));
    if let Some(&((a, b), (f, r))) = sorted.iter().find(|(_, (f, r))| f + r > 2) {
        let (pa, pb) = pts(a, b);
        return Err(MeshError::NonManifold {
            a,
            b,
            pa,
            pb,
            count: (f + r) as usize,
        });
    }
    if let Some(&((a, b), (f, _))) = sorted.iter().find(|(_, (f, r))| f + r == 1) {
        let (a, b) = if f == 1 { (a, b) } else { (b, a) };
        let (pa, pb) = pts(a, b);
        return Err(MeshError::OpenMesh { a, b, pa, pb });
    }
    if let Some(&((a, b), (f, _))) = sorted.iter().find(|(_, (f, r))| *f == 2 || *r == 2) {
        let (a, b) = if f == 2 { (a, b) } else { (b, a) };
        let (pa, pb) = pts(a, b);
        return Err(MeshError::InconsistentOrientation { a, b, pa, pb });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square of two triangles bent by 1e-6 along its diagonal: a point on the merged plane goes
    /// back onto the real triangle along the force, so its moment about any point is unchanged.
    #[test]
    fn snapping_moves_a_contact_along_its_force_line() {
        let mesh = TriMesh {
            vertices: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 1e-6),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            // wound clockwise seen from +z: outward normal −z, inward +z
            triangles: vec![[0, 2, 1], [0, 3, 2]],
            removed_triangles: 0,
        };
        let inward = Vec3::new(0.0, 0.0, 1.0);
        let p = Vec3::new(0.7, 0.2, 0.0); // on the merged plane z = 0, below triangle 0-1-2
        let force = Vec3::new(0.3, -0.2, 1.0).normalize();
        let q = mesh.snap_to_surface(&p, &inward, &force, 1e-9);
        let [a, b, c] = [0, 2, 1].map(|i| mesh.vertices[i]);
        assert!(
            (closest_on_triangle(&q, &a, &b, &c) - q).norm() < 1e-15,
            "{q:?} on the triangle"
        );
        assert!(
            (q - p).cross(&force).norm() < 1e-15,
            "{q:?} on the force's line through {p:?}"
        );
        assert!((q - p).norm() > 1e-8, "it moved");
        // within keep_within nothing moves
        assert_eq!(mesh.snap_to_surface(&p, &inward, &force, 1e-5), p);
        // a force along the plane meets no triangle: the nearest point
        let flat = Vec3::new(1.0, 0.0, 0.0);
        let r = mesh.snap_to_surface(&p, &inward, &flat, 1e-9);
        assert!((r - closest_on_triangle(&p, &a, &b, &c)).norm() < 1e-15);
    }
}
