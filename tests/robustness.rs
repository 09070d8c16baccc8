//! Regression tests for the reliability issue (13): each reproducer in `tests/fixtures/repro/` gives its
//! stated answer, through the library and through the built binary (one line on stderr, exit 1).

mod common;
use common::{mesh_path, repro_path};

use quadgrasp::mesh::{load_mesh, parse_mesh, MeshError};
use std::path::PathBuf;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .args(args)
        .output()
        .unwrap()
}

/// Exit 1 with one printable line that contains `needle`.
fn rejected(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line, got {err:?}");
    assert!(!err.contains("internal error"), "{args:?}: {err}");
    assert!(
        err.trim_end().chars().all(|c| !c.is_control()),
        "{args:?}: control characters in {err:?}"
    );
    assert!(err.contains(needle), "{args:?}: {err:?} should mention {needle:?}");
}

fn load_err(name: &str) -> MeshError {
    load_mesh(&repro_path(name)).expect_err(name)
}

#[test]
fn ply_header_counts_are_bounded_by_the_file() {
    for f in [
        "oom_ply_propless_element_ascii.ply",
        "oom_ply_propless_element_binary.ply",
    ] {
        let e = load_err(f);
        assert!(e.to_string().contains("announces 1000000000000 entries"), "{f}: {e}");
    }
    for f in [
        "panic_ply_count_overflow_ascii.ply",
        "panic_ply_count_overflow_binary.ply",
    ] {
        let e = load_err(f);
        assert!(e.to_string().contains("header line 8"), "{f}: {e}");
    }
    // a count the file cannot hold (12 bytes per binary vertex) is refused before anything is read
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n\
                  property float y\nproperty float z\nend_header\n";
    let e = parse_mesh(&[header.as_bytes(), &[0u8; 120]].concat(), "big.ply").unwrap_err();
    assert!(matches!(e, MeshError::Truncated { .. }), "{e}");
    // a list length larger than the bytes left
    let header = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
                  property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n";
    let mut bytes = header.as_bytes().to_vec();
    bytes.extend([0u8; 36]);
    bytes.extend(u32::MAX.to_le_bytes());
    let e = parse_mesh(&bytes, "list.ply").unwrap_err();
    assert!(e.to_string().contains("does not fit"), "{e}");
}

#[test]
fn ply_nan_is_a_non_finite_coordinate_and_nul_bytes_are_not_echoed() {
    assert!(matches!(
        load_err("multiline_ply_nan.ply"),
        MeshError::NonFinite { vertex: 6, .. }
    ));
    let e = load_err("multiline_ply_nul_bytes.ply").to_string();
    assert!(!e.contains('\0') && !e.contains('\n'), "{e:?}");
    rejected(
        &["plan", repro_path("multiline_ply_nan.ply").to_str().unwrap()],
        "vertex 6 has a non-finite coordinate",
    );
    rejected(
        &["plan", repro_path("multiline_ply_nul_bytes.ply").to_str().unwrap()],
        "\"ply\"",
    );
}

