//! The `quadgrasp.optimum/1` report of `quadgrasp optimum`: the paper's Table 2 reference, the best
//! ε_L1 over a lattice of contact points on each face set.

use serde::Serialize;

/// Value of `OptimumReport::schema`.
pub const OPTIMUM_SCHEMA: &str = "quadgrasp.optimum/1";

/// The conventions the optimum is computed with, as the report states them.
pub const OPTIMUM_CONVENTIONS: &str =
    "4-sided pyramid, torque about c_m divided by r_max, lattice inset 0.05 (docs/method.md §3)";

/// The brute-force optimum on one or more face sets.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct OptimumReport {
    /// `OPTIMUM_SCHEMA`.
    pub schema: &'static str,
    /// File name of the mesh.
    pub mesh: String,
    /// Friction coefficient μ.
    pub mu: f64,
    /// Lattice points per face (K): K⁴ combinations per set.
    pub points: usize,
    /// `OPTIMUM_CONVENTIONS`.
    pub conventions: &'static str,
    /// One result per face set, in the order they were asked for.
    pub sets: Vec<OptimumSet>,
}

/// The optimum on one face set.
#[derive(Serialize, Clone, Debug, PartialEq)]
pub struct OptimumSet {
    /// Face ids of the set.
    pub faces: [usize; 4],
    /// The largest ε_L1 (4-sided pyramids) over the lattice combinations.
    pub optimum_eps4: f64,
    /// The contact points that reach it, one per face in the order of `faces`.
    pub points: [[f64; 3]; 4],
    /// Wall time of this set's search, in milliseconds.
    pub ms: f64,
}
