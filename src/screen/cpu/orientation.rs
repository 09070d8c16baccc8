//! The CPU screen (the twin of `shader/orientation.wgsl`): rank chunks in parallel with rayon. Each
//! set goes through the f32 prefilter of [`super::hull`] (certain fails are dropped) and everything else is decided by the exact f64 test.

use super::hull::{certifies, class_of, classify_set, hint_of, to_f32, triple_certificate, CLASS_FAIL, V3};
use crate::combin::{next_set, set_count, unrank_set};
use crate::core::Friction;
use crate::geom::Vec3;
use crate::orientation::{passes_delta_hinted, triple_passes};
use crate::screen::{FaceSet, OrientationScreen, Progress, ScreenError, ScreenStats, Sink};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Sets per parallel task; large enough to amortise scheduling, small enough to stream.
const TASK: u64 = 1 << 16;
/// Tasks per chunk handed to the sink: a chunk is 2^20 sets, at most 16 MiB of survivors, and its
/// position phase a few seconds at most, so a stop request (Ctrl-C in Python, checked between chunks)
/// is answered soon.
const TASKS_PER_CHUNK: u64 = 16;

/// The orientation screen on the CPU threads (rayon).
#[derive(Default)]
pub struct CpuScreen {
    progress: Option<Progress>,
}

impl CpuScreen {
    /// A screen with no progress display.
    pub fn new() -> CpuScreen {
        CpuScreen::default()
    }
}

impl OrientationScreen for CpuScreen {
    fn name(&self) -> String {
        "cpu".to_string()
    }

    fn set_progress(&mut self, progress: Progress) {
        self.progress = Some(progress);
    }

    fn screen(
        &mut self,
        normals: &[Vec3],
        friction: &Friction,
        sink: &mut Sink<'_>,
    ) -> Result<ScreenStats, ScreenError> {
        let n = normals.len();
        if n < 4 {
            return Err(ScreenError::TooFewFaces(n));
        }
        let n32 = to_f32(normals);
        let total = set_count(n);
        let mut stats = ScreenStats::default();
        let chunk = TASK * TASKS_PER_CHUNK;
        let mut start = 0u64;
        while start < total {
            let end = (start + chunk).min(total);
            let tasks: Vec<(u64, u64)> = (start..end)
                .step_by(TASK as usize)
                .map(|s| (s, (s + TASK).min(end)))
                .collect();
            let parts: Vec<(Vec<FaceSet>, u64)> = tasks
                .par_iter()
                .map(|&(s, e)| {
                    let mut out = Vec::new();
                    let rechecked = screen_range(normals, &n32, friction, s, e, &mut out);
                    (out, rechecked)
                })
                .collect();
            let mut survivors = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
            for (part, rechecked) in parts {
                survivors.extend_from_slice(&part);
                stats.rechecked += rechecked;
            }
            stats.examined += end - start;
            stats.survivors += survivors.len() as u64;
            if let Some(progress) = self.progress.as_mut() {
                progress(stats.examined, total);
            }
            if let ControlFlow::Break(()) = sink(&survivors) {
                break;
            }
            start = end;
        }
        Ok(stats)
    }
}

/// Appends the survivors among ranks `start..end` to `out`, ascending; returns how many sets were
/// decided in f64 (not dropped by the f32 certificates). `n32` is `normals` rounded to f32 ([`to_f32`]).
///
/// Sets are walked in runs sharing their first three faces abc: when a candidate of abc alone is below
/// sin α ([`triple_passes`]) the whole run passes; otherwise one f32 certificate for abc often
/// certifies the fourth face with a single dot product, and the rest go through [`classify_set`]
/// and the f64 test.
pub fn screen_range(
    normals: &[Vec3],
    n32: &[V3],
    friction: &Friction,
    start: u64,
    end: u64,
    out: &mut Vec<FaceSet>,
) -> u64 {
    let n = normals.len();
    let s32 = friction.sin_alpha as f32;
    let mut set = unrank_set(n, start);
    let mut rank = start;
    let mut rechecked = 0;
    while rank < end {
        let [a, b, c, d0] = set;
        let run = ((n - d0) as u64).min(end - rank) as usize;
        let (a32, b32, c32) = (a as u32, b as u32, c as u32);
        if triple_passes(&[normals[a], normals[b], normals[c], normals[c]], friction) {
            out.extend((d0..d0 + run).map(|d| [a32, b32, c32, d as u32]));
            rechecked += run as u64;
        } else {
            let cert = triple_certificate(n32[a], n32[b], n32[c], s32);
            for d in d0..d0 + run {
                if cert.is_some_and(|(m, thr)| certifies(m, thr, n32[d])) {
                    continue;
                }
                let word = classify_set(&[n32[a], n32[b], n32[c], n32[d]], s32);
                if class_of(word) != CLASS_FAIL {
                    rechecked += 1;
                    if passes_delta_hinted(
                        &[normals[a], normals[b], normals[c], normals[d]],
                        friction,
                        hint_of(word),
                    ) {
                        out.push([a32, b32, c32, d as u32]);
                    }
                }
            }
        }
        rank += run as u64;
        if rank < end {
            set[3] = d0 + run - 1;
            next_set(n, &mut set);
        }
    }
    rechecked
}

/// f64 decision of sets that arrive sorted (the GPU survivors): runs sharing three faces reuse one
/// [`triple_passes`] answer.
#[derive(Default)]
pub struct TripleMemo {
    key: Option<[u32; 3]>,
    passes: bool,
}

impl TripleMemo {
    /// `passes_delta` of `set`, trying sub-simplex `hint` first.
    pub fn passes(&mut self, normals: &[Vec3], friction: &Friction, set: FaceSet, hint: u32) -> bool {
        let q = set.map(|i| normals[i as usize]);
        let key = [set[0], set[1], set[2]];
        if self.key != Some(key) {
            self.key = Some(key);
            self.passes = triple_passes(&q, friction);
        }
        self.passes || passes_delta_hinted(&q, friction, hint)
    }
}
