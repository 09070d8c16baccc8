//! Quickhull in D dimensions (D ≤ 6 in practice), pure Rust, for the wrench-space metrics, and the same
//! construction grown only near the origin for the metrics that need just the nearest facets.
//!
//! The hull is simplicial: coplanar input yields several facets in one hyperplane, which is harmless for
//! the metrics (the minimum facet offset and the volume do not depend on how a flat facet is triangulated).
//! A point closer than `tol` to the current hull is treated as inside, with `tol` relative to the spread of
//! the input, so that the metrics behave alike whatever the units.

use crate::core::tolerance::{HULL_HINGE_FIT, HULL_PIVOT, HULL_REL_TOLS};
use std::fmt;

/// One hull facet: `normal · x ≤ offset` on the hull, `normal` of unit length pointing outwards.
#[derive(Clone, Debug, PartialEq)]
pub struct Facet<const D: usize> {
    /// Outward unit normal.
    pub normal: [f64; D],
    /// The facet's plane is `normal · x = offset`.
    pub offset: f64,
    /// Indices into the input points of the D vertices spanning the facet.
    pub vertices: [usize; D],
}

/// Why a convex hull could not be built.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HullError {
    /// The points span an affine space of dimension `rank` < D (within tolerance), so there is no D-volume.
    Degenerate {
        /// The dimension the points span.
        rank: usize,
    },
    /// Rounding broke the construction at every tolerance tried. Seen on 26 of 6 300 wrench sets whose
    /// contacts carry 1e-7 noise (as from f32 meshes); never on exact or oracle test data.
    Inconsistent,
}

impl fmt::Display for HullError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HullError::Degenerate { rank } => write!(f, "points span only {rank} dimensions"),
            HullError::Inconsistent => write!(f, "convex hull construction failed to rounding at every tolerance"),
        }
    }
}

impl std::error::Error for HullError {}

struct Work<const D: usize> {
    vertices: [usize; D],
    /// `neighbors[j]` shares every vertex except `vertices[j]`.
    neighbors: [usize; D],
    normal: [f64; D],
    offset: f64,
    outside: Vec<usize>,
    alive: bool,
    /// Round in which the facet was last classified, and whether it was visible then.
    mark: u32,
    visible: bool,
}

impl<const D: usize> Work<D> {
    fn dist(&self, p: &[f64; D]) -> f64 {
        dot(&self.normal, p) - self.offset
    }
}

fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    let mut s = 0.0;
    for i in 0..D {
        s += a[i] * b[i];
    }
    s
}

fn sub<const D: usize>(a: &[f64; D], b: &[f64; D]) -> [f64; D] {
    let mut r = [0.0; D];
    for i in 0..D {
        r[i] = a[i] - b[i];
    }
    r
}

/// Unit normal of the hyperplane through `pts[v]`, oriented away from `inner` (see `orient`), with its offset; `None`
/// when the D points are affinely dependent (an elimination pivot below `min_width`).
fn plane<const D: usize>(
    pts: &[[f64; D]],
    v: &[usize; D],
    inner: &[[f64; D]],
    min_width: f64,
) -> Option<([f64; D], f64)> {
    let mut n = unit_normal(pts, v, min_width)?;
    let mut off = v.iter().map(|&i| dot(&n, &pts[i])).sum::<f64>() / D as f64;
    orient(&mut n, &mut off, inner);
    Some((n, off))
}

