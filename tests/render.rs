//! The pictures of a hand-made plan of the cube [-1, 1]³: SVG geometry against the public camera,
//! PNG pixels against the SVG's colours, the GLB parsed back, determinism, view parsing, contact sheets.

use std::collections::BTreeSet;

use quadgrasp::geom::{from_array, Vec3};
use quadgrasp::render::{
    render_glb, render_png, render_svg, sheet_grid, Camera, RenderError, RenderOptions, View, CONE_LENGTH,
};
use quadgrasp::report::PlanReport;
use serde_json::json;

const TILT: f64 = 0.17;

/// Contacts on the faces x = +1, x = −1, y = +1, y = −1, each force its inward normal tilted by TILT.
fn contacts(shift: f64) -> serde_json::Value {
    let (c, s) = (TILT.cos(), TILT.sin());
    json!([
        {"face": 2, "point": [1.0, 0.0, 0.2 + shift], "normal": [-1.0, 0.0, 0.0], "force": [-c, 0.0, s]},
        {"face": 3, "point": [-1.0, 0.1, -0.2], "normal": [1.0, 0.0, 0.0], "force": [c, 0.0, -s]},
        {"face": 4, "point": [0.0, 1.0, 0.3], "normal": [0.0, -1.0, 0.0], "force": [0.0, -c, s]},
        {"face": 5, "point": [0.2, -1.0, -0.1 - shift], "normal": [0.0, 1.0, 0.0], "force": [0.0, c, -s]}
    ])
}

fn grasp(rank: usize, kind: &str, shift: f64, metrics: bool) -> serde_json::Value {
    let mut g = json!({
        "face_set_rank": rank, "type": kind, "faces": [2, 3, 4, 5], "contacts": contacts(shift),
        "magnitudes": [1.0, 1.0, 1.0, 1.0], "equilibrium_residual": 0.0, "force_closure": true
    });
    if metrics {
        g["metrics"] = json!({"epsilon_l1_m4": 0.0755, "epsilon_linf_m4": 0.2});
    }
    g
}

/// Faces with inward normals, vertices counter-clockwise seen from outside; three grasps on the
/// best set (rank 1) and one on the second.
fn cube() -> PlanReport {
    let v = json!({
        "schema": "quadgrasp.plan/1", "mesh": "cube <test>.obj", "mu": 0.36, "center_of_mass": [0, 0, 0],
        "torque_scale": 1.7320508, "backend": "cpu", "position_mode": "exact",
        "faces": [
            {"id": 0, "normal": [0, 0, 1], "vertices": [[-1, -1, -1], [-1, 1, -1], [1, 1, -1], [1, -1, -1]]},
            {"id": 1, "normal": [0, 0, -1], "vertices": [[-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]]},
            {"id": 2, "normal": [-1, 0, 0], "vertices": [[1, -1, -1], [1, 1, -1], [1, 1, 1], [1, -1, 1]]},
            {"id": 3, "normal": [1, 0, 0], "vertices": [[-1, -1, -1], [-1, -1, 1], [-1, 1, 1], [-1, 1, -1]]},
            {"id": 4, "normal": [0, -1, 0], "vertices": [[-1, 1, -1], [-1, 1, 1], [1, 1, 1], [1, 1, -1]]},
            {"id": 5, "normal": [0, 1, 0], "vertices": [[-1, -1, -1], [1, -1, -1], [1, -1, 1], [-1, -1, 1]]}
        ],
        "counts": {"faces": 6, "sets": 15, "orientation": 3, "position": 3},
        "timings_ms": {"load": 0.1, "faces": 0.1, "orientation": 0.0, "position": 0.1, "ranking": 0.0, "contacts": 0.1, "total": 0.4},
        "face_sets": [
            {"rank": 1, "faces": [2, 3, 4, 5], "quality": 0.9, "q1": 1.0, "q2": 1.0, "q3": 0.9,
             "types": ["concurrent", "flat-pencil", "regulus"],
             "force_directions": [[-0.98, 0, 0.17], [0.98, 0, -0.17], [0, -0.98, 0.17], [0, 0.98, -0.17]]},
            {"rank": 2, "faces": [0, 1, 2, 3], "quality": 0.5, "q1": 1.0, "q2": 1.0, "q3": 0.5,
             "types": ["concurrent"],
             "force_directions": [[0, 0.17, 0.98], [0, 0.17, -0.98], [-0.98, -0.17, 0], [0.98, -0.17, 0]]}
        ],
        "grasps": [
            grasp(1, "concurrent", 0.0, true),
            grasp(1, "flat-pencil", 0.1, true),
            grasp(1, "regulus", 0.2, false),
            grasp(2, "concurrent", 0.3, false)
        ]
    });
    serde_json::from_value(v).unwrap()
}

