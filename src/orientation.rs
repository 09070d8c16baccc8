//! Orientation phase (paper §4.1): which 4-face sets admit forces f_i ∈ C_i that positively span R³,
//! and the force directions n_fi used from then on.
//!
//! Two tests decide the same question (docs/method.md F1; a property test keeps them equal):
//! - [`passes_delta`]: the exact criterion δ = dist(0, conv(n_1..n_4)) < sin α;
//! - [`passes_proposition1`]: the paper's test (0 ∈ conv, else Proposition 1 with the face nearest to
//!   the origin taken by Euclidean distance to the triangle, not to its plane).
//!
//! Force directions follow the paper (auxiliary *n_i, trihedra T_i, largest cones *C_i ⊆ T_i ∩ C_i,
//! axes n_fi) with one change, docs/method.md F2: *n_i = n_i only when the n_i already positively span R³
//! with margin; otherwise *n_i are chosen strictly inside C_i so that they do (see [`star_normals`]),
//! which makes every T_i ∩ C_i non-empty.

use crate::core::tolerance::{CONE_SLACK, REL_ZERO, ROUNDOFF, SEGMENT_GRAM_ZERO, UNDERFLOW};
use crate::core::Friction;
use crate::geom::Vec3;
use nalgebra::{Matrix3, Matrix4x3, Vector4};

/// The point of conv(p_1..p_4) nearest to the origin, with its convex weights.
#[derive(Clone, Copy, Debug)]
pub struct HullDistance {
    pub distance: f64,
    pub point: Vec3,
    pub weights: [f64; 4],
}

/// Distance from the origin to the convex hull of four points, by enumerating the 15 sub-simplices
/// (vertices, edges, triangles, the tetrahedron): the minimum over those whose affine minimiser has
/// non-negative weights. Degenerate sub-simplices are skipped; their lower faces cover them.
///
/// Fewer are tried where that cannot change the answer: when the origin is inside the tetrahedron it is
/// its own nearest point, and otherwise the nearest point lies on a facet the origin sees (one whose
/// opposite vertex has a negative barycentric weight), so only those facets' sub-simplices are tried.
pub fn hull_distance(p: &[Vec3; 4]) -> HullDistance {
    if let Some((w, q)) = affine_minimiser(p, 15) {
        return HullDistance {
            distance: q.norm(),
            point: q,
            weights: w,
        };
    }
    // masks allowed: sub-simplices of the visible facets (facet i omits point i); all when degenerate
    let d = [p[1] - p[0], p[2] - p[0], p[3] - p[0]];
    let vol = d[0].dot(&d[1].cross(&d[2]));
    let scale: f64 = d.iter().map(|v| v.norm_squared()).fold(0.0, f64::max);
    let mut allowed = 0xFFFFu32;
    if vol * vol > REL_ZERO * scale * scale * scale {
        // barycentric weights of the origin, up to the common factor 1/vol
        let w123 = [
            p[1].dot(&p[2].cross(&p[3])),
            -p[0].dot(&p[2].cross(&p[3])),
            p[0].dot(&p[1].cross(&p[3])),
            -p[0].dot(&p[1].cross(&p[2])),
        ];
        allowed = 0;
        for (i, wi) in w123.iter().enumerate() {
            if wi * vol.signum() <= REL_ZERO * vol.abs() {
                let facet = 15 & !(1u32 << i);
                // every non-empty sub-mask of the facet
                let mut m = facet;
                while m != 0 {
                    allowed |= 1 << m;
                    m = (m - 1) & facet;
                }
            }
        }
    }
    let mut best = HullDistance {
        distance: f64::INFINITY,
        point: Vec3::zeros(),
        weights: [0.0; 4],
    };
    for mask in 1u32..15 {
        if allowed & (1 << mask) == 0 {
            continue;
        }
        if let Some((w, q)) = affine_minimiser(p, mask) {
            let d = q.norm();
            if d < best.distance {
                best = HullDistance {
                    distance: d,
                    point: q,
                    weights: w,
                };
            }
        }
    }
    best
}