/// A unit normal (either sign) of the hyperplane through `pts[v]`; `None` when an elimination pivot is
/// at most `min_width`. The null vector of the D−1 edge vectors, by Gaussian elimination with full
/// pivoting, which is as accurate as QR here and several times cheaper (this is the hull's innermost cost).
pub(crate) fn unit_normal<const D: usize>(pts: &[[f64; D]], v: &[usize; D], min_width: f64) -> Option<[f64; D]> {
    let p0 = &pts[v[0]];
    let mut a = [[0.0; D]; D];
    for r in 0..D - 1 {
        a[r] = sub(&pts[v[r + 1]], p0);
    }
    // Columns are swapped physically (contiguous inner loops); perm[c] is the coordinate in column c.
    let mut perm: [usize; D] = std::array::from_fn(|c| c);
    for k in 0..D - 1 {
        let (mut pr, mut pc, mut best) = (k, k, -1.0);
        for (r, row) in a.iter().enumerate().take(D - 1).skip(k) {
            for (c, x) in row.iter().enumerate().skip(k) {
                if x.abs() > best {
                    (pr, pc, best) = (r, c, x.abs());
                }
            }
        }
        if best <= min_width {
            return None;
        }
        a.swap(k, pr);
        if pc != k {
            for row in a.iter_mut() {
                row.swap(k, pc);
            }
            perm.swap(k, pc);
        }
        let piv = a[k];
        let inv = 1.0 / piv[k];
        for row in a.iter_mut().take(D - 1).skip(k + 1) {
            let f = row[k] * inv;
            for i in k..D {
                row[i] -= f * piv[i];
            }
        }
    }
    // Back substitution with the last (free) unknown set to one, then undo the column permutation.
    let mut y = [0.0; D];
    y[D - 1] = 1.0;
    for k in (0..D - 1).rev() {
        let mut s = 0.0;
        for c in k + 1..D {
            s += a[k][c] * y[c];
        }
        y[k] = -s / a[k][k];
    }
    let mut n = [0.0; D];
    for c in 0..D {
        n[perm[c]] = y[c];
    }
    let len = dot(&n, &n).sqrt();
    for x in n.iter_mut() {
        *x /= len;
    }
    Some(n)
}

/// Fast path for a new facet through the apex and the ridge shared by facets with normals `nf` and `ng`:
/// both normals are orthogonal to the ridge, so when they are not nearly parallel they span the ridge's
/// orthogonal complement and the new normal is the combination of them orthogonal to (apex − ridge point).
/// The result is kept only if every vertex lies on the plane to within [`HULL_HINGE_FIT`] of the hull
/// tolerance;
/// otherwise (nearly coplanar neighbours, inherited rounding) `None` asks for the full elimination.
fn hinge_plane<const D: usize>(
    pts: &[[f64; D]],
    v: &[usize; D],
    apex: usize,
    nf: &[f64; D],
    ng: &[f64; D],
    inner: &[[f64; D]],
    tol: f64,
) -> Option<([f64; D], f64)> {
    if dot(nf, ng).abs() > 0.99 {
        return None;
    }
    let r0 = v.iter().copied().find(|&x| x != apex)?;
    let d = sub(&pts[apex], &pts[r0]);
    let (a, b) = (dot(ng, &d), dot(nf, &d));
    let mut n = [0.0; D];
    for i in 0..D {
        n[i] = a * nf[i] - b * ng[i];
    }
    let len = dot(&n, &n).sqrt();
    if !(len > 0.0) {
        return None;
    }
    for x in n.iter_mut() {
        *x /= len;
    }
    let mut h = [0.0; D];
    for (hk, &i) in h.iter_mut().zip(v.iter()) {
        *hk = dot(&n, &pts[i]);
    }
    let mut off = h.iter().sum::<f64>() / D as f64;
    if h.iter().any(|&x| (x - off).abs() > HULL_HINGE_FIT * tol) {
        return None;
    }
    orient(&mut n, &mut off, inner);
    Some((n, off))
}

/// Flips the plane so that `inner` (points known to be inside or on the hull) lies below it, judged by
/// the point farthest from the plane. A fixed interior point is not enough: when the hull is thin it
/// can lie within rounding of a facet plane, and a facet oriented the wrong way corrupts the hull.
fn orient<const D: usize>(n: &mut [f64; D], off: &mut f64, inner: &[[f64; D]]) {
    let side = inner
        .iter()
        .map(|p| dot(n, p) - *off)
        .fold(0.0, |a: f64, d| if d.abs() > a.abs() { d } else { a });
    if side > 0.0 {
        for x in n.iter_mut() {
            *x = -*x;
        }
        *off = -*off;
    }
}

/// The spread of the points: largest distance from their centroid (0 for no points).
fn spread<const D: usize>(pts: &[[f64; D]]) -> f64 {
    if pts.is_empty() {
        return 0.0;
    }
    let mut g = [0.0; D];
    for p in pts {
        for i in 0..D {
            g[i] += p[i];
        }
    }
    for x in g.iter_mut() {
        *x /= pts.len() as f64;
    }
    pts.iter()
        .map(|p| dot(&sub(p, &g), &sub(p, &g)).sqrt())
        .fold(0.0, f64::max)
}

