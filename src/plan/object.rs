//! The object a plan runs on: its mesh loaded and checked, its faces extracted, its mass properties.

use super::{ms, PlanError};
use crate::faces::{approximate_faces, extract_faces, Approximation, ApproximationOptions, Face, FaceOptions};
use crate::geom::{to_array, Vec3};
use crate::mesh::{load_mesh, load_repairing, Loaded, MassProperties, Repaired, RepairedSolid, SurfaceIndex, TriMesh};
use crate::report::FaceJson;
use std::path::Path;
use std::time::Instant;

/// A loaded object: its mesh, planar convex faces and mass properties.
#[derive(Clone, Debug)]
pub struct Object {
    /// Display name: the mesh file's name, or what the caller passed to `from_mesh`.
    pub name: String,
    /// The validated triangle mesh.
    pub mesh: TriMesh,
    /// The planar convex faces, `id` equal to their index (of a union of convex pieces, only those on
    /// its convex hull).
    pub faces: Vec<Face>,
    /// Volume, centre of mass and size of the mesh.
    pub mass: MassProperties,
    /// Faces of a union of convex pieces that are not on the object's convex hull (inside another piece
    /// or in a concavity): left out of `faces`, since only hull faces are known to be on the surface.
    pub inner_faces: usize,
    /// When `faces` approximate the surface instead of being its own planar faces: what was done, and
    /// the file's triangles that every grasp is certified on.
    pub approximation: Option<ObjectApproximation>,
    /// When the file's surface is not one closed solid and was taken as it stands (`--repair`).
    pub repair: Option<ObjectRepair>,
    /// Wall time of reading and validating the mesh file, in milliseconds (0 for `from_mesh`).
    pub load_ms: f64,
    /// Wall time of splitting the mesh into faces, in milliseconds.
    pub faces_ms: f64,
}

/// An object's approximate faces: what was done, and the surface they are certified on.
#[derive(Clone, Debug)]
pub struct ObjectApproximation {
    /// Tolerances used, distances measured.
    pub stats: Approximation,
    /// Planar faces of the file itself.
    pub faces_before: usize,
    /// The file's triangles, for the certification of every grasp on them.
    pub surface: SurfaceIndex,
    /// The options the faces were made with.
    pub options: ApproximationOptions,
}

/// What `--repair` did to a file whose surface is not one closed solid.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectRepair {
    /// The defect, as loading without `--repair` reports it.
    pub defect: String,
    /// `as-wound` (the surface itself: it only crosses itself) or `convex-hull`.
    pub solid: &'static str,
    /// Largest distance from the solid's boundary to the file's triangles (object units).
    pub max_distance: f64,
    /// Closed shells of the solid.
    pub pieces: usize,
}

impl ObjectRepair {
    /// The report's block, for an object of diagonal `diag`.
    pub fn json(&self, diag: f64) -> crate::report::RepairJson {
        crate::report::RepairJson {
            defect: self.defect.clone(),
            solid: self.solid.to_string(),
            max_distance: self.max_distance,
            max_distance_relative: self.max_distance / diag,
        }
    }
}

/// When the planner works on approximate faces (`faces::approximate`) instead of the file's own.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Approximate {
    /// When the file has more than [`APPROXIMATE_ABOVE`] planar faces.
    #[default]
    Auto,
    /// Never: the exact search on the file's faces, however many.
    Never,
    /// Always.
    Always,
}

impl ObjectApproximation {
    /// The report's block for an object of `faces_after` faces and diagonal `diag`, with the
    /// certification's outcome: per set tried, the grasps built and those certified.
    pub fn json(
        &self,
        faces_after: usize,
        diag: f64,
        tried: &[(usize, Vec<crate::report::GraspJson>)],
    ) -> crate::report::ApproximationJson {
        let s = &self.stats;
        crate::report::ApproximationJson {
            method: "planar-regions".to_string(),
            faces_before: self.faces_before,
            faces_after,
            regions: s.regions,
            distance_tolerance: s.distance_tolerance,
            angle_tolerance_deg: s.angle_tolerance.to_degrees(),
            max_distance: s.max_distance,
            max_distance_relative: s.max_distance / diag,
            area_covered: s.area_covered,
            grasps_planned: tried.iter().map(|(n, _)| n).sum(),
            grasps_certified: tried.iter().map(|(_, c)| c.len()).sum(),
            sets_tried: tried.len(),
        }
    }
}

