//! Every JSON the library and the command line write, as typed records, with their schema names
//! (docs/method.md §4): the plan report (`quadgrasp.plan/2`) here, the evaluation
//! (`quadgrasp.evaluate/2`) in [`evaluate`], the screen summary (`quadgrasp.screen/1`) in [`screen`],
//! the faces listing (`quadgrasp.faces/1`) here, the brute-force optimum (`quadgrasp.optimum/1`) in
//! [`optimum`], and the lines of `--jsonl` batch files in [`batch`]. Field order here is the field order
//! in the file; keep it stable (`plan --json` is compared byte for byte).

pub mod batch;
pub mod evaluate;
pub mod optimum;
pub mod screen;

use crate::core::{ContactRule, GraspType};
pub use crate::metrics::MetricsJson;
pub use batch::{BatchLine, ErrorRecord, Recorded};
pub use evaluate::{EvaluateReport, EvaluatedContact, RegionCheckJson, SetQualityJson, EVALUATE_SCHEMA};
pub use optimum::{OptimumReport, OptimumSet, OPTIMUM_CONVENTIONS, OPTIMUM_SCHEMA};
pub use screen::{ScreenReport, ScreenTimings, SCREEN_SCHEMA};
use serde::{Deserialize, Serialize};

/// Value of `PlanReport::schema`.
pub const PLAN_SCHEMA: &str = "quadgrasp.plan/2";

/// One planar face as written in the report.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct FaceJson {
    /// Face id: the index into the report's `faces`, used by sets and contacts.
    pub id: usize,
    /// Inward unit normal.
    pub normal: [f64; 3],
    /// Counter-clockwise seen from outside.
    pub vertices: Vec<[f64; 3]>,
}

/// Table 1 of the paper: N_C, N_SC, N_OC, N_PC.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct Counts {
    /// N_C: planar faces of the object.
    pub faces: usize,
    /// N_SC: four-face sets, C(N_C, 4).
    pub sets: u64,
    /// Orientation survivors N_OC; `null` when not every set was tested (best-first search).
    pub orientation: Option<u64>,
    /// Valid sets N_PC; `null` when not every survivor reached the position phase.
    pub position: Option<u64>,
    /// What the best-first search did (absent for the exhaustive screen).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<crate::core::SearchCounts>,
}

/// Wall times of the stages, in milliseconds.
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq)]
pub struct Timings {
    /// Reading and validating the mesh file.
    pub load: f64,
    /// Splitting the mesh into faces.
    pub faces: f64,
    /// The orientation screen.
    pub orientation: f64,
    /// The position phase.
    pub position: f64,
    /// Ranking the valid sets by Q.
    pub ranking: f64,
    /// The best-first search (all of its four searches); absent for the exhaustive screen.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub search: Option<f64>,
    /// Placing and verifying the contacts.
    pub contacts: f64,
    /// Starting the screening backend (the CLI measures it; 0 when the caller made the backend).
    #[serde(default)]
    pub backend: f64,
    /// The whole run.
    pub total: f64,
}

/// One of the best valid face sets.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct FaceSetJson {
    /// 1-based position by Q, best first.
    pub rank: usize,
    /// Face ids, ascending.
    pub faces: [usize; 4],
    /// Q = q1·q2·q3 (docs/method.md §1.5).
    pub quality: f64,
    /// q1 = (d_cmax − d_c)/d_cmax: how close the centroid of conv(A_1..A_4) is to c_m.
    pub q1: f64,
    /// q2 = V_c/V_cmax: volume of conv(A_1..A_4) relative to the largest over the valid sets.
    pub q2: f64,
    /// q3 = r_e/0.333: inradius about the origin of conv(n_f1..n_f4).
    pub q3: f64,
    /// Classes of grasp this set admits with forces along `force_directions`.
    pub types: Vec<GraspType>,
    /// n_f1..n_f4, unit, in the order of `faces`.
    pub force_directions: [[f64; 3]; 4],
}

