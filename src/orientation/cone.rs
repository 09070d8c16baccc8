//! The trihedra T_i and the largest cone *C_i ⊆ T_i ∩ C_i about each force direction.

use crate::core::tolerance::{CONE_SLACK, REL_ZERO, ROUNDOFF, UNDERFLOW};
use crate::core::Friction;
use crate::geom::Vec3;
use nalgebra::Matrix3;

/// The four half-space normals bounding T_i (x ∈ T_i ⇔ g·x ≥ 0 for each), from the planes Π_jkr through
/// the origin parallel to the triangles of tips of *n. +S_i contains *n_i.
pub fn trihedra(star: &[Vec3; 4]) -> [[Vec3; 4]; 4] {
    let h: [Vec3; 4] = std::array::from_fn(|i| {
        let t: [Vec3; 3] = std::array::from_fn(|k| star[if k < i { k } else { k + 1 }]);
        let mut h = (t[1] - t[0]).cross(&(t[2] - t[0])).normalize();
        if h.dot(&star[i]) < 0.0 {
            h = -h;
        }
        h
    });
    std::array::from_fn(|i| std::array::from_fn(|j| if j == i { h[j] } else { -h[j] }))
}

/// Largest circular cone (axis, half-angle) inside C ∩ {x : g_k·x ≥ 0}, C the cone of half-angle α about
/// the unit axis n.
///
/// The clearance of an axis a (the largest cone about a that fits) is min(α − ∠(a, n), asin(g_k·a));
/// its superlevel sets are intersections of caps smaller than a hemisphere, so the optimum is unique
/// and is a KKT point with one to three active constraints. Candidates for each active set are tried
/// likeliest first; a candidate whose active gradients hold 0 in their convex hull (optimal for the
/// relaxation to its active set) and that meets every other constraint is optimal outright. Should
/// rounding leave every candidate uncertified, the best of them all is the optimum, as in a plain
/// enumeration. Candidates are compared by the sine of their clearance (monotone on the clearances
/// that matter), which needs no trigonometry.
pub fn largest_inscribed_cone(n: &Vec3, fr: &Friction, g: &[Vec3; 4]) -> (Vec3, f64) {
    let cone = Cone {
        n: *n,
        sin_alpha: fr.sin_alpha,
        cos_alpha: fr.cos_alpha,
        g: *g,
    };
    let (axis, sine) = cone.optimum();
    (axis, sine.clamp(-1.0, 1.0).asin())
}

/// The data of one cone search.
struct Cone {
    n: Vec3,
    sin_alpha: f64,
    cos_alpha: f64,
    g: [Vec3; 4],
}

/// Pairs and triples of plane indices.
const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
const TRIPLES: [(usize, usize, usize); 4] = [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)];

/// Whether 0 lies in the convex hull of three tangent vectors at a, given as the triple products
/// a·(u×v) of consecutive pairs: all of one sign.
fn surrounds(d: [f64; 3]) -> bool {
    d.iter().all(|&x| x >= 0.0) || d.iter().all(|&x| x <= 0.0)
}

impl Cone {
    /// sin(α − ∠(a, n)) for unit a; −2 (below every plane term) when α − ∠(a, n) < −π/2, where the
    /// sine stops being monotone.
    #[inline]
    fn cap_sin(&self, a: &Vec3) -> f64 {
        let c = a.dot(&self.n);
        if c < -self.sin_alpha {
            return -2.0;
        }
        self.sin_alpha * c - self.cos_alpha * a.cross(&self.n).norm()
    }

    /// Sine of the clearance of unit a.
    #[inline]
    fn score(&self, a: &Vec3) -> f64 {
        self.g.iter().fold(self.cap_sin(a), |d, gk| d.min(gk.dot(a)))
    }

