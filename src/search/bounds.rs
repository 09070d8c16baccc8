//! Admissible bounds on a face set's hull volume V_c, hull-centroid distance d_c and quality Q, from
//! the faces' area centroids c_i and radii r_i (largest distance from c_i to a vertex of face i).
//!
//! Why they hold: T = conv(c_1..c_4) ⊆ C_D = conv(A_1..A_4) ⊆ T ⊕ B(R) with R = max r_i, since every
//! centroid lies in its face and every vertex within r_i of it. So V_c ≤ vol(T ⊕ B(R)), which is
//! V_T + S_T R + M_T R² + (4π/3) R³ (Steiner), with M_T ≤ (π/2) Σ edge lengths. For d_c, the hull centroid g is
//! the volume-weighted mean of T's centroid (the mean of the c_i) and of the rest's, which lies in
//! T ⊕ B(R): |g − g_T| ≤ ΔV·D/(V_T + ΔV) with ΔV = vol(T ⊕ B(R)) − V_T and D the largest distance
//! from g_T to T ⊕ B(R); V_T + ΔV may be replaced by any bound on V_c, such as the exact hull of the
//! faces' clusters (`clusters`), whose minimum with the Steiner bound is the V_c bound used. Pair and triple bounds replace the missing centroids by the ball B(o, ρ)
//! holding every centroid. Every bound is widened by a relative 1e-9 so rounding cannot make it
//! smaller than the exact value it bounds.

use super::clusters::{ClusterVolumes, COARSE_CLUSTERS};
use super::filter::{Bound, FilterMode, SetFilter};
use crate::core::tolerance::{BOUND_WIDENING, PARALLEL_NORMALS, REL_ZERO};
use crate::geom::Vec3;
use crate::quality::{Normalizers, R_E_MAX};
use crate::screen::cpu::hull::{to_f32, V3};
use std::f64::consts::PI;

/// Per-face data of the bounds.
pub(crate) struct Prep {
    pub n: usize,
    pub c: Vec<Vec3>,
    pub r: Vec<f64>,
    /// `r_from[m]` = max r_f over f ≥ m (0 past the end).
    r_from: Vec<f64>,
    /// Centre and radius of a ball holding every centroid.
    o: Vec3,
    rho: f64,
    /// |c_f − o| + ρ: the longest segment from c_f to another centroid.
    reach: Vec<f64>,
    pub n32: Vec<V3>,
    pub sin_alpha32: f32,
    com: Vec3,
    /// Absolute slack for lengths (volumes use its cube): rounding far below the object's size.
    tiny: f64,
    /// The tighter V_c bound of exact cluster hulls, taken with the Steiner bound's minimum; and a
    /// finer table, where the search has built one, whose bounds are taken with the first's minimum
    /// (so that a filter built on the first, like the GPU's, keeps every set the bounds keep).
    clusters: ClusterVolumes,
    fine: Option<ClusterVolumes>,
    /// Per face, the least and largest e·(v − c_m) over its vertices v, for each of the [`AXES`].
    extent: Vec<Extent>,
    /// `suffix[m]`: the joint extent of faces f ≥ m (empty past the end), all that the third and
    /// fourth faces of a walk's pair (i, j < m) or the fourth of its triple can reach.
    suffix: Vec<Extent>,
    normals: Vec<Vec3>,
    /// A conservative pass the walks run before these bounds (the GPU's), if any.
    pub filter: Option<Box<dyn SetFilter>>,
}

/// Axes of the four orthonormal frames of the Minkowski–Radon d_c bounds ([`FRAMES`] indexes them):
/// the coordinate axes and the diagonals of the three coordinate planes (unnormalised: x·e scales by |e|).
const AXES: [[f64; 3]; 9] = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [1.0, 1.0, 0.0],
    [-1.0, 1.0, 0.0],
    [1.0, 0.0, 1.0],
    [-1.0, 0.0, 1.0],
    [0.0, 1.0, 1.0],
    [0.0, -1.0, 1.0],
];
const FRAMES: [[usize; 3]; 4] = [[0, 1, 2], [3, 4, 2], [5, 6, 1], [7, 8, 0]];

