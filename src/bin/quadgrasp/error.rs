//! The command line's errors: every failure is one of these, printed as one line after "error: "
//! with exit status 1.

use quadgrasp::batch::BatchError;
use quadgrasp::core::BadFriction;
use quadgrasp::evaluate::EvaluateError;
use quadgrasp::regions::RegionError;
use quadgrasp::render::RenderError;
use quadgrasp::PlanError;
use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub(crate) enum CliError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Friction(#[from] BadFriction),
    #[error(transparent)]
    Batch(#[from] BatchError),
    #[error(transparent)]
    Evaluate(#[from] EvaluateError),
    #[error(transparent)]
    Regions(#[from] RegionError),
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Mjcf(#[from] quadgrasp::mjcf::MjcfError),
    #[error("plan: {0}")]
    Name(#[from] quadgrasp::core::UnknownName),
    /// A file that cannot be read or written.
    #[error("{}: {source}", path.display())]
    File { path: PathBuf, source: std::io::Error },
    #[error("stdout: {0}")]
    Stdout(std::io::Error),
    #[error("{}: no such file", .0.display())]
    NoSuchFile(PathBuf),
    #[error("{}: not a quadgrasp plan: {source}", path.display())]
    NotAPlan { path: PathBuf, source: serde_json::Error },
    /// A grasp or contacts file whose content is at fault.
    #[error("{}: {source}", path.display())]
    Input { path: PathBuf, source: EvaluateError },
    /// Grasp `grasp` of a plan, at fault.
    #[error("grasp {grasp}: {source}")]
    Grasp { grasp: usize, source: Box<CliError> },
    #[error("grasp {grasp}: face {face} is not a face of {mesh}")]
    NotAFace { grasp: usize, face: usize, mesh: String },
    #[error("grasp {0} is not force closure: it has no regions")]
    NotForceClosure(usize),
    #[error("{0} meshes given: screening several needs --jsonl FILE")]
    SeveralMeshes(usize),
    #[error("survivors file: {0}")]
    Survivors(std::io::Error),
    #[error("--faces needs four face ids, got {0}")]
    FaceCount(usize),
    #[error("--faces: face {face} does not exist (the object has {faces} faces)")]
    NoSuchFace { face: usize, faces: usize },
    /// A flag's value out of its range.
    #[error("{flag} must be {range}, got {got}")]
    OutOfRange {
        flag: &'static str,
        range: &'static str,
        got: f64,
    },
    /// Flags that do not go together, or a value that is never valid.
    #[error("{0}")]
    Usage(&'static str),
    #[error("interrupted")]
    Interrupted,
}

impl CliError {
    /// The error of an I/O operation on `path`.
    pub(crate) fn file(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> CliError {
        let path = path.into();
        move |source| CliError::File { path, source }
    }
}