/// Minimiser of |Σ w_i p_i| over the affine hull of the points in `mask` (bit i = point i), if its
/// weights are all ≥ 0. Fixed-size arrays: this runs once per candidate in the screens' inner loops.
#[inline]
fn affine_minimiser(p: &[Vec3; 4], mask: u32) -> Option<([f64; 4], Vec3)> {
    let mut idx = [0usize; 4];
    let mut len = 0;
    for i in 0..4 {
        if mask & (1 << i) != 0 {
            idx[len] = i;
            len += 1;
        }
    }
    let idx = &idx[..len];
    let p0 = p[idx[0]];
    let k = idx.len() - 1;
    let mut w = [0.0; 4];
    if k == 0 {
        w[idx[0]] = 1.0;
        return Some((w, p0));
    }
    // Gram system: minimise |p0 + D y|², D = [p_i - p0]: (DᵀD) y = -Dᵀ p0.
    let mut d = [Vec3::zeros(); 3];
    for a in 0..k {
        d[a] = p[idx[a + 1]] - p0;
    }
    let d = &d[..k];
    let scale: f64 = d.iter().map(|v| v.norm_squared()).fold(0.0, f64::max);
    if scale == 0.0 {
        return None;
    }
    let mut g = Matrix3::<f64>::identity();
    let mut rhs = nalgebra::Vector3::<f64>::zeros();
    for a in 0..k {
        for b in 0..k {
            g[(a, b)] = d[a].dot(&d[b]);
        }
        rhs[a] = -d[a].dot(&p0);
    }
    let g = g.fixed_view::<3, 3>(0, 0).clone_owned();
    let sub = match k {
        1 => g[(0, 0)].abs() > SEGMENT_GRAM_ZERO * scale,
        2 => (g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)]).abs() > REL_ZERO * scale * scale,
        _ => g.determinant().abs() > REL_ZERO * scale * scale * scale,
    };
    if !sub {
        return None;
    }
    let y = match k {
        1 => nalgebra::Vector3::new(rhs[0] / g[(0, 0)], 0.0, 0.0),
        2 => {
            let det = g[(0, 0)] * g[(1, 1)] - g[(0, 1)] * g[(1, 0)];
            nalgebra::Vector3::new(
                (rhs[0] * g[(1, 1)] - g[(0, 1)] * rhs[1]) / det,
                (g[(0, 0)] * rhs[1] - g[(1, 0)] * rhs[0]) / det,
                0.0,
            )
        }
        _ => g.lu().solve(&rhs)?,
    };
    let mut w0 = 1.0;
    let mut q = p0;
    for a in 0..k {
        w[idx[a + 1]] = y[a];
        w0 -= y[a];
        q += d[a] * y[a];
    }
    w[idx[0]] = w0;
    if idx.iter().any(|&i| w[i] < -REL_ZERO) {
        return None;
    }
    Some((w, q))
}

/// The exact orientation criterion (docs/method.md F1): δ < sin α.
///
/// Same answer as `hull_distance(n).distance < sin α` (a property test checks it): that minimum is
/// below sin α iff some candidate is, so the candidates are tried in the order most likely to pass
/// first (tetrahedron, triangles, edges, vertices) and the first one below sin α decides.
pub fn passes_delta(n: &[Vec3; 4], fr: &Friction) -> bool {
    passes_delta_hinted(n, fr, 15)
}

/// Candidate order of [`passes_delta`]: the tetrahedron, the triangles, the edges, the vertices.
const CANDIDATES: [u32; 15] = [15, 14, 13, 11, 7, 3, 5, 9, 6, 10, 12, 1, 2, 4, 8];

/// Sub-simplices of the first three normals, the triangle first.
const TRIPLE_CANDIDATES: [u32; 7] = [7, 3, 5, 6, 1, 2, 4];

/// Whether a candidate of [`passes_delta`] that involves only `n[0]`, `n[1]`, `n[2]` is below sin α.
/// Those candidates do not read `n[3]`, so when this holds `passes_delta` holds for every fourth normal:
/// the screens decide whole runs of sets that share their first three faces at once.
#[inline]
pub fn triple_passes(n: &[Vec3; 4], fr: &Friction) -> bool {
    TRIPLE_CANDIDATES
        .iter()
        .any(|&m| affine_minimiser(n, m).is_some_and(|(_, q)| q.norm() < fr.sin_alpha))
}

