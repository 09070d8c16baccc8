//! The metrics reported with every grasp, as one registry: each metric is a type implementing
//! [`GraspMetric`] and one line in the `registry!` invocation below, which also declares its field (of
//! the metric's value type) in [`GraspMetrics`] and in the JSON's [`MetricsJson`]. A new metric is its own
//! file plus that line.

use super::ContactPoint;
use crate::core::WrenchFrame;
use crate::geom::Vec3;
use serde::{Deserialize, Serialize};

/// One grasp as every metric reads it.
pub struct MetricInput<'a> {
    /// The contacts, with inward unit normals.
    pub contacts: &'a [ContactPoint],
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Reference point and torque scale of the wrenches.
    pub frame: &'a WrenchFrame,
    /// The planned contact forces (magnitude × unit direction), in the contacts' axes, when the grasp
    /// has them: the metrics of a force-controlled hand read them, the others do not.
    pub forces: Option<&'a [Vec3]>,
}

impl<'a> MetricInput<'a> {
    /// The grasp `contacts` under friction `mu` in `frame`, without planned forces.
    pub fn new(contacts: &'a [ContactPoint], mu: f64, frame: &'a WrenchFrame) -> Self {
        MetricInput {
            contacts,
            mu,
            frame,
            forces: None,
        }
    }

    /// The same grasp with its planned contact forces.
    pub fn with_forces(self, forces: &'a [Vec3]) -> Self {
        MetricInput {
            forces: Some(forces),
            ..self
        }
    }
}

/// A grasp metric: one value per grasp, of its field's type in [`GraspMetrics`].
pub trait GraspMetric: Sync {
    /// `f64`, NaN where it cannot be computed; or `Option<f64>` for a metric that may have no value
    /// (min μ when no μ up to the cap gives closure).
    type Value: MetricValue;
    /// The metric of the grasp `input`.
    fn compute(&self, input: &MetricInput) -> Self::Value;
}

/// The type of a metric's value, and what it is in the JSON.
pub trait MetricValue: Copy + Send {
    /// The JSON number, or `None` (null) where the value is undefined (NaN, infinite) or absent.
    fn to_json(self) -> Option<f64>;
}

impl MetricValue for f64 {
    fn to_json(self) -> Option<f64> {
        self.is_finite().then_some(self)
    }
}

impl MetricValue for Option<f64> {
    fn to_json(self) -> Option<f64> {
        self.and_then(f64::to_json)
    }
}

/// Any [`GraspMetric`] seen through its JSON value, so that metrics of different value types share
/// one table ([`METRICS`]).
pub trait JsonMetric: Sync {
    /// The metric of the grasp `input`, as the JSON records it.
    fn json(&self, input: &MetricInput) -> Option<f64>;
}

impl<M: GraspMetric> JsonMetric for M {
    fn json(&self, input: &MetricInput) -> Option<f64> {
        self.compute(input).to_json()
    }
}

/// The name of a registered metric (`METRICS`), checked when parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MetricKey(&'static str);

impl MetricKey {
    /// The JSON key.
    pub fn name(self) -> &'static str {
        self.0
    }
}

/// A name that is no registered metric.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown metric '{0}' (expected one of {names})", names = METRICS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", "))]
pub struct UnknownMetric(pub String);

impl std::str::FromStr for MetricKey {
    type Err = UnknownMetric;
    /// A key, or the alias `epsilon` (ε_L1, m = 4) or `margin` (the exact-cone margin).
    fn from_str(s: &str) -> Result<Self, UnknownMetric> {
        let s = match s {
            "epsilon" => "epsilon_l1_m4",
            "margin" => "exact_cone_margin",
            s => s,
        };
        METRICS
            .iter()
            .find(|(k, _)| *k == s)
            .map(|(k, _)| MetricKey(k))
            .ok_or_else(|| UnknownMetric(s.to_string()))
    }
}

