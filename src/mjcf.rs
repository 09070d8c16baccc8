//! A MuJoCo scene (MJCF) of one planned grasp (`quadgrasp mjcf`), for checking it in a simulator.
//!
//! The object is a free body named `object` with the plan's centre of mass, a given mass and the
//! inertia of the mesh's solid (uniform density). Its collision geometry: each convex shell of the mesh
//! (a convex object, or each convex piece of a union) as a mesh geom, which MuJoCo collides as its
//! convex hull, i.e. exactly; where a shell is not convex, a thin convex slab under each planar face
//! instead (the face extruded inwards by [`SLAB_DEPTH`] of the diagonal), so that a fingertip on any
//! face, in a concavity too, touches that face. Each finger is a sphere on a slide joint along its
//! contact's inward normal, touching the surface at the contact, pushed by a constant-force actuator
//! with the planned normal force (`magnitudes[i] × force[i] · normal[i]`, scaled so that the normal
//! forces sum to the squeeze). Friction is the plan's μ on every geom, elliptic cones, point contacts
//! (condim 3, as the planner models them); the fingers do not collide with each other and are not
//! pulled by gravity (`gravcomp`), so a load is carried by the contacts alone, as a force-controlled
//! hand holding the planned normal forces would carry it (the fixed-squeeze capacity of `metrics`).

use crate::geom::{from_array, Vec3};
use crate::plan::Object;
use crate::report::PlanReport;
use std::fmt::Write;

/// Depth of the slab under each face of a non-convex shell, as a fraction of the bounding-box diagonal.
pub const SLAB_DEPTH: f64 = 0.02;

/// Fingertip radius where the plan has point fingers, as a fraction of the bounding-box diagonal.
pub const POINT_FINGER_RADIUS: f64 = 0.005;

/// What the scene is built with besides the plan.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Mass of the object (kg).
    pub mass: f64,
    /// Σ of the fingers' normal forces (N); `None`: [`SceneOptions::safety`] times the weight divided
    /// by the grasp's `capacity_force` (20 times the weight where it has none), so that the grasp holds
    /// its weight in every direction with that margin.
    pub squeeze: Option<f64>,
    /// The margin of the default squeeze (≥ 1).
    pub safety: f64,
    /// Gravity (m/s²).
    pub gravity: [f64; 3],
    /// Fingertip radius (object units); `None`: the plan's finger radius, or
    /// [`POINT_FINGER_RADIUS`] of the diagonal for point fingers.
    pub finger_radius: Option<f64>,
    /// Simulation time step (s).
    pub timestep: f64,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            mass: 1.0,
            squeeze: None,
            safety: 2.0,
            gravity: [0.0, 0.0, -9.81],
            finger_radius: None,
            timestep: 0.001,
        }
    }
}

/// Why no scene could be written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MjcfError {
    /// The plan has no grasp of that index.
    #[error("the plan has {count} grasps; there is no grasp {index}")]
    NoSuchGrasp {
        /// The index asked for.
        index: usize,
        /// How many the plan has.
        count: usize,
    },
    /// A grasp with no contact, or a number that is not finite or out of range.
    #[error("{0}")]
    Bad(String),
}

