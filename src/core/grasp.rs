//! What a grasp is: its class (paper §6) and the rule that placed its contacts.

use super::UnknownName;
use serde::{Deserialize, Serialize};

/// The three classes of four-finger equilibrium grasps (Ponce et al. 1993).
#[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum GraspType {
    /// The four lines of action meet in a point (§6.1).
    Concurrent,
    /// Two pairs of lines of action meet, and both meeting points lie on one line (§6.2).
    FlatPencil,
    /// The lines of action lie on a regulus (§6.3).
    Regulus,
}

impl GraspType {
    /// The three classes.
    pub const ALL: [GraspType; 3] = [GraspType::Concurrent, GraspType::FlatPencil, GraspType::Regulus];

    /// The name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            GraspType::Concurrent => "concurrent",
            GraspType::FlatPencil => "flat-pencil",
            GraspType::Regulus => "regulus",
        }
    }
}

/// Which rule places the contacts of the plan's grasps.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactRule {
    /// The paper's §6 constructions (one grasp per class), forces along n_fi.
    Paper,
    /// The paper-rule grasps plus one grasp whose contacts maximise ε_L1 (m = 4).
    #[default]
    Optimized,
}

impl ContactRule {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ContactRule::Paper => "paper",
            ContactRule::Optimized => "optimized",
        }
    }
}

impl std::str::FromStr for ContactRule {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s {
            "paper" => Ok(ContactRule::Paper),
            "optimized" | "optimised" => Ok(ContactRule::Optimized),
            _ => Err(UnknownName::new("contact rule", s, "paper or optimized")),
        }
    }
}

/// What the optimised grasp maximises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Optimize {
    /// Ferrari–Canny ε_L1 (4-sided pyramids): the ball of wrenches resisted with bounded total force.
    #[default]
    Epsilon,
    /// The fixed-squeeze capacity, min(capacity_force, capacity_torque): what a force-controlled hand
    /// holding the planned normal forces resists in its worst direction.
    Capacity,
}

impl Optimize {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Optimize::Epsilon => "epsilon",
            Optimize::Capacity => "capacity",
        }
    }
}

impl std::str::FromStr for Optimize {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s {
            "epsilon" => Ok(Optimize::Epsilon),
            "capacity" => Ok(Optimize::Capacity),
            _ => Err(UnknownName::new("objective", s, "epsilon or capacity")),
        }
    }
}
