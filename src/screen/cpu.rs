//! The CPU screen: rank chunks in parallel with rayon, each set decided by the exact f64 test.

use super::{FaceSet, OrientationScreen, ScreenError, ScreenStats, Sink};
use crate::combin::{next_set, set_count, unrank_set};
use crate::geom::Vec3;
use crate::orientation::{passes_delta, Friction};
use rayon::prelude::*;
use std::ops::ControlFlow;

/// Sets per parallel task; large enough to amortise scheduling, small enough to stream.
const TASK: u64 = 1 << 14;
/// Tasks per chunk handed to the sink.
const TASKS_PER_CHUNK: u64 = 64;

#[derive(Default, Debug, Clone)]
pub struct CpuScreen;

impl OrientationScreen for CpuScreen {
    fn name(&self) -> String {
        "cpu".to_string()
    }

    fn screen(&mut self, normals: &[Vec3], friction: &Friction, sink: &mut Sink<'_>) -> Result<ScreenStats, ScreenError> {
        let n = normals.len();
        if n < 4 {
            return Err(ScreenError::TooFewFaces(n));
        }
        let total = set_count(n);
        let mut stats = ScreenStats::default();
        let chunk = TASK * TASKS_PER_CHUNK;
        let mut start = 0u64;
        while start < total {
            let end = (start + chunk).min(total);
            let tasks: Vec<(u64, u64)> =
                (start..end).step_by(TASK as usize).map(|s| (s, (s + TASK).min(end))).collect();
            let parts: Vec<Vec<FaceSet>> =
                tasks.par_iter().map(|&(s, e)| screen_range(normals, friction, s, e)).collect();
            let survivors: Vec<FaceSet> = parts.concat();
            stats.examined += end - start;
            stats.survivors += survivors.len() as u64;
            if let ControlFlow::Break(()) = sink(&survivors) {
                break;
            }
            start = end;
        }
        Ok(stats)
    }
}

/// Survivors among ranks `start..end`, ascending.
pub fn screen_range(normals: &[Vec3], friction: &Friction, start: u64, end: u64) -> Vec<FaceSet> {
    let n = normals.len();
    let mut set = unrank_set(n, start);
    let mut out = Vec::new();
    for _ in start..end {
        let q = [normals[set[0]], normals[set[1]], normals[set[2]], normals[set[3]]];
        if passes_delta(&q, friction) {
            out.push(set.map(|i| i as u32));
        }
        next_set(n, &mut set);
    }
    out
}
