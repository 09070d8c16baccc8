//! Grasp quality (issue 4): optimised contacts, `evaluate`, `optimum`.

mod common;
use common::*;
use quadgrasp::core::ContactRule;
use quadgrasp::core::Friction;
use quadgrasp::geom::{angle_between, from_array, Vec3};
use quadgrasp::metrics::brute_force_optimum;
use quadgrasp::plan::{PlanOptions, Planner};
use quadgrasp::report::{GraspJson, PlanReport};
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .unwrap()
}

fn eps(g: &GraspJson) -> f64 {
    g.metrics.as_ref().unwrap().epsilon_l1_m4.unwrap()
}

fn optimized(report: &PlanReport) -> &GraspJson {
    let g = &report.grasps[0];
    assert_eq!(g.rule, ContactRule::Optimized, "the optimised grasp is listed first");
    assert_eq!(
        report
            .grasps
            .iter()
            .filter(|g| g.rule == ContactRule::Optimized)
            .count(),
        1
    );
    g
}

#[test]
fn optimised_grasps_beat_the_paper_rule_and_verify_on_every_shared_mesh() {
    for name in SMALL_MESHES {
        let object = load(name);
        let report = plan_object(
            &object,
            PlanOptions {
                top: 1,
                ..PlanOptions::default()
            },
        );
        let g = optimized(&report);
        let paper = report
            .grasps
            .iter()
            .filter(|g| g.rule == ContactRule::Paper)
            .map(eps)
            .fold(0.0, f64::max);
        assert!(paper > 0.0, "{name}: no paper-rule grasp");
        assert!(eps(g) >= paper, "{name}: optimised ε {} < paper-rule ε {paper}", eps(g));
        assert!(
            g.equilibrium_residual <= 1e-9,
            "{name}: residual {}",
            g.equilibrium_residual
        );
        assert!(g.force_closure, "{name}: not force closure");
        assert!(g.magnitudes.iter().all(|&l| l > 0.0) && (g.magnitudes.iter().sum::<f64>() - 4.0).abs() < 1e-9);
        assert_eq!(g.faces, report.face_sets[0].faces, "{name}: on the best set");
        let fr = Friction::new(report.mu).unwrap();
        let tol = 1e-9 * object.mass.bbox_diagonal;
        for c in &g.contacts {
            let face = &object.faces[c.face];
            let p = from_array(c.point);
            assert!(face.contains(&p, tol), "{name}: contact off face {}", c.face);
            // strictly inside the face: within the 5 % inset
            let inner = face.centroid + (p - face.centroid) / 0.95;
            assert!(
                face.contains(&inner, tol),
                "{name}: contact outside the inset of face {}",
                c.face
            );
            assert!(
                angle_between(&from_array(c.force), &face.normal) < fr.alpha,
                "{name}: force outside its cone"
            );
            assert_eq!(from_array(c.normal), face.normal);
        }
    }
}

/// Issue 9's bar for the placement search: at least the K = 12 lattice optimum on every object of the
/// paper's Table 2 (today 104–149 %, `cargo run --release --example table2`).
#[test]
fn optimised_grasps_reach_the_k12_brute_force_optimum() {
    // the 11 objects of Table 2 (the .stl and .off files repeat two of them)
    for name in SMALL_MESHES.into_iter().filter(|n| n.ends_with(".obj")) {
        let object = load(name);
        let report = plan_object(
            &object,
            PlanOptions {
                top: 1,
                ..PlanOptions::default()
            },
        );
        let planner = Planner::new(&object, PlanOptions::default()).unwrap();
        let g = optimized(&report);
        let (k12, _) = brute_force_optimum(&planner.lattice_faces(g.faces), 12, report.mu, &planner.frame, None);
        assert!(eps(g) >= k12, "{name}: optimised ε {} < K = 12 optimum {k12}", eps(g));
    }
}

#[test]
fn the_paper_rule_alone_and_old_reports_without_a_rule() {
    let object = load("cube.obj");
    let report = plan_object(
        &object,
        PlanOptions {
            contacts: ContactRule::Paper,
            top: 1,
            ..PlanOptions::default()
        },
    );
    assert!(!report.grasps.is_empty() && report.grasps.iter().all(|g| g.rule == ContactRule::Paper));
    // a grasp written before the field existed reads as a paper-rule grasp
    let mut v = serde_json::to_value(&report.grasps[0]).unwrap();
    assert_eq!(v["rule"], "paper");
    v.as_object_mut().unwrap().remove("rule");
    let g: GraspJson = serde_json::from_value(v).unwrap();
    assert_eq!(g.rule, ContactRule::Paper);
}

