//! Exact-cone force closure by second-order cone programming (clarabel), and the smallest μ giving it.

use super::{wrench, ContactPoint, GraspMetric, MetricInput};
use crate::core::tolerance::{MIN_MU_FLOOR, MIN_MU_REL_TOL, NORMAL_BALANCE_TOL, REL_MARGIN};
use crate::core::WrenchFrame;
use crate::geom::Vec3;
use crate::lp::{LpStatus, Simplex};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, NonnegativeConeT, SecondOrderConeT, SolverStatus, SupportedConeT,
    ZeroConeT,
};

/// The largest μ `min_mu` searches; beyond it a grasp is not considered force-closure at all.
pub const MIN_MU_CAP: f64 = 10.0;

/// Margins are floored here: below it (and when no equilibrium with Σ n·f = 1 exists) the value is −1.
const MARGIN_FLOOR: f64 = -1.0;

/// Rank of the 6×3n map from contact forces to the net wrench, relative tolerance 1e-9. It is below 6
/// exactly when the contact points are collinear: a rotation about their line is then unresisted.
fn wrench_map_rank(contacts: &[ContactPoint], frame: &WrenchFrame) -> usize {
    let mut rows: Vec<[f64; 6]> = Vec::with_capacity(3 * contacts.len());
    for c in contacts {
        for e in [Vec3::x(), Vec3::y(), Vec3::z()] {
            rows.push(wrench(&c.point, &e, frame));
        }
    }
    // Columns of the map are `rows`; rank by Gaussian elimination with full pivoting.
    let scale = rows.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if scale == 0.0 {
        return 0;
    }
    let mut rank = 0;
    let mut m = rows;
    let mut cols: Vec<usize> = (0..6).collect();
    while rank < 6 && rank < m.len() {
        let mut best = (rank, rank, 0.0);
        for (r, row) in m.iter().enumerate().skip(rank) {
            for &c in &cols[rank..] {
                if row[c].abs() > best.2 {
                    best = (r, c, row[c].abs());
                }
            }
        }
        if best.2 <= REL_MARGIN * scale {
            break;
        }
        m.swap(rank, best.0);
        let pc = cols.iter().position(|&c| c == best.1).unwrap();
        cols.swap(rank, pc);
        let c = cols[rank];
        let pivot = m[rank];
        for row in m.iter_mut().skip(rank + 1) {
            let f = row[c] / pivot[c];
            for k in 0..6 {
                row[k] -= f * pivot[k];
            }
        }
        rank += 1;
    }
    rank
}

/// The exact-cone margin ([`exact_cone_margin`]) at the grasp's μ.
pub struct ExactConeMargin;

impl GraspMetric for ExactConeMargin {
    type Value = f64;
    fn compute(&self, g: &MetricInput) -> f64 {
        exact_cone_margin(g.contacts, g.mu, g.frame)
    }
}

/// Smallest μ with exact-cone closure ([`min_mu`]); `None` when none up to [`MIN_MU_CAP`].
pub struct MinMu;

impl GraspMetric for MinMu {
    type Value = Option<f64>;
    fn compute(&self, g: &MetricInput) -> Option<f64> {
        min_mu(g.contacts, g.frame)
    }
}