fn opts(view: View) -> RenderOptions {
    RenderOptions {
        view,
        width: 640,
        height: 480,
        ..RenderOptions::default()
    }
}

fn class<'a, 'i>(doc: &'a roxmltree::Document<'i>, tag: &str, class: &str) -> Vec<roxmltree::Node<'a, 'i>> {
    doc.descendants()
        .filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(class))
        .collect()
}

fn num(n: &roxmltree::Node, attr: &str) -> f64 {
    n.attribute(attr)
        .unwrap_or_else(|| panic!("no {attr}"))
        .parse()
        .unwrap()
}

fn close(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 - b.0).abs() <= 0.006 && (a.1 - b.1).abs() <= 0.006
}

fn cone_points(d: &str) -> Vec<(f64, f64)> {
    d.split_whitespace()
        .filter(|t| *t != "Z")
        .map(|t| {
            let (x, y) = t.trim_start_matches(['M', 'L']).split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

#[test]
fn svg_contacts_sit_at_the_projected_points() {
    let report = cube();
    for view in [View::Iso, View::Front, View::Top, View::AzEl(-120.0, -30.0)] {
        let svg = render_svg(&report, &opts(view)).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let cam = Camera::fit(&report, view, 640.0, 480.0).unwrap();
        let circles = class(&doc, "circle", "contact");
        assert_eq!(circles.len(), 4);
        for (finger, c) in report.grasps[0].contacts.iter().enumerate() {
            let circle = circles
                .iter()
                .find(|n| n.attribute("data-finger") == Some(&finger.to_string()))
                .unwrap();
            let want = cam.project(&from_array(c.point));
            assert!(
                close((num(circle, "cx"), num(circle, "cy")), want),
                "{view:?} finger {finger}"
            );
        }
    }
}

#[test]
fn camera_keeps_z_up_and_x_right() {
    let report = cube();
    let front = Camera::fit(&report, View::Front, 640.0, 480.0).unwrap();
    let p = |cam: &Camera, x, y, z| cam.project(&Vec3::new(x, y, z));
    assert!(p(&front, 1.0, 0.0, 0.0).0 > p(&front, -1.0, 0.0, 0.0).0);
    assert!(p(&front, 0.0, 0.0, 1.0).1 < p(&front, 0.0, 0.0, -1.0).1);
    assert_eq!(p(&front, 0.0, 1.0, 0.0), p(&front, 0.0, -1.0, 0.0));
    let top = Camera::fit(&report, View::Top, 640.0, 480.0).unwrap();
    assert!(p(&top, 0.0, 1.0, 0.0).1 < p(&top, 0.0, -1.0, 0.0).1);
    assert!(p(&top, 1.0, 0.0, 0.0).0 > p(&top, -1.0, 0.0, 0.0).0);
}

#[test]
fn only_front_faces_are_drawn() {
    let report = cube();
    for (view, want) in [(View::Iso, vec![1, 2, 5]), (View::Front, vec![5]), (View::Top, vec![1])] {
        let svg = render_svg(&report, &opts(view)).unwrap();
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let faces: BTreeSet<usize> = class(&doc, "polygon", "face")
            .iter()
            .map(|n| n.attribute("data-face").unwrap().parse().unwrap())
            .collect();
        assert_eq!(faces, want.into_iter().collect(), "{view:?}");
    }
}

#[test]
fn forces_are_clipped_to_the_box_and_pass_through_the_contacts() {
    let report = cube();
    let svg = render_svg(&report, &opts(View::Iso)).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let cam = Camera::fit(&report, View::Iso, 640.0, 480.0).unwrap();
    let lines = class(&doc, "line", "force");
    assert_eq!(lines.len(), 4);
    for (finger, c) in report.grasps[0].contacts.iter().enumerate() {
        let line = lines
            .iter()
            .find(|n| n.attribute("data-finger") == Some(&finger.to_string()))
            .unwrap();
        let (a, b) = ((num(line, "x1"), num(line, "y1")), (num(line, "x2"), num(line, "y2")));
        // Every contact is on the box and every force points inwards, so the clipped line starts at the
        // contact and leaves through the opposite side, here at t = 2 / cos(TILT).
        let p = from_array(c.point);
        let exit = p + 2.0 / TILT.cos() * from_array(c.force);
        assert!(close(a, cam.project(&p)), "finger {finger} enters at {a:?}");
        assert!(close(b, cam.project(&exit)), "finger {finger} exits at {b:?}");
        assert!(exit.abs().max() <= 1.0 + 1e-12);
    }
}

#[test]
fn cones_open_outwards_from_the_contacts() {
    let report = cube();
    let svg = render_svg(&report, &opts(View::Iso)).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let cam = Camera::fit(&report, View::Iso, 640.0, 480.0).unwrap();
    let cones = class(&doc, "path", "cone");
    assert_eq!(cones.len(), 4);
    let scale = {
        let (a, b) = (cam.project(&Vec3::zeros()), cam.project(&cam.right));
        (b.0 - a.0).hypot(b.1 - a.1)
    };
    let length = CONE_LENGTH * 2.0 * 3f64.sqrt();
    for (finger, c) in report.grasps[0].contacts.iter().enumerate() {
        let cone = cones
            .iter()
            .find(|n| n.attribute("data-finger") == Some(&finger.to_string()))
            .unwrap();
        let pts = cone_points(cone.attribute("d").unwrap());
        let apex = cam.project(&from_array(c.point));
        let reach = pts
            .iter()
            .map(|q| (q.0 - apex.0).hypot(q.1 - apex.1))
            .fold(0.0, f64::max);
        assert!(
            reach <= length * (1.0 + 0.36f64.powi(2)).sqrt() * scale + 0.01,
            "finger {finger}: {reach}"
        );
        assert!(reach >= 0.5 * length * scale, "finger {finger}: {reach}");
        let outward = cam.project(&(from_array(c.point) - from_array(c.normal)));
        let centroid = (
            pts.iter().map(|q| q.0).sum::<f64>() / pts.len() as f64,
            pts.iter().map(|q| q.1).sum::<f64>() / pts.len() as f64,
        );
        let dot = (centroid.0 - apex.0) * (outward.0 - apex.0) + (centroid.1 - apex.1) * (outward.1 - apex.1);
        assert!(dot > 0.0, "finger {finger}'s cone points into the object");
    }
}

#[test]
fn legend_names_the_grasp_and_its_numbers() {
    let report = cube();
    let svg = render_svg(&report, &opts(View::Iso)).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let legend = class(&doc, "g", "legend");
    assert_eq!(legend.len(), 1);
    let text: String = legend[0]
        .descendants()
        .filter_map(|n| n.text())
        .collect::<Vec<_>>()
        .join("\n");
    for want in [
        "concurrent",
        "faces 2 3 4 5",
        "Q = 0.9000",
        "ε L1 = 0.0755",
        "μ = 0.360",
    ] {
        assert!(text.contains(want), "legend lacks {want:?}: {text}");
    }
    assert_eq!(class(&doc, "circle", "swatch").len(), 4);
    assert!(doc
        .descendants()
        .any(|n| n.has_tag_name("title") && n.text() == Some("quadgrasp: cube <test>.obj")));
    // Grasp 3 has no metrics: no ε, and Q still comes from its own set.
    let svg = render_svg(
        &report,
        &RenderOptions {
            grasp: 3,
            ..opts(View::Iso)
        },
    )
    .unwrap();
    assert!(svg.contains("Q = 0.5000 (set rank 2)") && !svg.contains("ε"));
}

#[test]
fn face_ids_are_optional() {
    let report = cube();
    let plain = render_svg(&report, &opts(View::Iso)).unwrap();
    assert!(!plain.contains("face-id"));
    let svg = render_svg(
        &report,
        &RenderOptions {
            face_ids: true,
            ..opts(View::Iso)
        },
    )
    .unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let ids: BTreeSet<&str> = class(&doc, "text", "face-id")
        .iter()
        .map(|n| n.text().unwrap())
        .collect();
    assert_eq!(ids, ["1", "2", "5"].into_iter().collect());
}

#[test]
fn png_has_the_size_and_the_svg_colours() {
    let report = cube();
    let o = opts(View::Iso);
    let png = render_png(&report, &o).unwrap();
    let pixmap = tiny_skia::Pixmap::decode_png(&png).unwrap();
    assert_eq!((pixmap.width(), pixmap.height()), (640, 480));
    let colours: BTreeSet<[u8; 4]> = pixmap
        .pixels()
        .iter()
        .map(|p| [p.red(), p.green(), p.blue(), p.alpha()])
        .collect();
    assert!(colours.len() > 20, "only {} colours", colours.len());
    let svg = render_svg(&report, &o).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let fills = |tag, cls| -> Vec<((f64, f64), [u8; 3])> {
        class(&doc, tag, cls)
            .iter()
            .map(|n| {
                let hex = u32::from_str_radix(&n.attribute("fill").unwrap()[1..], 16).unwrap();
                (
                    (num(n, "cx"), num(n, "cy")),
                    [(hex >> 16) as u8, (hex >> 8) as u8, hex as u8],
                )
            })
            .collect()
    };
    // Contacts in front of the object are drawn over it in their own colour.
    let visible: Vec<_> = class(&doc, "circle", "contact")
        .into_iter()
        .filter(|n| n.attribute("data-hidden").is_none())
        .collect();
    assert_eq!(visible.len(), 2);
    for (at, rgb) in fills("circle", "contact")
        .into_iter()
        .filter(|(at, _)| visible.iter().any(|n| (num(n, "cx"), num(n, "cy")) == *at))
    {
        let px = pixmap.pixel(at.0 as u32, at.1 as u32).unwrap();
        assert_eq!([px.red(), px.green(), px.blue()], rgb, "contact at {at:?}");
    }
    // A face's own colour, over the white background, shows near the top face's far corner.
    let cam = Camera::fit(&report, View::Iso, 640.0, 480.0).unwrap();
    let corner = cam.project(&Vec3::new(-0.8, 0.8, 1.0));
    let top = class(&doc, "polygon", "face")
        .into_iter()
        .find(|n| n.attribute("data-face") == Some("1"))
        .unwrap();
    let hex = u32::from_str_radix(&top.attribute("fill").unwrap()[1..], 16).unwrap();
    let opacity: f64 = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("object"))
        .map(|n| num(&n, "fill-opacity"))
        .unwrap();
    let px = pixmap.pixel(corner.0 as u32, corner.1 as u32).unwrap();
    for (got, want) in
        [px.red(), px.green(), px.blue()]
            .into_iter()
            .zip([(hex >> 16) as u8, (hex >> 8) as u8, hex as u8])
    {
        let want = opacity * want as f64 + (1.0 - opacity) * 255.0;
        assert!((got as f64 - want).abs() <= 2.0, "{got} vs {want}");
    }
}

#[test]
fn contacts_on_faces_turned_away_are_drawn_behind_the_object() {
    let report = cube();
    let svg = render_svg(&report, &opts(View::Iso)).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let behind = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("behind"))
        .unwrap();
    let object = doc
        .descendants()
        .find(|n| n.attribute("class") == Some("object"))
        .unwrap();
    assert!(
        behind.range().end <= object.range().start,
        "the hidden layer comes first"
    );
    // Iso looks from (+1, −1, +1): the contacts on x = −1 (finger 1) and y = +1 (finger 2) are behind.
    for (tag, cls) in [("circle", "contact"), ("path", "cone"), ("polygon", "force-head")] {
        let hidden: BTreeSet<&str> = behind
            .descendants()
            .filter(|n| n.has_tag_name(tag) && n.attribute("class") == Some(cls))
            .map(|n| n.attribute("data-finger").unwrap())
            .collect();
        assert_eq!(hidden, ["1", "2"].into_iter().collect(), "{cls}");
    }
    // From the opposite side it is the other way round.
    let svg = render_svg(&report, &opts(View::AzEl(225.0, -35.0))).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let hidden: BTreeSet<&str> = class(&doc, "circle", "contact")
        .iter()
        .filter(|n| n.attribute("data-hidden") == Some("true"))
        .map(|n| n.attribute("data-finger").unwrap())
        .collect();
    assert_eq!(hidden, ["0", "3"].into_iter().collect());
}

#[test]
fn glb_parses_back_with_every_part() {
    let report = cube();
    let bytes = render_glb(&report, 0).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    assert_eq!(bytes.len() % 4, 0);
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
        bytes.len()
    );
    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = gltf.blob.as_deref().unwrap();
    let names: Vec<&str> = gltf.meshes().map(|m| m.name().unwrap()).collect();
    assert_eq!(names.len(), 1 + 4 * 3, "{names:?}");
    for want in ["object", "contact 0", "force 3", "friction cone 2"] {
        assert!(names.contains(&want), "{names:?}");
    }
    assert!(gltf.meshes().all(|m| m.primitives().count() == 1));
    let blended = gltf
        .materials()
        .filter(|m| m.alpha_mode() == gltf::material::AlphaMode::Blend)
        .count();
    assert_eq!(blended, 4);
    for mesh in gltf.meshes() {
        let prim = mesh.primitives().next().unwrap();
        let bounds = prim.bounding_box();
        assert!((0..3).all(|i| bounds.min[i] <= bounds.max[i]), "{:?}", mesh.name());
        let reader = prim.reader(|_| Some(blob));
        let positions: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let normals: Vec<[f32; 3]> = reader.read_normals().unwrap().collect();
        let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(positions.len(), normals.len());
        assert!(!indices.is_empty() && indices.len().is_multiple_of(3));
        assert!(indices.iter().all(|&i| (i as usize) < positions.len()));
        if mesh.name() == Some("object") {
            assert_eq!((bounds.min, bounds.max), ([-1.0; 3], [1.0; 3]));
            assert_eq!(indices.len(), 6 * 2 * 3);
            // Counter-clockwise from outside and the normals outward: both agree with the centre's side.
            for t in indices.chunks(3) {
                let v = |k: usize| Vec3::new(positions[k][0] as f64, positions[k][1] as f64, positions[k][2] as f64);
                let (a, b, c) = (v(t[0] as usize), v(t[1] as usize), v(t[2] as usize));
                let winding = (b - a).cross(&(c - a));
                let n = normals[t[0] as usize];
                let n = Vec3::new(n[0] as f64, n[1] as f64, n[2] as f64);
                assert!(winding.dot(&a) > 0.0 && n.dot(&a) > 0.0);
            }
        }
    }
    let scene = gltf.default_scene().unwrap();
    let root = scene.nodes().next().unwrap();
    assert_eq!(root.children().count(), 13);
}

