//! The exact per-set work the four searches share (hulls, and each set's validity decided once), and
//! the best-first walk that hands a stream's candidates to it in parallel.

use super::control::{Control, Stage, Status};
use super::filter::Bound;
use super::input::SearchInput;
use super::stream::{Entry, Stopped, Stream};
use crate::core::tolerance::{HULL_BOUND_WIDENING, REL_MARGIN};
use crate::core::{FaceSet, SearchCounts};
use crate::orientation::{passes_delta, ForceDirections};
use crate::position::PositionSolver;
use crate::quality::{centroid_distance, faces_hull, SetShape, TripleHulls};
use rayon::prelude::*;
use std::cell::Cell;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::RwLock;

/// Hulls (and verdicts) kept for the later searches, each about 80 bytes (200 for a verdict) with the
/// map's overhead: a bound on the memory that trades it for recomputation on large objects.
pub(super) const HULL_CACHE: usize = 1 << 20;

/// Candidates evaluated in parallel at a time: few at first, so a rising threshold skips work soon,
/// then more while the floor stays put (each parallel step has a fixed cost).
pub(super) const EVAL_CHUNK: usize = 32;
pub(super) const EVAL_CHUNK_MAX: usize = 4096;

/// The exact per-set work, shared by the four searches: hulls, and the validity of each set decided
/// once (orientation δ test, force directions, position LP — what the exhaustive screen decides).
pub(super) struct Evaluator<'p, 'a> {
    pub(super) planner: &'p (dyn SearchInput + 'a),
    /// Verdicts and hulls of the first three searches, up to [`HULL_CACHE`] of each: the last search
    /// reuses them, and only reads, since nothing asks for its own again.
    pub(super) validity: RwLock<HashMap<FaceSet, Option<ForceDirections>>>,
    pub(super) hull_cache: RwLock<HashMap<FaceSet, (f64, crate::geom::Vec3)>>,
    pub(super) keep: AtomicBool,
    pub(super) length_tol: f64,
    /// diagonal³ and diagonal⁴ of the object's bounding box, for the grown hulls' margins.
    pub(super) d3: f64,
    pub(super) d4: f64,
    pub(super) hulls: AtomicU64,
    pub(super) grown: AtomicU64,
    pub(super) tests: AtomicU64,
    pub(super) valid: AtomicU64,
}

impl Evaluator<'_, '_> {
    pub(super) fn new<'p, 'a>(planner: &'p (dyn SearchInput + 'a)) -> Evaluator<'p, 'a> {
        Evaluator {
            planner,
            validity: RwLock::new(HashMap::new()),
            hull_cache: RwLock::new(HashMap::new()),
            keep: AtomicBool::new(true),
            length_tol: planner.length_tolerance(),
            d3: planner.bbox_diagonal().powi(3),
            d4: planner.bbox_diagonal().powi(4),
            hulls: AtomicU64::new(0),
            grown: AtomicU64::new(0),
            tests: AtomicU64::new(0),
            valid: AtomicU64::new(0),
        }
    }

    /// d_c of a hull centroid `g`, rounded as q1 rounds it.
    pub(super) fn dc(&self, g: &crate::geom::Vec3) -> f64 {
        let shape = SetShape {
            hull_volume: 0.0,
            hull_centroid: *g,
            inradius: 0.0,
        };
        centroid_distance(&shape, &self.planner.center_of_mass(), self.length_tol)
    }

    pub(super) fn hull(&self, set: &FaceSet) -> (f64, crate::geom::Vec3) {
        self.hulls.fetch_add(1, Ordering::Relaxed);
        if let Some(h) = self.hull_cache.read().expect("hull cache").get(set) {
            return *h;
        }
        let h = faces_hull(set.map(|i| &self.planner.faces()[i as usize].vertices[..]));
        if self.keep.load(Ordering::Relaxed) {
            let mut cache = self.hull_cache.write().expect("hull cache");
            if cache.len() < HULL_CACHE {
                cache.insert(*set, h);
            }
        }
        h
    }

    pub(super) fn valid(&self, solver: &mut PositionSolver, set: &FaceSet) -> Option<ForceDirections> {
        self.valid_gated(solver, set, |_| true)
    }

    /// [`Self::valid`], except that a set whose force directions `gate` refuses is not valid for the
    /// caller and goes no further (no LP; not counted as a position test, never cached).
    pub(super) fn valid_gated(
        &self,
        solver: &mut PositionSolver,
        set: &FaceSet,
        gate: impl FnOnce(&ForceDirections) -> bool,
    ) -> Option<ForceDirections> {
        if let Some(v) = self.validity.read().expect("validity cache").get(set) {
            return v.filter(gate);
        }
        let n = set.map(|i| self.planner.normals()[i as usize]);
        if !passes_delta(&n, self.planner.friction()) {
            self.tests.fetch_add(1, Ordering::Relaxed);
            self.remember(set, None);
            return None;
        }
        let mut refused = false;
        let mut gate = Some(gate);
        let v = self.planner.position_gated(solver, set, &mut |d| {
            refused = !gate.take().expect("the position phase asks its gate once")(d);
            !refused
        });
        if refused {
            return None;
        }
        self.tests.fetch_add(1, Ordering::Relaxed);
        if v.is_some() {
            self.valid.fetch_add(1, Ordering::Relaxed);
        }
        self.remember(set, v);
        v
    }

    pub(super) fn remember(&self, set: &FaceSet, v: Option<ForceDirections>) {
        if self.keep.load(Ordering::Relaxed) {
            let mut cache = self.validity.write().expect("validity cache");
            if cache.len() < HULL_CACHE {
                cache.insert(*set, v);
            }
        }
    }

    /// V_c and the hull centroid of `set`, exactly as [`faces_hull`] gives them, from the hull of its
    /// first three faces (kept in `w` for the next sets of the same triple: a sweep meets them one
    /// after another), at a third of the cost of a fresh one. `None` where that hull is flat or the
    /// fast insertion failed (then `faces_hull` takes all the points at once).
    pub(super) fn grown_hull(&self, w: &mut Sweeper, set: &FaceSet) -> Option<(f64, crate::geom::Vec3)> {
        let faces = self.planner.faces();
        self.grown.fetch_add(1, Ordering::Relaxed);
        w.hulls
            .grown(*set, set.map(|i| &faces[i as usize].vertices[..]))
            .filter(|(v, _)| *v > 0.0)
    }

    /// At least the exact V_c of a set whose grown hull has volume `v`: rounding moves a volume by far
    /// less than [`HULL_BOUND_WIDENING`] of it plus [`REL_MARGIN`]·diagonal³.
    pub(super) fn volume_at_most(&self, v: f64) -> f64 {
        v * (1.0 + HULL_BOUND_WIDENING) + REL_MARGIN * self.d3
    }

    /// At most the exact d_c of a set whose grown hull has volume `v` > 0 and centroid `g`: rounding
    /// moves the centroid by far less than [`REL_MARGIN`]·diagonal⁴/V.
    pub(super) fn distance_at_least(&self, v: f64, g: &crate::geom::Vec3) -> f64 {
        ((g - self.planner.center_of_mass()).norm() - REL_MARGIN * self.d4 / v).max(0.0)
    }

    /// At least the exact d_c of a set whose grown hull has volume `v` > 0 and centroid `g`.
    pub(super) fn distance_at_most(&self, v: f64, g: &crate::geom::Vec3) -> f64 {
        (g - self.planner.center_of_mass()).norm() + REL_MARGIN * self.d4 / v
    }

    pub(super) fn counts(&self, counts: &mut SearchCounts) {
        counts.hulls = self.hulls.load(Ordering::Relaxed);
        counts.grown_hulls = self.grown.load(Ordering::Relaxed);
        counts.position_tests = self.tests.load(Ordering::Relaxed);
        counts.valid_seen = self.valid.load(Ordering::Relaxed);
    }
}

