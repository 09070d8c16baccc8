//! Scoring a user-supplied grasp (`quadgrasp evaluate`): four contact points, optionally with normals
//! and force directions, or a grasp of a saved plan. Faces are found from the points; a point off the
//! surface, on an edge (where the normal is ill-defined) or with a normal that disagrees with its face
//! is an error naming the contact.

use crate::core::tolerance::{CLOSURE_TOLERANCE, NORMAL_ANGLE, ON_FACE, REL_MARGIN};
use crate::core::ConeFrame;
use crate::geom::{from_array, to_array, Vec3};
use crate::metrics::{grasp_metrics, ContactPoint, GraspMetrics};
use crate::plan::{Object, PlanError, Planner, SearchMode};
use crate::position::PositionMode;
use crate::report::{EvaluateReport, EvaluatedContact, MetricsJson, RegionCheckJson, SetQualityJson, EVALUATE_SCHEMA};
use crate::screen::cpu::CpuScreen;
use crate::verify::{planned_forces, verify_grasp, Verification};
use serde::Deserialize;
use serde_json::Value;

/// Why a given grasp cannot be evaluated: each message names the contact or field at fault.
#[derive(Debug, thiserror::Error)]
pub enum EvaluateError {
    /// The input is not JSON.
    #[error("not JSON: {0}")]
    NotJson(serde_json::Error),
    /// `--grasp` asks for a grasp the plan does not have.
    #[error("the plan has {grasps} grasps; --grasp {asked} does not exist")]
    NoSuchGrasp {
        /// Grasps in the plan.
        grasps: usize,
        /// The index asked for (`--grasp`).
        asked: usize,
    },
    /// `--grasp` was given but the input is not a plan.
    #[error("--grasp applies to a plan JSON; this file has no \"grasps\"")]
    GraspWithoutPlan,
    /// The input has neither a `contacts` list nor `grasps`.
    #[error("no \"contacts\" list (expected {{\"contacts\": [{{\"point\": [x,y,z]}}, ...]}} or a plan)")]
    NoContacts,
    /// The `contacts` list does not have the expected shape.
    #[error("bad contacts: {0}")]
    BadContacts(serde_json::Error),
    /// The number of contacts given is not 4.
    #[error("a four-finger grasp needs 4 contacts, got {0}")]
    ContactCount(usize),
    /// A coordinate of the 0-based contact is NaN or infinite.
    #[error("contact {0}: coordinates must be finite numbers")]
    NonFinite(usize),
    /// A recorded setting (`mu`, `center_of_mass`, `position_mode`) is present but malformed.
    #[error("\"{field}\" must be {expected}, got {got}")]
    BadSetting {
        /// The field's name.
        field: &'static str,
        /// What it must be.
        expected: &'static str,
        /// Its value in the input.
        got: Value,
    },
    /// A contact point lies on no face.
    #[error("contact {contact}: point {point:?} is not on the surface (off every face; nearest face plane at {nearest:.3e})")]
    OffSurface {
        /// 0-based index of the contact.
        contact: usize,
        /// The point as given.
        point: [f64; 3],
        /// Distance from the point to the nearest face plane (object units).
        nearest: f64,
    },
    /// A contact point lies on two faces.
    #[error("contact {contact}: point {point:?} is on the edge between faces {face} and {other} (its normal is ill-defined)")]
    OnEdge {
        /// 0-based index of the contact.
        contact: usize,
        /// The point as given.
        point: [f64; 3],
        /// One face it lies on.
        face: usize,
        /// Another face it lies on.
        other: usize,
    },
    /// A given normal is more than the allowed angle from its face's inward normal.
    #[error("contact {contact}: normal {normal:?} disagrees with face {face}'s inward normal {face_normal:?} ({degrees:.3}°){}", if *inward { " (normals point into the object)" } else { "" })]
    NormalDisagrees {
        /// 0-based index of the contact.
        contact: usize,
        /// The normal as given.
        normal: [f64; 3],
        /// The face the point lies on.
        face: usize,
        /// That face's inward unit normal.
        face_normal: [f64; 3],
        /// Angle between the two normals, in degrees.
        degrees: f64,
        /// More than 90° apart: the normals were given pointing into the object.
        inward: bool,
    },
    /// The 0-based contact's given force direction is the zero vector.
    #[error("contact {0}: force direction is zero")]
    ZeroForce(usize),
    /// A given force direction's length overflows.
    #[error("contact {contact}: force {force:?} is out of range (its length overflows)")]
    ForceOverflow {
        /// 0-based index of the contact.
        contact: usize,
        /// The force direction as given.
        force: [f64; 3],
    },
    /// Some but not all contacts give a force direction (the number that do).
    #[error("{0} of 4 contacts give a force direction: give all four or none")]
    SomeForces(usize),
    /// The plan's grasp has a `regions` list that does not parse.
    #[error("grasp {grasp}: bad regions: {source}")]
    BadRegions {
        /// 0-based index of the grasp in the plan.
        grasp: usize,
        /// The parse error.
        source: serde_json::Error,
    },
    /// Loading or planning on the object failed.
    #[error("{0}")]
    Plan(#[from] PlanError),
}

/// One contact as the input gives it.
#[derive(Deserialize, Clone, Debug)]
pub struct ContactInput {
    /// The contact point, in object coordinates.
    pub point: [f64; 3],
    /// The contact normal, if given: checked against the face the point lies on.
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
    /// The force direction at the contact, if given.
    #[serde(default)]
    pub force: Option<[f64; 3]>,
}

/// The contacts of `text`: a `{"contacts": [...]}` object, or a plan whose grasp `grasp` (default the
/// first) is taken.
pub fn parse_contacts(text: &str, grasp: Option<usize>) -> Result<Vec<ContactInput>, EvaluateError> {
    let v: Value = serde_json::from_str(text).map_err(EvaluateError::NotJson)?;
    let contacts = match v.get("grasps").and_then(Value::as_array) {
        Some(grasps) => {
            let k = grasp.unwrap_or(0);
            let g = grasps.get(k).ok_or(EvaluateError::NoSuchGrasp {
                grasps: grasps.len(),
                asked: k,
            })?;
            g.get("contacts").cloned()
        }
        None if grasp.is_some() => return Err(EvaluateError::GraspWithoutPlan),
        None => v.get("contacts").cloned(),
    }
    .ok_or(EvaluateError::NoContacts)?;
    let list: Vec<ContactInput> = serde_json::from_value(contacts).map_err(EvaluateError::BadContacts)?;
    if list.len() != 4 {
        return Err(EvaluateError::ContactCount(list.len()));
    }
    for (k, c) in list.iter().enumerate() {
        let finite = |a: &[f64; 3]| a.iter().all(|x| x.is_finite());
        if !finite(&c.point) || !c.normal.as_ref().is_none_or(finite) || !c.force.as_ref().is_none_or(finite) {
            return Err(EvaluateError::NonFinite(k));
        }
    }
    Ok(list)
}

/// The settings a plan JSON records, each `None` when absent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanSettings {
    /// Friction coefficient μ (`mu`).
    pub mu: Option<f64>,
    /// Centre of mass c_m (`center_of_mass`).
    pub center_of_mass: Option<Vec3>,
    /// Position test (`position_mode`).
    pub position: Option<PositionMode>,
    /// How the metrics' cones are turned (`cone_frame`).
    pub cone_frame: Option<ConeFrame>,
}

