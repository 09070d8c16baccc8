//! The options of a plan (docs/method.md §4 flags) and how the best sets are searched for.

use super::ObjectOptions;
use crate::combin::set_count;
use crate::core::{ConeFrame, ContactRule, Friction, Optimize};
use crate::geom::Vec3;
use crate::metrics::MetricKey;
use crate::position::PositionMode;

/// Options of `plan` and `screen` (docs/method.md §4 flags).
#[derive(Clone, Debug, PartialEq)]
pub struct PlanOptions {
    /// Coulomb friction at every contact.
    pub friction: Friction,
    /// User-given centre of mass; the volume centroid otherwise.
    pub center_of_mass: Option<Vec3>,
    /// Each face is shrunk about its centroid by this fraction before contacts are placed on it, so
    /// contacts stay strictly inside their faces (scale-free, never empties a face).
    pub inset: f64,
    /// Face sets listed in the report, best first.
    pub top: usize,
    /// How the position phase tests a set (exact LP or the paper's test).
    pub position: PositionMode,
    /// How contacts are placed on the best set.
    pub contacts: ContactRule,
    /// How the best sets are found.
    pub search: SearchMode,
    /// Fingertip radius (object units): a face takes part only if its polygon shrunk inwards by it is
    /// non-empty, and contacts lie in that shrunk polygon (then `inset` applies inside it). 0 = the
    /// paper's point fingers.
    pub finger_radius: f64,
    /// What the optimised grasp (`ContactRule::Optimized`) maximises.
    pub optimize: Optimize,
    /// Order the grasps by this metric, largest first (those without a value last); `None`: the
    /// optimised grasp first, then the paper-rule grasps by class.
    pub rank_by: Option<MetricKey>,
    /// How the linearised cones of the metrics are turned about the normals (fixed to the faces, so the
    /// plan moves with the object; or world axes, to compare with tools that use them).
    pub cone_frame: ConeFrame,
    /// How the object gets its faces where a batch or binding loads it (`batch::plan_file`, Python):
    /// its own, or an approximation when it has too many.
    pub object: ObjectOptions,
    /// Seconds the best-first search may take before it returns the best sets found so far
    /// (`counts.search.exact: false`, with an upper bound on what it did not see); `None`: no limit,
    /// the exact answer however long it takes.
    pub budget: Option<f64>,
    /// `plan --grasps K`: K distinct grasps over as many of the best sets as they need, ranked by
    /// robustness (`plan::many`); `None`: the grasps of the best set, as the paper makes them.
    pub grasps: Option<super::ManyGrasps>,
}

/// How `plan` finds its best face sets; all give the same sets and values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum SearchMode {
    /// Exhaustive up to 55 000 sets (`AUTO_EXHAUSTIVE_SETS`, 35 faces; it keeps Table 1's counts there,
    /// and its memory is bounded by the set count), best-first beyond.
    #[default]
    Auto,
    /// Exact best-first search with admissible bounds (the `search` module): memory bounded whatever
    /// the object.
    BestFirst,
    /// Screens and keeps every valid set, then ranks them (the reference; Table 1's counts).
    Exhaustive,
}

impl SearchMode {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            SearchMode::Auto => "auto",
            SearchMode::BestFirst => "best-first",
            SearchMode::Exhaustive => "exhaustive",
        }
    }

    /// The mode that runs on an object of `faces` faces (`Auto` resolved).
    pub fn resolve(self, faces: usize) -> SearchMode {
        match self {
            SearchMode::Auto if set_count(faces) <= AUTO_EXHAUSTIVE_SETS => SearchMode::Exhaustive,
            SearchMode::Auto => SearchMode::BestFirst,
            m => m,
        }
    }
}

/// `--search auto` screens exhaustively up to this many sets (35 faces, so Table 1's objects keep
/// their counts): there the two are about as fast (pybullet objects of 33–35 faces: best-first
/// 0.76–1.12× the exhaustive time; truncated_icosahedron 1.1×), and from 36 faces on the best-first
/// search is faster (23 pybullet objects of 36–59 faces: 0.41–1.03×, one at 1.84×; median 0.72×
/// over the 18 of 36–44 faces; `plan --contacts paper`, best of two runs, 2 cores).
pub const AUTO_EXHAUSTIVE_SETS: u64 = 55_000;

impl SearchMode {}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions {
            friction: Friction::new(0.36).expect("a valid μ"),
            center_of_mass: None,
            inset: 0.05,
            top: 10,
            position: PositionMode::Exact,
            contacts: ContactRule::Optimized,
            search: SearchMode::Auto,
            finger_radius: 0.0,
            cone_frame: ConeFrame::Face,
            optimize: Optimize::Epsilon,
            rank_by: None,
            object: ObjectOptions::default(),
            budget: None,
            grasps: None,
        }
    }
}