/// D+1 affinely independent points chosen greedily (each the farthest from the span of those before),
/// which makes the starting simplex as fat as the data allows. Every point's residual off that span is
/// kept and reduced by each new basis vector (one projection per point and rank, instead of projecting
/// every point on the whole basis again at every rank); the chosen point's residual is orthogonalised
/// twice more, so that the basis stays orthonormal in floating point.
fn initial_simplex<const D: usize>(pts: &[[f64; D]], tol: f64) -> Result<Vec<usize>, HullError> {
    let mut g = [0.0; D];
    for p in pts {
        for i in 0..D {
            g[i] += p[i];
        }
    }
    for x in g.iter_mut() {
        *x /= pts.len() as f64;
    }
    let farthest = |d: &mut dyn FnMut(usize) -> f64| {
        let mut best = (0usize, f64::NEG_INFINITY);
        for i in 0..pts.len() {
            let v = d(i);
            if v > best.1 {
                best = (i, v);
            }
        }
        best
    };
    let first = farthest(&mut |i| dot(&sub(&pts[i], &g), &sub(&pts[i], &g))).0;
    let origin = pts[first];
    let mut residual: Vec<[f64; D]> = pts.iter().map(|p| sub(p, &origin)).collect();
    let mut chosen = vec![first];
    let mut basis: Vec<[f64; D]> = Vec::with_capacity(D);
    for rank in 0..D {
        let (i, d2) = farthest(&mut |i| dot(&residual[i], &residual[i]));
        if d2.sqrt() <= tol {
            return Err(HullError::Degenerate { rank });
        }
        let mut r = residual[i];
        for _ in 0..2 {
            for q in &basis {
                let s = dot(&r, q);
                for k in 0..D {
                    r[k] -= s * q[k];
                }
            }
        }
        let n = dot(&r, &r).sqrt();
        let b: [f64; D] = std::array::from_fn(|k| r[k] / n);
        for x in residual.iter_mut() {
            let s = dot(x, &b);
            for k in 0..D {
                x[k] -= s * b[k];
            }
        }
        basis.push(b);
        chosen.push(i);
    }
    Ok(chosen)
}

/// The ridges of a new facet through its apex in slot `j`: for each other slot k (ascending), the D−2
/// vertices other than slots `j` and `k` as one sortable number, the order-independent name of the ridge
/// (ascending vertex indices, padded with `u32::MAX`). Each vertex index takes 32 bits, hence D ≤ 6.
fn ridge_keys<const D: usize>(v: &[usize; D], j: usize) -> impl Iterator<Item = (usize, u128)> + '_ {
    // the D−1 vertices other than the apex, sorted once for all D−1 ridges, each with its slot
    let mut rest = [u64::MAX; 5];
    let mut n = 0;
    for (q, &x) in v.iter().enumerate() {
        if q != j {
            rest[n] = (x as u64) << 32 | q as u64;
            n += 1;
        }
    }
    rest[..n].sort_unstable();
    let mut at = [0usize; D];
    for (p, r) in rest[..n].iter().enumerate() {
        at[(r & 0xFFFF_FFFF) as usize] = p;
    }
    let vertex = rest.map(|r| (r >> 32) as u32);
    // the sorted vertices without the one at position p: those before it, then those after it
    (0..D).filter(move |&k| k != j).map(move |k| {
        let p = at[k];
        let key: [u32; 4] = std::array::from_fn(|i| if i < p { vertex[i] } else { vertex[i + 1] });
        (k, key.iter().fold(0u128, |acc, &x| (acc << 32) | x as u128))
    })
}