/// [`passes_delta`] trying the sub-simplex `hint` (bit i = normal i; 1..=15) first: the f32 kernels
/// report where they found the nearest point, which makes the f64 decision of a passing set one
/// candidate. The answer does not depend on the hint.
#[inline]
pub fn passes_delta_hinted(n: &[Vec3; 4], fr: &Friction, hint: u32) -> bool {
    let below = |mask: u32| affine_minimiser(n, mask).is_some_and(|(_, q)| q.norm() < fr.sin_alpha);
    if (1..16).contains(&hint) && below(hint) {
        return true;
    }
    CANDIDATES.iter().any(|&m| m != hint && below(m))
}

/// The paper's orientation test: 0 ∈ conv(n_i), else Proposition 1 on the hull face nearest to the
/// origin by Euclidean distance to the triangle (F1).
pub fn passes_proposition1(n: &[Vec3; 4], fr: &Friction) -> bool {
    let hd = hull_distance(n);
    if hd.distance <= REL_ZERO {
        return true;
    }
    let m = nearest_face_normal(n, &hd);
    // φ is the same for the three normals spanning that face: sin φ = their height over Π_l.
    let sin_phi = n.iter().map(|v| v.dot(&m)).fold(f64::INFINITY, f64::min).max(0.0);
    if !(sin_phi < fr.sin_alpha) {
        return false;
    }
    origin_in_extreme_directions_hull(n, &m, fr)
}

/// Unit normal m of Π_l, oriented towards the normals (m·n_i ≥ 0 on the nearest face).
fn nearest_face_normal(n: &[Vec3; 4], hd: &HullDistance) -> Vec3 {
    const TRIANGLES: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
    // (Euclidean distance to the triangle, height of its plane, oriented plane normal)
    let mut faces: Vec<(f64, f64, Vec3)> = Vec::with_capacity(4);
    for t in TRIANGLES {
        let normal = (n[t[1]] - n[t[0]]).cross(&(n[t[2]] - n[t[0]]));
        if normal.norm() < REL_ZERO {
            continue;
        }
        let mut m = normal.normalize();
        if m.dot(&n[t[0]]) < 0.0 {
            m = -m;
        }
        let d = hull_distance(&[n[t[0]], n[t[1]], n[t[2]], n[t[2]]]).distance;
        faces.push((d, m.dot(&n[t[0]]), m));
    }
    let Some(dmin) = faces.iter().map(|f| f.0).min_by(|a, b| a.total_cmp(b)) else {
        // All tips collinear (at most two distinct normals): the plane orthogonal to the nearest point.
        return hd.point / hd.distance;
    };
    // Faces tied at the minimum distance share the nearest point (an edge or vertex of the hull);
    // the one whose plane is farthest from the origin is the one that supports the hull there.
    faces
        .iter()
        .filter(|f| f.0 <= dmin + REL_ZERO)
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|f| f.2)
        .expect("non-empty")
}

/// Condition 2 of Proposition 1: 0 in the convex hull of the extreme directions v_il, v_ir of Π_l ∩ C_i.
/// They lie in the plane Π_l, so this is "no half-plane holds them all": every angular gap < π.
fn origin_in_extreme_directions_hull(n: &[Vec3; 4], m: &Vec3, fr: &Friction) -> bool {
    let e1 = {
        let a = if m.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() };
        m.cross(&a).normalize()
    };
    let e2 = m.cross(&e1);
    let mut angles = [0.0f64; 8];
    let mut k = 0;
    for ni in n {
        let a = ni.dot(m);
        if a.abs() > fr.sin_alpha {
            continue;
        }
        let b = (1.0 - a * a).sqrt();
        let w = (ni - m * a) / b;
        let along = fr.cos_alpha / b;
        let across = (1.0 - along * along).max(0.0).sqrt();
        let mw = m.cross(&w);
        for s in [-1.0, 1.0] {
            let v = w * along + mw * (s * across);
            angles[k] = v.dot(&e2).atan2(v.dot(&e1));
            k += 1;
        }
    }
    if k < 2 {
        return false;
    }
    let a = &mut angles[..k];
    a.sort_by(|x, y| x.total_cmp(y));
    let mut max_gap = a[0] + std::f64::consts::TAU - a[k - 1];
    for i in 1..k {
        max_gap = max_gap.max(a[i] - a[i - 1]);
    }
    max_gap < std::f64::consts::PI - REL_ZERO
}

