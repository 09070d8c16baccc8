//! The plan does not depend on where the object is, how it is turned, how large it is (mm vs m), or how
//! its triangles are numbered: every grasp (the optimised one included), its contacts, forces and every
//! metric move with the object (docs/method.md §3, the cones' frame).

mod common;
use common::*;
use proptest::prelude::*;
use quadgrasp::core::{ConeFrame, Optimize};
use quadgrasp::geom::{from_array, Vec3};
use quadgrasp::mesh::TriMesh;
use quadgrasp::plan::{Object, PlanOptions, SearchMode};
use quadgrasp::report::PlanReport;
use serde_json::Value;

fn rotation(axis: Vec3, angle: f64) -> nalgebra::Rotation3<f64> {
    nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
}

/// The default plan (optimised grasp first) with five sets listed.
fn plan_of(mesh: TriMesh, search: SearchMode) -> PlanReport {
    plan_in(mesh, options(search))
}

fn options(search: SearchMode) -> PlanOptions {
    PlanOptions {
        top: 5,
        search,
        ..PlanOptions::default()
    }
}

fn plan_in(mesh: TriMesh, options: PlanOptions) -> PlanReport {
    plan_object(&Object::from_mesh("m".into(), mesh).unwrap(), options)
}

/// `|a − b| ≤ rel · max(|a|, |b|)`, with an absolute floor for values that are zero up to rounding.
fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-13
}

/// Meshes whose position count still moves with the pose (a ratchet: `known_pose_dependent_counts`
/// fails once one of them no longer does). The plate's caps and hole walls give many sets of parallel or
/// coplanar normals whose position LP is feasible by a hair: six random poses change 4–33 of its 1 382
/// orientation survivors' verdicts (counts 840–857), never the listed sets or any grasp. (Before the
/// force directions were made in the first face's axes, where the SVD's choice of the directions that
/// degenerate sets are raised along moves with the object, 37–74 changed.)
const POSE_DEPENDENT_COUNTS: [&str; 1] = ["plate_with_hole.obj"];

/// Meshes where a listed set after the first (on which the grasps are built) may gain or lose a class
/// with the pose (a ratchet too: `known_pose_dependent_classes`). The hexagonal prism's fourth set
/// [1, 3, 5, 7] (a cap and three alternate sides, symmetric) admits the concurrent class by a hair: its
/// lines meet on the boundary of the inset faces, and a rotation can lose it.
const POSE_DEPENDENT_CLASSES: [&str; 1] = ["hexagonal_prism.obj"];

/// The metrics solved by an interior-point cone program, not computed in closed form or by a hull.
const SOLVED: [&str; 2] = ["exact_cone_margin", "min_mu"];

/// Every metric of the two reports, by its JSON key (so a metric added to the registry is covered).
fn metric_pairs(a: &PlanReport, b: &PlanReport) -> Vec<(String, Option<f64>, Option<f64>)> {
    let mut out = Vec::new();
    for (g, h) in a.grasps.iter().zip(&b.grasps) {
        let as_map = |m| match serde_json::to_value(m).unwrap() {
            Value::Object(o) => o,
            v => panic!("metrics are not an object: {v}"),
        };
        let (mg, mh) = (as_map(g.metrics.as_ref().unwrap()), as_map(h.metrics.as_ref().unwrap()));
        assert_eq!(mg.keys().collect::<Vec<_>>(), mh.keys().collect::<Vec<_>>());
        for (k, x) in &mg {
            out.push((k.clone(), x.as_f64(), mh[k].as_f64()));
        }
    }
    out
}