/// Reads `mu`, `center_of_mass`, `position_mode` and `cone_frame` of a plan (or contacts file) `text`; a field that is
/// present but malformed is an error, never silently replaced by the default. Text that is not JSON
/// records none (`parse_contacts` reports it).
pub fn plan_settings(text: &str) -> Result<PlanSettings, EvaluateError> {
    let v: Value = serde_json::from_str(text).unwrap_or_default();
    let bad = |field, expected, got: &Value| EvaluateError::BadSetting {
        field,
        expected,
        got: got.clone(),
    };
    let mu = match v.get("mu") {
        None | Some(Value::Null) => None,
        Some(m) => Some(m.as_f64().ok_or_else(|| bad("mu", "a number", m))?),
    };
    let center_of_mass = match v.get("center_of_mass") {
        None | Some(Value::Null) => None,
        Some(c) => {
            let xyz: Option<Vec<f64>> = c.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect());
            match xyz.as_deref() {
                Some(&[x, y, z]) if c.as_array().is_some_and(|a| a.len() == 3) => Some(Vec3::new(x, y, z)),
                _ => return Err(bad("center_of_mass", "[x, y, z] numbers", c)),
            }
        }
    };
    let position = match v.get("position_mode") {
        None | Some(Value::Null) => None,
        Some(p) => Some(
            p.as_str()
                .and_then(|s| s.parse::<PositionMode>().ok())
                .ok_or_else(|| bad("position_mode", "\"exact\" or \"paper\"", p))?,
        ),
    };
    let cone_frame = match v.get("cone_frame") {
        None | Some(Value::Null) => None,
        Some(p) => Some(
            p.as_str()
                .and_then(|s| s.parse::<ConeFrame>().ok())
                .ok_or_else(|| bad("cone_frame", "\"face\" or \"world\"", p))?,
        ),
    };
    Ok(PlanSettings {
        mu,
        center_of_mass,
        position,
        cone_frame,
    })
}

