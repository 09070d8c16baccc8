//! Exact best-first search for the top-N face sets, for objects with hundreds of faces where
//! screening all C(N, 4) sets is out of reach.
//!
//! Q = q1·q2·q3 is normalised by maxima over *every* valid set (paper §5), so the search runs four
//! bounded searches, each over sets in descending order of an admissible bound (`stream`):
//! 1. V_cmax: the largest hull volume of a valid set (bound: Steiner, `bounds::VolumeBound`);
//! 2. d_cmax: the largest hull-centroid distance of a valid set (`bounds::DistanceBound`);
//! 3. whether some valid set has d_c below d_cmax by more than the length tolerance (else q1 = 1,
//!    as in [`crate::quality::Normalizers::of_all`]);
//! 4. the top N by Q, with q1 and q2 exact from the hull before the force directions and the LP are
//!    computed, and q3 ≤ 1/(3·0.333).
//!
//! A search stops as soon as the next bound cannot beat what it has, so every reported value equals
//! the exhaustive one, with the ranking's ties (Q on a 1e-9 grid, then face ids) intact. Memory is the
//! current batch of candidates, never the valid sets.

pub(crate) mod bounds;
mod clusters;
mod control;
mod evaluator;
mod filter;
mod input;
#[cfg(feature = "gpu")]
mod gpu;
pub(crate) mod stream;

use crate::core::tolerance::QUALITY_GRID;
use crate::core::FaceSet;
pub use crate::core::SearchCounts;
use crate::position::PositionSolver;
use crate::quality::ValidSet;
use crate::quality::{inradius, Normalizers, Quality, SetShape, R_E_MAX};
use bounds::{DistanceBound, NearBound, Prep, QualityBound, VolumeBound, Q3_MAX};
use clusters::{ClusterVolumes, FINE_CLUSTERS};
use filter::Bound;
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};
use stream::{Stopped, Stream, StreamStats};

pub use control::{Control, Interrupted, Stage, Status};
use evaluator::{scan, scan_batches, Evaluator, Sweeper};
pub use input::SearchInput;

impl SearchCounts {
    fn add_stream(&mut self, s: &StreamStats) {
        self.pruned_by_pair += s.pruned_pairs;
        self.pruned_by_triple += s.pruned_triples;
        self.pruned_by_set += s.pruned_sets;
        self.pruned_by_orientation += s.pruned_orientation;
        self.pruned_by_gpu += s.pruned_filter;
        self.bounded += s.bounded;
        self.passes += s.passes;
    }
}

/// Per-set costs behind [`estimated_seconds`], measured on this project's 2-core machine (wall time
/// over C(N, 4)): the best-first search ~0.6 µs (icosphere_2, 320 faces: 259 s for 429 M sets;
/// pybullet's random objects of 100–124 faces 0.3–0.6 µs), the exhaustive screen ~2.5 µs
/// (icosphere_1: 3.9 s for 1.58 M sets).
const BEST_FIRST_S_PER_SET: f64 = 0.6e-6;
const EXHAUSTIVE_S_PER_SET: f64 = 2.5e-6;

/// A rough forecast of a plan's search time from its set count alone: how much the bounds prune
/// varies by orders of magnitude between objects, so it is a scale, not a promise.
pub fn estimated_seconds(faces: usize, exhaustive: bool) -> f64 {
    let per_set = if exhaustive {
        EXHAUSTIVE_S_PER_SET
    } else {
        BEST_FIRST_S_PER_SET
    };
    crate::combin::set_count(faces) as f64 * per_set
}

/// The best sets with their exact qualities, best first.
pub struct SearchOutcome {
    /// The top sets and their Q, best first.
    pub ranked: Vec<(ValidSet, Quality)>,
    /// `None` when no set is valid.
    pub normalizers: Option<Normalizers>,
    /// What the search did.
    pub counts: SearchCounts,
    /// Where the bound pass ran: "cpu", or "gpu (adapter)" when the GPU's filtered the sets first.
    pub backend: String,
}

/// First batch sizes: the volume and quality searches usually end within their first few dozen
/// candidates. The distance searches have no pruning above the set level, so each pass walks every
/// set: d_cmax takes one batch, whose sets are the likeliest to raise its floor (a sweep from the
/// volume search's seed alone met twice the sets on some objects), then sweeps; the spread search
/// (3) goes best first throughout, and a large batch saves it passes.
const K_VOLUME: usize = 1024;
const K_DISTANCE_MAX: usize = 1 << 13;
const K_DISTANCE: usize = 1 << 16;
const K_QUALITY: usize = 1024;

