//! The object a plan runs on: its mesh loaded and checked, its faces extracted, its mass properties.

use super::{ms, PlanError};
use crate::faces::{extract_faces, Face, FaceOptions};
use crate::geom::to_array;
use crate::mesh::{load_mesh, MassProperties, TriMesh};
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
    /// Wall time of reading and validating the mesh file, in milliseconds (0 for `from_mesh`).
    pub load_ms: f64,
    /// Wall time of splitting the mesh into faces, in milliseconds.
    pub faces_ms: f64,
}

impl Object {
    /// Loads, validates and splits a mesh file into faces.
    pub fn load(path: &Path) -> Result<Object, PlanError> {
        let t = Instant::now();
        let mesh = load_mesh(path)?;
        let load_ms = ms(t);
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut obj = Object::from_mesh(name, mesh)?;
        obj.load_ms = load_ms;
        Ok(obj)
    }

    /// Splits an already validated mesh into faces.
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
