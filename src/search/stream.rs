//! Face sets in descending order of an upper bound, a batch at a time, without ever holding more than
//! a batch: each pass walks the sets as a tree (face pairs, then triples, then the fourth face),
//! cuts every subtree whose bound is below what still matters, and keeps the best `k` leaves in
//! bounded heaps. The next pass resumes strictly after the last entry handed out.

use super::bounds::Prep;
use super::filter::{Bound, FilterMode, SetFilter};
use crate::combin::{binomial, rank_set, set_count};
use crate::core::FaceSet;
use crate::screen::cpu::hull::{certifies, class_of, classify_set, triple_certificate, CLASS_FAIL};
use rayon::prelude::*;
use std::cmp::{Ordering, Reverse};
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};

/// Sets per request to a [`SetFilter`]: consecutive face pairs of one first face are asked for
/// together up to this many sets (one dispatch's worth; at most 64 MB of survivors per walk).
const FILTER_SETS: u64 = 1 << 22;

/// The survivors of a [`SetFilter`] for consecutive face pairs of one first face, as a walk uses them.
#[derive(Default)]
struct Listed {
    sets: Vec<FaceSet>,
    /// Next unread entry of `sets`.
    at: usize,
    /// Second faces below this have been asked for.
    until: usize,
    /// Whether the last request failed (its pairs are bounded set by set).
    failed: bool,
}

/// A set with its bound. Ordered by priority: a larger bound first, then smaller face ids (the
/// ranking's tie rule), so that a stream hands out ties in the order the ranking needs them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Entry {
    pub ub: f64,
    pub set: FaceSet,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.ub.total_cmp(&o.ub).then_with(|| o.set.cmp(&self.set))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// What a stream's passes did, summed over passes: sets cut with their pair, with their triple, by
/// their own bound, by the f32 orientation certificate, and sets whose own bound was computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct StreamStats {
    pub pruned_pairs: u64,
    pub pruned_triples: u64,
    pub pruned_sets: u64,
    pub pruned_orientation: u64,
    /// Sets a [`SetFilter`] left out.
    pub pruned_filter: u64,
    pub bounded: u64,
    pub passes: u64,
}

impl StreamStats {
    fn add(&mut self, o: &StreamStats) {
        self.pruned_pairs += o.pruned_pairs;
        self.pruned_triples += o.pruned_triples;
        self.pruned_sets += o.pruned_sets;
        self.pruned_orientation += o.pruned_orientation;
        self.pruned_filter += o.pruned_filter;
        self.bounded += o.bounded;
    }
}

/// First faces walked in parallel between two merges of their leaves.
const BLOCK: usize = 8;
/// The batch after the first: with BLOCK it bounds a pass's leaves to 9 · 2^20 (about 230 MB; far
/// fewer in practice, a first face's subtree rarely holding many).
const K_MAX: usize = 1 << 20;

pub(crate) struct Stream<'a, B: Bound> {
    prep: &'a Prep,
    bound: &'a B,
    /// Whether sets the f32 orientation certificate rejects are left out (they can never be valid).
    orientation: bool,
    k: usize,
    cursor: Option<Entry>,
    /// The bound of the first entry of the last batch not yet evaluated (`scan_batches` keeps it).
    pub(crate) pending: Option<f64>,
    /// First faces below this one have been swept: none of their sets is left.
    swept_until: usize,
    exhausted: bool,
    pub stats: StreamStats,
}

/// The search was stopped from outside (Ctrl-C, a time limit).
#[derive(Debug)]
pub(crate) struct Stopped;

impl<'a, B: Bound> Stream<'a, B> {
    pub fn new(prep: &'a Prep, bound: &'a B, k: usize, orientation: bool) -> Self {
        Stream {
            prep,
            bound,
            orientation,
            k: k.max(1),
            cursor: None,
            pending: None,
            swept_until: 0,
            exhausted: false,
            stats: StreamStats::default(),
        }
    }