/// Per-face bound data of `planner`'s object, with the GPU's bound pass when `ctl` has a device.
fn prep_of(planner: &dyn SearchInput, ctl: &Control<'_>) -> Prep {
    #[cfg_attr(not(feature = "gpu"), allow(unused_mut))]
    let mut prep = Prep::new(
        planner.faces(),
        planner.normals(),
        planner.friction().sin_alpha,
        planner.center_of_mass(),
        planner.bbox_diagonal(),
    );
    #[cfg(feature = "gpu")]
    if let Some(ctx) = ctl.gpu {
        match gpu::GpuFilter::new(ctx, &prep, planner.normals(), planner.friction()) {
            Ok(filter) => prep.filter = Some(Box::new(filter)),
            Err(e) => eprintln!("warning: the GPU cannot take the bound pass ({e}); the CPU bounds every set"),
        }
    }
    #[cfg(not(feature = "gpu"))]
    let _ = ctl;
    prep
}

/// The exact normalisers (searches 1–3), `None` when no set is valid; d_cmax's best-first batch
/// and the cluster table's refinement as `tuning` says.
fn find_normalizers(
    ev: &Evaluator<'_, '_>,
    prep: &mut Prep,
    ctl: &Control<'_>,
    tuning: &Tuning,
    counts: &mut SearchCounts,
) -> Result<Option<Normalizers>, Stopped> {
    let length_tol = ev.length_tol;
    // Valid sets met on the way, with their hulls: they seed the later searches' thresholds.
    let mut known: Vec<(f64, crate::geom::Vec3)> = Vec::new();

    // Past `fine_first_faces` faces (objects that plan on approximate faces unless told not to) the
    // searches grow millions of hulls with the first table alone (panda collision hulls: 2.9–9.7 M),
    // and the finer one cuts them most when the V_cmax search has it too (hand 5.4 M → 0.6 M). Not
    // under a deadline: its seconds pay back over the whole search, and a budget that ends sooner
    // should end with the best sets found, not in the build.
    let planner = ev.planner;
    let n = planner.faces().len();
    let most = ClusterVolumes::size(n, tuning.fine_clusters);
    let refine = |prep: &mut Prep, m: usize| -> Result<(), Stopped> {
        let table = ClusterVolumes::build(planner.faces(), planner.bbox_diagonal(), m, ctl.stop).ok_or(Stopped)?;
        prep.refine_clusters(table);
        Ok(())
    };
    if ctl.deadline.is_none() && n > tuning.fine_first_faces && most > prep.cluster_count() {
        refine(prep, most)?;
    }
    // 1. V_cmax, seeded with nothing; 2. d_cmax, seeded with the valid sets the first one met.
    let volume = VolumeBound(prep);
    let v_max = largest_valid(
        ev,
        ctl,
        Stage::VolumeMax,
        Stream::new(prep, &volume, K_VOLUME, true),
        0.0,
        &mut known,
        counts,
        |v, _| v,
        |v, _| ev.volume_at_most(v),
    )?;
    if known.is_empty() {
        return Ok(None);
    }
    // Below that, a search that grew many hulls is followed by searches that grow more (4–26× as
    // many on pybullet 074 and panda link6): a finer cluster table, whose tighter V_c (and so d_c and
    // Q) bounds cut the grown hulls by 5–60 % (icosphere_2 to link6), pays for itself up to a few
    // times the first search's hulls.
    let budget = ev
        .grown
        .load(Ordering::Relaxed)
        .saturating_mul(tuning.fine_hulls_per_grown);
    let fine = (prep.cluster_count() + 1..=most)
        .take_while(|&m| ClusterVolumes::cost(m) <= budget)
        .last();
    if let Some(m) = fine {
        refine(prep, m)?;
    }
    counts.clusters = prep.cluster_count() as u64;
    let prep = &*prep;
    let seed = known.iter().map(|(_, g)| ev.dc(g)).fold(0.0, f64::max);
    let above_set = |c: &SearchCounts| c.pruned_by_pair + c.pruned_by_triple;
    let before = above_set(counts);
    let distance = DistanceBound(prep);
    let dc_max = largest_valid(
        ev,
        ctl,
        Stage::DistanceMax,
        Stream::new(prep, &distance, tuning.distance, true),
        seed,
        &mut known,
        counts,
        |_, g| ev.dc(g),
        |v, g| ev.distance_at_most(v, g),
    )?;

    // 3. Is some valid set nearer to c_m than d_cmax − tol?
    let below = dc_max - length_tol;
    let mut dc_flat = !(dc_max > length_tol) || !known.iter().any(|(_, g)| ev.dc(g) < below);
    if dc_flat && dc_max > length_tol {
        let near = NearBound { prep, length_tol };
        let floor = Cell::new(-below);
        let mut s = Stream::new(prep, &near, K_DISTANCE, true);
        scan(
            &mut s,
            ctl,
            Stage::DistanceSpread,
            &floor,
            |solver, e, _| {
                let (_, g) = ev.hull(&e.set);
                ev.dc(&g) < below && ev.valid(solver, &e.set).is_some()
            },
            |_, found| {
                if found {
                    dc_flat = false;
                    floor.set(f64::INFINITY);
                }
            },
        )?;
        counts.add_stream(&s.stats);
    }
    counts.pruned_by_extent += above_set(counts) - before;
    Ok(Some(Normalizers {
        dc_max,
        v_max,
        dc_flat,
        length_tol,
    }))
}