#[test]
fn ply_reads_the_three_encodings_alike() {
    let cube = load_mesh(&mesh_path("cube.obj")).unwrap();
    let header = |format: &str| {
        format!(
            "ply\nformat {format} 1.0\ncomment x\nelement vertex {}\nproperty double x\nproperty double y\n\
             property double z\nproperty uchar red\nelement face {}\nproperty list uchar int vertex_indices\n\
             end_header\n",
            cube.vertices.len(),
            cube.triangles.len()
        )
    };
    let mut ascii = header("ascii");
    for v in &cube.vertices {
        ascii += &format!("{} {} {} 7\n", v.x, v.y, v.z);
    }
    for t in &cube.triangles {
        ascii += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    let binary = |big: bool| {
        let mut b = header(if big {
            "binary_big_endian"
        } else {
            "binary_little_endian"
        })
        .into_bytes();
        for v in &cube.vertices {
            for c in [v.x, v.y, v.z] {
                b.extend(if big { c.to_be_bytes() } else { c.to_le_bytes() });
            }
            b.push(7);
        }
        for t in &cube.triangles {
            b.push(3);
            for &i in t {
                b.extend(if big {
                    (i as i32).to_be_bytes()
                } else {
                    (i as i32).to_le_bytes()
                });
            }
        }
        b
    };
    for bytes in [ascii.into_bytes(), binary(false), binary(true)] {
        assert_eq!(parse_mesh(&bytes, "c.ply").unwrap(), cube);
    }
}

#[test]
fn scale_out_of_range_says_so() {
    for f in ["misleading_scale_1e150_cube.obj", "misleading_scale_1e-100_cube.obj"] {
        assert!(matches!(load_err(f), MeshError::SizeOutOfRange { .. }), "{f}");
        rejected(
            &["plan", repro_path(f).to_str().unwrap()],
            "outside the supported range",
        );
    }
}

#[test]
fn text_quirks_are_accepted() {
    // a Latin-1 byte in a comment, an OFF with a byte-order mark, OBJ text in a file named .stl
    for f in ["reject_latin1_comment.obj", "bom_tetrahedron.off", "obj_text_in_a.stl"] {
        load_mesh(&repro_path(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
    }
    // text that is no mesh format, named .stl
    let e = parse_mesh(b"hello world\nthis is not a mesh\n", "x.stl").unwrap_err();
    assert!(e.to_string().contains("neither ASCII STL"), "{e}");
}

#[test]
fn only_one_solid_is_accepted() {
    assert!(matches!(
        load_err("accepted_two_disjoint_cubes.obj"),
        MeshError::SeparateSolids { count: 2, .. }
    ));
    assert!(matches!(
        load_err("accepted_cube_with_cavity.obj"),
        MeshError::NestedShells { count: 2 }
    ));
    assert!(matches!(
        load_err("touching_cubes_at_a_vertex.obj"),
        MeshError::PinchedVertex { .. }
    ));
    assert!(matches!(
        load_err("selfintersecting_twisted_prism.obj"),
        MeshError::SelfIntersection { .. }
    ));
    rejected(
        &["plan", repro_path("accepted_two_disjoint_cubes.obj").to_str().unwrap()],
        "2 separate solids",
    );
    // Filed as self-intersecting, but no two of its triangles cross (checked independently: the
    // winding number of 300 000 random points is 0 or 1 everywhere): a non-convex solid, accepted.
    load_mesh(&repro_path("accepted_selfintersecting_cube.obj")).unwrap();
}

#[test]
fn no_bundled_mesh_is_refused_by_the_solid_checks() {
    for e in std::fs::read_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/meshes")).unwrap() {
        let p = e.unwrap().path();
        load_mesh(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    }
}

#[test]
fn far_from_the_origin_is_refused() {
    for f in ["offset_1e12_tetrahedron.obj", "offset_1e15_tetrahedron.obj"] {
        assert!(matches!(load_err(f), MeshError::FarFromOrigin { .. }), "{f}");
        rejected(&["plan", repro_path(f).to_str().unwrap()], "from the origin");
    }
    // within the limit (1e5 diagonals) the plan verifies: contacts on the faces to 1e-9 of the size
    let text = std::fs::read_to_string(mesh_path("tetrahedron.obj")).unwrap();
    let moved: String = text
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(r) => {
                let c: Vec<f64> = r.split_whitespace().map(|x| x.parse::<f64>().unwrap() + 1e5).collect();
                format!("v {} {} {}\n", c[0], c[1], c[2])
            }
            None => format!("{l}\n"),
        })
        .collect();
    let mesh = parse_mesh(moved.as_bytes(), "far.obj").unwrap();
    let object = quadgrasp::plan::Object::from_mesh("far.obj".into(), mesh).unwrap();
    let planner = quadgrasp::plan::Planner::new(&object, Default::default()).unwrap();
    let report = planner.plan(&mut quadgrasp::screen::cpu::CpuScreen::default()).unwrap();
    assert!(!report.grasps.is_empty());
    let diag = object.mass.bbox_diagonal;
    for g in &report.grasps {
        assert!(g.force_closure);
        for c in &g.contacts {
            let f = &object.faces[c.face];
            let p = quadgrasp::geom::from_array(c.point);
            assert!((f.normal.dot(&p) - f.offset).abs() < 1e-9 * diag, "{:?}", c.point);
        }
    }
}

/// Distance from `p` to the nearest triangle of the mesh (brute force, exact enough for the test).
fn surface_distance(mesh: &quadgrasp::mesh::TriMesh, p: &quadgrasp::geom::Vec3) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let (a, b, c) = (mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
            let n = (b - a).cross(&(c - a)).normalize();
            let q = p - n * n.dot(&(p - a));
            let inside = [(a, b), (b, c), (c, a)]
                .iter()
                .all(|(u, v)| (v - u).cross(&(q - u)).dot(&n) >= -1e-12);
            if inside {
                n.dot(&(p - a)).abs()
            } else {
                [(a, b), (b, c), (c, a)]
                    .iter()
                    .map(|(u, v)| {
                        let t = ((p - u).dot(&(v - u)) / (v - u).norm_squared()).clamp(0.0, 1.0);
                        (p - (u + (v - u) * t)).norm()
                    })
                    .fold(f64::INFINITY, f64::min)
            }
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn contacts_lie_on_the_real_triangles_of_a_merged_face() {
    // faces merged within 1e-6 x diagonal (contacts were 4.2e-7 off): now within the stated 5e-8
    let mesh = load_mesh(&repro_path("tol_perturb_1e-05_triangular_prism.obj")).unwrap();
    let object = quadgrasp::plan::Object::from_mesh("p".into(), mesh.clone()).unwrap();
    let options = quadgrasp::plan::PlanOptions {
        contacts: quadgrasp::core::ContactRule::Paper,
        ..Default::default()
    };
    let planner = quadgrasp::plan::Planner::new(&object, options).unwrap();
    let report = planner.plan(&mut quadgrasp::screen::cpu::CpuScreen::default()).unwrap();
    let diag = object.mass.bbox_diagonal;
    assert!(!report.grasps.is_empty());
    for g in &report.grasps {
        for c in &g.contacts {
            let d = surface_distance(&mesh, &quadgrasp::geom::from_array(c.point));
            let tol = quadgrasp::core::tolerance::CONTACT_SURFACE_TOLERANCE * (1.0 + 1e-6);
            assert!(
                d <= tol * diag,
                "contact {:?} is {:e} x diagonal off",
                c.point,
                d / diag
            );
        }
    }
}

#[test]
fn evaluate_rejects_what_it_used_to_replace() {
    let cube = mesh_path("cube.obj");
    let cube = cube.to_str().unwrap();
    rejected(
        &["evaluate", cube, repro_path("eval_force_1e308.json").to_str().unwrap()],
        "out of range",
    );
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    let p = plan.to_str().unwrap();
    let out = run(&[
        "plan",
        cube,
        "--backend",
        "cpu",
        "--position",
        "paper",
        "--contacts",
        "paper",
        "--json",
        p,
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // the plan's position mode is the one evaluate screens with: the set is found, not null
    let out = run(&["evaluate", cube, p]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["face_set"].is_object(), "{}", v["face_set"]);
    let mut bad: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    for (field, value) in [
        ("mu", serde_json::json!("abc")),
        ("center_of_mass", serde_json::json!([0, "x", 0])),
        ("position_mode", serde_json::json!("fast")),
    ] {
        let saved = bad[field].clone();
        bad[field] = value;
        let f = dir.path().join(format!("{field}.json"));
        std::fs::write(&f, bad.to_string()).unwrap();
        rejected(&["evaluate", cube, f.to_str().unwrap()], field);
        bad[field] = saved;
    }
    rejected(&["evaluate", cube, p, "--mu", "1e16"], "friction");
}

#[test]
fn one_closure_rule_at_extreme_friction() {
    let cube = mesh_path("cube.obj");
    let cube = cube.to_str().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    let p = plan.to_str().unwrap();
    assert!(
        run(&["plan", cube, "--backend", "cpu", "--contacts", "paper", "--json", p])
            .status
            .success()
    );
    for mu in ["1e-6", "1e-5", "1.7e-5", "1e-4", "1e3", "1e6"] {
        let out = run(&["evaluate", cube, p, "--mu", mu]);
        assert!(out.status.success(), "{mu}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let eps = v["metrics"]["epsilon_l1_m4"].as_f64().unwrap_or(0.0);
        let closure = v["force_closure"].as_bool().unwrap();
        // the inscribed pyramid's closure implies the cone's
        assert!(
            eps <= quadgrasp::core::tolerance::CLOSURE_TOLERANCE || closure,
            "mu {mu}: eps {eps} but no closure"
        );
    }
}

#[test]
fn time_limit_ends_the_run_with_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("o.json");
    let o = out_path.to_str().unwrap();
    let ico = mesh_path("icosphere_2.obj");
    rejected(
        &[
            "plan",
            ico.to_str().unwrap(),
            "--backend",
            "cpu",
            "--json",
            o,
            "--time-limit",
            "0.2",
            // the exact search on the file's own 320 faces (else a budget answers within the limit)
            "--exact",
            "--approximate",
            "off",
        ],
        "time limit of 0.2 s reached",
    );
    let surv = dir.path().join("s.txt");
    rejected(
        &[
            "screen",
            ico.to_str().unwrap(),
            "--backend",
            "cpu",
            "--survivors",
            surv.to_str().unwrap(),
            "--time-limit",
            "0.2",
        ],
        "time limit",
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "files left behind");
    rejected(
        &["plan", ico.to_str().unwrap(), "--time-limit", "-1"],
        "--time-limit must be a positive number",
    );
    // a run that finishes within its limit is unaffected
    let cube = mesh_path("cube.obj");
    let out = run(&[
        "plan",
        cube.to_str().unwrap(),
        "--backend",
        "cpu",
        "--json",
        o,
        "--time-limit",
        "60",
    ]);
    assert!(out.status.success());
    assert!(out_path.exists());
}

/// Every line of a batch file parses, and every mesh of `names` is there exactly once.
fn assert_batch(path: &std::path::Path, names: &[&str]) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "torn tail: {text:?}");
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("broken line {l:?}: {e}")))
        .collect();
    assert_eq!(lines.len(), names.len(), "{text}");
    for n in names {
        let count = lines
            .iter()
            .filter(|l| l["mesh"].as_str().unwrap().ends_with(&format!("/{n}")))
            .count();
        assert_eq!(count, 1, "{n} appears {count} times");
    }
}