/// The ridges `(key, facet, slot)` in pairs of equal keys, by open addressing (sorting the keys was a
/// quarter of the hull's time); `Inconsistent` when a key is left without a partner. A key seen a third
/// time starts a new pair, as consecutive pairs of a sorted list would. `table` holds 1 + the index of
/// a ridge waiting for its partner, 0 for an empty slot, `u32::MAX` for a paired one (probes pass it).
fn pair_ridges(
    ridges: &[(u128, usize, usize)],
    table: &mut Vec<u32>,
) -> Result<Vec<(usize, usize, usize, usize)>, HullError> {
    const PAIRED: u32 = u32::MAX;
    let bits = (2 * ridges.len()).max(2).next_power_of_two().trailing_zeros();
    table.clear();
    table.resize(1 << bits, 0);
    let mask = (1usize << bits) - 1;
    let mut pairs = Vec::with_capacity(ridges.len() / 2);
    let mut open = 0usize;
    for (r, &(key, f, s)) in ridges.iter().enumerate() {
        let h = ((key as u64) ^ ((key >> 64) as u64)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut i = (h >> (64 - bits)) as usize;
        loop {
            match table[i] {
                0 => {
                    table[i] = r as u32 + 1;
                    open += 1;
                    break;
                }
                PAIRED => {}
                q if ridges[q as usize - 1].0 == key => {
                    let (_, g, t) = ridges[q as usize - 1];
                    pairs.push((g, t, f, s));
                    table[i] = PAIRED;
                    open -= 1;
                    break;
                }
                _ => {}
            }
            i = (i + 1) & mask;
        }
    }
    if open == 0 {
        Ok(pairs)
    } else {
        Err(HullError::Inconsistent)
    }
}

/// Convex hull facets of `pts` (2 ≤ D ≤ 6, fewer than 2³² points). Points within tolerance of the hull
/// may be left out of it; no point is farther than 10 tolerances outside any facet (checked).
pub fn convex_hull<const D: usize>(pts: &[[f64; D]]) -> Result<Vec<Facet<D>>, HullError> {
    // (a comparison, not f64::max: NaNs are skipped alike and ±0 compare equal, so the check decides alike)
    convex_hull_with_support(pts, |n| {
        pts.iter()
            .map(|p| dot(n, p))
            .fold(f64::NEG_INFINITY, |m, d| if d > m { d } else { m })
    })
}

/// [`convex_hull`] whose final check asks `support(normal)` for max over `pts` of normal · p instead of
/// scanning every point for every facet: a Minkowski sum answers it from its summands (sum of their
/// maxima) at a fraction of the cost.
pub fn convex_hull_with_support<const D: usize>(
    pts: &[[f64; D]],
    support: impl Fn(&[f64; D]) -> f64,
) -> Result<Vec<Facet<D>>, HullError> {
    at_each_tolerance(pts, |simplex, tol| {
        let facets = quickhull(pts, simplex, tol).ok()?;
        facets
            .iter()
            .all(|f| support(&f.normal) <= f.offset + 10.0 * tol)
            .then_some(facets)
    })
}

/// Up to `keep` facets of conv(`pts`) near the origin, offsets ascending, without building the rest of
/// the hull; each has every point within tolerance below it (checked). When the origin is inside, the
/// first is the facet of [`convex_hull`] nearest it (its offset is the origin's depth, to rounding);
/// when it is not, the first has the origin above it (a non-positive offset, not necessarily the
/// hull's least). The others are the nearest of the part of the hull built, which usually but not
/// always are the nearest of all. A 6-D hull of 16 wrenches has ~180 facets; the nearest one of a
/// typical grasp takes ~40 to find, of an optimised one (many facets nearly as near) most of them.
pub fn nearest_facets<const D: usize>(pts: &[[f64; D]], keep: usize) -> Result<Vec<Facet<D>>, HullError> {
    at_each_tolerance(pts, |simplex, tol| nearest(pts, simplex, tol, keep.max(1)).ok())
}

/// `build(simplex, tol)` at each of the hull's tolerances in turn (2 ≤ D ≤ 6, fewer than 2³² points),
/// the first answer it gives; `Degenerate` when the points do not span D dimensions (decided once, at
/// the finest tolerance), `Inconsistent` when no tolerance gives an answer.
fn at_each_tolerance<const D: usize, T>(
    pts: &[[f64; D]],
    mut build: impl FnMut(&[usize], f64) -> Option<T>,
) -> Result<T, HullError> {
    assert!((2..=6).contains(&D), "the hull supports 2 to 6 dimensions");
    assert!(pts.len() < u32::MAX as usize, "the hull indexes points with 32 bits");
    let (simplex, spread) = start(pts)?;
    HULL_REL_TOLS
        .iter()
        .find_map(|rel| build(&simplex, rel * spread))
        .ok_or(HullError::Inconsistent)
}

/// `Ok` when `pts` span D dimensions by the rule [`convex_hull`] applies, else the rank it found.
pub fn spans_full_dimension<const D: usize>(pts: &[[f64; D]]) -> Result<(), HullError> {
    start(pts).map(|_| ())
}

/// The starting simplex and the spread of the points, or `Degenerate`.
fn start<const D: usize>(pts: &[[f64; D]]) -> Result<(Vec<usize>, f64), HullError> {
    if pts.len() < D + 1 {
        return Err(HullError::Degenerate {
            rank: pts.len().saturating_sub(1).min(D),
        });
    }
    let spread = spread(pts);
    if spread == 0.0 || !spread.is_finite() {
        return Err(HullError::Degenerate { rank: 0 });
    }
    // Rank is decided once, at the finest tolerance, so retries cannot turn a hull into a degenerate set.
    Ok((initial_simplex(pts, HULL_REL_TOLS[0] * spread)?, spread))
}

/// A hull under construction: its facets so far (dead ones stay, so that indices hold) and the scratch
/// of adding a point. Quickhull and the nearest-facet expansion differ only in which point they add next.
struct Builder<'a, const D: usize> {
    pts: &'a [[f64; D]],
    tol: f64,
    min_width: f64,
    /// The starting simplex's centroid, inside every hull grown from it.
    inside: [f64; D],
    facets: Vec<Work<D>>,
    round: u32,
    /// The facets the last added point saw (now dead).
    visible: Vec<usize>,
    horizon: Vec<(usize, usize)>,
    stack: Vec<usize>,
    ridges: Vec<(u128, usize, usize)>,
    table: Vec<u32>,
}

