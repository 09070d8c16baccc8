//! Counts, ranking and (transformed) contacts do not depend on where the object is, how large it is
//! (mm vs m), or how its triangles are numbered.

mod common;
use common::*;
use proptest::prelude::*;
use quadgrasp::core::ContactRule;
use quadgrasp::geom::{from_array, Vec3};
use quadgrasp::mesh::TriMesh;
use quadgrasp::plan::{Object, PlanOptions, SearchMode};
use quadgrasp::report::PlanReport;

fn rotation(axis: Vec3, angle: f64) -> nalgebra::Rotation3<f64> {
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
}

fn plan_of(mesh: TriMesh) -> (Object, PlanReport) {
    plan_with(mesh, SearchMode::BestFirst)
}

fn plan_with(mesh: TriMesh, search: SearchMode) -> (Object, PlanReport) {
    let object = Object::from_mesh("m".into(), mesh).unwrap();
    // The paper-rule grasps only: the optimised grasp maximises ε on a pyramid turned in world axes
    // (docs/method.md §3), so a rotated object has a different optimum (tests/quality.rs checks it under
    // translation and scaling).
    let report = plan_object(
        &object,
        PlanOptions {
            top: 5,
            contacts: ContactRule::Paper,
            search,
            ..PlanOptions::default()
        },
    );
    (object, report)
}

fn assert_same_up_to(a: &PlanReport, b: &PlanReport, map: impl Fn(&Vec3) -> Vec3, scale: f64) {
    // what a best-first search evaluated depends on rounding that a motion changes; what it finds does not
    let verdicts = |r: &PlanReport| (r.counts.faces, r.counts.sets, r.counts.orientation, r.counts.position);
    assert_eq!(verdicts(a), verdicts(b));
    assert_eq!(a.face_sets.len(), b.face_sets.len());
    for (x, y) in a.face_sets.iter().zip(&b.face_sets) {
        assert!((x.quality - y.quality).abs() < 1e-8, "Q {} vs {}", x.quality, y.quality);
        assert_eq!(x.types, y.types);
    }
    assert_eq!(a.grasps.len(), b.grasps.len());
    for (g, h) in a.grasps.iter().zip(&b.grasps) {
        assert_eq!(g.grasp_type, h.grasp_type);
        assert_eq!(g.force_closure, h.force_closure);
        for (c, d) in g.contacts.iter().zip(&h.contacts) {
            let moved = map(&from_array(c.point));
            assert!(
                (moved - from_array(d.point)).norm() < 1e-6 * scale,
                "{:?}: {moved:?} vs {:?}",
                g.grasp_type,
                d.point
            );
        }
        let (mg, mh) = (g.metrics.as_ref().unwrap(), h.metrics.as_ref().unwrap());
        // ε with a linearised cone depends on how the pyramid is turned about the normal (docs/method.md §3
        // fixes its tangent basis in world axes), so compare the exact-cone margin instead
        let e = |m: &quadgrasp::report::MetricsJson| m.exact_cone_margin.unwrap();
        assert!((e(mg) - e(mh)).abs() < 1e-6, "margin {} vs {}", e(mg), e(mh));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(6))]
    #[test]
    fn rigid_motion_and_uniform_scaling(
        mesh_idx in 0usize..4,
        axis in proptest::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..std::f64::consts::TAU,
        shift in proptest::array::uniform3(-100.0f64..100.0),
        mm in proptest::bool::ANY,
    ) {
        prop_assume!(Vec3::from(axis).norm() > 0.1);
        let name = ["cube.obj", "cuboctahedron.obj", "l_bracket.obj", "hexagonal_prism.obj"][mesh_idx];
        let base = load(name);
        let (_, a) = plan_of(base.mesh.clone());
        let r = rotation(Vec3::from(axis), angle);
        let s = if mm { 1000.0 } else { 1.0 };
        let t = Vec3::from(shift);
        let map = move |p: &Vec3| r * p * s + t;
        let (_, b) = plan_of(base.mesh.transformed(map));
        assert_same_up_to(&a, &b, map, s * base.mass.bbox_diagonal);
    }
}

#[test]
fn triangle_relabelling_keeps_counts_and_qualities() {
    // tetrakis_hexahedron has sets whose cones *C_i are 0.01 rad wide and whose equilibrium LP is
    // feasible by a hair: their verdict must not depend on the pivot order.
    for name in [
        "tetrakis_hexahedron.obj",
        "cuboctahedron.obj",
        "l_bracket.obj",
        "truncated_icosahedron.obj",
    ] {
        relabelled_plan_matches(name);
    }
}

fn relabelled_plan_matches(name: &str) {
    let base = load(name);
    // exhaustive: its counts are every set's verdict, which must not depend on the labelling
    let (_, a) = plan_with(base.mesh.clone(), SearchMode::Exhaustive);
    let mut tris = base.mesh.triangles.clone();
    tris.reverse();
    let tris: Vec<[usize; 3]> = tris.into_iter().map(|[x, y, z]| [y, z, x]).collect();
    let (_, b) = plan_with(
        TriMesh::from_raw(base.mesh.vertices.clone(), tris).unwrap(),
        SearchMode::Exhaustive,
    );
    assert_eq!(a.counts, b.counts);
    let qa: Vec<f64> = a.face_sets.iter().map(|s| s.quality).collect();
    let qb: Vec<f64> = b.face_sets.iter().map(|s| s.quality).collect();
    for (x, y) in qa.iter().zip(&qb) {
        assert!((x - y).abs() < 1e-8);
    }
}