/// `b` is `a` moved by `map` (lengths times `scale`): the same sets, grasps, contacts (within 1e-6 of
/// `diagonal`, the moved object's), force directions (turned by `turn`) and metrics (1e-9 relative).
fn assert_same_up_to(
    what: &str,
    a: &PlanReport,
    b: &PlanReport,
    map: impl Fn(&Vec3) -> Vec3,
    turn: impl Fn(&Vec3) -> Vec3,
    diagonal: f64,
) {
    // what a best-first search evaluated depends on rounding that a motion changes; what it finds does not
    let verdicts = |r: &PlanReport| (r.counts.faces, r.counts.sets, r.counts.orientation, r.counts.position);
    if POSE_DEPENDENT_COUNTS.iter().any(|m| what.starts_with(m)) {
        assert_eq!(verdicts(a).0, verdicts(b).0, "{what}");
    } else {
        assert_eq!(verdicts(a), verdicts(b), "{what}");
    }
    assert_eq!(a.face_sets.len(), b.face_sets.len(), "{what}");
    let classes_may_move = POSE_DEPENDENT_CLASSES.iter().any(|m| what.starts_with(m));
    for (k, (x, y)) in a.face_sets.iter().zip(&b.face_sets).enumerate() {
        assert_eq!(x.faces, y.faces, "{what}: face sets");
        assert!(
            close(x.quality, y.quality, 1e-9),
            "{what}: Q {} vs {}",
            x.quality,
            y.quality
        );
        if k == 0 || !classes_may_move {
            assert_eq!(x.types, y.types, "{what}");
        }
    }
    assert_eq!(a.grasps.len(), b.grasps.len(), "{what}: grasp count");
    for (g, h) in a.grasps.iter().zip(&b.grasps) {
        let name = format!("{what}, {:?} {:?} grasp", g.rule, g.grasp_type);
        assert_eq!(
            (g.rule, g.grasp_type, g.faces),
            (h.rule, h.grasp_type, h.faces),
            "{name}"
        );
        assert_eq!(g.force_closure, h.force_closure, "{name}");
        for (c, d) in g.contacts.iter().zip(&h.contacts) {
            let moved = map(&from_array(c.point));
            let off = (moved - from_array(d.point)).norm() / diagonal;
            assert!(
                off < 1e-6,
                "{name}: contact {moved:?} vs {:?} ({off:e} of the diagonal)",
                d.point
            );
            let turned = turn(&from_array(c.force));
            assert!(
                (turned - from_array(d.force)).norm() < 1e-6,
                "{name}: force {turned:?} vs {:?}",
                d.force
            );
        }
        for (x, y) in g.magnitudes.iter().zip(&h.magnitudes) {
            assert!(
                close(*x, *y, 1e-6),
                "{name}: magnitudes {:?} vs {:?}",
                g.magnitudes,
                h.magnitudes
            );
        }
    }
    for (key, x, y) in metric_pairs(a, b) {
        // the cone programs' values are good to the solver's accuracy (~1e-8, docs/method.md §3)
        let rel = if SOLVED.contains(&key.as_str()) { 1e-7 } else { 1e-9 };
        // the planned forces' directions come from the construction good to ~1e-13 in every pose, so a
        // ratio that is zero (forces along the normals) is zero to that
        // (and a min μ of 1e-5, below the solver's accuracy, docs/method.md §3, is good to it)
        let floor = match key.as_str() {
            "friction_ratio" => 1e-11,
            k if SOLVED.contains(&k) => 1e-10,
            _ => 0.0,
        };
        match (x, y) {
            (Some(x), Some(y)) => assert!(close(x, y, rel) || (x - y).abs() < floor, "{what}: {key} {x} vs {y}"),
            (x, y) => assert_eq!(x, y, "{what}: {key}"),
        }
    }
}

/// Plans `name` as it is and moved by (axis, angle, shift, scale), and compares them.
fn check_pose(name: &str, axis: Vec3, angle: f64, shift: Vec3, scale: f64, search: SearchMode) {
    check_pose_with(name, axis, angle, shift, scale, options(search));
}

fn check_pose_with(name: &str, axis: Vec3, angle: f64, shift: Vec3, scale: f64, options: PlanOptions) {
    let base = load(name);
    let a = plan_in(base.mesh.clone(), options.clone());
    let r = rotation(axis, angle);
    let map = move |p: &Vec3| r * p * scale + shift;
    let b = plan_in(base.mesh.transformed(map), options);
    let what = format!("{name} turned {angle} about {axis:?}, ×{scale}, moved {shift:?}");
    assert_same_up_to(&what, &a, &b, map, |f| r * f, scale * base.mass.bbox_diagonal);
}

/// The case of the report: the L bracket turned by 0.7 and 2.1 rad about (0.3, 0.5, 0.8) moved its
/// optimised grasp by up to 1.03 units and its ε_L1 from 0.066 to 0.076 when the cones were turned by
/// world axes.
#[test]
fn the_l_bracket_keeps_its_grasps_when_turned() {
    for angle in [0.7, 2.1] {
        check_pose(
            "l_bracket.obj",
            Vec3::new(0.3, 0.5, 0.8),
            angle,
            Vec3::zeros(),
            1.0,
            SearchMode::Auto,
        );
    }
}

/// Every bundled mesh, in three poses each (one of them also in millimetres): every grasp and metric
/// moves with it.
#[test]
fn every_bundled_mesh_keeps_its_plan_under_motion_and_scaling() {
    let poses = [
        (Vec3::new(1.0, -2.0, 0.5), 1.1, Vec3::new(3.0, -7.0, 2.0), 1.0),
        (Vec3::new(-0.2, 0.9, 0.4), 4.0, Vec3::new(-40.0, 15.0, 90.0), 1000.0),
        (
            Vec3::new(0.0, 0.0, 1.0),
            std::f64::consts::FRAC_PI_2,
            Vec3::new(0.5, 0.25, -1.0),
            0.01,
        ),
    ];
    for name in SMALL_MESHES {
        for (axis, angle, shift, scale) in poses {
            check_pose(name, axis, angle, shift, scale, SearchMode::Auto);
        }
    }
}