#[test]
fn outputs_are_deterministic() {
    let report = cube();
    let o = RenderOptions {
        face_ids: true,
        ..opts(View::AzEl(30.0, 20.0))
    };
    assert_eq!(
        render_svg(&report, &o).unwrap(),
        render_svg(&report.clone(), &o).unwrap()
    );
    assert_eq!(
        render_png(&report, &o).unwrap(),
        render_png(&report.clone(), &o).unwrap()
    );
    assert_eq!(render_glb(&report, 1).unwrap(), render_glb(&report.clone(), 1).unwrap());
    // Different grasps give different pictures, so the equalities above are not vacuous.
    assert_ne!(
        render_svg(&report, &o).unwrap(),
        render_svg(&report, &RenderOptions { grasp: 1, ..o.clone() }).unwrap()
    );
    assert_ne!(render_glb(&report, 0).unwrap(), render_glb(&report, 1).unwrap());
}

#[test]
fn views_parse_and_junk_is_refused() {
    assert_eq!("iso".parse::<View>().unwrap(), View::Iso);
    assert_eq!(" Front ".parse::<View>().unwrap(), View::Front);
    assert_eq!("top".parse::<View>().unwrap(), View::Top);
    assert_eq!("30,20".parse::<View>().unwrap(), View::AzEl(30.0, 20.0));
    assert_eq!("-45.5, -90".parse::<View>().unwrap(), View::AzEl(-45.5, -90.0));
    for junk in ["junk", "", "30", "30,", "a,b", "30,20,10", "30,91", "nan,0", "inf,0"] {
        let err = junk.parse::<View>().unwrap_err().to_string();
        assert!(err.contains("iso, front, top or AZ,EL"), "{junk:?}: {err}");
    }
    for v in [View::Iso, View::Front, View::Top, View::AzEl(-12.5, 40.0)] {
        assert_eq!(v.to_string().parse::<View>().unwrap(), v);
    }
}