#[test]
fn optimised_contacts_move_with_translation_and_units() {
    // rotations too: tests/invariance.rs
    let object = load("cube.obj");
    let moved = quadgrasp::plan::Object::from_mesh(
        "m".into(),
        object.mesh.transformed(|v| v * 1000.0 + Vec3::new(5.0, -7.0, 11.0)),
    )
    .unwrap();
    let a = plan_object(
        &object,
        PlanOptions {
            top: 1,
            ..PlanOptions::default()
        },
    );
    let b = plan_object(
        &moved,
        PlanOptions {
            top: 1,
            ..PlanOptions::default()
        },
    );
    for (c, d) in optimized(&a).contacts.iter().zip(&optimized(&b).contacts) {
        let p = from_array(c.point) * 1000.0 + Vec3::new(5.0, -7.0, 11.0);
        assert!(
            (p - from_array(d.point)).norm() < 1e-6 * 1000.0,
            "{p:?} vs {:?}",
            d.point
        );
    }
    assert!((eps(optimized(&a)) - eps(optimized(&b))).abs() < 1e-9);
}

fn tmp_json(dir: &tempfile::TempDir, name: &str, v: &serde_json::Value) -> String {
    let p = dir.path().join(name);
    std::fs::write(&p, serde_json::to_string(v).unwrap()).unwrap();
    p.to_string_lossy().into_owned()
}