impl<'a, const D: usize> Builder<'a, D> {
    /// The D + 1 facets of the starting simplex.
    fn new(pts: &'a [[f64; D]], simplex: &[usize], tol: f64) -> Result<Self, HullError> {
        let mut inside = [0.0; D];
        for &i in simplex {
            for k in 0..D {
                inside[k] += pts[i][k] / (D + 1) as f64;
            }
        }
        let min_width = tol * HULL_PIVOT;
        let mut facets: Vec<Work<D>> = Vec::with_capacity(8 * D * D);
        for skip in 0..=D {
            let mut v = [0usize; D];
            let mut nb = [0usize; D];
            let mut k = 0;
            for (j, &s) in simplex.iter().enumerate() {
                if j != skip {
                    v[k] = s;
                    // The facet opposite simplex vertex j is facet j; it shares all but v[k] with this one.
                    nb[k] = j;
                    k += 1;
                }
            }
            let (normal, offset) = plane(pts, &v, &[pts[simplex[skip]], inside], min_width)
                .ok_or(HullError::Degenerate { rank: D - 1 })?;
            facets.push(Work {
                vertices: v,
                neighbors: nb,
                normal,
                offset,
                outside: Vec::new(),
                alive: true,
                mark: 0,
                visible: false,
            });
        }
        Ok(Builder {
            pts,
            tol,
            min_width,
            inside,
            facets,
            round: 0,
            visible: Vec::new(),
            horizon: Vec::new(),
            stack: Vec::new(),
            ridges: Vec::new(),
            table: Vec::new(),
        })
    }

    /// The point farther than the tolerance above facet `f` that is farthest from it (the last of
    /// equals), among `candidates`; `None` when there is none.
    fn farthest_above(&self, f: usize, candidates: impl Iterator<Item = usize>) -> Option<usize> {
        let f = &self.facets[f];
        let (mut apex, mut far) = (None, self.tol);
        for i in candidates {
            let d = f.dist(&self.pts[i]);
            if d > far || (apex.is_some() && d == far) {
                (apex, far) = (Some(i), d);
            }
        }
        apex
    }

