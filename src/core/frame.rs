//! The wrench frame shared by verification, the metrics and the contact search.

use crate::geom::Vec3;

/// Where torques are taken and how they are scaled (docs/method.md §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchFrame {
    /// c_m: torques are taken about it.
    pub center_of_mass: Vec3,
    /// r_max: every torque is divided by it.
    pub torque_scale: f64,
}
