//! Prints a Table 1-style table (counts and median times) for the bundled 14-, 24- and 32-face objects.
//! `cargo run --release --example table1 [-- RUNS]`
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::screen::cpu::CpuScreen;
use std::path::PathBuf;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn main() {
    let runs: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(7);
    println!("| object | N_C | N_SC | N_OC | N_PC | plan median (ms) | screen median (ms) | paper T_C |");
    println!("|---|---|---|---|---|---|---|---|");
    for (mesh, paper) in [
        ("cuboctahedron.obj", "35.8 s"),
        ("tetrakis_hexahedron.obj", "464.8 s"),
        ("truncated_icosahedron.obj", "1482 s"),
    ] {
        let object = Object::load(
            &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("examples/meshes")
                .join(mesh),
        )
        .unwrap();
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let mut plan_ms = Vec::new();
        let mut screen_ms = Vec::new();
        let mut counts = None;
        for _ in 0..runs {
            let t = Instant::now();
            planner.plan(&mut CpuScreen::default()).unwrap();
            plan_ms.push(t.elapsed().as_secs_f64() * 1e3);
            let t = Instant::now();
            counts = Some(planner.screen(&mut CpuScreen::default()).unwrap().counts);
            screen_ms.push(t.elapsed().as_secs_f64() * 1e3);
        }
        let c = counts.unwrap();
        println!(
            "| {mesh} | {} | {} | {} | {} | {:.1} | {:.1} | {paper} |",
            c.faces,
            c.sets,
            c.orientation.unwrap_or_default(),
            c.position.unwrap_or_default(),
            median(plan_ms),
            median(screen_ms)
        );
    }
}