/// Result of the force-direction construction for one set that passed orientation.
#[derive(Clone, Copy, Debug)]
pub struct ForceDirections {
    /// Auxiliary directions *n_i (strictly inside C_i, positively spanning R³).
    pub star: [Vec3; 4],
    /// Axes n_fi of the cones *C_i: the force directions.
    pub forces: [Vec3; 4],
    /// Half-angles of *C_i.
    pub half_angles: [f64; 4],
    /// λ_i > 0 with Σ λ_i n_fi = 0, Σ λ_i = 4.
    pub magnitudes: [f64; 4],
}

/// Chooses *n_i strictly inside C_i that positively span R³ (docs/method.md F2). Returns `None` when the
/// set fails the exact orientation test.
///
/// Rule: let c be the point of conv(n_i) nearest to the origin (|c| = δ < sin α). Move it towards the
/// centroid of the tips until every convex weight is ≥ 1/16 (giving c'), staying within half of the
/// remaining margin sin α − δ. The vectors n_i − c' then satisfy Σ w'_i (n_i − c') = 0 with all
/// w'_i > 0; if they also span R³ with singular values ≥ κ they are used as they are (c' = 0 and
/// *n_i = n_i when the origin is already well inside, as in the paper). Otherwise (coplanar or
/// nearly coplanar tips, the paper's Fig. 9b) their small singular values are raised to κ inside the
/// subspace orthogonal to w', which keeps the positive dependency and adds the missing direction.
/// Each *n_i moves from n_i by at most |c'| + κ < sin α, so its tilt is below α.
pub fn star_normals(n: &[Vec3; 4], fr: &Friction) -> Option<[Vec3; 4]> {
    let hd = hull_distance(n);
    let s = fr.sin_alpha;
    if !(hd.distance < s) {
        return None;
    }
    let (c, w) = base_point(n, &hd, s)?;
    let kappa = (s - c.norm()) / 2.0;
    // U: rows n_i - c'. Its columns are orthogonal to w'.
    let u = Matrix4x3::from_fn(|i, j| n[i][j] - c[j]);
    // The usual case needs no SVD: B below has BᵀB = UᵀU (U ⊥ w'), and every singular value exceeds
    // κ iff UᵀU − κ²I is positive definite (Sylvester's leading minors).
    let m = u.transpose() * u - Matrix3::identity() * (kappa * kappa);
    let minor2 = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    if m[(0, 0)] > 0.0 && minor2 > 0.0 && m.determinant() > 0.0 {
        return Some(std::array::from_fn(|i| n[i] - c).map(|v: Vec3| v.normalize()));
    }
    raise_singular_values(&u, &w, kappa)
}

/// *n_i from U (rows n_i − c', columns ⊥ w'): singular values below κ raised to κ inside the
/// complement of w', which keeps the positive dependency Σ w'_i *n_i = 0 and adds missing directions.
fn raise_singular_values(u: &Matrix4x3<f64>, w: &[f64; 4], kappa: f64) -> Option<[Vec3; 4]> {
    let wv = Vector4::from_column_slice(w).normalize();
    let q = orthonormal_complement(&wv);
    let b = q.transpose() * u; // 3×3
    let svd = b.svd(true, true);
    let (us, vt) = (svd.u?, svd.v_t?);
    let mut sig = svd.singular_values;
    let mut changed = false;
    for k in 0..3 {
        if sig[k] < kappa {
            sig[k] = kappa;
            changed = true;
        }
    }
    let rows = if changed {
        q * us * Matrix3::from_diagonal(&sig) * vt
    } else {
        *u
    };
    Some(std::array::from_fn(|i| {
        Vec3::new(rows[(i, 0)], rows[(i, 1)], rows[(i, 2)]).normalize()
    }))
}