/// The least and largest e·(x − c_m) over a point set, for each of the [`AXES`] (kept as two rows,
/// so that the bounds' per-axis arithmetic runs across them at once).
#[derive(Clone, Copy)]
pub(crate) struct Extent {
    pub lo: [f64; AXES.len()],
    pub hi: [f64; AXES.len()],
}

impl Extent {
    /// The extent of no point.
    const EMPTY: Extent = Extent {
        lo: [f64::INFINITY; AXES.len()],
        hi: [f64::NEG_INFINITY; AXES.len()],
    };

    /// The extent of the union of two point sets.
    fn joined(&self, b: &Extent) -> Extent {
        Extent {
            lo: std::array::from_fn(|x| self.lo[x].min(b.lo[x])),
            hi: std::array::from_fn(|x| self.hi[x].max(b.hi[x])),
        }
    }
}

/// Which end of the d_c range a Minkowski–Radon bound gives.
#[derive(Clone, Copy)]
enum Side {
    /// The least d_c (q1's and the spread search's bounds).
    Near,
    /// The largest d_c (the d_cmax search's).
    Far,
}

/// A bound on d_c of every solid hull whose extent [a, b] along each axis holds `inner` and lies in
/// `outer` (see [`Prep::frames`]): the centroid's coordinate is in [(3a + b)/4, (a + 3b)/4], which
/// lies in [(3·outer.lo + inner.hi)/4, (inner.lo + 3·outer.hi)/4]. A set's extent is known exactly
/// (`inner` = `outer`); a pair's or triple's sets only hold its faces' and lie in the reach of the
/// faces after it.
#[inline]
fn radon(inner: &Extent, outer: &Extent, side: Side) -> f64 {
    let lo: [f64; AXES.len()] = std::array::from_fn(|a| (3.0 * outer.lo[a] + inner.hi[a]) / 4.0);
    let hi: [f64; AXES.len()] = std::array::from_fn(|a| (inner.lo[a] + 3.0 * outer.hi[a]) / 4.0);
    // per axis, the square's least or largest value over the interval
    let sq: [f64; AXES.len()] = match side {
        Side::Far => std::array::from_fn(|a| (lo[a] * lo[a]).max(hi[a] * hi[a])),
        Side::Near => std::array::from_fn(|a| {
            let near = if lo[a] > 0.0 {
                lo[a]
            } else if hi[a] < 0.0 {
                -hi[a]
            } else {
                0.0
            };
            near * near
        }),
    };
    // squares compared, one root of the answer (the same value: sqrt is monotone)
    let sums = FRAMES.map(|[a, b, c]| sq[a] + sq[b] + sq[c]);
    match side {
        Side::Far => sums.into_iter().fold(f64::INFINITY, f64::min).sqrt(),
        Side::Near => sums.into_iter().fold(0.0, f64::max).sqrt(),
    }
}

