//! Contact placement that maximises the Ferrari–Canny ε_L1 (4-sided pyramid) on a chosen face set
//! (issue 4; docs/method.md F6: the paper's rule reaches 40 % of a brute-force optimum on the tetrahedron).
//!
//! ε_L1 depends only on the contact points and normals, so the force directions are left free inside
//! their cones: any contacts with ε > 0 admit an equilibrium with every force strictly inside its cone.
//! The search is a pattern search over the 2-D coordinates of the four contacts on their inset faces,
//! started from the paper-rule contacts and from the best combinations of a coarse lattice; each round
//! first takes linearised steps (`ascent`: an LP on the planes of the nearest facets), which follow the
//! ridges of ε where the polls alone zig-zag with many small gains. Most polls
//! and lattice points are settled without a hull, by an upper bound of ε from the nearest facets of a
//! point already evaluated (`metrics::epsilon_l1_at_most`); the decisions, and so the result, are the
//! ones exact values would give. The forces
//! reported are the exact-cone margin's most robust equilibrium, projected onto the exact equilibrium
//! subspace so that the residual is at rounding level.

use crate::core::select::keep_first;
use crate::core::tolerance::REL_ZERO;
use crate::core::WrenchFrame;
use crate::geom::Vec3;
use crate::metrics::{
    epsilon_l1_at_most, epsilon_l1_bound, epsilon_l1_with_facets, lattice_points, max_margin_forces,
    primitive_wrenches, ContactPoint, FacetVertices,
};
use nalgebra::{Matrix3, SMatrix, SVector};
use rayon::prelude::*;

mod ascent;
pub mod capacity;

/// One face as the search sees it: a convex polygon in a 2-D chart of its plane.
struct Chart {
    origin: Vec3,
    u: Vec3,
    v: Vec3,
    /// Polygon vertices in chart coordinates, counter-clockwise in (u, v).
    poly: Vec<[f64; 2]>,
    /// Largest distance from the origin to a vertex: the scale of the steps on this face.
    radius: f64,
}

impl Chart {
    /// The chart of a polygon, its axes those of the face's cones, so the chart moves with the object.
    fn new(polygon: &[Vec3], normal: Vec3, tangent: Vec3) -> Chart {
        let origin = polygon.iter().sum::<Vec3>() / polygon.len() as f64;
        let u = tangent;
        let v = normal.cross(&u);
        let mut poly: Vec<[f64; 2]> = polygon
            .iter()
            .map(|p| [(p - origin).dot(&u), (p - origin).dot(&v)])
            .collect();
        let area2: f64 = (0..poly.len())
            .map(|i| cross2(poly[i], poly[(i + 1) % poly.len()]))
            .sum();
        if area2 < 0.0 {
            poly.reverse();
        }
        let radius = poly.iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
        Chart {
            origin,
            u,
            v,
            poly,
            radius,
        }
    }

    fn point(&self, x: [f64; 2]) -> Vec3 {
        self.origin + self.u * x[0] + self.v * x[1]
    }

    fn coords(&self, p: &Vec3) -> [f64; 2] {
        [(p - self.origin).dot(&self.u), (p - self.origin).dot(&self.v)]
    }

    /// The nearest point of the polygon (the point itself when inside).
    fn project(&self, x: [f64; 2]) -> [f64; 2] {
        let n = self.poly.len();
        let inside = (0..n).all(|i| cross2(sub2(self.poly[(i + 1) % n], self.poly[i]), sub2(x, self.poly[i])) >= 0.0);
        if inside {
            return x;
        }
        let mut best = (f64::INFINITY, x);
        for i in 0..n {
            let (a, b) = (self.poly[i], self.poly[(i + 1) % n]);
            let ab = sub2(b, a);
            let t = (dot2(sub2(x, a), ab) / dot2(ab, ab)).clamp(0.0, 1.0);
            let q = [a[0] + ab[0] * t, a[1] + ab[1] * t];
            let d = dot2(sub2(x, q), sub2(x, q));
            if d < best.0 {
                best = (d, q);
            }
        }
        best.1
    }
}