/// The point c' of the F2 rule and its convex weights w' (all ≥ 1/16 unless the margin runs out first).
fn base_point(n: &[Vec3; 4], hd: &HullDistance, s: f64) -> Option<(Vec3, [f64; 4])> {
    let g = (n[0] + n[1] + n[2] + n[3]) / 4.0;
    let min_w = hd.weights.iter().cloned().fold(f64::INFINITY, f64::min);
    const W_FLOOR: f64 = 1.0 / 16.0;
    let tau = if min_w >= W_FLOOR {
        0.0
    } else {
        // weights of c' are (1-τ) w_i + τ/4; the smallest reaches the floor at τ_needed
        let needed = (W_FLOOR - min_w) / (0.25 - min_w);
        let room = (s - hd.distance) / 2.0;
        let span = (g - hd.point).norm();
        if span > 0.0 {
            needed.min(room / span)
        } else {
            needed
        }
    };
    let c = hd.point * (1.0 - tau) + g * tau;
    let w: [f64; 4] = std::array::from_fn(|i| hd.weights[i] * (1.0 - tau) + tau / 4.0);
    if w.iter().any(|&x| x <= 0.0) {
        return None;
    }
    Some((c, w))
}

/// Three orthonormal columns spanning the complement of the unit 4-vector `w`.
fn orthonormal_complement(w: &Vector4<f64>) -> Matrix4x3<f64> {
    let mut basis: Vec<Vector4<f64>> = Vec::with_capacity(3);
    for e in 0..4 {
        let mut v = Vector4::zeros();
        v[e] = 1.0;
        v -= w * w.dot(&v);
        for b in &basis {
            v -= b * b.dot(&v);
        }
        if v.norm() > 0.3 && basis.len() < 3 {
            basis.push(v.normalize());
        }
    }
    debug_assert_eq!(basis.len(), 3);
    Matrix4x3::from_columns(&[basis[0], basis[1], basis[2]])
}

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

/// λ with Σ λ_i v_i = 0, λ_4 = 1 before scaling to Σ λ = 4; `None` unless all λ_i > 0 (the v_i then
/// positively span R³).
pub fn positive_dependency(v: &[Vec3; 4]) -> Option<[f64; 4]> {
    let m = Matrix3::from_columns(&[v[0], v[1], v[2]]);
    let x = m.lu().solve(&(-v[3]))?;
    let lam = [x[0], x[1], x[2], 1.0];
    if lam.iter().any(|&l| !(l > 0.0) || !l.is_finite()) {
        return None;
    }
    let sum: f64 = lam.iter().sum();
    Some(lam.map(|l| 4.0 * l / sum))
}

