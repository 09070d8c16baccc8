//! Outside control of a search: the stop flag, the progress callback and the device, the stages a
//! progress display names, and the error a stopped search ends with.

use super::stream::Stopped;
use std::sync::atomic::AtomicBool;

/// The search was stopped (Ctrl-C or a time limit) before it finished.
#[derive(Debug, thiserror::Error)]
#[error("the search was interrupted")]
pub struct Interrupted;

impl From<Stopped> for Interrupted {
    fn from(_: Stopped) -> Self {
        Interrupted
    }
}

/// Which of the four searches is running.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// 1: V_cmax, the largest hull volume of a valid set.
    VolumeMax,
    /// 2: d_cmax, the largest hull-centroid distance of a valid set.
    DistanceMax,
    /// 3: whether some valid set has d_c below d_cmax by more than the length tolerance.
    DistanceSpread,
    /// 4: the top N by Q.
    TopSets,
}

impl Stage {
    /// Label for a progress display.
    pub fn name(self) -> &'static str {
        match self {
            Stage::VolumeMax => "V_cmax",
            Stage::DistanceMax => "d_cmax",
            Stage::DistanceSpread => "d_c spread",
            Stage::TopSets => "top sets",
        }
    }
}

/// Where a search stands, for a progress display.
#[derive(Clone, Copy, Debug)]
pub struct Status {
    /// The search running.
    pub stage: Stage,
    /// Passes over the set tree and sets bounded so far in this stage.
    pub passes: u64,
    /// Sets bounded so far in this stage.
    pub bounded: u64,
    /// Candidates evaluated (exact hull, then validity where it matters) so far in this stage.
    pub evaluated: u64,
}

/// Outside control of a search: a stop flag, a progress callback and a device.
#[derive(Clone, Copy, Default)]
pub struct Control<'a> {
    /// Set to `true` to stop the search (it then ends with `Interrupted`); `None`: never stopped.
    pub stop: Option<&'a AtomicBool>,
    /// When the search must return what it has (`counts.exact: false`); `None`: it runs to the end.
    pub deadline: Option<std::time::Instant>,
    /// Called with the search's status as it goes; `None`: no progress display.
    pub progress: Option<&'a (dyn Fn(&Status) + Sync)>,
    /// A device for the bound pass (`None`: the CPU bounds every set). If it cannot take the
    /// object, stderr says so once and the CPU does.
    #[cfg(feature = "gpu")]
    pub gpu: Option<&'a std::sync::Arc<crate::screen::gpu::GpuContext>>,
}
