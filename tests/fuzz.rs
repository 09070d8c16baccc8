//! Fuzz harness on the stable toolchain: property tests that feed the mesh readers and `evaluate`'s JSON
//! arbitrary bytes and structured mutations of the bundled meshes. Every input must give a mesh or one
//! printable line of error, never a panic; accepted meshes must be closed solids whose faces extract.
//! `cargo test --test fuzz` runs 256 cases per property; `PROPTEST_CASES=20000` a long run (README).

use proptest::prelude::*;
use quadgrasp::geom::Vec3;
use quadgrasp::mesh::{parse_mesh, TriMesh};
use quadgrasp::plan::{Object, PlanOptions, Planner};
use quadgrasp::Friction;

const SEEDS: [&str; 6] = [
    "tetrahedron.obj",
    "cube.obj",
    "triangular_prism.obj",
    "l_bracket.obj",
    "plate_with_hole.obj",
    "cuboctahedron.obj",
];

fn seed(k: usize) -> TriMesh {
    let p = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("examples/meshes")
        .join(SEEDS[k % SEEDS.len()]);
    quadgrasp::mesh::load_mesh(&p).unwrap()
}

/// An error message fit for a terminal: one line, no control characters, not endless.
fn assert_one_line(msg: &str) {
    assert!(!msg.is_empty() && msg.chars().count() < 1000, "{msg:?}");
    assert!(msg.chars().all(|c| !c.is_control()), "control characters in {msg:?}");
}

/// What loading and face extraction give: a valid object or one-line errors.
fn check_input(bytes: &[u8], name: &str) {
    match parse_mesh(bytes, name) {
        Err(e) => assert_one_line(&e.to_string()),
        Ok(mesh) => {
            assert!(mesh.triangles.len() >= 4);
            assert!(mesh.vertices.iter().all(|v| v.iter().all(|c| c.is_finite())));
            assert!(mesh.mass_properties().volume > 0.0, "outward winding");
            if let Err(e) = Object::from_mesh(name.into(), mesh) {
                assert_one_line(&e.to_string());
            }
        }
    }
}

type Soup = (Vec<Vec3>, Vec<[usize; 3]>);

fn write(soup: &Soup, format: usize) -> (Vec<u8>, &'static str) {
    let (v, t) = soup;
    // STL stores coordinates, not indices: an index out of range becomes a NaN corner
    let at = |i: usize| v.get(i).copied().unwrap_or(Vec3::repeat(f64::NAN));
    match format % 6 {
        0 => {
            let mut s = String::new();
            v.iter()
                .for_each(|p| s += &format!("v {:e} {:e} {:e}\n", p.x, p.y, p.z));
            t.iter()
                .for_each(|f| s += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1));
            (s.into_bytes(), "m.obj")
        }
        1 => {
            let mut s = format!("OFF\n{} {} 0\n", v.len(), t.len());
            v.iter().for_each(|p| s += &format!("{:e} {:e} {:e}\n", p.x, p.y, p.z));
            t.iter().for_each(|f| s += &format!("3 {} {} {}\n", f[0], f[1], f[2]));
            (s.into_bytes(), "m.off")
        }
        2 | 3 => {
            let ascii = format % 6 == 2;
            let mut b = format!(
                "ply\nformat {} 1.0\nelement vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
                 element face {}\nproperty list uchar int vertex_indices\nend_header\n",
                if ascii { "ascii" } else { "binary_little_endian" },
                v.len(),
                t.len()
            )
            .into_bytes();
            for p in v {
                if ascii {
                    b.extend(format!("{:e} {:e} {:e}\n", p.x, p.y, p.z).bytes());
                } else {
                    [p.x, p.y, p.z].iter().for_each(|c| b.extend(c.to_le_bytes()));
                }
            }
            for f in t {
                if ascii {
                    b.extend(format!("3 {} {} {}\n", f[0], f[1], f[2]).bytes());
                } else {
                    b.push(3);
                    f.iter().for_each(|&i| b.extend((i as i32).to_le_bytes()));
                }
            }
            (b, "m.ply")
        }
        4 => {
            let mut s = "solid m\n".to_string();
            for f in t {
                s += " facet normal 0 0 0\n  outer loop\n";
                f.iter()
                    .map(|&i| at(i))
                    .for_each(|p| s += &format!("   vertex {:e} {:e} {:e}\n", p.x, p.y, p.z));
                s += "  endloop\n endfacet\n";
            }
            s += "endsolid m\n";
            (s.into_bytes(), "m.stl")
        }
        _ => {
            let mut b = vec![0u8; 80];
            b.extend((t.len() as u32).to_le_bytes());
            for f in t {
                b.extend([0u8; 12]);
                f.iter()
                    .map(|&i| at(i))
                    .for_each(|p| p.iter().for_each(|c| b.extend((*c as f32).to_le_bytes())));
                b.extend([0u8; 2]);
            }
            (b, "m.stl")
        }
    }
}