#[test]
fn contact_sheet_has_one_panel_per_grasp_of_the_best_set() {
    let report = cube();
    let o = RenderOptions {
        all: true,
        width: 900,
        height: 700,
        ..opts(View::Iso)
    };
    let svg = render_svg(&report, &o).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let panels = class(&doc, "g", "panel");
    assert_eq!(panels.len(), 3, "the rank-2 grasp is not on the best set");
    let (cols, rows) = sheet_grid(3);
    let (pw, ph) = (900.0 / cols as f64, 700.0 / rows as f64);
    let cam = Camera::fit(&report, View::Iso, pw, ph).unwrap();
    let mut offsets = BTreeSet::new();
    for (k, (panel, kind)) in panels.iter().zip(["concurrent", "flat-pencil", "regulus"]).enumerate() {
        assert_eq!(panel.attribute("data-grasp"), Some(k.to_string().as_str()));
        let t = panel.attribute("transform").unwrap();
        let (x, y) = t
            .trim_start_matches("translate(")
            .trim_end_matches(')')
            .split_once(',')
            .unwrap();
        let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
        assert!(
            close((x, y), ((k % cols) as f64 * pw, (k / cols) as f64 * ph)),
            "panel {k} at {t}"
        );
        offsets.insert(t.to_string());
        let circles: Vec<_> = panel
            .descendants()
            .filter(|n| n.attribute("class") == Some("contact"))
            .collect();
        assert_eq!(circles.len(), 4);
        for (finger, contact) in report.grasps[k].contacts.iter().enumerate() {
            let c = circles
                .iter()
                .find(|n| n.attribute("data-finger") == Some(&finger.to_string()))
                .unwrap();
            assert!(close(
                (num(c, "cx"), num(c, "cy")),
                cam.project(&from_array(contact.point))
            ));
        }
        let text: String = panel.descendants().filter_map(|n| n.text()).collect();
        assert!(
            text.contains(&format!("grasp {} of 4: {kind} (paper contacts),", k + 1)),
            "{text}"
        );
    }
    assert_eq!(offsets.len(), 3);
    let pixmap = tiny_skia::Pixmap::decode_png(&render_png(&report, &o).unwrap()).unwrap();
    assert_eq!((pixmap.width(), pixmap.height()), (900, 700));
}

