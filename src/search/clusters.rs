//! A V_c bound from exact hulls of face clusters: the faces are grouped into at most m spatial
//! clusters ([`COARSE_CLUSTERS`], then [`FINE_CLUSTERS`] where the search needs it), and for every
//! multiset of four clusters the exact hull volume of all their vertices is computed once.
//!
//! Why it holds: a set's vertices are among the vertices of its faces' clusters, and the hull volume
//! grows with the point set, so V_c ≤ vol(conv(⋃ of the four clusters' vertices)). A triple's (or a
//! pair's) bound is the largest over every fourth (and third) cluster. Unlike the Steiner bound of
//! `bounds`, this one stays tight when faces are large against the set, since no ball is added: on a
//! convex object every cluster hull lies inside the object. Each tabled value is widened by a relative
//! `HULL_BOUND_WIDENING` (1e-6) and an absolute `REL_MARGIN`·diagonal³ (1e-9), far above the hull's
//! own rounding (its tolerance is 1e-12 of the points' extent).

use crate::core::tolerance::{HULL_BOUND_WIDENING, REL_MARGIN};
use crate::faces::Face;
use crate::geom::Vec3;
use crate::quality::{faces_hull, GrowScratch, GrowingHull};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

/// Clusters of the first table at most: C(m + 3, 4) hulls (249 900) and C(m + 2, 3)·m table
/// entries (7.5 MB).
pub(crate) const COARSE_CLUSTERS: usize = 48;
/// Clusters of the finer table at most (two faces each on a 200-face object): 4.4 M hulls and
/// 137 MB, so it is built only where the searches need hulls (`crate::search`: objects of more than
/// 150 faces, and smaller ones whose V_cmax search grew many). Built from the start, it cut the grown
/// hulls of robosuite's 200-face panda link6 from 15.8 M to 4.5 M.
pub(crate) const FINE_CLUSTERS: usize = 100;
/// Lloyd iterations after the farthest-point seeding.
const LLOYD_ROUNDS: usize = 6;

pub(crate) struct ClusterVolumes {
    m: usize,
    /// Cluster of each face.
    of: Vec<u16>,
    /// Rank of each triple of clusters among the sorted ones (a ≤ b ≤ c, in lexicographic order),
    /// for every order: `rank[(a·m + b)·m + c]`.
    rank: Vec<u32>,
    /// Per sorted triple, the bound over sets with one face in each of its clusters and one in
    /// cluster d: `rows[rank·m + d]` (C(m + 2, 3)·m values, 7.5 MB at 48 clusters; the table of
    /// every order of four took 42 MB and longer to fill than the hulls to build). A set's triple
    /// finds its row once, and its fourth faces read along it.
    rows: Vec<f64>,
    /// The largest of each row, by rank, and the largest over every third and fourth cluster of
    /// each pair, `pair[a·m + b]`.
    triple: Vec<f64>,
    pair: Vec<f64>,
}

impl ClusterVolumes {
    /// The table of at most `most` clusters (two faces each where the faces are fewer).
    pub fn new(faces: &[Face], diagonal: f64, most: usize) -> ClusterVolumes {
        Self::build(faces, diagonal, most, None).expect("no stop flag")
    }

