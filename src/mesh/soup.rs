//! `--repair`: a file whose surface is not one closed solid (a hole, a missing cap, non-manifold
//! edges, crossing triangles, separate shells) is taken as it stands. Its triangles stay the surface a
//! contact may touch; the solid its mass properties come from is either the surface itself, wound as it
//! is (it only crosses itself: the signed volume integral gives what it winds around), or else its
//! convex hull, the one closed solid always near the file. How far that solid is from the file's
//! triangles is measured and reported.

use super::{bbox, repair, weld, MeshError, SurfaceIndex, TriMesh};
use crate::core::tolerance::{DEGENERATE_AREA_TOLERANCE, WELD_TOLERANCE};
use crate::geom::Vec3;

/// The solid a repaired surface stands for.
#[derive(Clone, Debug, PartialEq)]
pub enum RepairedSolid {
    /// The surface itself: closed and manifold, it only crosses itself.
    AsWound,
    /// The convex hull of the file's vertices, wound outward.
    ConvexHull(TriMesh),
}

/// A surface `TriMesh::from_raw` refused, taken as it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Repaired {
    /// The file's triangles, welded, without degenerate ones or folds, wound outward as a whole (not
    /// validated: it may be open or non-manifold).
    pub surface: TriMesh,
    /// The solid its mass properties come from.
    pub solid: RepairedSolid,
    /// What was wrong, as `from_raw` says it.
    pub defect: String,
    /// Largest distance from the solid's boundary to the file's triangles, measured at the hull
    /// triangles' corners, edge midpoints and centroids (0 for `AsWound`).
    pub max_distance: f64,
}

impl MeshError {
    /// Whether `--repair` can plan on a file refused with this error: the file is read and has
    /// triangles, but its surface is not one closed solid.
    pub fn repairable(&self) -> bool {
        matches!(
            self,
            MeshError::OpenMesh { .. }
                | MeshError::NonManifold { .. }
                | MeshError::InconsistentOrientation { .. }
                | MeshError::SelfIntersection { .. }
                | MeshError::SeparateSolids { .. }
                | MeshError::NestedShells { .. }
                | MeshError::PinchedVertex { .. }
                | MeshError::DegenerateTriangle { .. }
        )
    }
}

impl TriMesh {
    /// The file's triangles as they stand, with the solid they stand for, after `from_raw` refused
    /// them for `defect` (a repairable one); an error when nothing closed is near them (the triangles
    /// are all degenerate, or their hull is flat).
    pub fn repaired(
        vertices: Vec<Vec3>,
        file_triangles: Vec<[usize; 3]>,
        defect: MeshError,
    ) -> Result<Repaired, MeshError> {
        let (lo, hi) = bbox(file_triangles.iter().flatten().map(|&i| vertices[i]));
        let diag = (hi - lo).norm();
        let (welded, map) = weld(&vertices, &vec![0; vertices.len()], WELD_TOLERANCE * diag);
        let area_tol = DEGENERATE_AREA_TOLERANCE * diag * diag;
        let mut tris: Vec<[usize; 3]> = file_triangles
            .iter()
            .map(|t| t.map(|i| map[i]))
            .filter(|t| repair::degeneracy(&welded, t, area_tol).is_none())
            .collect();
        let removed = file_triangles.len() - tris.len() + repair::remove_folds(&mut tris);
        if tris.is_empty() {
            return Err(defect);
        }
        let mut surface = super::compacted(&welded, tris);
        surface.removed_triangles = removed;
        // wound outward as a whole: the signed volume about the centre is positive
        let centre = (lo + hi) * 0.5;
        if super::signed_volume6(&surface.vertices, &surface.triangles, &centre) < 0.0 {
            surface.triangles.iter_mut().for_each(|t| t.swap(1, 2));
        }
        let as_wound = matches!(defect, MeshError::SelfIntersection { .. });
        let (solid, max_distance) = if as_wound {
            (RepairedSolid::AsWound, 0.0)
        } else {
            let hull = convex_hull(&surface.vertices).ok_or(MeshError::ZeroVolume {
                volume: 0.0,
                tolerance: 0.0,
            })?;
            let index = SurfaceIndex::new(&surface.vertices, &surface.triangles).ok_or(MeshError::Empty)?;
            let far = hull
                .triangles
                .iter()
                .flat_map(|t| {
                    let [a, b, c] = t.map(|i| hull.vertices[i]);
                    [(a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5, (a + b + c) / 3.0]
                })
                .map(|p| index.nearest(&p).distance)
                .fold(0.0, f64::max);
            (RepairedSolid::ConvexHull(hull), far)
        };
        Ok(Repaired {
            surface,
            solid,
            defect: super::read::one_line(&defect.to_string()),
            max_distance,
        })
    }
}

/// The convex hull of `points` as an outward-wound mesh; `None` when it is flat.
fn convex_hull(points: &[Vec3]) -> Option<TriMesh> {
    let pts: Vec<nalgebra::Point3<f64>> = points.iter().map(|p| nalgebra::Point3::from(*p)).collect();
    let (verts, tris) = parry3d_f64::transformation::try_convex_hull(&pts).ok()?;
    let mut hull = TriMesh {
        vertices: verts.iter().map(|p| p.coords).collect(),
        triangles: tris.iter().map(|t| t.map(|i| i as usize)).collect(),
        removed_triangles: 0,
    };
    let (lo, hi) = bbox(hull.vertices.iter().copied());
    let v6 = super::signed_volume6(&hull.vertices, &hull.triangles, &((lo + hi) * 0.5));
    if !(v6.abs() > 0.0) || hull.triangles.len() < 4 {
        return None;
    }
    if v6 < 0.0 {
        hull.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    Some(hull)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's 12 triangles, outward.
    fn cube() -> (Vec<Vec3>, Vec<[usize; 3]>) {
        let v = (0..8)
            .map(|i| Vec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ];
        (v, t)
    }

    #[test]
    fn an_open_box_stands_for_its_hull() {
        let (v, mut t) = cube();
        // no lid: the top face's two triangles are missing
        t.retain(|tri| !tri.iter().all(|&i| i >= 4));
        let err = TriMesh::from_raw(v.clone(), t.clone()).expect_err("open");
        assert!(err.repairable(), "{err}");
        let r = TriMesh::repaired(v, t, err).expect("repaired");
        assert_eq!(r.surface.triangles.len(), 10);
        let RepairedSolid::ConvexHull(hull) = &r.solid else {
            panic!("a hull")
        };
        let m = hull.mass_properties();
        assert!((m.volume - 1.0).abs() < 1e-12 && (m.center_of_mass - Vec3::repeat(0.5)).norm() < 1e-12);
        // the lid's centre is half a side from the walls
        assert!((r.max_distance - 0.5).abs() < 1e-12, "{}", r.max_distance);
        assert!(r.defect.contains("open mesh"));
    }

    #[test]
    fn a_reversed_box_is_wound_outward() {
        let (v, mut t) = cube();
        t.iter_mut().for_each(|tri| tri.swap(1, 2));
        t.pop();
        let err = TriMesh::from_raw(v.clone(), t.clone()).expect_err("open");
        let r = TriMesh::repaired(v, t, err).expect("repaired");
        let centre = Vec3::repeat(0.5);
        assert!(super::super::signed_volume6(&r.surface.vertices, &r.surface.triangles, &centre) > 0.0);
    }
}
