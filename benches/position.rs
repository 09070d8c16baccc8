//! Per-set work of the position phase on the 32-face truncated icosahedron, single thread: force
//! directions (§4.1), the equilibrium LP (F3) and the quality shape (§5), each over all 26 890
//! orientation survivors (throughput = sets).
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use quadgrasp::core::Friction;
use quadgrasp::geom::Vec3;
use quadgrasp::orientation::{force_directions, ForceDirections};
use quadgrasp::plan::Object;
use quadgrasp::position::{PositionMode, PositionSolver, SetGeometry};
use quadgrasp::quality::{faces_hull, set_shape, TripleHulls};
use quadgrasp::screen::collect_survivors;
use quadgrasp::screen::cpu::CpuScreen;
use std::path::PathBuf;

fn bench(c: &mut Criterion) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/truncated_icosahedron.obj");
    let object = Object::load(&path).unwrap();
    let fr = Friction::new(0.36).unwrap();
    let normals: Vec<Vec3> = object.faces.iter().map(|f| f.normal).collect();
    let (sets, _) = collect_survivors(&mut CpuScreen::new(), &normals, &fr).unwrap();
    // the planner's scaled inset polygons: (x − c_m)/r_max, faces shrunk by 5 % about their centroids
    let com = object.mass.center_of_mass;
    let r_max = object
        .mesh
        .vertices
        .iter()
        .map(|v| (v - com).norm())
        .fold(0.0, f64::max);
    let scaled: Vec<Vec<Vec3>> = object
        .faces
        .iter()
        .map(|f| {
            f.vertices
                .iter()
                .map(|v| ((f.centroid + (v - f.centroid) * 0.95) - com) / r_max)
                .collect()
        })
        .collect();
    let dirs: Vec<ForceDirections> = sets
        .iter()
        .map(|s| force_directions(&s.map(|i| normals[i as usize]), &fr).unwrap())
        .collect();

    let mut g = c.benchmark_group("per_set/truncated_icosahedron");
    g.sample_size(10);
    g.throughput(Throughput::Elements(sets.len() as u64));
    g.bench_function("force_directions", |b| {
        b.iter(|| {
            sets.iter()
                .filter(|s| force_directions(&s.map(|i| normals[i as usize]), &fr).is_some())
                .count()
        })
    });
    let mut solver = PositionSolver::new();
    g.bench_function("equilibrium", |b| {
        b.iter(|| {
            sets.iter()
                .zip(&dirs)
                .filter(|(s, d)| {
                    let geom = SetGeometry {
                        polygons: s.map(|i| &scaled[i as usize][..]),
                        forces: d.forces,
                        magnitudes: d.magnitudes,
                    };
                    solver.admits(&geom, PositionMode::Exact)
                })
                .count()
        })
    });
    g.bench_function("set_shape", |b| {
        b.iter(|| {
            sets.iter()
                .zip(&dirs)
                .map(|(s, d)| {
                    set_shape(faces_hull(s.map(|i| &object.faces[i as usize].vertices[..])), &d.forces).hull_volume
                })
                .sum::<f64>()
        })
    });
    // as the exhaustive screen computes it: sets in face order share their first three faces' hull
    g.bench_function("set_shape (triple hulls)", |b| {
        b.iter(|| {
            let mut hulls = TripleHulls::default();
            sets.iter()
                .zip(&dirs)
                .map(|(s, d)| {
                    let faces = s.map(|i| &object.faces[i as usize].vertices[..]);
                    set_shape(hulls.faces_hull(*s, faces), &d.forces).hull_volume
                })
                .sum::<f64>()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
