//! Objects made of convex pieces (the convex decompositions simulators ship as one collision file) are
//! planned on the union of the pieces: only faces on the object's convex hull, the union's centre of mass.

mod common;

use common::plan_object;
use quadgrasp::geom::Vec3;
use quadgrasp::mesh::{parse_mesh, MeshError, TriMesh};
use quadgrasp::plan::{Object, PlanOptions};
use quadgrasp::{ContactRule, PositionMode};
use std::path::PathBuf;

fn pybullet(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/pybullet")
        .join(name)
}

/// OBJ text of axis-aligned boxes, each its own shell.
fn boxes(list: &[([f64; 3], [f64; 3])]) -> String {
    let mut s = String::new();
    for (k, (lo, hi)) in list.iter().enumerate() {
        for c in 0..8 {
            let p = [
                [lo[0], hi[0]][c & 1],
                [lo[1], hi[1]][(c >> 1) & 1],
                [lo[2], hi[2]][c >> 2],
            ];
            s += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        for q in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            let i = q.map(|i| i + 1 + 8 * k);
            s += &format!("f {} {} {}\nf {} {} {}\n", i[0], i[1], i[2], i[0], i[2], i[3]);
        }
    }
    s
}

/// `text` with the boxes from `first` on wound inwards (their faces reversed).
fn inward_from(text: &str, first: usize) -> String {
    let mut faces = 0;
    let mut out = String::new();
    for line in text.lines() {
        match line.strip_prefix("f ") {
            Some(rest) if faces / 12 >= first => {
                faces += 1;
                let i: Vec<&str> = rest.split(' ').collect();
                out += &format!("f {} {} {}\n", i[0], i[2], i[1]);
            }
            Some(_) => {
                faces += 1;
                out += &format!("{line}\n");
            }
            None => out += &format!("{line}\n"),
        }
    }
    out
}

fn mass(text: &str) -> (f64, Vec3) {
    let m = parse_mesh(text.as_bytes(), "boxes.obj").unwrap().mass_properties();
    (m.volume, m.center_of_mass)
}

/// Every face of the object lies in a plane with the whole object on its inner side.
fn assert_hull_faces(object: &Object) {
    let tol = 1e-9 * object.mass.bbox_diagonal;
    for f in &object.faces {
        for v in &object.mesh.vertices {
            assert!(f.normal.dot(v) >= f.offset - tol, "face {} is not on the hull", f.id);
        }
    }
}

#[test]
fn overlapping_boxes_are_one_solid_with_the_union_mass() {
    // [0,2]³ ∪ [1,3]×[0,2]²: the box [0,3]×[0,2]², volume 12, centroid (1.5, 1, 1)
    let text = boxes(&[([0.0; 3], [2.0; 3]), ([1.0, 0.0, 0.0], [3.0, 2.0, 2.0])]);
    let mesh = parse_mesh(text.as_bytes(), "two.obj").unwrap();
    assert_eq!(mesh.pieces(), 2);
    let object = Object::from_mesh("two.obj".into(), mesh).unwrap();
    assert!((object.mass.volume - 12.0).abs() < 1e-9, "{}", object.mass.volume);
    assert!((object.mass.center_of_mass - Vec3::new(1.5, 1.0, 1.0)).norm() < 1e-9);
    // the two inner walls (x = 1 of the second box, x = 2 of the first) take no part
    assert_eq!((object.faces.len(), object.inner_faces), (10, 2));
    assert_hull_faces(&object);
    assert!(object.faces.iter().enumerate().all(|(k, f)| f.id == k));
    let report = plan_object(&object, PlanOptions::default());
    assert!(!report.grasps.is_empty());
    for g in &report.grasps {
        assert!(g.force_closure && g.equilibrium_residual <= 1e-9);
    }
}

