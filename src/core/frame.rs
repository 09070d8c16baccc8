//! The wrench frame shared by verification, the metrics and the contact search.

/// `crate::geom::Vec3`, named here from nalgebra itself: `core` sits below `geom` (which takes its
/// tolerances from `core`), so it imports no module of the crate.
type Vec3 = nalgebra::Vector3<f64>;

/// Where torques are taken and how they are scaled (docs/method.md §3).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WrenchFrame {
    /// c_m: torques are taken about it.
    pub center_of_mass: Vec3,
    /// r_max: every torque is divided by it.
    pub torque_scale: f64,
}

impl WrenchFrame {
    /// Torques about the origin, unscaled: the frame of coordinates already taken as (x − c_m)/r_max.
    pub fn unit() -> WrenchFrame {
        WrenchFrame {
            center_of_mass: Vec3::zeros(),
            torque_scale: 1.0,
        }
    }
}

/// How each contact's linearised cone (the m-sided pyramid of the ε metrics) is turned about its
/// normal (docs/method.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum ConeFrame {
    /// t₁ along the first edge of the contact's face: fixed to the object, so every metric, the optimised
    /// grasp and the whole plan move with it.
    #[default]
    Face,
    /// t₁ from world axes (`geom::tangent_basis`), as tools that fix their pyramids in world axes do (the
    /// independent oracle among them): the metrics then depend on the object's pose.
    World,
}

impl ConeFrame {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            ConeFrame::Face => "face",
            ConeFrame::World => "world",
        }
    }
}

impl std::str::FromStr for ConeFrame {
    type Err = super::UnknownName;
    fn from_str(s: &str) -> Result<Self, super::UnknownName> {
        match s {
            "face" => Ok(ConeFrame::Face),
            "world" => Ok(ConeFrame::World),
            _ => Err(super::UnknownName::new("cone frame", s, "face or world")),
        }
    }
}