/// Walks `stream` best first, evaluating candidates in parallel with `eval` (given the floor at the
/// time) and handing results in order to `apply`, until the next bound is below `floor` (which
/// `apply` may raise) or the stream is exhausted.
pub(super) fn scan<B: Bound, T: Send>(
    stream: &mut Stream<'_, B>,
    ctl: &Control<'_>,
    stage: Stage,
    floor: &Cell<f64>,
    eval: impl Fn(&mut PositionSolver, &Entry, f64) -> T + Sync,
    apply: impl FnMut(&Entry, T),
) -> Result<(), Stopped> {
    scan_batches(stream, ctl, stage, floor, usize::MAX, eval, apply)
}

/// [`scan`] over at most `batches` of the stream's batches.
pub(super) fn scan_batches<B: Bound, T: Send>(
    stream: &mut Stream<'_, B>,
    ctl: &Control<'_>,
    stage: Stage,
    floor: &Cell<f64>,
    batches: usize,
    eval: impl Fn(&mut PositionSolver, &Entry, f64) -> T + Sync,
    mut apply: impl FnMut(&Entry, T),
) -> Result<(), Stopped> {
    let stop = ctl.stop;
    let mut evaluated = 0u64;
    for _ in 0..batches {
        let batch = stream.next_batch(floor.get(), stop)?;
        if batch.is_empty() {
            return Ok(());
        }
        let mut size = EVAL_CHUNK;
        let mut rest = &batch[..];
        while !rest.is_empty() {
            let (chunk, tail) = rest.split_at(size.min(rest.len()));
            rest = tail;
            if chunk[0].ub < floor.get() {
                return Ok(());
            }
            stream.pending = Some(chunk[0].ub);
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Err(Stopped);
            }
            if let Some(report) = ctl.progress {
                report(&Status {
                    stage,
                    passes: stream.stats.passes,
                    bounded: stream.stats.bounded,
                    evaluated,
                });
            }
            evaluated += chunk.len() as u64;
            let f = floor.get();
            let results: Vec<T> = chunk
                .par_iter()
                .map_init(PositionSolver::new, |s, e| eval(s, e, f))
                .collect();
            for (e, r) in chunk.iter().zip(results) {
                if e.ub < floor.get() {
                    return Ok(());
                }
                apply(e, r);
            }
            stream.pending = rest.first().map(|e| e.ub);
            size = if floor.get() > f {
                EVAL_CHUNK
            } else {
                (size * 2).min(EVAL_CHUNK_MAX)
            };
        }
    }
    Ok(())
}

/// What the sets of one triple share in a walk of a sweep: its faces' hull, and the scratch space.
#[derive(Default)]
pub(super) struct Sweeper {
    pub(super) solver: PositionSolver,
    /// The current triple's hull.
    pub(super) hulls: TripleHulls,
}
