//! The objects users have (issue 24): defects fixed at load or repaired on request, dense and curved
//! meshes planned on approximate faces with every grasp certified on the file's own triangles, and
//! a search budget that returns the best sets found with a bound on the rest.

mod common;

use common::{mesh_path, plan_object};
use quadgrasp::geom::{from_array, Vec3};
use quadgrasp::mesh::SurfaceIndex;
use quadgrasp::plan::{Approximate, Object, ObjectOptions, PlanError, PlanOptions, SearchMode};
use quadgrasp::report::PlanReport;
use std::path::PathBuf;

fn defect(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/defects")
        .join(name)
}

/// Every grasp of `report` lies on the triangles of `surface` (within 1e-9 of the diagonal), each
/// contact with the inward normal of a triangle it touches, in force closure and equilibrium.
fn assert_on_surface(report: &PlanReport, surface: &SurfaceIndex, diag: f64) {
    assert!(!report.grasps.is_empty(), "{}: no grasp", report.mesh);
    for g in &report.grasps {
        assert!(
            g.force_closure && g.equilibrium_residual <= 1e-9,
            "{}: {g:?}",
            report.mesh
        );
        assert!(g.magnitudes.iter().all(|&m| m > 0.0));
        for c in &g.contacts {
            let p = from_array(c.point);
            let near = surface.nearest(&p);
            assert!(
                near.distance <= 1e-9 * diag,
                "{}: contact {p:?} is {} off",
                report.mesh,
                near.distance
            );
            let n = from_array(c.normal);
            let touches = (0..surface.triangles().len()).any(|t| {
                let [a, b, c3] = surface.triangles()[t].map(|i| surface.vertices()[i]);
                let inward = -(b - a).cross(&(c3 - a)).normalize();
                let q = closest(&p, &a, &b, &c3);
                (q - p).norm() <= 1e-9 * diag && inward.dot(&n) > 1.0 - 1e-12
            });
            assert!(touches, "{}: normal {n:?} is no triangle's at {p:?}", report.mesh);
        }
    }
}

/// The point of triangle abc nearest to p, by its barycentric projection clamped through the edges.
fn closest(p: &Vec3, a: &Vec3, b: &Vec3, c: &Vec3) -> Vec3 {
    let index = SurfaceIndex::new(&[*a, *b, *c], &[[0, 1, 2]]).expect("one triangle");
    index.nearest(p).point
}

fn repairing() -> ObjectOptions {
    ObjectOptions {
        repair: true,
        ..ObjectOptions::default()
    }
}

