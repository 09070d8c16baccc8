//! Grasp quality metrics in wrench space (docs/method.md §3): Ferrari–Canny ε with L1 and L∞ force bounds on
//! linearised cones, the grasp-wrench-space volume, and exact-cone force closure by second-order cone
//! programming. Also the paper's Table 2 brute-force optimum over lattice contact points.

mod bound;
pub mod capacity;
pub mod hull;
mod linf;
mod registry;
mod socp;

use crate::geom::{tangent_basis, Vec3};
use rayon::prelude::*;

pub use bound::{epsilon_l1_at_most, epsilon_l1_bound, epsilon_l1_with_facets, FacetVertices};
pub use registry::{
    grasp_metrics, GraspMetric, GraspMetrics, JsonMetric, MetricInput, MetricKey, MetricValue, MetricsJson,
    UnknownMetric, METRICS,
};
pub use socp::{exact_cone_margin, max_margin_forces, min_mu, ExactConeMargin, MinMu, MIN_MU_CAP};

/// A point contact with Coulomb friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactPoint {
    /// The contact position, in object coordinates.
    pub point: Vec3,
    /// Inward unit normal of the surface at `point`.
    pub normal: Vec3,
    /// t₁ of the linearised cone: a unit vector perpendicular to `normal` that moves with the object
    /// (`Face::cone_tangent`), so no metric depends on the pose (docs/method.md §3).
    pub tangent: Vec3,
}

impl ContactPoint {
    /// The contact at `point` on a face of inward unit `normal` whose cones are turned by `tangent`.
    pub fn new(point: Vec3, normal: Vec3, tangent: Vec3) -> ContactPoint {
        ContactPoint { point, normal, tangent }
    }

    /// The contact with its cone turned by world axes (`ConeFrame::World`), as the oracle turns it.
    pub fn world(point: Vec3, normal: Vec3) -> ContactPoint {
        ContactPoint::new(point, normal, tangent_basis(&normal).0)
    }

    /// t₁ and t₂ = n × t₁ (a right-handed frame with the normal).
    pub fn tangents(&self) -> (Vec3, Vec3) {
        (self.tangent, self.normal.cross(&self.tangent))
    }
}

use crate::core::WrenchFrame;

/// The grasp in its own frame: positions (p − c_m)/r_max, every vector in the axes (t₁, t₂, n) of the first
/// contact, and the rotation R (rows t₁, t₂, n) that took world vectors there. Every metric is invariant
/// under this motion and scaling of the wrench space, so computed here they take the same numbers in
/// every pose of the object up to this one transform's rounding: a hull's pivots and a solver's
/// equilibration, which do depend on the axes, see the same input. Empty contacts are returned as given.
pub fn in_own_frame(contacts: &[ContactPoint], frame: &WrenchFrame) -> (Vec<ContactPoint>, nalgebra::Matrix3<f64>) {
    let Some(first) = contacts.first() else {
        return (Vec::new(), nalgebra::Matrix3::identity());
    };
    let (t1, t2) = first.tangents();
    let r = nalgebra::Matrix3::from_rows(&[t1.transpose(), t2.transpose(), first.normal.transpose()]);
    let own = contacts
        .iter()
        .map(|c| ContactPoint {
            point: r * ((c.point - frame.center_of_mass) / frame.torque_scale),
            normal: r * c.normal,
            tangent: r * c.tangent,
        })
        .collect();
    (own, r)
}

/// The 6-D wrench (f, (p − c) × f / r_max) of force `f` applied at `p`.
fn wrench(p: &Vec3, f: &Vec3, frame: &WrenchFrame) -> [f64; 6] {
    let t = (p - frame.center_of_mass).cross(f) / frame.torque_scale;
    [f.x, f.y, f.z, t.x, t.y, t.z]
}

