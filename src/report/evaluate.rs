//! The `quadgrasp.evaluate/2` report of `quadgrasp evaluate`: a given grasp scored.

use crate::report::MetricsJson;
use serde::Serialize;

/// Schema of `quadgrasp evaluate`.
pub const EVALUATE_SCHEMA: &str = "quadgrasp.evaluate/2";

/// The evaluation of a given grasp (`quadgrasp evaluate`). Fields are in alphabetical order, the order
/// the file has always had; the optional ones appear only when computed.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct EvaluateReport {
    /// Centre of mass c_m the torques are taken about.
    pub center_of_mass: [f64; 3],
    /// The given contacts, in the given order.
    pub contacts: Vec<EvaluatedContact>,
    /// With given forces: |Σ λ_i (P_i − c_m) × f_i| / (Σ λ_i · r_max).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub equilibrium_residual: Option<f64>,
    /// Q of the grasp's face set among all valid sets; null when the faces do not form one.
    pub face_set: Option<SetQualityJson>,
    /// The built-in force-closure decision for the given contacts.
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
    /// File name of the mesh.
    pub mesh: String,
    /// Standard grasp metrics of the given contacts.
    pub metrics: MetricsJson,
    /// Friction coefficient μ.
    pub mu: f64,
    /// `EVALUATE_SCHEMA`.
    pub schema: &'static str,
    /// r_max: every torque is divided by it.
    pub torque_scale: f64,
}

/// One contact of an [`EvaluateReport`]: the face it was found on and that face's inward normal.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct EvaluatedContact {
    /// Id of the face the contact lies on.
    pub face: usize,
    /// Inward unit normal of that face.
    pub normal: [f64; 3],
    /// The contact point, as given.
    pub point: [f64; 3],
}

/// Q (and its factors and rank) of a face set among the object's valid sets.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct SetQualityJson {
    /// Face ids, ascending.
    pub faces: [usize; 4],
    /// q1 = (d_cmax − d_c)/d_cmax (docs/method.md §1.5).
    pub q1: f64,
    /// q2 = V_c/V_cmax (docs/method.md §1.5).
    pub q2: f64,
    /// q3 = r_e/0.333 (docs/method.md §1.5).
    pub q3: f64,
    /// Q = q1·q2·q3.
    pub quality: f64,
    /// 1-based position by Q among the valid sets.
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
    /// 0-based index, in the plan's `grasps`, of the grasp whose regions were checked.
    pub grasp: usize,
    /// All of them.
    pub inside: bool,
}
