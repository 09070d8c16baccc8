//! The `quadgrasp.screen/1` summary of `quadgrasp screen`: one screened mesh.

use crate::report::{Counts, FaceSetJson};
use serde::Serialize;

/// Value of `ScreenReport::schema`.
pub const SCREEN_SCHEMA: &str = "quadgrasp.screen/1";

/// The summary of one screened mesh (`crate::batch::screen_record`). `screen --json` and each line of
/// `screen --jsonl` write it as a [`Recorded`](crate::report::Recorded), so with `"ok": true`.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct ScreenReport {
    /// `SCREEN_SCHEMA`.
    pub schema: &'static str,
    /// The mesh: its path as given (the batch key), or the object's name.
    pub mesh: String,
    /// Friction coefficient μ.
    pub mu: f64,
    /// The orientation screen that ran (`cpu`, or the GPU adapter).
    pub backend: String,
    /// `both` when the position phase ran after the orientation screen, else `orientation`.
    pub phase: &'static str,
    /// `exact` or `paper`.
    pub position_mode: &'static str,
    /// Table 1 counts; `position` is `null` when the position phase did not run.
    pub counts: Counts,
    /// Wall times of the stages.
    pub timings_ms: ScreenTimings,
    /// The best valid sets, best first (empty without the position phase).
    pub best_sets: Vec<FaceSetJson>,
    /// More sets were valid than the screen could keep, so none were ranked and `best_sets` is empty.
    pub best_sets_omitted: bool,
}

/// Wall times of a screen's stages, in milliseconds.
#[derive(Serialize, Clone, Debug, Default, PartialEq)]
pub struct ScreenTimings {
    /// Reading and validating the mesh file.
    pub load: f64,
    /// Splitting the mesh into faces.
    pub faces: f64,
    /// The orientation screen.
    pub orientation: f64,
    /// The position phase.
    pub position: f64,
}