impl Prep {
    pub fn new(faces: &[crate::faces::Face], normals: &[Vec3], sin_alpha: f64, com: Vec3, diagonal: f64) -> Prep {
        let n = faces.len();
        let c: Vec<Vec3> = faces.iter().map(|f| f.centroid).collect();
        let r: Vec<f64> = faces
            .iter()
            .map(|f| f.vertices.iter().map(|v| (v - f.centroid).norm()).fold(0.0, f64::max))
            .collect();
        let mut r_from = vec![0.0f64; n + 1];
        for f in (0..n).rev() {
            r_from[f] = r_from[f + 1].max(r[f]);
        }
        let (lo, hi) = c.iter().fold((c[0], c[0]), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        let o = (lo + hi) / 2.0;
        let rho = c.iter().map(|p| (p - o).norm()).fold(0.0, f64::max);
        let reach = c.iter().map(|p| (p - o).norm() + rho).collect();
        let extent: Vec<Extent> = faces
            .iter()
            .map(|f| {
                let along = AXES.map(|a| {
                    let e = Vec3::new(a[0], a[1], a[2]).normalize();
                    f.vertices.iter().map(move |v| e.dot(&(v - com)))
                });
                Extent {
                    lo: along.clone().map(|x| x.fold(f64::INFINITY, f64::min)),
                    hi: along.map(|x| x.fold(f64::NEG_INFINITY, f64::max)),
                }
            })
            .collect();
        let mut suffix = vec![Extent::EMPTY; n + 1];
        for f in (0..n).rev() {
            suffix[f] = suffix[f + 1].joined(&extent[f]);
        }
        Prep {
            n,
            c,
            r,
            r_from,
            o,
            rho,
            reach,
            n32: to_f32(normals),
            sin_alpha32: sin_alpha as f32,
            com,
            tiny: REL_ZERO * diagonal,
            clusters: ClusterVolumes::new(faces, diagonal, COARSE_CLUSTERS),
            fine: None,
            extent,
            suffix,
            normals: normals.to_vec(),
            filter: None,
        }
    }

    /// Where the set bounds run first, for reports: "cpu", or the filter's device.
    pub fn backend(&self) -> String {
        self.filter.as_ref().map_or_else(|| "cpu".to_string(), |f| f.name())
    }

    /// The centre of mass the distances are taken from.
    pub fn center_of_mass(&self) -> Vec3 {
        self.com
    }

    /// Per face, its least and largest e·(v − c_m) along each of the nine axes of the d_c frames.
    pub fn extents(&self) -> &[Extent] {
        &self.extent
    }

    /// The first cluster table behind the V_c bound (the one a filter is built with).
    pub fn clusters(&self) -> &ClusterVolumes {
        &self.clusters
    }

    /// The clusters of the finest table the bounds use.
    pub fn cluster_count(&self) -> usize {
        self.fine.as_ref().unwrap_or(&self.clusters).m()
    }

    /// Replaces the first cluster table, for tests of the refinement from a coarse one.
    #[cfg(test)]
    pub fn set_first_clusters(&mut self, table: ClusterVolumes) {
        self.clusters = table;
    }

    /// Bounds with the finer cluster table `table` too from now on (before or between searches: a
    /// triple's bounds keep the rows of the tables they were computed with).
    pub fn refine_clusters(&mut self, table: ClusterVolumes) {
        self.fine = Some(table);
    }

    fn up_len(&self, x: f64) -> f64 {
        x * (1.0 + BOUND_WIDENING) + self.tiny
    }

    fn up_vol(&self, x: f64) -> f64 {
        x * (1.0 + BOUND_WIDENING) + self.tiny.powi(3)
    }

    fn down_len(&self, x: f64) -> f64 {
        (x * (1.0 - BOUND_WIDENING) - self.tiny).max(0.0)
    }
}

/// vol(T ⊕ B(R)) − V_T from T's surface area and total edge length.
fn shell(s: f64, l: f64, r: f64) -> f64 {
    s * r + PI / 2.0 * l * r * r + 4.0 * PI / 3.0 * r * r * r
}

/// What a triple's bounds share with its fourth faces.
pub(crate) struct TripleGeo {
    idx: [usize; 3],
    e0: Vec3,
    e1: Vec3,
    /// (c_j − c_i) × (c_k − c_i): twice the area of triangle ijk, along its normal.
    n01: Vec3,
    area3: f64,
    len3: f64,
    r3: f64,
    /// The three faces' joint extent along each of the [`AXES`].
    extent3: Extent,
    /// Whether the three normals are parallel (see [`PARALLEL_NORMALS`]).
    parallel3: bool,
    /// The triple's row of cluster hull bounds ([`ClusterVolumes::row`]).
    cluster_row: usize,
    /// Its row of the finer table's (0 without one).
    fine_row: usize,
}

/// The exact geometry of a set's centroid tetrahedron: volume, surface area, edge length, radius.
struct TetraGeo {
    v: f64,
    s: f64,
    l: f64,
    r: f64,
    /// The cluster hulls' V_c bound (one table lookup, far in memory, shared by the bounds).
    cluster: f64,
}

impl Prep {
    fn triple_geo(&self, i: usize, j: usize, k: usize) -> TripleGeo {
        let (ci, cj, ck) = (self.c[i], self.c[j], self.c[k]);
        let (e0, e1) = (cj - ci, ck - ci);
        let n01 = e0.cross(&e1);
        TripleGeo {
            idx: [i, j, k],
            e0,
            e1,
            n01,
            area3: n01.norm() / 2.0,
            len3: e0.norm() + e1.norm() + (ck - cj).norm(),
            r3: self.r[i].max(self.r[j]).max(self.r[k]),
            extent3: self.extent[i].joined(&self.extent[j]).joined(&self.extent[k]),
            parallel3: self.parallel(i, j) && self.parallel(i, k),
            cluster_row: self.clusters.row(i, j, k),
            fine_row: self.fine.as_ref().map_or(0, |f| f.row(i, j, k)),
        }
    }

