//! quadgrasp: four-finger force-closure grasps on polyhedral objects, after Prado & Suárez (2008).
//!
//! The names a program needs are re-exported here: load an [`Object`], build a [`Planner`] with
//! [`PlanOptions`] (friction, [`PositionMode`], [`ContactRule`], ...), choose the orientation screen with
//! [`pick_backend`] and a [`BackendChoice`], and [`Planner::plan`] returns a [`PlanReport`] whose
//! [`GraspJson`]s are verified; every failure is a [`PlanError`]. The method and the conventions behind
//! the numbers are in `docs/method.md`.
//!
//! ```
//! use quadgrasp::{pick_backend, BackendChoice, ContactRule, GraspType};
//! use quadgrasp::{Friction, Object, PlanOptions, Planner, PositionMode};
//!
//! let object = Object::load(std::path::Path::new("examples/meshes/tetrahedron.obj"))?;
//! let options = PlanOptions {
//!     friction: Friction::new(0.5).expect("0 < μ <= 1e6"),
//!     position: PositionMode::Exact,
//!     contacts: ContactRule::Paper,
//!     ..PlanOptions::default()
//! };
//! let mut screen = pick_backend(BackendChoice::Cpu)?;
//! let report = Planner::new(&object, options)?.plan(screen.as_mut())?;
//! assert_eq!((report.counts.sets, report.face_sets.len()), (1, 1));
//! // The tetrahedron's one set admits all three classes; each grasp is verified, not assumed.
//! assert_eq!(report.grasps[0].grasp_type, GraspType::Concurrent);
//! for grasp in &report.grasps {
//!     assert!(grasp.force_closure && grasp.equilibrium_residual <= 1e-9);
//! }
//! // Bad input is an error, never a panic.
//! assert!(Friction::new(-1.0).is_err());
//! let few_sets = PlanOptions { top: 0, ..PlanOptions::default() };
//! assert!(Planner::new(&object, few_sets).is_err());
//! # Ok::<(), quadgrasp::PlanError>(())
//! ```
//!
#![doc = include_str!("../README.md")]
// `!(x > 0.0)` is deliberate throughout: it also rejects NaN, which `x <= 0.0` would let through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over the four fingers read like the formulas they implement.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

// Shared by every stage.
pub mod core;
pub mod geom;
pub mod combin;
pub(crate) mod lp;

// The paper's stages, in order: mesh formats, faces, orientation and force directions (CPU and
// GPU screens), position, quality, contacts, verification and metrics.
pub mod mesh;
pub mod faces;
pub mod orientation;
pub mod screen;
pub mod position;
pub mod quality;
pub(crate) mod contacts;
pub mod optimize;
pub(crate) mod verify;
pub mod metrics;

// Built on the stages: the planner that chains them, the best-first search, regions, evaluation,
// batch runs, the JSON schema and pictures.
pub mod plan;
pub mod search;
pub mod regions;
pub mod evaluate;
pub mod batch;
pub mod report;
pub mod render;
pub mod mjcf;

pub use crate::core::{BadFriction, ContactRule, Friction, GraspType, WrenchFrame};
pub use plan::{Object, PlanError, PlanOptions, Planner};
pub use position::PositionMode;
pub use report::{GraspJson, MetricsJson, PlanReport};
pub use screen::{pick_backend, BackendChoice, OrientationScreen};