impl Approximate {
    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Approximate::Auto => "auto",
            Approximate::Never => "off",
            Approximate::Always => "on",
        }
    }
}

pub use crate::core::APPROXIMATE_ABOVE;

/// How an object is prepared for planning.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ObjectOptions {
    /// Whether to approximate.
    pub approximate: Approximate,
    /// How coarsely.
    pub approximation: ApproximationOptions,
    /// Plan on a file whose surface is not one closed solid, as it stands (`mesh::soup`): contacts
    /// on its triangles only, the solid the surface itself (it only crosses itself) or its convex
    /// hull. Off: such a file is refused, the error naming `--repair`.
    pub repair: bool,
}

impl ObjectOptions {
    /// The file's own faces, never an approximation (what `evaluate`, `optimum` and `regions` need:
    /// they read the faces as the file has them).
    pub fn exact() -> ObjectOptions {
        ObjectOptions {
            approximate: Approximate::Never,
            ..ObjectOptions::default()
        }
    }
}

impl Object {
    /// Loads, validates and splits a mesh file into its own planar faces.
    pub fn load(path: &Path) -> Result<Object, PlanError> {
        Object::load_with(path, &ObjectOptions::exact())
    }

    /// Loads and validates a mesh file (or, with `options.repair`, takes a surface that is not one
    /// solid as it stands), and gives it faces as `options` say.
    pub fn load_with(path: &Path, options: &ObjectOptions) -> Result<Object, PlanError> {
        let t = Instant::now();
        let loaded = if options.repair {
            load_repairing(path)?
        } else {
            Loaded::Solid(load_mesh(path).map_err(|e| match e.repairable() {
                true => PlanError::NeedsRepair(e),
                false => PlanError::Mesh(e),
            })?)
        };
        let load_ms = ms(t);
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut obj = match loaded {
            Loaded::Solid(mesh) => Object::from_mesh_with(name, mesh, options)?,
            Loaded::Repaired(r) => Object::from_repaired(name, r, options)?,
        };
        obj.load_ms = load_ms;
        Ok(obj)
    }

    /// An object from raw vertices and triangles (a binding's arrays), validated like a file, or with
    /// `options.repair` taken as it stands when it is not one solid; faces as `options` say.
    pub fn from_raw_with(
        name: String,
        vertices: Vec<Vec3>,
        triangles: Vec<[usize; 3]>,
        options: &ObjectOptions,
    ) -> Result<Object, PlanError> {
        let kept = options.repair.then(|| (vertices.clone(), triangles.clone()));
        match (TriMesh::from_raw(vertices, triangles), kept) {
            (Ok(mesh), _) => Object::from_mesh_with(name, mesh, options),
            (Err(e), Some((v, t))) if e.repairable() => {
                Object::from_repaired(name, TriMesh::repaired(v, t, e)?, options)
            }
            (Err(e), None) if e.repairable() => Err(PlanError::NeedsRepair(e)),
            (Err(e), _) => Err(PlanError::Mesh(e)),
        }
    }

    /// An object on a surface taken as it stands: approximate faces over its triangles (always: they
    /// are the only surface a contact may touch, and certification puts every grasp back on them),
    /// the mass properties of the solid it stands for.
    pub fn from_repaired(name: String, r: Repaired, options: &ObjectOptions) -> Result<Object, PlanError> {
        let t = Instant::now();
        let (mass, pieces) = match &r.solid {
            RepairedSolid::AsWound => (r.surface.mass_properties(), r.surface.pieces()),
            RepairedSolid::ConvexHull(hull) => (hull.mass_properties(), 1),
        };
        let faces_before =
            extract_faces(&r.surface, &FaceOptions::default()).map_or(r.surface.triangles.len(), |f| f.len());
        let obj = Object {
            name,
            inner_faces: 0,
            faces: Vec::new(),
            mass,
            approximation: None,
            repair: Some(ObjectRepair {
                defect: r.defect,
                solid: match r.solid {
                    RepairedSolid::AsWound => "as-wound",
                    RepairedSolid::ConvexHull(_) => "convex-hull",
                },
                max_distance: r.max_distance,
                pieces,
            }),
            mesh: r.surface,
            load_ms: 0.0,
            faces_ms: 0.0,
        };
        let mut obj = obj.approximated(&ObjectOptions {
            approximate: Approximate::Always,
            ..*options
        })?;
        if let Some(a) = &mut obj.approximation {
            a.faces_before = faces_before;
        }
        obj.faces_ms = ms(t);
        Ok(obj)
    }

