//! Orientation throughput measurement, shared by `benches/orientation.rs` and
//! `examples/orientation_throughput.rs`.

use super::{FaceSet, OrientationScreen};
use crate::combin::set_count;
use crate::core::Friction;
use crate::geom::Vec3;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Inward unit normals of the truncated icosahedron (32 faces): the 12 pentagons point along the
/// icosahedron's vertices, the 20 hexagons along the dodecahedron's.
pub fn truncated_icosahedron_normals() -> Vec<Vec3> {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut out = Vec::new();
    let cyclic = |v: [f64; 3]| [[v[0], v[1], v[2]], [v[1], v[2], v[0]], [v[2], v[0], v[1]]];
    for (a, b) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        for c in cyclic([0.0, a, b * phi]) {
            out.push(-Vec3::from(c).normalize());
        }
        for c in cyclic([0.0, a / phi, b * phi]) {
            out.push(-Vec3::from(c).normalize());
        }
    }
    for s in 0..8 {
        let sign = |bit: u32| if s & (1 << bit) != 0 { -1.0 } else { 1.0 };
        out.push(-Vec3::new(sign(0), sign(1), sign(2)).normalize());
    }
    out
}

/// One timed screen.
#[derive(Clone, Debug)]
pub struct Measurement {
    /// Name of the screen that ran.
    pub backend: String,
    /// Faces of the object.
    pub faces: usize,
    /// C(n, 4).
    pub sets: u64,
    /// Sets actually screened (less than `sets` when stopped at the budget).
    pub examined: u64,
    /// Sets that passed the orientation screen.
    pub survivors: u64,
    /// Wall time of the screen.
    pub seconds: f64,
}

impl Measurement {
    /// Examined sets per second.
    pub fn sets_per_second(&self) -> f64 {
        self.examined as f64 / self.seconds
    }
}

/// Screens `normals` until at least `max_sets` sets were examined (whole chunks) and times it.
/// Installs its own progress callback on `screen` to know where to stop.
pub fn measure(
    screen: &mut dyn OrientationScreen,
    normals: &[Vec3],
    fr: &Friction,
    max_sets: u64,
) -> Result<Measurement, super::ScreenError> {
    let examined = Arc::new(AtomicU64::new(0));
    let seen = examined.clone();
    screen.set_progress(Box::new(move |done, _| seen.store(done, Ordering::Relaxed)));
    let mut survivors = 0u64;
    let t = Instant::now();
    let stats = screen.screen(normals, fr, &mut |chunk: &[FaceSet]| {
        survivors += chunk.len() as u64;
        if examined.load(Ordering::Relaxed) >= max_sets {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    })?;
    Ok(Measurement {
        backend: screen.name(),
        faces: normals.len(),
        sets: set_count(normals.len()),
        examined: stats.examined,
        survivors,
        seconds: t.elapsed().as_secs_f64(),
    })
}

/// Markdown table of measurements.
pub fn throughput_report(rows: &[(String, Measurement)]) -> String {
    let mut s = String::from(
        "| object | faces | sets | screened | backend | seconds | sets/s |\n|---|---|---|---|---|---|---|\n",
    );
    for (object, m) in rows {
        s += &format!(
            "| {object} | {} | {} | {} | {} | {:.3} | {:.3e} |\n",
            m.faces,
            m.sets,
            m.examined,
            m.backend,
            m.seconds,
            m.sets_per_second()
        );
    }
    s
}
