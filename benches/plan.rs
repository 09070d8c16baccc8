//! `plan` and `screen` on the paper's Table 1 sizes (14, 24, 32 faces), CPU backend, and the optimised
//! grasp's search alone on each object's best set (issue 9's target: ≤ 5 ms).
use criterion::{criterion_group, criterion_main, Criterion};
use quadgrasp::core::ContactRule;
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
        // the search on the best set, seeded with that set's paper-rule grasps, as `plan` runs it
        let report = planner.plan(&mut CpuScreen::default()).unwrap();
        let best = report.face_sets[0].faces.map(|f| f as u32);
        let outcome = planner.screen(&mut CpuScreen::default()).unwrap();
        let valid = outcome.valid.unwrap().into_iter().find(|v| v.faces == best).unwrap();
        let paper: Vec<_> = report
            .grasps
            .into_iter()
            .filter(|g| g.rule == ContactRule::Paper)
            .collect();
        g.bench_function(format!("optimized_contacts/{name}"), |b| {
            b.iter(|| planner.optimized_contacts(&valid, &paper).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