#[test]
fn folds_and_collapsed_slivers_are_fixed_at_load() {
    for name in ["fold_cube.obj", "collapsed_sliver_cube.obj"] {
        let object = Object::load(&defect(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(object.mesh.removed_triangles, 3, "{name}");
        assert_eq!(object.faces.len(), 6, "{name}");
        assert!((object.mass.volume - 1.0).abs() < 1e-12, "{name}");
        assert!(object.repair.is_none() && object.approximation.is_none());
    }
}

#[test]
fn surfaces_that_are_not_one_solid_name_the_repair_and_plan_with_it() {
    let cases = [
        ("open_box.obj", "open mesh", "convex-hull"),
        ("nonmanifold_fin_cube.obj", "non-manifold", "convex-hull"),
        ("separate_l_brackets.obj", "separate solids", "convex-hull"),
        ("selfintersecting_twisted_prism.obj", "self-intersecting", "as-wound"),
    ];
    for (name, defect_text, solid) in cases {
        let err = Object::load(&defect(name)).expect_err(name);
        assert!(matches!(err, PlanError::NeedsRepair(_)), "{name}: {err}");
        let message = err.to_string();
        assert!(
            message.contains(defect_text) && message.contains("--repair"),
            "{name}: {message}"
        );

        let object = Object::load_with(&defect(name), &repairing()).unwrap_or_else(|e| panic!("{name}: {e}"));
        let repair = object.repair.as_ref().expect("repaired");
        assert_eq!(repair.solid, solid, "{name}");
        assert!(repair.defect.contains(defect_text), "{name}: {}", repair.defect);
        let report = plan_object(&object, PlanOptions::default());
        let block = report.repair.as_ref().expect("the repair block");
        assert_eq!(block.solid, solid);
        let surface = SurfaceIndex::new(&object.mesh.vertices, &object.mesh.triangles).expect("triangles");
        assert_on_surface(&report, &surface, object.mass.bbox_diagonal);
    }
    // the open box stands for the cube: its hull's volume and centroid, 0.5 from the missing lid's centre
    let object = Object::load_with(&defect("open_box.obj"), &repairing()).expect("repaired");
    assert!((object.mass.volume - 1.0).abs() < 1e-12);
    assert!((object.mass.center_of_mass - Vec3::repeat(0.5)).norm() < 1e-12);
    assert!((object.repair.as_ref().expect("repaired").max_distance - 0.5).abs() < 1e-12);
    // no contact on the lid that is not in the file
    let report = plan_object(&object, PlanOptions::default());
    for g in &report.grasps {
        assert!(g.contacts.iter().all(|c| c.point[2] < 1.0 - 1e-9), "{g:?}");
    }
}

#[test]
fn a_dense_mesh_is_planned_on_approximate_faces_and_certified_on_its_triangles() {
    let path = mesh_path("icosphere_3.obj");
    let object = Object::load_with(&path, &ObjectOptions::default()).expect("mesh");
    let a = object.approximation.as_ref().expect("1280 faces are approximated");
    assert_eq!(a.faces_before, 1280);
    assert!(
        object.faces.len() <= 48 && object.faces.len() >= 20,
        "{}",
        object.faces.len()
    );
    let diag = object.mass.bbox_diagonal;
    assert!(a.stats.max_distance <= 0.01 * diag);
    let report = plan_object(&object, PlanOptions::default());
    let block = report.approximation.as_ref().expect("the approximation block");
    assert_eq!((block.faces_before, block.faces_after), (1280, object.faces.len()));
    assert_eq!(block.grasps_certified, report.grasps.len());
    assert!(block.grasps_planned >= block.grasps_certified && block.sets_tried >= 1);
    let exact = Object::load(&path).expect("mesh");
    let surface = SurfaceIndex::new(&exact.mesh.vertices, &exact.mesh.triangles).expect("triangles");
    assert_on_surface(&report, &surface, diag);
    // the centre of mass is the file's, not the faces'
    assert_eq!(
        report.center_of_mass,
        quadgrasp::geom::to_array(&exact.mass.center_of_mass)
    );

    // many grasps: every candidate certified on the triangles too
    let many = plan_object(
        &object,
        PlanOptions {
            grasps: Some(quadgrasp::plan::ManyGrasps::new(10)),
            ..PlanOptions::default()
        },
    );
    assert_eq!(many.grasps.len(), 10);
    assert_on_surface(&many, &surface, diag);
    let block = many.approximation.as_ref().expect("the approximation block");
    assert!(block.grasps_certified >= 10 && block.grasps_planned >= block.grasps_certified);
    assert!(many
        .grasps
        .iter()
        .all(|g| g.contacts.iter().all(|c| c.triangle.is_some())));

    // what a plan falls back to when its budget ranks nothing: half the faces, certified the same way
    let coarser = object.coarser().expect("faces").expect("approximate faces");
    assert!(coarser.faces.len() <= object.faces.len() / 2, "{}", coarser.faces.len());
    assert_eq!(
        coarser.approximation.as_ref().expect("approximate").options.max_faces,
        object.faces.len() / 2
    );
    let report = plan_object(&coarser, PlanOptions::default());
    assert_on_surface(&report, &surface, diag);
    assert!(exact.coarser().expect("faces").is_none());

    // off: the file's own faces; a small object is never approximated unless asked
    let off = ObjectOptions {
        approximate: Approximate::Never,
        ..ObjectOptions::default()
    };
    assert!(Object::load_with(&path, &off).expect("mesh").approximation.is_none());
    let cube = Object::load_with(&mesh_path("cube.obj"), &ObjectOptions::default()).expect("mesh");
    assert!(cube.approximation.is_none());
    let always = ObjectOptions {
        approximate: Approximate::Always,
        ..ObjectOptions::default()
    };
    let cube = Object::load_with(&mesh_path("cube.obj"), &always).expect("mesh");
    assert_eq!(cube.faces.len(), 6);
    let report = plan_object(&cube, PlanOptions::default());
    let surface = SurfaceIndex::new(&cube.mesh.vertices, &cube.mesh.triangles).expect("triangles");
    assert_on_surface(&report, &surface, cube.mass.bbox_diagonal);
}

#[test]
fn a_budget_returns_the_best_sets_found_and_bounds_the_rest() {
    let object = Object::load(&mesh_path("icosphere_1.obj")).expect("mesh");
    let plan = |budget: Option<f64>| {
        plan_object(
            &object,
            PlanOptions {
                search: SearchMode::BestFirst,
                budget,
                ..PlanOptions::default()
            },
        )
    };
    let plan_or_nothing = |budget: Option<f64>| {
        quadgrasp::plan::Planner::new(
            &object,
            PlanOptions {
                search: SearchMode::BestFirst,
                budget,
                ..PlanOptions::default()
            },
        )
        .expect("options")
        .plan(&mut quadgrasp::screen::cpu::CpuScreen::default())
    };
    let exact = plan(None);
    let search = exact.counts.search.as_ref().expect("best-first");
    assert!(search.exact && search.upper_bound.is_none());
    let mut cut_short = 0;
    for budget in [0.05, 0.2, 0.5, 1.0] {
        let partial = match plan_or_nothing(Some(budget)) {
            Ok(p) => p,
            // over before Q's normalisers were known: nothing ranked is an error, never a guess
            Err(PlanError::NothingRanked(b)) => {
                assert_eq!(b, budget);
                cut_short += 1;
                continue;
            }
            Err(e) => panic!("{e}"),
        };
        let s = partial.counts.search.as_ref().expect("best-first");
        if s.exact {
            // finished within the budget: the same sets
            assert_eq!(partial.face_sets, exact.face_sets);
            continue;
        }
        cut_short += 1;
        let bound = s.upper_bound.expect("a bound once sets are ranked");
        // every exact top set it did not list has Q at most the bound; those it lists are exact values
        for set in &exact.face_sets {
            match partial.face_sets.iter().find(|p| p.faces == set.faces) {
                Some(p) => assert_eq!(p.quality, set.quality),
                None => assert!(
                    set.quality <= bound + 1e-9,
                    "{:?}: Q {} above the bound {bound}",
                    set.faces,
                    set.quality
                ),
            }
        }
        assert!(partial.grasps.iter().all(|g| g.force_closure));
    }
    assert!(cut_short > 0, "every budget finished: the test checks nothing");
}

#[test]
fn a_plan_that_finishes_within_its_budget_is_unchanged() {
    for name in ["cube.obj", "truncated_icosahedron.obj", "l_bracket.obj"] {
        let object = Object::load(&mesh_path(name)).expect("mesh");
        let plan = |budget| {
            let mut r = plan_object(
                &object,
                PlanOptions {
                    budget,
                    search: SearchMode::BestFirst,
                    ..PlanOptions::default()
                },
            );
            r.timings_ms = Default::default();
            serde_json::to_string(&r).expect("json")
        };
        assert_eq!(plan(None), plan(Some(60.0)), "{name}");
    }
}
