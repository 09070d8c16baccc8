//! Mesh loading/validation and convex face extraction on the bundled meshes and on bad input.

use quadgrasp::faces::{extract_faces, Face, FaceOptions};
use quadgrasp::geom::Vec3;
use quadgrasp::mesh::{load_mesh, parse_mesh, MeshError, TriMesh};

const MESHES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/meshes/");

fn path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(MESHES).join(name)
}

fn load(name: &str) -> TriMesh {
    load_mesh(&path(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn faces_of(mesh: &TriMesh) -> Vec<Face> {
    extract_faces(mesh, &FaceOptions::default()).expect("faces")
}

/// The faces with each polygon started at its lexicographically smallest vertex, and the area and
/// centroid (a fan from the first vertex) rounded to 1e-12: files that number the same vertices
/// differently start their polygons elsewhere (at the lowest index), and nothing else moves.
fn up_to_start(mut faces: Vec<Face>) -> Vec<Face> {
    let round = |x: f64| (x * 1e12).round() / 1e12;
    for f in &mut faces {
        let lex = |v: &Vec3| [v.x, v.y, v.z];
        let start = (0..f.vertices.len())
            .min_by(|&a, &b| lex(&f.vertices[a]).partial_cmp(&lex(&f.vertices[b])).unwrap())
            .unwrap();
        f.vertices.rotate_left(start);
        f.area = round(f.area);
        f.centroid = f.centroid.map(|x| round(x) + 0.0);
    }
    faces
}

fn region_count(faces: &[Face]) -> usize {
    faces.iter().map(|f| f.region).max().map_or(0, |r| r + 1)
}

/// Winding number of the closed surface around `p` (1 inside, 0 outside), by solid angles.
fn winding_number(mesh: &TriMesh, p: &Vec3) -> f64 {
    let mut total = 0.0;
    for t in &mesh.triangles {
        let (a, b, c) = (
            mesh.vertices[t[0]] - p,
            mesh.vertices[t[1]] - p,
            mesh.vertices[t[2]] - p,
        );
        let (la, lb, lc) = (a.norm(), b.norm(), c.norm());
        let num = a.dot(&b.cross(&c));
        let den = la * lb * lc + a.dot(&b) * lc + b.dot(&c) * la + c.dot(&a) * lb;
        total += 2.0 * num.atan2(den);
    }
    total / (4.0 * std::f64::consts::PI)
}

/// Every property of docs/method.md §3 that a face list must have for this mesh.
fn check_faces(name: &str, mesh: &TriMesh, faces: &[Face]) {
    let mp = mesh.mass_properties();
    // The distance tolerance faces are built with: single-precision files are only that planar.
    let tol = FaceOptions::default().distance_tolerance * mp.bbox_diagonal;
    for (i, f) in faces.iter().enumerate() {
        assert_eq!(f.id, i, "{name}: ids are consecutive");
        assert!(
            (f.normal.norm() - 1.0).abs() < 1e-12,
            "{name}: face {i} normal is not unit"
        );
        let n = f.vertices.len();
        assert!(n >= 3, "{name}: face {i} has {n} vertices");
        for (k, v) in f.vertices.iter().enumerate() {
            assert!(
                (f.normal.dot(v) - f.offset).abs() < tol,
                "{name}: face {i} vertex {k} is off the plane"
            );
            for w in &f.vertices[k + 1..] {
                assert!((v - w).norm() > tol, "{name}: face {i} repeats a vertex");
            }
            let (prev, next) = (f.vertices[(k + n - 1) % n], f.vertices[(k + 1) % n]);
            let (e1, e2) = (v - prev, next - v);
            // Counter-clockwise seen from outside: the turn points along -normal, strictly (no straight corners).
            let s = e1.cross(&e2).dot(&-f.normal);
            assert!(
                s > 1e-7 * e1.norm() * e2.norm(),
                "{name}: face {i} corner {k} is not strictly convex ({s:e})"
            );
        }
        assert!(
            f.contains(&f.centroid, tol),
            "{name}: face {i} does not contain its centroid"
        );
        let h = 1e-4 * mp.bbox_diagonal;
        let inside = winding_number(mesh, &(f.centroid + f.normal * h));
        let outside = winding_number(mesh, &(f.centroid - f.normal * h));
        assert!(
            (inside - 1.0).abs() < 1e-6 && outside.abs() < 1e-6,
            "{name}: face {i} normal is not inward"
        );
    }
    let face_area: f64 = faces.iter().map(|f| f.area).sum();
    let mesh_area = mesh.surface_area();
    assert!(
        (face_area - mesh_area).abs() < 1e-9 * mesh_area,
        "{name}: faces cover {face_area}, mesh {mesh_area}"
    );
    // Exactly once: a point near each triangle's centroid lies in exactly one face.
    for t in &mesh.triangles {
        let (a, b, c) = (mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]);
        let p = a * 0.5 + b * 0.3 + c * 0.2;
        let hits = faces.iter().filter(|f| f.contains(&p, tol)).count();
        assert_eq!(hits, 1, "{name}: a surface point lies in {hits} faces");
    }
}

/// (file, planar regions after merging, from docs/method.md §5).
const SHARED: &[(&str, usize)] = &[
    ("tetrahedron.obj", 4),
    ("cube.obj", 6),
    ("octahedron.obj", 8),
    ("triangular_prism.obj", 5),
    ("hexagonal_prism.obj", 8),
    ("cuboctahedron.obj", 14),
    ("truncated_octahedron.obj", 14),
    ("truncated_octahedron.stl", 14),
    ("tetrakis_hexahedron.obj", 24),
    ("truncated_icosahedron.obj", 32),
    ("icosphere_1.obj", 80),
    ("icosphere_2.obj", 320),
    ("icosphere_3.obj", 1280),
    ("l_bracket.obj", 8),
    ("l_bracket.off", 8),
    ("plate_with_hole.obj", 10),
];

/// Regions that docs/method.md §5 says are not convex and so must split.
const NON_CONVEX: &[&str] = &["l_bracket.obj", "l_bracket.off", "plate_with_hole.obj"];

#[test]
fn shared_meshes_give_the_documented_planar_regions() {
    for &(name, regions) in SHARED {
        let mesh = load(name);
        let faces = faces_of(&mesh);
        eprintln!("{name}: {} regions, {} faces", region_count(&faces), faces.len());
        assert_eq!(region_count(&faces), regions, "{name}: planar regions");
        if NON_CONVEX.contains(&name) {
            assert!(faces.len() > regions, "{name}: non-convex caps must split");
        } else {
            assert_eq!(faces.len(), regions, "{name}: every region is convex");
        }
        check_faces(name, &mesh, &faces);
    }
}

#[test]
fn triangle_normals_are_the_faces_of_a_mesh_without_coplanar_neighbours() {
    let mesh = load("icosphere_1.obj");
    let normals = mesh.triangle_normals();
    let faces = faces_of(&mesh);
    assert_eq!(normals.len(), 80);
    assert_eq!(faces.len(), 80);
    for face in &faces {
        let nearest = normals
            .iter()
            .map(|n| (n - face.normal).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-9,
            "face {}: no triangle normal within {nearest:e}",
            face.id
        );
    }
    for (t, n) in normals.iter().enumerate() {
        assert!((n.norm() - 1.0).abs() < 1e-12, "triangle {t}: |n| = {}", n.norm());
    }
}

#[test]
fn non_convex_caps_split_into_few_pieces() {
    // The L cap splits into 2 and the annulus into 4: Hertel–Mehlhorn is within 4x of optimal and
    // these regions are simple enough that the greedy pass should find the optimum.
    let l = faces_of(&load("l_bracket.obj"));
    assert_eq!(l.len(), 6 + 2 * 2);
    let plate = faces_of(&load("plate_with_hole.obj"));
    assert_eq!(plate.len(), 8 + 2 * 4);
}

#[test]
fn mass_properties_of_known_solids() {
    let cube = load("cube.obj").mass_properties();
    assert!((cube.volume - 8.0).abs() < 1e-12);
    assert!(cube.center_of_mass.norm() < 1e-12);
    assert!((cube.r_max - 3f64.sqrt()).abs() < 1e-12);
    assert!((cube.bbox_diagonal - 2.0 * 3f64.sqrt()).abs() < 1e-12);
    assert_eq!(cube.bbox_min, Vec3::new(-1.0, -1.0, -1.0));

    // L of a 3 x 0.8 bar and a 0.8 x 1.7 bar, extruded 1.2.
    let l = load("l_bracket.obj").mass_properties();
    let (a1, a2) = (3.0 * 0.8, 0.8 * 1.7);
    assert!((l.volume - (a1 + a2) * 1.2).abs() < 1e-12);
    let cx = (a1 * 1.5 + a2 * 0.4) / (a1 + a2);
    let cy = (a1 * 0.4 + a2 * (0.8 + 0.85)) / (a1 + a2);
    assert!(
        (l.center_of_mass - Vec3::new(cx, cy, 0.6)).norm() < 1e-12,
        "{:?}",
        l.center_of_mass
    );

    let plate = load("plate_with_hole.obj").mass_properties();
    assert!((plate.volume - 12.0 * 0.5).abs() < 1e-12);
    assert!((plate.center_of_mass - Vec3::new(0.0, 0.0, 0.25)).norm() < 1e-12);
}

#[test]
fn obj_and_off_of_the_l_bracket_give_the_same_faces() {
    let obj = faces_of(&load("l_bracket.obj"));
    let off = faces_of(&load("l_bracket.off"));
    assert_eq!(up_to_start(obj), up_to_start(off));
}

#[test]
fn stl_and_obj_of_the_truncated_octahedron_agree() {
    let obj = faces_of(&load("truncated_octahedron.obj"));
    let stl = faces_of(&load("truncated_octahedron.stl"));
    assert_eq!(obj.len(), stl.len());
    let sorted = |f: &[Face]| {
        let mut a: Vec<f64> = f.iter().map(|f| f.area).collect();
        a.sort_by(f64::total_cmp);
        a
    };
    for (a, b) in sorted(&obj).iter().zip(sorted(&stl)) {
        assert!((a - b).abs() < 1e-5 * a, "areas {a} vs {b}");
    }
}

#[test]
fn ascii_stl_and_ply_load() {
    let cube = load("cube.obj");
    let expected = faces_of(&cube);

    let mut stl = String::from("solid cube\n");
    for t in &cube.triangles {
        stl += "facet normal 0 0 0\nouter loop\n";
        for &i in t {
            let v = cube.vertices[i];
            stl += &format!("vertex {} {} {}\n", v.x, v.y, v.z);
        }
        stl += "endloop\nendfacet\n";
    }
    stl += "endsolid cube\n";
    let from_stl = faces_of(&parse_mesh(stl.as_bytes(), "cube.stl").unwrap());
    assert_eq!(from_stl.len(), 6);
    assert!((from_stl.iter().map(|f| f.area).sum::<f64>() - 24.0).abs() < 1e-12);

    let header = |encoding: &str| {
        format!(
            "ply\nformat {encoding} 1.0\ncomment test\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n\
             element face {}\nproperty list uchar int vertex_indices\nend_header\n",
            cube.vertices.len(),
            cube.triangles.len()
        )
    };
    let mut ascii = header("ascii");
    for v in &cube.vertices {
        ascii += &format!("{} {} {}\n", v.x, v.y, v.z);
    }
    for t in &cube.triangles {
        ascii += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
    }
    assert_eq!(faces_of(&parse_mesh(ascii.as_bytes(), "cube.ply").unwrap()), expected);

    let mut binary = header("binary_little_endian").into_bytes();
    for v in &cube.vertices {
        for c in v.iter() {
            binary.extend((*c as f32).to_le_bytes());
        }
    }
    for t in &cube.triangles {
        binary.push(3);
        for &i in t {
            binary.extend((i as i32).to_le_bytes());
        }
    }
    assert_eq!(faces_of(&parse_mesh(&binary, "no_extension").unwrap()), expected);
    // Cut inside the face list.
    let cut = &binary[..binary.len() - 7];
    let err = parse_mesh(cut, "cube.ply").map(|_| ()).unwrap_err();
    assert!(matches!(err, MeshError::Truncated { .. }), "{err:?}");
}

#[test]
fn binary_stl_with_a_solid_header_is_binary() {
    let mut bytes = std::fs::read(path("truncated_octahedron.stl")).unwrap();
    bytes[..6].copy_from_slice(b"solid ");
    let mesh = parse_mesh(&bytes, "x.stl").unwrap();
    assert_eq!(faces_of(&mesh).len(), 14);
}

#[test]
fn off_with_polygons_and_comments_is_fan_triangulated() {
    let off = "# a cube written with quads\nOFF\n8 6 12\n\
               -1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n\
               4 0 3 2 1 # bottom\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";
    let mesh = parse_mesh(off.as_bytes(), "cube.off").unwrap();
    assert_eq!(mesh.triangles.len(), 12);
    let faces = faces_of(&mesh);
    assert_eq!(faces.len(), 6);
    check_faces("quad cube", &mesh, &faces);
}

fn flipped(mesh: &TriMesh) -> TriMesh {
    let tris = mesh.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
    TriMesh::from_raw(mesh.vertices.clone(), tris).unwrap()
}

#[test]
fn an_inverted_mesh_gives_the_same_faces() {
    for name in [
        "cube.obj",
        "l_bracket.obj",
        "plate_with_hole.obj",
        "truncated_icosahedron.obj",
    ] {
        let mesh = load(name);
        // (vertices are numbered by first use, which the winding changes)
        assert_eq!(
            up_to_start(faces_of(&flipped(&mesh))),
            up_to_start(faces_of(&mesh)),
            "{name}"
        );
    }
    // And from a file written inside out.
    let text = std::fs::read_to_string(path("l_bracket.obj")).unwrap();
    let inverted: String = text
        .lines()
        .map(|l| match l.split_whitespace().collect::<Vec<_>>()[..] {
            ["f", a, b, c] => format!("f {a} {c} {b}\n"),
            _ => format!("{l}\n"),
        })
        .collect();
    assert_ne!(inverted, text);
    let from_file = parse_mesh(inverted.as_bytes(), "inverted.obj").unwrap();
    // (the OBJ reader numbers vertices by first use, which the winding changes)
    assert_eq!(
        up_to_start(faces_of(&from_file)),
        up_to_start(faces_of(&load("l_bracket.obj")))
    );
}

#[test]
fn rigid_motions_scaling_and_mirroring_keep_the_faces() {
    let axis = nalgebra::Unit::new_normalize(Vec3::new(0.3, -0.5, 0.8));
    let rot = nalgebra::Rotation3::from_axis_angle(&axis, 0.7);
    let shift = Vec3::new(12.5, -3.0, 7.25);
    for name in [
        "cuboctahedron.obj",
        "l_bracket.obj",
        "plate_with_hole.obj",
        "icosphere_2.obj",
        "truncated_icosahedron.obj",
    ] {
        let mesh = load(name);
        let base = faces_of(&mesh);
        let area: f64 = base.iter().map(|f| f.area).sum();
        type Map<'a> = Box<dyn Fn(&Vec3) -> Vec3 + 'a>;
        let cases: [(&str, Map, f64); 4] = [
            ("rotated+translated", Box::new(|v: &Vec3| rot * v + shift), 1.0),
            ("scaled x1000", Box::new(|v: &Vec3| v * 1000.0), 1e6),
            ("scaled x0.001", Box::new(|v: &Vec3| v * 1e-3), 1e-6),
            ("mirrored", Box::new(|v: &Vec3| Vec3::new(-v.x, v.y, v.z)), 1.0),
        ];
        for (what, f, area_factor) in cases {
            let moved = mesh.transformed(f);
            let faces = faces_of(&moved);
            assert_eq!(faces.len(), base.len(), "{name} {what}");
            assert_eq!(region_count(&faces), region_count(&base), "{name} {what}");
            let moved_area: f64 = faces.iter().map(|f| f.area).sum();
            assert!(
                (moved_area - area * area_factor).abs() < 1e-9 * moved_area,
                "{name} {what}"
            );
            check_faces(&format!("{name} {what}"), &moved, &faces);
        }
    }
}

#[test]
fn triangle_order_does_not_change_the_counts() {
    for name in [
        "l_bracket.obj",
        "plate_with_hole.obj",
        "truncated_icosahedron.obj",
        "tetrakis_hexahedron.obj",
    ] {
        let mesh = load(name);
        let base = faces_of(&mesh);
        // Reverse the triangle list and rotate each triangle's corners.
        let tris: Vec<[usize; 3]> = mesh.triangles.iter().rev().map(|t| [t[1], t[2], t[0]]).collect();
        let shuffled = TriMesh::from_raw(mesh.vertices.clone(), tris).unwrap();
        let faces = faces_of(&shuffled);
        assert_eq!(faces.len(), base.len(), "{name}");
        assert_eq!(region_count(&faces), region_count(&base), "{name}");
        check_faces(name, &shuffled, &faces);
    }
}

#[test]
fn regions_are_bounded_by_the_seed_plane_distance() {
    // Two triangles folded along their shared edge by an angle below the angle tolerance: whether
    // they merge is decided by how far the far corner lies from the seed triangle's plane.
    let fold = |lift: f64| TriMesh {
        vertices: vec![Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::new(1.0, 1.0, lift)],
        triangles: vec![[0, 1, 2], [1, 3, 2]],
        removed_triangles: 0,
    };
    let options = FaceOptions::default();
    assert!(5e-6 * 2f64.sqrt() < options.angle_tolerance);
    assert_eq!(extract_faces(&fold(5e-6), &options).unwrap().len(), 2);
    let flat = extract_faces(&fold(1e-7), &options).unwrap();
    assert_eq!(flat.len(), 1);
    assert_eq!(flat[0].vertices.len(), 4);
}

#[test]
fn jitter_below_the_tolerances_keeps_the_faces() {
    let mesh = load("cuboctahedron.obj");
    let diag = mesh.mass_properties().bbox_diagonal;
    // A deterministic pseudo-random offset per vertex, from its own coordinates.
    let jittered = mesh.transformed(|v| {
        let k = v.x * 12.9898 + v.y * 78.233 + v.z * 37.719;
        v + Vec3::new((k * 1.1).sin(), (k * 2.3).sin(), (k * 3.7).sin()) * 1e-8 * diag
    });
    let faces = faces_of(&jittered);
    assert_eq!(faces.len(), 14);
    check_faces("jittered cuboctahedron", &jittered, &faces);
}

#[test]
fn extraction_is_deterministic() {
    for name in ["plate_with_hole.obj", "icosphere_2.obj"] {
        let a = faces_of(&load(name));
        let b = faces_of(&load(name));
        assert_eq!(a, b);
        // Regions in order of their first triangle: region ids never decrease along the list.
        assert!(a.windows(2).all(|w| w[0].region <= w[1].region));
        // Each polygon starts at its vertex of lowest index in the mesh, so its order moves with the object.
        let mesh = load(name);
        let index = |p: &Vec3| mesh.vertices.iter().position(|v| v == p).unwrap();
        for f in &a {
            let first = index(&f.vertices[0]);
            assert!(f.vertices.iter().all(|v| index(v) >= first));
        }
    }
}

#[test]
fn inward_normals_point_to_the_centre_of_convex_solids() {
    for name in ["tetrahedron.obj", "cube.obj", "cuboctahedron.obj", "icosphere_1.obj"] {
        let mesh = load(name);
        let com = mesh.mass_properties().center_of_mass;
        for f in faces_of(&mesh) {
            assert!(f.normal.dot(&(com - f.centroid)) > 0.0, "{name}: face {}", f.id);
            assert!(f.normal.dot(&com) > f.offset);
        }
    }
}

#[test]
fn contains_rejects_points_off_the_face() {
    let faces = faces_of(&load("cube.obj"));
    let f = &faces[0];
    assert!(f.contains(&f.centroid, 1e-9));
    assert!(!f.contains(&(f.centroid + f.normal * 0.01), 1e-9));
    for v in &f.vertices {
        assert!(f.contains(v, 1e-9));
        let beyond = f.centroid + (v - f.centroid) * 1.01;
        assert!(!f.contains(&beyond, 1e-9));
    }
}

// ---------------------------------------------------------------- bad input

const TETRA_OFF: &str = "OFF\n4 4 0\n1 1 1\n1 -1 -1\n-1 1 -1\n-1 -1 1\n3 1 2 0\n3 3 0 2\n3 3 2 1\n3 3 1 0\n";

fn cube_obj_lines() -> Vec<String> {
    std::fs::read_to_string(path("cube.obj"))
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

fn parse_lines(lines: &[String], name: &str) -> Result<TriMesh, MeshError> {
    parse_mesh(lines.join("\n").as_bytes(), name)
}

#[test]
fn the_tetrahedron_off_fixture_is_valid() {
    // So that every bad variant below fails for its own reason only.
    assert_eq!(faces_of(&parse_mesh(TETRA_OFF.as_bytes(), "t.off").unwrap()).len(), 4);
}

#[test]
fn each_bad_input_has_its_own_error() {
    let cube = cube_obj_lines();
    let first_face = cube.iter().position(|l| l.starts_with("f ")).unwrap();

    let mut open = cube.clone();
    open.remove(first_face);

    let mut non_manifold = cube.clone();
    non_manifold.push("v 0 -5 -5".into());
    // Edge 1-5 of the cube gets a third triangle.
    non_manifold.push("f 1 5 9".into());

    let mut misoriented = cube.clone();
    let parts: Vec<&str> = cube[first_face].split_whitespace().collect();
    misoriented[first_face] = format!("f {} {} {}", parts[1], parts[3], parts[2]);

    let stl = std::fs::read(path("truncated_octahedron.stl")).unwrap();

    type Case = (&'static str, Result<TriMesh, MeshError>, fn(&MeshError) -> bool);
    let cases: Vec<Case> = vec![
        ("empty file", parse_mesh(b"", "empty.obj"), |e| {
            matches!(e, MeshError::Empty)
        }),
        ("blank file", parse_mesh(b"  \n\n", "blank.stl"), |e| {
            matches!(e, MeshError::Empty)
        }),
        (
            "OBJ without faces",
            parse_mesh(b"v 0 0 0\nv 1 0 0\n", "points.obj"),
            |e| matches!(e, MeshError::Empty),
        ),
        (
            "truncated binary STL",
            parse_mesh(&stl[..stl.len() - 10], "t.stl"),
            |e| matches!(e, MeshError::Truncated { .. }),
        ),
        ("binary STL header only", parse_mesh(&stl[..40], "t.stl"), |e| {
            matches!(e, MeshError::Truncated { .. })
        }),
        (
            "binary STL with trailing bytes",
            parse_mesh(&[&stl[..], &[0u8; 3]].concat(), "t.stl"),
            |e| matches!(e, MeshError::Parse { .. }),
        ),
        ("truncated OFF", parse_mesh(&TETRA_OFF.as_bytes()[..40], "t.off"), |e| {
            matches!(e, MeshError::Truncated { .. })
        }),
        (
            "NaN coordinate (OFF)",
            parse_mesh(TETRA_OFF.replace("-1 1 -1", "-1 nan -1").as_bytes(), "t.off"),
            |e| matches!(e, MeshError::NonFinite { vertex: 2, .. }),
        ),
        (
            "infinite coordinate (OBJ)",
            parse_lines(
                &cube
                    .iter()
                    .map(|l| l.replace("v 1 1 1", "v 1 inf 1"))
                    .collect::<Vec<_>>(),
                "c.obj",
            ),
            |e| matches!(e, MeshError::NonFinite { .. }),
        ),
        (
            "index out of range (OFF)",
            parse_mesh(TETRA_OFF.replace("3 3 1 0", "3 3 1 9").as_bytes(), "t.off"),
            |e| matches!(e, MeshError::IndexOutOfRange { .. }),
        ),
        (
            "index out of range (OBJ)",
            parse_lines(&[cube.clone(), vec!["f 1 2 99".into()]].concat(), "c.obj"),
            |e| matches!(e, MeshError::IndexOutOfRange { .. }),
        ),
        ("open mesh", parse_lines(&open, "open.obj"), |e| {
            matches!(e, MeshError::OpenMesh { .. })
        }),
        ("non-manifold edge", parse_lines(&non_manifold, "nm.obj"), |e| {
            matches!(e, MeshError::NonManifold { count: 3, .. })
        }),
        ("inconsistent orientation", parse_lines(&misoriented, "mis.obj"), |e| {
            matches!(e, MeshError::InconsistentOrientation { .. })
        }),
        (
            "degenerate triangle",
            parse_mesh(
                TETRA_OFF
                    .replace("4 4 0", "5 5 0")
                    .replace("-1 -1 1\n", "-1 -1 1\n0 0 -1\n")
                    .replace("3 3 1 0\n", "3 3 1 0\n3 1 4 2\n")
                    .as_bytes(),
                "d.off",
            ),
            |e| matches!(e, MeshError::DegenerateTriangle { triangle: 4, .. }),
        ),
        (
            // in place of a real triangle, so removing it leaves a hole
            "corners welded together",
            parse_mesh(
                TETRA_OFF
                    .replace("4 4 0", "5 4 0")
                    .replace("-1 -1 1\n", "-1 -1 1\n1 1 1.0000000000001\n")
                    .replace("3 3 1 0\n", "3 3 4 0\n")
                    .as_bytes(),
                "w.off",
            ),
            |e| matches!(e, MeshError::DegenerateTriangle { triangle: 3, .. }),
        ),
        (
            "fewer than 4 triangles",
            parse_mesh(
                b"OFF\n4 3 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 1 2 3\n",
                "three.off",
            ),
            |e| matches!(e, MeshError::TooFewTriangles { count: 3 }),
        ),
        (
            "flat double-sided sheet",
            parse_mesh(
                b"OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0.25 0.25 0\n3 3 0 1\n3 3 1 2\n3 3 2 0\n3 0 2 1\n",
                "sheet.off",
            ),
            |e| matches!(e, MeshError::ZeroVolume { .. }),
        ),
        (
            "garbage text",
            parse_mesh(b"hello, this is not a mesh\n", "notes.txt"),
            |e| matches!(e, MeshError::UnknownFormat { .. }),
        ),
        (
            "garbage bytes",
            parse_mesh(&[0xff, 0x00, 0x13, 0x37, 0x42], "blob"),
            |e| matches!(e, MeshError::UnknownFormat { .. }),
        ),
        ("garbage OFF", parse_mesh(b"OFF\nthree four five\n", "g.off"), |e| {
            matches!(e, MeshError::Parse { .. })
        }),
        (
            "garbage ASCII STL",
            parse_mesh(b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 zero\n", "g.stl"),
            |e| matches!(e, MeshError::Parse { .. }),
        ),
        (
            "garbage PLY",
            parse_mesh(b"ply\nformat ascii 1.0\nelement vertex one\nend_header\n", "g.ply"),
            |e| matches!(e, MeshError::Parse { .. }),
        ),
    ];
    for (what, result, expected) in cases {
        match result {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => {
                eprintln!("{what}: {e}");
                assert!(expected(&e), "{what}: wrong error {e:?}");
                assert!(!e.to_string().is_empty());
            }
        }
    }
}

/// Zero-area triangles that a closed surface does not need, or that cover a T-junction, are removed
/// (splitting the triangle across a needle's long edge), leaving the solid it bounds unchanged.
#[test]
fn zero_area_triangles_of_a_closed_surface_are_removed() {
    let tetra = parse_mesh(TETRA_OFF.as_bytes(), "t.off").unwrap();
    // a stray triangle whose corners weld into two: it covers nothing
    let collapsed = TETRA_OFF
        .replace("4 4 0", "5 5 0")
        .replace("-1 -1 1\n", "-1 -1 1\n1 1 1.0000000000001\n")
        .replace("3 3 1 0\n", "3 3 1 0\n3 0 4 2\n");
    // edge 1-2 of the tetrahedron with its midpoint 4 on one side only: a T-junction closed by the
    // needle (1, 2, 4), as exporters write it
    let needle = TETRA_OFF
        .replace("4 4 0", "5 6 0")
        .replace("-1 -1 1\n", "-1 -1 1\n0 0 -1\n")
        .replace("3 1 2 0\n", "3 1 4 0\n3 4 2 0\n3 1 2 4\n");
    for (what, text, removed) in [("collapsed", collapsed, 1), ("needle", needle, 1)] {
        let mesh = parse_mesh(text.as_bytes(), "r.off").unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(mesh.removed_triangles, removed, "{what}");
        let (m, t) = (mesh.mass_properties(), tetra.mass_properties());
        assert!(
            (m.volume - t.volume).abs() < 1e-15 && (m.center_of_mass - t.center_of_mass).norm() < 1e-15,
            "{what}"
        );
        let faces = faces_of(&mesh);
        assert_eq!(faces.len(), 4, "{what}");
        let area: f64 = faces.iter().map(|f| f.area).sum();
        let tetra_area: f64 = faces_of(&tetra).iter().map(|f| f.area).sum();
        assert!((area - tetra_area).abs() < 1e-12, "{what}: area {area} vs {tetra_area}");
    }
    assert_eq!(tetra.removed_triangles, 0);
}

#[test]
fn an_open_mesh_error_names_the_edge() {
    let mut open = cube_obj_lines();
    let first = open.iter().position(|l| l.starts_with("f ")).unwrap();
    open.remove(first);
    let message = parse_lines(&open, "open.obj").unwrap_err().to_string();
    assert!(message.contains("edge") && message.contains(" to "), "{message}");
}

#[test]
fn an_unreadable_file_is_reported() {
    let missing = path("no_such_mesh.obj");
    assert!(matches!(load_mesh(&missing), Err(MeshError::Unreadable { .. })));
}

#[test]
fn load_mesh_reads_from_disk() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("tetra.off");
    std::fs::write(&file, TETRA_OFF).unwrap();
    assert_eq!(load_mesh(&file).unwrap().triangles.len(), 4);
}

mod no_panics {
    use super::*;
    use proptest::prelude::*;

    fn sample_files() -> Vec<(&'static str, Vec<u8>)> {
        ["cube.obj", "l_bracket.off", "truncated_octahedron.stl"]
            .into_iter()
            .map(|n| (n, std::fs::read(path(n)).unwrap()))
            .chain([("t.ply", b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n1 1 1\n1 -1 -1\n-1 1 -1\n-1 -1 1\n3 1 2 0\n3 3 0 2\n3 3 2 1\n3 3 1 0\n".to_vec())])
            .collect()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, failure_persistence: None, ..ProptestConfig::default() })]

        #[test]
        fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), ext in prop_oneof!["obj", "stl", "off", "ply", "bin"]) {
            let _ = parse_mesh(&bytes, &format!("x.{ext}"));
        }

        #[test]
        fn damaged_files_never_panic(which in 0usize..4, cut in 0.0f64..1.0, flips in proptest::collection::vec((0.0f64..1.0, any::<u8>()), 0..4)) {
            let files = sample_files();
            let (name, bytes) = &files[which];
            let mut damaged = bytes[..(bytes.len() as f64 * cut) as usize].to_vec();
            let len = damaged.len();
            for (at, b) in flips {
                if len > 0 {
                    damaged[((len as f64 * at) as usize).min(len - 1)] = b;
                }
            }
            if let Ok(mesh) = parse_mesh(&damaged, name) {
                let _ = extract_faces(&mesh, &FaceOptions::default());
            }
        }
    }
}
