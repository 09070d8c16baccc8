//! Scoring a user-supplied grasp (`quadgrasp evaluate`): four contact points, optionally with normals
//! and force directions, or a grasp of a saved plan. Faces are found from the points; a point off the
//! surface, on an edge (where the normal is ill-defined) or with a normal that disagrees with its face
//! is an error naming the contact.

use crate::geom::{from_array, to_array, Vec3};
use crate::metrics::{grasp_metrics, ContactPoint, GraspMetrics};
use crate::plan::{Object, Planner, SearchMode};
use crate::position::PositionMode;
use crate::screen::cpu::CpuScreen;
use crate::verify::verify_grasp;
use serde::Deserialize;
use serde_json::{json, Value};

/// One contact as the input gives it.
#[derive(Deserialize, Clone, Debug)]
pub struct ContactInput {
    pub point: [f64; 3],
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
    #[serde(default)]
    pub force: Option<[f64; 3]>,
}

/// The contacts of `text`: a `{"contacts": [...]}` object, or a plan whose grasp `grasp` (default the
/// first) is taken.
pub fn parse_contacts(text: &str, grasp: Option<usize>) -> Result<Vec<ContactInput>, String> {
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let contacts = match v.get("grasps").and_then(Value::as_array) {
        Some(grasps) => {
            let k = grasp.unwrap_or(0);
            let g = grasps
                .get(k)
                .ok_or_else(|| format!("the plan has {} grasps; --grasp {k} does not exist", grasps.len()))?;
            g.get("contacts").cloned()
        }
        None if grasp.is_some() => {
            return Err("--grasp applies to a plan JSON; this file has no \"grasps\"".to_string())
        }
        None => v.get("contacts").cloned(),
    }
    .ok_or("no \"contacts\" list (expected {\"contacts\": [{\"point\": [x,y,z]}, ...]} or a plan)")?;
    let list: Vec<ContactInput> = serde_json::from_value(contacts).map_err(|e| format!("bad contacts: {e}"))?;
    if list.len() != 4 {
        return Err(format!("a four-finger grasp needs 4 contacts, got {}", list.len()));
    }
    for (k, c) in list.iter().enumerate() {
        let finite = |a: &[f64; 3]| a.iter().all(|x| x.is_finite());
        if !finite(&c.point) || !c.normal.as_ref().is_none_or(finite) || !c.force.as_ref().is_none_or(finite) {
            return Err(format!("contact {k}: coordinates must be finite numbers"));
        }
    }
    Ok(list)
}

/// The settings a plan JSON records, each `None` when absent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanSettings {
    pub mu: Option<f64>,
    pub center_of_mass: Option<Vec3>,
    pub position: Option<PositionMode>,
}

/// Reads `mu`, `center_of_mass` and `position_mode` of a plan (or contacts file); a field that is present
/// but malformed is an error, never silently replaced by the default.
pub fn plan_settings(v: &Value) -> Result<PlanSettings, String> {
    let mu = match v.get("mu") {
        None | Some(Value::Null) => None,
        Some(m) => Some(m.as_f64().ok_or_else(|| format!("\"mu\" must be a number, got {m}"))?),
    };
    let center_of_mass = match v.get("center_of_mass") {
        None | Some(Value::Null) => None,
        Some(c) => {
            let xyz: Option<Vec<f64>> = c.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect());
            match xyz.as_deref() {
                Some(&[x, y, z]) if c.as_array().is_some_and(|a| a.len() == 3) => Some(Vec3::new(x, y, z)),
                _ => return Err(format!("\"center_of_mass\" must be [x, y, z] numbers, got {c}")),
            }
        }
    };
    let position = match v.get("position_mode") {
        None | Some(Value::Null) => None,
        Some(p) => Some(
            p.as_str()
                .and_then(|s| s.parse::<PositionMode>().ok())
                .ok_or_else(|| format!("\"position_mode\" must be \"exact\" or \"paper\", got {p}"))?,
        ),
    };
    Ok(PlanSettings {
        mu,
        center_of_mass,
        position,
    })
}

/// Distances relative to the bounding-box diagonal within which a point counts as on a face: a face's
/// plane and its real triangles differ by up to twice the face distance tolerance (1e-6, METHOD.md §3).
const ON_FACE: f64 = 3e-6;
/// Largest angle (radians) between a given normal and its face's.
const NORMAL_ANGLE: f64 = 1e-4;