/// Exact-cone force-closure margin: max s such that Σ W_i f_i = 0, Σ n_i·f_i = 1 and
/// ‖f_i,tangential‖ ≤ μ n_i·f_i − s for every contact. The grasp is force-closure iff the margin is > 0
/// (an equilibrium with every force strictly inside its cone) and the wrench map has rank 6; a
/// rank-deficient grasp returns min(s, 0). Values are floored at −1, which is also returned when no
/// equilibrium with positive total normal force exists (for example every contact on one face) or the
/// solver fails.
pub fn exact_cone_margin(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> f64 {
    let s = margin_socp(contacts, mu, frame);
    if wrench_map_rank(contacts, frame) < 6 {
        s.min(0.0)
    } else {
        s
    }
}

fn margin_socp(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> f64 {
    margin_solution(contacts, mu, frame).map_or(MARGIN_FLOOR, |(s, _)| s)
}

/// The equilibrium forces of the exact-cone margin problem (Σ n_i·f_i = 1), with the margin, when the
/// margin is positive and the wrench map has rank 6: a force-closure grasp's most robust equilibrium,
/// every force strictly inside its cone. Solver accuracy only: callers needing exact balance project
/// the forces onto the equilibrium subspace.
pub fn max_margin_forces(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> Option<(f64, Vec<Vec3>)> {
    if wrench_map_rank(contacts, frame) < 6 {
        return None;
    }
    let (s, x) = margin_solution(contacts, mu, frame)?;
    (s > 0.0).then(|| {
        (
            s,
            (0..contacts.len())
                .map(|i| Vec3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]))
                .collect(),
        )
    })
}

/// The margin and the solver's variables (forces, then s), or `None` when the solver fails.
fn margin_solution(contacts: &[ContactPoint], mu: f64, frame: &WrenchFrame) -> Option<(f64, Vec<f64>)> {
    let n = contacts.len();
    if n == 0 {
        return None;
    }
    let nvar = 3 * n + 1;
    let sv = 3 * n;
    let (mut ri, mut ci, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut put = |r: usize, c: usize, v: f64| {
        if v != 0.0 {
            ri.push(r);
            ci.push(c);
            vals.push(v);
        }
    };
    // Rows 0..6: net wrench zero; row 6: total normal force one.
    for (i, c) in contacts.iter().enumerate() {
        for (k, e) in [Vec3::x(), Vec3::y(), Vec3::z()].iter().enumerate() {
            let w = wrench(&c.point, e, frame);
            for (r, &x) in w.iter().enumerate() {
                put(r, 3 * i + k, x);
            }
            put(6, 3 * i + k, c.normal[k]);
        }
    }
    b.extend_from_slice(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
    // Row 7: s − MARGIN_FLOOR ≥ 0, which keeps the problem bounded below.
    put(7, sv, -1.0);
    b.push(-MARGIN_FLOOR);
    // Per contact: (μ n·f − s, t1·f, t2·f) in the second-order cone.
    for (i, c) in contacts.iter().enumerate() {
        let (t1, t2) = c.tangents();
        let r0 = 8 + 3 * i;
        for k in 0..3 {
            put(r0, 3 * i + k, -mu * c.normal[k]);
            put(r0 + 1, 3 * i + k, -t1[k]);
            put(r0 + 2, 3 * i + k, -t2[k]);
        }
        put(r0, sv, 1.0);
        b.extend_from_slice(&[0.0, 0.0, 0.0]);
    }
    let nrow = 8 + 3 * n;
    let a = CscMatrix::new_from_triplets(nrow, nvar, ri, ci, vals);
    let p = CscMatrix::zeros((nvar, nvar));
    let mut q = vec![0.0; nvar];
    q[sv] = -1.0;
    let mut cones: Vec<SupportedConeT<f64>> = vec![ZeroConeT(7), NonnegativeConeT(1)];
    cones.extend((0..n).map(|_| SecondOrderConeT(3)));
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            Some((solver.solution.x[sv].max(MARGIN_FLOOR), solver.solution.x.clone()))
        }
        _ => None,
    }
}

/// Smallest μ giving exact-cone force closure. `Some(0.0)` when the grasp is force-closure for every μ > 0
/// (`closure_for_every_mu`: 0 is then the infimum, not attained). Otherwise the margin's sign change
/// (the margin grows with μ) is bracketed in (0, MIN_MU_CAP] until the bracket is 1e-9 relative or its
/// top is below the absolute floor `MIN_MU_FLOOR`, and its top is returned (a μ with positive margin).
/// `None` when the contacts are collinear or the grasp is not force-closure even at `MIN_MU_CAP`.
/// Resolution: near a balance that leaves contacts unloaded the margin grows like μ², so it reaches the
/// solver's accuracy (~1e-8) at μ ≈ 1e-4; a value below that (e.g. a float32 cube whose opposite faces
/// are 1e-7 off parallel) is an upper bound of solver size.
pub fn min_mu(contacts: &[ContactPoint], frame: &WrenchFrame) -> Option<f64> {
    min_mu_counted(contacts, frame).map(|(mu, _)| mu)
}

/// [`min_mu`] with the cone programs it solved.
fn min_mu_counted(contacts: &[ContactPoint], frame: &WrenchFrame) -> Option<(f64, usize)> {
    if wrench_map_rank(contacts, frame) < 6 {
        return None;
    }
    if closure_for_every_mu(contacts, frame) {
        return Some((0.0, 0));
    }
    let margin = |mu: f64| margin_socp(contacts, mu, frame);
    let top = margin(MIN_MU_CAP);
    if top <= 0.0 {
        return None;
    }
    let (hi, programs) = sign_change(margin, 0.0, (MIN_MU_CAP, top));
    Some((hi, programs + 1))
}

/// The top of a bracket (lo, hi] of the sign change of the increasing `f` (f(lo) ≤ 0 < f(hi) = `f_hi`),
/// narrowed until it is `MIN_MU_REL_TOL` relative or hi ≤ `MIN_MU_FLOOR`, and the evaluations spent.
/// Below min μ the margin is ~0 (a balance that unloads a contact has s = 0), so only the values above it
/// carry information: the line through the last two points above the sign change aims at it (secant
/// steps, superlinear where the margin is smooth above min μ), a step that would land on the top's side
/// within the tolerance probes just below the top to close the bracket, a line aiming below the bracket
/// moves its bottom up by a quarter, and three steps that have not halved the bracket give way to a
/// halving: ~10 cone programs where halving alone takes ~35.
fn sign_change(f: impl Fn(f64) -> f64, mut lo: f64, (mut hi, mut f_hi): (f64, f64)) -> (f64, usize) {
    let mut above: Option<(f64, f64)> = None;
    let (mut evaluations, mut width, mut stalled) = (0, hi - lo, 0);
    while hi - lo > MIN_MU_REL_TOL * hi && hi > MIN_MU_FLOOR {
        let close = hi - 0.5 * MIN_MU_REL_TOL * hi;
        let x = match above.map(|(u, f_u)| hi - f_hi * (u - hi) / (f_u - f_hi)) {
            _ if stalled >= 3 => 0.5 * (lo + hi),
            Some(r) if r > lo && r < hi => r.min(close).max(lo + 0.5 * MIN_MU_REL_TOL * hi),
            Some(r) if r <= lo => lo + 0.25 * (hi - lo),
            _ => 0.5 * (lo + hi),
        };
        let fx = f(x);
        evaluations += 1;
        if fx > 0.0 {
            above = Some((hi, f_hi));
            (hi, f_hi) = (x, fx);
        } else {
            lo = x;
        }
        if hi - lo <= 0.5 * width {
            (width, stalled) = (hi - lo, 0);
        } else {
            stalled += 1;
        }
    }
    (hi, evaluations)
}

/// Whether a rank-6 grasp is force-closure for every μ > 0, decided by linear algebra alone. Let P be
/// the contacts that some balance of normal forces λ ≥ 0 (Σ λ = 1) loads, Z the others. As μ → 0 every
/// equilibrium tends to such a balance; the Z contacts can then push with normal forces b_i μ, b_i > 0,
/// balanced at first order by any forces at the P contacts (their friction grows with λ_i > 0). So the
/// grasp is closure for all small μ (hence all μ) iff P is non-empty and Σ_Z b_i w(n_i) lies in the span
/// of the P contacts' wrench columns for some b > 0: a positive balance of the Z normal wrenches
/// projected off that span. With Z empty this is a strictly positive balance of normal forces.
fn closure_for_every_mu(contacts: &[ContactPoint], frame: &WrenchFrame) -> bool {
    let w: Vec<[f64; 6]> = contacts.iter().map(|c| wrench(&c.point, &c.normal, frame)).collect();
    let mut lp = Simplex::new();
    let loaded: Vec<bool> = (0..w.len())
        .map(|i| max_share(&mut lp, &w, i) > NORMAL_BALANCE_TOL)
        .collect();
    if !loaded.contains(&true) {
        return false;
    }
    // orthonormal basis of the span of the loaded contacts' force → wrench columns
    let mut basis: Vec<[f64; 6]> = Vec::new();
    for (c, _) in contacts.iter().zip(&loaded).filter(|(_, &l)| l) {
        for e in [Vec3::x(), Vec3::y(), Vec3::z()] {
            let mut v = wrench(&c.point, &e, frame);
            let len0 = dot6(&v, &v).sqrt();
            for _ in 0..2 {
                for q in &basis {
                    let s = dot6(&v, q);
                    (0..6).for_each(|k| v[k] -= s * q[k]);
                }
            }
            let len = dot6(&v, &v).sqrt();
            if len > REL_MARGIN * len0 {
                basis.push(v.map(|x| x / len));
            }
        }
    }
    let rest: Vec<[f64; 6]> = w
        .iter()
        .zip(&loaded)
        .filter(|(_, &l)| !l)
        .map(|(wi, _)| {
            let mut v = *wi;
            for q in &basis {
                let s = dot6(&v, q);
                (0..6).for_each(|k| v[k] -= s * q[k]);
            }
            v
        })
        .collect();
    rest.is_empty() || (0..rest.len()).all(|i| max_share(&mut lp, &rest, i) > NORMAL_BALANCE_TOL)
}

fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (0..6).map(|k| a[k] * b[k]).sum()
}