    fn parallel(&self, a: usize, b: usize) -> bool {
        self.normals[a].dot(&self.normals[b]) > 1.0 - PARALLEL_NORMALS
    }

    /// Bounds on d_c from the exact extent [a, b] of C_D along the axes of each frame: its centroid
    /// g has u·g ∈ [(3a + b)/4, (a + 3b)/4] along every unit u (Minkowski–Radon: the centroid of a
    /// convex body in R³ is at depth ≥ width/4), so in an orthonormal frame each coordinate of
    /// g − c_m lies in such an interval, and |g − c_m|² is between the sums of the squared smallest
    /// and largest values of the intervals. Only for sets of a solid hull: four faces whose normals
    /// are not all parallel (a flat set's centroid is the mean of its points; no such set is valid,
    /// its normals lying within a few degrees of each other).
    fn frames(&self, t: &TripleGeo, l: usize, side: Side) -> Option<f64> {
        if t.parallel3 && self.parallel(t.idx[0], l) {
            return None;
        }
        let ext = t.extent3.joined(&self.extent[l]);
        Some(radon(&ext, &ext, side))
    }

    /// [`Self::frames`] over every set {i, j, k, l} of a pair (k > j), widened: a set's hull holds
    /// the pair's extent and lies in its joint extent with the faces after j. `None` where the pair's
    /// normals are parallel (a set of it may be flat).
    fn radon_pair(&self, i: usize, j: usize, side: Side) -> Option<f64> {
        let inner = self.extent[i].joined(&self.extent[j]);
        let outer = inner.joined(&self.suffix[j + 1]);
        (!self.parallel(i, j)).then(|| self.widened_side(radon(&inner, &outer, side), side))
    }

    /// [`Self::radon_pair`] for the sets {i, j, k, l} of a triple (l > k).
    fn radon_triple(&self, t: &TripleGeo, side: Side) -> Option<f64> {
        let outer = t.extent3.joined(&self.suffix[t.idx[2] + 1]);
        (!t.parallel3).then(|| self.widened_side(radon(&t.extent3, &outer, side), side))
    }

    /// The cluster hulls' bound on V_c of the set of a triple and face l (the table's, or the
    /// smaller of both tables'): a lookup or two, cheaper than the centroid tetrahedron.
    fn cluster_volume(&self, t: &TripleGeo, l: usize) -> f64 {
        match &self.fine {
            Some(f) => self.clusters.in_row(t.cluster_row, l).min(f.in_row(t.fine_row, l)),
            None => self.clusters.in_row(t.cluster_row, l),
        }
    }

    fn tetra(&self, t: &TripleGeo, l: usize) -> TetraGeo {
        self.tetra_with(t, l, self.cluster_volume(t, l))
    }

    /// [`Self::tetra`] with the cluster bound `cluster` already looked up.
    fn tetra_with(&self, t: &TripleGeo, l: usize, cluster: f64) -> TetraGeo {
        let [i, j, k] = t.idx;
        let cl = self.c[l];
        let e2 = cl - self.c[i];
        let ejl = cl - self.c[j];
        let ekl = cl - self.c[k];
        let v = t.n01.dot(&e2).abs() / 6.0;
        let s = t.area3
            + (t.e0.cross(&e2).norm() + t.e1.cross(&e2).norm() + (self.c[k] - self.c[j]).cross(&ejl).norm()) / 2.0;
        let l_sum = t.len3 + e2.norm() + ejl.norm() + ekl.norm();
        TetraGeo {
            v,
            s,
            l: l_sum,
            r: t.r3.max(self.r[l]),
            cluster,
        }
    }