/// The largest `score` (of a hull's volume and centroid) over the valid sets whose stream bound
/// reaches `seed`, or `seed`: one best-first batch raises the floor, then a sweep gives each set's
/// score first from its grown hull (`at_most` bounds the exact score from it), then from the exact
/// hull, and tests validity only where that reaches the floor. Valid sets met go to `known`.
#[allow(clippy::too_many_arguments)]
fn largest_valid<B: Bound>(
    ev: &Evaluator<'_, '_>,
    ctl: &Control<'_>,
    stage: Stage,
    mut s: Stream<'_, B>,
    seed: f64,
    known: &mut Vec<(f64, crate::geom::Vec3)>,
    counts: &mut SearchCounts,
    score: impl Fn(f64, &crate::geom::Vec3) -> f64 + Sync,
    at_most: impl Fn(f64, &crate::geom::Vec3) -> f64 + Sync,
) -> Result<f64, Stopped> {
    let star = Cell::new(seed);
    let found = std::cell::RefCell::new(known);
    let add = |v: f64, g: crate::geom::Vec3| {
        found.borrow_mut().push((v, g));
        star.set(star.get().max(score(v, &g)));
    };
    scan_batches(
        &mut s,
        ctl,
        stage,
        &star,
        1,
        |solver, e, f| {
            let (v, g) = ev.hull(&e.set);
            (v, g, score(v, &g) >= f && ev.valid(solver, &e.set).is_some())
        },
        |_, (v, g, valid)| {
            if valid {
                add(v, g);
            }
        },
    )?;
    s.sweep(
        star.get(),
        ctl.stop,
        || (Sweeper::default(), Vec::new()),
        |(w, met), e, f| {
            let grown = ev.grown_hull(w, &e.set);
            if grown.is_some_and(|(v, g)| at_most(v, &g) < f) {
                return f64::NEG_INFINITY;
            }
            // a grown hull is the set's exact hull (`faces_hull` grows it the same way)
            let (v, g) = grown.unwrap_or_else(|| ev.hull(&e.set));
            let x = score(v, &g);
            if x >= f && ev.valid(&mut w.solver, &e.set).is_some() {
                met.push((v, g));
                return x;
            }
            f64::NEG_INFINITY
        },
        |walks, stats| {
            for (_, met) in walks {
                for (v, g) in met {
                    add(v, g);
                }
            }
            report_sweep(ctl, stage, stats, ev);
            star.get()
        },
    )?;
    counts.add_stream(&s.stats);
    Ok(star.get())
}

/// The set's exact quality, or `None` when it is not valid or its Q is surely below `floor`: q1 and
/// q2 exact from the hull (or at most `q12`, when the caller bounded them already) with q3 at most
/// its bound, then q3 exact from the force directions, all before the position LP.
fn exact_quality(
    ev: &Evaluator<'_, '_>,
    quality: &QualityBound<'_>,
    solver: &mut PositionSolver,
    set: &FaceSet,
    floor: f64,
    q12: Option<f64>,
) -> Option<(ValidSet, Quality)> {
    let norm = &quality.norm;
    let mut hull = None;
    let q12 = match q12 {
        Some(q) => q,
        None => {
            let (v, g) = *hull.insert(ev.hull(set));
            quality.q12_at_most(ev.dc(&g), v)
        }
    };
    if q12 * Q3_MAX < floor {
        return None;
    }
    let d = ev.valid_gated(solver, set, |d| q12 * inradius(&d.forces) / R_E_MAX >= floor)?;
    let (v, g) = hull.unwrap_or_else(|| ev.hull(set));
    let shape = SetShape {
        hull_volume: v,
        hull_centroid: g,
        inradius: inradius(&d.forces),
    };
    let q = norm.quality(&shape, &ev.planner.center_of_mass());
    Some((
        ValidSet {
            faces: *set,
            directions: d,
            shape,
        },
        q,
    ))
}