    /// Adds `apex`, which lies above facet `start`: the facets it sees die (listed in `visible`) and new
    /// facets join it to their horizon; returns the index of the first new facet.
    fn add(&mut self, start: usize, apex: usize) -> Result<usize, HullError> {
        let pts = self.pts;
        let tol = self.tol;
        let facets = &mut self.facets;
        self.round += 1;
        let round = self.round;
        let ap = &pts[apex];
        self.visible.clear();
        self.horizon.clear();
        self.stack.clear();
        facets[start].mark = round;
        facets[start].visible = true;
        self.stack.push(start);
        while let Some(f) = self.stack.pop() {
            self.visible.push(f);
            for j in 0..D {
                let nb = facets[f].neighbors[j];
                if facets[nb].mark != round {
                    facets[nb].mark = round;
                    facets[nb].visible = facets[nb].dist(ap) > tol;
                    if facets[nb].visible {
                        self.stack.push(nb);
                    }
                }
                if !facets[nb].visible {
                    self.horizon.push((f, j));
                }
            }
        }
        let first_new = facets.len();
        for &(f, j) in &self.horizon {
            let mut v = facets[f].vertices;
            v[j] = apex;
            let nb = facets[f].neighbors[j];
            // The replaced vertex of the visible facet and the far vertex of the neighbour lie on the
            // inner side of the new facet, as does the starting simplex's centroid.
            let far = facets[nb].vertices[facets[nb]
                .neighbors
                .iter()
                .position(|&x| x == f)
                .ok_or(HullError::Inconsistent)?];
            let inner = [pts[facets[f].vertices[j]], pts[far], self.inside];
            let (normal, offset) = match hinge_plane(pts, &v, apex, &facets[f].normal, &facets[nb].normal, &inner, tol)
            {
                Some(p) => p,
                None => plane(pts, &v, &inner, self.min_width).ok_or(HullError::Inconsistent)?,
            };
            let mut neighbors = [usize::MAX; D];
            neighbors[j] = nb;
            let new = facets.len();
            let back = facets[nb]
                .neighbors
                .iter()
                .position(|&x| x == f)
                .ok_or(HullError::Inconsistent)?;
            facets[nb].neighbors[back] = new;
            facets.push(Work {
                vertices: v,
                neighbors,
                normal,
                offset,
                outside: Vec::new(),
                alive: true,
                mark: round,
                visible: false,
            });
        }
        // New facets meet each other across ridges through the apex; pair them by the D−2 horizon vertices.
        self.ridges.clear();
        for (new, &(_, j)) in (first_new..).zip(self.horizon.iter()) {
            self.ridges
                .extend(ridge_keys(&facets[new].vertices, j).map(|(k, key)| (key, new, k)));
        }
        for (fa, sa, fb, sb) in pair_ridges(&self.ridges, &mut self.table)? {
            facets[fa].neighbors[sa] = fb;
            facets[fb].neighbors[sb] = fa;
        }
        for &f in &self.visible {
            facets[f].alive = false;
        }
        Ok(first_new)
    }

    fn facet(&self, f: usize) -> Facet<D> {
        let w = &self.facets[f];
        Facet {
            normal: w.normal,
            offset: w.offset,
            vertices: w.vertices,
        }
    }
}

fn quickhull<const D: usize>(pts: &[[f64; D]], simplex: &[usize], tol: f64) -> Result<Vec<Facet<D>>, HullError> {
    let mut hull = Builder::new(pts, simplex, tol)?;
    let mut in_simplex = vec![false; pts.len()];
    for &i in simplex {
        in_simplex[i] = true;
    }
    for (i, p) in pts.iter().enumerate() {
        if in_simplex[i] {
            continue;
        }
        if let Some(f) = hull.facets.iter_mut().find(|f| f.dist(p) > tol) {
            f.outside.push(i);
        }
    }
    let mut pending: Vec<usize> = (0..hull.facets.len())
        .filter(|&f| !hull.facets[f].outside.is_empty())
        .collect();
    while let Some(start) = pending.pop() {
        let f = &hull.facets[start];
        if !f.alive || f.outside.is_empty() {
            continue;
        }
        // every point of an outside set is above its facet: the farthest one is the apex
        let apex = hull
            .farthest_above(start, f.outside.iter().copied())
            .ok_or(HullError::Inconsistent)?;
        let first_new = hull.add(start, apex)?;
        let facets = &mut hull.facets;
        for &f in &hull.visible {
            let outside = std::mem::take(&mut facets[f].outside);
            for p in outside {
                if p == apex {
                    continue;
                }
                if let Some(nf) = (first_new..facets.len()).find(|&nf| facets[nf].dist(&pts[p]) > tol) {
                    facets[nf].outside.push(p);
                }
            }
        }
        pending.extend((first_new..facets.len()).filter(|&f| !facets[f].outside.is_empty()));
    }
    Ok((0..hull.facets.len())
        .filter(|&f| hull.facets[f].alive)
        .map(|f| hull.facet(f))
        .collect())
}