    /// The optimal axis and the sine of its clearance.
    fn optimum(&self) -> (Vec3, f64) {
        let n = self.n;
        let s_n = self.score(&n);
        if s_n >= self.sin_alpha - CONE_SLACK {
            return (n, s_n);
        }
        let mut best = (n, s_n);
        // Scores a candidate, keeps the best, and says whether it is certified: its score reaches the
        // common value `v` of its active constraints (so it meets all the others).
        let mut certify = |a: Vec3, v: f64| -> Option<(Vec3, f64)> {
            if !a.iter().all(|x| x.is_finite()) {
                return None;
            }
            let s = self.score(&a);
            if s > best.1 {
                best = (a, s);
            }
            (s >= v - CONE_SLACK).then_some((a, s))
        };
        // Cap and one plane: tilt the axis away from plane k by half the deficit, t = (α − β_k)/2,
        // value sin(α − t). Each candidate that fails names the plane it violates most; the optimum
        // usually has the tightest plane and that one active, so those pairs are tried first.
        let mut order = [(f64::NEG_INFINITY, 0usize, 0usize); 4];
        for (k, gk) in self.g.iter().enumerate() {
            let sin_beta = gk.dot(&n).clamp(-1.0, 1.0);
            let cos_beta = (1.0 - sin_beta * sin_beta).sqrt();
            // sin and cos of 2t = α − β, then of t by the half-angle formulas (the accurate pair)
            let s2 = self.sin_alpha * cos_beta - self.cos_alpha * sin_beta;
            let c2 = self.cos_alpha * cos_beta + self.sin_alpha * sin_beta;
            if !(s2 > 0.0 || c2 < 0.0) {
                continue; // t ≤ 0: the cap alone clears plane k
            }
            let (st, ct) = if c2 >= 0.0 {
                let ct = ((1.0 + c2) / 2.0).sqrt();
                (s2 / (2.0 * ct), ct)
            } else {
                let st = ((1.0 - c2) / 2.0).sqrt();
                (st, s2 / (2.0 * st))
            };
            let Some(away) = (n * sin_beta - gk).try_normalize(ROUNDOFF) else {
                continue;
            };
            let a = (n * ct - away * st).normalize();
            if let Some(found) = certify(a, self.sin_alpha * ct - self.cos_alpha * st) {
                return found;
            }
            let worst = (0..4)
                .filter(|&l| l != k)
                .min_by(|&x, &y| self.g[x].dot(&a).total_cmp(&self.g[y].dot(&a)));
            order[k] = (1.0 - ct, k, worst.expect("three other planes"));
        }
        order.sort_by(|x, y| y.0.total_cmp(&x.0));
        let hinted = order
            .iter()
            .filter(|o| o.0 > f64::NEG_INFINITY)
            .map(|o| (o.1.min(o.2), o.1.max(o.2)));
        let mut tried = 0u32;
        // cap and two planes
        for (j, k) in hinted.chain(PAIRS) {
            let bit = 1 << (4 * j + k);
            if tried & bit != 0 {
                continue;
            }
            tried |= bit;
            if let Some((a, kkt)) = self.cap_and_two_planes(j, k) {
                let v = if kkt {
                    self.g[j].dot(&a).min(self.g[k].dot(&a))
                } else {
                    f64::INFINITY
                };
                if let Some(found) = certify(a, v) {
                    return found;
                }
            }
        }
        // three planes: the incentre of their spherical triangle
        for &(j, k, l) in &TRIPLES {
            let (gj, gk, gl) = (self.g[j], self.g[k], self.g[l]);
            let m = Matrix3::from_rows(&[gj.transpose(), gk.transpose(), gl.transpose()]);
            let Some(inv) = m.try_inverse() else { continue };
            let a = inv * Vec3::new(1.0, 1.0, 1.0);
            if !(a.norm() > 0.0) {
                continue;
            }
            let a = a.normalize();
            let a = if gj.dot(&a) >= 0.0 { a } else { -a };
            let kkt = surrounds([a.dot(&gj.cross(&gk)), a.dot(&gk.cross(&gl)), a.dot(&gl.cross(&gj))]);
            let v = if kkt {
                gj.dot(&a).min(gk.dot(&a)).min(gl.dot(&a))
            } else {
                f64::INFINITY
            };
            if let Some(found) = certify(a, v) {
                return found;
            }
        }
        // two planes: the lune's bisector (always a KKT point of its pair)
        for &(j, k) in &PAIRS {
            let sum = self.g[j] + self.g[k];
            if sum.norm() > REL_ZERO {
                let a = sum.normalize();
                if let Some(found) = certify(a, self.g[j].dot(&a).min(self.g[k].dot(&a))) {
                    return found;
                }
            }
        }
        best
    }