    /// Bound on V_c over every set {i, j, k, l}, k > j.
    fn volume_pair(&self, i: usize, j: usize) -> f64 {
        let e = self.c[j] - self.c[i];
        let len = e.norm();
        let (ai, aj, rho) = (self.reach[i], self.reach[j], self.rho);
        // the height over the line ij of the projected triangle's far vertices is at most d + ρ
        let d_plus = if len > 0.0 {
            e.cross(&(self.o - self.c[i])).norm() / len + rho
        } else {
            0.0
        };
        let v = len * d_plus * d_plus / 6.0;
        let s = len * d_plus + (ai * ai + aj * aj) / 2.0;
        let l = len + 2.0 * (ai + aj + rho);
        let r = self.r[i].max(self.r[j]).max(self.r_from[j + 1]);
        let fine = self.fine.as_ref().map_or(f64::INFINITY, |f| f.pair(i, j));
        self.up_vol(v + shell(s, l, r)).min(self.clusters.pair(i, j)).min(fine)
    }

    /// Bound on V_c over every set {i, j, k, l}, l > k.
    fn volume_triple(&self, t: &TripleGeo) -> f64 {
        let [i, j, k] = t.idx;
        let (oi, oj) = (self.o - self.c[i], self.o - self.c[j]);
        let rho = self.rho;
        let ejk = self.c[k] - self.c[j];
        let v = (t.n01.dot(&oi).abs() + t.n01.norm() * rho) / 6.0;
        let s = t.area3
            + (t.e0.cross(&oi).norm() + t.e0.norm() * rho + t.e1.cross(&oi).norm() + t.e1.norm() * rho) / 2.0
            + (ejk.cross(&oj).norm() + ejk.norm() * rho) / 2.0;
        let l = t.len3 + self.reach[i] + self.reach[j] + self.reach[k];
        let r = t.r3.max(self.r_from[k + 1]);
        let fine = self.fine.as_ref().map_or(f64::INFINITY, |f| f.triple(t.fine_row));
        self.up_vol(v + shell(s, l, r))
            .min(self.clusters.triple(t.cluster_row))
            .min(fine)
    }

    fn volume_set(&self, g: &TetraGeo) -> f64 {
        self.up_vol(g.v + shell(g.s, g.l, g.r)).min(g.cluster)
    }

    /// Lower and upper bounds on d_c = |g − c_m| of a set, before the widening against rounding ([`Self::widened_side`]).
    fn centroid_distance_range(&self, t: &TripleGeo, l: usize, g: &TetraGeo) -> (f64, f64) {
        let [i, j, k] = t.idx;
        let pts = [self.c[i], self.c[j], self.c[k], self.c[l]];
        let g_t = (pts[0] + pts[1] + pts[2] + pts[3]) / 4.0;
        // one square root of the largest square: the same value as the largest root (sqrt is monotone
        // and correctly rounded), and square roots are most of a set's bound
        let far = pts.iter().map(|p| (p - g_t).norm_squared()).fold(0.0, f64::max).sqrt() + g.r;
        // |g − g_T| = (1 − V_T/V_c)·|g_rest − g_T| grows with V_c, so any bound on V_c serves.
        let dv = shell(g.s, g.l, g.r).min((g.cluster - g.v).max(0.0));
        let e = if g.v + dv > 0.0 { dv * far / (g.v + dv) } else { far };
        let pbar = (g_t - self.com).norm();
        // The centroid lies at depth ≥ width/4 in C_D (Minkowski–Radon): a second upper bound.
        let radon = pts
            .iter()
            .map(|p| ((p - self.com) * 0.75 + (g_t - self.com) * 0.25).norm_squared())
            .fold(0.0, f64::max)
            .sqrt()
            + g.r;
        (pbar - e, (pbar + e).min(radon))
    }

    /// One end of a distance range widened against rounding.
    fn widened_side(&self, x: f64, side: Side) -> f64 {
        match side {
            Side::Near => self.down_len(x),
            Side::Far => self.up_len(x),
        }
    }
}

/// V_c (paper §5's q2 before normalisation).
pub(crate) struct VolumeBound<'a>(pub &'a Prep);

