//! The best-first search gives exactly what the exhaustive screen and ranking give: the same face
//! sets in the same order, with the same Q, q1–q3, types and force directions, on every bundled mesh
//! and on random convex polyhedra, for several μ, with and without a user-given centre of mass; and
//! so on every backend (with a GPU, its bound pass filters the sets first).

mod common;
use common::{backends, load, plan_object, random_polyhedron, SMALL_MESHES};
use proptest::prelude::*;
use quadgrasp::core::ContactRule;
use quadgrasp::geom::Vec3;
use quadgrasp::plan::{Object, PlanOptions, Planner, SearchMode};
use quadgrasp::Friction;

/// The best-first search's face sets on each backend and the exhaustive ones, serialised (bit-exact
/// comparison of every number).
fn both(object: &Object, options: PlanOptions) -> (Vec<String>, String) {
    let options = |search| PlanOptions {
        search,
        contacts: ContactRule::Paper,
        ..options.clone()
    };
    let planner = Planner::new(object, options(SearchMode::BestFirst)).unwrap();
    let best_first = backends()
        .iter_mut()
        .map(|screen| {
            let r = planner.plan(screen.as_mut()).unwrap();
            assert_eq!(r.backend, screen.name(), "the bound pass ran where the screen would");
            serde_json::to_string(&r.face_sets).unwrap()
        })
        .collect();
    let exhaustive = plan_object(object, options(SearchMode::Exhaustive));
    (best_first, serde_json::to_string(&exhaustive.face_sets).unwrap())
}

/// Asserts that every backend's best-first face sets equal the exhaustive ones.
fn assert_same(object: &Object, options: PlanOptions, what: &str) {
    let (best_first, exhaustive) = both(object, options);
    for (k, b) in best_first.iter().enumerate() {
        assert_eq!(b, &exhaustive, "{what}, backend {k}");
    }
}

#[test]
fn best_first_equals_exhaustive_on_every_bundled_mesh() {
    for name in SMALL_MESHES.iter().chain(&["icosphere_1.obj"]) {
        let object = load(name);
        let off_centre = object.mass.center_of_mass + Vec3::new(0.1, -0.05, 0.02) * object.mass.bbox_diagonal;
        for mu in [0.2, 0.36, 0.8] {
            for com in [None, Some(off_centre)] {
                if *name == "icosphere_1.obj" && (mu != 0.36 || com.is_some()) {
                    continue; // 1.6 M sets: one setting is enough for the exhaustive reference
                }
                let options = PlanOptions {
                    friction: Friction::new(mu).unwrap(),
                    center_of_mass: com,
                    top: 10,
                    ..PlanOptions::default()
                };
                assert_same(&object, options, &format!("{name} mu {mu} com {com:?}"));
            }
        }
    }
}

#[test]
fn best_first_plans_equal_exhaustive_plans_apart_from_counts_and_timings() {
    let object = load("truncated_icosahedron.obj");
    let strip = |search| {
        let mut r = plan_object(
            &object,
            PlanOptions {
                search,
                ..PlanOptions::default()
            },
        );
        r.timings_ms = Default::default();
        r.counts = Default::default();
        r.search = String::new();
        r.backend = String::new();
        serde_json::to_string(&r).unwrap()
    };
    assert_eq!(strip(SearchMode::BestFirst), strip(SearchMode::Exhaustive));
}

#[test]
fn best_first_counts_say_what_was_not_counted() {
    let object = load("truncated_icosahedron.obj");
    let r = plan_object(
        &object,
        PlanOptions {
            search: SearchMode::BestFirst,
            ..PlanOptions::default()
        },
    );
    assert_eq!((r.counts.orientation, r.counts.position), (None, None));
    let s = r.counts.search.clone().expect("search counts");
    assert_eq!(r.search, "best-first");
    // every set is either cut by a bound or bounded itself, in every pass
    assert!(s.bounded > 0 && s.position_tests > 0 && s.position_tests < r.counts.sets);
    let json = serde_json::to_value(&r).unwrap();
    assert!(json["counts"]["orientation"].is_null() && json["counts"]["position"].is_null());
    assert_eq!(json["schema"], "quadgrasp.plan/2");
}