/// The `keep` facets nearest the origin of a hull grown from the simplex only where they are: the
/// nearest facet that some point lies above (farther than the tolerance) takes the farthest such point,
/// until the `keep` nearest facets have no point above them, so they are facets of conv(pts). With the
/// origin inside, the first is the nearest of all: the hull grown so far lies inside conv(pts), so
/// conv(pts)'s boundary is no nearer than its nearest facet (the expanding-polytope idea of collision
/// detection). Far from the origin the hull is never built.
fn nearest<const D: usize>(
    pts: &[[f64; D]],
    simplex: &[usize],
    tol: f64,
    keep: usize,
) -> Result<Vec<Facet<D>>, HullError> {
    let mut hull = Builder::new(pts, simplex, tol)?;
    // facets checked against every point not yet in the hull (facets only grow in number: a dead one is
    // never asked again); each point joins at most once, so at most n − D − 1 points are added
    let mut checked: Vec<bool> = Vec::new();
    let mut added = vec![false; pts.len()];
    for &i in simplex {
        added[i] = true;
    }
    let mut order: Vec<(f64, usize)> = Vec::new();
    loop {
        checked.resize(hull.facets.len(), false);
        order.clear();
        order.extend(
            (0..hull.facets.len())
                .filter(|&f| hull.facets[f].alive)
                .map(|f| (hull.facets[f].offset, f)),
        );
        crate::core::select::keep_first(&mut order, keep, |a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let mut grew = false;
        for &(_, f) in &order {
            if checked[f] {
                continue;
            }
            match hull.farthest_above(f, (0..pts.len()).filter(|&i| !added[i])) {
                None => checked[f] = true,
                Some(apex) => {
                    added[apex] = true;
                    hull.add(f, apex)?;
                    grew = true;
                    break;
                }
            }
        }
        if !grew {
            // the hull's own vertices below its facets too, as the whole hull's final check asks
            let below = |f: &Work<D>| pts.iter().all(|p| f.dist(p) <= 10.0 * tol);
            if !order.iter().all(|&(_, f)| below(&hull.facets[f])) {
                return Err(HullError::Inconsistent);
            }
            return Ok(order.iter().map(|&(_, f)| hull.facet(f)).collect());
        }
    }
}

/// D-volume enclosed by `facets` (a hull of `pts`): the sum of the simplices from one hull vertex
/// to every facet; facets through that vertex contribute zero.
pub fn volume<const D: usize>(pts: &[[f64; D]], facets: &[Facet<D>]) -> f64 {
    let Some(first) = facets.first() else { return 0.0 };
    let apex = pts[first.vertices[0]];
    let mut fact = 1.0;
    for k in 2..=D {
        fact *= k as f64;
    }
    facets
        .iter()
        .map(|f| {
            let mut m = [[0.0; D]; D];
            for (row, &v) in m.iter_mut().zip(f.vertices.iter()) {
                *row = sub(&pts[v], &apex);
            }
            det(m).abs()
        })
        .sum::<f64>()
        / fact
}

/// Determinant by Gaussian elimination with partial pivoting.
fn det<const D: usize>(mut m: [[f64; D]; D]) -> f64 {
    let mut d = 1.0;
    for c in 0..D {
        let p = (c..D).max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs())).unwrap();
        if m[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            m.swap(p, c);
            d = -d;
        }
        d *= m[c][c];
        for r in c + 1..D {
            let f = m[r][c] / m[c][c];
            for k in c..D {
                m[r][k] -= f * m[c][k];
            }
        }
    }
    d
}

#[cfg(test)]
mod tests;