macro_rules! registry {
    ($($(#[$doc:meta])* $name:ident: $value:ty = $metric:expr,)*) => {
        /// Every reported metric under its JSON key, in the files' (alphabetical) order.
        pub static METRICS: &[(&str, &dyn JsonMetric)] = &[$((stringify!($name), &$metric)),*];

        /// Every metric of one grasp, as reported with it.
        #[derive(Serialize, Deserialize, Clone, Copy, Debug, PartialEq)]
        pub struct GraspMetrics {
            $($(#[$doc])* pub $name: $value,)*
        }

        /// The metrics of a grasp as the JSON records them (docs/method.md §3 conventions): each null
        /// where it is undefined or absent (older reports).
        #[derive(Serialize, Deserialize, Clone, Copy, Debug, Default, PartialEq)]
        #[serde(default)]
        pub struct MetricsJson {
            $($(#[$doc])* pub $name: Option<f64>,)*
        }

        /// Every registered metric of one grasp, each its own task on the rayon pool (min μ and ε_L∞, the
        /// costliest, beside the others).
        /// `forces` are the planned contact forces (magnitude × direction), where the grasp has them.
        /// They are computed in the grasp's own frame (`in_own_frame`), so that they are the same in
        /// every pose.
        pub fn grasp_metrics(
            contacts: &[ContactPoint],
            forces: Option<&[Vec3]>,
            mu: f64,
            frame: &WrenchFrame,
        ) -> GraspMetrics {
            let (own, r) = super::in_own_frame(contacts, frame);
            let unit = WrenchFrame::unit();
            let own_forces: Option<Vec<Vec3>> = forces.map(|f| f.iter().map(|f| r * f).collect());
            let mut input = MetricInput::new(&own, mu, &unit);
            if let Some(f) = &own_forces {
                input = input.with_forces(f);
            }
            $(let mut $name: Option<$value> = None;)*
            rayon::scope(|s| {
                $(s.spawn(|_| $name = Some($metric.compute(&input)));)*
            });
            GraspMetrics { $($name: $name.expect("every metric's task has run"),)* }
        }

        impl MetricsJson {
            /// The value of the metric `key` (null: `None`).
            pub fn get(&self, key: MetricKey) -> Option<f64> {
                match key.0 {
                    $(stringify!($name) => self.$name,)*
                    _ => unreachable!("a MetricKey names a registered metric"),
                }
            }
        }

        impl From<&GraspMetrics> for MetricsJson {
            /// Undefined values become null, as JSON has no NaN.
            fn from(m: &GraspMetrics) -> Self {
                MetricsJson { $($name: m.$name.to_json(),)* }
            }
        }
    };
}

registry! {
    /// The largest pure force a force-controlled hand resists in every direction, each finger holding
    /// its planned normal force (8-sided pyramids), / the total squeeze; `None` without planned forces.
    capacity_force: Option<f64> = super::capacity::CapacityForce,
    /// The same for pure torques (scaled by `torque_scale`).
    capacity_torque: Option<f64> = super::capacity::CapacityTorque,
    /// Ferrari–Canny ε, Σ normal forces ≤ 1, 4-sided pyramids.
    epsilon_l1_m4: f64 = super::EpsilonL1 { m: 4 },
    /// Ferrari–Canny ε, Σ normal forces ≤ 1, 8-sided pyramids.
    epsilon_l1_m8: f64 = super::EpsilonL1 { m: 8 },
    /// Ferrari–Canny ε, each normal force ≤ 1, 4-sided pyramids.
    epsilon_linf_m4: f64 = super::EpsilonLinf { m: 4 },
    /// The exact-cone margin at the grasp's μ; > 0 iff force closure.
    exact_cone_margin: f64 = super::ExactConeMargin,
    /// The friction the planned forces use: the largest tangential / normal ratio over the loaded
    /// contacts (`None` without planned forces, infinite, so null, where one pulls); compare with μ and with min μ.
    friction_ratio: Option<f64> = super::FrictionRatio,
    /// 6-D volume of the grasp wrench space, 8-sided pyramids.
    gws_volume_m8: f64 = super::GwsVolume { m: 8 },
    /// Smallest μ with exact-cone force closure; `None` (null) when none up to `MIN_MU_CAP` gives it.
    min_mu: Option<f64> = super::MinMu,
}