fn cross2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn sub2(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot2(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// The result of the search, in the coordinates of the input polygons.
#[derive(Clone, Copy, Debug)]
pub struct OptimizedContacts {
    /// The contact points, one per polygon, in the order of the input.
    pub points: [Vec3; 4],
    /// Unit force directions of an exact equilibrium, strictly inside the cones.
    pub forces: [Vec3; 4],
    /// What the search maximised, at `points`, as it evaluated it: ε_L1 (m = 4), or the squeeze
    /// capacity (`capacity`).
    pub value: f64,
    /// Evaluations spent (the decisions of the search: lattice scores and polls).
    pub evaluations: usize,
    /// Those of them that built a hull; a bound from the current point's facets settled the others
    /// (0 for the capacity search, which builds none).
    pub hulls: usize,
}

/// Tuning of the search; the defaults reach the K = 12 brute-force optimum on the bundled meshes
/// (`tests/quality.rs`).
#[derive(Clone, Copy, Debug)]
pub struct SearchOptions {
    /// Points per face of the coarse lattice whose best combinations seed the search.
    pub lattice: usize,
    /// Lattice combinations kept as seeds (besides the given ones).
    pub lattice_seeds: usize,
    /// First step, as a fraction of each face's radius; the search stops below `min_step`.
    pub first_step: f64,
    /// Step, as a fraction of each face's radius, below which the search stops.
    pub min_step: f64,
    /// Pseudo-random 8-D poll directions per round, besides the axes and the radial move.
    pub random_directions: usize,
    /// ε evaluations one local search may spend (a backstop: the clean and the rotated float32 cube
    /// both need a few hundred).
    pub max_evaluations: usize,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            lattice: 3,
            lattice_seeds: 2,
            first_step: 0.25,
            min_step: 2e-3,
            random_directions: 4,
            max_evaluations: 4000,
        }
    }
}

/// Facets of the current point kept to bound ε at the points polled from it.
const BOUND_NORMALS: usize = 24;

/// A point of the search: the chart coordinates of the four contacts.
type Coords = [[f64; 2]; 4];

/// ε at a point of the search: exactly (with the normals of the facets nearest the origin), or the
/// cheaper question whether those facets, moved with their vertices, bound it by a threshold.
struct Evaluator<'a> {
    exact: &'a (dyn Fn(&Coords) -> (f64, Vec<FacetVertices>) + Sync),
    at_most: &'a (dyn Fn(&Coords, &[FacetVertices], f64) -> bool + Sync),
    /// The least ε bound those facets give (for ranking points, where no one threshold fits).
    bound: &'a (dyn Fn(&Coords, &[FacetVertices]) -> f64 + Sync),
    /// The primitive wrenches at a point and the frame they are made in (for the linearised step).
    wrenches: &'a (dyn Fn(&Coords) -> Vec<[f64; 6]> + Sync),
    frame: &'a WrenchFrame,
}

/// Relative gain an improvement must exceed: keeps ties on symmetric objects from being resolved by
/// rounding noise.
const GAIN: f64 = 1e-9;

/// A poll move whose projection onto the faces travels less than this fraction of the step counts as no
/// move. Without it a move pushing out of a face whose edge is not quite along a chart axis (a rotated
/// float32 mesh) projects back onto the edge a few 1e-9 further along it, gains by rounding-level
/// amounts, and repeats millions of times.
const MIN_MOVE: f64 = 1e-2;

/// The four faces of a search in the axes of the first face's cone, about c_m: every choice a search
/// makes (hull pivots, lattice ties, solver steps) then sees the same numbers in every pose of the object.
struct SearchAxes {
    /// World → search axes (rows t₁, t₂, n of the first face).
    r: Matrix3<f64>,
    center: Vec3,
    polygons: [Vec<Vec3>; 4],
    normals: [Vec3; 4],
    tangents: [Vec3; 4],
    charts: [Chart; 4],
    seeds: Vec<[Vec3; 4]>,
    frame: WrenchFrame,
}