/// The MJCF text of the scene of grasp `index` of `plan` on `object`; the scene's finger `k` is the
/// grasp's contact `k` (bodies `finger0`.., joints `slide0`.., actuators `push0`..).
pub fn scene(object: &Object, plan: &PlanReport, index: usize, options: &SceneOptions) -> Result<String, MjcfError> {
    let g = plan.grasps.get(index).ok_or(MjcfError::NoSuchGrasp {
        index,
        count: plan.grasps.len(),
    })?;
    if g.contacts.is_empty() || g.contacts.len() > 4 {
        return Err(MjcfError::Bad(format!(
            "grasp {index} has {} contacts",
            g.contacts.len()
        )));
    }
    let positive = |what: &str, x: f64| {
        if x > 0.0 && x.is_finite() {
            Ok(x)
        } else {
            Err(MjcfError::Bad(format!("{what} must be a finite number > 0, got {x}")))
        }
    };
    let mass = positive("--mass", options.mass)?;
    positive("the time step", options.timestep)?;
    if !(options.safety >= 1.0 && options.safety.is_finite()) {
        return Err(MjcfError::Bad(format!("--safety must be >= 1, got {}", options.safety)));
    }
    let diag = object.mass.bbox_diagonal;
    let radius = match options.finger_radius {
        Some(r) => positive("--finger-radius", r)?,
        None if plan.finger_radius > 0.0 => plan.finger_radius,
        None => POINT_FINGER_RADIUS * diag,
    };
    let weight = mass * from_array(options.gravity).norm();
    let squeeze = match options.squeeze {
        Some(s) => positive("--squeeze", s)?,
        None => {
            let capacity = g.metrics.as_ref().and_then(|m| m.capacity_force).filter(|c| *c > 0.0);
            let s = capacity.map_or(20.0 * weight, |c| options.safety * weight / c);
            if s > 0.0 {
                s
            } else {
                1.0
            }
        }
    };
    // planned normal forces, scaled to the squeeze
    let normal_of = |k: usize| from_array(g.contacts[k].normal).normalize();
    let pushes: Vec<f64> = (0..g.contacts.len())
        .map(|k| g.magnitudes[k] * from_array(g.contacts[k].force).dot(&normal_of(k)))
        .collect();
    let total: f64 = pushes.iter().sum();
    if !(total > 0.0 && pushes.iter().all(|p| p.is_finite() && *p >= 0.0)) {
        return Err(MjcfError::Bad(format!(
            "grasp {index}: its normal forces {pushes:?} do not push"
        )));
    }
    let pushes: Vec<f64> = pushes.iter().map(|p| p * squeeze / total).collect();

    let com = from_array(plan.center_of_mass);
    let inertia = inertia_about(object, &com, mass);
    let mu = plan.mu;
    let mut x = String::new();
    let _ = writeln!(
        x,
        "<mujoco model=\"{}\">",
        escape(&format!("quadgrasp {} grasp {index}", plan.mesh))
    );
    let _ = writeln!(
        x,
        "  <!-- written by quadgrasp mjcf: squeeze {} N over {} fingers, mu {mu} -->",
        num(squeeze),
        pushes.len()
    );
    let _ = writeln!(x, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(
        x,
        "  <option timestep=\"{}\" gravity=\"{}\" cone=\"elliptic\" impratio=\"10\" noslip_iterations=\"10\"/>",
        num(options.timestep),
        vec3(&from_array(options.gravity))
    );
    let _ = writeln!(x, "  <default>");
    let _ = writeln!(
        x,
        "    <geom condim=\"3\" friction=\"{} 0 0\" solref=\"0.004 1\" solimp=\"0.95 0.99 0.001\"/>",
        num(mu)
    );
    let _ = writeln!(x, "  </default>");
    let pieces = collision_pieces(object);
    let _ = writeln!(x, "  <asset>");
    for (i, p) in pieces.iter().enumerate() {
        let verts: Vec<String> = p.iter().map(vec3).collect();
        let _ = writeln!(x, "    <mesh name=\"piece{i}\" vertex=\"{}\"/>", verts.join("  "));
    }
    let _ = writeln!(x, "  </asset>");
    let _ = writeln!(x, "  <worldbody>");
    let _ = writeln!(x, "    <body name=\"object\">");
    let _ = writeln!(x, "      <freejoint name=\"object\"/>");
    let _ = writeln!(
        x,
        "      <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
        vec3(&com),
        num(mass),
        inertia.iter().map(|v| num(*v)).collect::<Vec<_>>().join(" ")
    );
    for i in 0..pieces.len() {
        let _ = writeln!(
            x,
            "      <geom name=\"piece{i}\" type=\"mesh\" mesh=\"piece{i}\" contype=\"1\" conaffinity=\"1\" group=\"0\" rgba=\"0.7 0.7 0.75 1\"/>"
        );
    }
    let _ = writeln!(x, "    </body>");
    // fingers: light, gravity-compensated, each on its slide joint along the inward normal
    let finger_mass = 0.1 * mass;
    for (k, c) in g.contacts.iter().enumerate() {
        let n = normal_of(k);
        let center = from_array(c.point) - n * radius;
        let _ = writeln!(
            x,
            "    <body name=\"finger{k}\" pos=\"{}\" gravcomp=\"1\">",
            vec3(&center)
        );
        let _ = writeln!(
            x,
            "      <joint name=\"slide{k}\" type=\"slide\" axis=\"{}\" damping=\"{}\"/>",
            vec3(&n),
            num(0.0)
        );
        let _ = writeln!(
            x,
            "      <geom name=\"tip{k}\" type=\"sphere\" size=\"{}\" mass=\"{}\" contype=\"2\" conaffinity=\"1\" rgba=\"0.9 0.3 0.2 1\"/>",
            num(radius),
            num(finger_mass)
        );
        let _ = writeln!(x, "    </body>");
    }
    let _ = writeln!(x, "  </worldbody>");
    let _ = writeln!(x, "  <actuator>");
    for (k, push) in pushes.iter().enumerate() {
        // force = gain·ctrl + bias = the planned normal force whatever the control
        let _ = writeln!(
            x,
            "    <general name=\"push{k}\" joint=\"slide{k}\" gainprm=\"0\" biastype=\"affine\" biasprm=\"{} 0 0\"/>",
            num(*push)
        );
    }
    let _ = writeln!(x, "  </actuator>");
    let _ = writeln!(x, "</mujoco>");
    Ok(x)
}

/// The convex pieces the object collides as: each shell's vertices where the shell is convex, and
/// where one is not, a slab under each face of the object.
pub fn collision_pieces(object: &Object) -> Vec<Vec<Vec3>> {
    let mesh = &object.mesh;
    let diag = object.mass.bbox_diagonal;
    let tol = 1e-9 * diag.max(1e-300);
    let shells = mesh.shells();
    let mut pieces = Vec::new();
    let mut concave = false;
    for tris in &shells {
        let mut ids: Vec<usize> = tris.iter().flat_map(|t| mesh.triangles[*t]).collect();
        ids.sort_unstable();
        ids.dedup();
        let convex = tris.iter().all(|&t| {
            let [a, b, c] = mesh.triangles[t].map(|i| mesh.vertices[i]);
            let n = (b - a).cross(&(c - a));
            let len = n.norm();
            // outward normal: every vertex on the inner side
            len == 0.0 || ids.iter().all(|&i| n.dot(&(mesh.vertices[i] - a)) / len <= tol * 1e3)
        });
        if convex {
            pieces.push(ids.iter().map(|&i| mesh.vertices[i]).collect());
        } else {
            concave = true;
        }
    }
    if concave {
        let depth = SLAB_DEPTH * diag;
        for f in &object.faces {
            let mut p: Vec<Vec3> = f.vertices.clone();
            p.extend(f.vertices.iter().map(|v| v + f.normal * depth));
            pieces.push(p);
        }
    }
    pieces
}

/// The inertia tensor (ixx iyy izz ixy ixz iyz) about `com` of the mesh's solid with mass `mass`
/// (uniform density; overlapping pieces counted once each).
pub fn inertia_about(object: &Object, com: &Vec3, mass: f64) -> [f64; 6] {
    // second moments ∫ x_i x_j dV of the signed tetrahedra (com, a, b, c)
    let mesh = &object.mesh;
    let mut volume = 0.0;
    let mut m = nalgebra::Matrix3::<f64>::zeros();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.vertices[i] - com);
        let v = a.dot(&b.cross(&c)) / 6.0;
        volume += v;
        // ∫ x xᵀ over a tetrahedron with a vertex at the origin: V/20 (Σ p pᵀ + s sᵀ), s = a + b + c
        let s = a + b + c;
        m += (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose()) * (v / 20.0);
    }
    if volume.abs() < f64::MIN_POSITIVE {
        return [0.0; 6];
    }
    let m = m * (mass / volume);
    let tr = m.trace();
    // I = tr(M)·1 − M
    [
        tr - m[(0, 0)],
        tr - m[(1, 1)],
        tr - m[(2, 2)],
        -m[(0, 1)],
        -m[(0, 2)],
        -m[(1, 2)],
    ]
}

