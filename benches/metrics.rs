//! Timings of the wrench-space metrics on the oracle test grasps (cube side contacts, tetrahedron).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use quadgrasp::core::WrenchFrame;
use quadgrasp::geom::Vec3;
use quadgrasp::metrics::*;

/// Four contacts on the cube [-1, 1]³ with their inward normals, torques about its centre.
fn cube_grasp(p: [[f64; 3]; 4], n: [[f64; 3]; 4]) -> (Vec<ContactPoint>, WrenchFrame) {
    let g = p
        .iter()
        .zip(&n)
        .map(|(p, n)| ContactPoint::world(Vec3::from(*p), Vec3::from(*n)))
        .collect();
    (
        g,
        WrenchFrame {
            center_of_mass: Vec3::zeros(),
            torque_scale: 3f64.sqrt(),
        },
    )
}

fn cube_sides() -> (Vec<ContactPoint>, WrenchFrame) {
    let p = [[1.0, 0.2, 0.1], [-1.0, -0.3, 0.4], [0.1, 1.0, -0.5], [-0.2, -1.0, 0.3]];
    let n = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    cube_grasp(p, n)
}

/// Contacts on two opposite pairs of cube faces: normal forces alone balance, so min μ = 0.
fn cube_opposite_pairs() -> (Vec<ContactPoint>, WrenchFrame) {
    let p = [[1.0, 0.2, 0.1], [-1.0, 0.2, 0.1], [0.1, 1.0, -0.5], [0.1, -1.0, -0.5]];
    let n = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 1.0, 0.0]];
    cube_grasp(p, n)
}

/// The regular tetrahedron's faces with world-axis cone tangents (the oracle's).
fn tetrahedron() -> [(Vec<Vec3>, Vec3, Vec3); 4] {
    let v = [
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, -1.0, -1.0),
        Vec3::new(-1.0, 1.0, -1.0),
        Vec3::new(-1.0, -1.0, 1.0),
    ];
    let face = |a: usize, b: usize, c: usize| {
        let p = vec![v[a], v[b], v[c]];
        let n = -(p[1] - p[0]).cross(&(p[2] - p[0])).normalize();
        (p, n, quadgrasp::geom::tangent_basis(&n).0)
    };
    [face(1, 2, 0), face(3, 0, 2), face(3, 2, 1), face(3, 1, 0)]
}

fn bench(c: &mut Criterion) {
    let (g, frame) = cube_sides();
    let mu = 0.36;
    c.bench_function("epsilon_l1 m=4", |b| {
        b.iter(|| epsilon_l1(black_box(&g), mu, 4, &frame))
    });
    c.bench_function("epsilon_l1 m=8", |b| {
        b.iter(|| epsilon_l1(black_box(&g), mu, 8, &frame))
    });
    // what ε_L1 builds instead: the whole hull (the reference), and the 24 nearest facets the search asks for
    for m in [4, 8] {
        let w = primitive_wrenches(&g, mu, m, &frame);
        c.bench_function(&format!("epsilon_l1 m={m} (whole hull, the reference)"), |b| {
            b.iter(|| {
                hull::convex_hull(black_box(&w)).map(|f| f.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min))
            })
        });
    }
    c.bench_function("epsilon_l1_with_facets m=4 (24 nearest, the search's)", |b| {
        b.iter(|| epsilon_l1_with_facets(black_box(&g), mu, 4, &frame, 24))
    });
    // the search's cheap question: is ε at most the current value, by the facets of nearby contacts
    let (e, near) = epsilon_l1_with_facets(&g, mu, 4, &frame, 24);
    let moved: Vec<ContactPoint> = g
        .iter()
        .map(|c| ContactPoint {
            point: c.point + Vec3::new(0.01, -0.02, 0.015),
            ..*c
        })
        .collect();
    c.bench_function("epsilon_l1_at_most m=4 (24 facets of nearby contacts)", |b| {
        b.iter(|| epsilon_l1_at_most(black_box(&moved), mu, 4, &frame, &near, e))
    });
    c.bench_function("epsilon_linf m=4", |b| {
        b.iter(|| epsilon_linf(black_box(&g), mu, 4, &frame))
    });
    c.bench_function("epsilon_linf m=4 (reference hull)", |b| {
        b.iter(|| epsilon_linf_by_hull(black_box(&g), mu, 4, &frame))
    });
    let (gp, framep) = cube_opposite_pairs();
    c.bench_function("epsilon_linf m=4 (opposite pairs)", |b| {
        b.iter(|| epsilon_linf(black_box(&gp), mu, 4, &framep))
    });
    c.bench_function("gws_volume m=8", |b| {
        b.iter(|| gws_volume(black_box(&g), mu, 8, &frame))
    });
    c.bench_function("exact_cone_margin", |b| {
        b.iter(|| exact_cone_margin(black_box(&g), mu, &frame))
    });
    c.bench_function("min_mu", |b| b.iter(|| min_mu(black_box(&g), &frame)));
    c.bench_function("min_mu (normal forces balance: 0)", |b| {
        b.iter(|| min_mu(black_box(&gp), &framep))
    });
    c.bench_function("grasp_metrics", |b| {
        b.iter(|| grasp_metrics(black_box(&g), None, mu, &frame))
    });
    // the squeeze capacity of the cube grasp held by the exact-cone margin's most robust equilibrium
    let (_, forces) = max_margin_forces(&g, mu, &frame).unwrap();
    c.bench_function("grasp_metrics (with planned forces)", |b| {
        b.iter(|| grasp_metrics(black_box(&g), Some(&forces), mu, &frame))
    });
    let squeezed: Vec<capacity::SqueezedContact> = g
        .iter()
        .zip(&forces)
        .map(|(c, f)| capacity::SqueezedContact {
            point: c.point,
            normal: c.normal,
            tangent: c.tangent,
            normal_force: f.dot(&c.normal),
        })
        .collect();
    for m in [4, 8] {
        c.bench_function(&format!("fixed_squeeze_capacity m={m}"), |b| {
            b.iter(|| capacity::fixed_squeeze_capacity(black_box(&squeezed), mu, m, &frame))
        });
    }
    let tet = tetrahedron();
    let tframe = WrenchFrame {
        center_of_mass: Vec3::zeros(),
        torque_scale: 3f64.sqrt(),
    };
    let mut group = c.benchmark_group("brute_force");
    group.sample_size(10);
    group.bench_function("tetrahedron K=8", |b| {
        b.iter(|| brute_force_optimum(black_box(&tet), 8, mu, &tframe, None))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