impl SearchAxes {
    fn new(
        polygons: [&[Vec3]; 4],
        normals: &[Vec3; 4],
        tangents: &[Vec3; 4],
        frame: &WrenchFrame,
        seeds: &[[Vec3; 4]],
    ) -> SearchAxes {
        let r = Matrix3::from_rows(&[
            tangents[0].transpose(),
            normals[0].cross(&tangents[0]).transpose(),
            normals[0].transpose(),
        ]);
        let center = frame.center_of_mass;
        let own = |p: &Vec3| r * (p - center);
        let polygons: [Vec<Vec3>; 4] = polygons.map(|poly| poly.iter().map(own).collect());
        let (normals, tangents) = (normals.map(|n| r * n), tangents.map(|t| r * t));
        let charts = std::array::from_fn(|i| Chart::new(&polygons[i], normals[i], tangents[i]));
        SearchAxes {
            r,
            center,
            charts,
            seeds: seeds.iter().map(|s| s.map(|p| own(&p))).collect(),
            polygons,
            normals,
            tangents,
            frame: WrenchFrame {
                center_of_mass: Vec3::zeros(),
                torque_scale: frame.torque_scale,
            },
        }
    }

    /// The contacts at chart coordinates `x`, in the search axes.
    fn contacts(&self, x: &Coords) -> Vec<ContactPoint> {
        (0..4)
            .map(|i| ContactPoint::new(self.charts[i].point(x[i]), self.normals[i], self.tangents[i]))
            .collect()
    }

    /// The seeds' chart coordinates, each projected onto its polygon.
    fn starts(&self) -> Vec<Coords> {
        self.seeds
            .iter()
            .map(|s| std::array::from_fn(|i| self.charts[i].project(self.charts[i].coords(&s[i]))))
            .collect()
    }

    /// A point of the search axes in the input coordinates.
    fn back(&self, p: &Vec3) -> Vec3 {
        self.center + self.r.transpose() * p
    }

    /// A vector of the search axes in the input axes.
    fn turn_back(&self, v: &Vec3) -> Vec3 {
        self.r.transpose() * v
    }
}

/// Maximises ε_L1 (m = 4) over one contact per polygon (convex, any coordinates as long as `frame`
/// matches them), from the `seeds` and the best coarse-lattice combinations. `None` when no
/// force-closure contacts were found or no equilibrium could be made exact.
pub fn optimize_contacts(
    polygons: [&[Vec3]; 4],
    normals: &[Vec3; 4],
    tangents: &[Vec3; 4],
    mu: f64,
    frame: &WrenchFrame,
    seeds: &[[Vec3; 4]],
    opts: &SearchOptions,
) -> Option<OptimizedContacts> {
    let axes = SearchAxes::new(polygons, normals, tangents, frame, seeds);
    let (charts, normals, tangents, frame) = (&axes.charts, &axes.normals, &axes.tangents, &axes.frame);
    let polygons: [&[Vec3]; 4] = std::array::from_fn(|i| &axes.polygons[i][..]);
    let contacts = |x: &Coords| axes.contacts(x);
    let finite = |e: f64| if e.is_nan() { f64::NEG_INFINITY } else { e };
    let ops = Evaluator {
        exact: &|x| {
            let (e, near) = epsilon_l1_with_facets(&contacts(x), mu, 4, frame, BOUND_NORMALS);
            (finite(e), near)
        },
        at_most: &|x, near, threshold| epsilon_l1_at_most(&contacts(x), mu, 4, frame, near, threshold),
        bound: &|x, near| epsilon_l1_bound(&contacts(x), mu, 4, frame, near),
        wrenches: &|x| primitive_wrenches(&contacts(x), mu, 4, frame),
        frame,
    };
    let mut starts = axes.starts();
    // coarse lattice: every combination scored, the best few kept (ties: first in order)
    let lat: Vec<Vec<[f64; 2]>> = (0..4)
        .map(|i| {
            lattice_points(polygons[i], opts.lattice, 0.0)
                .iter()
                .map(|p| charts[i].project(charts[i].coords(p)))
                .collect()
        })
        .collect();
    let combos: Vec<[[f64; 2]; 4]> = index_combinations(&lat.iter().map(Vec::len).collect::<Vec<_>>())
        .iter()
        .map(|c| std::array::from_fn(|i| lat[i][c[i]]))
        .collect();
    let mut evaluations = combos.len();
    let (best, mut hulls) = best_combinations(&combos, opts.lattice_seeds, &ops);
    starts.extend(best.iter().filter(|s| s.0 > 0.0).map(|s| combos[s.1]));

    let results: Vec<([[f64; 2]; 4], f64, usize, usize)> = starts
        .par_iter()
        .map(|x0| pattern_search(charts, *x0, &ops, opts))
        .collect();
    evaluations += results.iter().map(|r| r.2).sum::<usize>();
    hulls += results.iter().map(|r| r.3).sum::<usize>();
    // best ε; ties to the earliest start, so the answer does not depend on the thread count
    let (x, epsilon, _, _) = results
        .into_iter()
        .reduce(|a, b| if b.1 > a.1 + GAIN * a.1.abs() { b } else { a })?;
    if !(epsilon > 0.0) {
        return None;
    }
    let points: [Vec3; 4] = std::array::from_fn(|i| charts[i].point(x[i]));
    let forces = exact_equilibrium(&points, normals, tangents, mu, frame)?;
    Some(OptimizedContacts {
        points: points.map(|p| axes.back(&p)),
        forces: forces.map(|f| axes.turn_back(&f)),
        value: epsilon,
        evaluations,
        hulls,
    })
}

