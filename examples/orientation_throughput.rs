//! Orientation throughput table: `cargo run --release --example orientation_throughput [-- --max-sets N]`.
//! Objects: truncated icosahedron (32 faces) and the icospheres (80, 320, 1280 faces); each screen
//! stops after about N sets (default 2·10⁸), so the 1280-face row measures a prefix.

use quadgrasp::core::Friction;
use quadgrasp::mesh::load_mesh;
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::screen::throughput::{measure, throughput_report, truncated_icosahedron_normals};
use quadgrasp::screen::OrientationScreen;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let max_sets: u64 = args
        .iter()
        .position(|a| a == "--max-sets")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().expect("--max-sets takes a number"))
        .unwrap_or(200_000_000);
    let meshes = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/meshes");
    let mut objects = vec![("truncated_icosahedron".to_string(), truncated_icosahedron_normals())];
    for name in ["icosphere_1", "icosphere_2", "icosphere_3"] {
        let mesh = load_mesh(&meshes.join(format!("{name}.obj"))).expect("bundled icosphere");
        objects.push((name.to_string(), mesh.triangle_normals()));
    }
    let mut screens: Vec<Box<dyn OrientationScreen>> = vec![Box::new(CpuScreen::new())];
    #[cfg(feature = "gpu")]
    match quadgrasp::screen::gpu::GpuContext::new(true) {
        Ok(ctx) => screens.push(Box::new(
            quadgrasp::screen::gpu::GpuScreen::new(&std::sync::Arc::new(ctx)).expect("GPU screen"),
        )),
        Err(e) => eprintln!("no GPU row: {e}"),
    }
    let fr = Friction::new(0.36).unwrap();
    let mut rows = Vec::new();
    for (object, normals) in &objects {
        for screen in screens.iter_mut() {
            let m = measure(screen.as_mut(), normals, &fr, max_sets).expect("screen");
            eprintln!("{object}: {} {:.3e} sets/s", m.backend, m.sets_per_second());
            rows.push((object.clone(), m));
        }
    }
    print!("{}", throughput_report(&rows));
}