/// The face contact `k` lies on.
pub fn locate(object: &Object, k: usize, c: &ContactInput) -> Result<usize, EvaluateError> {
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
        return Err(EvaluateError::OffSurface {
            contact: k,
            point: c.point,
            nearest,
        });
    };
    let n0 = object.faces[first].normal;
    if let Some(&other) = on.iter().find(|&&i| object.faces[i].normal.angle(&n0) > NORMAL_ANGLE) {
        return Err(EvaluateError::OnEdge {
            contact: k,
            point: c.point,
            face: first,
            other,
        });
    }
    if let Some(n) = c.normal {
        let n = from_array(n);
        let angle = if n.norm() > 0.0 { n.angle(&n0) } else { f64::NAN };
        if !(angle <= NORMAL_ANGLE) {
            return Err(EvaluateError::NormalDisagrees {
                contact: k,
                normal: to_array(&n),
                face: first,
                face_normal: to_array(&n0),
                degrees: angle.to_degrees(),
                inward: angle > std::f64::consts::FRAC_PI_2,
            });
        }
    }
    Ok(first)
}

/// The evaluation report: faces, metrics, force closure, the forces' equilibrium when given, and the
/// paper's Q of the face set when it is a valid set (found by screening the object with `planner`).
///
/// ```
/// use quadgrasp::evaluate::{evaluate, parse_contacts, EvaluateError};
/// use quadgrasp::{Object, PlanOptions, Planner};
///
/// let cube = Object::load(std::path::Path::new("examples/meshes/cube.obj"))?;
/// let planner = Planner::new(&cube, PlanOptions::default())?;
/// // Two pairs of opposite faces, pinched at their centres.
/// let text = r#"{"contacts": [{"point": [1, 0, 0]}, {"point": [-1, 0, 0]},
///                             {"point": [0, 1, 0]}, {"point": [0, -1, 0]}]}"#;
/// let report = evaluate(&planner, &parse_contacts(text, None)?)?;
/// assert_eq!(report.contacts.len(), 4);
/// assert!(report.metrics.epsilon_l1_m4.is_some());
/// // A point inside the cube is on no face: a typed error naming the contact.
/// let inside = r#"{"contacts": [{"point": [0, 0, 0]}, {"point": [-1, 0, 0]},
///                               {"point": [0, 1, 0]}, {"point": [0, -1, 0]}]}"#;
/// let err = evaluate(&planner, &parse_contacts(inside, None)?).unwrap_err();
/// assert!(matches!(err, EvaluateError::OffSurface { contact: 0, .. }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn evaluate(planner: &Planner, contacts: &[ContactInput]) -> Result<EvaluateReport, EvaluateError> {
    let object = planner.object;
    let faces: Vec<usize> = contacts
        .iter()
        .enumerate()
        .map(|(k, c)| locate(object, k, c))
        .collect::<Result<_, _>>()?;
    let points: [Vec3; 4] = std::array::from_fn(|k| from_array(contacts[k].point));
    let normals: [Vec3; 4] = std::array::from_fn(|k| object.faces[faces[k]].normal);
    let cps: Vec<ContactPoint> = (0..4).map(|k| planner.contact(faces[k], points[k])).collect();
    let check = given_forces(planner, contacts, &faces, &points, &normals)?;
    // the planned forces, where the grasp gives directions that balance
    let planned = check.as_ref().and_then(|(directions, _)| planned_forces(directions));
    let metrics = grasp_metrics(
        &cps,
        planned.as_ref().map(|f| &f[..]),
        planner.options.friction.mu,
        &planner.frame,
    );
    let mut out = EvaluateReport {
        center_of_mass: to_array(&planner.frame.center_of_mass),
        contacts: (0..4)
            .map(|k| EvaluatedContact {
                face: faces[k],
                normal: to_array(&normals[k]),
                point: contacts[k].point,
            })
            .collect(),
        equilibrium_residual: None,
        face_set: None,
        force_closure: force_closure(&metrics),
        forces_in_cones: None,
        in_regions: None,
        magnitudes: None,
        mesh: object.name.clone(),
        metrics: MetricsJson::from(&metrics),
        mu: planner.options.friction.mu,
        schema: EVALUATE_SCHEMA,
        torque_scale: planner.frame.torque_scale,
    };
    if let Some((directions, v)) = check {
        let fr = planner.friction;
        out.magnitudes = Some(v.magnitudes);
        out.equilibrium_residual = Some(v.equilibrium_residual);
        out.forces_in_cones = Some((0..4).map(|k| directions[k].angle(&normals[k]) < fr.alpha).collect());
    }
    out.face_set = face_set_quality(planner, &faces)?;
    Ok(out)
}