#[test]
fn the_union_volume_is_inclusion_exclusion_over_the_pieces() {
    // an L: [0,2]³ ∪ [0.5,4]×[0.25,1]²: volumes 8 + 1.96875 − 0.84375 (the overlap [0.5,2]×[0.25,1]²)
    let (v, c) = mass(&boxes(&[([0.0; 3], [2.0; 3]), ([0.5, 0.25, 0.25], [4.0, 1.0, 1.0])]));
    let moment = Vec3::new(1.0, 1.0, 1.0) * 8.0 + Vec3::new(2.25, 0.625, 0.625) * 1.96875
        - Vec3::new(1.25, 0.625, 0.625) * 0.84375;
    assert!(
        (v - 9.125).abs() < 1e-9 && (c - moment / 9.125).norm() < 1e-9,
        "{v} {c}"
    );
    // a plus sign of three bars, every pair and all three meeting: 3·3 − 3·1 + 1 = 7 unit cubes
    let (v, c) = mass(&boxes(&[
        ([0.0; 3], [3.0, 1.0, 1.0]),
        ([1.0, -1.0, 0.0], [2.0, 2.0, 1.0]),
        ([1.0, 0.0, -1.0], [2.0, 1.0, 2.0]),
    ]));
    assert!(
        (v - 7.0).abs() < 1e-9 && (c - Vec3::new(1.5, 0.5, 0.5)).norm() < 1e-9,
        "{v} {c}"
    );
    // touching along a face, or 0.2 % of the size apart, as decompositions leave them: one solid
    let (v, _) = mass(&boxes(&[([0.0; 3], [2.0; 3]), ([2.0, 0.5, 0.5], [3.0, 1.5, 1.5])]));
    assert!((v - 9.0).abs() < 1e-9);
    let (v, _) = mass(&boxes(&[([0.0; 3], [2.0; 3]), ([2.01, 0.5, 0.5], [3.0, 1.5, 1.5])]));
    assert!((v - (8.0 + 0.99)).abs() < 1e-9);
}

/// Pieces given each with its own vertices that touch along an edge or at a corner (as decompositions
/// do) weld into a non-manifold or pinched shell; welded one by one they are the pieces of a union. One
/// shell that touches itself so is still refused.
#[test]
fn pieces_touching_at_an_edge_or_a_corner_are_one_union() {
    for (what, second) in [
        ("edge", ([2.0, 2.0, 0.0], [4.0, 4.0, 2.0])),
        ("corner", ([2.0; 3], [4.0; 3])),
    ] {
        let text = boxes(&[([0.0; 3], [2.0; 3]), second]);
        let mesh = parse_mesh(text.as_bytes(), "t.obj").unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(mesh.pieces(), 2, "{what}");
        let object = Object::from_mesh("t.obj".into(), mesh).unwrap();
        assert!(
            (object.mass.volume - 16.0).abs() < 1e-9,
            "{what}: {}",
            object.mass.volume
        );
        assert_hull_faces(&object);
        let report = plan_object(&object, PlanOptions::default());
        assert!(!report.grasps.is_empty(), "{what}");
        for g in &report.grasps {
            assert!(g.force_closure && g.equilibrium_residual <= 1e-9, "{what}");
        }
    }
    // the same two boxes with the shared corner as one vertex of one shell
    let one = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/repro/touching_cubes_at_a_vertex.obj"),
    )
    .unwrap();
    assert!(matches!(
        parse_mesh(one.as_bytes(), "v.obj"),
        Err(MeshError::PinchedVertex { .. })
    ));
}