/// The `top` best valid sets of `planner`'s object, exactly as the exhaustive ranking orders them; or,
/// when `ctl.deadline` passes first, the best found by then (`counts.exact: false`, with an upper
/// bound on the Q of every set not evaluated once the normalisers are known, and no sets before).
pub fn best_sets(planner: &dyn SearchInput, top: usize, ctl: &Control<'_>) -> Result<SearchOutcome, Interrupted> {
    let Some(deadline) = ctl.deadline else {
        return best_sets_tuned(planner, top, ctl, TUNING);
    };
    // one flag the walks watch, raised by the user's or by the clock
    let halt = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let outcome = std::thread::scope(|scope| {
        scope.spawn(|| {
            while !done.load(Ordering::Relaxed) {
                let asked = ctl.stop.is_some_and(|s| s.load(Ordering::Relaxed));
                if asked || std::time::Instant::now() >= deadline {
                    halt.store(true, Ordering::Relaxed);
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        });
        let inner = Control {
            stop: Some(&halt),
            ..*ctl
        };
        let outcome = best_sets_tuned(planner, top, &inner, TUNING);
        done.store(true, Ordering::Relaxed);
        outcome
    });
    if ctl.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
        return Err(Interrupted);
    }
    Ok(outcome.unwrap_or_else(|Interrupted| {
        // the clock ended one of the first three searches: Q is not defined yet
        let counts = SearchCounts {
            exact: false,
            ..SearchCounts::default()
        };
        SearchOutcome {
            ranked: Vec::new(),
            normalizers: None,
            counts,
            backend: "cpu".to_string(),
        }
    }))
}

/// Best-first batches before the sweeps of the d_cmax and top-N searches, and when the V_c bound's
/// cluster table is refined.
#[derive(Clone, Copy)]
struct Tuning {
    /// d_cmax's one batch.
    distance: usize,
    /// The top-N search's: the first raises the floor within a few dozen sets, the second brings it
    /// near its final value on the slow pybullet objects (a sweep from a low floor sent twice the
    /// sets to the exact tests).
    top: [usize; 2],
    /// The finer cluster table's clusters at most; the faces above which it is built before the
    /// V_cmax search (without a deadline); else the hulls it may cost per hull that search grew: the
    /// largest table within both joins the first for the later searches.
    fine_clusters: usize,
    fine_first_faces: usize,
    fine_hulls_per_grown: u64,
}

const TUNING: Tuning = Tuning {
    distance: K_DISTANCE_MAX,
    top: [1024, 1 << 16],
    fine_clusters: FINE_CLUSTERS,
    fine_first_faces: crate::core::APPROXIMATE_ABOVE,
    fine_hulls_per_grown: 4,
};

/// [`best_sets`] with the given tuning (tests make its batches tiny, so that the sweeps do the work).
fn best_sets_tuned(
    planner: &dyn SearchInput,
    top: usize,
    ctl: &Control<'_>,
    tuning: Tuning,
) -> Result<SearchOutcome, Interrupted> {
    best_sets_on(planner, &mut prep_of(planner, ctl), top, ctl, tuning)
}

/// [`best_sets_tuned`] with the bound data (and filter) `prep` of `planner`'s object.
fn best_sets_on(
    planner: &dyn SearchInput,
    prep: &mut Prep,
    top: usize,
    ctl: &Control<'_>,
    tuning: Tuning,
) -> Result<SearchOutcome, Interrupted> {
    let ev = Evaluator::new(planner);
    let mut counts = SearchCounts::default();
    let Some(norm) = find_normalizers(&ev, prep, ctl, &tuning, &mut counts)? else {
        ev.counts(&mut counts);
        return Ok(SearchOutcome {
            ranked: Vec::new(),
            normalizers: None,
            counts,
            backend: prep.backend(),
        });
    };

    // 4. The top N by Q; nothing asks for its hulls and verdicts again. The first batch goes best
    // first, which raises the floor fast; the rest is swept once in the tree's order.
    let quality = QualityBound { prep, norm };
    ev.keep.store(false, Ordering::Relaxed);
    let floor = Cell::new(0.0);
    let best = std::cell::RefCell::new(TopSets::new(top));
    let mut s = Stream::new(prep, &quality, tuning.top[0].max(top), true);
    let mut exact = true;
    if top > 0 {
        let mut search = || -> Result<(), Stopped> {
            let add = |found: Option<(ValidSet, Quality)>| {
                if let Some((v, q)) = found {
                    if let Some(f) = best.borrow_mut().insert(v, q) {
                        floor.set(f);
                    }
                }
            };
            for k in tuning.top.map(|k| k.max(top)) {
                s.set_batch(k);
                scan_batches(
                    &mut s,
                    ctl,
                    Stage::TopSets,
                    &floor,
                    1,
                    |solver, e, f| exact_quality(&ev, &quality, solver, &e.set, f, None),
                    |_, r| add(r),
                )?;
            }
            s.sweep(
                floor.get(),
                ctl.stop,
                || (Sweeper::default(), TopSets::new(top)),
                |(w, best), e, f| {
                    let found = swept_quality(&ev, &quality, w, &e.set, f);
                    found.and_then(|(v, q)| best.insert(v, q)).unwrap_or(f64::NEG_INFINITY)
                },
                |walks, stats| {
                    for (_, found) in walks {
                        for (_, v, q) in found.best {
                            add(Some((v, q)));
                        }
                    }
                    report_sweep(ctl, Stage::TopSets, stats, &ev);
                    floor.get()
                },
            )?;
            Ok(())
        };
        // stopped here (by the clock, or the user: the caller tells which), the best found so far
        exact = search().is_ok();
    }
    counts.add_stream(&s.stats);
    ev.counts(&mut counts);
    if !exact {
        counts.exact = false;
        counts.upper_bound = Some(s.unseen_bound());
    }
    Ok(SearchOutcome {
        ranked: best.into_inner().best.into_iter().map(|(_, v, q)| (v, q)).collect(),
        normalizers: Some(norm),
        counts,
        backend: prep.backend(),
    })
}

/// The best `top` valid sets met so far, in the ranking's order, with their Q keys.
struct TopSets {
    top: usize,
    best: Vec<(i64, ValidSet, Quality)>,
}

impl TopSets {
    fn new(top: usize) -> TopSets {
        TopSets {
            top,
            best: Vec::with_capacity(top + 1),
        }
    }

    /// Adds a valid set; once `top` are known, the floor below which a bound cannot reach the N-th key.
    fn insert(&mut self, v: ValidSet, q: Quality) -> Option<f64> {
        let key = crate::quality::quality_key(q.q);
        let pos = self
            .best
            .partition_point(|(k, b, _)| ranks_before((*k, &b.faces), (key, &v.faces)));
        if pos < self.top {
            self.best.insert(pos, (key, v, q));
            self.best.truncate(self.top);
        }
        (self.top > 0 && self.best.len() == self.top).then(|| self.best[self.top - 1].2.q - QUALITY_GRID)
    }
}

/// Progress of a sweep (it reports between blocks of first faces).
fn report_sweep(ctl: &Control<'_>, stage: Stage, stats: &StreamStats, ev: &Evaluator<'_, '_>) {
    if let Some(report) = ctl.progress {
        report(&Status {
            stage,
            passes: stats.passes + 1,
            bounded: stats.bounded,
            evaluated: ev.hulls.load(Ordering::Relaxed),
        });
    }
}

/// [`exact_quality`] of a set met by a sweep, with q1·q2 bounded from its grown hull first.
fn swept_quality(
    ev: &Evaluator<'_, '_>,
    quality: &QualityBound<'_>,
    w: &mut Sweeper,
    set: &FaceSet,
    floor: f64,
) -> Option<(ValidSet, Quality)> {
    let v_max = quality.norm.v_max;
    let q12 = ev
        .grown_hull(w, set)
        .filter(|_| v_max > 0.0)
        .map(|(v, g)| quality.q12_at_most(ev.distance_at_least(v, &g), ev.volume_at_most(v).min(v_max)));
    exact_quality(ev, quality, &mut w.solver, set, floor, q12)
}

/// Whether the ranking puts (key `a.0`, faces `a.1`) before `b`: a higher Q key, then smaller faces.
fn ranks_before(a: (i64, &FaceSet), b: (i64, &FaceSet)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && a.1 < b.1)
}