/// The contacts' force directions, when all four are given, with their verification.
fn given_forces(
    planner: &Planner,
    contacts: &[ContactInput],
    faces: &[usize],
    points: &[Vec3; 4],
    normals: &[Vec3; 4],
) -> Result<Option<([Vec3; 4], Verification)>, EvaluateError> {
    match contacts.iter().filter(|c| c.force.is_some()).count() {
        0 => Ok(None),
        4 => {
            let forces: [Vec3; 4] = std::array::from_fn(|k| from_array(contacts[k].force.unwrap_or_default()));
            if let Some(k) = forces.iter().position(|f| !(f.norm() > 0.0)) {
                return Err(EvaluateError::ZeroForce(k));
            }
            // [1e308, 1e308, 1e308] is finite but its length is not: no direction can be taken from it
            if let Some(k) = forces.iter().position(|f| !f.norm().is_finite()) {
                return Err(EvaluateError::ForceOverflow {
                    contact: k,
                    force: to_array(&forces[k]),
                });
            }
            let forces = forces.map(|f| f.normalize());
            let tangents: [Vec3; 4] = std::array::from_fn(|k| planner.contact(faces[k], points[k]).tangent);
            let check = verify_grasp(points, normals, &tangents, &forces, &planner.friction, &planner.frame);
            Ok(Some((forces, check)))
        }
        n => Err(EvaluateError::SomeForces(n)),
    }
}

/// One rule for the verdict: force closure when the inscribed 4-sided pyramid proves it (ε_L1 > tol;
/// pyramid closure implies cone closure) or the exact-cone margin does (> tol). So ε_L1 clearly above 0
/// can never come with `force_closure: false`.
pub fn force_closure(m: &GraspMetrics) -> bool {
    m.epsilon_l1_m4.max(m.exact_cone_margin) > CLOSURE_TOLERANCE
}

/// Q (and its factors and rank) of the grasp's face set among all valid sets, or `None` when the faces
/// are not four distinct ones forming a valid set. Where `plan` would screen every set (the search
/// mode resolves to exhaustive) so does this, and `valid_sets` counts them; beyond, the set's rank
/// comes from the best-first search ([`crate::search::rank_of`]) and `valid_sets` is `None`.
fn face_set_quality(planner: &Planner, faces: &[usize]) -> Result<Option<SetQualityJson>, EvaluateError> {
    let mut sorted = faces.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() < 4 {
        return Ok(None);
    }
    if planner.options.search.resolve(planner.object.faces.len()) == SearchMode::Exhaustive {
        let outcome = planner.screen(&mut CpuScreen::default())?;
        let ranked = planner.best_sets(&outcome, usize::MAX);
        return Ok(ranked
            .iter()
            .find(|s| s.faces[..] == sorted[..])
            .map(|s| SetQualityJson {
                faces: s.faces,
                q1: s.q1,
                q2: s.q2,
                q3: s.q3,
                quality: s.quality,
                rank: s.rank,
                valid_sets: Some(ranked.len()),
            }));
    }
    let set: crate::core::FaceSet = std::array::from_fn(|k| sorted[k] as u32);
    let found = crate::search::rank_of(planner, &set, &Default::default()).map_err(|_| PlanError::Interrupted)?;
    Ok(found.map(|r| SetQualityJson {
        faces: [sorted[0], sorted[1], sorted[2], sorted[3]],
        q1: r.quality.q1,
        q2: r.quality.q2,
        q3: r.quality.q3,
        quality: r.quality.q,
        rank: r.rank as usize,
        valid_sets: None,
    }))
}

/// Adds `in_regions` to an evaluation `report` when `plan_text` is a plan whose grasp `grasp` (default the
/// first) has certified regions (`plan --regions`): whether each contact lies in the region on its face
/// (within 1e-9 of the bounding-box diagonal `diag`), and whether all do. Anything else adds nothing.
pub fn add_region_check(
    report: &mut EvaluateReport,
    plan_text: &str,
    grasp: Option<usize>,
    diag: f64,
) -> Result<(), EvaluateError> {
    let plan: Value = serde_json::from_str(plan_text).unwrap_or_default();
    let k = grasp.unwrap_or(0);
    let Some(regions) = plan["grasps"].get(k).and_then(|g| g.get("regions")) else {
        return Ok(());
    };
    let regions: Vec<crate::report::RegionJson> =
        serde_json::from_value(regions.clone()).map_err(|source| EvaluateError::BadRegions { grasp: k, source })?;
    let inside: Vec<bool> = report
        .contacts
        .iter()
        .map(|c| match regions.iter().find(|r| r.face == c.face) {
            Some(r) => {
                crate::regions::inside_regions(std::slice::from_ref(r), &[from_array(c.point)], REL_MARGIN * diag)[0]
            }
            None => false,
        })
        .collect();
    report.in_regions = Some(RegionCheckJson {
        grasp: k,
        inside: inside.iter().all(|&b| b),
        contacts: inside,
    });
    Ok(())
}