/// The whole §4.1 construction for one set: `None` when the set fails orientation.
pub fn force_directions(n: &[Vec3; 4], fr: &Friction) -> Option<ForceDirections> {
    let star = star_normals(n, fr)?;
    let t = trihedra(&star);
    let mut forces = [Vec3::zeros(); 4];
    let mut half_angles = [0.0; 4];
    for i in 0..4 {
        let (axis, gamma) = largest_inscribed_cone(&n[i], fr, &t[i]);
        if !(gamma > 0.0) {
            return None;
        }
        forces[i] = axis;
        half_angles[i] = gamma;
    }
    let magnitudes = positive_dependency(&forces)?;
    Some(ForceDirections {
        star,
        forces,
        half_angles,
        magnitudes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{angle_between, rotate_towards};
    use proptest::prelude::*;

    /// hull_distance before it skipped the sub-simplices that cannot hold the nearest point.
    fn hull_distance_reference(p: &[Vec3; 4]) -> HullDistance {
        let mut best = HullDistance {
            distance: f64::INFINITY,
            point: Vec3::zeros(),
            weights: [0.0; 4],
        };
        for mask in 1u32..16 {
            if let Some((w, q)) = affine_minimiser(p, mask) {
                let d = q.norm();
                if d < best.distance {
                    best = HullDistance {
                        distance: d,
                        point: q,
                        weights: w,
                    };
                }
            }
        }
        best
    }

    /// star_normals before its SVD-free path for well-spread normals.
    fn star_normals_reference(n: &[Vec3; 4], fr: &Friction) -> Option<[Vec3; 4]> {
        let hd = hull_distance_reference(n);
        let s = fr.sin_alpha;
        if !(hd.distance < s) {
            return None;
        }
        let (c, w) = base_point(n, &hd, s)?;
        let kappa = (s - c.norm()) / 2.0;
        // U: rows n_i - c'. Its columns are orthogonal to w'.
        let u = Matrix4x3::from_fn(|i, j| n[i][j] - c[j]);
        raise_singular_values(&u, &w, kappa)
    }

    /// The plain search [`largest_inscribed_cone`] replaced, kept to check it: every KKT candidate
    /// scored by its clearance in radians, cap-and-two-planes by a 45-step bisection.
    fn largest_inscribed_cone_reference(n: &Vec3, alpha: f64, g: &[Vec3; 4]) -> (Vec3, f64) {
        let clearance = |a: &Vec3| -> f64 {
            let mut d = alpha - angle_between(a, n);
            for gk in g {
                d = d.min(gk.dot(a).clamp(-1.0, 1.0).asin());
            }
            d
        };
        // A candidate that is optimal for a relaxation (a subset of the constraints) and meets all the
        // others is optimal outright; most sets end at the first or second stage.
        let c = clearance(n);
        if c >= alpha - CONE_SLACK {
            return (*n, c);
        }
        let mut best = (*n, c);
        let mut consider = |a: Vec3| {
            if a.iter().all(|x| x.is_finite()) {
                let c = clearance(&a);
                if c > best.1 {
                    best = (a, c);
                }
            }
        };
        for gk in g {
            // cap and one plane: rotate the axis away from the plane by half the deficit.
            let beta = gk.dot(n).clamp(-1.0, 1.0).asin();
            let t = (alpha - beta) / 2.0;
            if t > 0.0 {
                let a = rotate_towards(n, gk, t);
                consider(a);
                if clearance(&a) >= (alpha + beta) / 2.0 - CONE_SLACK {
                    return best;
                }
            }
        }
        for j in 0..4 {
            for k in j + 1..4 {
                // two planes (the lune's bisector) and cap with two planes
                let sum = g[j] + g[k];
                if sum.norm() > 1e-12 {
                    consider(sum.normalize());
                }
                if let Some(a) = cap_and_two_planes_bisection(n, alpha, &g[j], &g[k]) {
                    consider(a);
                }
                for l in k + 1..4 {
                    let m = Matrix3::from_rows(&[g[j].transpose(), g[k].transpose(), g[l].transpose()]);
                    if let Some(inv) = m.try_inverse() {
                        let a = inv * Vec3::new(1.0, 1.0, 1.0);
                        if a.norm() > 0.0 {
                            let a = a.normalize();
                            consider(if g[j].dot(&a) >= 0.0 { a } else { -a });
                        }
                    }
                }
            }
        }
        best
    }

    /// The axis equidistant from planes j and k whose distance to them equals its clearance inside the cap:
    /// on the bisector great circle, between the peaks of the two distances, found by bisection.
    fn cap_and_two_planes_bisection(n: &Vec3, alpha: f64, gj: &Vec3, gk: &Vec3) -> Option<Vec3> {
        let axis = gj - gk;
        if axis.norm() < 1e-12 {
            return None;
        }
        let axis = axis.normalize();
        let proj = |v: &Vec3| -> Option<Vec3> {
            let p = v - axis * axis.dot(v);
            (p.norm() > 1e-12).then(|| p.normalize())
        };
        let (pn, pg) = (proj(n)?, proj(gj)?);
        let plane_d = |a: &Vec3| gj.dot(a).clamp(-1.0, 1.0).asin();
        let cap_d = |a: &Vec3| alpha - angle_between(a, n);
        // walk from the cap's peak pn towards the planes' peak pg
        let span = angle_between(&pn, &pg);
        let at = |t: f64| rotate_towards(&pn, &pg, t);
        if plane_d(&pn) >= cap_d(&pn) {
            return Some(pn);
        }
        if cap_d(&pg) >= plane_d(&pg) {
            return Some(pg);
        }
        let (mut lo, mut hi) = (0.0, span);
        for _ in 0..45 {
            let mid = 0.5 * (lo + hi);
            let a = at(mid);
            if plane_d(&a) < cap_d(&a) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(at(0.5 * (lo + hi)))
    }

    fn fr() -> Friction {
        Friction::new(0.36).unwrap()
    }

    fn unit(v: [f64; 3]) -> Vec3 {
        Vec3::new(v[0], v[1], v[2]).normalize()
    }

    #[test]
    fn regular_tetrahedron_normals_contain_the_origin() {
        let n = [
            unit([1., 1., 1.]),
            unit([1., -1., -1.]),
            unit([-1., 1., -1.]),
            unit([-1., -1., 1.]),
        ];
        let hd = hull_distance(&n);
        assert!(hd.distance < 1e-12);
        let fd = force_directions(&n, &fr()).unwrap();
        // *n_i = n_i here (paper's rule), and the forces stay inside the cones
        for i in 0..4 {
            assert!((fd.star[i] - n[i]).norm() < 1e-12);
            assert!(angle_between(&fd.forces[i], &n[i]) < fr().alpha);
        }
    }

    #[test]
    fn cube_side_faces_need_the_coplanar_rule() {
        // four side faces of a cube: coplanar normals through the origin (paper Fig. 9b)
        let n = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y()];
        assert!(passes_delta(&n, &fr()) && passes_proposition1(&n, &fr()));
        let fd = force_directions(&n, &fr()).unwrap();
        for i in 0..4 {
            assert!(angle_between(&fd.forces[i], &n[i]) < fr().alpha);
        }
        assert!(positive_dependency(&fd.forces).is_some());
    }

    #[test]
    fn a_set_with_all_normals_in_one_hemisphere_fails() {
        let n = [
            unit([0., 0., 1.]),
            unit([1., 0., 1.]),
            unit([0., 1., 1.]),
            unit([-1., -1., 2.]),
        ];
        assert!(!passes_delta(&n, &fr()) && !passes_proposition1(&n, &fr()));
        assert!(force_directions(&n, &fr()).is_none());
    }

    fn assert_same_cone(n: &Vec3, fr: &Friction, g: &[Vec3; 4], thin_ok: bool) {
        let (a, gamma) = largest_inscribed_cone(n, fr, g);
        let (a_ref, gamma_ref) = largest_inscribed_cone_reference(n, fr.alpha, g);
        // Thin cones between nearly parallel planes have flat optima: there the axes may differ by more
        // than rounding, but the fast one is never narrower.
        let dist = (a - a_ref).norm();
        let same = dist < 1e-12 || (thin_ok && dist < 1e-9 && gamma_ref < 1e-2 && gamma >= gamma_ref - 1e-15);
        assert!(
            same && (gamma - gamma_ref).abs() < 1e-12,
            "n={n:?} g={g:?}: {a:?} {gamma} vs {a_ref:?} {gamma_ref}"
        );
    }

    #[test]
    fn the_fast_cone_search_agrees_on_the_bundled_meshes() {
        let fr = fr();
        for mesh in [
            "cuboctahedron",
            "tetrakis_hexahedron",
            "truncated_icosahedron",
            "tetrahedron",
            "cube",
            "l_bracket",
        ] {
            let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("examples/meshes/{mesh}.obj"));
            let obj = crate::plan::Object::load(&path).unwrap();
            let normals: Vec<Vec3> = obj.faces.iter().map(|f| f.normal).collect();
            let mut cones = 0;
            let mut set = [0, 1, 2, 3];
            loop {
                let n = set.map(|i| normals[i]);
                if let Some(star) = star_normals(&n, &fr) {
                    let t = trihedra(&star);
                    for i in 0..4 {
                        assert_same_cone(&n[i], &fr, &t[i], false);
                        cones += 1;
                    }
                }
                if !crate::combin::next_set(normals.len(), &mut set) {
                    break;
                }
            }
            assert!(cones > 0, "{mesh}");
        }
    }

    fn random_unit() -> impl Strategy<Value = Vec3> {
        (0.0..std::f64::consts::TAU, -1.0f64..1.0).prop_map(|(phi, z)| {
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
    }

    /// Random normals, plus coplanar sets (all normals in one plane, tilted) and near-boundary sets.
    fn normal_sets() -> impl Strategy<Value = [Vec3; 4]> {
        let generic = [random_unit(), random_unit(), random_unit(), random_unit()];
        let coplanar = (
            random_unit(),
            -0.5f64..0.5,
            proptest::array::uniform4(0.0..std::f64::consts::TAU),
        )
            .prop_map(|(axis, h, angles)| {
                let e1 = axis
                    .cross(&if axis.x.abs() < 0.9 { Vec3::x() } else { Vec3::y() })
                    .normalize();
                let e2 = axis.cross(&e1);
                let r = (1.0 - h * h).sqrt();
                angles.map(|a| e1 * (r * a.cos()) + e2 * (r * a.sin()) + axis * h)
            });
        prop_oneof![generic.prop_map(|a| a), coplanar]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]
        #[test]
        fn proposition1_agrees_with_delta(n in normal_sets(), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            let d = hull_distance(&n).distance;
            prop_assume!((d - fr.sin_alpha).abs() > 1e-9);
            prop_assert_eq!(passes_proposition1(&n, &fr), passes_delta(&n, &fr), "delta={} sin_alpha={}", d, fr.sin_alpha);
        }

        #[test]
        fn force_directions_span_and_stay_inside_their_cones(n in normal_sets(), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            let d = hull_distance(&n).distance;
            prop_assume!(d < fr.sin_alpha - 1e-9);
            let fd = force_directions(&n, &fr);
            prop_assert!(fd.is_some(), "a set that passes orientation must get force directions");
            let fd = fd.unwrap();
            for i in 0..4 {
                prop_assert!(angle_between(&fd.star[i], &n[i]) < fr.alpha);
                prop_assert!(angle_between(&fd.forces[i], &n[i]) + fd.half_angles[i] <= fr.alpha + 1e-9);
                prop_assert!(fd.half_angles[i] > 0.0);
            }
            prop_assert!(fd.magnitudes.iter().all(|&l| l > 0.0));
        }

        #[test]
        fn the_fast_hull_distance_and_star_normals_match_the_references(n in normal_sets(), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            let (fast, slow) = (hull_distance(&n), hull_distance_reference(&n));
            prop_assert!((fast.distance - slow.distance).abs() < 1e-15 && (fast.point - slow.point).norm() < 1e-15);
            prop_assert!((0..4).all(|i| (fast.weights[i] - slow.weights[i]).abs() < 1e-12), "{:?} vs {:?}", fast, slow);
            match (star_normals(&n, &fr), star_normals_reference(&n, &fr)) {
                (Some(a), Some(b)) => prop_assert!((0..4).all(|i| (a[i] - b[i]).norm() < 1e-12), "{:?} vs {:?}", a, b),
                (a, b) => prop_assert!(a.is_none() && b.is_none(), "{:?} vs {:?}", a, b),
            }
        }

        #[test]
        fn the_fast_cone_search_finds_the_reference_optimum(n in normal_sets(), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            prop_assume!(hull_distance(&n).distance < fr.sin_alpha - 1e-9);
            let t = trihedra(&star_normals(&n, &fr).unwrap());
            for i in 0..4 {
                assert_same_cone(&n[i], &fr, &t[i], true);
            }
        }

        #[test]
        fn passes_delta_is_the_hull_distance_test_for_every_hint(n in normal_sets(), mu in 0.05f64..1.5, hint in 0u32..16) {
            let fr = Friction::new(mu).unwrap();
            let expected = hull_distance(&n).distance < fr.sin_alpha;
            prop_assert_eq!(passes_delta(&n, &fr), expected);
            prop_assert_eq!(passes_delta_hinted(&n, &fr, hint), expected);
        }

        #[test]
        fn a_passing_triple_passes_with_any_fourth_normal(n in normal_sets(), d in proptest::array::uniform3(-1.0f64..1.0), mu in 0.05f64..1.5) {
            let fr = Friction::new(mu).unwrap();
            let mut other = n;
            other[3] = Vec3::new(d[0], d[1], d[2] + 1e-3).normalize();
            if triple_passes(&n, &fr) {
                prop_assert!(passes_delta(&n, &fr) && passes_delta(&other, &fr));
            }
        }

        #[test]
        fn hull_distance_is_the_minimum_over_sampled_hull_points(n in normal_sets(), w in proptest::array::uniform4(0.0f64..1.0)) {
            let s: f64 = w.iter().sum::<f64>() + 1e-12;
            let p = (0..4).fold(Vec3::zeros(), |acc, i| acc + n[i] * (w[i] / s));
            prop_assert!(hull_distance(&n).distance <= p.norm() + 1e-12);
        }
    }
}