/// A 24-sided cylinder turned at random and stored as float32 STL (long thin side faces): the hull of
/// four side faces once came out larger than the cylinder, so the exhaustive V_cmax was wrong and the
/// best-first search (whose bounds rejected that set) disagreed with it.
#[test]
fn best_first_equals_exhaustive_on_a_turned_float32_cylinder() {
    let object = Object::load(&common::repro_path("turned_float32_cylinder_24.stl")).unwrap();
    assert_same(&object, PlanOptions::default(), "turned float32 cylinder");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn best_first_equals_exhaustive_on_random_convex_polyhedra(
        points in proptest::collection::vec(proptest::array::uniform3(-1.0f64..1.0), 8..60),
        mu in prop::sample::select(vec![0.2, 0.36, 0.8]),
        off in proptest::option::of(proptest::array::uniform3(-0.2f64..0.2)),
    ) {
        let Some(object) = random_polyhedron(&points) else { return Ok(()) };
        let com = off.map(|o| object.mass.center_of_mass + Vec3::from(o));
        let (best_first, exhaustive) = both(&object, PlanOptions { friction: Friction::new(mu).unwrap(), center_of_mass: com, top: 10, ..PlanOptions::default() });
        for b in &best_first {
            prop_assert_eq!(b, &exhaustive, "{} faces", object.faces.len());
        }
    }
}

#[test]
fn shrinking_a_polygon_by_the_finger_radius() {
    use quadgrasp::plan::shrink_polygon;
    let n = Vec3::new(0.0, 0.0, -1.0); // inward normal of a face seen from +z
    let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]].map(|[x, y]| Vec3::new(x, y, 0.0));
    let s = shrink_polygon(&square, &n, 0.25);
    assert_eq!(s.len(), 4);
    for v in &s {
        assert!((v.x - 0.25).abs() < 1e-12 || (v.x - 1.75).abs() < 1e-12, "{v:?}");
        assert!((v.y - 0.25).abs() < 1e-12 || (v.y - 1.75).abs() < 1e-12, "{v:?}");
    }
    assert!(
        shrink_polygon(&square, &n, 1.0).is_empty(),
        "a 2-wide square holds no finger of radius 1"
    );
    // an equilateral triangle of inradius 1: shrunk by 0.5 it is the same triangle scaled by 1/2
    let tri: Vec<Vec3> = (0..3)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / 3.0;
            Vec3::new(2.0 * t.cos(), 2.0 * t.sin(), 0.0)
        })
        .collect();
    let s = shrink_polygon(&tri, &n, 0.5);
    assert_eq!(s.len(), 3);
    for v in &s {
        assert!((v.norm() - 1.0).abs() < 1e-12, "{v:?}");
    }
    assert!(shrink_polygon(&tri, &n, 1.0 + 1e-9).is_empty());
}

#[test]
fn contacts_keep_the_finger_radius_from_every_face_edge() {
    let object = load("l_bracket.obj");
    let r = 0.05 * object.mass.bbox_diagonal;
    for search in [SearchMode::BestFirst, SearchMode::Exhaustive] {
        let report = plan_object(
            &object,
            PlanOptions {
                finger_radius: r,
                search,
                ..PlanOptions::default()
            },
        );
        assert_eq!(report.finger_radius, r);
        assert!(!report.grasps.is_empty());
        for g in &report.grasps {
            for c in &g.contacts {
                let f = &object.faces[c.face];
                let p = Vec3::from(c.point);
                for k in 0..f.vertices.len() {
                    let (a, b) = (f.vertices[k], f.vertices[(k + 1) % f.vertices.len()]);
                    let d = (p - a).cross(&(b - a)).norm() / (b - a).norm();
                    assert!(
                        d >= r * (1.0 - 1e-9),
                        "{search:?}: contact {d} from an edge of face {}",
                        c.face
                    );
                }
            }
        }
    }
    // a finger wider than every face leaves no set: a valid, empty answer
    let report = plan_object(
        &object,
        PlanOptions {
            finger_radius: object.mass.bbox_diagonal,
            ..PlanOptions::default()
        },
    );
    assert!(report.face_sets.is_empty() && report.grasps.is_empty());
}