/// m primitive forces f_k = n + μ(cos θ_k t1 + sin θ_k t2), θ_k = 2πk/m, t1 the contact's `tangent`,
/// per contact, contact-major,
/// as wrenches (f, (p − c) × f / r_max) — docs/method.md §3. The pyramid is inscribed in the exact cone.
pub fn primitive_wrenches(contacts: &[ContactPoint], mu: f64, m: usize, frame: &WrenchFrame) -> Vec<[f64; 6]> {
    let mut out = Vec::with_capacity(contacts.len() * m);
    for c in contacts {
        let (t1, t2) = c.tangents();
        for k in 0..m {
            let th = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            let f = c.normal + mu * (th.cos() * t1 + th.sin() * t2);
            out.push(wrench(&c.point, &f, frame));
        }
    }
    out
}

/// Distance from the origin to the boundary of conv(points), 0 when the origin is not strictly inside
/// or the points do not span 6-D, NaN when the hull cannot be built reliably (`HullError::Inconsistent`,
/// which happens on some inputs that are near-degenerate at 1e-7: a wrong 0 would read "not closure").
/// Only the facet nearest the origin is needed, so only the hull near the origin is built
/// ([`hull::nearest_facets`]).
fn origin_depth(points: &[[f64; 6]]) -> f64 {
    depth_of(&hull::nearest_facets(points, 1))
}

fn depth_of(hull: &Result<Vec<hull::Facet<6>>, hull::HullError>) -> f64 {
    match hull {
        Ok(facets) => facets.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min).max(0.0),
        Err(hull::HullError::Degenerate { .. }) => 0.0,
        Err(hull::HullError::Inconsistent) => f64::NAN,
    }
}

/// Ferrari–Canny ε with Σ normal forces ≤ 1: the largest origin-centred ball inside conv(all primitive
/// wrenches). 0 means not force-closure (for the linearised cones).
pub fn epsilon_l1(contacts: &[ContactPoint], mu: f64, m: usize, frame: &WrenchFrame) -> f64 {
    origin_depth(&primitive_wrenches(contacts, mu, m, frame))
}

/// ε_L1 ([`epsilon_l1`]) with m-sided pyramids.
pub struct EpsilonL1 {
    /// Sides of each contact's pyramid.
    pub m: usize,
}

impl GraspMetric for EpsilonL1 {
    type Value = f64;
    fn compute(&self, g: &MetricInput) -> f64 {
        epsilon_l1(g.contacts, g.mu, self.m, g.frame)
    }
}

/// Ferrari–Canny ε with each normal force ≤ 1: the same depth for the Minkowski sum over contacts of
/// conv(0, w_i1..w_im), from the summands' faces (`linf`); 0 when the sum does not span 6-D, decided as
/// the hull decides it.
pub fn epsilon_linf(contacts: &[ContactPoint], mu: f64, m: usize, frame: &WrenchFrame) -> f64 {
    let w = primitive_wrenches(contacts, mu, m, frame);
    if contacts.is_empty() || hull::spans_full_dimension(&minkowski_points(&w, m)).is_err() {
        return 0.0;
    }
    linf::minkowski_depth(&w, m)
}

/// ε_L∞ ([`epsilon_linf`]) with m-sided pyramids.
pub struct EpsilonLinf {
    /// Sides of each contact's pyramid.
    pub m: usize,
}

impl GraspMetric for EpsilonLinf {
    type Value = f64;
    fn compute(&self, g: &MetricInput) -> f64 {
        epsilon_linf(g.contacts, g.mu, self.m, g.frame)
    }
}

