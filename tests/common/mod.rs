//! Shared helpers of the integration tests: the bundled meshes and a plan runner.
#![allow(dead_code)] // each test binary uses a different subset

use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::report::PlanReport;
use quadgrasp::screen::cpu::CpuScreen;
use std::path::PathBuf;

pub fn mesh_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples/meshes")
        .join(name)
}

/// The bundled meshes up to 32 faces (icosphere_2/3 are for scale, not for per-grasp tests).
pub const SMALL_MESHES: [&str; 13] = [
    "tetrahedron.obj",
    "cube.obj",
    "octahedron.obj",
    "triangular_prism.obj",
    "hexagonal_prism.obj",
    "cuboctahedron.obj",
    "truncated_octahedron.obj",
    "truncated_octahedron.stl",
    "tetrakis_hexahedron.obj",
    "truncated_icosahedron.obj",
    "l_bracket.obj",
    "l_bracket.off",
    "plate_with_hole.obj",
];

pub fn plan_object(object: &Object, options: PlanOptions) -> PlanReport {
    Planner::new(object, options)
        .unwrap()
        .plan(&mut CpuScreen::default())
        .unwrap()
}

pub fn load(name: &str) -> Object {
    Object::load(&mesh_path(name)).unwrap()
}