#[test]
fn bad_requests_are_errors_and_an_empty_plan_still_draws() {
    let report = cube();
    let err = render_svg(
        &report,
        &RenderOptions {
            grasp: 9,
            ..opts(View::Iso)
        },
    )
    .unwrap_err();
    assert_eq!(err, RenderError::NoSuchGrasp { index: 9, count: 4 });
    assert!(matches!(render_glb(&report, 4), Err(RenderError::NoSuchGrasp { .. })));
    assert!(matches!(
        render_png(
            &report,
            &RenderOptions {
                width: 10,
                height: 10,
                ..opts(View::Iso)
            }
        ),
        Err(RenderError::TooSmall { .. })
    ));
    let mut faceless = report.clone();
    faceless.faces.clear();
    assert_eq!(
        render_svg(&faceless, &opts(View::Iso)).unwrap_err(),
        RenderError::NoFaces
    );

    let mut empty = report.clone();
    empty.grasps.clear();
    let svg = render_svg(&empty, &opts(View::Iso)).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(class(&doc, "polygon", "face").len(), 3);
    assert!(class(&doc, "circle", "contact").is_empty() && svg.contains("no force-closure grasp"));
    let sheet = render_svg(
        &empty,
        &RenderOptions {
            all: true,
            ..opts(View::Iso)
        },
    )
    .unwrap();
    assert_eq!(sheet, svg);
    let gltf = gltf::Gltf::from_slice(&render_glb(&empty, 0).unwrap()).unwrap();
    assert_eq!(gltf.meshes().count(), 1);
    assert!(render_glb(&empty, 1).is_err());
}
