//! Upper bounds of ε_L1 from facet normals of a nearby grasp, so that a search can reject a move without
//! building its hull.
//!
//! ε is the depth of the origin in conv(W), min over unit u of h(u) = max_k u·w_k, taken at a facet
//! normal; so h(u) ≥ ε for *every* unit u. The facets nearest the origin for one set of contacts, moved
//! with their vertices to another (the plane through the same six wrenches), give such u there, and
//! the bound is tight while they stay facets. A move whose bound is no better than the current ε would
//! be rejected by the exact value too: the search's path, and so its answer, are unchanged.

use super::{depth_of, hull, primitive_wrenches, ContactPoint};
use crate::core::WrenchFrame;

fn dot(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Six wrenches (indices into `primitive_wrenches`) that spanned a facet of the hull.
pub type FacetVertices = [usize; 6];

/// [`super::epsilon_l1`] (the same value, to rounding) with the vertices of up to `keep` facets near the origin,
/// nearest first, each a facet of the whole hull ([`hull::nearest_facets`]; none when the hull cannot be
/// built).
pub fn epsilon_l1_with_facets(
    contacts: &[ContactPoint],
    mu: f64,
    m: usize,
    frame: &WrenchFrame,
    keep: usize,
) -> (f64, Vec<FacetVertices>) {
    let near = hull::nearest_facets(&primitive_wrenches(contacts, mu, m, frame), keep);
    let vertices = near.iter().flatten().map(|f| f.vertices).collect();
    (depth_of(&near), vertices)
}

/// Whether, for these contacts, the plane through the wrenches of one of `facets` has a unit normal u
/// with h(u) or h(−u) ≤ `threshold`: then [`super::epsilon_l1`] ≤ `threshold` too, to rounding (or is
/// NaN, when its hull fails). `false` when no plane could be formed.
pub fn epsilon_l1_at_most(
    contacts: &[ContactPoint],
    mu: f64,
    m: usize,
    frame: &WrenchFrame,
    facets: &[FacetVertices],
    threshold: f64,
) -> bool {
    let w = primitive_wrenches(contacts, mu, m, frame);
    // a local, not the tail expression: the iterator borrows `w`
    let below = plane_bounds(&w, facets).any(|b| b <= threshold);
    below
}

/// The least of the bounds that [`epsilon_l1_at_most`] compares with its threshold: [`super::epsilon_l1`]
/// is at most this, to rounding (∞ when no plane could be formed). For ranking many contacts by what
/// they could reach, where one threshold does not fit.
pub fn epsilon_l1_bound(
    contacts: &[ContactPoint],
    mu: f64,
    m: usize,
    frame: &WrenchFrame,
    facets: &[FacetVertices],
) -> f64 {
    let w = primitive_wrenches(contacts, mu, m, frame);
    // a plane with the origin above it bounds the signed depth below 0, and ε is never negative
    plane_bounds(&w, facets).fold(f64::INFINITY, f64::min).max(0.0)
}

/// min(h(u), h(−u)) over the wrenches `w` for the unit normal u of each plane through the wrenches of one
/// of `facets`, in their order; none for a plane that cannot be formed.
fn plane_bounds<'a>(w: &'a [[f64; 6]], facets: &'a [FacetVertices]) -> impl Iterator<Item = f64> + 'a {
    // any unit vector bounds ε, so a plane too thin for the hull's tolerance still does
    facets.iter().filter_map(|v| hull::unit_normal(w, v, 0.0)).map(|u| {
        let (hi, lo) = w
            .iter()
            .map(|wk| dot(&u, wk))
            .fold((f64::NEG_INFINITY, f64::INFINITY), |(a, b), d| (a.max(d), b.min(d)));
        hi.min(-lo)
    })
}