/// [`epsilon_linf`] by a 6-D hull of the (m+1)^n sums of one choice per contact: the reference the
/// faster method is tested against. NaN when the hull cannot be built reliably.
pub fn epsilon_linf_by_hull(contacts: &[ContactPoint], mu: f64, m: usize, frame: &WrenchFrame) -> f64 {
    let w = primitive_wrenches(contacts, mu, m, frame);
    // the sum's support is the sum of the summands' (each max(0, max_k n·w_k)): (m+1)·n dot products
    // per facet in the hull's final check instead of (m+1)^n
    let support = |n: &[f64; 6]| -> f64 {
        w.chunks(m)
            .map(|contact| {
                contact
                    .iter()
                    .map(|wk| (0..6).map(|i| n[i] * wk[i]).sum::<f64>())
                    .fold(0.0, f64::max)
            })
            .sum()
    };
    depth_of(&hull::convex_hull_with_support(&minkowski_points(&w, m), support))
}

fn minkowski_points(w: &[[f64; 6]], m: usize) -> Vec<[f64; 6]> {
    let mut sums = vec![[0.0; 6]];
    for contact in w.chunks(m) {
        let mut next = Vec::with_capacity(sums.len() * (m + 1));
        for s in &sums {
            next.push(*s);
            for wk in contact {
                let mut x = *s;
                for i in 0..6 {
                    x[i] += wk[i];
                }
                next.push(x);
            }
        }
        sums = next;
    }
    sums
}

/// 6-D volume of conv(all primitive wrenches); 0 when they do not span 6-D, NaN when the hull fails.
pub fn gws_volume(contacts: &[ContactPoint], mu: f64, m: usize, frame: &WrenchFrame) -> f64 {
    let w = primitive_wrenches(contacts, mu, m, frame);
    match hull::convex_hull(&w) {
        Ok(facets) => hull::volume(&w, &facets),
        Err(hull::HullError::Degenerate { .. }) => 0.0,
        Err(hull::HullError::Inconsistent) => f64::NAN,
    }
}

/// The GWS volume ([`gws_volume`]) with m-sided pyramids: the one metric that needs the whole hull.
pub struct GwsVolume {
    /// Sides of each contact's pyramid.
    pub m: usize,
}

impl GraspMetric for GwsVolume {
    type Value = f64;
    fn compute(&self, g: &MetricInput) -> f64 {
        gws_volume(g.contacts, g.mu, self.m, g.frame)
    }
}

/// The largest tangential / normal ratio of the planned forces over the contacts they load: the friction
/// the plan relies on (≤ μ for forces inside their cones), where min μ is what the contacts could make do
/// with. `None` without planned forces or with none loading a contact; infinite where a force pulls.
pub struct FrictionRatio;

impl GraspMetric for FrictionRatio {
    type Value = Option<f64>;
    fn compute(&self, g: &MetricInput) -> Option<f64> {
        g.forces?
            .iter()
            .zip(g.contacts)
            .filter(|(f, _)| f.norm() > 0.0)
            .map(|(f, c)| match f.dot(&c.normal) {
                normal if normal > 0.0 => (f - c.normal * normal).norm() / normal,
                _ => f64::INFINITY,
            })
            .reduce(f64::max)
    }
}

/// Candidate contact points on a convex polygon, exactly the oracle's `optimum.py` rule: shrink the polygon
/// towards its vertex mean by `inset`, fan-triangulate it from the first vertex, put a barycentric lattice of
/// step 1/(s+1) (offset 0.33) on every triangle with the smallest s giving at least `k` points (s ≤ 31), and
/// keep `k` of them evenly spaced by index (numpy's `linspace(...).round()`, ties to even).
pub fn lattice_points(polygon: &[Vec3], k: usize, inset: f64) -> Vec<Vec3> {
    if polygon.len() < 3 || k == 0 {
        return Vec::new();
    }
    let c = polygon.iter().sum::<Vec3>() / polygon.len() as f64;
    let p: Vec<Vec3> = polygon.iter().map(|v| c + (v - c) * (1.0 - inset)).collect();
    let mut s = 1usize;
    let pts = loop {
        let mut pts = Vec::new();
        let div = (s + 1) as f64;
        for i in 1..p.len() - 1 {
            let (a, b, cc) = (p[0], p[i], p[i + 1]);
            for u in 0..=s {
                for w in 0..=(s - u) {
                    pts.push(a + (b - a) * (u as f64 + 0.33) / div + (cc - a) * (w as f64 + 0.33) / div);
                }
            }
        }
        if pts.len() >= k || s > 30 {
            break pts;
        }
        s += 1;
    };
    let last = pts.len() - 1;
    if k == 1 {
        return vec![pts[0]];
    }
    let step = last as f64 / (k - 1) as f64;
    (0..k)
        .map(|i| {
            if i == k - 1 {
                pts[last]
            } else {
                pts[((i as f64 * step).round_ties_even() as usize).min(last)]
            }
        })
        .collect()
}

