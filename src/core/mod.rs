//! The shared core every stage builds on: friction, the wrench frame, grasp classes, contact rules
//! and face sets, and every numerical [`tolerance`]. It imports no stage, so the stages (mesh formats → faces → orientation → force
//! directions → position → quality → contacts → verify/metrics) depend on it and never on each other
//! backwards.

mod counts;
mod frame;
mod friction;
mod grasp;
pub(crate) mod select;
pub mod tolerance;

pub use counts::SearchCounts;
pub use frame::{ConeFrame, WrenchFrame};
pub use friction::{BadFriction, Friction, MAX_MU};
pub use grasp::{ContactRule, GraspType, Optimize};

/// Planar faces above which `Approximate::Auto` approximates: pybullet's random objects (up to ~130
/// faces) plan exactly in seconds, round objects of 300 faces do not finish in minutes. (The search
/// tunes itself for larger objects, which only `--approximate off` hands it.)
pub const APPROXIMATE_ABOVE: usize = 150;

/// A name that is not one of a choice's (`--backend`, `--position`, `--contacts`).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{got}' (expected {expected})")]
pub struct UnknownName {
    /// What was being chosen, e.g. "backend".
    pub what: &'static str,
    /// The name given.
    pub got: String,
    /// The names accepted, e.g. "auto, cpu or gpu".
    pub expected: &'static str,
}

impl UnknownName {
    pub(crate) fn new(what: &'static str, got: &str, expected: &'static str) -> Self {
        UnknownName {
            what,
            got: got.to_string(),
            expected,
        }
    }
}

/// A 4-face set, ascending face ids.
pub type FaceSet = [u32; 4];