/// A set's place among all valid sets.
#[derive(Clone, Debug)]
pub struct SetRank {
    /// Q of the set and its factors.
    pub quality: Quality,
    /// 1 for the best set, as the exhaustive ranking numbers them.
    pub rank: u64,
    /// What the search did.
    pub counts: SearchCounts,
}

/// The rank and quality of `set` (face ids ascending) among all valid sets, `None` when it is not
/// valid: its Q exactly, then the valid sets ranking before it, counted by a search over the sets
/// whose bound reaches its Q (never the full position phase on every set).
pub fn rank_of(planner: &dyn SearchInput, set: &FaceSet, ctl: &Control<'_>) -> Result<Option<SetRank>, Interrupted> {
    let mut prep = prep_of(planner, ctl);
    let ev = Evaluator::new(planner);
    let mut counts = SearchCounts::default();
    let Some(norm) = find_normalizers(&ev, &mut prep, ctl, &TUNING, &mut counts)? else {
        return Ok(None);
    };
    ev.keep.store(false, Ordering::Relaxed);
    let quality = QualityBound { prep: &prep, norm };
    let Some((_, q)) = exact_quality(&ev, &quality, &mut PositionSolver::new(), set, f64::NEG_INFINITY, None) else {
        return Ok(None);
    };
    let key = crate::quality::quality_key(q.q);
    // a set below this floor has a lower key; the floor is known, so one sweep does it all
    let floor = q.q - QUALITY_GRID;
    let mut before = 0u64;
    let mut s = Stream::new(&prep, &quality, K_QUALITY, true);
    s.sweep(
        floor,
        ctl.stop,
        || (Sweeper::default(), 0u64),
        |(w, n), e, f| {
            let found = swept_quality(&ev, &quality, w, &e.set, f);
            if found.is_some_and(|(_, q)| ranks_before((crate::quality::quality_key(q.q), &e.set), (key, set))) {
                *n += 1;
            }
            f64::NEG_INFINITY
        },
        |walks, stats| {
            before += walks.iter().map(|(_, n)| n).sum::<u64>();
            report_sweep(ctl, Stage::TopSets, stats, &ev);
            floor
        },
    )?;
    counts.add_stream(&s.stats);
    ev.counts(&mut counts);
    Ok(Some(SetRank {
        quality: q,
        rank: before + 1,
        counts,
    }))
}

