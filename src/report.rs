//! The plan report: typed results that serialise to the `quadgrasp.plan/2` JSON of docs/method.md §4.
//! Field order here is the field order in the file; keep it stable (outputs are compared byte for byte).

use crate::core::{ContactRule, GraspType};
pub use crate::metrics::MetricsJson;
use serde::{Deserialize, Serialize};

pub const PLAN_SCHEMA: &str = "quadgrasp.plan/2";

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct FaceJson {
    pub id: usize,
    /// Inward unit normal.
    pub normal: [f64; 3],
    /// Counter-clockwise seen from outside.
    pub vertices: Vec<[f64; 3]>,
}

/// Table 1 of the paper: N_C, N_SC, N_OC, N_PC.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    pub faces: usize,
    pub sets: u64,
    /// Orientation survivors N_OC; `null` when not every set was tested (best-first search).
    pub orientation: Option<u64>,
    /// Valid sets N_PC; `null` when not every survivor reached the position phase.
    pub position: Option<u64>,
    /// What the best-first search did (absent for the exhaustive screen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<crate::search::SearchCounts>,
}

#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct Timings {
    pub load: f64,
    pub faces: f64,
    pub orientation: f64,
    pub position: f64,
    pub ranking: f64,
    /// The best-first search (all of its four searches); absent for the exhaustive screen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<f64>,
    pub contacts: f64,
    /// Starting the screening backend (the CLI measures it; 0 when the caller made the backend).
    #[serde(default)]
    pub backend: f64,
    pub total: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct FaceSetJson {
    pub rank: usize,
    pub faces: [usize; 4],
    pub quality: f64,
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
    /// Classes of grasp this set admits with forces along `force_directions`.
    pub types: Vec<GraspType>,
    /// n_f1..n_f4, unit, in the order of `faces`.
    pub force_directions: [[f64; 3]; 4],
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ContactJson {
    pub face: usize,
    pub point: [f64; 3],
    /// Inward unit normal of the face.
    pub normal: [f64; 3],
    /// Unit force direction n_fi.
    pub force: [f64; 3],
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct GraspJson {
    pub face_set_rank: usize,
    #[serde(rename = "type")]
    pub grasp_type: GraspType,
    /// Which rule placed the contacts; reports written before the field existed hold paper-rule grasps.
    #[serde(default = "paper_rule")]
    pub rule: ContactRule,
    pub faces: [usize; 4],
    pub contacts: Vec<ContactJson>,
    /// λ_i of Σ λ_i n_fi = 0, scaled so that Σ λ_i = 4.
    pub magnitudes: [f64; 4],
    /// |Σ λ_i (P_i − c_m) × n_fi| / (Σ λ_i · r_max).
    pub equilibrium_residual: f64,
    /// The built-in force-closure decision (see `verify`), never an assumption.
    pub force_closure: bool,
    /// Standard grasp metrics; absent only in reports written before they existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<MetricsJson>,
    /// Independent contact regions, one per contact (`plan --regions`, see `regions`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regions: Option<Vec<RegionJson>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regions_certificate: Option<RegionCertificateJson>,
}

/// One finger's certified region: any point of it, with any points of the other regions, is force closure.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RegionJson {
    pub face: usize,
    /// Convex polygon in the face plane, counter-clockwise seen from outside.
    pub polygon: Vec<[f64; 3]>,
    pub inradius: f64,
    pub area: f64,
}

/// What certifies a grasp's regions.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RegionCertificateJson {
    pub method: String,
    /// Every combination in the regions has ε_L1 (inscribed pyramids of `pyramid_sides`) ≥ margin.
    pub margin: f64,
    pub pyramid_sides: usize,
    /// ε_L1 of the grasp itself with the same pyramids.
    pub epsilon: f64,
    /// Radius of the disks the perturbation bound (ε − margin)·r_max/√(1+μ²) certifies, for comparison.
    pub baseline_radius: f64,
}

#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct PlanReport {
    pub schema: String,
    pub mesh: String,
    pub mu: f64,
    pub center_of_mass: [f64; 3],
    pub torque_scale: f64,
    pub backend: String,
    pub position_mode: String,
    /// "best-first" or "exhaustive" (plans of schema 1 were exhaustive).
    #[serde(default = "exhaustive")]
    pub search: String,
    /// Fingertip radius the contact polygons were shrunk by (0: point fingers).
    #[serde(default)]
    pub finger_radius: f64,
    pub faces: Vec<FaceJson>,
    pub counts: Counts,
    pub timings_ms: Timings,
    pub face_sets: Vec<FaceSetJson>,
    pub grasps: Vec<GraspJson>,
}

fn exhaustive() -> String {
    "exhaustive".to_string()
}

fn paper_rule() -> ContactRule {
    ContactRule::Paper
}

/// Schema of `quadgrasp evaluate`.
pub const EVALUATE_SCHEMA: &str = "quadgrasp.evaluate/2";

/// The evaluation of a given grasp (`quadgrasp evaluate`). Fields are in alphabetical order, the order
/// the file has always had; the optional ones appear only when computed.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct EvaluateReport {
    pub center_of_mass: [f64; 3],
    pub contacts: Vec<EvaluatedContact>,
    /// With given forces: |Σ λ_i (P_i − c_m) × f_i| / (Σ λ_i · r_max).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equilibrium_residual: Option<f64>,
    /// Q of the grasp's face set among all valid sets; null when the faces do not form one.
    pub face_set: Option<SetQualityJson>,
    pub force_closure: bool,
    /// With given forces: whether each lies inside its friction cone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forces_in_cones: Option<Vec<bool>>,
    /// With a plan that has certified regions: whether the contacts lie in them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub in_regions: Option<RegionCheckJson>,
    /// With given forces: the magnitudes that balance them best.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub magnitudes: Option<[f64; 4]>,
    pub mesh: String,
    pub metrics: MetricsJson,
    pub mu: f64,
    pub schema: &'static str,
    pub torque_scale: f64,
}

/// One contact of an [`EvaluateReport`]: the face it was found on and that face's inward normal.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct EvaluatedContact {
    pub face: usize,
    pub normal: [f64; 3],
    pub point: [f64; 3],
}

/// Q (and its factors and rank) of a face set among the object's valid sets.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct SetQualityJson {
    pub faces: [usize; 4],
    pub q1: f64,
    pub q2: f64,
    pub q3: f64,
    pub quality: f64,
    pub rank: usize,
    /// How many sets are valid; `None` where the rank came from the best-first search, which does not
    /// count them.
    pub valid_sets: Option<usize>,
}

/// Whether the contacts of an evaluated grasp lie in the certified regions of grasp `grasp` of a plan.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct RegionCheckJson {
    /// Per contact.
    pub contacts: Vec<bool>,
    pub grasp: usize,
    /// All of them.
    pub inside: bool,
}
