//! End-to-end plans on every bundled mesh: counts, the built-in verification, and hand-worked cases.

mod common;
use common::*;
use quadgrasp::combin::{next_set, set_count};
use quadgrasp::core::Friction;
use quadgrasp::core::GraspType;
use quadgrasp::geom::{angle_between, from_array};
use quadgrasp::orientation::passes_proposition1;
use quadgrasp::plan::{PlanOptions, Planner, SearchMode};
use quadgrasp::position::PositionMode;
use quadgrasp::screen::cpu::CpuScreen;

/// Orientation survivors counted by `../shared/oracle/verify.py --orientation` (independent Python,
/// brute force over all sets with its own hull-distance code), μ = 0.36.
const ORACLE_ORIENTATION: [(&str, u64); 9] = [
    ("tetrahedron.obj", 1),
    ("cube.obj", 15),
    ("octahedron.obj", 64),
    ("triangular_prism.obj", 5),
    ("hexagonal_prism.obj", 58),
    ("cuboctahedron.obj", 687),
    ("tetrakis_hexahedron.obj", 8034),
    ("truncated_icosahedron.obj", 26890),
    ("plate_with_hole.obj", 1382),
];

#[test]
fn orientation_counts_match_the_oracle_and_a_brute_force_recount() {
    let fr = Friction::new(0.36).unwrap();
    for (name, expected) in ORACLE_ORIENTATION {
        let object = load(name);
        let report = plan_object(
            &object,
            PlanOptions {
                top: 1,
                search: SearchMode::Exhaustive,
                ..PlanOptions::default()
            },
        );
        assert_eq!(report.counts.orientation, Some(expected), "{name}");
        // recount with the paper's test (a different code path from the δ screen)
        let n = object.faces.len();
        let mut set = [0, 1, 2, 3];
        let mut count = 0;
        loop {
            if passes_proposition1(&set.map(|i| object.faces[i].normal), &fr) {
                count += 1;
            }
            if !next_set(n, &mut set) {
                break;
            }
        }
        assert_eq!(count, expected, "{name}: Proposition 1 recount");
        assert_eq!(report.counts.sets, set_count(n));
    }
}

#[test]
fn every_emitted_grasp_verifies_in_both_position_modes() {
    for name in SMALL_MESHES {
        let object = load(name);
        for mode in [PositionMode::Exact, PositionMode::Paper] {
            let report = plan_object(
                &object,
                PlanOptions {
                    position: mode,
                    top: 3,
                    ..PlanOptions::default()
                },
            );
            let fr = Friction::new(report.mu).unwrap();
            assert!(!report.grasps.is_empty(), "{name} {mode:?}: no grasp");
            for g in &report.grasps {
                assert!(g.magnitudes.iter().all(|&l| l > 0.0), "{name}: λ {:?}", g.magnitudes);
                assert!((g.magnitudes.iter().sum::<f64>() - 4.0).abs() < 1e-9);
                let exact = mode == PositionMode::Exact || g.grasp_type != GraspType::Regulus;
                if exact {
                    assert!(
                        g.equilibrium_residual <= 1e-9,
                        "{name} {mode:?} {:?}: residual {}",
                        g.grasp_type,
                        g.equilibrium_residual
                    );
                    assert!(g.force_closure, "{name} {mode:?} {:?}: not force closure", g.grasp_type);
                }
                for c in &g.contacts {
                    let face = &object.faces[c.face];
                    let p = from_array(c.point);
                    assert!(
                        face.contains(&p, 1e-9 * object.mass.bbox_diagonal),
                        "{name}: contact off face {}",
                        c.face
                    );
                    // strictly inside: not on an edge
                    let inner = face.centroid + (p - face.centroid) / 0.95;
                    assert!(
                        face.contains(&inner, 1e-9 * object.mass.bbox_diagonal),
                        "{name}: contact outside the inset"
                    );
                    assert!(angle_between(&from_array(c.force), &face.normal) < fr.alpha);
                    assert_eq!(from_array(c.normal), face.normal);
                }
            }
            // the grasps sit on the best set and cover its admitted classes
            let best = &report.face_sets[0];
            let types: Vec<GraspType> = report.grasps.iter().map(|g| g.grasp_type).collect();
            for t in &best.types {
                if mode == PositionMode::Exact {
                    assert!(types.contains(t), "{name}: class {t:?} admitted but no grasp of it");
                }
            }
        }
    }
}