/// One fingertip contact of a grasp.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ContactJson {
    /// Id of the face the contact lies on.
    pub face: usize,
    /// Contact point P_i, in object coordinates.
    pub point: [f64; 3],
    /// Inward unit normal of the face.
    pub normal: [f64; 3],
    /// Unit force direction n_fi.
    pub force: [f64; 3],
    /// On approximate faces: the index of the file's triangle (as the loaded mesh numbers them) the
    /// contact was certified on; `normal` is that triangle's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub triangle: Option<usize>,
}

/// A grasp built and verified on one of the listed face sets.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct GraspJson {
    /// `rank` of the face set in `face_sets` the grasp was built on.
    pub face_set_rank: usize,
    /// Class of the grasp (concurrent, flat pencil or regulus).
    #[serde(rename = "type")]
    pub grasp_type: GraspType,
    /// Which rule placed the contacts; reports written before the field existed hold paper-rule grasps.
    #[serde(default = "paper_rule")]
    pub rule: ContactRule,
    /// Face ids, in the order of `contacts`.
    pub faces: [usize; 4],
    /// One contact per face, in the order of `faces`.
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
    /// How the `regions` are certified; present with them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regions_certificate: Option<RegionCertificateJson>,
}

/// One finger's certified region: any point of it, with any points of the other regions, is force closure.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RegionJson {
    /// Id of the face the region lies on.
    pub face: usize,
    /// Convex polygon in the face plane, counter-clockwise seen from outside.
    pub polygon: Vec<[f64; 3]>,
    /// Radius of the largest disk inside `polygon` (object units).
    pub inradius: f64,
    /// Area of `polygon` (object units squared).
    pub area: f64,
}

/// What certifies a grasp's regions.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RegionCertificateJson {
    /// Name of the certificate, `normal-fan-pyramid-<sides>`.
    pub method: String,
    /// Every combination in the regions has ε_L1 (inscribed pyramids of `pyramid_sides`) ≥ margin.
    pub margin: f64,
    /// Sides of the pyramids inscribed in the friction cones.
    pub pyramid_sides: usize,
    /// ε_L1 of the grasp itself with the same pyramids.
    pub epsilon: f64,
    /// Radius of the disks the perturbation bound (ε − margin)·r_max/√(1+μ²) certifies, for comparison.
    pub baseline_radius: f64,
}

/// The `quadgrasp.plan/2` report of `quadgrasp plan` (docs/method.md §4).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct PlanReport {
    /// `PLAN_SCHEMA`.
    pub schema: String,
    /// File name of the mesh.
    pub mesh: String,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Centre of mass c_m the torques are taken about.
    pub center_of_mass: [f64; 3],
    /// r_max: every torque is divided by it.
    pub torque_scale: f64,
    /// The orientation screen that ran (`cpu`, or the GPU adapter).
    pub backend: String,
    /// `exact` or `paper`.
    pub position_mode: String,
    /// "best-first" or "exhaustive" (plans of schema 1 were exhaustive).
    #[serde(default = "exhaustive")]
    pub search: String,
    /// Fingertip radius the contact polygons were shrunk by (0: point fingers).
    #[serde(default)]
    pub finger_radius: f64,
    /// What the optimised grasp maximises: "epsilon" or "capacity" (plans written before the field
    /// existed maximised ε).
    #[serde(default = "epsilon")]
    pub optimize: String,
    /// How the metrics' linearised cones were turned: "face" (fixed to the object) or "world" (plans
    /// written before the field existed turned them in world axes).
    #[serde(default = "world")]
    pub cone_frame: String,
    /// Present when `faces` approximate the surface (a dense or curved mesh): what was done, how far
    /// the faces are from the file's triangles, and how the grasps were certified on those triangles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub approximation: Option<ApproximationJson>,
    /// Present when the file's surface is not one closed solid and was taken as it stands
    /// (`--repair`): what was wrong, the solid the mass properties come from, how far it is.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub repair: Option<RepairJson>,
    /// All planar faces of the object (the approximate faces, where `approximation` says so).
    pub faces: Vec<FaceJson>,
    /// Table 1 counts.
    pub counts: Counts,
    /// Wall times of the stages.
    pub timings_ms: Timings,
    /// The `top` best valid sets, best first.
    pub face_sets: Vec<FaceSetJson>,
    /// The grasps built on the listed sets.
    pub grasps: Vec<GraspJson>,
    /// What `plan --grasps K` found (absent without it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distinct: Option<DistinctJson>,
}