impl Bound for VolumeBound<'_> {
    type Triple = TripleGeo;
    fn pair(&self, i: usize, j: usize) -> f64 {
        self.0.volume_pair(i, j)
    }
    fn triple(&self, i: usize, j: usize, k: usize) -> (f64, TripleGeo) {
        let t = self.0.triple_geo(i, j, k);
        (self.0.volume_triple(&t), t)
    }
    fn set(&self, t: &TripleGeo, l: usize, threshold: f64) -> f64 {
        // the table's bound alone first: most sets end there, without the tetrahedron's roots
        let cluster = self.0.cluster_volume(t, l);
        if cluster < threshold {
            return cluster;
        }
        self.0.volume_set(&self.0.tetra_with(t, l, cluster))
    }
    fn filter_mode(&self) -> Option<FilterMode> {
        Some(FilterMode::Volume)
    }
}

/// d_c (q1 before normalisation); above the set level from the extents of the faces a pair's or a
/// triple's sets can hold ([`Prep::radon_pair`]).
pub(crate) struct DistanceBound<'a>(pub &'a Prep);

impl Bound for DistanceBound<'_> {
    type Triple = TripleGeo;
    fn pair(&self, i: usize, j: usize) -> f64 {
        self.0.radon_pair(i, j, Side::Far).unwrap_or(f64::INFINITY)
    }
    fn triple(&self, i: usize, j: usize, k: usize) -> (f64, TripleGeo) {
        let t = self.0.triple_geo(i, j, k);
        (self.0.radon_triple(&t, Side::Far).unwrap_or(f64::INFINITY), t)
    }
    fn set(&self, t: &TripleGeo, l: usize, threshold: f64) -> f64 {
        let p = self.0;
        // Minkowski–Radon first: one square root and no table lookups, where the centroid
        // tetrahedron's bounds take a dozen roots
        let radon = p.frames(t, l, Side::Far).unwrap_or(f64::INFINITY);
        let hi = p.up_len(radon);
        if hi < threshold {
            return hi;
        }
        let range = p.centroid_distance_range(t, l, &p.tetra(t, l));
        p.up_len(range.1.min(radon))
    }
    fn filter_mode(&self) -> Option<FilterMode> {
        Some(FilterMode::Distance)
    }
}

/// −d_c rounded as q1 rounds it (0 below the length tolerance): the sets nearest to c_m first.
pub(crate) struct NearBound<'a> {
    pub prep: &'a Prep,
    pub length_tol: f64,
}

impl NearBound<'_> {
    /// −lo as q1 rounds it: 0 below the length tolerance.
    fn near(&self, lo: f64) -> f64 {
        if lo < self.length_tol {
            0.0
        } else {
            -lo
        }
    }
}

impl Bound for NearBound<'_> {
    type Triple = TripleGeo;
    fn pair(&self, i: usize, j: usize) -> f64 {
        self.prep.radon_pair(i, j, Side::Near).map_or(0.0, |d| self.near(d))
    }
    fn triple(&self, i: usize, j: usize, k: usize) -> (f64, TripleGeo) {
        let t = self.prep.triple_geo(i, j, k);
        (self.prep.radon_triple(&t, Side::Near).map_or(0.0, |d| self.near(d)), t)
    }
    fn set(&self, t: &TripleGeo, l: usize, threshold: f64) -> f64 {
        let p = self.prep;
        // Minkowski–Radon first, as for `DistanceBound`
        let near = p.frames(t, l, Side::Near).unwrap_or(0.0);
        let b = self.near(p.down_len(near));
        if b < threshold {
            return b;
        }
        let range = p.centroid_distance_range(t, l, &p.tetra(t, l));
        self.near(p.down_len(range.0.max(near)))
    }
}

/// Q = q1·q2·q3 with the normalisers known: q2 from the volume bound, q1 from the lower bound on d_c
/// (at the set level only), q3 ≤ (1/3)/0.333 (r_e ≤ the inradius of a tetrahedron inscribed in the
/// unit sphere, at most 1/3).
pub(crate) struct QualityBound<'a> {
    pub prep: &'a Prep,
    pub norm: Normalizers,
}

