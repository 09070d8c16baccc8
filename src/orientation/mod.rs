//! Orientation phase (paper §4.1): which 4-face sets admit forces f_i ∈ C_i that positively span R³,
//! and the force directions n_fi used from then on.
//!
//! Two tests decide the same question (docs/method.md F1; a property test keeps them equal):
//! - [`passes_delta`]: the exact criterion δ = dist(0, conv(n_1..n_4)) < sin α;
//! - [`passes_proposition1`]: the paper's test (0 ∈ conv, else Proposition 1 with the face nearest to
//!   the origin taken by Euclidean distance to the triangle, not to its plane).
//!
//! Force directions follow the paper (auxiliary *n_i, trihedra T_i, largest cones *C_i ⊆ T_i ∩ C_i,
//! axes n_fi) with one change, docs/method.md F2: *n_i = n_i only when the n_i already positively span R³
//! with margin; otherwise *n_i are chosen strictly inside C_i so that they do (see [`star_normals`]),
//! which makes every T_i ∩ C_i non-empty.

mod cone;
mod dependency;
mod hull;
mod proposition1;
mod star;
#[cfg(test)]
mod tests;

pub use cone::{largest_inscribed_cone, trihedra};
pub use dependency::positive_dependency;
pub use hull::{hull_distance, passes_delta, passes_delta_hinted, triple_passes, HullDistance};
pub use proposition1::passes_proposition1;
pub use star::star_normals;

use crate::core::Friction;
use crate::geom::Vec3;

/// Result of the force-direction construction for one set that passed orientation.
#[derive(Clone, Copy, Debug)]
pub struct ForceDirections {
    /// Auxiliary directions *n_i (strictly inside C_i, positively spanning R³).
    pub star: [Vec3; 4],
    /// Axes n_fi of the cones *C_i: the force directions.
    pub forces: [Vec3; 4],
    /// Half-angles of *C_i.
    pub half_angles: [f64; 4],
    /// λ_i > 0 with Σ λ_i n_fi = 0, Σ λ_i = 4.
    pub magnitudes: [f64; 4],
}

/// The whole §4.1 construction for one set: `None` when the set fails orientation.
pub fn force_directions(n: &[Vec3; 4], fr: &Friction) -> Option<ForceDirections> {
    let star = star_normals(n, fr)?;
    let t = trihedra(&star);
    let mut forces = [Vec3::zeros(); 4];
    let mut half_angles = [0.0; 4];
    for i in 0..4 {
        let (axis, gamma) = largest_inscribed_cone(&n[i], fr, &t[i]);
        if !(gamma > 0.0) {
            return None;
        }
        forces[i] = axis;
        half_angles[i] = gamma;
    }
    let magnitudes = positive_dependency(&forces)?;
    Some(ForceDirections {
        star,
        forces,
        half_angles,
        magnitudes,
    })
}
