//! A V_c bound from exact hulls of face clusters: the faces are grouped into at most [`MAX_CLUSTERS`]
//! spatial clusters, and for every multiset of four clusters the exact hull volume of all their
//! vertices is computed once.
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

/// Clusters at most: the table has `MAX_CLUSTERS⁴` entries (42 MB) and C(m + 3, 4) hulls (249 900).
const MAX_CLUSTERS: usize = 48;
/// Lloyd iterations after the farthest-point seeding.
const LLOYD_ROUNDS: usize = 6;

pub(crate) struct ClusterVolumes {
    m: usize,
    /// Cluster of each face.
    of: Vec<u16>,
    /// Bound over sets with one face in each of clusters a, b, c, d (any order): `set[((a·m + b)·m + c)·m + d]`.
    set: Vec<f64>,
    /// The largest of `set` over d, and over c and d.
    triple: Vec<f64>,
    pair: Vec<f64>,
}

impl ClusterVolumes {
    pub fn new(faces: &[Face], diagonal: f64) -> ClusterVolumes {
        let n = faces.len();
        let m = (n / 2).clamp(1, MAX_CLUSTERS);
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
        // the cost of a hull from scratch; the table's widening covers the rounding in which a grown
        // hull differs from the exact one).
        let mut triples = Vec::new();
        for a in 0..m {
            for b in a..m {
                for c in b..m {
                    triples.push([a, b, c]);
                }
            }
        }
        let slack = REL_MARGIN * diagonal.powi(3);
        let widen = |v: f64| v.max(0.0) * (1.0 + HULL_BOUND_WIDENING) + slack;
        let per_triple: Vec<Vec<([usize; 4], f64)>> = triples
            .par_iter()
            .map(|&[a, b, c]| {
                let grown = GrowingHull::new(&[&points[a][..], &points[b][..], &points[c][..]]);
                let mut scratch = GrowScratch::default();
                (c..m)
                    .map(|d| {
                        let quad = [a, b, c, d];
                        let pts = quad.map(|c| &points[c][..]);
                        let v = if pts.iter().any(|p| p.is_empty()) {
                            0.0
                        } else {
                            let fast = grown.as_ref().and_then(|g| g.with(pts[3], &mut scratch));
                            widen(fast.map_or_else(|| faces_hull(pts).0, |(v, _)| v))
                        };
                        (quad, v)
                    })
                    .collect()
            })
            .collect();
        let mut set = vec![0.0f64; m * m * m * m];
        for (q, v) in per_triple.iter().flatten() {
            for p in PERMUTATIONS {
                let [a, b, c, d] = p.map(|i| q[i]);
                set[((a * m + b) * m + c) * m + d] = *v;
            }
        }
        let triple: Vec<f64> = set.chunks(m).map(|r| r.iter().cloned().fold(0.0, f64::max)).collect();
        let pair: Vec<f64> = triple
            .chunks(m)
            .map(|r| r.iter().cloned().fold(0.0, f64::max))
            .collect();
        ClusterVolumes {
            m,
            of,
            set,
            triple,
            pair,
        }
    }

    /// The number of clusters m, each face's cluster, and the bound of every quadruple of clusters
    /// (a, b, c, d) at `((a·m + b)·m + c)·m + d`: what the GPU's bound pass reads.
    pub fn table(&self) -> (usize, &[u16], &[f64]) {
        (self.m, &self.of, &self.set)
    }

    #[inline]
    fn c(&self, f: usize) -> usize {
        self.of[f] as usize
    }

    /// Bound on V_c over every set holding faces i and j.
    pub fn pair(&self, i: usize, j: usize) -> f64 {
        self.pair[self.c(i) * self.m + self.c(j)]
    }

    /// Bound on V_c over every set holding faces i, j and k.
    pub fn triple(&self, i: usize, j: usize, k: usize) -> f64 {
        self.triple[(self.c(i) * self.m + self.c(j)) * self.m + self.c(k)]
    }

    /// Bound on V_c of the set {i, j, k, l}.
    pub fn set(&self, i: usize, j: usize, k: usize, l: usize) -> f64 {
        self.set[((self.c(i) * self.m + self.c(j)) * self.m + self.c(k)) * self.m + self.c(l)]
    }
}

/// The 24 orders of four slots.
const PERMUTATIONS: [[usize; 4]; 24] = [
    [0, 1, 2, 3],
    [0, 1, 3, 2],
    [0, 2, 1, 3],
    [0, 2, 3, 1],
    [0, 3, 1, 2],
    [0, 3, 2, 1],
    [1, 0, 2, 3],
    [1, 0, 3, 2],
    [1, 2, 0, 3],
    [1, 2, 3, 0],
    [1, 3, 0, 2],
    [1, 3, 2, 0],
    [2, 0, 1, 3],
    [2, 0, 3, 1],
    [2, 1, 0, 3],
    [2, 1, 3, 0],
    [2, 3, 0, 1],
    [2, 3, 1, 0],
    [3, 0, 1, 2],
    [3, 0, 2, 1],
    [3, 1, 0, 2],
    [3, 1, 2, 0],
    [3, 2, 0, 1],
    [3, 2, 1, 0],
];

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
