//! Cross-checks against the independent Python oracle (`verify.py`, `optimum.py`: numpy, scipy,
//! trimesh for ASCII STL/PLY), written without the project's code and kept outside the repository.
//!
//! It is looked for at `$QUADGRASP_ORACLE`, else at `../shared/oracle` beside the crate. Without it
//! (a plain clone) each test prints that it skipped and passes. With `QUADGRASP_ORACLE` set, as
//! `.ci/run` does, a missing oracle or Python module is a failure, so CI cannot skip by accident.

mod common;
use common::*;
use serde_json::Value;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The oracle's folder, or `None` (with the reason on stderr) when the tests should skip.
fn oracle(test: &str) -> Option<PathBuf> {
    let required = std::env::var_os("QUADGRASP_ORACLE");
    let dir = match &required {
        Some(dir) => PathBuf::from(dir),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/oracle"),
    };
    let problem = if !dir.join("verify.py").is_file() {
        Some(format!("no verify.py in {}", dir.display()))
    } else {
        match Command::new("python3")
            .args(["-c", "import numpy, scipy, trimesh"])
            .output()
        {
            Ok(out) if out.status.success() => None,
            Ok(out) => Some(format!(
                "python3 lacks numpy/scipy/trimesh: {}",
                String::from_utf8_lossy(&out.stderr).trim()
            )),
            Err(e) => Some(format!("cannot run python3: {e}")),
        }
    };
    match (problem, required) {
        (None, _) => Some(dir),
        (Some(why), Some(_)) => panic!("QUADGRASP_ORACLE is set but the oracle cannot run: {why}"),
        (Some(why), None) => {
            // Straight to the stream, not `eprintln!`, so that the skip shows through the test harness's capture.
            let _ = writeln!(
                std::io::stderr(),
                "{test}: skipped, the oracle is not available ({why}; set QUADGRASP_ORACLE)"
            );
            None
        }
    }
}