#[test]
fn evaluate_reproduces_a_plans_own_metrics_and_q() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_path("cube.obj");
    let mesh = mesh.to_str().unwrap();
    let plan_path = dir.path().join("plan.json");
    let out = run(&["plan", mesh, "--backend", "cpu", "--json", plan_path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let plan: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan_path).unwrap()).unwrap();
    for k in 0..plan["grasps"].as_array().unwrap().len() {
        let out = run(&["evaluate", mesh, plan_path.to_str().unwrap(), "--grasp", &k.to_string()]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let (got, want) = (&v["metrics"], &plan["grasps"][k]["metrics"]);
        for key in [
            "epsilon_l1_m4",
            "epsilon_l1_m8",
            "epsilon_linf_m4",
            "gws_volume_m8",
            "min_mu",
            "exact_cone_margin",
        ] {
            let (g, w) = (got[key].as_f64().unwrap(), want[key].as_f64().unwrap());
            assert!((g - w).abs() <= 1e-9 * w.abs().max(1e-3), "grasp {k} {key}: {g} vs {w}");
        }
        assert_eq!(v["force_closure"], true);
        // a plan's contacts carry their forces: the same verification, the same residual
        let residual = v["equilibrium_residual"].as_f64().unwrap();
        assert!(
            residual <= 1e-9 && (residual - plan["grasps"][k]["equilibrium_residual"].as_f64().unwrap()).abs() < 1e-12
        );
        assert_eq!(v["face_set"]["quality"], plan["face_sets"][0]["quality"]);
        assert_eq!(v["face_set"]["rank"], 1);
    }
    // the optimised grasp's points alone, as a bare contacts file: faces found, no forces to check
    let contacts: Vec<serde_json::Value> = plan["grasps"][0]["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| serde_json::json!({"point": c["point"]}))
        .collect();
    let path = tmp_json(&dir, "grasp.json", &serde_json::json!({ "contacts": contacts }));
    let out = run(&["evaluate", mesh, &path]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.get("equilibrium_residual").is_none(), "no forces were given");
    let faces: Vec<serde_json::Value> = v["contacts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["face"].clone())
        .collect();
    assert_eq!(serde_json::Value::from(faces), plan["grasps"][0]["faces"]);
    assert_eq!(
        v["metrics"]["epsilon_l1_m4"],
        plan["grasps"][0]["metrics"]["epsilon_l1_m4"]
    );
}

#[test]
fn evaluate_names_the_bad_contact() {
    let dir = tempfile::tempdir().unwrap();
    let mesh = mesh_path("cube.obj");
    let mesh = mesh.to_str().unwrap();
    let good = [[-1.0, 0.2, 0.1], [1.0, -0.3, 0.4], [0.1, -1.0, -0.5], [-0.2, 1.0, 0.3]];
    let file =
        |name: &str, contacts: serde_json::Value| tmp_json(&dir, name, &serde_json::json!({ "contacts": contacts }));
    let ok = run(&[
        "evaluate",
        mesh,
        &file(
            "ok.json",
            serde_json::json!(good.map(|p| serde_json::json!({"point": p}))),
        ),
    ]);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let with = |k: usize, c: serde_json::Value| {
        let mut v: Vec<serde_json::Value> = good.iter().map(|p| serde_json::json!({"point": p})).collect();
        v[k] = c;
        serde_json::Value::from(v)
    };
    let cases = [
        (
            "off.json",
            with(2, serde_json::json!({"point": [0.0, 0.0, 0.0]})),
            "contact 2",
            "not on the surface",
        ),
        (
            "edge.json",
            with(1, serde_json::json!({"point": [1.0, 1.0, 0.0]})),
            "contact 1",
            "edge",
        ),
        (
            "normal.json",
            with(
                3,
                serde_json::json!({"point": [-0.2, 1.0, 0.3], "normal": [0.0, 1.0, 0.0]}),
            ),
            "contact 3",
            "disagrees",
        ),
        (
            "count.json",
            serde_json::json!([{"point": [-1.0, 0.0, 0.0]}]),
            "4 contacts",
            "got 1",
        ),
    ];
    for (name, contacts, who, what) in cases {
        let out = run(&["evaluate", mesh, &file(name, contacts)]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains(who) && err.contains(what),
            "{name}: '{err}' should name {who} and say {what}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
    }
}

#[test]
fn optimum_reproduces_the_oracle_on_the_tetrahedron() {
    // `optimum.py` on a `plan --cone-frame world` of the shared tetrahedron gives 0.18741882668268614 for
    // K = 8 (docs/method.md F6: 0.187; 0.18785763 when the faces started at their lexicographically
    // smallest vertex, which moves the lattice; tests/metrics.rs has the same solid in this order)
    let mesh = mesh_path("tetrahedron.obj");
    // the oracle turns its pyramids by world axes
    let out = run(&[
        "optimum",
        mesh.to_str().unwrap(),
        "--points",
        "8",
        "--cone-frame",
        "world",
        "--json",
        "-",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sets"].as_array().unwrap().len(), 1);
    let e = v["sets"][0]["optimum_eps4"].as_f64().unwrap();
    assert!((e - 0.18741882668268614).abs() < 1e-9, "{e}");
    let bad = run(&["optimum", mesh.to_str().unwrap(), "--faces", "0,1,2,2"]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("distinct"));
}

/// The grasp optimised for the squeeze capacity holds at least what every paper-rule grasp of its set
/// holds, min(capacity_force, capacity_torque) as reported, on every bundled mesh; `--rank-by` orders the
/// grasps by the metric it names.
#[test]
fn the_capacity_grasp_holds_at_least_every_paper_grasp() {
    let capacity = |g: &GraspJson| {
        let m = g.metrics.as_ref().unwrap();
        m.capacity_force.unwrap_or(0.0).min(m.capacity_torque.unwrap_or(0.0))
    };
    let mut gained = 0;
    for name in SMALL_MESHES {
        let options = PlanOptions {
            top: 1,
            optimize: quadgrasp::core::Optimize::Capacity,
            rank_by: Some("capacity_force".parse().unwrap()),
            ..PlanOptions::default()
        };
        let report = plan_object(&load(name), options);
        let g = report.grasps.iter().find(|g| g.rule == ContactRule::Optimized).unwrap();
        let best_paper = report
            .grasps
            .iter()
            .filter(|g| g.rule == ContactRule::Paper)
            .map(capacity)
            .fold(0.0, f64::max);
        assert!(capacity(g) >= best_paper, "{name}: {} < {best_paper}", capacity(g));
        assert!(capacity(g) > 0.0 && g.force_closure, "{name}");
        gained += usize::from(capacity(g) > best_paper * (1.0 + 1e-6));
        let by_force: Vec<f64> = report
            .grasps
            .iter()
            .map(|g| g.metrics.as_ref().unwrap().capacity_force.unwrap())
            .collect();
        assert!(by_force.windows(2).all(|w| w[0] >= w[1]), "{name}: {by_force:?}");
    }
    // the search does move contacts: on most objects it beats the paper rule
    assert!(gained >= SMALL_MESHES.len() / 2, "gained on {gained} meshes");
}