    /// [`Self::new`], or `None` when `stop` is raised before it is built (a finer table costs
    /// seconds on 300 faces: a search under a deadline must not overrun it by the build).
    pub fn build(faces: &[Face], diagonal: f64, most: usize, stop: Option<&AtomicBool>) -> Option<ClusterVolumes> {
        let m = Self::size(faces.len(), most);
        let of = cluster(faces, m);
        let mut points: Vec<Vec<Vec3>> = vec![Vec::new(); m];
        for (f, &c) in faces.iter().zip(&of) {
            points[c as usize].extend_from_slice(&f.vertices);
        }
        for p in &mut points {
            p.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)).then(a.z.total_cmp(&b.z)));
            p.dedup();
        }
        // Per triple of clusters a ≤ b ≤ c, its hull grown by each fourth cluster d ≥ c (a third of
        // the cost of a hull from scratch), its volume the triple's plus the pyramids d's points add
        // (no pass over the grown facets; the table's widening covers the rounding in which that
        // differs from the exact hull's).
        let mut triples = Vec::new();
        let mut rank = vec![0u32; m * m * m];
        for a in 0..m {
            for b in a..m {
                for c in b..m {
                    for [x, y, z] in [[a, b, c], [a, c, b], [b, a, c], [b, c, a], [c, a, b], [c, b, a]] {
                        rank[(x * m + y) * m + z] = triples.len() as u32;
                    }
                    triples.push([a, b, c]);
                }
            }
        }
        let slack = REL_MARGIN * diagonal.powi(3);
        let widen = |v: f64| v.max(0.0) * (1.0 + HULL_BOUND_WIDENING) + slack;
        let per_triple: Vec<Vec<f64>> = triples
            .par_iter()
            .map_init(
                || (GrowingHull::default(), GrowScratch::default()),
                |(hull, scratch), &[a, b, c]| {
                    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                        return None;
                    }
                    let solid = hull.rebuild(&[&points[a][..], &points[b][..], &points[c][..]], scratch);
                    let own = if solid { hull.volume() } else { 0.0 };
                    let row = (c..m)
                        .map(|d| {
                            let pts = [a, b, c, d].map(|c| &points[c][..]);
                            if pts.iter().any(|p| p.is_empty()) {
                                return 0.0;
                            }
                            let fast = solid.then(|| hull.volume_with(own, pts[3], scratch)).flatten();
                            widen(fast.unwrap_or_else(|| faces_hull(pts).0))
                        })
                        .collect();
                    Some(row)
                },
            )
            .collect::<Option<_>>()?;
        // each multiset a ≤ b ≤ c ≤ d in the rows of its four sub-triples
        let row = |x: usize, y: usize, z: usize| rank[(x * m + y) * m + z] as usize * m;
        let mut rows = vec![0.0f64; triples.len() * m];
        for (&[a, b, c], values) in triples.iter().zip(&per_triple) {
            for (d, &v) in (c..m).zip(values) {
                rows[row(a, b, c) + d] = v;
                rows[row(a, b, d) + c] = v;
                rows[row(a, c, d) + b] = v;
                rows[row(b, c, d) + a] = v;
            }
        }
        let triple: Vec<f64> = rows.chunks(m).map(|r| r.iter().cloned().fold(0.0, f64::max)).collect();
        let pair: Vec<f64> = (0..m * m)
            .map(|ab| (0..m).map(|c| triple[rank[ab * m + c] as usize]).fold(0.0, f64::max))
            .collect();
        Some(ClusterVolumes {
            m,
            of,
            rank,
            rows,
            triple,
            pair,
        })
    }

    /// The clusters of the table of at most `most` on `n` faces.
    pub fn size(n: usize, most: usize) -> usize {
        (n / 2).clamp(1, most)
    }

    /// The hulls a table of `m` clusters builds: one per multiset of four, C(m + 3, 4).
    pub fn cost(m: usize) -> u64 {
        crate::combin::set_count(m + 3)
    }

    /// The number of clusters.
    pub fn m(&self) -> usize {
        self.m
    }

    /// The number of clusters m, each face's cluster, and the bound of every quadruple of clusters
    /// (a, b, c, d) at `((a·m + b)·m + c)·m + d`, as f32 rounded up: what the GPU's bound pass reads.
    #[cfg(feature = "gpu")]
    pub fn table_f32(&self, up: impl Fn(f64) -> f32 + Sync) -> (usize, &[u16], Vec<f32>) {
        let m = self.m;
        let table = (0..m * m * m * m)
            .into_par_iter()
            .map(|x| up(self.rows[self.rank[x / m] as usize * m + x % m]))
            .collect();
        (m, &self.of, table)
    }

    #[inline]
    fn c(&self, f: usize) -> usize {
        self.of[f] as usize
    }

    /// Bound on V_c over every set holding faces i and j.
    pub fn pair(&self, i: usize, j: usize) -> f64 {
        self.pair[self.c(i) * self.m + self.c(j)]
    }

    /// Where the bounds of the sets holding faces i, j and k start ([`Self::in_row`] reads them).
    pub fn row(&self, i: usize, j: usize, k: usize) -> usize {
        self.rank[(self.c(i) * self.m + self.c(j)) * self.m + self.c(k)] as usize * self.m
    }

    /// Bound on V_c over every set holding the faces of `row`.
    pub fn triple(&self, row: usize) -> f64 {
        self.triple[row / self.m]
    }

    /// Bound on V_c of the set of the faces of `row` and face l.
    #[inline]
    pub fn in_row(&self, row: usize, l: usize) -> f64 {
        self.rows[row + self.c(l)]
    }
}