    /// The axis equidistant from planes j and k whose distance to them equals its clearance inside the
    /// cap, with whether it is a KKT point of the three (0 in the hull of the three gradients; the
    /// clamped ends of the search never are). On the bisector great circle, from the cap's peak pn
    /// towards the planes' peak pg, plane distance minus cap clearance increases strictly, so its one
    /// root is found by Newton's method kept inside a shrinking bracket, in u = tan(t/2) so that no
    /// step needs trigonometry.
    fn cap_and_two_planes(&self, j: usize, k: usize) -> Option<(Vec3, bool)> {
        let (gj, gk, n) = (&self.g[j], &self.g[k], &self.n);
        let axis = gj - gk;
        if axis.norm() < REL_ZERO {
            return None;
        }
        let axis = axis.normalize();
        let proj = |v: &Vec3| -> Option<(Vec3, f64)> {
            let p = v - axis * axis.dot(v);
            let len = p.norm();
            (len > REL_ZERO).then(|| (p / len, len))
        };
        let ((pn, b), (pg, a_len)) = (proj(n)?, proj(gj)?);
        // a(t) = cos t·pn + sin t·e; n·a = B cos t, gj·a = A cos(t − span)
        let (cs, perp) = (pn.dot(&pg), pg - pn * pn.dot(&pg));
        let sn = perp.norm();
        let (sa, ca) = (self.sin_alpha, self.cos_alpha);
        // h = sin(plane distance) − sin(cap clearance) and dh/dt; None where the clearance is below
        // −π/2 (h > 0 there)
        let h = |c: f64, s: f64| -> Option<(f64, f64)> {
            let bc = b * c;
            if bc < -sa {
                return None;
            }
            let root = (1.0 - bc * bc).max(0.0).sqrt();
            let value = a_len * (cs * c + sn * s) - sa * bc + ca * root;
            let slope = a_len * (sn * c - cs * s) + sa * b * s + if root > 0.0 { ca * b * bc * s / root } else { 0.0 };
            Some((value, slope))
        };
        if h(1.0, 0.0).is_some_and(|(v, _)| v >= 0.0) || sn < UNDERFLOW {
            return Some((pn, false));
        }
        if h(cs, sn).is_some_and(|(v, _)| v <= 0.0) {
            return Some((pg, false));
        }
        let e = perp / sn;
        let at = |u: f64| {
            let q = 1.0 + u * u;
            ((1.0 - u * u) / q, 2.0 * u / q)
        };
        // u = tan(t/2) runs over [0, tan(span/2)]
        let (mut lo, mut hi) = (0.0, sn / (1.0 + cs));
        let mut u = 0.5 * hi;
        for _ in 0..100 {
            let (c, s) = at(u);
            let next = match h(c, s) {
                Some((v, slope)) => {
                    if v == 0.0 {
                        break;
                    }
                    if v < 0.0 {
                        lo = u;
                    } else {
                        hi = u;
                    }
                    // dt/du = 2/(1 + u²)
                    let newton = u - v * (1.0 + u * u) / (2.0 * slope);
                    if newton > lo && newton < hi {
                        newton
                    } else {
                        0.5 * (lo + hi)
                    }
                }
                None => {
                    hi = u;
                    0.5 * (lo + hi)
                }
            };
            let done = (next - u).abs() <= ROUNDOFF * u.max(1.0) || hi - lo <= ROUNDOFF * hi.max(1.0);
            u = next;
            if done {
                break;
            }
        }
        let (c, s) = at(u);
        let a = (pn * c + e * s).normalize();
        Some((
            a,
            surrounds([a.dot(&n.cross(gj)), a.dot(&gj.cross(gk)), a.dot(&gk.cross(n))]),
        ))
    }
}
