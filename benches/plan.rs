//! `plan` and `screen` on the paper's Table 1 sizes (14, 24, 32 faces), CPU backend.
use criterion::{criterion_group, criterion_main, Criterion};
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::screen::cpu::CpuScreen;
use std::path::PathBuf;

fn objects() -> Vec<(&'static str, Object)> {
    [
        "cuboctahedron.obj",
        "tetrakis_hexahedron.obj",
        "truncated_icosahedron.obj",
    ]
    .into_iter()
    .map(|m| {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("examples/meshes")
            .join(m);
        (m, Object::load(&path).unwrap())
    })
    .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("pipeline");
    g.sample_size(10);
    for (name, object) in objects() {
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        g.bench_function(format!("plan/{name}"), |b| {
            b.iter(|| planner.plan(&mut CpuScreen::default()).unwrap())
        });
        g.bench_function(format!("screen/{name}"), |b| {
            b.iter(|| planner.screen(&mut CpuScreen::default()).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
