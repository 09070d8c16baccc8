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
    /// Bound over sets with one face in each of clusters a ≤ b ≤ c ≤ d, at the multiset's rank
    /// ([`Ranks::quad`]): C(m + 3, 4) values (2 MB at 48 clusters, where the table of every order
    /// took 42 MB and longer to fill than the hulls to build).
    set: Vec<f64>,
    ranks: Ranks,
    /// The largest of `set` over d, and over c and d, for every order of the clusters named:
    /// `triple[(a·m + b)·m + c]`, `pair[a·m + b]`.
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
        let ranks = Ranks::new(m);
        let mut set = vec![0.0f64; ranks.quads()];
        let mut triple = vec![0.0f64; m * m * m];
        for &(q, v) in per_triple.iter().flatten() {
            set[ranks.quad(q)] = v;
            // the four sub-triples, each still sorted
            for skip in 0..4 {
                let [a, b, c] = sub_triple(q, skip);
                let t = &mut triple[(a * m + b) * m + c];
                *t = t.max(v);
            }
        }
        // every order of each triple, then the pairs from the triples
        for a in 0..m {
            for b in a..m {
                for c in b..m {
                    let v = triple[(a * m + b) * m + c];
                    for [x, y, z] in [[a, c, b], [b, a, c], [b, c, a], [c, a, b], [c, b, a]] {
                        triple[(x * m + y) * m + z] = v;
                    }
                }
            }
        }
        let pair: Vec<f64> = triple
            .chunks(m)
            .map(|r| r.iter().cloned().fold(0.0, f64::max))
            .collect();
        ClusterVolumes {
            m,
            of,
            set,
            ranks,
            triple,
            pair,
        }
    }

    /// The number of clusters m, each face's cluster, and the bound of every quadruple of clusters
    /// (a, b, c, d) at `((a·m + b)·m + c)·m + d`, as f32 rounded up: what the GPU's bound pass reads.
    #[cfg(feature = "gpu")]
    pub fn table_f32(&self, up: impl Fn(f64) -> f32 + Sync) -> (usize, &[u16], Vec<f32>) {
        let m = self.m;
        let table = (0..m * m * m * m)
            .into_par_iter()
            .map(|x| up(self.quad([x / (m * m * m), x / (m * m) % m, x / m % m, x % m])))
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

    /// Bound on V_c over every set holding faces i, j and k.
    pub fn triple(&self, i: usize, j: usize, k: usize) -> f64 {
        self.triple[(self.c(i) * self.m + self.c(j)) * self.m + self.c(k)]
    }

    /// Bound on V_c of the set {i, j, k, l}.
    pub fn set(&self, i: usize, j: usize, k: usize, l: usize) -> f64 {
        self.quad([self.c(i), self.c(j), self.c(k), self.c(l)])
    }

    /// The bound of clusters `q`, in any order.
    #[inline]
    fn quad(&self, mut q: [usize; 4]) -> f64 {
        // a sorting network of five compare-exchanges
        for (x, y) in [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)] {
            if q[x] > q[y] {
                q.swap(x, y);
            }
        }
        self.set[self.ranks.quad(q)]
    }
}

/// The sorted triple left when slot `skip` of the sorted quadruple `q` is dropped.
fn sub_triple(q: [usize; 4], skip: usize) -> [usize; 3] {
    std::array::from_fn(|k| q[if k < skip { k } else { k + 1 }])
}

/// Ranks of multisets of four clusters: a ≤ b ≤ c ≤ d ↦ C(a, 1) + C(b + 1, 2) + C(c + 2, 3) +
/// C(d + 3, 4), the colex rank of the strictly increasing (a, b + 1, c + 2, d + 3), which numbers
/// them 0 .. C(m + 3, 4) without gaps.
struct Ranks {
    /// `binom[k][x]` = C(x, k + 1) for x < m + 3.
    binom: [Vec<usize>; 4],
}

impl Ranks {
    fn new(m: usize) -> Ranks {
        let choose = |x: usize, k: usize| -> usize { (0..k).fold(1, |c, i| c * (x - i) / (i + 1)) };
        Ranks {
            binom: std::array::from_fn(|k| (0..m + 3).map(|x| if x > k { choose(x, k + 1) } else { 0 }).collect()),
        }
    }

    /// How many multisets there are: C(m + 3, 4).
    fn quads(&self) -> usize {
        let m3 = self.binom[0].len();
        m3 * (m3 - 1) * (m3 - 2) * (m3 - 3) / 24
    }

    #[inline]
    fn quad(&self, [a, b, c, d]: [usize; 4]) -> usize {
        self.binom[0][a] + self.binom[1][b + 1] + self.binom[2][c + 2] + self.binom[3][d + 3]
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

    /// Every rank of a multiset of four clusters is used once.
    #[test]
    fn quadruple_ranks_number_the_multisets_without_gaps() {
        for m in [1, 2, 5, 13] {
            let ranks = Ranks::new(m);
            let mut seen = vec![false; ranks.quads()];
            for a in 0..m {
                for b in a..m {
                    for c in b..m {
                        for d in c..m {
                            let r = ranks.quad([a, b, c, d]);
                            assert!(!seen[r], "rank {r} twice");
                            seen[r] = true;
                        }
                    }
                }
            }
            assert!(seen.iter().all(|&s| s), "m = {m}: a rank unused");
        }
    }

    /// On a 32-face object (16 clusters): each set's bound is at least its exact hull volume, does not
    /// depend on the order of the faces, and the triple and pair bounds are at least the set bounds.
    #[test]
    fn cluster_bounds_hold_in_every_order() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/meshes/truncated_icosahedron.obj");
        let object = Object::load(&path).unwrap();
        let faces = &object.faces;
        let table = ClusterVolumes::new(faces, object.mass.bbox_diagonal);
        let n = faces.len();
        for rank in (0..crate::combin::set_count(n)).step_by(7) {
            let set = crate::combin::unrank_set(n, rank);
            let [i, j, k, l] = set;
            let bound = table.set(i, j, k, l);
            let exact = faces_hull(set.map(|f| &faces[f].vertices[..])).0;
            assert!(bound >= exact, "{set:?}: {bound} < {exact}");
            assert_eq!(bound, table.set(l, j, i, k));
            assert_eq!(bound, table.set(k, l, j, i));
            assert!(table.triple(i, j, k) >= bound && table.triple(k, i, j) >= bound);
            assert!(table.triple(j, k, l) >= bound && table.triple(l, j, k) >= bound);
            assert!(table.pair(i, j) >= table.triple(i, j, k) && table.pair(l, i) >= table.triple(i, j, l));
        }
    }
}
