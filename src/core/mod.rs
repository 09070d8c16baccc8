//! The shared core every stage builds on: friction, the wrench frame, grasp classes, contact rules
//! and face sets, and every numerical [`tolerance`]. It imports no stage, so the stages (mesh formats → faces → orientation → force
//! directions → position → quality → contacts → verify/metrics) depend on it and never on each other
//! backwards.

mod frame;
mod friction;
mod grasp;
pub mod tolerance;

pub use frame::WrenchFrame;
pub use friction::Friction;
pub use grasp::{ContactRule, GraspType};

/// A 4-face set, ascending face ids.
pub type FaceSet = [u32; 4];
