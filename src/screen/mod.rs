//! Orientation screening of every 4-face set: the heavy, embarrassingly parallel stage.
//!
//! A screen walks the lexicographic ranks 0..C(n,4) in chunks and hands the survivors of each chunk,
//! in ascending order, to a sink. Backends: [`cpu::CpuScreen`] (rayon) and, with the `gpu` feature,
//! the wgpu screen in `gpu`. Every backend's final decision is the same f64 test
//! ([`crate::orientation::passes_delta`]), so their survivor lists are equal by construction.

pub mod cpu;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod shader;
pub mod throughput;

use crate::core::{Friction, UnknownName};
use crate::geom::Vec3;
use std::ops::ControlFlow;

pub use crate::core::FaceSet;

/// What a screen reports besides its survivors.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ScreenStats {
    /// Sets examined (C(n,4) unless the sink stopped early).
    pub examined: u64,
    /// Sets that passed the orientation phase.
    pub survivors: u64,
    /// Sets that a fast filter could not decide and that were decided again in f64.
    pub rechecked: u64,
}

/// Why an orientation screen could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum ScreenError {
    /// No usable GPU adapter (which adapters were seen, in words).
    #[error("no GPU adapter found: {0}")]
    NoAdapter(String),
    /// The GPU device reported an error (its message).
    #[error("GPU error: {0}")]
    Device(String),
    /// Stopped before finishing.
    #[error("interrupted")]
    Interrupted,
    /// Fewer than 4 faces.
    #[error("the object has {0} faces; at least 4 are needed")]
    TooFewFaces(usize),
    /// More faces than the GPU screen handles (the count, the limit).
    #[error("the object has {0} faces; the GPU screen handles at most {1}")]
    TooManyFaces(usize, usize),
    /// A GPU was asked for but the `gpu` feature is off.
    #[error("this build has no GPU support (the `gpu` feature is off)")]
    GpuDisabled,
}

/// Which backend `--backend` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum BackendChoice {
    /// A real (non-CPU) GPU adapter if there is one, else the CPU.
    #[default]
    Auto,
    /// The CPU screen.
    Cpu,
    /// Any GPU adapter, software rasterisers included (how CI runs the kernels); an error if none.
    Gpu,
}

impl std::str::FromStr for BackendChoice {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        match s {
            "auto" => Ok(BackendChoice::Auto),
            "cpu" => Ok(BackendChoice::Cpu),
            "gpu" => Ok(BackendChoice::Gpu),
            _ => Err(UnknownName::new("backend", s, "auto, cpu or gpu")),
        }
    }
}

/// The screen for a backend choice. `Auto` never fails: it falls back to the CPU.
pub fn pick_backend(kind: BackendChoice) -> Result<Box<dyn OrientationScreen + Send>, ScreenError> {
    match kind {
        BackendChoice::Cpu => Ok(Box::new(cpu::CpuScreen::new())),
        #[cfg(feature = "gpu")]
        BackendChoice::Gpu => Ok(Box::new(gpu::GpuScreen::new(&std::sync::Arc::new(
            gpu::GpuContext::new(true)?,
        ))?)),
        #[cfg(feature = "gpu")]
        BackendChoice::Auto => {
            match gpu::GpuContext::new(false).and_then(|ctx| gpu::GpuScreen::new(&std::sync::Arc::new(ctx))) {
                Ok(screen) => Ok(Box::new(screen)),
                Err(_) => Ok(Box::new(cpu::CpuScreen::new())),
            }
        }
        #[cfg(not(feature = "gpu"))]
        BackendChoice::Gpu => Err(ScreenError::GpuDisabled),
        #[cfg(not(feature = "gpu"))]
        BackendChoice::Auto => Ok(Box::new(cpu::CpuScreen::new())),
    }
}

/// CPU orientation rate per thread, sets/s: the low end of `examples/orientation_throughput` on the
/// 2-core development machine (6–10 M sets/s with both threads).
const CPU_SETS_PER_S_PER_THREAD: f64 = 3.0e6;

/// What starting a GPU backend costs before it screens anything: loading Vulkan, the drivers and
/// compiling the kernels (≈ 40 ms measured on the development machine, even when only lavapipe exists).
const GPU_START_S: f64 = 0.04;

/// Whether the CPU screens `sets` sets before a GPU backend could even start, at the rate above times
/// the rayon threads: then `Auto` takes the CPU without touching Vulkan.
pub fn cpu_is_faster_for(sets: u64) -> bool {
    let rate = CPU_SETS_PER_S_PER_THREAD * rayon::current_num_threads() as f64;
    sets as f64 / rate <= GPU_START_S
}

/// [`pick_backend`] for a screen of `sets` sets: `Auto` on small work is the CPU, decided by
/// [`cpu_is_faster_for`] before any GPU library is loaded.
pub fn pick_backend_for(kind: BackendChoice, sets: u64) -> Result<Box<dyn OrientationScreen + Send>, ScreenError> {
    if kind == BackendChoice::Auto && cpu_is_faster_for(sets) {
        return Ok(Box::new(cpu::CpuScreen::new()));
    }
    pick_backend(kind)
}

/// Receives survivors chunk by chunk (ascending); `Break` stops the screen.
pub type Sink<'a> = dyn FnMut(&[FaceSet]) -> ControlFlow<()> + 'a;

/// Progress callback: (sets examined so far, total sets), called after every chunk.
pub type Progress = Box<dyn FnMut(u64, u64) + Send>;

/// One orientation-screening backend.
pub trait OrientationScreen {
    /// Backend name for reports, e.g. "cpu" or "gpu (NVIDIA H100)".
    fn name(&self) -> String;
    /// Installs a progress callback for the following screens.
    fn set_progress(&mut self, progress: Progress);
    /// The device this backend runs on, for a best-first search's bound pass (`None`: the CPU).
    #[cfg(feature = "gpu")]
    fn device(&self) -> Option<&std::sync::Arc<gpu::GpuContext>> {
        None
    }
    /// Screens all C(n,4) sets of `normals` (inward unit normals, face order).
    fn screen(
        &mut self,
        normals: &[Vec3],
        friction: &Friction,
        sink: &mut Sink<'_>,
    ) -> Result<ScreenStats, ScreenError>;
}

/// Convenience: all survivors in one vector.
pub fn collect_survivors(
    screen: &mut dyn OrientationScreen,
    normals: &[Vec3],
    friction: &Friction,
) -> Result<(Vec<FaceSet>, ScreenStats), ScreenError> {
    let mut all = Vec::new();
    let stats = screen.screen(normals, friction, &mut |chunk: &[FaceSet]| {
        all.extend_from_slice(chunk);
        ControlFlow::Continue(())
    })?;
    Ok((all, stats))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_takes_the_cpu_for_small_work_and_leaves_large_work_to_the_probe() {
        // the 14-face cuboctahedron: 1 001 sets, far below what the CPU screens in a GPU's start-up time
        assert!(cpu_is_faster_for(1001));
        assert_eq!(pick_backend_for(BackendChoice::Auto, 1001).unwrap().name(), "cpu");
        // C(320, 4) ≈ 4.3e8 sets: minutes on the CPU, so a GPU is worth probing for
        assert!(!cpu_is_faster_for(crate::combin::set_count(320)));
        // an explicit choice is never overridden
        assert_eq!(pick_backend_for(BackendChoice::Cpu, u64::MAX).unwrap().name(), "cpu");
    }
}