/// k-means of the face centroids into `m` clusters: farthest-point seeds from face 0, then Lloyd
/// rounds (ties to the lower index), so the clusters depend on the faces only. The bound holds for
/// any grouping; compact clusters make it tight.
fn cluster(faces: &[Face], m: usize) -> Vec<u16> {
    let c: Vec<Vec3> = faces.iter().map(|f| f.centroid).collect();
    let mut seeds = vec![c[0]];
    let mut near: Vec<f64> = c.iter().map(|p| (p - c[0]).norm_squared()).collect();
    while seeds.len() < m {
        let far = (0..c.len()).fold(0, |b, f| if near[f] > near[b] { f } else { b });
        seeds.push(c[far]);
        for (d, p) in near.iter_mut().zip(&c) {
            *d = d.min((p - c[far]).norm_squared());
        }
    }
    let nearest = |seeds: &[Vec3], p: &Vec3| {
        (0..seeds.len()).fold(0, |b, s| {
            if (p - seeds[s]).norm_squared() < (p - seeds[b]).norm_squared() {
                s
            } else {
                b
            }
        })
    };
    let mut of: Vec<usize> = c.iter().map(|p| nearest(&seeds, p)).collect();
    for _ in 0..LLOYD_ROUNDS {
        let mut sum = vec![(Vec3::zeros(), 0usize); m];
        for (p, &s) in c.iter().zip(&of) {
            sum[s].0 += p;
            sum[s].1 += 1;
        }
        for (seed, (s, count)) in seeds.iter_mut().zip(&sum) {
            if *count > 0 {
                *seed = s / *count as f64;
            }
        }
        of = c.iter().map(|p| nearest(&seeds, p)).collect();
    }
    of.into_iter().map(|s| s as u16).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::Object;

    /// On a 32-face object (16 clusters, and 3): each set's bound is at least its exact hull volume,
    /// does not depend on the order of the faces, and the triple and pair bounds are at least the set
    /// bounds.
    #[test]
    fn cluster_bounds_hold_in_every_order() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/truncated_icosahedron.obj");
        let object = Object::load(&path).unwrap();
        let faces = &object.faces;
        for most in [COARSE_CLUSTERS, 3] {
            bounds_hold_in_every_order(faces, &ClusterVolumes::new(faces, object.mass.bbox_diagonal, most));
        }
    }

    /// A raised stop flag ends the build (the search then stops as at any other point).
    #[test]
    fn a_raised_stop_flag_ends_the_build() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/truncated_icosahedron.obj");
        let object = Object::load(&path).unwrap();
        let stop = AtomicBool::new(true);
        let built = ClusterVolumes::build(&object.faces, object.mass.bbox_diagonal, COARSE_CLUSTERS, Some(&stop));
        assert!(built.is_none());
        stop.store(false, Ordering::Relaxed);
        let built = ClusterVolumes::build(&object.faces, object.mass.bbox_diagonal, COARSE_CLUSTERS, Some(&stop));
        assert_eq!(built.map(|t| t.m()), Some(16));
    }

    fn bounds_hold_in_every_order(faces: &[Face], table: &ClusterVolumes) {
        let n = faces.len();
        for rank in (0..crate::combin::set_count(n)).step_by(7) {
            let set = crate::combin::unrank_set(n, rank);
            let [i, j, k, l] = set;
            let set_bound = |[a, b, c, d]: [usize; 4]| table.in_row(table.row(a, b, c), d);
            let bound = set_bound(set);
            let exact = faces_hull(set.map(|f| &faces[f].vertices[..])).0;
            assert!(bound >= exact, "{set:?}: {bound} < {exact}");
            for order in [[l, j, i, k], [k, l, j, i], [j, i, l, k], [l, k, j, i]] {
                assert_eq!(bound, set_bound(order), "{order:?}");
            }
            let triple = |a, b, c| table.triple(table.row(a, b, c));
            assert!(triple(i, j, k) >= bound && triple(k, i, j) >= bound);
            assert!(triple(j, k, l) >= bound && triple(l, j, k) >= bound);
            assert!(table.pair(i, j) >= triple(i, j, k) && table.pair(l, i) >= triple(i, j, l));
        }
    }
}