/// Runs an oracle script and parses the JSON summary it prints last.
fn python(script: &Path, args: &[&Path], flags: &[&str]) -> Value {
    let out = Command::new("python3")
        .arg(script)
        .args(args)
        .args(flags)
        .output()
        .expect("python3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{} {args:?}: {}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(stdout.lines().last().unwrap_or_default()).unwrap_or_else(|e| panic!("{e}: {stdout}"))
}

/// `quadgrasp ARGS`, which must succeed; its stdout.
fn quadgrasp(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// The plan of `mesh` written by the command line into `dir`, and the same plan parsed.
fn plan(dir: &Path, mesh: &Path, flags: &[&str]) -> (PathBuf, Value) {
    let file = dir.join(format!("{}.json", mesh.file_name().unwrap().to_string_lossy()));
    let mut args = vec![
        "plan",
        mesh.to_str().unwrap(),
        "--backend",
        "cpu",
        "--json",
        file.to_str().unwrap(),
    ];
    args.extend_from_slice(flags);
    quadgrasp(&args);
    let value = serde_json::from_slice(&std::fs::read(&file).unwrap()).unwrap();
    (file, value)
}

fn count(v: &Value, key: &str) -> u64 {
    v[key].as_u64().unwrap_or_else(|| panic!("no count {key} in {v}"))
}

/// The smallest `metrics.<key>` over the plan's grasps.
fn min_metric(plan: &Value, key: &str) -> f64 {
    plan["grasps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["metrics"][key].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min)
}

fn assert_rel(what: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got - want).abs() <= rel * want.abs().max(1e-12),
        "{what}: quadgrasp {got:.17e}, oracle {want:.17e}"
    );
}

/// The oracle saw every grasp of the plan, found each contact on the surface, in its cone and in
/// closure, the balance exact and the centre of mass the same.
fn assert_every_grasp_checks_out(name: &str, plan: &Value, v: &Value) {
    let grasps = plan["grasps"].as_array().unwrap().len() as u64;
    assert!(grasps > 0, "{name}: no grasp");
    assert_eq!(count(v, "grasps"), grasps, "{name}");
    for bad in [
        "bad_surface",
        "bad_normal",
        "bad_cone",
        "bad_lambda",
        "not_force_closure",
    ] {
        assert_eq!(count(v, bad), 0, "{name}: {bad}");
    }
    assert!(v["max_residual"].as_f64().unwrap() <= 1e-9, "{name}: residual");
    assert!(v["com_error"].as_f64().unwrap() <= 1e-12, "{name}: centre of mass");
}

#[test]
fn default_plans_of_every_bundled_mesh_pass_the_oracle() {
    let Some(oracle) = oracle("default_plans_of_every_bundled_mesh_pass_the_oracle") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in SMALL_MESHES {
        let mesh = mesh_path(name);
        // exhaustive, so that the plan counts the orientation survivors (the grasps are the same)
        let (file, plan) = plan(dir.path(), &mesh, &["--search", "exhaustive"]);
        // The brute-force recount takes the oracle ~15 s on the 32-face object; its count (26 890) is
        // checked in tests/plan_meshes.rs, so the recount runs on the others.
        let recount = plan["faces"].as_array().unwrap().len() <= 24;
        let flags: &[&str] = if recount { &["--orientation"] } else { &[] };
        let v = python(&oracle.join("verify.py"), &[&mesh, &file], flags);
        eprintln!("{name}: {v}");
        assert_every_grasp_checks_out(name, &plan, &v);
        if recount {
            for bad in ["faces_off_mesh", "faces_bad_shape"] {
                assert_eq!(count(&v, bad), 0, "{name}: {bad}");
            }
            assert_rel(name, v["face_area_ratio"].as_f64().unwrap(), 1.0, 1e-9);
            assert_eq!(count(&v, "faces"), count(&plan["counts"], "faces"), "{name}");
            assert_eq!(
                count(&v, "orientation_count_oracle"),
                count(&plan["counts"], "orientation"),
                "{name}: orientation survivors"
            );
        }
        // the oracle turns its pyramids by world axes: its ε is compared on a plan whose cones are too
        let (file, world) = self::plan(dir.path(), &mesh, &["--search", "exhaustive", "--cone-frame", "world"]);
        let v = python(&oracle.join("verify.py"), &[&mesh, &file], &[]);
        assert_every_grasp_checks_out(name, &world, &v);
        assert_rel(
            name,
            min_metric(&world, "epsilon_l1_m4"),
            v["min_eps4"].as_f64().unwrap(),
            1e-6,
        );
        assert_rel(
            name,
            min_metric(&world, "epsilon_l1_m8"),
            v["min_eps8"].as_f64().unwrap(),
            1e-6,
        );
    }
}

/// `plan --grasps 20` on every bundled mesh: each of the grasps, over many face sets, passes the oracle.
#[test]
fn many_grasp_plans_of_every_bundled_mesh_pass_the_oracle() {
    let Some(oracle) = oracle("many_grasp_plans_of_every_bundled_mesh_pass_the_oracle") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in SMALL_MESHES {
        let mesh = mesh_path(name);
        let (file, plan) = plan(dir.path(), &mesh, &["--grasps", "20"]);
        let v = python(&oracle.join("verify.py"), &[&mesh, &file], &["--strict"]);
        eprintln!("{name}: {v}");
        assert_every_grasp_checks_out(name, &plan, &v);
    }
}

/// A convex decomposition from pybullet (three pieces with gaps between them) plans on its union; the
/// oracle, which knows nothing of pieces, finds every contact on the mesh and every grasp in closure,
/// and its plain volume centroid equals the union's (the pieces do not overlap).
#[test]
fn a_pybullet_decomposition_passes_the_oracle() {
    let Some(oracle) = oracle("a_pybullet_decomposition_passes_the_oracle") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mesh = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/pybullet/random_807.obj");
    let (file, plan) = plan(dir.path(), &mesh, &[]);
    let v = python(&oracle.join("verify.py"), &[&mesh, &file], &[]);
    assert_every_grasp_checks_out("random_807.obj", &plan, &v);
}

/// robosuite's cereal box and milk carton (binary STL) cover T-junctions with zero-area triangles; with
/// those removed they plan, and the oracle, which reads the file as it is, accepts every grasp.
#[test]
fn robosuite_meshes_with_zero_area_triangles_pass_the_oracle() {
    let Some(oracle) = oracle("robosuite_meshes_with_zero_area_triangles_pass_the_oracle") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["cereal.stl", "milk.stl"] {
        let mesh = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/fixtures/robosuite")
            .join(name);
        // --exact: the default 3 s budget is near the milk carton's search time, which a loaded
        // machine can push past it
        let (file, plan) = plan(dir.path(), &mesh, &["--exact"]);
        let v = python(&oracle.join("verify.py"), &[&mesh, &file], &[]);
        assert_every_grasp_checks_out(name, &plan, &v);
    }
}

/// Plans on approximate faces (a dense sphere, robosuite's 304-facet lemon) and on surfaces taken as
/// they stand (`--repair`: a box without its lid, a fin, crossing walls, two separate brackets): the
/// strict oracle, reading the original file, accepts every grasp — each contact on the file's own
/// triangles with their normal.
#[test]
fn approximated_and_repaired_plans_pass_the_strict_oracle_on_the_original_file() {
    let Some(oracle) = oracle("approximated_and_repaired_plans_pass_the_strict_oracle_on_the_original_file") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let cases: [(PathBuf, &[&str], &str); 7] = [
        (mesh_path("icosphere_3.obj"), &[], "approximation"),
        (root.join("tests/fixtures/robosuite/lemon.stl"), &[], "approximation"),
        (mesh_path("l_bracket.obj"), &["--approximate", "on"], "approximation"),
        (
            root.join("tests/fixtures/defects/open_box.obj"),
            &["--repair"],
            "repair",
        ),
        (
            root.join("tests/fixtures/defects/nonmanifold_fin_cube.obj"),
            &["--repair"],
            "repair",
        ),
        (
            root.join("tests/fixtures/defects/selfintersecting_twisted_prism.obj"),
            &["--repair"],
            "repair",
        ),
        (
            root.join("tests/fixtures/defects/separate_l_brackets.obj"),
            &["--repair"],
            "repair",
        ),
    ];
    for (mesh, flags, block) in cases {
        let name = mesh.file_name().unwrap().to_string_lossy().into_owned();
        let (file, plan) = plan(dir.path(), &mesh, flags);
        assert!(plan[block].is_object(), "{name}: no {block} block");
        let out = Command::new("python3")
            .arg(oracle.join("verify.py"))
            .args([&mesh, &file])
            .arg("--strict")
            .output()
            .expect("python3");
        assert!(
            out.status.success(),
            "{name}: the strict oracle refused: {}",
            String::from_utf8_lossy(&out.stdout)
        );
        let v: Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).lines().last().unwrap()).unwrap();
        let grasps = plan["grasps"].as_array().unwrap().len() as u64;
        assert!(grasps > 0 && count(&v, "grasps") == grasps, "{name}");
    }
}