/// max λ_i over λ ≥ 0 with Σ λ = 1 and Σ λ_j w_j = 0 (net residual re-checked from the data, within
/// `NORMAL_BALANCE_TOL`); 0 when no such balance exists. Every contact with a positive maximum can be
/// loaded at once (average the maximisers).
fn max_share(lp: &mut Simplex, w: &[[f64; 6]], i: usize) -> f64 {
    let n = w.len();
    let a = |r: usize, col: usize| if r == 6 { 1.0 } else { w[col][r] };
    let b = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    let mut cost = vec![0.0; n];
    cost[i] = -1.0;
    if lp.solve_with(a, &b, Some(&cost), 7, n, NORMAL_BALANCE_TOL) != LpStatus::Optimal {
        return 0.0;
    }
    let mut x = vec![0.0; n];
    if !lp.refined_solution_with(a, &b, &mut x) {
        return 0.0;
    }
    let total: f64 = x.iter().sum();
    let residual: f64 = (0..6).map(|r| (0..n).map(|j| x[j] * w[j][r]).sum::<f64>().abs()).sum();
    if residual <= NORMAL_BALANCE_TOL * total {
        x[i]
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> WrenchFrame {
        WrenchFrame {
            center_of_mass: Vec3::zeros(),
            torque_scale: 1.0,
        }
    }

    fn contact(p: [f64; 3], n: [f64; 3]) -> ContactPoint {
        ContactPoint::world(Vec3::from(p), Vec3::from(n).normalize())
    }

    /// Four contacts at the bottom of the unit sphere whose inward normals lean `tilt` from +z at
    /// azimuths 0°, 90°, 180°, 270°. Every force must have a non-positive z component in some contact,
    /// so min μ = cot(tilt), reached by horizontal forces on the cones' boundaries.
    fn sphere_cap(tilt: f64) -> Vec<ContactPoint> {
        (0..4)
            .map(|k| {
                let phi = std::f64::consts::FRAC_PI_2 * k as f64;
                let n = [tilt.sin() * phi.cos(), tilt.sin() * phi.sin(), tilt.cos()];
                contact([-n[0], -n[1], -n[2]], n)
            })
            .collect()
    }

    #[test]
    fn balanced_normal_forces_give_min_mu_zero() {
        let g = [
            contact([1., 0., 0.], [-1., 0., 0.]),
            contact([-1., 0., 0.], [1., 0., 0.]),
            contact([0., 1., 0.], [0., -1., 0.]),
            contact([0., -1., 0.], [0., 1., 0.]),
        ];
        assert!(closure_for_every_mu(&g, &frame()));
        assert_eq!(min_mu(&g, &frame()), Some(0.0));
        // 0 is an infimum: closure at every small μ
        assert!(exact_cone_margin(&g, 1e-3, &frame()) > 0.0);
    }

    #[test]
    fn min_mu_of_a_sphere_cap_is_the_cotangent_of_the_tilt() {
        let tilt = std::f64::consts::FRAC_PI_6;
        let g = sphere_cap(tilt);
        assert!(!closure_for_every_mu(&g, &frame()));
        let mm = min_mu(&g, &frame()).expect("closure below the cap");
        let want = 1.0 / tilt.tan();
        assert!((mm - want).abs() <= 1e-6 * want, "{mm} vs {want}");
    }

    #[test]
    fn a_balance_that_leaves_contacts_unloaded_still_gives_min_mu_zero() {
        // The x pair balances alone; the other two push with nothing opposite, but their normal forces can
        // be made arbitrarily small against the pair's friction: closure for every μ > 0.
        let g = [
            contact([1., 0., 0.], [-1., 0., 0.]),
            contact([-1., 0., 0.], [1., 0., 0.]),
            contact([0., 1., 0.], [0., -1., 0.]),
            contact([0., 0., 1.], [0., 0., -1.]),
        ];
        assert_eq!(min_mu(&g, &frame()), Some(0.0));
        assert!(exact_cone_margin(&g, 1e-2, &frame()) > 0.0);
    }

    #[test]
    fn unloaded_contacts_whose_torque_the_pair_cannot_resist_need_friction() {
        // The z-axis pair balances alone but exerts no torque about its own axis. The other two both
        // turn the object the same way about it with their normal forces; only D's friction (tangent
        // (cos β, sin β, 0), torque −sin β per unit) can undo it, so min μ = cot β.
        let beta = std::f64::consts::FRAC_PI_3;
        let g = [
            contact([0., 0., 1.], [0., 0., -1.]),
            contact([0., 0., -1.], [0., 0., 1.]),
            contact([1., 0., 0.], [0., 1., 0.]),
            contact([-1., 0., 0.], [beta.sin(), -beta.cos(), 0.]),
        ];
        assert!(!closure_for_every_mu(&g, &frame()));
        let mm = min_mu(&g, &frame()).expect("closure below the cap");
        let want = 1.0 / beta.tan();
        assert!((mm - want).abs() <= 1e-4 * want, "{mm} vs {want}");
        assert!(exact_cone_margin(&g, mm * 1.01, &frame()) > 0.0);
        assert!(exact_cone_margin(&g, mm * 0.99, &frame()) <= 0.0);
    }

    /// The bracket the sign-change search returns is the one halving alone would narrow to, to its
    /// width, in a fraction of the cone programs.
    #[test]
    fn min_mu_agrees_with_halving_in_fewer_cone_programs() {
        let beta = std::f64::consts::FRAC_PI_3;
        let grasps = [
            sphere_cap(std::f64::consts::FRAC_PI_6),
            sphere_cap(0.3),
            vec![
                contact([0., 0., 1.], [0., 0., -1.]),
                contact([0., 0., -1.], [0., 0., 1.]),
                contact([1., 0., 0.], [0., 1., 0.]),
                contact([-1., 0., 0.], [beta.sin(), -beta.cos(), 0.]),
            ],
        ];
        let (mut ours, mut theirs) = (0, 0);
        for g in &grasps {
            let (mm, programs) = min_mu_counted(g, &frame()).expect("closure below the cap");
            let (mut lo, mut hi, mut halving) = (0.0, MIN_MU_CAP, 1);
            while hi - lo > MIN_MU_REL_TOL * hi && hi > MIN_MU_FLOOR {
                let mid = 0.5 * (lo + hi);
                halving += 1;
                if margin_socp(g, mid, &frame()) > 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            assert!((mm - hi).abs() <= 2.0 * MIN_MU_REL_TOL * hi, "{mm} vs halving's {hi}");
            assert!(programs <= halving, "{programs} cone programs, halving {halving}");
            (ours, theirs) = (ours + programs, theirs + halving);
        }
        // (the last grasp's margin grows slowly from min μ, so its sign is decided near the solver's
        // accuracy and its last steps are slow)
        assert!(3 * ours <= theirs, "{ours} cone programs, halving {theirs}");
    }

    #[test]
    fn sign_change_of_a_kinked_function_still_narrows_to_the_tolerance() {
        // steep above the root, flat below: false position alone would crawl from one side
        let f = |x: f64| if x > 0.7 { 1e3 * (x - 0.7) } else { 1e-6 * (x - 0.7) };
        let (hi, evaluations) = sign_change(f, 0.0, (10.0, f(10.0)));
        assert!(hi >= 0.7 && hi - 0.7 <= MIN_MU_REL_TOL * hi, "{hi}");
        assert!(evaluations <= 70, "{evaluations}");
    }

    #[test]
    fn a_grasp_needing_more_friction_than_the_cap_has_no_min_mu() {
        // cot 3° ≈ 19.1 > MIN_MU_CAP: closure exists, but only above the cap.
        let g = sphere_cap(3f64.to_radians());
        assert_eq!(min_mu(&g, &frame()), None);
        assert!(exact_cone_margin(&g, 25.0, &frame()) > 0.0);
        assert!(exact_cone_margin(&g, MIN_MU_CAP, &frame()) <= 0.0);
    }
}