/// The summary of `plan --grasps K`: how many distinct grasps were asked for and emitted, and how.
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct DistinctJson {
    /// K.
    pub asked: usize,
    /// Grasps emitted: K, or fewer where fewer distinct verified grasps were found.
    pub emitted: usize,
    /// The order of the grasps, most robust first: a metric key or `quality`.
    pub rank_by: String,
    /// Two grasps whose contacts, matched one to one, all lie within this distance (object units) are
    /// the same grasp.
    pub min_distance: f64,
    /// The least distance between two emitted grasps (`null` for fewer than two).
    pub least_distance: Option<f64>,
    /// Face sets taken from the search.
    pub sets_searched: usize,
    /// Verified force-closure grasps built on them, before near-duplicates were removed.
    pub candidates: usize,
    /// Whether the search had no more valid sets to give (fewer than asked for).
    pub every_set: bool,
}

/// The report's `repair` block (docs/guide/objects.md).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct RepairJson {
    /// The defect, as loading without `--repair` reports it.
    pub defect: String,
    /// The solid of the mass properties: `as-wound` (the surface itself, which only crosses itself)
    /// or `convex-hull` (of the file's vertices).
    pub solid: String,
    /// Largest distance from the solid's boundary to the file's triangles (object units), measured at
    /// the hull triangles' corners, edge midpoints and centroids; 0 for `as-wound`.
    pub max_distance: f64,
    /// `max_distance` as a fraction of the bbox diagonal.
    pub max_distance_relative: f64,
}

/// The report's `approximation` block (docs/guide/objects.md).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct ApproximationJson {
    /// `planar-regions`: regions of the file's triangles within a distance of one plane, each face the
    /// convex hull of its region projected on that plane.
    pub method: String,
    /// Planar faces of the file itself.
    pub faces_before: usize,
    /// Faces planned on.
    pub faces_after: usize,
    /// Regions found before the `faces_after` largest were kept.
    pub regions: usize,
    /// Largest distance of a region's triangles from its plane, as a fraction of the bbox diagonal.
    pub distance_tolerance: f64,
    /// Largest angle between a triangle's normal and its region's, in degrees.
    pub angle_tolerance_deg: f64,
    /// Largest distance from a point of a face to the file's triangles (object units), measured.
    pub max_distance: f64,
    /// `max_distance` as a fraction of the bbox diagonal.
    pub max_distance_relative: f64,
    /// Fraction of the file's surface area under a kept face.
    pub area_covered: f64,
    /// Grasps built on the approximate faces, before certification.
    pub grasps_planned: usize,
    /// Of those, the grasps that hold on the file's triangles: the report's `grasps`.
    pub grasps_certified: usize,
    /// Face sets whose grasps were tried, best first, until one had a certified grasp.
    pub sets_tried: usize,
}

fn exhaustive() -> String {
    "exhaustive".to_string()
}

fn epsilon() -> String {
    crate::core::Optimize::Epsilon.name().to_string()
}

fn world() -> String {
    crate::core::ConeFrame::World.name().to_string()
}

fn paper_rule() -> ContactRule {
    ContactRule::Paper
}

/// Value of `FacesReport::schema`.
pub const FACES_SCHEMA: &str = "quadgrasp.faces/1";

/// The `quadgrasp.faces/1` listing of `quadgrasp faces --json`.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct FacesReport {
    /// `FACES_SCHEMA`.
    pub schema: &'static str,
    /// File name of the mesh.
    pub mesh: String,
    /// All planar faces of the object, as the plan report lists them.
    pub faces: Vec<FaceJson>,
}