/// Every `LATTICE_SAMPLE`-th lattice combination is scored exactly first (not a multiple of 3, so the
/// sample covers every face's points).
const LATTICE_SAMPLE: usize = 10;

/// The `keep` best of `points` as (ε, index), best first, ties to the first index, and the hulls built.
/// A sample is scored exactly first; its nearest facets bound every other point, which are then scored
/// most promising first, each round as many as the pool runs at once, until the next bound is below
/// the `keep`-th best so far: no point left can then be among the best, and none of them builds a
/// hull. The answer is the one scoring every point would give.
fn best_combinations(points: &[[[f64; 2]; 4]], keep: usize, eval: &Evaluator<'_>) -> (Vec<(f64, usize)>, usize) {
    let sampled: Vec<usize> = (0..points.len()).step_by(LATTICE_SAMPLE).collect();
    let exact: Vec<(f64, Vec<FacetVertices>)> = sampled.par_iter().map(|&k| (eval.exact)(&points[k])).collect();
    let mut scored: Vec<(f64, usize)> = exact.iter().zip(&sampled).map(|(s, &k)| (s.0, k)).collect();
    let mut hulls = sampled.len();
    if keep == 0 {
        return (Vec::new(), hulls);
    }
    let near: Vec<FacetVertices> = exact
        .iter()
        .flat_map(|s| s.1.iter().take(LATTICE_BOUND_FACETS))
        .copied()
        .collect();
    let below = |bar: f64| bar - REL_ZERO * bar.abs();
    let pruned = |bar: f64, bound: f64| bar > 0.0 && bound < below(bar);
    let best_first = |a: &(f64, usize), b: &(f64, usize)| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1));
    // keeps the `keep` best so far, best first; the ε a point must reach to join them
    let bar_of = |scored: &mut Vec<(f64, usize)>| {
        keep_first(scored, keep, best_first);
        scored.get(keep - 1).map_or(f64::NEG_INFINITY, |s| s.0)
    };
    let bar = bar_of(&mut scored);
    // the sample's bar settles most points with the first facet that bounds them; the least bound, which
    // orders the rest, only for those it does not
    let mut open: Vec<(f64, usize)> = (0..points.len())
        .into_par_iter()
        .filter(|k| k % LATTICE_SAMPLE != 0 && !(bar > 0.0 && (eval.at_most)(&points[*k], &near, below(bar))))
        .map(|k| ((eval.bound)(&points[k], &near), k))
        .collect();
    open.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut open = &open[..];
    while !open.is_empty() {
        let bar = bar_of(&mut scored);
        let round = open
            .iter()
            .take(rayon::current_num_threads())
            .take_while(|b| !pruned(bar, b.0))
            .count();
        if round == 0 {
            break;
        }
        let (now, later) = open.split_at(round);
        scored.par_extend(now.par_iter().map(|&(_, k)| ((eval.exact)(&points[k]).0, k)));
        hulls += round;
        open = later;
    }
    keep_first(&mut scored, keep, best_first);
    (scored, hulls)
}