/// The largest q3: r_e ≤ 1/3.
pub(crate) const Q3_MAX: f64 = (1.0 / 3.0) / R_E_MAX * (1.0 + BOUND_WIDENING);

impl QualityBound<'_> {
    fn q2_bound(&self, v: f64) -> f64 {
        if self.norm.v_max > 0.0 {
            (v / self.norm.v_max).min(1.0) * Q3_MAX
        } else {
            0.0
        }
    }

    /// q1·q2 of a set whose d_c is at least `dc_lo` and whose V_c is at most `v_hi`.
    pub fn q12_at_most(&self, dc_lo: f64, v_hi: f64) -> f64 {
        let v_max = self.norm.v_max;
        self.q1_at_least(dc_lo) * if v_max > 0.0 { v_hi / v_max } else { 0.0 }
    }

    /// q1 of a set whose d_c is at least `lo` (q1 decreases with d_c).
    pub fn q1_at_least(&self, lo: f64) -> f64 {
        let n = &self.norm;
        let lo = if lo < n.length_tol { 0.0 } else { lo };
        if n.dc_flat {
            1.0
        } else {
            (((n.dc_max - lo) / n.dc_max).max(0.0) * (1.0 + BOUND_WIDENING)).min(1.0 + BOUND_WIDENING)
        }
    }
}

impl Bound for QualityBound<'_> {
    type Triple = TripleGeo;
    fn pair(&self, i: usize, j: usize) -> f64 {
        let q1 = self
            .prep
            .radon_pair(i, j, Side::Near)
            .map_or(1.0, |d| self.q1_at_least(d));
        self.q2_bound(self.prep.volume_pair(i, j)) * q1
    }
    fn triple(&self, i: usize, j: usize, k: usize) -> (f64, TripleGeo) {
        let t = self.prep.triple_geo(i, j, k);
        let q1 = self
            .prep
            .radon_triple(&t, Side::Near)
            .map_or(1.0, |d| self.q1_at_least(d));
        (self.q2_bound(self.prep.volume_triple(&t)) * q1, t)
    }
    fn set(&self, t: &TripleGeo, l: usize, threshold: f64) -> f64 {
        let p = self.prep;
        // Each refinement only while the looser bound still beats the threshold: the table's V_c
        // bound with q1 ≤ q1_at_least(0), then Minkowski–Radon's d_c, then the centroid
        // tetrahedron's bounds (Steiner's V_c, the centroid's distance), the dearest.
        let cluster = p.cluster_volume(t, l);
        let q2 = self.q2_bound(cluster);
        let q = q2 * self.q1_at_least(0.0);
        if q == 0.0 || q < threshold {
            return q;
        }
        let near = p.frames(t, l, Side::Near).unwrap_or(0.0);
        let q = q2 * self.q1_at_least(p.down_len(near));
        if q == 0.0 || q < threshold {
            return q;
        }
        let g = p.tetra_with(t, l, cluster);
        let range = p.centroid_distance_range(t, l, &g);
        self.q2_bound(p.volume_set(&g)) * self.q1_at_least(p.down_len(range.0.max(near)))
    }
    fn filter_mode(&self) -> Option<FilterMode> {
        Some(FilterMode::Quality(self.norm))
    }
}

/// The set-level bound `mode` of one set (what a walk compares with `threshold`), for the tests of
/// the filters that must keep every set it keeps.
#[cfg(test)]
pub(crate) fn set_bound(prep: &Prep, mode: &FilterMode, set: [usize; 4], threshold: f64) -> f64 {
    fn at<B: Bound>(b: &B, [i, j, k, l]: [usize; 4], threshold: f64) -> f64 {
        let (_, t) = b.triple(i, j, k);
        b.set(&t, l, threshold)
    }
    match mode {
        FilterMode::Volume => at(&VolumeBound(prep), set, threshold),
        FilterMode::Distance => at(&DistanceBound(prep), set, threshold),
        FilterMode::Quality(norm) => at(&QualityBound { prep, norm: *norm }, set, threshold),
    }
}
