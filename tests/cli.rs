//! The command line contract (docs/method.md §4): outputs, exit codes, one clear message for bad input.

mod common;
use common::mesh_path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .unwrap()
}

fn write_temp(name: &str, bytes: &[u8]) -> (tempfile::TempDir, String) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    (dir, p.to_string_lossy().into_owned())
}

fn assert_rejected(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: stderr {err}");
    assert!(
        err.to_lowercase().contains(needle),
        "{args:?}: message '{err}' should mention '{needle}'"
    );
    assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: one message, got {err}");
}

const CUBE: &str = "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n";
const CUBE_FACES: [&str; 12] = [
    "f 1 3 2", "f 1 4 3", "f 5 6 7", "f 5 7 8", "f 1 2 6", "f 1 6 5", "f 2 3 7", "f 2 7 6", "f 3 4 8", "f 3 8 7",
    "f 4 1 5", "f 4 5 8",
];

fn cube_with(faces: &[&str], header: &str) -> String {
    format!("{header}{CUBE}{}\n", faces.join("\n"))
}

#[test]
fn plan_writes_the_json_contract() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("plan.json");
    let mesh = mesh_path("cuboctahedron.obj");
    let out = run(&[
        "plan",
        mesh.to_str().unwrap(),
        "--mu",
        "0.36",
        "--json",
        out_path.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out_path).unwrap()).unwrap();
    assert_eq!(v["schema"], "quadgrasp.plan/2");
    for key in [
        "mesh",
        "mu",
        "center_of_mass",
        "torque_scale",
        "backend",
        "position_mode",
        "faces",
        "counts",
        "timings_ms",
        "face_sets",
        "grasps",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["counts"]["faces"], 14);
    assert_eq!(v["counts"]["sets"], 1001);
    let g = &v["grasps"][0];
    for key in [
        "face_set_rank",
        "type",
        "faces",
        "contacts",
        "magnitudes",
        "equilibrium_residual",
        "force_closure",
    ] {
        assert!(g.get(key).is_some(), "grasp missing {key}");
    }
    assert_eq!(g["contacts"].as_array().unwrap().len(), 4);
    // no partial file left beside the output
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn json_to_stdout_and_survivors_file() {
    let dir = tempfile::tempdir().unwrap();
    let surv = dir.path().join("s.txt");
    let mesh = mesh_path("cube.obj");
    let out = run(&[
        "screen",
        mesh.to_str().unwrap(),
        "--json",
        "-",
        "--survivors",
        surv.to_str().unwrap(),
        "--backend",
        "cpu",
    ]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["counts"]["orientation"], 15);
    let lines: Vec<String> = std::fs::read_to_string(&surv)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(lines.len(), 15);
    assert_eq!(lines[0], "0 1 2 3 1");
    let mut sorted = lines.clone();
    sorted.sort_by_key(|l| {
        l.split(' ')
            .take(4)
            .map(|x| x.parse::<u32>().unwrap())
            .collect::<Vec<_>>()
    });
    assert_eq!(sorted, lines, "survivors ascending");
}