/// The face contact `k` lies on.
pub fn locate(object: &Object, k: usize, c: &ContactInput) -> Result<usize, String> {
    let p = from_array(c.point);
    let tol = ON_FACE * object.mass.bbox_diagonal;
    let on: Vec<usize> = object
        .faces
        .iter()
        .filter(|f| f.contains(&p, tol))
        .map(|f| f.id)
        .collect();
    let Some(&first) = on.first() else {
        let nearest = object
            .faces
            .iter()
            .map(|f| (f.normal.dot(&p) - f.offset).abs())
            .fold(f64::INFINITY, f64::min);
        return Err(format!(
            "contact {k}: point {:?} is not on the surface (off every face; nearest face plane at {nearest:.3e})",
            c.point
        ));
    };
    let n0 = object.faces[first].normal;
    if let Some(&other) = on.iter().find(|&&i| object.faces[i].normal.angle(&n0) > NORMAL_ANGLE) {
        return Err(format!(
            "contact {k}: point {:?} is on the edge between faces {first} and {other} (its normal is ill-defined)",
            c.point
        ));
    }
    if let Some(n) = c.normal {
        let n = from_array(n);
        let angle = if n.norm() > 0.0 { n.angle(&n0) } else { f64::NAN };
        if !(angle <= NORMAL_ANGLE) {
            let hint = if angle > std::f64::consts::FRAC_PI_2 {
                " (normals point into the object)"
            } else {
                ""
            };
            return Err(format!(
                "contact {k}: normal {:?} disagrees with face {first}'s inward normal {:?} ({:.3}°){hint}",
                to_array(&n),
                to_array(&n0),
                angle.to_degrees()
            ));
        }
    }
    Ok(first)
}

/// The evaluation report: faces, metrics, force closure, the forces' equilibrium when given, and the
/// paper's Q of the face set when it is a valid set (found by screening the object with `planner`).
pub fn evaluate(planner: &Planner, contacts: &[ContactInput]) -> Result<Value, String> {
    let object = planner.object;
    let faces: Vec<usize> = contacts
        .iter()
        .enumerate()
        .map(|(k, c)| locate(object, k, c))
        .collect::<Result<_, _>>()?;
    let points: [Vec3; 4] = std::array::from_fn(|k| from_array(contacts[k].point));
    let normals: [Vec3; 4] = std::array::from_fn(|k| object.faces[faces[k]].normal);
    let cps: Vec<ContactPoint> = (0..4)
        .map(|k| ContactPoint {
            point: points[k],
            normal: normals[k],
        })
        .collect();
    let metrics = grasp_metrics(&cps, planner.options.mu, &planner.frame);
    let mut out = json!({
        "schema": "quadgrasp.evaluate/1",
        "mesh": object.name,
        "mu": planner.options.mu,
        "center_of_mass": to_array(&planner.frame.center_of_mass),
        "torque_scale": planner.frame.torque_scale,
        "contacts": (0..4).map(|k| json!({"face": faces[k], "point": contacts[k].point, "normal": to_array(&normals[k])})).collect::<Vec<_>>(),
        "force_closure": force_closure(&metrics),
        "metrics": metrics,
    });
    match contacts.iter().filter(|c| c.force.is_some()).count() {
        0 => {}
        4 => {
            let forces: [Vec3; 4] = std::array::from_fn(|k| from_array(contacts[k].force.unwrap_or_default()));
            if let Some(k) = forces.iter().position(|f| !(f.norm() > 0.0)) {
                return Err(format!("contact {k}: force direction is zero"));
            }
            // [1e308, 1e308, 1e308] is finite but its length is not: no direction can be taken from it
            if let Some(k) = forces.iter().position(|f| !f.norm().is_finite()) {
                return Err(format!(
                    "contact {k}: force {:?} is out of range (its length overflows)",
                    to_array(&forces[k])
                ));
            }
            let forces = forces.map(|f| f.normalize());
            let fr = planner.friction;
            let check = verify_grasp(&points, &normals, &forces, &fr, &planner.frame);
            let in_cones: Vec<bool> = (0..4).map(|k| forces[k].angle(&normals[k]) < fr.alpha).collect();
            out["magnitudes"] = json!(check.magnitudes);
            out["equilibrium_residual"] = json!(check.equilibrium_residual);
            out["forces_in_cones"] = json!(in_cones);
        }
        n => {
            return Err(format!(
                "{n} of 4 contacts give a force direction: give all four or none"
            ))
        }
    }
    out["face_set"] = face_set_quality(planner, &faces)?;
    Ok(out)
}