    /// An upper bound on the bound of every set not yet handed to an evaluation: the first of the
    /// last batch that was not evaluated, or else the last one handed out (the stream goes in
    /// descending order of bound); infinite before the first batch.
    pub fn unseen_bound(&self) -> f64 {
        self.pending.or(self.cursor.map(|c| c.ub)).unwrap_or(f64::INFINITY)
    }

    /// Sets the size of the next batches.
    pub fn set_batch(&mut self, k: usize) {
        self.k = k.max(1);
    }

    /// The next at most `k` entries after the last one handed out whose bound is ≥ `floor`, best
    /// first; empty once no such set is left. Calls after the first take [`K_MAX`]: a search that
    /// needs more than one batch usually needs many, and each pass walks every set above the floor
    /// (measured on pybullet objects: a third fewer bounds computed than growing k fourfold).
    pub fn next_batch(&mut self, floor: f64, stop: Option<&AtomicBool>) -> Result<Vec<Entry>, Stopped> {
        if self.exhausted {
            return Ok(Vec::new());
        }
        let n = self.prep.n;
        let k = self.k;
        let cursor = self.cursor;
        let stopped = AtomicBool::new(false);
        // First faces in blocks: each first face's subtree is cut with its own heap and the floor
        // the blocks before it raised, and the best k so far are kept between blocks. So what a pass
        // does (and reports) does not depend on scheduling, and it holds at most (BLOCK + 1)·k leaves.
        let mut all: Vec<Entry> = Vec::new();
        let mut block_floor = floor;
        let firsts: Vec<usize> = (0..n.saturating_sub(3)).collect();
        for block in firsts.chunks(BLOCK) {
            let locals: Vec<(Vec<Entry>, StreamStats)> = block
                .par_iter()
                .with_max_len(1)
                .map(|&i| {
                    let mut heap = BinaryHeap::new();
                    let mut stats = StreamStats::default();
                    let done = self.walk(i, cursor, block_floor, stop, &mut stats, |e, _| {
                        heap.push(Reverse(e));
                        if heap.len() > k {
                            heap.pop();
                        }
                        if heap.len() == k {
                            heap.peek().expect("full heap").0.ub
                        } else {
                            f64::NEG_INFINITY
                        }
                    });
                    if !done {
                        stopped.store(true, AtomicOrdering::Relaxed);
                    }
                    (heap.into_iter().map(|Reverse(e)| e).collect(), stats)
                })
                .collect();
            if stopped.load(AtomicOrdering::Relaxed) {
                return Err(Stopped);
            }
            for (entries, stats) in locals {
                all.extend(entries);
                self.stats.add(&stats);
            }
            if all.len() >= k {
                all.select_nth_unstable_by(k - 1, |a, b| b.cmp(a));
                all.truncate(k);
                block_floor = block_floor.max(all[k - 1].ub);
            }
        }
        self.stats.passes += 1;
        all.sort_unstable_by(|a, b| b.cmp(a));
        // Fewer than k leaves means no heap ever filled, so nothing was cut but by `floor`.
        self.exhausted = all.len() < k;
        self.cursor = all.last().copied().or(self.cursor);
        self.pending = None;
        self.k = self.k.max(K_MAX);
        Ok(all)
    }

