//! The interfaces between the walk and what it walks with: the bound it cuts the set tree with
//! ([`Bound`]) and the fast pass that may filter its ranges first ([`SetFilter`]). Both the walk
//! (`stream`) and the bounds (`bounds`) use them; neither imports the other for them.

use crate::core::FaceSet;
use crate::quality::Normalizers;
use std::ops::Range;

/// An admissible upper bound on a score, at three depths of the set tree (faces i < j < k < l).
/// Each depth must bound every set below it.
pub(crate) trait Bound: Sync {
    /// What a triple's bound computes once for all of its fourth faces.
    type Triple;
    /// Bound over every set {i, j, k, l} with j < k < l.
    fn pair(&self, i: usize, j: usize) -> f64;
    /// Bound over every set {i, j, k, l} with k < l, and the triple's shared terms.
    fn triple(&self, i: usize, j: usize, k: usize) -> (f64, Self::Triple);
    /// Bound of the set {i, j, k, l}. Where it is below `threshold` (the set will be cut) it may be
    /// a looser, cheaper bound: what is at or above `threshold` must not depend on it.
    fn set(&self, t: &Self::Triple, l: usize, threshold: f64) -> f64;
    /// The set-level bound's twin in a [`SetFilter`], if it has one.
    fn filter_mode(&self) -> Option<FilterMode> {
        None
    }
}

/// Which set-level bound a [`SetFilter`] applies.
#[derive(Clone, Copy, Debug)]
pub(crate) enum FilterMode {
    /// V_c.
    Volume,
    /// d_c.
    Distance,
    /// Q with these normalisers.
    Quality(Normalizers),
}

/// A fast, conservative pass over ranges of sets before a walk bounds them one by one (the GPU's
/// bound pass): it may keep sets the walk then cuts, never drop one the walk would keep.
pub(crate) trait SetFilter: Sync + Send {
    /// Among the sets of lexicographic ranks `ranks`, ascending, every one whose `mode` bound (the
    /// f64 set level of `bounds`) may reach `floor` and that the f32 orientation certificate does not
    /// reject, perhaps with others. `None` when the pass could not run: the walk then bounds every set.
    fn survivors(&self, mode: &FilterMode, floor: f64, ranks: Range<u64>) -> Option<Vec<FaceSet>>;
    /// Where the pass runs, for reports: "gpu (adapter)".
    fn name(&self) -> String;
}
