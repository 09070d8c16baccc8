//! The lines of `--jsonl` batch files (`plan --jsonl`, `screen --jsonl`, and `quadgrasp.ray`): a mesh's
//! report marked `"ok": true`, or the record of a mesh that failed.

use serde::Serialize;

/// A report as a batch line writes it: its fields, then `"ok": true`. Its `mesh` is the batch key (the
/// path as given), which resume reads back.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct Recorded<R> {
    /// The report (a [`PlanReport`](crate::report::PlanReport) or a
    /// [`ScreenReport`](crate::report::ScreenReport)).
    #[serde(flatten)]
    pub report: R,
    /// Always `true`: what tells it from an [`ErrorRecord`].
    ok: bool,
}

impl<R> Recorded<R> {
    /// `report`, marked as succeeded.
    pub fn new(report: R) -> Recorded<R> {
        Recorded { report, ok: true }
    }
}

/// The line recording a mesh that failed: the batch goes on with the others.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct ErrorRecord {
    /// The schema the mesh's report would have had.
    pub schema: &'static str,
    /// The batch key of the mesh (its path as given).
    pub mesh: String,
    /// Always `false`.
    ok: bool,
    /// The error, as the command line prints it after "error: ".
    pub error: String,
}

impl ErrorRecord {
    /// The record of mesh `mesh`, which failed with `error`, in a batch of `schema` reports.
    pub fn new(schema: &'static str, mesh: &str, error: &str) -> ErrorRecord {
        ErrorRecord {
            schema,
            mesh: mesh.to_string(),
            ok: false,
            error: error.to_string(),
        }
    }
}

/// One line of a batch file: the report of a mesh, or why it has none.
///
/// ```
/// use quadgrasp::report::{BatchLine, ErrorRecord, PlanReport, PLAN_SCHEMA};
///
/// let line: BatchLine<PlanReport> = BatchLine::Failed(ErrorRecord::new(PLAN_SCHEMA, "in/a.obj", "a.obj: empty"));
/// assert_eq!(
///     serde_json::to_string(&line).unwrap(),
///     r#"{"schema":"quadgrasp.plan/2","mesh":"in/a.obj","ok":false,"error":"a.obj: empty"}"#
/// );
/// ```
#[derive(Serialize, Clone, Debug, PartialEq)]
#[serde(untagged)]
pub enum BatchLine<R> {
    /// The mesh's report.
    Done(Recorded<R>),
    /// The mesh failed.
    Failed(ErrorRecord),
}