#[test]
fn the_regular_tetrahedron_grasps_at_its_face_centroids() {
    let object = load("tetrahedron.obj");
    let exhaustive = PlanOptions {
        search: SearchMode::Exhaustive,
        ..PlanOptions::default()
    };
    let report = plan_object(&object, exhaustive);
    assert_eq!(
        (report.counts.sets, report.counts.orientation, report.counts.position),
        (1, Some(1), Some(1))
    );
    let best = &report.face_sets[0];
    assert_eq!(best.types, GraspType::ALL.to_vec());
    // symmetric forces: q3 = (1/3)/0.333 and C_D is the whole solid, centred on c_m
    assert!(
        (best.q3 - (1.0 / 3.0) / 0.333).abs() < 1e-9 && (best.q1 - 1.0).abs() < 1e-12 && (best.q2 - 1.0).abs() < 1e-12
    );
    let conc = report
        .grasps
        .iter()
        .find(|g| g.grasp_type == GraspType::Concurrent)
        .unwrap();
    for c in &conc.contacts {
        let f = &object.faces[c.face];
        assert!(
            (from_array(c.point) - f.centroid).norm() < 1e-9,
            "contact {:?} vs centroid {:?}",
            c.point,
            f.centroid
        );
        // the force is the inward normal itself (*n_i = n_i, the normals are symmetric)
        assert!((from_array(c.force) - f.normal).norm() < 1e-9);
    }
}

#[test]
fn the_cube_passes_every_set_and_its_concurrent_lines_meet_at_the_centre() {
    let object = load("cube.obj");
    let exhaustive = PlanOptions {
        search: SearchMode::Exhaustive,
        ..PlanOptions::default()
    };
    let report = plan_object(&object, exhaustive);
    assert_eq!(
        (
            report.counts.faces,
            report.counts.sets,
            report.counts.orientation,
            report.counts.position
        ),
        (6, 15, Some(15), Some(15))
    );
    // every 4 of the 6 faces holds an opposite pair; by symmetry all sets tie on Q
    let q0 = report.face_sets[0].quality;
    assert!(report.face_sets.iter().all(|s| (s.quality - q0).abs() < 1e-9));
    // the concurrent grasp's lines meet at the centre of mass (the nearest point of ∩D_i to it)
    let conc = report
        .grasps
        .iter()
        .find(|g| g.grasp_type == GraspType::Concurrent)
        .unwrap();
    let com = from_array(report.center_of_mass);
    for c in &conc.contacts {
        assert!((from_array(c.point) - com).cross(&from_array(c.force)).norm() < 1e-9);
    }
}

#[test]
fn plans_are_deterministic() {
    let object = load("tetrakis_hexahedron.obj");
    let strip = |mut r: quadgrasp::report::PlanReport| {
        r.timings_ms = Default::default();
        serde_json::to_string(&r).unwrap()
    };
    let a = strip(plan_object(&object, PlanOptions::default()));
    let b = strip(plan_object(&object, PlanOptions::default()));
    assert_eq!(a, b);
}

#[test]
fn more_friction_never_loses_a_set() {
    let object = load("truncated_icosahedron.obj");
    let mut last = (0, 0);
    for mu in [0.05, 0.2, 0.36, 0.8] {
        let r = plan_object(
            &object,
            PlanOptions {
                friction: Friction::new(mu).unwrap(),
                top: 1,
                search: SearchMode::Exhaustive,
                ..PlanOptions::default()
            },
        );
        let now = (r.counts.orientation.unwrap(), r.counts.position.unwrap());
        assert!(now.0 >= last.0 && now.1 >= last.1, "mu {mu}: {:?}", r.counts);
        last = now;
    }
}

/// The selected best sets are the first of the whole order, in that order, for every count asked,
/// on objects with many equal qualities (the cube's ties, the truncated icosahedron's symmetry).
#[test]
fn the_top_sets_are_the_head_of_the_full_ranking() {
    for name in ["cube.obj", "truncated_icosahedron.obj", "l_bracket.obj"] {
        let object = load(name);
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let valid = planner.screen(&mut CpuScreen::new()).unwrap().valid.unwrap();
        let (com, tol) = (planner.frame.center_of_mass, 1e-9 * object.mass.bbox_diagonal);
        let all = quadgrasp::plan::rank(&valid, &com, tol, usize::MAX);
        assert_eq!(all.len(), valid.len());
        for top in [0, 1, 2, 10, valid.len() / 2, valid.len(), valid.len() + 3] {
            let head = quadgrasp::plan::rank(&valid, &com, tol, top);
            let want: Vec<(usize, f64)> = all.iter().take(top).map(|(i, q)| (*i, q.q)).collect();
            let got: Vec<(usize, f64)> = head.iter().map(|(i, q)| (*i, q.q)).collect();
            assert_eq!(got, want, "{name}, top {top}");
        }
    }
}