/// The paper's Table 2 reference: `k` lattice points per face (`lattice_points`, inset 0.05), every
/// combination of one point per face scored by ε_L1 with the 4-sided pyramid; each face is given as its
/// polygon, inward normal and cone tangent. Returns the best ε and its points; ties go to the first combination in the oracle's
/// order (last face varying fastest), so the answer does not depend on the thread count. A combination
/// whose hull fails (ε = NaN) is skipped.
pub fn brute_force_optimum(
    faces: &[(Vec<Vec3>, Vec3, Vec3); 4],
    k: usize,
    mu: f64,
    frame: &WrenchFrame,
    progress: Option<&indicatif::ProgressBar>,
) -> (f64, [Vec3; 4]) {
    const M: usize = 4;
    let cand: Vec<Vec<Vec3>> = faces.iter().map(|(poly, ..)| lattice_points(poly, k, 0.05)).collect();
    // Primitive wrenches of every candidate, computed once: each combination only gathers 16 of them.
    let wrenches: Vec<Vec<[[f64; 6]; M]>> = cand
        .iter()
        .zip(faces.iter())
        .map(|(pts, (_, n, t))| {
            pts.iter()
                .map(|p| {
                    let w = primitive_wrenches(&[ContactPoint::new(*p, *n, *t)], mu, M, frame);
                    [w[0], w[1], w[2], w[3]]
                })
                .collect()
        })
        .collect();
    let n: Vec<usize> = cand.iter().map(Vec::len).collect();
    if n.contains(&0) {
        let first = |f: &(Vec<Vec3>, Vec3, Vec3)| f.0.first().copied().unwrap_or_else(Vec3::zeros);
        return (
            0.0,
            [first(&faces[0]), first(&faces[1]), first(&faces[2]), first(&faces[3])],
        );
    }
    let inner = n[2] * n[3];
    let (best, idx) = (0..n[0] * n[1])
        .into_par_iter()
        .map(|outer| {
            let (a, b) = (outer / n[1], outer % n[1]);
            let mut pts = [[0.0; 6]; 4 * M];
            pts[..M].copy_from_slice(&wrenches[0][a]);
            pts[M..2 * M].copy_from_slice(&wrenches[1][b]);
            let mut best = (f64::NEG_INFINITY, usize::MAX);
            for j in 0..inner {
                let (c, d) = (j / n[3], j % n[3]);
                pts[2 * M..3 * M].copy_from_slice(&wrenches[2][c]);
                pts[3 * M..].copy_from_slice(&wrenches[3][d]);
                let e = origin_depth(&pts);
                if e > best.0 {
                    best = (e, outer * inner + j);
                }
            }
            if let Some(pb) = progress {
                pb.inc(inner as u64);
            }
            best
        })
        .reduce(
            || (f64::NEG_INFINITY, usize::MAX),
            |x, y| if y.0 > x.0 || (y.0 == x.0 && y.1 < x.1) { y } else { x },
        );
    let (a, rest) = (idx / (n[1] * inner), idx % (n[1] * inner));
    let (b, j) = (rest / inner, rest % inner);
    (best, [cand[0][a], cand[1][b], cand[2][j / n[3]], cand[3][j % n[3]]])
}