/// A geometric or topological mutation of a valid mesh.
#[derive(Clone, Debug)]
enum Mutation {
    DuplicateTriangle(usize),
    FlipTriangle(usize),
    DegenerateTriangle(usize),
    Hole(usize),
    DisjointShell(f64),
    NestedShell,
    Rotation32(f64, f64, f64),
    Jitter(f64, u64),
    Offset(f64),
    Scale(i32),
    NonFinite(usize, usize),
    BadIndex(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DuplicateTriangle),
        any::<usize>().prop_map(Mutation::FlipTriangle),
        any::<usize>().prop_map(Mutation::DegenerateTriangle),
        any::<usize>().prop_map(Mutation::Hole),
        (1.0f64..10.0).prop_map(Mutation::DisjointShell),
        Just(Mutation::NestedShell),
        (0.0f64..6.3, 0.0f64..6.3, 0.0f64..6.3).prop_map(|(a, b, c)| Mutation::Rotation32(a, b, c)),
        (prop_oneof![Just(1e-7), Just(1e-5), Just(1e-3)], any::<u64>()).prop_map(|(a, s)| Mutation::Jitter(a, s)),
        prop_oneof![Just(1e3), Just(1e6), Just(1e9), Just(1e12), Just(1e15)].prop_map(Mutation::Offset),
        prop_oneof![Just(-150), Just(-40), Just(-20), Just(20), Just(40), Just(150)].prop_map(Mutation::Scale),
        (any::<usize>(), 0usize..3).prop_map(|(v, k)| Mutation::NonFinite(v, k)),
        any::<usize>().prop_map(Mutation::BadIndex),
    ]
}

fn apply(mesh: &TriMesh, m: &Mutation) -> Soup {
    let (mut v, mut t) = (mesh.vertices.clone(), mesh.triangles.clone());
    let nt = t.len();
    match *m {
        Mutation::DuplicateTriangle(i) => t.push(t[i % nt]),
        Mutation::FlipTriangle(i) => t[i % nt].swap(1, 2),
        Mutation::DegenerateTriangle(i) => {
            let f = t[i % nt];
            t[i % nt] = [f[0], f[1], f[1]];
        }
        Mutation::Hole(i) => {
            t.remove(i % nt);
        }
        Mutation::DisjointShell(d) => {
            let n = v.len();
            v.extend(mesh.vertices.iter().map(|p| p + Vec3::new(d * 10.0, 0.0, 0.0)));
            t.extend(mesh.triangles.iter().map(|f| f.map(|i| i + n)));
        }
        Mutation::NestedShell => {
            let n = v.len();
            let c = mesh.mass_properties().center_of_mass;
            v.extend(mesh.vertices.iter().map(|p| c + (p - c) * 0.1));
            t.extend(mesh.triangles.iter().map(|f| [f[0] + n, f[2] + n, f[1] + n]));
        }
        Mutation::Rotation32(a, b, c) => {
            let r = nalgebra::Rotation3::from_euler_angles(a, b, c);
            v = v.iter().map(|p| (r * p).map(|x| x as f32 as f64)).collect();
        }
        Mutation::Jitter(amp, s) => {
            let diag = mesh.mass_properties().bbox_diagonal;
            let mut x = s | 1;
            for p in &mut v {
                for c in p.iter_mut() {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    *c += amp * diag * ((x % 2001) as f64 / 1000.0 - 1.0);
                }
            }
        }
        Mutation::Offset(o) => v.iter_mut().for_each(|p| *p += Vec3::repeat(o)),
        Mutation::Scale(e) => v.iter_mut().for_each(|p| *p *= 10f64.powi(e)),
        Mutation::NonFinite(i, k) => {
            let n = v.len();
            v[i % n][k] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][i % 3];
        }
        Mutation::BadIndex(i) => t[i % nt][i % 3] = v.len() + i % 5,
    }
    (v, t)
}

/// Byte-level damage to a file: truncation, flipped bytes, tokens and header counts replaced.
#[derive(Clone, Debug)]
enum Damage {
    Truncate(usize),
    Flip(usize, u8),
    Token(usize, &'static str),
}

fn damage() -> impl Strategy<Value = Damage> {
    let tokens = prop_oneof![
        Just("nan"),
        Just("inf"),
        Just("-inf"),
        Just("1e999"),
        Just("99999999999999999999999"),
        Just("1000000000000"),
        Just("4294967295"),
        Just("-1"),
        Just("0"),
        Just(""),
        Just("\0\n\u{1b}[31m"),
        Just("é"),
    ];
    prop_oneof![
        any::<usize>().prop_map(Damage::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Flip(i, b)),
        (any::<usize>(), tokens).prop_map(|(i, t)| Damage::Token(i, t)),
    ]
}

fn damaged(bytes: &[u8], d: &Damage) -> Vec<u8> {
    let mut b = bytes.to_vec();
    if b.is_empty() {
        return b;
    }
    match *d {
        Damage::Truncate(i) => b.truncate(i % b.len()),
        Damage::Flip(i, x) => {
            let n = b.len();
            b[i % n] ^= x | 1;
        }
        Damage::Token(i, tok) => {
            // replace the whitespace-separated token that covers byte i (header counts included)
            let n = b.len();
            let at = i % n;
            let start = b[..at]
                .iter()
                .rposition(|c| c.is_ascii_whitespace())
                .map_or(0, |p| p + 1);
            let end = b[at..]
                .iter()
                .position(|c| c.is_ascii_whitespace())
                .map_or(n, |p| at + p);
            b.splice(start..end.max(start), tok.bytes());
        }
    }
    b
}

proptest! {
    // 256 cases per property unless PROPTEST_CASES says otherwise; failures are printed, not saved
    #![proptest_config(ProptestConfig { failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600), ext in 0usize..5) {
        check_input(&bytes, ["a.obj", "a.stl", "a.off", "a.ply", "a"][ext]);
    }