#[test]
fn paper_mode_residuals_match_the_oracle() {
    let Some(oracle) = oracle("paper_mode_residuals_match_the_oracle") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in SMALL_MESHES {
        let mesh = mesh_path(name);
        let (file, plan) = plan(dir.path(), &mesh, &["--position", "paper", "--contacts", "paper"]);
        let v = python(&oracle.join("verify.py"), &[&mesh, &file], &[]);
        eprintln!("{name}: {v}");
        for bad in ["bad_surface", "bad_normal", "bad_cone", "bad_lambda"] {
            assert_eq!(count(&v, bad), 0, "{name}: {bad}");
        }
        let grasps = plan["grasps"].as_array().unwrap();
        assert_eq!(count(&v, "grasps"), grasps.len() as u64, "{name}");
        // F3: the paper's regulus rule leaves a residual; both sides must measure the same one.
        let residual = grasps
            .iter()
            .map(|g| g["equilibrium_residual"].as_f64().unwrap())
            .fold(0.0, f64::max);
        let want = v["max_residual"].as_f64().unwrap();
        if want > 1e-12 {
            assert_rel(name, residual, want, 1e-6);
        } else {
            assert!(residual <= 1e-12, "{name}: residual {residual:e}, oracle {want:e}");
        }
    }
}

#[test]
fn optimum_and_plan_quality_match_optimum_py() {
    let Some(oracle) = oracle("optimum_and_plan_quality_match_optimum_py") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    for name in ["tetrahedron.obj", "cube.obj"] {
        let mesh = mesh_path(name);
        // the oracle turns its pyramids by world axes
        let (file, plan) = plan(dir.path(), &mesh, &["--cone-frame", "world"]);
        let v = python(&oracle.join("optimum.py"), &[&mesh, &file], &["--points", "8"]);
        eprintln!("{name}: {v}");
        let ours: Value = serde_json::from_slice(&quadgrasp(&[
            "optimum",
            mesh.to_str().unwrap(),
            "--points",
            "8",
            "--cone-frame",
            "world",
            "--json",
            "-",
        ]))
        .unwrap();
        assert_eq!(ours["sets"][0]["faces"], v["sets"][0]["faces"], "{name}: best set");
        assert_rel(
            name,
            ours["sets"][0]["optimum_eps4"].as_f64().unwrap(),
            v["sets"][0]["optimum_eps4"].as_f64().unwrap(),
            1e-9,
        );
        let best = plan["grasps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g["metrics"]["epsilon_l1_m4"].as_f64().unwrap())
            .fold(0.0, f64::max);
        assert_rel(name, best, v["plan_eps4"].as_f64().unwrap(), 1e-6);
    }
}