#[test]
fn faces_lists_the_planar_faces() {
    let out = run(&["faces", mesh_path("l_bracket.off").to_str().unwrap(), "--json", "-"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["faces"].as_array().unwrap().len(), 10);
}

#[test]
fn bad_input_is_one_clear_error_and_exit_1() {
    let (_d1, empty) = write_temp("empty.obj", b"");
    assert_rejected(&["plan", &empty], "empty");
    let (_d2, trunc) = write_temp("t.stl", &{
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&12u32.to_le_bytes());
        b.extend_from_slice(&[0u8; 100]);
        b
    });
    assert_rejected(&["plan", &trunc], "truncated");
    let (_d3, nan) = write_temp(
        "nan.obj",
        cube_with(&CUBE_FACES, "")
            .replacen("v -1 -1 -1", "v nan -1 -1", 1)
            .as_bytes(),
    );
    assert_rejected(&["plan", &nan], "finite");
    let (_d4, open) = write_temp("open.obj", cube_with(&CUBE_FACES[1..], "").as_bytes());
    assert_rejected(&["plan", &open], "open");
    assert_rejected(&["plan", &open], "--repair");
    // a fin on an edge (a pair of triangles wound against each other would be a fold, removed)
    let mut nm = CUBE_FACES.to_vec();
    nm.push("f 1 3 9");
    let (_d5, nonmanifold) = write_temp("nm.obj", format!("{}v 0 0 3\n", cube_with(&nm, "")).as_bytes());
    assert_rejected(&["plan", &nonmanifold], "manifold");
    let (_d6, degenerate) = write_temp(
        "deg.obj",
        format!("{}v 0 0 0\nv 1 0 0\nv 2 0 0\nf 9 10 11\n", cube_with(&CUBE_FACES, "")).as_bytes(),
    );
    assert_rejected(&["plan", &degenerate], "degenerate");
    let (_d7, tiny) = write_temp("tri.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    assert_rejected(&["plan", &tiny], "triangle");
    let cube = mesh_path("cube.obj");
    let cube = cube.to_str().unwrap();
    assert_rejected(&["plan", cube, "--mu", "0"], "friction");
    assert_rejected(&["plan", cube, "--mu", "-1"], "friction");
    assert_rejected(&["plan", cube, "--mu", "NaN"], "friction");
    assert_rejected(&["plan", cube, "--inset", "1.5"], "inset");
    assert_rejected(&["plan", cube, "--com", "1,2"], "x,y,z");
    assert_rejected(
        &["plan", cube, "--backend", "tpu"],
        "unknown backend 'tpu' (expected auto, cpu or gpu)",
    );
    assert_rejected(&["plan", cube, "--position", "magic"], "position");
    assert_rejected(&["plan", "/nonexistent/x.obj"], "x.obj");
    assert_rejected(&["frobnicate"], "unrecognized");
}

#[test]
fn help_exits_zero() {
    let out = run(&["--help"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("plan"));
}

#[test]
fn plan_draws_pictures_and_render_redraws_a_saved_plan() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_string_lossy().into_owned();
    let mesh = mesh_path("cube.obj");
    let out = run(&[
        "plan",
        mesh.to_str().unwrap(),
        "--backend",
        "cpu",
        "--json",
        &p("plan.json"),
        "--svg",
        &p("a.svg"),
        "--png",
        &p("a.png"),
        "--gltf",
        &p("a.glb"),
        "--view",
        "30,20",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let svg = std::fs::read_to_string(p("a.svg")).unwrap();
    assert_eq!(svg.matches("class=\"contact\"").count(), 4);
    assert!(std::fs::read(p("a.png")).unwrap().starts_with(b"\x89PNG"));
    assert!(std::fs::read(p("a.glb")).unwrap().starts_with(b"glTF"));
    let out = run(&[
        "render",
        mesh.to_str().unwrap(),
        &p("plan.json"),
        "--svg",
        &p("b.svg"),
        "--view",
        "30,20",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        std::fs::read_to_string(p("b.svg")).unwrap(),
        svg,
        "render of the saved plan draws the same picture"
    );
    assert_rejected(&["render", mesh.to_str().unwrap(), &p("plan.json")], "--svg");
    assert_rejected(&["plan", mesh.to_str().unwrap(), "--view", "sideways"], "view");
}

#[test]
fn batch_screening_records_errors_and_resumes() {
    let dir = tempfile::tempdir().unwrap();
    for m in ["cube.obj", "tetrahedron.obj", "l_bracket.off"] {
        std::fs::copy(mesh_path(m), dir.path().join(m)).unwrap();
    }
    std::fs::write(dir.path().join("broken.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    let out_path = dir.path().join("out.jsonl");
    let d = dir.path().to_str().unwrap();
    let o = out_path.to_str().unwrap();
    let r = run(&["screen", d, "--jsonl", o, "--backend", "cpu"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let lines: Vec<serde_json::Value> = std::fs::read_to_string(&out_path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 4);
    let broken = lines
        .iter()
        .find(|l| l["mesh"].as_str().unwrap().ends_with("broken.obj"))
        .unwrap();
    assert_eq!(broken["ok"], false);
    assert!(broken["error"].as_str().unwrap().contains("index"), "{broken}");
    let cube = lines
        .iter()
        .find(|l| l["mesh"].as_str().unwrap().ends_with("cube.obj"))
        .unwrap();
    assert_eq!(cube["counts"]["orientation"], 15);
    assert_eq!(cube["best_sets"].as_array().unwrap().len(), 5);
    // a rerun skips what is already there; a new mesh is added
    std::fs::copy(mesh_path("octahedron.obj"), dir.path().join("octahedron.obj")).unwrap();
    let r = run(&["screen", &format!("{d}/*.obj"), d, "--jsonl", o, "--backend", "cpu"]);
    assert!(r.status.success());
    assert_eq!(std::fs::read_to_string(&out_path).unwrap().lines().count(), 5);
    // several meshes without --jsonl is a usage error
    assert_rejected(&["screen", d, "--backend", "cpu"], "--jsonl");
}

#[test]
fn batch_plan_lines_are_the_plan_reports_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let path = |m: &str| dir.path().join(m).to_string_lossy().into_owned();
    for m in ["cube.obj", "tetrahedron.obj", "octahedron.obj", "hexagonal_prism.obj"] {
        std::fs::copy(mesh_path(m), path(m)).unwrap();
    }
    let out = path("out.jsonl");
    let without_timings = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("timings_ms");
        v
    };
    let r = run(&[
        "plan",
        &path("cube.obj"),
        &path("tetrahedron.obj"),
        "--jsonl",
        &out,
        "--backend",
        "cpu",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    for (line, m) in lines.iter().zip(["cube.obj", "tetrahedron.obj"]) {
        // schema first, `ok` last; the rest is `plan --json` with `mesh` the path as given
        assert!(line.starts_with(r#"{"schema":"quadgrasp.plan/2","mesh":"#), "{line}");
        assert!(line.ends_with(r#","ok":true}"#), "{line}");
        let mut got: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(got["mesh"], path(m).as_str());
        got.as_object_mut().unwrap().remove("ok");
        got["mesh"] = m.into();
        let single = run(&["plan", &path(m), "--json", "-", "--backend", "cpu"]);
        let want: serde_json::Value = serde_json::from_slice(&single.stdout).unwrap();
        assert_eq!(without_timings(got), without_timings(want));
    }
    // resume reads lines of earlier versions too: keys in any order, and the canonical `path` they kept
    let canonical = std::fs::canonicalize(path("octahedron.obj")).unwrap();
    let legacy = serde_json::json!({"ok": false, "error": "x", "path": canonical, "schema": "quadgrasp.plan/2",
                                    "mesh": "elsewhere/octahedron.obj"});
    std::fs::write(&out, format!("{text}{legacy}\n")).unwrap();
    let all = ["cube.obj", "tetrahedron.obj", "octahedron.obj", "hexagonal_prism.obj"].map(path);
    let mut args = vec!["plan"];
    args.extend(all.iter().map(String::as_str));
    args.extend(["--jsonl", &out, "--backend", "cpu"]);
    let r = run(&args);
    assert!(r.status.success());
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("1 meshes planned (0 with errors), 3 already in"),
        "{stderr}"
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let last: serde_json::Value = serde_json::from_str(text.lines().last().unwrap()).unwrap();
    assert_eq!(
        (last["mesh"].as_str(), last["ok"].as_bool()),
        (Some(path("hexagonal_prism.obj").as_str()), Some(true))
    );
}

#[test]
fn orientation_only_screen() {
    let r = run(&[
        "screen",
        mesh_path("icosphere_1.obj").to_str().unwrap(),
        "--phase",
        "orientation",
        "--json",
        "-",
        "--backend",
        "cpu",
    ]);
    assert!(r.status.success());
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(v["counts"]["sets"], 1_581_580);
    assert!(v["counts"]["position"].is_null());
    assert_eq!(v["phase"], "orientation");
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_no_partial_output() {
    let dir = tempfile::tempdir().unwrap();
    let surv = dir.path().join("s.txt");
    let child = Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args([
            "screen",
            mesh_path("icosphere_2.obj").to_str().unwrap(),
            "--backend",
            "cpu",
            "--survivors",
            surv.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(3000));
    let _ = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no survivors file, no partial file"
    );
}