fn num(x: f64) -> String {
    let s = format!("{x:.9e}");
    // MuJoCo reads plain and exponent notation; keep it short where exact
    if x == x.trunc() && x.abs() < 1e15 {
        format!("{x:.0}")
    } else {
        s
    }
}

fn vec3(v: &Vec3) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::{ManyGrasps, PlanOptions, Planner};
    use crate::screen::cpu::CpuScreen;

    fn plan_of(name: &str, grasps: usize) -> (Object, PlanReport) {
        let object = Object::load(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("examples/meshes")
                .join(name),
        )
        .unwrap();
        let options = PlanOptions {
            grasps: Some(ManyGrasps::new(grasps)),
            ..PlanOptions::default()
        };
        let report = Planner::new(&object, options)
            .unwrap()
            .plan(&mut CpuScreen::default())
            .unwrap();
        (object, report)
    }

    fn floats(s: &str) -> Vec<f64> {
        s.split_whitespace().map(|t| t.parse().unwrap()).collect()
    }

    #[test]
    fn the_scene_parses_and_holds_the_plan() {
        let (object, plan) = plan_of("cube.obj", 3);
        let xml = scene(&object, &plan, 1, &SceneOptions::default()).unwrap();
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let body = doc
            .descendants()
            .find(|n| n.attribute("name") == Some("object"))
            .unwrap();
        assert_eq!(body.tag_name().name(), "body");
        assert!(body.children().any(|n| n.tag_name().name() == "freejoint"));
        let inertial = body.children().find(|n| n.tag_name().name() == "inertial").unwrap();
        assert_eq!(floats(inertial.attribute("pos").unwrap()), plan.center_of_mass.to_vec());
        assert_eq!(floats(inertial.attribute("mass").unwrap()), vec![1.0]);
        // a cube of side 2 and mass 1: I = m (a² + a²) / 12 = 2/3 about each axis
        let i = floats(inertial.attribute("fullinertia").unwrap());
        for (k, want) in [2.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 0.0, 0.0, 0.0].iter().enumerate() {
            assert!((i[k] - want).abs() < 1e-9, "{i:?}");
        }
        // the cube is convex: one piece, its eight corners
        let meshes: Vec<_> = doc.descendants().filter(|n| n.tag_name().name() == "mesh").collect();
        assert_eq!(meshes.len(), 1);
        assert_eq!(floats(meshes[0].attribute("vertex").unwrap()).len(), 24);
        let option = doc.descendants().find(|n| n.tag_name().name() == "option").unwrap();
        assert_eq!(option.attribute("cone"), Some("elliptic"));
        let g = &plan.grasps[1];
        let d = doc.descendants().find(|n| n.tag_name().name() == "default").unwrap();
        let friction = d
            .descendants()
            .find(|n| n.tag_name().name() == "geom")
            .unwrap()
            .attribute("friction")
            .unwrap();
        assert_eq!(floats(friction)[0], plan.mu);
        // four fingers touching the surface at the contacts, pushing along the inward normals
        let mut pushes = 0.0;
        for (k, c) in g.contacts.iter().enumerate() {
            let finger = doc
                .descendants()
                .find(|n| n.attribute("name") == Some(&format!("finger{k}")))
                .unwrap();
            let pos = floats(finger.attribute("pos").unwrap());
            let joint = finger.children().find(|n| n.tag_name().name() == "joint").unwrap();
            assert_eq!(joint.attribute("type"), Some("slide"));
            let axis = floats(joint.attribute("axis").unwrap());
            let tip = finger.children().find(|n| n.tag_name().name() == "geom").unwrap();
            let r = floats(tip.attribute("size").unwrap())[0];
            for d in 0..3 {
                assert!((axis[d] - c.normal[d]).abs() < 1e-9);
                assert!((pos[d] + r * c.normal[d] - c.point[d]).abs() < 1e-9);
            }
            let push = doc
                .descendants()
                .find(|n| n.attribute("name") == Some(&format!("push{k}")))
                .unwrap();
            assert_eq!(push.attribute("joint"), Some(format!("slide{k}").as_str()));
            let bias = floats(push.attribute("biasprm").unwrap());
            let planned = g.magnitudes[k] * from_array(c.force).dot(&from_array(c.normal));
            pushes += bias[0];
            assert!(bias[0] > 0.0 && planned > 0.0);
        }
        // the default squeeze: twice the weight over the grasp's capacity
        let capacity = g.metrics.unwrap().capacity_force.unwrap();
        assert!((pushes - 2.0 * 9.81 / capacity).abs() < 1e-6 * pushes, "{pushes}");
        assert!(matches!(
            scene(&object, &plan, 3, &SceneOptions::default()),
            Err(MjcfError::NoSuchGrasp { .. })
        ));
    }

    #[test]
    fn a_non_convex_object_collides_as_slabs_under_its_faces() {
        let (object, plan) = plan_of("l_bracket.obj", 1);
        let pieces = collision_pieces(&object);
        assert_eq!(pieces.len(), object.faces.len());
        let xml = scene(
            &object,
            &plan,
            0,
            &SceneOptions {
                squeeze: Some(50.0),
                ..SceneOptions::default()
            },
        )
        .unwrap();
        let doc = roxmltree::Document::parse(&xml).unwrap();
        let total: f64 = doc
            .descendants()
            .filter(|n| n.tag_name().name() == "general")
            .map(|n| floats(n.attribute("biasprm").unwrap())[0])
            .sum();
        assert!((total - 50.0).abs() < 1e-6, "{total}");
    }

    #[test]
    fn the_inertia_of_a_box_off_its_centre_follows_the_parallel_axis_theorem() {
        let (object, _) = plan_of("cube.obj", 1);
        let i = inertia_about(&object, &Vec3::new(1.0, 0.0, 0.0), 1.0);
        // I_yy = I_zz = 2/3 + 1, I_xx = 2/3
        assert!((i[0] - 2.0 / 3.0).abs() < 1e-9 && (i[1] - 5.0 / 3.0).abs() < 1e-9 && (i[2] - 5.0 / 3.0).abs() < 1e-9);
    }
}