    #[test]
    fn arbitrary_bytes_after_a_header_never_panic(
        bytes in proptest::collection::vec(any::<u8>(), 0..400),
        header in 0usize..5,
    ) {
        let h: &[u8] = [
            b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n".as_slice(),
            b"ply\nformat binary_big_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n",
            b"OFF\n4 4 0\n",
            b"solid x\n",
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n",
        ][header];
        check_input(&[h, &bytes].concat(), ["a.ply", "a.ply", "a.off", "a.stl", "a.obj"][header]);
    }

    #[test]
    fn damaged_files_never_panic(k in 0usize..6, format in 0usize..6, d in proptest::collection::vec(damage(), 1..4)) {
        let (mut bytes, name) = write(&(seed(k).vertices, seed(k).triangles), format);
        for x in &d {
            bytes = damaged(&bytes, x);
        }
        check_input(&bytes, name);
    }

    #[test]
    fn mutated_meshes_are_accepted_or_refused_in_one_line(k in 0usize..6, format in 0usize..6, m in mutation()) {
        let soup = apply(&seed(k), &m);
        let (bytes, name) = write(&soup, format);
        check_input(&bytes, name);
        // several solids are never accepted
        if matches!(m, Mutation::DisjointShell(_) | Mutation::NestedShell) {
            prop_assert!(parse_mesh(&bytes, name).is_err());
        }
    }

    #[test]
    fn evaluate_json_never_panics(text in "\\PC{0,300}", k in 0usize..4) {
        let wrapped = [
            text.clone(),
            format!("{{\"contacts\": {text}}}"),
            format!("{{\"grasps\": [{{\"contacts\": [{text}]}}], \"mu\": 0.36}}"),
            format!("{{\"contacts\": [{{\"point\": [{text}]}}]}}"),
        ][k].clone();
        if let Err(e) = quadgrasp::evaluate::parse_contacts(&wrapped, None) {
            assert_one_line(&e.to_string());
        }
        if let Err(e) = quadgrasp::evaluate::plan_settings(&wrapped) {
            assert_one_line(&e.to_string());
        }
    }

    #[test]
    fn evaluate_of_mutated_contacts_never_panics(
        values in proptest::collection::vec(prop_oneof![
            Just(1e308), Just(-1e308), Just(1e-308), Just(0.0), Just(1.0), Just(-1.0), Just(0.95), Just(5e-324),
            -1.0f64..1.0,
        ], 36),
        mu in prop_oneof![Just(1e-9), Just(1.7e-5), Just(0.36), Just(1e6), 0.01f64..2.0],
    ) {
        let cube = seed(1);
        let object = Object::from_mesh("cube".into(), cube).unwrap();
        let planner = Planner::new(&object, PlanOptions { friction: Friction::new(mu).unwrap(), ..Default::default() }).unwrap();
        // contacts on the four faces x = ±1, y = ±1 with coordinates from `values`
        let contacts: Vec<serde_json::Value> = (0..4)
            .map(|c| {
                let v = &values[c * 9..c * 9 + 9];
                let mut p = [v[0], v[1], v[2]];
                p[c / 2] = if c % 2 == 0 { 1.0 } else { -1.0 };
                serde_json::json!({"point": p, "force": [v[3], v[4], v[5]]})
            })
            .collect();
        let text = serde_json::json!({ "contacts": contacts }).to_string();
        match quadgrasp::evaluate::parse_contacts(&text, None) {
            Err(e) => assert_one_line(&e.to_string()),
            Ok(c) => match quadgrasp::evaluate::evaluate(&planner, &c) {
                Err(e) => assert_one_line(&e.to_string()),
                Ok(r) => {
                    let eps = r.metrics.epsilon_l1_m4.unwrap_or(0.0);
                    prop_assert!(
                        eps <= quadgrasp::core::tolerance::CLOSURE_TOLERANCE || r.force_closure,
                        "pyramid closure without cone closure: {r:?}"
                    );
                }
            },
        }
    }
}
