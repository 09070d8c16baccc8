//! What the search takes from the planner: the trait the planner implements, so that the search
//! never imports the planner that drives it.

use crate::core::{FaceSet, Friction};
use crate::faces::Face;
use crate::geom::Vec3;
use crate::orientation::ForceDirections;
use crate::position::PositionSolver;

/// What the search reads of the stages before it, and the one stage it runs itself (a set's
/// position phase): the planner (`crate::plan::Planner`) implements it and hands itself in, so the
/// search never imports the planner that drives it.
pub trait SearchInput: Sync {
    /// The object's faces, in face order.
    fn faces(&self) -> &[Face];
    /// Inward unit normals of the faces, in face order.
    fn normals(&self) -> &[Vec3];
    /// The friction the sets are screened with.
    fn friction(&self) -> &Friction;
    /// The centre of mass c_m the qualities are measured from.
    fn center_of_mass(&self) -> Vec3;
    /// The diagonal of the object's bounding box.
    fn bbox_diagonal(&self) -> f64;
    /// Lengths below this are rounding: it sets the d_c grid of q1.
    fn length_tolerance(&self) -> f64;
    /// The position phase of one set that passed the orientation test: its force directions if it
    /// passes; a set whose directions `gate` refuses goes no further (no LP).
    fn position_gated(
        &self,
        solver: &mut PositionSolver,
        set: &FaceSet,
        gate: &mut dyn FnMut(&ForceDirections) -> bool,
    ) -> Option<ForceDirections>;
}