#[test]
fn batch_file_with_concurrent_writers_a_torn_tail_and_another_spelling_of_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let meshes = dir.path().join("in");
    std::fs::create_dir(&meshes).unwrap();
    let names = [
        "tetrahedron.obj",
        "cube.obj",
        "octahedron.obj",
        "triangular_prism.obj",
        "hexagonal_prism.obj",
        "cuboctahedron.obj",
    ];
    for n in names {
        std::fs::copy(mesh_path(n), meshes.join(n)).unwrap();
    }
    let out = dir.path().join("out.jsonl");
    let screen = |folder: &str| {
        Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
            .current_dir(dir.path())
            .args(["screen", folder, "--jsonl", out.to_str().unwrap(), "--backend", "cpu"])
            .spawn()
            .unwrap()
    };
    // two runs at once on one file
    let (mut a, mut b) = (screen("in"), screen(meshes.to_str().unwrap()));
    assert!(a.wait().unwrap().success() && b.wait().unwrap().success());
    assert_batch(&out, &names);
    // a run killed mid-line left a fragment: it is cut, the mesh it was writing is redone
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    let last = lines.pop().unwrap();
    let torn = format!("{}\n{}", lines.join("\n"), &last[..last.len() / 2]);
    std::fs::write(&out, torn).unwrap();
    let r = Command::new(env!("CARGO_BIN_EXE_quadgrasp"))
        .current_dir(dir.path())
        .args(["screen", "./in", "--jsonl", out.to_str().unwrap(), "--backend", "cpu"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(String::from_utf8_lossy(&r.stderr).contains("torn last line"));
    assert_batch(&out, &names);
}