/// Nearest facets of each sampled lattice combination that bound the others.
const LATTICE_BOUND_FACETS: usize = 8;

/// Every index combination of four ranges, last varying fastest.
fn index_combinations(n: &[usize]) -> Vec<[usize; 4]> {
    let mut out = Vec::with_capacity(n.iter().product());
    for a in 0..n[0] {
        for b in 0..n[1] {
            for c in 0..n[2] {
                for d in 0..n[3] {
                    out.push([a, b, c, d]);
                }
            }
        }
    }
    out
}

/// Pattern search with projection onto the polygons. Each round polls ± every chart axis of every
/// contact, the joint radial move of all four contacts (about their faces' centres) and
/// `random_directions` pseudo-random 8-D directions (a fixed sequence, so runs repeat exactly): ε is
/// a minimum over hull facets, and at its kinks only moves of several contacts together gain. A
/// gaining move is repeated while it gains; the step halves when a round gains nothing. Ends after at
/// most `opts.max_evaluations` evaluations. A poll that the current point's facet normals already
/// bound below the gain needed builds no hull (same decision, so the same path). Returns the point, its
/// ε, the evaluations and the hulls built.
fn pattern_search(
    charts: &[Chart; 4],
    x: [[f64; 2]; 4],
    eval: &Evaluator<'_>,
    opts: &SearchOptions,
) -> ([[f64; 2]; 4], f64, usize, usize) {
    let (e, near) = (eval.exact)(&x);
    let mut walk = Walk {
        x,
        e,
        near,
        evaluations: 1,
        hulls: 1,
    };
    let mut step = opts.first_step;
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut dirs: Vec<[[f64; 2]; 4]> = Vec::new();
    let mut ascent = ascent::Ascent::default();
    'rounds: while step >= opts.min_step {
        let mut gained = false;
        // linearised steps first, while they gain: they follow the ridges of ε that polls zig-zag across
        while walk.e > 0.0 && walk.evaluations < opts.max_evaluations {
            let w = (eval.wrenches)(&walk.x);
            let Some(y) = ascent.step(charts, &walk.x, &w, eval.frame, &walk.near, step, walk.threshold()) else {
                break;
            };
            if !walk.try_move(y, eval) {
                break;
            }
            gained = true;
        }
        dirs.clear();
        for i in 0..4 {
            for d in 0..2 {
                let mut u = [[0.0; 2]; 4];
                u[i][d] = 1.0;
                dirs.push(u);
            }
        }
        dirs.push(walk.x.map(|p| {
            let r = p[0].hypot(p[1]);
            if r > 0.0 {
                [p[0] / r, p[1] / r]
            } else {
                [0.0, 0.0]
            }
        }));
        for _ in 0..opts.random_directions {
            let mut u = [[0.0; 2]; 4];
            for p in u.iter_mut().flatten() {
                rng = rng.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *p = (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            let norm = u.iter().flatten().map(|v| v * v).sum::<f64>().sqrt();
            dirs.push(u.map(|p| [p[0] / norm, p[1] / norm]));
        }
        for u in &dirs {
            for sign in [1.0, -1.0] {
                loop {
                    let x = walk.x;
                    let y: [[f64; 2]; 4] = std::array::from_fn(|i| {
                        let h = sign * step * charts[i].radius;
                        charts[i].project([x[i][0] + h * u[i][0], x[i][1] + h * u[i][1]])
                    });
                    let moved = (0..4)
                        .map(|i| sub2(y[i], x[i])[0].hypot(sub2(y[i], x[i])[1]) / charts[i].radius)
                        .fold(0.0, f64::max);
                    if !(moved >= MIN_MOVE * step) {
                        break;
                    }
                    if walk.evaluations >= opts.max_evaluations {
                        break 'rounds;
                    }
                    if !walk.try_move(y, eval) {
                        break;
                    }
                    gained = true;
                }
            }
        }
        if !gained {
            step *= 0.5;
        }
    }
    (walk.x, walk.e, walk.evaluations, walk.hulls)
}

/// A local search's current point with its ε and nearest facets, and the evaluations and hulls spent.
struct Walk {
    x: Coords,
    e: f64,
    near: Vec<FacetVertices>,
    evaluations: usize,
    hulls: usize,
}

impl Walk {
    /// The ε a move must exceed to count as a gain.
    fn threshold(&self) -> f64 {
        self.e + GAIN * self.e.abs().max(REL_ZERO)
    }

    /// Moves to `y` if its ε exceeds [`Self::threshold`]; a move that the current facets' bound already
    /// rejects builds no hull (the decision exact values would make, so the same path).
    fn try_move(&mut self, y: Coords, eval: &Evaluator<'_>) -> bool {
        self.evaluations += 1;
        let threshold = self.threshold();
        if (eval.at_most)(&y, &self.near, threshold) {
            return false;
        }
        let (ey, near) = (eval.exact)(&y);
        self.hulls += 1;
        let gains = ey > threshold;
        if gains {
            (self.x, self.e, self.near) = (y, ey, near);
        }
        gains
    }
}

/// Unit force directions of an exact equilibrium strictly inside the cones: the exact-cone margin's
/// solution, corrected by the least-norm change that zeroes the net wrench (the solver's own balance
/// is only good to its tolerance). `None` if a corrected force leaves its cone.
pub fn exact_equilibrium(
    points: &[Vec3; 4],
    normals: &[Vec3; 4],
    tangents: &[Vec3; 4],
    mu: f64,
    frame: &WrenchFrame,
) -> Option<[Vec3; 4]> {
    let contacts: Vec<ContactPoint> = (0..4)
        .map(|i| ContactPoint::new(points[i], normals[i], tangents[i]))
        .collect();
    let (_, f) = max_margin_forces(&contacts, mu, frame)?;
    let mut w = SMatrix::<f64, 6, 12>::zeros();
    let mut x = SVector::<f64, 12>::zeros();
    for i in 0..4 {
        let rel = (points[i] - frame.center_of_mass) / frame.torque_scale;
        for d in 0..3 {
            let mut e = Vec3::zeros();
            e[d] = 1.0;
            let t = rel.cross(&e);
            w[(d, 3 * i + d)] = 1.0;
            for k in 0..3 {
                w[(3 + k, 3 * i + d)] = t[k];
            }
            x[3 * i + d] = f[i][d];
        }
    }
    // two rounds of x ← x − Wᵀ(WWᵀ)⁻¹Wx: the second removes what rounding left of the first
    let gram = (w * w.transpose()).cholesky()?;
    for _ in 0..2 {
        x -= w.transpose() * gram.solve(&(w * x));
    }
    let forces: [Vec3; 4] = std::array::from_fn(|i| Vec3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]));
    let alpha = mu.atan();
    forces
        .iter()
        .zip(normals)
        .all(|(f, n)| f.norm() > 0.0 && crate::geom::angle_between(f, n) < alpha)
        .then(|| forces.map(|f| f.normalize()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_keeps_inner_points_and_clamps_outer_ones() {
        let square = [
            Vec3::new(0., 0., 0.),
            Vec3::new(1., 0., 0.),
            Vec3::new(1., 1., 0.),
            Vec3::new(0., 1., 0.),
        ];
        let c = Chart::new(&square, Vec3::z(), Vec3::x());
        let inner = c.coords(&Vec3::new(0.3, 0.6, 0.));
        assert_eq!(c.project(inner), inner);
        let p = c.point(c.project(c.coords(&Vec3::new(2.0, 0.5, 0.))));
        assert!((p - Vec3::new(1.0, 0.5, 0.)).norm() < 1e-12, "{p}");
        let p = c.point(c.project(c.coords(&Vec3::new(-1.0, -3.0, 0.))));
        assert!(p.norm() < 1e-12, "{p}");
    }
}