#[cfg(test)]
mod tests {
    use super::bounds::{DistanceBound, NearBound, QualityBound, VolumeBound};
    use super::filter::Bound;
    use super::*;
    use crate::plan::{Object, PlanOptions, Planner};
    use crate::quality::faces_hull;
    use crate::screen::cpu::CpuScreen;
    use std::collections::HashMap;
    use std::path::Path;

    fn object(name: &str) -> Object {
        Object::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes").join(name)).expect("mesh")
    }

    fn planner_at(obj: &Object, mu: f64) -> Planner<'_> {
        Planner::new(
            obj,
            PlanOptions {
                friction: crate::core::Friction::new(mu).expect("a valid μ"),
                ..PlanOptions::default()
            },
        )
        .unwrap()
    }

    /// Every bound, at every depth, is at least the exact value of every set below it; at the set
    /// level also where a threshold at the exact value lets a cheaper bound end it early.
    fn assert_admissible(name: &str, mu: f64) {
        let obj = object(name);
        let planner = planner_at(&obj, mu);
        let com = planner.frame.center_of_mass;
        let tol = planner.length_tolerance();
        let outcome = planner.screen(&mut CpuScreen::new()).unwrap();
        let valid = outcome.valid.unwrap();
        let shapes: Vec<SetShape> = valid.iter().map(|v| v.shape).collect();
        let norm = Normalizers::of_all(&shapes, &com, tol);
        let prep = prep_of(&planner, &Control::default());
        let (vb, db, nb, qb) = (
            VolumeBound(&prep),
            DistanceBound(&prep),
            NearBound {
                prep: &prep,
                length_tol: tol,
            },
            QualityBound { prep: &prep, norm },
        );
        let q_of: HashMap<FaceSet, Quality> = valid.iter().map(|v| (v.faces, norm.quality(&v.shape, &com))).collect();
        let n = obj.faces.len();
        for i in 0..n {
            for j in i + 1..n {
                let (pv, pq, pd, pn) = (vb.pair(i, j), qb.pair(i, j), db.pair(i, j), -nb.pair(i, j));
                for k in j + 1..n {
                    let ((tv, t1), (tq, t2), (td, t3), (tn, t4)) = (
                        vb.triple(i, j, k),
                        qb.triple(i, j, k),
                        db.triple(i, j, k),
                        nb.triple(i, j, k),
                    );
                    for l in k + 1..n {
                        let set = [i as u32, j as u32, k as u32, l as u32];
                        let (v, g) = faces_hull(set.map(|f| &obj.faces[f as usize].vertices[..]));
                        let d = (g - com).norm();
                        let sv = vb.set(&t1, l, f64::NEG_INFINITY);
                        assert!(
                            v <= sv && v <= tv && v <= pv && v <= vb.set(&t1, l, v),
                            "{name} {set:?} V {v} set {sv} triple {tv} pair {pv}"
                        );
                        let sd = db.set(&t3, l, f64::NEG_INFINITY);
                        assert!(
                            d <= sd && d <= td && d <= pd && d <= db.set(&t3, l, d),
                            "{name} {set:?} d_c {d} > bound: set {sd} triple {td} pair {pd}"
                        );
                        let minus_d = if d < tol { 0.0 } else { -d };
                        assert!(nb.set(&t4, l, minus_d) >= minus_d, "{name} {set:?} d_c {d} early");
                        let near = -nb.set(&t4, l, f64::NEG_INFINITY);
                        for lower in [near, -tn, pn] {
                            assert!(
                                lower <= d.max(tol),
                                "{name} {set:?} d_c {d} < lower bound {lower} (set {near})"
                            );
                        }
                        if let Some(&Quality { q, .. }) = q_of.get(&set) {
                            let sq = qb.set(&t2, l, f64::NEG_INFINITY);
                            assert!(
                                q <= sq && q <= tq && q <= pq && q <= qb.set(&t2, l, q),
                                "{name} μ {mu} {set:?} Q {q} set {sq} triple {tq} pair {pq}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn bounds_are_admissible_on_every_set() {
        for name in [
            "tetrakis_hexahedron.obj",
            "l_bracket.obj",
            "plate_with_hole.obj",
            "icosphere_1.obj",
        ] {
            for mu in [0.2, 0.36, 0.8] {
                assert_admissible(name, mu);
            }
        }
    }

    #[test]
    fn rank_of_equals_the_exhaustive_rank_and_quality() {
        for (name, mu) in [
            ("tetrakis_hexahedron.obj", 0.36),
            ("l_bracket.obj", 0.2),
            ("plate_with_hole.obj", 0.8),
        ] {
            let obj = object(name);
            let planner = planner_at(&obj, mu);
            let ranked = planner.best_sets(&planner.screen(&mut CpuScreen::new()).unwrap(), usize::MAX);
            assert!(ranked.len() > 3, "{name}");
            for s in [0, 1, ranked.len() / 2, ranked.len() - 1].map(|k| &ranked[k]) {
                let set = s.faces.map(|f| f as u32);
                let r = rank_of(&planner, &set, &Control::default())
                    .unwrap()
                    .expect("a valid set");
                let q = r.quality;
                assert_eq!(
                    (r.rank as usize, q.q, q.q1, q.q2, q.q3),
                    (s.rank, s.quality, s.q1, s.q2, s.q3),
                    "{name} μ {mu} {set:?}"
                );
            }
            let valid: std::collections::HashSet<[usize; 4]> = ranked.iter().map(|s| s.faces).collect();
            let n = obj.faces.len() as u32;
            let invalid = (0..n)
                .flat_map(|i| {
                    (i + 1..n).flat_map(move |j| (j + 1..n).flat_map(move |k| (k + 1..n).map(move |l| [i, j, k, l])))
                })
                .find(|s| !valid.contains(&s.map(|f| f as usize)))
                .expect("an invalid set");
            assert!(
                rank_of(&planner, &invalid, &Control::default()).unwrap().is_none(),
                "{name} {invalid:?}"
            );
        }
    }

    /// A set's faces, Q and q1–q3.
    type Ranked = ([usize; 4], f64, f64, f64, f64);

    /// The exhaustive screen's and ranking's top 10.
    fn exhaustive_top(planner: &Planner<'_>) -> Vec<Ranked> {
        let ranked = planner.best_sets(&planner.screen(&mut CpuScreen::new()).unwrap(), 10);
        ranked.iter().map(|s| (s.faces, s.quality, s.q1, s.q2, s.q3)).collect()
    }

    /// A search's top sets.
    fn found_top(found: &SearchOutcome) -> Vec<Ranked> {
        let faces = |v: &ValidSet| v.faces.map(|f| f as usize);
        found
            .ranked
            .iter()
            .map(|(v, q)| (faces(v), q.q, q.q1, q.q2, q.q3))
            .collect()
    }

    /// Warm-up batches so small that the sweeps do the work.
    const TINY: Tuning = Tuning {
        distance: 1,
        top: [1, 1],
        ..TUNING
    };

    /// With tiny warm-up batches, the sweeps find nearly every set: the result must still be the
    /// exhaustive top N, ties and all.
    #[test]
    fn the_sweep_from_a_low_floor_finds_the_exhaustive_top_sets() {
        for (name, mu) in [
            ("tetrakis_hexahedron.obj", 0.36),
            ("l_bracket.obj", 0.2),
            ("plate_with_hole.obj", 0.8),
            ("icosphere_1.obj", 0.36),
        ] {
            let obj = object(name);
            let planner = planner_at(&obj, mu);
            let swept = best_sets_tuned(&planner, 10, &Control::default(), TINY).unwrap();
            assert!(swept.counts.grown_hulls > 0, "{name}: the sweep ran");
            assert_eq!(found_top(&swept), exhaustive_top(&planner), "{name} μ {mu}");
        }
    }

    /// A filter that keeps what the f64 set bounds and the f32 orientation certificate keep (the
    /// GPU's bound pass keeps more), and fails every `fail_every`-th request.
    struct ExactFilter {
        prep: Prep,
        fail_every: usize,
        requests: std::sync::atomic::AtomicUsize,
    }

    impl filter::SetFilter for ExactFilter {
        fn name(&self) -> String {
            "cpu (exact filter)".to_string()
        }

        fn survivors(
            &self,
            mode: &filter::FilterMode,
            floor: f64,
            ranks: std::ops::Range<u64>,
        ) -> Option<Vec<FaceSet>> {
            use crate::screen::cpu::hull::{class_of, classify_set, CLASS_FAIL};
            if self.requests.fetch_add(1, Ordering::Relaxed) % self.fail_every == self.fail_every - 1 {
                return None;
            }
            let p = &self.prep;
            let mut set = crate::combin::unrank_set(p.n, ranks.start);
            let mut out = Vec::new();
            for _ in ranks {
                let f32_normals = set.map(|f| p.n32[f]);
                if class_of(classify_set(&f32_normals, p.sin_alpha32)) != CLASS_FAIL
                    && !(bounds::set_bound(p, mode, set, floor) < floor)
                {
                    out.push(set.map(|f| f as u32));
                }
                crate::combin::next_set(p.n, &mut set);
            }
            Some(out)
        }
    }

    /// A search that refines the cluster table (here from 8 clusters to n/2, whatever the hull
    /// counts), after V_cmax or before it, finds the exhaustive top sets with the finer table.
    #[test]
    fn a_refined_cluster_table_finds_the_exhaustive_top_sets() {
        for (name, mu) in [("icosphere_1.obj", 0.36), ("l_bracket.obj", 0.2)] {
            let obj = object(name);
            let planner = planner_at(&obj, mu);
            let want = exhaustive_top(&planner);
            // each way alone: after V_cmax whatever its hulls, or before it and never after
            for (fine_first_faces, fine_hulls_per_grown) in [(usize::MAX, u64::MAX), (0, 0)] {
                let mut prep = prep_of(&planner, &Control::default());
                prep.set_first_clusters(ClusterVolumes::new(&obj.faces, planner.bbox_diagonal(), 8));
                let n = obj.faces.len();
                let tuning = Tuning {
                    fine_clusters: n / 2,
                    fine_first_faces,
                    fine_hulls_per_grown,
                    ..TINY
                };
                let found = best_sets_on(&planner, &mut prep, 10, &Control::default(), tuning).unwrap();
                assert_eq!(found.counts.clusters, (n / 2) as u64, "{name}: the table was refined");
                assert_eq!(found_top(&found), want, "{name} μ {mu} first above {fine_first_faces}");
            }
        }
    }

    /// With a filter in front, the walks bound only what it lists, and the answer is the unfiltered
    /// one, also where some requests fail and the walk bounds those sets itself.
    #[test]
    fn filtered_walks_find_the_exhaustive_top_sets() {
        for (name, mu) in [
            ("tetrakis_hexahedron.obj", 0.36),
            ("l_bracket.obj", 0.2),
            ("icosphere_1.obj", 0.36),
        ] {
            let obj = object(name);
            let planner = planner_at(&obj, mu);
            let want = exhaustive_top(&planner);
            for (tuning, fail_every) in [(TUNING, usize::MAX), (TINY, 3)] {
                let mut prep = prep_of(&planner, &Control::default());
                prep.filter = Some(Box::new(ExactFilter {
                    prep: prep_of(&planner, &Control::default()),
                    fail_every,
                    requests: Default::default(),
                }));
                let found = best_sets_on(&planner, &mut prep, 10, &Control::default(), tuning).unwrap();
                assert!(found.counts.pruned_by_gpu > 0, "{name}: the filter dropped sets");
                assert_eq!(found_top(&found), want, "{name} μ {mu} fail_every {fail_every}");
            }
        }
    }

    #[test]
    fn normalizers_equal_the_exhaustive_ones() {
        for name in ["tetrakis_hexahedron.obj", "icosphere_1.obj", "l_bracket.obj"] {
            let obj = object(name);
            let planner = Planner::new(&obj, PlanOptions::default()).unwrap();
            let com = planner.frame.center_of_mass;
            let valid = planner.screen(&mut CpuScreen::new()).unwrap().valid.unwrap();
            let shapes: Vec<SetShape> = valid.iter().map(|v| v.shape).collect();
            let exhaustive = Normalizers::of_all(&shapes, &com, planner.length_tolerance());
            for tuning in [TUNING, TINY] {
                let found = best_sets_tuned(&planner, 10, &Control::default(), tuning)
                    .unwrap()
                    .normalizers
                    .unwrap();
                assert_eq!(found, exhaustive, "{name}");
            }
        }
    }
}