/// The grasp that maximises the squeeze capacity moves with the object too.
#[test]
fn capacity_optimised_plans_move_with_the_object() {
    let options = PlanOptions {
        optimize: Optimize::Capacity,
        ..options(SearchMode::Auto)
    };
    for name in [
        "l_bracket.obj",
        "tetrahedron.obj",
        "cuboctahedron.obj",
        "triangular_prism.obj",
    ] {
        let shift = Vec3::new(4.0, -1.0, 0.5);
        check_pose_with(name, Vec3::new(0.3, 0.5, 0.8), 2.1, shift, 25.0, options.clone());
    }
}

/// The world-axis cones (`ConeFrame::World`, the oracle's) do move with a rotation: the face frame is
/// what makes the plan invariant, and this test would notice a face frame that fell back to world axes.
#[test]
fn world_axis_cones_move_with_a_rotation() {
    let base = load("l_bracket.obj");
    let r = rotation(Vec3::new(0.3, 0.5, 0.8), 0.7);
    let world = PlanOptions {
        cone_frame: ConeFrame::World,
        ..options(SearchMode::Auto)
    };
    let eps = |mesh: TriMesh| {
        plan_in(mesh, world.clone()).grasps[0]
            .metrics
            .unwrap()
            .epsilon_l1_m4
            .unwrap()
    };
    let (e0, e1) = (eps(base.mesh.clone()), eps(base.mesh.transformed(|p| r * p)));
    assert!(!close(e0, e1, 1e-3), "ε_L1 {e0} vs {e1}");
}

#[test]
fn known_pose_dependent_counts() {
    for name in POSE_DEPENDENT_COUNTS {
        let base = load(name);
        let r = rotation(Vec3::new(1.0, -2.0, 0.5), 1.1);
        let a = plan_of(base.mesh.clone(), SearchMode::Exhaustive);
        let b = plan_of(base.mesh.transformed(|p| r * p), SearchMode::Exhaustive);
        assert_ne!(
            a.counts, b.counts,
            "{name} keeps its counts now: take it off POSE_DEPENDENT_COUNTS"
        );
    }
}

#[test]
fn known_pose_dependent_classes() {
    let base = load("hexagonal_prism.obj");
    let axis = Vec3::new(-0.021602187903268403, -0.24602327489534437, -0.3750246360895142);
    let r = rotation(axis, 0.5092772983652971);
    let shift = Vec3::new(75.33663485447907, 0.0, -48.46072881197719);
    let s = 10f64.powf(-2.5944253543416087);
    let a = plan_of(base.mesh.clone(), SearchMode::Exhaustive);
    let b = plan_of(base.mesh.transformed(|p| r * p * s + shift), SearchMode::Exhaustive);
    let types = |p: &PlanReport| p.face_sets.iter().map(|f| f.types.clone()).collect::<Vec<_>>();
    assert_ne!(
        types(&a),
        types(&b),
        "the prism keeps its classes now: take it off POSE_DEPENDENT_CLASSES"
    );
}

proptest! {
    // a fixed seed, so that CI samples the same poses every run (the regressions file replays the
    // poses that once failed first)
    #![proptest_config(ProptestConfig {
        rng_seed: proptest::test_runner::RngSeed::Fixed(28),
        ..ProptestConfig::with_cases(24)
    })]
    #[test]
    fn rigid_motion_and_uniform_scaling(
        mesh_idx in 0usize..SMALL_MESHES.len(),
        axis in proptest::array::uniform3(-1.0f64..1.0),
        angle in 0.0f64..std::f64::consts::TAU,
        shift in proptest::array::uniform3(-100.0f64..100.0),
        log_scale in -3.0f64..3.0,
        best_first in proptest::bool::ANY,
    ) {
        prop_assume!(Vec3::from(axis).norm() > 0.1);
        let search = if best_first { SearchMode::BestFirst } else { SearchMode::Exhaustive };
        check_pose(SMALL_MESHES[mesh_idx], Vec3::from(axis), angle, Vec3::from(shift), 10f64.powf(log_scale), search);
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
    let a = plan_of(base.mesh.clone(), SearchMode::Exhaustive);
    let mut tris = base.mesh.triangles.clone();
    tris.reverse();
    let tris: Vec<[usize; 3]> = tris.into_iter().map(|[x, y, z]| [y, z, x]).collect();
    let b = plan_of(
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
