//! What the best-first search did, in the report's `counts.search`: the search (`crate::search`)
//! fills it and the report (`crate::report`) carries it, so it lives below both.

use serde::{Deserialize, Serialize};

/// What the search did, for the report's `counts.search` (sums over the four searches).
#[derive(Serialize, Deserialize, Clone, Debug, Default, PartialEq, Eq)]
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
}