#[test]
fn pieces_that_do_not_meet_or_nest_are_refused() {
    let apart = boxes(&[([0.0; 3], [1.0; 3]), ([2.0, 0.0, 0.0], [3.0, 1.0, 1.0])]);
    let e = parse_mesh(apart.as_bytes(), "apart.obj").unwrap_err();
    assert!(matches!(e, MeshError::SeparateSolids { count: 2, .. }), "{e}");
    assert!(e.to_string().contains("2 separate solids"), "{e}");
    let nested = boxes(&[([0.0; 3], [3.0; 3]), ([1.0; 3], [2.0; 3])]);
    let e = parse_mesh(nested.as_bytes(), "nested.obj").unwrap_err();
    assert!(matches!(e, MeshError::NestedShells { count: 2 }), "{e}");
    // the inner box wound inwards: a cavity
    let e = parse_mesh(inward_from(&nested, 1).as_bytes(), "cavity.obj").unwrap_err();
    assert!(matches!(e, MeshError::NestedShells { count: 2 }), "{e}");
    // overlapping boxes, one wound inwards
    let mixed = boxes(&[([0.0; 3], [2.0; 3]), ([1.0; 3], [3.0; 3])]);
    parse_mesh(mixed.as_bytes(), "mixed.obj").unwrap();
    let e = parse_mesh(inward_from(&mixed, 1).as_bytes(), "mixed.obj").unwrap_err();
    assert!(matches!(e, MeshError::NestedShells { count: 2 }), "{e}");
    // an L-shaped (non-convex) shell beside a box it touches: the union is not computed
    let l = parse_mesh(
        std::fs::read(common::mesh_path("l_bracket.obj")).unwrap().as_slice(),
        "l.obj",
    )
    .unwrap();
    let lo = l.mass_properties().bbox_min;
    let mut vertices = l.vertices.clone();
    let mut triangles = l.triangles.clone();
    let cube = parse_mesh(boxes(&[([0.0; 3], [1.0; 3])]).as_bytes(), "c.obj").unwrap();
    let n = vertices.len();
    vertices.extend(cube.vertices.iter().map(|v| v + lo - Vec3::new(0.5, 0.5, 0.5)));
    triangles.extend(cube.triangles.iter().map(|t| t.map(|i| i + n)));
    let e = TriMesh::from_raw(vertices, triangles).unwrap_err();
    assert!(e.to_string().contains("not convex"), "{e}");
}

#[test]
fn a_pybullet_decomposition_plans_verified_grasps() {
    let object = Object::load(&pybullet("random_807.obj")).unwrap();
    assert_eq!(object.mesh.pieces(), 3);
    assert!(object.inner_faces > 0 && object.faces.len() >= 4);
    assert_hull_faces(&object);
    // The pieces leave gaps between them, so the union's mass is the sum of the pieces'.
    let m = &object.mesh;
    let (mut v6, mut moment) = (0.0, Vec3::zeros());
    for t in &m.triangles {
        let (a, b, c) = (m.vertices[t[0]], m.vertices[t[1]], m.vertices[t[2]]);
        let w = a.dot(&b.cross(&c));
        v6 += w;
        moment += (a + b + c) * (w / 4.0);
    }
    assert!((object.mass.volume - v6 / 6.0).abs() <= 1e-9 * object.mass.volume);
    assert!((object.mass.center_of_mass - moment / v6).norm() <= 1e-9 * object.mass.bbox_diagonal);
    let options = PlanOptions {
        position: PositionMode::Exact,
        contacts: ContactRule::Paper,
        ..PlanOptions::default()
    };
    let report = plan_object(&object, options);
    assert!(!report.grasps.is_empty());
    for g in &report.grasps {
        assert!(g.force_closure && g.equilibrium_residual <= 1e-9);
        for c in &g.contacts {
            let f = &object.faces[c.face];
            let p = Vec3::from(c.point);
            assert!(
                f.contains(&p, 1e-9 * object.mass.bbox_diagonal),
                "contact off face {}",
                c.face
            );
        }
    }
}

#[test]
fn the_union_moves_and_scales_with_the_object() {
    let object = Object::load(&pybullet("random_807.obj")).unwrap();
    let r = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0);
    let s = 0.001;
    let moved = object.mesh.transformed(|v| r * v * s + Vec3::new(0.01, -0.02, 0.03));
    let other = Object::from_mesh("moved".into(), moved).unwrap();
    assert_eq!(
        (other.faces.len(), other.inner_faces),
        (object.faces.len(), object.inner_faces)
    );
    let want = r * object.mass.center_of_mass * s + Vec3::new(0.01, -0.02, 0.03);
    assert!((other.mass.volume - object.mass.volume * s.powi(3)).abs() <= 1e-9 * other.mass.volume);
    assert!((other.mass.center_of_mass - want).norm() <= 1e-9 * other.mass.bbox_diagonal);
}
