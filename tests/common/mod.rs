//! Shared helpers of the integration tests: the bundled meshes and a plan runner.
#![allow(dead_code)] // each test binary uses a different subset

use quadgrasp::geom::Vec3;
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::report::PlanReport;
use quadgrasp::screen::cpu::CpuScreen;
#[cfg(feature = "gpu")]
use quadgrasp::screen::gpu::{GpuContext, GpuScreen};
use quadgrasp::screen::OrientationScreen;
use std::path::PathBuf;
#[cfg(feature = "gpu")]
use std::sync::Arc;

/// The GPU context shared by all tests of a binary (device creation is slow on lavapipe); `None`,
/// after saying so on stderr, where wgpu finds no adapter at all.
#[cfg(feature = "gpu")]
pub fn gpu() -> Option<Arc<GpuContext>> {
    use std::sync::OnceLock;
    static CTX: OnceLock<Option<Arc<GpuContext>>> = OnceLock::new();
    CTX.get_or_init(|| match GpuContext::new(true) {
        Ok(ctx) => Some(Arc::new(ctx)),
        Err(e) => {
            eprintln!("skipping GPU backend: {e}");
            None
        }
    })
    .clone()
}

/// Every backend this machine has: the CPU always, the GPU when an adapter exists.
#[cfg_attr(not(feature = "gpu"), allow(unused_mut))]
pub fn backends() -> Vec<Box<dyn OrientationScreen>> {
    let mut out: Vec<Box<dyn OrientationScreen>> = vec![Box::new(CpuScreen::new())];
    #[cfg(feature = "gpu")]
    if let Some(ctx) = gpu() {
        out.push(Box::new(GpuScreen::new(&ctx).unwrap()));
    }
    out
}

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

/// A reproducer copied from the reliability report (`tests/fixtures/repro/`).
pub fn repro_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/repro")
        .join(name)
}

pub fn plan_object(object: &Object, options: PlanOptions) -> PlanReport {
    Planner::new(object, options)
        .unwrap()
        .plan(&mut CpuScreen::default())
        .unwrap()
}

pub fn load(name: &str) -> Object {
    Object::load(&mesh_path(name)).unwrap()
}

/// The convex hull of `points` as an object (None when it is degenerate or has fewer than 4 faces).
pub fn random_polyhedron(points: &[[f64; 3]]) -> Option<Object> {
    let pts: Vec<parry3d_f64::math::Point<f64>> = points
        .iter()
        .map(|p| parry3d_f64::math::Point::new(p[0], p[1], p[2]))
        .collect();
    let (v, t) = parry3d_f64::transformation::try_convex_hull(&pts).ok()?;
    let mesh = quadgrasp::mesh::TriMesh::from_raw(
        v.iter().map(|p| p.coords).collect(),
        t.iter().map(|t| t.map(|i| i as usize)).collect(),
    )
    .ok()?;
    Object::from_mesh("random".into(), mesh)
        .ok()
        .filter(|o| o.faces.len() >= 4)
}

/// Small deterministic generator (tests must not depend on a seed source).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn unit(&mut self) -> Vec3 {
        let (phi, z) = (self.next() * std::f64::consts::TAU, self.next() * 2.0 - 1.0);
        let r = (1.0 - z * z).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}