    /// Every remaining set (after the last one handed out) whose bound reaches the floor, each given
    /// once to `leaf` as the walk meets it, in the tree's order: no batches, no sorting, no second
    /// walk. For a search whose floor has settled, where the order of the rest saves no work, and
    /// where the sets of one triple come one after another (`leaf` may reuse what they share).
    ///
    /// First faces go in blocks of [`BLOCK`], walked in parallel, each with its own state from
    /// `state`; a walk cuts with the floor its block started with, raised to what `leaf` returns
    /// (from what the walk found itself), and after each block `merge` takes the walks' states in
    /// first-face order and returns the new floor. So what a sweep does and reports does not depend
    /// on scheduling.
    pub fn sweep<S: Send>(
        &mut self,
        floor: f64,
        stop: Option<&AtomicBool>,
        state: impl Fn() -> S + Sync,
        leaf: impl Fn(&mut S, &Entry, f64) -> f64 + Sync,
        mut merge: impl FnMut(Vec<S>, &StreamStats) -> f64,
    ) -> Result<(), Stopped> {
        if self.exhausted {
            return Ok(());
        }
        let cursor = self.cursor;
        let mut floor = floor;
        let firsts: Vec<usize> = (0..self.prep.n.saturating_sub(3)).collect();
        for block in firsts.chunks(BLOCK) {
            let walks: Vec<Option<(S, StreamStats)>> = block
                .par_iter()
                .with_max_len(1)
                .map(|&i| {
                    let mut s = state();
                    let mut stats = StreamStats::default();
                    let done = self.walk(i, cursor, floor, stop, &mut stats, |e, threshold| {
                        leaf(&mut s, &e, threshold)
                    });
                    done.then_some((s, stats))
                })
                .collect();
            let mut states = Vec::with_capacity(walks.len());
            for walk in walks {
                let (s, stats) = walk.ok_or(Stopped)?;
                self.stats.add(&stats);
                states.push(s);
            }
            floor = floor.max(merge(states, &self.stats));
            self.swept_until = block.last().map_or(self.swept_until, |&i| i + 1);
        }
        self.stats.passes += 1;
        self.exhausted = true;
        Ok(())
    }

    /// One first face's subtree: gives each leaf that beats the threshold (the floor, raised to what
    /// `sink` returns) to `sink` with that threshold. `false` when `stop` was set (checked per triple).
    /// With a [`SetFilter`] in `prep` and a bound that has a twin there, the sets of each face pair
    /// come from the filter (asked with the threshold of the time, which only rises), so the leaves
    /// and thresholds are the unfiltered walk's: the filter only spares it bounding the sets it drops.
    fn walk(
        &self,
        i: usize,
        cursor: Option<Entry>,
        floor: f64,
        stop: Option<&AtomicBool>,
        stats: &mut StreamStats,
        mut sink: impl FnMut(Entry, f64) -> f64,
    ) -> bool {
        let n = self.prep.n;
        // the filter drops certain orientation failures, which only an orientation stream may
        let filter = (self.prep.filter.as_deref().filter(|_| self.orientation)).zip(self.bound.filter_mode());
        let mut listed = Listed::default();
        let mut threshold = floor;
        for j in i + 1..n - 2 {
            // Each depth's bound is capped by its parent's, so leaves come out in the order of the
            // bounds the cuts use (a cut subtree never holds a leaf above the threshold).
            let pb = self.bound.pair(i, j);
            let below = binomial((n - 1 - j) as u64, 2);
            if pb < threshold {
                stats.pruned_pairs += below;
                continue;
            }
            let mut walk = Triples {
                stream: self,
                i,
                j,
                pb,
                cursor,
                stats: &mut *stats,
                threshold: &mut threshold,
            };
            let pair = filter.and_then(|(f, mode)| {
                if j >= listed.until {
                    listed = Self::request(f, &mode, *walk.threshold, n, i, j);
                }
                (!listed.failed).then(|| listed.pair(j))
            });
            let done = match pair {
                None => (j + 1..n - 1).all(|kk| walk.triple(kk, kk + 1..n, stop, &mut sink)),
                Some(sets) => {
                    walk.stats.pruned_filter += below - sets.len() as u64;
                    sets.chunk_by(|a, b| a[2] == b[2])
                        .all(|t| walk.triple(t[0][2] as usize, t.iter().map(|s| s[3] as usize), stop, &mut sink))
                }
            };
            if !done {
                return false;
            }
        }
        true
    }