/// Margins below this are within the exact-cone solver's accuracy (about 3e-9 seen at μ ≈ 1e-5): they
/// decide nothing.
pub const CLOSURE_TOLERANCE: f64 = 1e-8;

/// One rule for the verdict: force closure when the inscribed 4-sided pyramid proves it (ε_L1 > tol;
/// pyramid closure implies cone closure) or the exact-cone margin does (> tol). So ε_L1 clearly above 0
/// can never come with `force_closure: false`.
pub fn force_closure(m: &GraspMetrics) -> bool {
    m.epsilon_l1_m4.max(m.exact_cone_margin) > CLOSURE_TOLERANCE
}

/// Q (and its factors and rank) of the grasp's face set among all valid sets, or `null` when the faces
/// are not four distinct ones forming a valid set. Where `plan` would screen every set (the search
/// mode resolves to exhaustive) so does this, and `valid_sets` counts them; beyond, the set's rank
/// comes from the best-first search ([`crate::search::rank_of`]) and `valid_sets` is `null`.
fn face_set_quality(planner: &Planner, faces: &[usize]) -> Result<Value, String> {
    let mut sorted = faces.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() < 4 {
        return Ok(Value::Null);
    }
    if planner.options.search.resolve(planner.object.faces.len()) == SearchMode::Exhaustive {
        let outcome = planner.screen(&mut CpuScreen::default()).map_err(|e| e.to_string())?;
        let ranked = planner.best_sets(&outcome, usize::MAX);
        return Ok(ranked.iter().find(|s| s.faces[..] == sorted[..]).map_or(Value::Null, |s| {
            json!({"faces": s.faces, "rank": s.rank, "valid_sets": ranked.len(), "quality": s.quality, "q1": s.q1, "q2": s.q2, "q3": s.q3})
        }));
    }
    let set: crate::core::FaceSet = std::array::from_fn(|k| sorted[k] as u32);
    let found = crate::search::rank_of(planner, &set, &Default::default()).map_err(|e| e.to_string())?;
    Ok(found.map_or(Value::Null, |r| {
        let q = r.quality;
        json!({"faces": set, "rank": r.rank, "valid_sets": null, "quality": q.q, "q1": q.q1, "q2": q.q2, "q3": q.q3})
    }))
}

/// Adds `in_regions` to an evaluation `report` when `plan_text` is a plan whose grasp `grasp` (default the
/// first) has certified regions (`plan --regions`): whether each contact lies in the region on its face
/// (within 1e-9 of the bounding-box diagonal `diag`), and whether all do. Anything else adds nothing.
pub fn add_region_check(report: &mut Value, plan_text: &str, grasp: Option<usize>, diag: f64) -> Result<(), String> {
    let plan: Value = serde_json::from_str(plan_text).unwrap_or_default();
    let k = grasp.unwrap_or(0);
    let Some(regions) = plan["grasps"].get(k).and_then(|g| g.get("regions")) else {
        return Ok(());
    };
    let regions: Vec<crate::report::RegionJson> =
        serde_json::from_value(regions.clone()).map_err(|e| format!("grasp {k}: bad regions: {e}"))?;
    let contacts = report["contacts"].as_array().cloned().unwrap_or_default();
    let inside: Vec<bool> = contacts
        .iter()
        .map(|c| {
            let point: Option<[f64; 3]> = serde_json::from_value(c["point"].clone()).ok();
            let region = regions.iter().find(|r| Some(r.face as u64) == c["face"].as_u64());
            match (point, region) {
                (Some(p), Some(r)) => {
                    crate::regions::inside_regions(std::slice::from_ref(r), &[from_array(p)], 1e-9 * diag)[0]
                }
                _ => false,
            }
        })
        .collect();
    report["in_regions"] = json!({"grasp": k, "inside": inside.iter().all(|&b| b), "contacts": inside});
    Ok(())
}
