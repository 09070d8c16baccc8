//! What the best-first search did, in the report's `counts.search`: the search (`crate::search`)
//! fills it and the report (`crate::report`) carries it, so it lives below both.

use serde::{Deserialize, Serialize};

/// What the search did, for the report's `counts.search` (sums over the four searches).
#[derive(Serialize, Deserialize, Clone, Debug, PartialEq)]
pub struct SearchCounts {
    /// Sets left out with their face pair's bound, their triple's, or their own.
    pub pruned_by_pair: u64,
    /// Sets left out with their face triple's bound.
    pub pruned_by_triple: u64,
    /// Sets left out with their own bound.
    pub pruned_by_set: u64,
    /// Sets the f32 orientation certificate rejected (they fail the orientation test for sure).
    pub pruned_by_orientation: u64,
    /// Sets the GPU's bound pass left out (f32 bounds below the floor, or certain orientation
    /// failures): the CPU never bounded them, so they are in no other count.
    #[serde(default)]
    pub pruned_by_gpu: u64,
    /// Of `pruned_by_pair` and `pruned_by_triple`, the sets the d_c searches (d_cmax and the spread
    /// below it) cut there: the only bounds they have above the set level are the Minkowski–Radon
    /// ones from a pair's or triple's extent.
    #[serde(default)]
    pub pruned_by_extent: u64,
    /// Clusters of the finest table of exact cluster hulls the V_c bound used in the last searches:
    /// the first table's (at most 48), or those of a finer one (at most 100, its bounds taken with the
    /// first's minimum) built before the V_cmax search on objects of more than 150 faces searched
    /// without a budget, or after a V_cmax search that grew at least a quarter of its hulls.
    #[serde(default)]
    pub clusters: u64,
    /// Sets whose own bound was computed.
    pub bounded: u64,
    /// Exact hulls (V_c, d_c) the searches asked for (some are reused from a cache).
    pub hulls: u64,
    /// Hulls grown from the hull of a set's first three faces (shared by the sets of that triple):
    /// the last search's filter before the exact hull.
    pub grown_hulls: u64,
    /// Sets whose orientation test, force directions and position LP ran (each set at most once).
    pub position_tests: u64,
    /// Valid sets among the position tests.
    pub valid_seen: u64,
    /// Passes over the set tree.
    pub passes: u64,
    /// `false` when the search's time budget ended it before it had proved its sets the best: they
    /// are the best found, and no set not yet seen has Q above `upper_bound`. Absent (true) otherwise.
    #[serde(default = "yes", skip_serializing_if = "is_true")]
    pub exact: bool,
    /// With `exact: false`: an upper bound on the Q of every set the search did not evaluate (absent
    /// when the budget ended it before Q's normalisers were known, so no set was ranked).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_bound: Option<f64>,
}

fn yes() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Default for SearchCounts {
    fn default() -> Self {
        SearchCounts {
            pruned_by_pair: 0,
            pruned_by_triple: 0,
            pruned_by_set: 0,
            pruned_by_orientation: 0,
            pruned_by_gpu: 0,
            pruned_by_extent: 0,
            clusters: 0,
            bounded: 0,
            hulls: 0,
            grown_hulls: 0,
            position_tests: 0,
            valid_seen: 0,
            passes: 0,
            exact: true,
            upper_bound: None,
        }
    }
}
