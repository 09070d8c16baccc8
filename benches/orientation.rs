//! Orientation throughput (sets/s) of the CPU and GPU screens on 32 and 80 faces.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadgrasp::combin::set_count;
use quadgrasp::core::Friction;
use quadgrasp::mesh::load_mesh;
use quadgrasp::screen::cpu::CpuScreen;
use quadgrasp::screen::throughput::truncated_icosahedron_normals;
use quadgrasp::screen::{FaceSet, OrientationScreen};
use std::ops::ControlFlow;

fn bench(c: &mut Criterion) {
    let fr = Friction::new(0.36).unwrap();
    let icosphere = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/meshes/icosphere_1.obj");
    let objects = [
        ("truncated_icosahedron_32", truncated_icosahedron_normals()),
        (
            "icosphere_80",
            load_mesh(icosphere.as_ref()).expect("icosphere_1").triangle_normals(),
        ),
    ];
    let mut screens: Vec<Box<dyn OrientationScreen>> = vec![Box::new(CpuScreen::new())];
    #[cfg(feature = "gpu")]
    if let Ok(ctx) = quadgrasp::screen::gpu::GpuContext::new(true) {
        screens.push(Box::new(
            quadgrasp::screen::gpu::GpuScreen::new(&std::sync::Arc::new(ctx)).unwrap(),
        ));
    }
    let mut group = c.benchmark_group("orientation");
    group.sample_size(10);
    for (object, normals) in &objects {
        group.throughput(Throughput::Elements(set_count(normals.len())));
        for screen in screens.iter_mut() {
            let id = format!("{object}/{}", screen.name());
            group.bench_function(id, |b| {
                b.iter(|| {
                    let mut count = 0usize;
                    screen
                        .screen(normals, &fr, &mut |chunk: &[FaceSet]| {
                            count += chunk.len();
                            ControlFlow::Continue(())
                        })
                        .unwrap();
                    count
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