    /// [`Object::from_mesh`], then the approximate faces where `options` ask for them.
    pub fn from_mesh_with(name: String, mesh: TriMesh, options: &ObjectOptions) -> Result<Object, PlanError> {
        Object::from_mesh(name, mesh)?.approximated(options)
    }

    /// The object with approximate faces where `options` ask for them (`Approximate::Auto`: when it
    /// has more than [`APPROXIMATE_ABOVE`] faces of its own), else as it is.
    pub fn approximated(mut self, options: &ObjectOptions) -> Result<Object, PlanError> {
        let wanted = match options.approximate {
            Approximate::Auto => self.faces.len() > APPROXIMATE_ABOVE,
            Approximate::Never => false,
            Approximate::Always => true,
        };
        if !wanted || self.approximation.is_some() {
            return Ok(self);
        }
        let t = Instant::now();
        let surface = SurfaceIndex::new(&self.mesh.vertices, &self.mesh.triangles).ok_or(PlanError::TooFewFaces(0))?;
        let (faces, stats) = approximate_faces(
            &self.mesh.vertices,
            &self.mesh.triangles,
            self.mass.bbox_diagonal,
            &surface,
            &options.approximation,
        )?;
        self.approximation = Some(ObjectApproximation {
            stats,
            faces_before: self.faces.len(),
            surface,
            options: options.approximation,
        });
        self.faces = faces;
        self.inner_faces = 0;
        self.faces_ms += ms(t);
        Ok(self)
    }

    /// The object on approximate faces half as many as it has now (`None` when its faces are the file's
    /// own): what a plan falls back to when its budget ends before any set is ranked.
    pub fn coarser(&self) -> Result<Option<Object>, PlanError> {
        let Some(a) = &self.approximation else {
            return Ok(None);
        };
        let approximation = ApproximationOptions {
            max_faces: (self.faces.len() / 2).max(4),
            ..a.options
        };
        let (faces, stats) = approximate_faces(
            &self.mesh.vertices,
            &self.mesh.triangles,
            self.mass.bbox_diagonal,
            &a.surface,
            &approximation,
        )?;
        let mut coarser = self.clone();
        coarser.faces = faces;
        coarser.approximation = Some(ObjectApproximation {
            stats,
            options: approximation,
            ..a.clone()
        });
        Ok(Some(coarser))
    }

    /// Splits an already validated mesh into its own planar faces.
    pub fn from_mesh(name: String, mesh: TriMesh) -> Result<Object, PlanError> {
        let t = Instant::now();
        let options = FaceOptions::default();
        let mut faces = extract_faces(&mesh, &options)?;
        let mass = mesh.mass_properties();
        let all = faces.len();
        if mesh.pieces() > 1 {
            let tol = options.distance_tolerance * mass.bbox_diagonal;
            faces.retain(|f| mesh.supported_by(&f.normal, f.offset, tol));
            for (id, f) in faces.iter_mut().enumerate() {
                f.id = id;
            }
        }
        let faces_ms = ms(t);
        Ok(Object {
            name,
            mesh,
            inner_faces: all - faces.len(),
            faces,
            mass,
            approximation: None,
            repair: None,
            load_ms: 0.0,
            faces_ms,
        })
    }

    /// The faces as they are written in the report.
    pub fn face_json(&self) -> Vec<FaceJson> {
        self.faces
            .iter()
            .map(|f| FaceJson {
                id: f.id,
                normal: to_array(&f.normal),
                vertices: f.vertices.iter().map(to_array).collect(),
            })
            .collect()
    }
}