    /// The filter's survivors for the pairs of first face `i` from second face `j` on, up to
    /// [`FILTER_SETS`] sets (at least one pair).
    fn request(f: &dyn SetFilter, mode: &FilterMode, threshold: f64, n: usize, i: usize, j: usize) -> Listed {
        let mut until = j;
        let mut count = 0;
        while until < n - 2 && (until == j || count + binomial((n - 1 - until) as u64, 2) <= FILTER_SETS) {
            count += binomial((n - 1 - until) as u64, 2);
            until += 1;
        }
        let start = rank_set(n, [i, j, j + 1, j + 2]);
        let end = if until < n - 2 {
            rank_set(n, [i, until, until + 1, until + 2])
        } else if i + 4 < n {
            rank_set(n, [i + 1, i + 2, i + 3, i + 4])
        } else {
            set_count(n)
        };
        match f.survivors(mode, threshold, start..end) {
            Some(sets) => Listed {
                sets,
                at: 0,
                until,
                failed: false,
            },
            None => Listed {
                until,
                failed: true,
                ..Listed::default()
            },
        }
    }
}

impl Listed {
    /// The listed sets of second face `j` (those of pairs skipped before it are passed over).
    fn pair(&mut self, j: usize) -> &[FaceSet] {
        let j = j as u32;
        let rest = &self.sets[self.at..];
        let from = self.at + rest.partition_point(|s| s[1] < j);
        let to = from + self.sets[from..].partition_point(|s| s[1] == j);
        self.at = to;
        &self.sets[from..to]
    }
}

/// A walk's place at one face pair (i, j) with bound `pb`: it bounds the triples below.
struct Triples<'w, 's, 'a, B: Bound> {
    stream: &'s Stream<'a, B>,
    i: usize,
    j: usize,
    pb: f64,
    cursor: Option<Entry>,
    stats: &'w mut StreamStats,
    threshold: &'w mut f64,
}

impl<B: Bound> Triples<'_, '_, '_, B> {
    /// Triple (i, j, kk) with the fourth faces `ls` (ascending): each leaf that beats the threshold
    /// goes to `sink`. `false` when `stop` was set.
    fn triple(
        &mut self,
        kk: usize,
        ls: impl ExactSizeIterator<Item = usize>,
        stop: Option<&AtomicBool>,
        sink: &mut impl FnMut(Entry, f64) -> f64,
    ) -> bool {
        let (p, bound, i, j) = (self.stream.prep, self.stream.bound, self.i, self.j);
        let s32 = p.sin_alpha32;
        if stop.is_some_and(|s| s.load(AtomicOrdering::Relaxed)) {
            return false;
        }
        let (tb, t) = bound.triple(i, j, kk);
        let tb = tb.min(self.pb);
        if tb < *self.threshold {
            self.stats.pruned_triples += ls.len() as u64;
            return true;
        }
        let orientation = self.stream.orientation;
        let cert = if orientation {
            triple_certificate(p.n32[i], p.n32[j], p.n32[kk], s32)
        } else {
            None
        };
        for l in ls {
            if cert.is_some_and(|(m, c)| certifies(m, c, p.n32[l])) {
                self.stats.pruned_orientation += 1;
                continue;
            }
            self.stats.bounded += 1;
            let ub = bound.set(&t, l, *self.threshold);
            let ub = if ub.is_nan() { tb } else { ub.min(tb) };
            if ub < *self.threshold {
                self.stats.pruned_sets += 1;
                continue;
            }
            if orientation && class_of(classify_set(&[p.n32[i], p.n32[j], p.n32[kk], p.n32[l]], s32)) == CLASS_FAIL {
                self.stats.pruned_orientation += 1;
                continue;
            }
            let e = Entry {
                ub,
                set: [i as u32, j as u32, kk as u32, l as u32],
            };
            if self.cursor.is_some_and(|c| e >= c) {
                continue; // handed out by an earlier pass
            }
            *self.threshold = self.threshold.max(sink(e, *self.threshold));
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entries_order_by_bound_then_smaller_faces_first() {
        let a = Entry {
            ub: 1.0,
            set: [0, 1, 2, 3],
        };
        let b = Entry {
            ub: 1.0,
            set: [0, 1, 2, 4],
        };
        let c = Entry {
            ub: 2.0,
            set: [5, 6, 7, 8],
        };
        assert!(c > a && a > b);
    }
}
